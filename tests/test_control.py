"""Tests of aeotts_mj/control/controllers.py: required force, distributions, target slip, slip loops, ranking.

The pure parts (QP, constraints, average split, inverse round trip, anti-windup, the
loops on the tuning rig, the towing-force correction) are checked in milliseconds. The
whole-run tests share one set of braking cases per module (the real estimator, seed 1):
the standard condition for all four controllers, one run without the towing-force
correction, and the paper's load split (three runs). Every tolerance says why it has its
size.
"""

from __future__ import annotations

import math
import random
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from aeotts_mj.control import controllers as C
from aeotts_mj.core import params as P
from aeotts_mj.laws import tire as T
from aeotts_mj.control import tune
from aeotts_mj.core.presets import load_params, preset

PARAMS = P.apply_overrides(preset(), {"sensing": {"model": "oracle"}})   # the paper's oracle sensing
CP = PARAMS.control
TP = PARAMS.tug_tire
PERIOD = PARAMS.sim.timestep * PARAMS.sim.control_substeps
RNG_SEED = 20261213

PAPER_SPLIT = {"tug": {"cg_to_nose_wheel": 0.05, "nose_wheel_to_rear_axle": 3.45}}
"""The PUHS seat 5 cm behind the tug CG: the nose-gear load then goes 3.45/4 to the front
axle, the split of the paper's Eq. 6 (static rear axle 21.5 kN against 41.4 kN with the
printed geometry, docs/model.md §10)."""


# ====================================================================== distribution
def _random_case(rng: random.Random):
    F_N1 = rng.uniform(1e3, 3e5)
    F_N2 = rng.uniform(1e3, 3e5)
    mu1 = rng.uniform(0.2, 1.1)
    mu2 = rng.uniform(0.2, 1.1)                 # split-μ cases make the constraints bind
    F1_max, F2_max = 0.95 * mu1 * F_N1, 0.95 * mu2 * F_N2
    F_tol = rng.uniform(0.0, 1.3) * (F1_max + F2_max)   # about a fifth of them infeasible
    return F_tol, F_N1, F_N2, F1_max, F2_max


def _scipy_reference(F_tol, F_N1, F_N2, F1_max, F2_max):
    """The same problem solved independently: LP for the largest feasible total, then SLSQP."""
    # stage 1: maximise F1 + F2 s.t. F1 + F2 <= F_tol, bounds, F2·F_N1 − F1·F_N2 <= 0
    lp = linprog(c=[-1.0, -1.0], A_ub=[[1.0, 1.0], [-F_N2, F_N1]], b_ub=[F_tol, 0.0],
                 bounds=[(0.0, F1_max), (0.0, F2_max)], method="highs")
    assert lp.status == 0
    T_star = -lp.fun
    z = F_tol / (F_N1 + F_N2)
    a, b = z * F_N1, z * F_N2
    scale = max(F_tol, 1.0)
    cons = [{"type": "eq", "fun": lambda x: (x[0] + x[1]) - T_star / scale},
            {"type": "ineq", "fun": lambda x: (x[0] * F_N2 - x[1] * F_N1) / (F_N1 + F_N2)}]
    x0 = np.array([min(T_star, F1_max), max(T_star - min(T_star, F1_max), 0.0)]) / scale
    res = minimize(lambda x: (x[0] - a / scale) ** 2 + (x[1] - b / scale) ** 2, x0,
                   jac=lambda x: 2.0 * np.array([x[0] - a / scale, x[1] - b / scale]),
                   bounds=[(0.0, F1_max / scale), (0.0, F2_max / scale)], constraints=cons,
                   method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    assert res.success, res.message
    return res.x * scale


def test_optimized_distribution_matches_scipy_on_random_cases():
    rng = random.Random(RNG_SEED)
    n_bound = 0
    for _ in range(300):
        case = _random_case(rng)
        F1, F2 = C.distribute_optimized(*case)
        ref = _scipy_reference(*case)
        # 1e-6 of the demand: SLSQP's own accuracy on this scaling (observed ≤ 1e-8); a wrong
        # clip (e.g. the ordering bound ignored) moves the answer by percent
        assert F1 == pytest.approx(ref[0], abs=1e-6 * case[0] + 1e-6)
        assert F2 == pytest.approx(ref[1], abs=1e-6 * case[0] + 1e-6)
        F_tol, F_N1, F_N2 = case[:3]
        z = F_tol / (F_N1 + F_N2)
        n_bound += abs(F1 - z * F_N1) > 1e-6 * F_tol
    assert n_bound > 50          # the cases really exercise the constraints, not only the ideal point


def test_optimized_distribution_constraints_hold():
    rng = random.Random(RNG_SEED + 1)
    for _ in range(2000):
        F_tol, F_N1, F_N2, F1_max, F2_max = _random_case(rng)
        F1, F2 = C.distribute_optimized(F_tol, F_N1, F_N2, F1_max, F2_max)
        tol = 1e-9 * max(F_tol, 1.0)             # rounding of a few float operations
        assert -tol <= F1 <= F1_max + tol and -tol <= F2 <= F2_max + tol      # adhesion limits
        assert F1 * F_N2 >= F2 * F_N1 - tol * (F_N1 + F_N2)                   # front locks first
        t_max = F1_max + min(F2_max, F1_max * F_N2 / F_N1)
        assert F1 + F2 == pytest.approx(min(F_tol, t_max), abs=tol)          # as much as adhesion allows
        z = F_tol / (F_N1 + F_N2)
        if z * F_N1 <= F1_max and z * F_N2 <= F2_max:                        # ideal point feasible:
            assert F1 == pytest.approx(z * F_N1, abs=tol)                    # it is the answer
            assert F2 == pytest.approx(z * F_N2, abs=tol)


def test_optimized_distribution_edge_cases():
    assert C.distribute_optimized(0.0, 1e5, 5e4, 8e4, 4e4) == (0.0, 0.0)           # no demand
    assert C.distribute_optimized(-5.0, 1e5, 5e4, 8e4, 4e4) == (0.0, 0.0)          # negative demand
    assert C.distribute_optimized(1e4, 0.0, 5e4, 0.0, 4e4) == (0.0, 0.0)           # unloaded front: rear may not lead
    F1, F2 = C.distribute_optimized(3e4, 1e5, 0.0, 8e4, 0.0)                       # rear wheel in the air
    assert (F1, F2) == (3e4, 0.0)
    F1, F2 = C.distribute_optimized(1e6, 1e5, 5e4, 8e4, 4e4)                       # beyond adhesion
    assert F1 == pytest.approx(8e4) and F2 == pytest.approx(4e4)


def test_average_split_exact():
    rng = random.Random(RNG_SEED + 2)
    for _ in range(100):
        F = rng.uniform(0.0, 2e5)
        assert C.distribute_average(F) == (0.5 * F, 0.5 * F)     # exact in binary floating point


# ======================================================================== required force
def test_required_force_equal_accelerations():
    m1, m2 = P.longitudinal_masses(PARAMS)
    F3 = 4.0e5
    F_tol = C.required_force(F3, m1, m2)
    # with F1 + F2 = F_tol both bodies decelerate alike when Ft = 0 (exact up to rounding)
    assert F_tol / m1 == pytest.approx(F3 / m2, rel=1e-14)
    assert C.required_force(-1e3, m1, m2) == 0.0                 # a tug cannot push
    assert C.required_force(F3, m1, m2, 5e3) == pytest.approx(F_tol + 5e3, rel=1e-14)


def test_ft_correction_pid_parts():
    corr = C.FtCorrection(PERIOD, k_p=0.5, k_i=2.0, k_d=0.1, rate_filter=CP.ft_rate_filter,
                          integral_limit=CP.ft_integral_limit)
    # constant Ft: P part at once, the integral grows k_i·Ft·T per step, the rate filter decays to 0
    outs = [corr.step(1000.0, 5e4) for _ in range(200)]
    assert outs[0] == pytest.approx(0.5 * 1000.0 + 2.0 * 1000.0 * PERIOD, rel=1e-12)
    assert outs[-1] == pytest.approx(0.5 * 1000.0 + 2.0 * 1000.0 * PERIOD * 200, rel=1e-9)
    # anti-windup: the integral stops at ±integral_limit (control.ft_integral_limit, 30 kN)
    corr.reset()
    for _ in range(100):                                         # 2 kN a step: the limit after 15 steps
        corr.step(1e5, 5e4)
    assert corr.integral == CP.ft_integral_limit
    # and does not integrate further into a demand already clipped at zero
    corr.reset()
    for _ in range(1000):                                        # F̂t = −50 kN on a 1 kN demand: clipped at 0
        corr.step(-5e4, 1e3)
    assert corr.integral == 0.0
    # rate: a ramp of Ft of 1e5 N/s gives k_d·1e5 after the 20 ms filter has settled
    corr = C.FtCorrection(PERIOD, k_p=0.0, k_i=0.0, k_d=0.1, rate_filter=CP.ft_rate_filter,
                          integral_limit=CP.ft_integral_limit)
    for k in range(100):
        out = corr.step(1e5 * k * PERIOD, 5e4)
    assert out == pytest.approx(0.1 * 1e5, rel=1e-6)             # e^(−100·0.5) of start-up left


# ============================================================================ target slip
def test_target_slip_round_trips_through_the_forward_tyre_model():
    rng = random.Random(RNG_SEED + 3)
    for _ in range(300):
        v = rng.uniform(0.5, 12.0)
        scale = rng.choice([1.0, rng.uniform(0.5, 1.0)])
        F_n = rng.uniform(2e4, 3e5)
        lam_pk, mu_pk = T.peak(v, TP, scale)
        F = rng.uniform(0.0, 0.999) * mu_pk * F_n
        lam, sat = C.target_slip(F, F_n, v, TP, scale)
        assert not sat and 0.0 <= lam <= lam_pk
        # inverse_slip's own tolerance is 1e-13 in μ; 1e-9 of F_n leaves room for the curve's rounding
        assert F_n * float(T.steady_mu_lumped(lam, v, TP, scale)) == pytest.approx(F, abs=1e-9 * F_n)
    lam_pk, mu_pk = T.peak(8.0, TP, 1.0)
    lam, sat = C.target_slip(1.2 * mu_pk * 1e5, 1e5, 8.0, TP, 1.0)      # above the peak: λ*
    assert sat and lam == pytest.approx(lam_pk, rel=1e-12)


def test_measured_slip_low_speed_guard():
    R = PARAMS.tug.wheel_radius
    v_floor = CP.slip_speed_floor
    assert C.measured_slip(10.0, 9.0 / R, R, v_floor) == pytest.approx(0.1, rel=1e-12)
    assert C.measured_slip(0.0, 0.0, R, v_floor) == 0.0                      # standstill: finite
    assert C.measured_slip(0.3, 0.0, R, v_floor) == pytest.approx(0.3 / v_floor)


# ================================================================================ loops
def test_anti_windup_bounds_the_integrator():
    p_max = PARAMS.brakes.tug_pressure_max
    pid = C.SlipPID(PERIOD, p_max)
    g = tune.load_gains()
    for _ in range(1000):                                        # 10 s of an error the brake cannot meet
        u = pid.step(0.2, 0.0, g["kp"], g["ki"], 0.0)
        assert 0.0 <= u <= p_max
    assert 0.0 <= pid.I <= p_max
    # conditional integration: Kp·0.2 alone saturates the output from the first step, so the
    # integrator never moved (with the clamp alone it would sit at p_max) and a small error
    # gets a small pressure at once
    assert pid.I == 0.0
    assert pid.step(1e-3, 0.0, g["kp"], g["ki"], 0.0) < 0.1 * p_max
    for _ in range(1000):
        pid.step(0.2, 0.0, g["kp"], g["ki"], 0.0)
    # without anti-windup the integrator would hold Ki·e·t = 4.5e10 Pa; here it leaves the limit
    # as soon as the error turns: within two periods of a negative error the output is below p_max
    outs = [pid.step(-0.01, 0.0, g["kp"], g["ki"], 0.0) for _ in range(2)]
    assert outs[-1] < p_max
    I_before = pid.I
    for _ in range(1000):                                        # the lower limit: frozen, not wound down
        u = pid.step(-0.5, 0.0, g["kp"], g["ki"], 0.0)
        assert u == 0.0
    assert 0.0 <= pid.I <= I_before


def _rig_response(loop):
    rig, tp = tune.rig_from_params(PARAMS)
    loop.pid.I = tune.operating_point(rig, tp)[3] / PARAMS.brakes.tug_torque_gain   # bumpless start
    _, lams, _ = tune.simulate_rig(PARAMS, lambda ref, lam: loop.step(ref, lam, rig.F_n), observe=1.0)
    return np.asarray(lams) - lams[0]


@pytest.mark.parametrize("kind", ["pi", "fuzzy"])
def test_slip_loops_settle_on_the_tuning_rig(kind):
    g = tune.load_gains()
    d = _rig_response(C.slip_loop(kind, PARAMS, PERIOD, g))
    # the reference stepped by ZN_STEP: the slip must reach it (integral action) and stop moving
    assert d[-1] == pytest.approx(tune.ZN_STEP, rel=1e-6)        # settled to rounding of the tyre solve
    assert np.ptp(d[50:]) < 1e-6                                  # no oscillation left after 0.5 s


def test_zn_pid_set_oscillates_on_the_rig():
    """Why the fuzzy PID's base is the ZN PI set with Kd0 = Kp0·Tu/8 (control.fuzzy_kd_td)."""
    g = tune.load_gains()
    loop = C.WheelSlipLoop(PERIOD, PARAMS.brakes.tug_pressure_max, (g["kp_pid"], g["ki_pid"], g["kd_pid"]),
                           filter_tau=CP.slip_filter_tau)
    d = _rig_response(loop)
    assert np.ptp(d[50:]) > 2.0 * tune.ZN_STEP                    # measured ≈ 10·ZN_STEP peak to peak


# =========================================================================== controllers
def test_make_controller_names():
    assert tune.make_tuned_controller("none", PARAMS, PERIOD).name == "none"
    for name in ("avg-pi", "avg-fuzzy", "opt-fuzzy"):
        ctl = tune.make_tuned_controller(name, PARAMS, PERIOD)
        assert ctl.name == name
        assert ctl.optimized == (name == "opt-fuzzy")
        assert (ctl.loops[0].surface is None) == (name == "avg-pi")
    with pytest.raises(P.ParamError) as exc:
        tune.make_tuned_controller("bang-bang", PARAMS, PERIOD)
    msg = str(exc.value)
    assert "\n" not in msg and "bang-bang" in msg and "opt-fuzzy" in msg


def _ci(t=1.0, v=8.0, F3=3e5, Ft=0.0, loads=(1.9e5, 1.2e5, 4e5), slip=(0.01, 0.01)):
    R = PARAMS.tug.wheel_radius
    est = SimpleNamespace(Ft=Ft, v1=v, v2=v, x1=0.0, x2=0.0, F1=0.0, F2=0.0, F3=F3, a2=-5.0)
    from aeotts_mj.control.interface import Measurements, Oracle
    return Measurements(t=t, t_onset=0.5, estimate=est,
                        omega_meas=(v * (1 - slip[0]) / R, v * (1 - slip[1]) / R, v / 0.56),
                        brake_pressure_Pa=(0.0, 0.0), brake_torque_Nm=(0.0, 0.0), speed_meas=v,
                        oracle=Oracle(loads, (1.0, 1.0, 1.0)))


def _step(ctl, m):
    """(p_front, p_rear, info) of one step through the public interface: info holds the
    command's diagnostics and the controller's ``detail`` (its distributed forces)."""
    cmd = ctl.step(m)
    d = cmd.diagnostics
    return cmd.front_Pa, cmd.rear_Pa, {"required_force": d["required_force_N"],
                                       "slip_targets": (d["slip_target_front"], d["slip_target_rear"]),
                                       "forces": ctl.detail["forces"]}


@pytest.mark.parametrize("name", ["avg-pi", "avg-fuzzy", "opt-fuzzy"])
def test_controller_step_reads_only_ci(name):
    ctl = tune.make_tuned_controller(name, PARAMS, PERIOD)
    p1, p2, info = _step(ctl, _ci(t=0.2))                          # before the pilot brakes: nothing
    assert (p1, p2) == (0.0, 0.0) and info["required_force"] == 0.0
    m1, m2 = P.longitudinal_masses(PARAMS)
    p1, p2, info = _step(ctl, _ci())
    assert info["required_force"] == pytest.approx(m1 * 3e5 / m2, rel=1e-12)      # Ft = 0: no correction
    assert sum(info["forces"]) == pytest.approx(info["required_force"], rel=1e-12)
    if name == "opt-fuzzy":                                      # ideal split: equal slip targets
        assert info["forces"][0] / 1.9e5 == pytest.approx(info["forces"][1] / 1.2e5, rel=1e-12)
        assert info["slip_targets"][0] == pytest.approx(info["slip_targets"][1], rel=1e-9)
    else:
        assert info["forces"][0] == info["forces"][1]
    for p in (p1, p2):
        assert 0.0 <= p <= PARAMS.brakes.tug_pressure_max
    # low speed: the command is the holding torque of the demanded force, p = F·R1/G_T
    ctl.reset()
    p1, p2, info = _step(ctl, _ci(v=1.0))
    k = PARAMS.tug.wheel_radius / PARAMS.brakes.tug_torque_gain
    assert p1 == pytest.approx(info["forces"][0] * k, rel=1e-12)
    assert p2 == pytest.approx(info["forces"][1] * k, rel=1e-12)


def test_control_params_reach_the_controller(tmp_path):
    """Every [control] field of a TOML override ends up where the controller uses it."""
    f = tmp_path / "control.toml"
    f.write_text("[control]\nft_correction_gain = 0.25\nft_integral_gain = 2\nft_integral_limit = 1e4\n"
                 "ft_rate_gain = 0.1\nft_rate_filter = 0.05\nadhesion_margin = 0.9\nslip_speed_floor = 1.0\n"
                 "slip_control_min_speed = 4.0\nslip_filter_tau = 0.0\nfuzzy_kd_td = 0.25\n"
                 "fuzzy_load_scale_max = 3\nfuzzy_e_max = 0.1\nfuzzy_ec_max = 4.0\nfuzzy_qp = 0.1\n"
                 "fuzzy_qi = 0.2\nfuzzy_qd = 0.3\nfriction_probe_share = 0.6\n")
    p = load_params(f)
    g = tune.load_gains()
    ctl = C.FollowUpController("opt-fuzzy", p, PERIOD, gains=g)
    corr = ctl.correction
    assert (corr.k_p, corr.k_i, corr.k_d, corr.limit) == (0.25, 2.0, 0.1, 1e4)
    assert corr.alpha == 1.0 - math.exp(-PERIOD / 0.05)
    assert (ctl.margin, ctl.v_lo, ctl.v_hi, ctl.probe_share) == (0.9, 1.0, 4.0, 0.6)
    kp, ki = g["kp"], g["ki"]
    kd = kp * 0.25 * g["ultimate_period_s"]
    for lp in ctl.loops:
        assert lp.alpha == 1.0                                   # slip_filter_tau = 0: no filter
        assert lp.k0 == (kp, ki, kd)
        assert lp.q == (0.1 * kp, 0.2 * ki, 0.3 * kd)
        assert (lp.Ke, lp.Kec, lp.load_max) == (3.0 / 0.1, 3.0 / 4.0, 3.0)
        assert lp.load_ref == g["experiment"]["normal_load_N"]
    # the schedule off: no load reference; the preset's controller has the preset's constants
    off = C.FollowUpController("avg-fuzzy", P.set_dotted(PARAMS, "control.fuzzy_load_schedule", False), PERIOD,
                               gains=tune.gains_for(PARAMS))
    assert all(lp.load_ref == 0.0 for lp in off.loops)
    ref = C.FollowUpController("opt-fuzzy", PARAMS, PERIOD, gains=tune.gains_for(PARAMS))
    # ft_correction_gain = 0 (the preset) removes only k_p: the integral and rate terms stay
    assert (ref.correction.k_p, ref.correction.k_i, ref.correction.k_d) == (0.0, 3.0, 0.15)
    assert (ref.margin, ref.v_lo, ref.v_hi) == (0.95, 1.5, 3.0)
    assert C.FollowUpController("opt-fuzzy", PARAMS, PERIOD, gains=tune.gains_for(PARAMS), ft_correction=False).correction is None


def test_control_override_changes_a_run(tmp_path, standard_runs):
    """A [control] override in a TOML file reaches a whole run through the CLI's loader."""
    from aeotts_mj.loop import simulation as sim
    f = tmp_path / "handover.toml"
    f.write_text("[control]\nslip_control_min_speed = 6.0\n")
    p = load_params(f)
    assert p.control.slip_control_min_speed == 6.0
    m = sim.Simulation(p, "standard", "opt-fuzzy", seed=1).run().metrics()
    ref = standard_runs["opt-fuzzy"].metrics()
    assert m["stopped"]
    # the hand-over to the holding torque starts at 6 m/s instead of 3 m/s: a different run
    # (measured: peak 7.18 kN against 3.16 kN, RMS 2.86 against 1.37 kN, seed 1)
    assert m["peak_nlg_force_N"] != ref["peak_nlg_force_N"]
    assert m["braking_distance_m"] != ref["braking_distance_m"]
    f.write_text("[control]\nslip_control_min_speed = 1.0\n")       # below slip_speed_floor = 1.5
    with pytest.raises(P.ParamError) as exc:
        load_params(f)
    msg = str(exc.value)
    assert "\n" not in msg and "control.slip_control_min_speed" in msg and "control.slip_speed_floor" in msg


def test_controller_step_cost():
    cost = C.measure_step_cost("opt-fuzzy", PARAMS, calls=3000, gains=tune.gains_for(PARAMS))
    # measured 35–60 µs on the 2-core development machine with the Python code (two
    # tire.inverse_slip dominate), 11 µs with the compiled distribution and slips;
    # 400 µs would cost a 20x-real-time run its whole 500 µs budget per period
    assert cost < 400e-6


def _python_targets(F_tol, F_N1, F_N2, v, s1, s2, margin, optimized, tp):
    """The reference: FollowUpController.step's Python code for the distribution and slips."""
    if optimized:
        F1_max, F2_max, _, _ = C.adhesion_limits(v, F_N1, F_N2, s1, s2, tp, margin)
        F1, F2 = C.distribute_optimized(F_tol, F_N1, F_N2, F1_max, F2_max)
    else:
        F1, F2 = C.distribute_average(F_tol)
    lam1, sat1 = T.inverse_slip(F1, F_N1, v, tp, s1)
    lam2, sat2 = T.inverse_slip(F2, F_N2, v, tp, s2)
    return [F1, F2, lam1, float(sat1), lam2, float(sat2)]


@pytest.mark.skipif(not C.compiled_targets_available(PARAMS),
                    reason="numba is not installed")
def test_compiled_slip_targets_equal_the_python_code():
    """The compiled distribution and target slips against the Python code they replace, over
    demands from none to beyond adhesion, unloaded and loaded axles, speeds from standstill
    to the table's end and surfaces on and off the peak table (off it the compiled code must
    decline, returning 1). Bit for bit: the same IEEE operations in the same order, and the
    case CSVs are byte-identical with either (checked on opt-fuzzy standard, avg-fuzzy and
    avg-pi wet, 3 s)."""
    tp = PARAMS.tug_tire
    k, table = C._curve_constants(tp)
    kern = C._TARGETS[0]
    out = np.zeros(6)
    rng = random.Random(5)
    n_on = n_off = 0
    for _ in range(3000):
        v = rng.choice([0.0, 0.01, 0.3, 2.0, 8.0, 11.1, 29.0, 35.0]) * rng.uniform(0.9, 1.1)
        s1 = rng.choice([1.0, 0.6, 0.05, 1.5, 0.01, 2.0, rng.uniform(0.05, 1.5)])
        s2 = s1 if rng.random() < 0.6 else rng.uniform(0.05, 1.5)
        F_N1 = rng.choice([0.0, -10.0, rng.uniform(1e4, 3e5)])
        F_N2 = rng.choice([0.0, rng.uniform(1e4, 2.5e5)])
        F_tol = rng.choice([0.0, rng.uniform(0.0, 1e5), rng.uniform(1e5, 6e5)])
        opt = rng.random() < 0.5
        code = kern(F_tol, F_N1, F_N2, v, s1, s2, 0.95, opt, k, table, out)
        on_table = v <= k[9] and all(0.05 <= s <= 1.5 for s in (s1, s2))
        if code == 0:
            n_on += 1
            assert out.tolist() == _python_targets(F_tol, F_N1, F_N2, v, s1, s2, 0.95, opt, tp)
        else:
            n_off += 1
            assert not on_table
    assert n_on > 1500 and n_off > 100


# ============================================================================ braking runs
@pytest.fixture(scope="module")
def standard_runs():
    from aeotts_mj.loop import simulation as sim
    out = {}
    for name in ("none", "avg-pi", "avg-fuzzy", "opt-fuzzy"):
        out[name] = sim.Simulation(PARAMS, "standard", name, seed=1).run()
    return out


def test_every_controller_far_below_none(standard_runs):
    ref = standard_runs["none"].metrics()
    assert ref["peak_nlg_force_N"] > 8e4                          # the problem: ≈ 0.18·F3 ≈ 100 kN
    for name in ("avg-pi", "avg-fuzzy", "opt-fuzzy"):
        m = standard_runs[name].metrics()
        assert m["stopped"]
        # measured 4.5–5.0 % of none's peak and 2.7–3.1 % of its RMS; 15 % / 10 % leave room
        # for estimator revisions while still failing a controller that merely halves the force
        assert m["peak_nlg_force_N"] < 0.15 * ref["peak_nlg_force_N"]
        assert m["rms_nlg_force_N"] < 0.10 * ref["rms_nlg_force_N"]
        assert m["braking_distance_m"] < ref["braking_distance_m"]   # the tug's braking shortens the stop


def test_opt_fuzzy_ranking_standard(standard_runs):
    """Item 6 in the standard condition, with the printed geometry.

    Measured (seed 1) with two revisions of the estimator: peaks (avg-pi, avg-fuzzy,
    opt-fuzzy) 5.01, 4.67, 4.50 kN and then 5.37, 4.34, 4.58 kN; RMS 1.68, 1.88, 1.68 and
    1.88, 1.70, 1.59 kN; starting at the static equilibrium on the runway (decision 37) and
    with the linearised ZN gains, peaks 3.7 kN for opt-fuzzy against 3.1 kN for avg-fuzzy
    (seed 1; opt/avg-fuzzy 0.98-1.06 on seeds 2-5). The three methods differ by less than
    an estimator revision, a change of the start or of a shared gain moves them (±10–30 % on
    peaks of 3-5 kN), so a strict ranking is not what the measurements support. Asserted:
    opt-fuzzy is within 25 % of the best other method in peak and RMS; it fails if the
    optimized fuzzy PID becomes clearly the worst (with the paper's load split the average
    distributions are 2-5 times opt-fuzzy's peak, so a change of that kind is far outside).
    """
    m = {k: standard_runs[k].metrics() for k in ("avg-pi", "avg-fuzzy", "opt-fuzzy")}
    for key in ("peak_nlg_force_N", "rms_nlg_force_N"):
        best_other = min(m["avg-pi"][key], m["avg-fuzzy"][key])
        assert m["opt-fuzzy"][key] < 1.25 * best_other


def test_distribution_does_not_matter_with_the_printed_geometry(standard_runs):
    """Why item 6's ranking does not appear with Table 1's geometry: the rear tug axle
    carries 5/8 of the nose-gear load and never runs out of adhesion, so the average and the
    optimized split both deliver the demand and opt-fuzzy equals avg-fuzzy. Measured peak
    ratios opt-fuzzy/avg-fuzzy 0.99, 1.00, 0.99, 1.06, 0.96 (seeds 1-5); the reduction
    against the worse method then depends on the PI loop alone (49, 0, 32, 44, 4 %). Since
    the start at the runway's equilibrium (decision 37) seed 1 measures 1.19 (peaks of 3.7
    and 3.1 kN, where a few hundred newtons of the clamp's ringing decide). The 25 % bound
    fails if the distribution starts to matter (with the paper-model split the ratios are
    0.22, 0.29, 0.59 in the standard, wet, class C conditions, tests below)."""
    m = {k: standard_runs[k].metrics()["peak_nlg_force_N"] for k in ("avg-fuzzy", "opt-fuzzy")}
    assert abs(m["opt-fuzzy"] / m["avg-fuzzy"] - 1.0) < 0.25


def test_tug_slips_follow_their_targets(standard_runs):
    """Figure 8a: the slips rise with the aircraft's braking and then track their targets."""
    r = standard_runs["opt-fuzzy"]
    c = r.columns
    t = c["time_s"] - r.brake_onset_s
    m = (t >= 0.25) & (c["tug_speed_mps"] > CP.slip_control_min_speed)
    for w in ("tug_front", "tug_rear"):
        err = c[f"{w}_slip"][m] - c[f"{w}_slip_target"][m]
        # measured 0.0008–0.0028 rms per 0.25–0.5 s window: the wheel-speed noise (1e-3 of slip at
        # 8 m/s) and the tug's pitch; 0.004 is a quarter of the mean target, a loop that lags
        # or oscillates by a few per mille of slip fails it
        assert math.sqrt(float(np.mean(err ** 2))) < 0.004
        assert abs(float(np.mean(err))) < 0.15 * float(np.mean(c[f"{w}_slip_target"][m]))


def test_ft_correction_effect(standard_runs):
    from aeotts_mj.loop import simulation as sim
    s = sim.Simulation(PARAMS, "standard", "opt-fuzzy", seed=1,
                       controller_factory=lambda n, p, per: C.FollowUpController(n, p, per, gains=tune.gains_for(p), ft_correction=False))
    off = s.run().metrics()
    on = standard_runs["opt-fuzzy"].metrics()
    # measured: peak 12.9 kN off, 4.5 kN on; RMS 5.2 and 1.7 kN
    assert on["peak_nlg_force_N"] < 0.6 * off["peak_nlg_force_N"]
    assert on["rms_nlg_force_N"] < 0.6 * off["rms_nlg_force_N"]


def _paper_split_runs(condition):
    from aeotts_mj.loop import simulation as sim
    p = P.apply_overrides(PARAMS, PAPER_SPLIT)
    return {name: sim.Simulation(p, condition, name, seed=1).run().metrics()
            for name in ("avg-pi", "avg-fuzzy", "opt-fuzzy")}


def _check_item6(m, min_reduction):
    for key in ("peak_nlg_force_N", "rms_nlg_force_N"):
        assert m["opt-fuzzy"][key] < min(m["avg-pi"][key], m["avg-fuzzy"][key])
    worse = max(m["avg-pi"]["peak_nlg_force_N"], m["avg-fuzzy"]["peak_nlg_force_N"])
    assert 1.0 - m["opt-fuzzy"]["peak_nlg_force_N"] / worse >= min_reduction


def test_paper_load_split_reproduces_the_ranking():
    """With the nose-gear load on the tug front axle (the paper's Eq. 6) the average split asks
    the light rear axle for more than it can carry, and item 6 holds. Measured with three
    estimator revisions: peaks (avg-pi, avg-fuzzy, opt-fuzzy) 28.0, 20.3, 7.9 kN (72 %),
    38.3, 29.5, 7.6 kN (80 %) and 42.6, 35.7, 7.6 kN (82 %); RMS 11.0, 8.8, 3.2 to 13.4,
    12.7, 3.2 kN; with the split's own ZN gains (tune.gains_for: tuned at its 21.5 kN
    rear wheel) 45.6, 37.0, 8.3 kN (82 %), RMS 14.6, 12.5, 3.2 kN."""
    _check_item6(_paper_split_runs("standard"), 0.5)


@pytest.mark.slow
@pytest.mark.parametrize("condition, min_reduction", [("wet", 0.5), ("class-c", 0.35)])
def test_paper_load_split_ranking_other_conditions(condition, min_reduction):
    # measured with three estimator revisions: wet 66 %, 70 %, 69 % (opt-fuzzy 6.4–6.5 kN);
    # class C 55 %, 43 %, 55 % (opt-fuzzy 17.8–19.6 kN against 29–43 kN); with the split's own
    # ZN gains wet 73 % (5.1 kN), class C 57 % (19.4 kN against 45.3 kN): on the rough runway
    # the reduction moves with the estimator and the gains, so class C asks for 35 %
    _check_item6(_paper_split_runs(condition), min_reduction)


@pytest.mark.slow
@pytest.mark.parametrize("condition", ["wet", "class-c"])
def test_every_controller_far_below_none_other_conditions(condition):
    from aeotts_mj.loop import simulation as sim
    ref = sim.Simulation(PARAMS, condition, "none", seed=1).run().metrics()
    for name in ("avg-pi", "avg-fuzzy", "opt-fuzzy"):
        m = sim.Simulation(PARAMS, condition, name, seed=1).run().metrics()
        # measured: wet 5–7 % of none's peak, class C 21–23 % (the rough runway excites the clamp)
        assert m["peak_nlg_force_N"] < 0.35 * ref["peak_nlg_force_N"]
        assert m["rms_nlg_force_N"] < 0.2 * ref["rms_nlg_force_N"]


def test_friction_probe_moves_force_to_the_rear_axle_only_onboard():
    """control.friction_probe_share: under onboard sensing the rear axle takes at least that
    share of the required force (within its adhesion limit), the total unchanged; under the
    oracle, and with the share at 0, the optimized split is untouched. Exact arithmetic
    (rel 1e-12): the probe is a clip of the split, no model in between."""
    import dataclasses
    from aeotts_mj.control.interface import Measurements
    share = 0.7
    probed = dataclasses.replace(PARAMS, control=dataclasses.replace(PARAMS.control, friction_probe_share=share))
    plain = tune.make_tuned_controller("opt-fuzzy", PARAMS, PERIOD)
    ctl = tune.make_tuned_controller("opt-fuzzy", probed, PERIOD)
    # the oracle: nothing to learn, the split is the optimized one
    _, _, a = _step(plain, _ci())
    _, _, b = _step(ctl, _ci())
    assert b["forces"] == a["forces"]
    # onboard: the estimate's loads and (conservative) surface scales
    m = _ci()
    est = SimpleNamespace(**vars(m.estimate), N1=1.9e5, N2=1.2e5, s1=0.73, s2=0.73)
    mo = Measurements(t=m.t, t_onset=m.t_onset, estimate=est, omega_meas=m.omega_meas,
                      brake_pressure_Pa=m.brake_pressure_Pa, brake_torque_Nm=m.brake_torque_Nm,
                      speed_meas=m.speed_meas, oracle=None, sensing="onboard")
    plain.reset()
    ctl.reset()
    _, _, a = _step(plain, mo)
    _, _, b = _step(ctl, mo)
    F_tol = b["required_force"]
    assert a["forces"][1] < share * F_tol                          # the ideal split gives the rear less
    assert b["forces"][1] == pytest.approx(share * F_tol, rel=1e-12)
    assert sum(b["forces"]) == pytest.approx(F_tol, rel=1e-12)
    assert b["slip_targets"][1] > a["slip_targets"][1] and b["slip_targets"][0] < a["slip_targets"][0]


def test_friction_probe_takes_the_window_s_lowest_rear_load_and_stops_at_low_speed():
    """The probe's adhesion limit is η·μ*·min(N̂2 over friction_probe_load_window), the
    periods before the onset included (the tug's pitch swings the rear load faster than the
    brake lag); below friction_probe_min_speed the split is the optimized one. Exact
    arithmetic (rel 1e-12) against adhesion_limits on the window's minimum."""
    import dataclasses
    from aeotts_mj.control.controllers import adhesion_limits
    from aeotts_mj.control.interface import Measurements
    c = PARAMS.control
    probed = dataclasses.replace(PARAMS, control=dataclasses.replace(c, friction_probe_share=1.0))
    ctl = tune.make_tuned_controller("opt-fuzzy", probed, PERIOD)
    plain = tune.make_tuned_controller("opt-fuzzy", PARAMS, PERIOD)
    n_win = int(round(c.friction_probe_load_window / PERIOD)) + 1

    def meas(t, N2, v=40 / 3.6):
        m = _ci(v=v)
        est = SimpleNamespace(**vars(m.estimate), N1=1.9e5, N2=N2, s1=0.73, s2=0.73)
        return Measurements(t=t, t_onset=0.5, estimate=est, omega_meas=m.omega_meas,
                            brake_pressure_Pa=m.brake_pressure_Pa, brake_torque_Nm=m.brake_torque_Nm,
                            speed_meas=m.speed_meas, oracle=None, sensing="onboard")

    # a trough of 20 kN before the onset, then 120 kN: within the window the limit is the trough's
    t = 0.5 - PERIOD
    _step(ctl, meas(t, 2.0e4))
    b = None
    bound = []
    for k in range(n_win + 3):
        t = 0.5 + k * PERIOD
        _, _, b = _step(ctl, meas(t, 1.2e5))
        _, _, a = _step(plain, meas(t, 1.2e5))
        low = 2.0e4 if k < n_win - 1 else 1.2e5
        F2_max = adhesion_limits(40 / 3.6, 1.9e5, low, 0.73, 0.73, PARAMS.tug_tire, c.adhesion_margin)[1]
        expect = max(a["forces"][1], min(b["required_force"], F2_max))
        assert b["forces"][1] == pytest.approx(expect, rel=1e-12), k
        bound.append(b["forces"][1] < b["required_force"])
    assert bound[0] and not bound[-1]       # the trough held the probe back, and then left the window
    # below the probe's speed the split is the optimized one
    v_low = 0.5 * c.friction_probe_min_speed
    assert _step(ctl, meas(t + PERIOD, 1.2e5, v=v_low))[2]["forces"] == \
        _step(plain, meas(t + PERIOD, 1.2e5, v=v_low))[2]["forces"]
