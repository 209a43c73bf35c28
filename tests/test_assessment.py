"""NLG load assessment: 14 CFR 25.509(a)(3) bands, unit conversion, ratios, rainflow spectrum."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj.core import assessment as A

LBF = 4.4482216152605  # N, exact by definition (0.45359237 kg x 9.80665 m/s^2)


def test_pound_force_is_exact():
    # The conversion is a definition: equal to the last digit of a double.
    assert A.LBF_N == pytest.approx(LBF, rel=1e-15)


@pytest.mark.parametrize("w_lb, expected_lb, band", [
    (20_000.0, 6_000.0, "i"),                    # 0.3 * 20,000
    (29_999.0, 8_999.7, "i"),
    (30_000.0, 9_000.0, "ii"),                   # (180,000 + 450,000)/70
    (65_000.0, 12_000.0, "ii"),                  # (390,000 + 450,000)/70
    (100_000.0, 15_000.0, "ii"),                 # (600,000 + 450,000)/70
    (100_001.0, 15_000.15, "iii"),
    (174_700.0, 26_205.0, "iii"),                # 737-800 maximum taxi weight: 0.15 * 174,700
])
def test_f_tow_bands_hand_computed(w_lb, expected_lb, band):
    f, b = A.f_tow_lb(w_lb)
    # Hand arithmetic is exact to the last few ulps of a double.
    assert f == pytest.approx(expected_lb, rel=1e-12)
    assert b == band


@pytest.mark.parametrize("edge", [30_000.0, 100_000.0])
def test_f_tow_bands_are_continuous(edge):
    # Just below and above each band edge the load moves by the local slope times the step
    # (0.3 or 6/70 = 0.086 below/above 30,000 lb; 0.086 or 0.15 around 100,000 lb): a jump
    # (e.g. the misprinted divisor 7 instead of 70) would be thousands of pounds.
    eps = 1e-6
    lo, _ = A.f_tow_lb(edge - eps)
    hi, _ = A.f_tow_lb(edge + eps)
    mid, _ = A.f_tow_lb(edge)
    assert abs(hi - lo) < 1e-6
    assert abs(mid - lo) < 1e-6


def test_f_tow_newtons_through_pounds():
    # Band (ii) has a constant term, so the unit matters there: 65,000 lb in newtons
    # must give 12,000 lbf in newtons; a conversion with g = 9.81 instead would be off by
    # 0.03 % of the constant, above this tolerance.
    f, band = A.f_tow_N(65_000.0 * LBF)
    assert band == "ii"
    assert f == pytest.approx(12_000.0 * LBF, rel=1e-12)
    # The 737-800 at its maximum taxi mass 79,242 kg: 0.15 W, W = m g.
    w = 79_242.0 * 9.81
    f, band = A.f_tow_N(w)
    assert band == "iii" and f == pytest.approx(0.15 * w, rel=1e-12)


def test_f_tow_rejects_bad_weight():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(A.AssessmentError):
            A.f_tow_N(bad)


def test_assess_ratios_hand_computed():
    w = 62_400.0 * 9.81                       # paper preset: 612,144 N = 137,617 lb -> band (iii)
    t = np.linspace(0.0, 2.0, 5)
    ft = np.array([0.0, 30_000.0, -45_000.0, 10_000.0, math.nan])   # NaN: a partial run's tail
    r = A.assess(t, ft, w, operator_limit_N=40_000.0)
    f_tow = 0.15 * w                          # 91,821.6 N
    assert r["f_tow_N"] == pytest.approx(f_tow, rel=1e-12)
    assert r["f_tow_band"].startswith("14 CFR 25.509(a)(3)(iii)")
    assert r["nlg_peak_abs_N"] == 45_000.0
    assert r["nlg_peak_time_s"] == 1.0
    assert r["nlg_peak_tension_N"] == 30_000.0 and r["nlg_peak_compression_N"] == 45_000.0
    assert r["nlg_limit_ratio"] == pytest.approx(45_000.0 / f_tow, rel=1e-12)   # 0.490
    assert r["within_f_tow"] is True
    assert r["operator_limit_ratio"] == pytest.approx(45_000.0 / 40_000.0, rel=1e-12)
    assert r["within_operator_limit"] is False
    # Spectrum of 0, 30k, -45k, 10k: three half cycles, ranges 30k, 75k, 55k.
    assert r["nlg_cycle_count"] == 1.5
    assert r["nlg_max_cycle_range_N"] == 75_000.0


def test_assess_without_operator_limit_and_empty():
    r = A.assess([0.0, 1.0], [100.0, -50.0], 1e6)
    assert "operator_limit_ratio" not in r
    e = A.assess([], [], 1e6)
    assert math.isnan(e["nlg_limit_ratio"]) and e["nlg_cycle_count"] == 0.0


# ASTM E1049-85 (reapproved 2017), Fig. 6 / X: the rainflow example sequence
# A..I = -2, 1, -3, 5, -1, 3, -4, 4, -2 and its counted cycles, by hand:
#   A-B range 3 half (mean -0.5); B-C range 4 half (mean -1); E-F range 4 full (mean 1);
#   C-D range 8 half (mean 1); D-G range 9 half (mean 0.5); G-H range 8 half (mean 0);
#   H-I range 6 half (mean 1).
# Totals per range (the standard's table): 3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5.
ASTM_SEQUENCE = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
ASTM_CYCLES = {(3.0, -0.5): 0.5, (4.0, -1.0): 0.5, (4.0, 1.0): 1.0, (8.0, 1.0): 0.5,
               (9.0, 0.5): 0.5, (8.0, 0.0): 0.5, (6.0, 1.0): 0.5}
ASTM_RANGE_TOTALS = {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def test_rainflow_astm_example():
    spec = A.load_spectrum(ASTM_SEQUENCE)
    got = {(r, m): c for r, m, c in spec}
    assert got == ASTM_CYCLES                               # exact: small integers and halves
    totals: dict[float, float] = {}
    for r, _, c in spec:
        totals[r] = totals.get(r, 0.0) + c
    assert totals == ASTM_RANGE_TOTALS
    assert [r for r, _, _ in spec] == sorted((r for r, _, _ in spec), reverse=True)


def test_rainflow_scaling_gate_and_bins():
    # Forces in newtons: the same sequence times 1e4 N gives ranges times 1e4 N.
    spec = A.load_spectrum(np.array(ASTM_SEQUENCE, float) * 1e4)
    assert {(r / 1e4, m / 1e4): c for r, m, c in spec} == ASTM_CYCLES
    gated = A.load_spectrum(np.array(ASTM_SEQUENCE, float) * 1e4, min_range_N=5e4)
    assert {r for r, _, _ in gated} == {6e4, 8e4, 9e4}
    binned = A.load_spectrum(np.array(ASTM_SEQUENCE, float) * 1e4, bin_N=5e4)
    # Ranges rounded up to 50 kN or 100 kN; counts preserved in total (4.0 cycles as halves).
    assert {r for r, _, _ in binned} == {5e4, 1e5}
    assert sum(c for _, _, c in binned) == sum(ASTM_CYCLES.values())


def test_spectrum_of_a_sine_counts_its_cycles():
    # 10 periods of a 2 Hz sine of amplitude 1e4 N: 10 full cycles of range 2e4 N
    # (to sampling accuracy: the extrema of 1,000 samples/period lie within 1e-5 relative).
    t = np.linspace(0.0, 5.0, 10_001)
    ft = 1e4 * np.sin(2 * np.pi * 2.0 * t)
    spec = A.load_spectrum(ft, min_range_N=1.0)
    assert sum(c for _, _, c in spec) == pytest.approx(10.0, abs=0.5)   # half cycles at the ends
    assert max(r for r, _, _ in spec) == pytest.approx(2e4, rel=1e-4)


def test_spectrum_text_and_columns():
    spec = A.load_spectrum(ASTM_SEQUENCE)
    text = A.spectrum_csv_text(spec)
    lines = text.strip().splitlines()
    assert lines[0] == "range_N,mean_N,count" and len(lines) == 1 + len(spec)
    cols = A.spectrum_columns(spec)
    assert cols["count"].sum() == 4.0
