"""The presets beside the paper's: the physically sourced 737-800 (validation, sourced values, statics against the paper's) and the paper-model preset."""

from __future__ import annotations

import dataclasses
import math

import pytest

from aeotts_mj.apps import comparison
from aeotts_mj.core import presets
from aeotts_mj.core.params import G, validate
from aeotts_mj.core.presets import preset


@pytest.fixture(scope="module")
def b737():
    return presets.b737_800()


def test_validates_and_keeps_the_tug(b737, paper):
    assert validate(b737) is b737
    # Only the aircraft and the main tyre patch change; everything of the tug is the paper's.
    for group in ("tug", "puhs", "tug_tire", "brakes", "sensors", "estimator", "control", "sim", "runway",
                  "wet", "gear"):
        assert getattr(b737, group) == getattr(paper, group), group


def test_values_are_the_sources(b737):
    a = b737.aircraft
    # Unit conversions are exact definitions; the sourced figures are rounded as the ACAP prints
    # them (whole pounds, whole inches), so the comparisons are to the rounding of the source.
    assert presets.MAX_TAXI_MASS == pytest.approx(79_242.0, abs=1.0)          # 174,700 lb
    assert a.mass + b737.gear.nlg_unsprung_mass + b737.gear.mlg_unsprung_mass == pytest.approx(
        presets.MAX_TAXI_MASS, rel=1e-12)
    assert a.cg_to_nose_wheel + a.cg_to_main_wheel == pytest.approx(15.60, abs=0.005)   # 51 ft 2 in
    assert presets.MAIN_GEAR_TRACK == pytest.approx(5.72, abs=0.005)                  # 18 ft 9 in
    assert a.cg_height == 2.5                                                           # unsourced
    # 46.64 % of the weight per main-gear leg [ACAP §7]: 6.72 % on the nose gear, m3 included
    nose = (a.mass * a.cg_to_main_wheel / (a.cg_to_nose_wheel + a.cg_to_main_wheel) + b737.gear.nlg_unsprung_mass)
    assert nose / presets.MAX_TAXI_MASS == pytest.approx(1 - 2 * 0.4664, rel=1e-12)
    assert a.nose_wheel_radius == pytest.approx(0.343, abs=0.001)                      # 27 in tyre
    assert presets.MAIN_TIRE_FREE_RADIUS == pytest.approx(0.565, abs=0.001)           # 44.5 in tyre
    assert presets.MAIN_TIRE_PRESSURE == pytest.approx(1.41e6, rel=0.005)             # 205 psi
    # Pitch inertia: R_y = 0.38 on L = 39.47 m; within 10 % of the paper's 4.7e6 kg m^2
    # (an independent check that the estimate is of the right size).
    assert a.pitch_inertia == pytest.approx(presets.MAX_TAXI_MASS * (0.38 * 39.47 / 2) ** 2, rel=1e-4)
    assert a.pitch_inertia == pytest.approx(4.7e6, rel=0.10)
    for name in presets.SOURCES:
        group, field = name.split(".")
        assert hasattr(getattr(b737, group), field), name


def test_main_tyre_patch_is_rederived(b737):
    # The patch length and kappa constants are rounded to 3 decimals: re-derive them and
    # require agreement to that rounding (0.5e-3 m, 0.5e-3 1/m plus fit_kappa's xatol).
    from aeotts_mj.engines import model
    from aeotts_mj.laws import tire
    w_main = model.statics(b737).main_gear
    area = w_main / 4 / b737.main_tire.inflation_pressure
    L = math.sqrt(area / presets.FOOTPRINT_SHAPE)
    assert L == pytest.approx(presets.B737_MAIN_TIRE_CONTACT_LENGTH, abs=5e-4)
    k = tire.fit_kappa(dataclasses.replace(b737.main_tire, kappa=1.0))
    assert k == pytest.approx(presets.B737_MAIN_TIRE_KAPPA, abs=1e-3)


def test_static_loads_against_the_paper(b737, paper):
    sp, sb = comparison.static_summary(paper), comparison.static_summary(b737)
    # Heavier aircraft, more nose load (6.72 % of 79 t against 1/16 of the paper's 60 t sprung
    # mass plus m3): hand value 0.0672 * 79,242 kg * 9.81 = 52.24 kN.
    assert sb["nose_gear_static_N"] == pytest.approx(52.24e3, rel=1e-3)
    assert sb["nose_load_fraction"] == pytest.approx(0.0672, rel=1e-9)
    assert sb["nose_gear_static_N"] > sp["nose_gear_static_N"]
    assert sb["main_gear_static_N"] > sp["main_gear_static_N"]
    assert sb["nose_gear_static_N"] + sb["main_gear_static_N"] == pytest.approx(presets.MAX_TAXI_MASS * G, rel=1e-12)
    # Braking load transfer onto the nose gear per unit weight and g: h2/(l4+l5) =
    # 2.5/15.6 = 0.160 against 10/16 = 0.625, ratio 0.256 ("about a quarter"); in newtons per
    # m/s^2 the 27 % heavier aircraft makes it 0.33.
    ratio = sb["load_transfer_per_g_fraction"] / sp["load_transfer_per_g_fraction"]
    assert ratio == pytest.approx(0.2565, abs=0.001)
    assert comparison.braking_load_transfer(b737, 1.0) / comparison.braking_load_transfer(paper, 1.0) == pytest.approx(
        0.328, abs=0.002)
    # F_TOW follows the weight (both in band (iii)).
    assert sb["f_tow_N"] / sp["f_tow_N"] == pytest.approx(presets.MAX_TAXI_MASS / 62_400.0, rel=1e-12)


def test_cg_height_back_solve_is_the_moment_balance():
    # Hand numbers: W = 1,000 kN braking at 10 ft/s^2 with h = 2.86 m on a 15.6 m wheelbase
    # moves 1e6 * (3.048/9.81) * 2.86/15.6 = 56,962 N onto the nose gear; the back-solve must
    # return 2.86 m to the rounding of that hand value (1 N in 57 kN: 2e-5).
    assert presets.ACAP_BRAKING_DECEL == pytest.approx(3.048, abs=1e-12)
    h = presets.cg_height_from_braked_nose_load(1e6, 60e3, 60e3 + 56_962.0, 15.6)
    assert h == pytest.approx(2.86, rel=2e-5)


@pytest.mark.slow
def test_compare_runs_and_the_transfer_is_smaller(b737, paper):
    cmp = comparison.compare(paper, b737, controllers=("none",))
    rp, rb = cmp["paper"]["runs"]["none"], cmp["b737-800"]["runs"]["none"]
    assert "error" not in rp and "error" not in rb
    # The simulated mean rise of the nose-gear load per m/s^2 of mean deceleration lies within
    # 20 % of each preset's closed form (measured: paper -5 %, b737-800 +15 %: the closed form
    # leaves out the unsprung masses and the towing force's moment; the mean includes the pitch
    # transient).
    for r, p in ((rp, paper), (rb, b737)):
        assert r["nose_load_transfer_per_mps2_N"] == pytest.approx(comparison.braking_load_transfer(p, 1.0), rel=0.2)
    # Per unit weight the simulated transfer is a quarter to two fifths of the paper's (measured 0.31,
    # closed form 0.26), and the aircraft pitches less than half as much.
    assert 0.2 < cmp["ratios"]["simulated_transfer_per_weight_none"] < 0.4
    assert rb["aircraft_pitch_max_deg"] < 0.6 * rp["aircraft_pitch_max_deg"]
    text = comparison.compare_markdown(cmp)
    assert "CG height" in text and "| none: peak NLG force (kN) |" in text


# ------------------------------------------------------------ paper-model
def test_paper_model_is_the_paper_with_eq6_split_and_no_feedback(paper):
    pm = presets.paper_model()
    assert preset("paper-model") == pm
    for group in ("aircraft", "gear", "puhs", "tug_tire", "main_tire", "brakes", "sensors", "estimator", "sim",
                  "runway", "wet"):
        assert getattr(pm, group) == getattr(paper, group), group
    assert pm.control == dataclasses.replace(paper.control, ft_correction=False)
    assert pm.tug == dataclasses.replace(paper.tug, **presets.PAPER_LOAD_SPLIT["tug"])
    # the seat moves, the axles do not: l2 + l3 = lr
    assert pm.tug.cg_to_nose_wheel + pm.tug.nose_wheel_to_rear_axle == pytest.approx(paper.tug.cg_to_rear_axle)


def test_paper_model_split_is_eq6(paper):
    """Eq. 6: the nose-gear load goes lr/(l1 + lr) to the front axle, as if the seat sat at
    the tug CG; with the seat 5 cm behind the CG the lever rule is within 5/4 % of that."""
    from aeotts_mj.engines import model
    pm = presets.paper_model()
    st, st0 = model.statics(pm), model.statics(paper)
    t = pm.tug
    l1, lr = t.cg_to_front_axle, t.cg_to_rear_axle
    eq6_front = st.puhs * lr / (l1 + lr) + (st.tug_front + st.tug_rear - st.puhs) * lr / (l1 + lr)
    # the tug's own weight splits lr/(l1+lr) too; 0.05 m of 4 m moves 1.25 % of the nose load
    assert st.tug_front == pytest.approx(eq6_front, rel=0.0125 * st.puhs / st.tug_front + 1e-9)
    assert st.tug_rear < 0.6 * st0.tug_rear          # measured 21.5 kN against 41.4 kN


def test_presets_choose_the_feedback(paper):
    from aeotts_mj.control import controllers as control, tune
    period = paper.sim.timestep * paper.sim.control_substeps
    assert control.FollowUpController("opt-fuzzy", paper, period, gains=tune.gains_for(paper)).correction is not None
    assert control.FollowUpController("opt-fuzzy", presets.paper_model(), period,
                                      gains=tune.gains_for(presets.paper_model())).correction is None
    # the explicit argument still wins over the parameter
    assert control.FollowUpController("opt-fuzzy", presets.paper_model(), period,
                                      gains=tune.gains_for(presets.paper_model()), ft_correction=True).correction


def test_study_headline_is_the_paper_model_preset(paper):
    from aeotts_mj.core import params as P
    from aeotts_mj.apps import study
    head = next(v for v in study.VARIANTS if v.name == study.HEADLINE)
    assert P.apply_overrides(paper, head.overrides) == presets.paper_model()
    # every variant states its split and feedback, so it means the same on any base preset
    for v in study.VARIANTS:
        assert {"cg_to_nose_wheel", "nose_wheel_to_rear_axle"} <= set(v.overrides["tug"])
        assert isinstance(v.overrides["control"]["ft_correction"], bool)
