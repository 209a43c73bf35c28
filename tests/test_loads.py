"""Axle-load and clamp-load estimation (control/loads.py, issue 18 item 2).

References: the closed-form statics (laws/statics.py), the force and moment balance of
each vehicle written again here with every force at its point (not the module's closed
form), and the MuJoCo plant's loads on a braking stop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj.control import loads as L
from aeotts_mj.core.params import G, LoadEstimatorParams
from aeotts_mj.core.presets import preset
from aeotts_mj.laws.statics import statics

P = preset()
GEO = L.geometry(P)
LP = LoadEstimatorParams()
PERIOD = P.sim.timestep * P.sim.control_substeps


def test_zero_deceleration_and_pull_give_the_statics():
    # exactly the statics' arithmetic rearranged: 1e-9 relative covers the rounding
    st = statics(P)
    front, rear, clamp, main = L.quasi_static_loads(GEO, 0.0, 0.0, 0.0)
    for got, ref in ((front, st.tug_front), (rear, st.tug_rear), (clamp, st.puhs), (main, st.main_gear)):
        assert got == pytest.approx(ref, rel=1e-9)
    e = L.LoadEstimator(P, LP, PERIOD).step(0.0, 0.0, 0.0)
    assert (e.front, e.rear, e.clamp) == pytest.approx((st.tug_front, st.tug_rear, st.puhs), rel=1e-9)


def _moment(points_forces, about):
    """Σ M_y = (z − z_c)·F_x − (x − x_c)·F_z of forces at points (x, z)."""
    xc, zc = about
    return sum((z - zc) * fx - (x - xc) * fz for (x, z), (fx, fz) in points_forces)


@pytest.mark.parametrize("a1, a2, Ft", [(-3.0, -2.5, 4e3), (-6.0, -5.0, -8e3), (0.5, 0.0, 1e4)])
def test_quasi_static_balance_closes(a1, a2, Ft):
    # every force at its point, moments about each body's own CG (a different point from
    # the module's ground and main-contact pivots): ΣF_z and ΣM_y vanish to rounding,
    # 1e-9 of the largest load
    front, rear, clamp, main = L.quasi_static_loads(GEO, a1, a2, Ft)
    g = GEO
    mA = g.m2 + g.m3 + g.m4
    scale = max(abs(front), abs(rear), abs(clamp), abs(main))
    # tug: CG at (0, h); tyre forces at the contacts; the clamp's reaction at the nose wheel
    # centre (−l2, h_n); tyre braking forces from its longitudinal balance, split any way
    F12 = -g.m1 * a1 - Ft
    tug = [((g.l1, 0.0), (-0.3 * F12, front)), ((-g.lr, 0.0), (-0.7 * F12, rear)),
           ((-g.l2, g.h_n), (-Ft, -clamp))]
    assert front + rear - clamp - g.m1 * G == pytest.approx(0.0, abs=1e-9 * scale)
    assert _moment(tug, (0.0, g.h)) == pytest.approx(0.0, abs=1e-9 * scale * g.lr)
    # aircraft: fuselage CG at (0, h2), nose wheel at (l4, h_n), main contact (−l5, 0),
    # m4 at the main axle; d'Alembert forces −m·a2 at each mass
    F3 = Ft - mA * a2
    ac = [((g.l4, g.h_n), (Ft, clamp)), ((-g.l5, 0.0), (-F3, main)),
          ((0.0, g.h2), (-g.m2 * a2, -g.m2 * G)), ((g.l4, g.h_n), (-g.m3 * a2, -g.m3 * G)),
          ((-g.l5, g.R2), (-g.m4 * a2, -g.m4 * G))]
    assert clamp + main - mA * G == pytest.approx(0.0, abs=1e-9 * scale)
    assert _moment(ac, (0.0, g.h2)) == pytest.approx(0.0, abs=1e-9 * scale * g.l4)


def test_gradients_match_finite_differences():
    # the model is linear in (a1, a2, Ft): central differences are exact up to rounding
    # of loads ~1e5 N over steps of 1 (m/s², N): 1e-6 relative
    grad = L.load_gradients(GEO)
    for j, step in enumerate((1.0, 1.0, 1e3)):
        x = [-2.0, -3.0, 5e3]
        hi, lo = list(x), list(x)
        hi[j] += step
        lo[j] -= step
        fd = (np.array(L.quasi_static_loads(GEO, *hi)[:3]) - np.array(L.quasi_static_loads(GEO, *lo)[:3])) / (2 * step)
        for i in range(3):
            assert grad[i][j] == pytest.approx(fd[i], rel=1e-6, abs=1e-9)


def test_fusion_is_the_variance_weighted_mean():
    # equal variances: the mean and half the variance; a perfect measurement wins
    assert L.fuse(10.0, 4.0, 20.0, 4.0) == pytest.approx((15.0, 2.0), rel=1e-15)
    assert L.fuse(10.0, 4.0, 20.0, 0.0) == (20.0, 0.0)
    est = L.LoadEstimator(P, LP, PERIOD, dynamic=False)
    k = P.tug.front_tire_stiffness
    e = est.step(0.0, 0.0, 0.0, deflection_front=0.04)
    var_m, var_d = LP.model_std_front ** 2, (LP.deflection_std * k) ** 2
    expect = (statics(P).tug_front / var_m + k * 0.04 / var_d) / (1 / var_m + 1 / var_d)
    assert e.front == pytest.approx(expect, rel=1e-12)


def test_pitch_mode_step_response_is_a_damped_second_order():
    # (4) with a step of ΔF_qs: settles to the step, first overshoot exp(−ζπ/√(1−ζ²)) of it
    # (the 1 ms Euler steps and the output's 2ζ/ω_n·ẋ feed-through shift the overshoot by
    # under 3 % of the step: 5 % tolerance)
    wn, z = L.pitch_mode(P)
    assert 0.3 < wn / (2 * math.pi) < 0.8 and 0.02 < z < 0.2   # the mode the docstring names
    est = L.LoadEstimator(P, LP, PERIOD)
    dF = np.array([est._pitch(1.0) for _ in range(3000)])
    assert dF[-1] == pytest.approx(1.0, abs=1e-3)
    overshoot = dF.max() - 1.0
    assert overshoot == pytest.approx(math.exp(-z * math.pi / math.sqrt(1 - z * z)), abs=0.05)


def test_bad_inputs_raise():
    est = L.LoadEstimator(P, LP, PERIOD)
    with pytest.raises(ValueError, match="load estimator: inputs must be finite"):
        est.step(math.nan, 0.0, 0.0)
    with pytest.raises(ValueError, match="load estimator: var_inputs must be >= 0"):
        est.step(0.0, 0.0, 0.0, var_inputs=(-1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="load estimator: period"):
        L.LoadEstimator(P, LP, 0.0)


@pytest.mark.slow
def test_against_the_mujoco_plant_loads():
    # A standard opt-fuzzy stop, seed 1, with the true mean accelerations and clamp force of
    # each period. Measured RMSE (kN): front 15.5, rear 21.3, clamp 29.2 with the pitch-mode
    # filter, 43, 70, 111 quasi-static. What the model does not have: the fuselage's heave–
    # pitch coupling and the tug's bounce on its tyres (2.4 kN rms front and 7 kN rear about
    # their own 0.1 s running mean). Bounds: the measured values + 30 %, and the filter must
    # beat the quasi-static model by at least 2x on every load.
    from aeotts_mj.loop.simulation import Simulation
    c = Simulation(P, "standard", "opt-fuzzy", seed=1).run(duration=4.0).columns
    t = np.asarray(c["time_s"])
    a1 = np.r_[0.0, np.diff(c["tug_speed_mps"]) / PERIOD]
    a2 = np.r_[0.0, np.diff(c["aircraft_speed_mps"]) / PERIOD]
    dyn = L.LoadEstimator(P, LP, PERIOD)
    qs = L.LoadEstimator(P, LP, PERIOD, dynamic=False)
    ed = np.array([[e.front, e.rear, e.clamp] for e in (dyn.step(x, y, f) for x, y, f in zip(a1, a2, c["ft_N"]))])
    eq = np.array([[e.front, e.rear, e.clamp] for e in (qs.step(x, y, f) for x, y, f in zip(a1, a2, c["ft_N"]))])
    m = t > 0.05
    for i, (col, bound) in enumerate((("tug_front_normal_load_N", 2.0e4), ("tug_rear_normal_load_N", 2.8e4),
                                      ("fgf_N", 3.8e4))):
        y = np.asarray(c[col])
        rmse_d = float(np.sqrt(np.mean((ed[m, i] - y[m]) ** 2)))
        rmse_q = float(np.sqrt(np.mean((eq[m, i] - y[m]) ** 2)))
        assert rmse_d < bound, (col, rmse_d)
        assert rmse_d < 0.5 * rmse_q, (col, rmse_d, rmse_q)


# ------------------------------------------------------------------ the compiled step
def _fields(e):
    return (e.front, e.rear, e.clamp, e.main, e.front_var, e.rear_var, e.clamp_var)


@pytest.mark.skipif(not L.compiled_loads_available(), reason="numba is not available")
@pytest.mark.parametrize("dynamic", [True, False])
def test_compiled_step_equals_the_python_code(dynamic, monkeypatch):
    """The compiled step (loads._load_step) against the Python code on 3000 random but
    physical periods: decelerations to -6 m/s² and accelerations to 2 m/s², clamp forces of
    ±150 kN, input variances zero or not, the tyre deflections absent, given or negative
    (a wheel in the air). Bit for bit (the same operations in the same order; the pitch mode,
    (1)-(2) and the fusion are the same functions): tolerance 0, on the loads, their variances
    and the pitch mode's state."""
    comp = L.LoadEstimator(P, LP, PERIOD, dynamic=dynamic)
    monkeypatch.setenv("AEOTTS_KERNEL", "python")
    ref = L.LoadEstimator(P, LP, PERIOD, dynamic=dynamic)
    assert comp.compiled and not ref.compiled
    rng = np.random.default_rng(3)
    d0f, d0r = 6.5e4 / GEO.k1, 4.5e4 / GEO.k2               # deflections of some tens of kN
    for i in range(3000):
        a1, a2 = float(rng.uniform(-6.0, 2.0)), float(rng.uniform(-4.0, 1.0))
        Ft = float(rng.uniform(-1.5e5, 1.5e5))
        var = (0.0, 0.0, 0.0) if rng.random() < 0.2 else tuple(float(x) for x in rng.uniform(0.0, [0.5, 0.5, 4e8]))
        df = None if rng.random() < 0.3 else float(rng.uniform(-0.2, 3.0)) * d0f
        dr = None if rng.random() < 0.3 else float(rng.uniform(-0.2, 3.0)) * d0r
        a = comp.step(a1, a2, Ft, var, deflection_front=df, deflection_rear=dr)
        b = ref.step(a1, a2, Ft, var, deflection_front=df, deflection_rear=dr)
        assert _fields(a) == _fields(b), (i, _fields(a), _fields(b))
        assert (comp.x, comp.xdot) == (ref.x, ref.xdot), i
    assert comp.x != 0.0 or not dynamic


@pytest.mark.slow
@pytest.mark.skipif(not L.compiled_loads_available(), reason="numba is not available")
def test_compiled_estimators_leave_an_onboard_run_unchanged(monkeypatch):
    """A MuJoCo onboard run with the tyre-deflection sensors (standard, opt-fuzzy, seed 1,
    1.5 s: 1 s of braking, the friction probe on so that the friction estimate is excited)
    with the compiled load and friction steps against the same run with their Python code
    (the UKF's and the controller's kernels compiled in both): every recorded column bit for
    bit (tolerance 0; both steps are bit for bit on their own, tests above and
    tests/test_friction.py)."""
    from aeotts_mj.control import friction
    from aeotts_mj.core.params import apply_overrides
    from aeotts_mj.loop.simulation import Simulation
    p = apply_overrides(preset("paper"), {"sensing": {"model": "onboard", "axle_deflection": True},
                                          "control": {"friction_probe_share": 0.7}})
    assert friction.compiled_friction_available(p)
    runs = []
    for python in (False, True):
        if python:                           # the kernels unavailable: the estimators run their Python code
            monkeypatch.setattr(L, "_KERNEL", [False])
            monkeypatch.setattr(friction, "_KERNEL", [False])
        sim = Simulation(p, "standard", "opt-fuzzy", 1)
        assert sim.estimator._loads.compiled is not python and sim.estimator._fric[0].compiled is not python
        runs.append(sim.run(1.5).columns)
    c, r = runs
    assert np.nansum(c["friction_excited"]) > 0
    assert set(c) == set(r)
    for k in c:
        assert np.array_equal(np.asarray(c[k]), np.asarray(r[k]), equal_nan=True), k
