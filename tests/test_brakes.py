"""Tests of aeotts_mj/laws/brakes.py: the tug's hydraulic brake and the aircraft's anti-skid target.

The hydraulic brake is checked against the closed forms of its documented law,
τ_h·ṗ = p_cmd − p with |ṗ| ≤ ṗ_max and 0 ≤ p_cmd ≤ p_max, integrated exactly over the
control period: a first-order lag response p_cmd·(1 − e^(−t/τ)) sampled at the period,
a ramp of exactly ṗ_max·T per period while the lag would be faster, saturation at p_max,
and torque = gain × pressure. The anti-skid target is checked against the main tyre's
own steady-state curve (``tire.steady_mu``) maximised on a dense grid here. Every
constant comes from ``preset("paper")``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj.laws import tire
from aeotts_mj.laws.brakes import AntiSkid, HydraulicBrake
from aeotts_mj.core.presets import preset

PARAMS = preset("paper")
BP = PARAMS.brakes
PERIOD = PARAMS.sim.timestep * PARAMS.sim.control_substeps     # the control period the simulator uses
DECAY = math.exp(-PERIOD / BP.tug_time_constant)
DP_MAX = BP.tug_pressure_rate_max * PERIOD                      # largest pressure change in one period
P_RATE_FREE = DP_MAX / (1.0 - DECAY)
"""Largest |p_cmd − p| whose lag step (p_cmd − p)·(1 − e^(−T/τ)) stays within the rate limit."""

# Round-off: each period is a handful of floating-point operations on numbers of order
# 1e7 Pa, and the errors of up to 100 periods add up: 1e-12 relative is ~50 ulps of margin
# and a million times smaller than any modelling error (a wrong τ by 1 % moves p by ~1e-3).
ROUND_OFF_REL = 1e-12


def _reference(p0: float, p_cmd: float, n: int) -> np.ndarray:
    """Closed form of the documented law from p0 under a constant command, at k·T, k = 0..n.

    While |p_cmd − p| > P_RATE_FREE the exact lag step would exceed ṗ_max·T, so p moves by
    exactly ṗ_max·T per period (a ramp); from the first period where it does not, the lag
    is never limited again (its steps shrink geometrically) and
    p(t) = p_cmd − (p_cmd − p_s)·e^(−(t − t_s)/τ).
    """
    p_cmd = min(max(p_cmd, 0.0), BP.tug_pressure_max)
    direction = math.copysign(1.0, p_cmd - p0)
    k_ramp = max(0, math.ceil((abs(p_cmd - p0) - P_RATE_FREE) / DP_MAX))
    out = []
    for k in range(n + 1):
        if k <= k_ramp:
            out.append(p0 + direction * DP_MAX * k)
        else:
            p_s = p0 + direction * DP_MAX * k_ramp
            out.append(p_cmd - (p_cmd - p_s) * math.exp(-(k - k_ramp) * PERIOD / BP.tug_time_constant))
    return np.array(out)


def _response(brake: HydraulicBrake, p_cmd: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    p, torque = [brake.p], [brake.torque]
    for _ in range(n):
        torque.append(brake.step(p_cmd))
        p.append(brake.p)
    return np.array(p), np.array(torque)


def test_lag_response_matches_the_first_order_closed_form():
    # a command small enough that the rate limit never binds: the pure lag
    p_cmd = 0.5 * P_RATE_FREE
    assert p_cmd < BP.tug_pressure_max            # (and no saturation either)
    n = round(5 * BP.tug_time_constant / PERIOD)   # five time constants
    p, torque = _response(HydraulicBrake(BP, PERIOD), p_cmd, n)
    t = np.arange(n + 1) * PERIOD
    ref = p_cmd * (1.0 - np.exp(-t / BP.tug_time_constant))
    np.testing.assert_allclose(p, ref, rtol=ROUND_OFF_REL, atol=ROUND_OFF_REL * p_cmd)
    # torque capacity = G_T · p at every period
    np.testing.assert_allclose(torque, BP.tug_torque_gain * ref, rtol=ROUND_OFF_REL,
                               atol=ROUND_OFF_REL * BP.tug_torque_gain * p_cmd)
    # after 5 τ the lag is within e^-5 (0.7 %) of the command: the time constant is τ, not a multiple
    assert p[-1] == pytest.approx(p_cmd * (1 - math.exp(-5.0)), rel=ROUND_OFF_REL)


def test_full_command_is_rate_limited_then_lags():
    p_max = BP.tug_pressure_max
    n = 40
    p, torque = _response(HydraulicBrake(BP, PERIOD), p_max, n)
    ref = _reference(0.0, p_max, n)
    np.testing.assert_allclose(p, ref, rtol=ROUND_OFF_REL, atol=ROUND_OFF_REL * p_max)
    np.testing.assert_allclose(torque, BP.tug_torque_gain * ref, rtol=ROUND_OFF_REL,
                               atol=ROUND_OFF_REL * BP.tug_torque_gain * p_max)
    # the paper preset's full command starts on the rate limit (the test is not a pure lag)
    assert p[1] == pytest.approx(DP_MAX, rel=ROUND_OFF_REL)
    assert p_max * (1.0 - DECAY) > DP_MAX
    # no step is faster than the limit (round-off margin as above)
    assert np.max(np.diff(p)) <= DP_MAX * (1.0 + ROUND_OFF_REL)


def test_release_is_rate_limited_and_never_negative():
    p_max = BP.tug_pressure_max
    n = 40
    ref = _reference(p_max, 0.0, n)
    for p_cmd in (0.0, -p_max):   # a negative command is clipped to zero pressure
        brake = HydraulicBrake(BP, PERIOD)
        brake.p = p_max
        p, _ = _response(brake, p_cmd, n)
        np.testing.assert_allclose(p, ref, rtol=ROUND_OFF_REL, atol=ROUND_OFF_REL * p_max)
        assert np.min(p) >= 0.0
        assert np.min(np.diff(p)) >= -DP_MAX * (1.0 + ROUND_OFF_REL)


def test_saturation_at_the_maximum_pressure():
    p_max = BP.tug_pressure_max
    n = round(1.0 / PERIOD)          # one second: 20 time constants
    p_full, t_full = _response(HydraulicBrake(BP, PERIOD), p_max, n)
    p_over, t_over = _response(HydraulicBrake(BP, PERIOD), 3.0 * p_max, n)
    # a command above p_max is exactly a command of p_max
    np.testing.assert_array_equal(p_over, p_full)
    np.testing.assert_array_equal(t_over, t_full)
    # a lag from below never overshoots (exactly: p_cmd + (p − p_cmd)·d < p_cmd for p < p_cmd)
    assert np.max(p_over) <= p_max
    # after 1 s the lag residual is below e^-15 of p_max (the ramp takes 5 of the 100 periods):
    # 1e-6 relative is far above it and far below a wrong limit
    assert p_over[-1] == pytest.approx(p_max, rel=1e-6)
    assert t_over[-1] == pytest.approx(BP.tug_torque_gain * p_max, rel=1e-6)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_is_refused_and_leaves_the_state(bad):
    brake = HydraulicBrake(BP, PERIOD)
    brake.step(0.5 * P_RATE_FREE)
    p_before = brake.p
    with pytest.raises(FloatingPointError, match="non-finite"):
        brake.step(bad)
    assert brake.p == p_before


# ------------------------------------------------------------------ anti-skid
MAIN = PARAMS.main_tire
RAMP = BP.aircraft_ramp_time
V0 = PARAMS.sim.initial_speed
F_N = 5.0e5                                   # a main-gear load of the paper's order [N]
WET_SCALE = tire.wheel_scales(PARAMS, True, V0)[2]


def _grid_peak(v: float, scale: float) -> tuple[float, float]:
    """(λ*, μ*) of the main tyre's steady curve: its first local maximum (the end of the
    stable branch, as brakes.py documents), on a uniform grid of 20001 slips."""
    lam = np.linspace(0.0, 1.0, 20001)
    mu = np.asarray(tire.steady_mu(lam, v, MAIN, scale))
    falling = np.nonzero(np.diff(mu) < 0)[0]
    j = int(falling[0]) if falling.size else lam.size - 1
    return float(lam[j]), float(mu[j])


@pytest.fixture(scope="module")
def antiskid():
    return AntiSkid(BP, MAIN)


def test_no_braking_before_onset_or_without_load(antiskid):
    assert antiskid.target_slip(-1e-6, V0, F_N, 1.0) == 0.0
    assert antiskid.target_slip(-RAMP, V0, F_N, 1.0) == 0.0
    assert antiskid.target_slip(0.5 * RAMP, V0, 0.0, 1.0) == 0.0     # wheel in the air
    assert antiskid.target_slip(2.0 * RAMP, V0, -1.0, 1.0) == 0.0
    assert antiskid.target_slip(0.0, V0, F_N, 1.0) == 0.0              # the ramp starts from zero force


@pytest.mark.parametrize("scale", [1.0, WET_SCALE], ids=["dry", "wet"])
@pytest.mark.parametrize("v", [V0, 0.5 * V0, 1.0])
def test_after_the_ramp_the_slip_of_peak_friction_is_held(antiskid, v, scale):
    lam_grid, mu_grid = _grid_peak(v, scale)
    for t in (RAMP, 1.5 * RAMP, 10.0 * RAMP):
        lam = antiskid.target_slip(t, v, F_N, scale)
        # the grid spacing is 5e-5 and λ* comes from a table interpolated in speed and scale
        # (tire.peak; measured within 4e-5 of the grid): 2e-4 is four grid cells, and three
        # orders below the peak's own location (0.12 - 0.32)
        assert lam == pytest.approx(lam_grid, abs=2e-4), t
        # near a maximum μ is flat (measured 1e-9): the grid's own error is ½·μ''·h² ~ 1e-7,
        # so 1e-6 relative; a target off the peak by 0.02 in slip costs more than 1e-3
        assert float(tire.steady_mu(lam, v, MAIN, scale)) == pytest.approx(mu_grid, rel=1e-6), t


@pytest.mark.parametrize("scale", [1.0, WET_SCALE], ids=["dry", "wet"])
def test_during_the_ramp_the_force_demand_rises_linearly_to_the_peak(antiskid, scale):
    v = V0
    _, mu_grid = _grid_peak(v, scale)
    fractions = np.linspace(0.05, 0.95, 10)
    lams = []
    for r in fractions:
        lam = antiskid.target_slip(r * RAMP, v, F_N, scale)
        lams.append(lam)
        # the steady force at the target slip is r·μ*·F_N: the inverse solves μ to 1e-13 and the
        # grid maximum is within ~1e-7 of the true one (measured 1.4e-9 in all): 1e-6 relative.
        # A ramp of the wrong shape or length is off by percent
        mu = float(tire.steady_mu(lam, v, MAIN, scale))
        assert mu == pytest.approx(r * mu_grid, rel=1e-6), r
    # on the stable branch: increasing with time, below the slip of peak friction
    assert np.all(np.diff(lams) > 0.0)
    lam_peak = antiskid.target_slip(RAMP, v, F_N, scale)
    assert lams[-1] < lam_peak


def test_ramp_target_does_not_depend_on_the_load(antiskid):
    """F_ref = r·μ*·F_N: the demand scales with the load, so the slip does not."""
    t = 0.5 * RAMP
    lam_a = antiskid.target_slip(t, V0, F_N, 1.0)
    lam_b = antiskid.target_slip(t, V0, 0.2 * F_N, 1.0)
    # the inverse stops at |Δμ| ≤ 1e-13; halfway up the curve dμ/dλ is of order 10, so the
    # two slips agree to ~1e-14; 1e-9 leaves margin for the solver's iteration path
    assert lam_a == pytest.approx(lam_b, abs=1e-9)
    assert lam_a > 0.0
