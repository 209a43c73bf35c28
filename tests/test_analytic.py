"""The analytic model on its own: statics, linearisation, sign conventions, numerics.

Every tolerance states its reason; each test can fail (the comment says what would make it).
The comparisons with the MuJoCo model are in test_crosscheck.py.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import math

import numpy as np
import pytest

from aeotts_mj.engines import analytic as A
from aeotts_mj.engines import physics
from aeotts_mj.loop import analytic as analytic_loop, period
from aeotts_mj.loop.analytic import simulate
from aeotts_mj.engines import model
from aeotts_mj.laws import terrain
from aeotts_mj.core.errors import SimulationFailed
from aeotts_mj.core.params import G, ParamError, longitudinal_masses
from aeotts_mj.core.presets import preset


@functools.lru_cache(maxsize=None)
def _paper():
    return preset("paper")


@functools.lru_cache(maxsize=None)
def _standard_unbraked():
    """The standard condition, tug unbraked, aircraft on its anti-skid (LSODA, default)."""
    p = _paper()
    return simulate(p, "standard", "none", 1, tug_brake_torque=(0.0, 0.0))


# ------------------------------------------------------------------- statics
def test_statics_are_the_closed_form_of_the_geometry():
    # The analytic preloads are solved from the analytic equations themselves; both they and
    # model.statics are exact solutions of the same linear statics, so only round-off may
    # separate them (1e-9). A wrong lever arm (l3 for l1 + l2, a lost m3) moves a load by
    # more than 1 %.
    p = _paper()
    am = A.AnalyticModel(p)
    st = model.statics(p)
    sa = am.statics
    for name in ("tug_front", "tug_rear", "puhs", "main_gear", "nlg_strut", "mlg_strut", "baseplate",
                 "baffle_front", "baffle_rear"):
        assert getattr(sa, name) == pytest.approx(getattr(st, name), rel=1e-9, abs=1e-6), name
    assert sa.residual < 1e-9
    # docs/model.md §10's numbers (to the 0.1 kN it quotes)
    assert sa.tug_front == pytest.approx(126.9e3, abs=0.1e3)
    assert sa.tug_rear == pytest.approx(41.4e3, abs=0.1e3)
    assert sa.puhs == pytest.approx(40.7e3, abs=0.1e3)
    assert sa.main_gear == pytest.approx(571.4e3, abs=0.1e3)
    # vertical balance of the whole train
    m1, mA = longitudinal_masses(p)
    assert sa.tug_front + sa.tug_rear + sa.main_gear == pytest.approx((m1 + mA) * G, rel=1e-12)


def test_paper_literal_static_split_is_eq6():
    # Eq. 6's printed split lr/(l1+lr) gives docs/model.md §10's 143.8 kN / 20.5 kN, not the
    # 126.9 / 41.4 kN of the geometry; the paper-literal variant must reproduce it exactly.
    from aeotts_mj.apps.crosscheck import paper_static_loads
    p = _paper()
    lit = paper_static_loads(p)
    assert lit["tug_front"] == pytest.approx(143.8e3, abs=0.1e3)
    assert lit["tug_rear"] == pytest.approx(20.5e3, abs=0.1e3)
    am = A.AnalyticModel(p, paper_literal=True)
    y = am.initial_state(0.0)
    out = am.evaluate(0.0, y)
    FN1, FN2, FN3 = out["F_N"]
    assert FN1 == pytest.approx(lit["tug_front"], rel=1e-12)
    assert FN2 == pytest.approx(lit["tug_rear"], rel=1e-12)
    assert FN3 == pytest.approx(lit["main_gear"], rel=1e-12)
    # ... while its vertical model carries the same static equilibrium as the consistent one
    assert np.max(np.abs(am.rhs(0.0, y)[A.NQ:2 * A.NQ])) < 1e-9


# ------------------------------------------------------------ conventions
def test_puhs_contact_reproduces_eqs_15_to_22():
    # Move the nose wheel by (x, z) against its seat (x forward, z up) and compare the three
    # contact forces with k3·(δ_i + Δl_i), Δl1 = x·cos α1 − z·sin α1, Δl2 = −x·cos α2 − z·sin α2,
    # Δl3 = −z (the paper's forms with its z downwards). 1e-9 relative: pure arithmetic.
    p = _paper()
    am = A.AnalyticModel(p)
    a1, a2 = math.radians(p.puhs.front_angle), math.radians(p.puhs.rear_angle)
    k3 = p.puhs.contact_stiffness
    d1, d2, d3 = am.delta0
    for x, z in ((2e-3, 0.0), (-3e-3, 0.0), (0.0, -1e-4), (1e-3, -2e-4)):
        y = am.initial_state(0.0)
        y[A.I["x2"]] += x
        y[A.I["z3"]] += z
        out = am.evaluate(0.0, y)
        expect = [max(0.0, k3 * (d1 + x * math.cos(a1) - z * math.sin(a1))),
                  max(0.0, k3 * (d2 - x * math.cos(a2) - z * math.sin(a2))),
                  max(0.0, k3 * (d3 - z))]
        assert out["contact"] == pytest.approx(expect, rel=1e-9, abs=1e-6)
        # Ft > 0 when the tug pulls: the aircraft behind its seat (x < 0) is pulled forward
        if x < 0:
            assert out["Ft"] > 0
        if x > 0:
            assert out["Ft"] < 0
    # both baffles engaged: dFt/dx = −k3·(cos²α1 + cos²α2) (docs/model.md §10: 2e6 N/m)
    y = am.initial_state(0.0)
    y[A.I["x2"]] += 1e-4
    ft = am.evaluate(0.0, y)["Ft"]
    assert ft / 1e-4 == pytest.approx(-k3 * (math.cos(a1) ** 2 + math.cos(a2) ** 2), rel=1e-9)


def test_braking_moments_load_the_front():
    # Sign check of the load transfer: a braking force on the main tyre (F_x < 0, acting
    # below the fuselage CG) must pitch the aircraft nose down (θ̈2 > 0) and a braking force
    # on the tug front tyre must pitch the tug front down; the paper-literal variant has no
    # such moment (Eqs. 9-14).
    p = _paper()
    for literal in (False, True):
        am = A.AnalyticModel(p, paper_literal=literal)
        y = am.initial_state()
        y[A.I["om5"]] *= 0.8        # main wheel slipping: braking force
        y[A.I["zeta3"]] = -1e-3
        y[A.I["om3"]] *= 0.9        # tug front wheel slipping
        y[A.I["zeta1"]] = -1e-3
        out = am.evaluate(0.0, y)
        assert out["F_x"][2] < 0 and out["F_x"][0] < 0
        d = out["dy"]
        if literal:
            assert abs(d[A.I["w2"]]) < 1e-9 and abs(d[A.I["w1"]]) < 1e-6
        else:
            assert d[A.I["w2"]] > 0
            assert d[A.I["w1"]] > 0


def test_vertical_matrices_match_the_right_hand_side():
    # The written-out M, C, K (paper Eqs. 9-14) against finite differences of the full
    # right-hand side. K: the FD adds only the preload moment-arm (geometric) terms, which
    # move no natural frequency by more than 0.02 %; 0.1 % catches a wrong lever arm or sign
    # (l2 for −l2 moves the tug pitch mode by several %). C: the FD adds two couplings of
    # the pitch rate θ̇1 through longitudinal forces, written out here: the tyres' viscous
    # LuGre term F_n·(σ1 + σ2)·v_r with v_r = −θ̇1·(R1 − h) at the wheel centres, and the
    # PUHS's longitudinal damping c3·Σn_ix² at the seat height (h_n − h), acting on the tug
    # and, at (h_n − h2), on the fuselage; 0.1 % (measured 0.03 %).
    p = _paper()
    am = A.AnalyticModel(p)
    M, C, K = am.vertical_matrices()
    Kn, Cn = am.numerical_vertical_matrices()
    tp, st = p.tug_tire, am.statics
    rz, rsz = p.tug.wheel_radius - p.tug.cg_height, am.hn - p.tug.cg_height
    cx = p.puhs.contact_damping * sum(nx * nx for nx, _ in am.normals)
    C_exp = C.copy()
    C_exp[1, 1] += (st.tug_front + st.tug_rear) * (tp.sigma1 + tp.sigma2) * rz ** 2 + cx * rsz ** 2
    C_exp[3, 1] += -(am.hn - p.aircraft.cg_height) * cx * rsz
    np.testing.assert_allclose(Cn, C_exp, rtol=1e-3, atol=1e-6 * np.max(np.abs(C)))
    f_hand = A.natural_frequencies(M, K)["undamped_Hz"]
    f_num = A.natural_frequencies(M, Kn)["undamped_Hz"]
    np.testing.assert_allclose(f_num, f_hand, rtol=1e-3)
    assert np.allclose(K, K.T)
    # docs/model.md §10: the nose mass on the PUHS is the stiffest vertical mode (≈ 100 rad/s):
    # m3 on k3·(1 + sin²α1 + sin²α2); within 10 % (the strut k1r and the tug add 5 %)
    a1, a2 = math.radians(p.puhs.front_angle), math.radians(p.puhs.rear_angle)
    kv = p.puhs.contact_stiffness * (1 + math.sin(a1) ** 2 + math.sin(a2) ** 2)
    assert 2 * math.pi * f_hand[-1] == pytest.approx(math.sqrt(kv / p.gear.nlg_unsprung_mass), rel=0.1)


def test_paper_literal_mlg_sign_breaks_symmetry_but_stays_stable():
    # Eq. 14's printed (z2 − z4 − l5·θ2) makes K unsymmetric by 2·k2r·l5 in (z4, θ2); the
    # system stays asymptotically stable (every eigenvalue in the left half plane).
    p = _paper()
    M, C, K = A.AnalyticModel(p, paper_literal=True).vertical_matrices()
    k2r, l5 = p.gear.mlg_stiffness, p.aircraft.cg_to_main_wheel
    assert K[5, 3] - K[3, 5] == pytest.approx(2 * k2r * l5, rel=1e-12)
    eig = A.natural_frequencies(M, K, C)["eigenvalues"]
    assert max(re for re, _ in eig) < 0


# ------------------------------------------------------------------ numerics
def test_wheel_spin_is_stiff():
    # docs/model.md §10: a tug wheel's spin mode has a rate R²·∂F/∂v_r/J of order 1e3 1/s at
    # 40 km/h (why the solver must be implicit). The bound [3e2, 3e4] is an order of
    # magnitude each way around the σ1 estimate R²·F_n·σ1/J ≈ 1.3e3 1/s.
    am = A.AnalyticModel(_paper())
    J = am.state_matrix(am.initial_state())
    rate = -J[A.I["om3"], A.I["om3"]]
    assert 3e2 < rate < 3e4


def test_free_rolling_stays_at_equilibrium():
    # On a flat runway, unbraked, the nominal geometry rolling at 40 km/h is an equilibrium
    # of the full ODE: after 1 s nothing may have moved by more than the integrator's
    # tolerance (1e-6 m, 1e-6 rad; speeds 1e-6 m/s).
    p = _paper()
    p = dataclasses.replace(p, sim=dataclasses.replace(p.sim, brake_onset=10.0))
    flat = terrain.Profile(x0=p.runway.start_x, dx=p.runway.resolution,
                           heights=np.zeros(int(round(p.runway.length / p.runway.resolution)) + 1))
    r = simulate(p, "standard", "none", 1, profile=flat, duration=1.0, stop=False)
    c = r.columns
    for col in ("tug_z_m", "tug_pitch_rad", "aircraft_z_m", "aircraft_pitch_rad"):
        assert np.max(np.abs(c[col])) < 1e-6, col
    assert np.max(np.abs(c["tug_speed_mps"] - p.sim.initial_speed)) < 1e-6
    assert np.max(np.abs(c["ft_N"])) < 1.0
    assert c["aircraft_x_m"][-1] == pytest.approx(p.sim.initial_speed * 1.0, rel=1e-6)


def test_solver_methods_agree():
    # LSODA (the default) and Radau at rtol 1e-6 must give the same stop: measured 3e-7 in
    # distance and 2e-5 in NLG peak; 1e-4 and 1e-3 leave room for the stop sample landing
    # in the same 10 ms period while catching a mis-specified tolerance (rtol 1e-3 fails).
    p = _paper()
    ra = _standard_unbraked().metrics()
    rb = simulate(p, "standard", "none", 1, tug_brake_torque=(0.0, 0.0), method="Radau").metrics()
    assert rb["braking_distance_m"] == pytest.approx(ra["braking_distance_m"], rel=1e-4)
    assert rb["peak_nlg_force_N"] == pytest.approx(ra["peak_nlg_force_N"], rel=1e-3)


def test_stop_and_the_last_metre():
    # docs/model.md §10: the wheel spin is stiffest near standstill. The run must reach the stop
    # (v < sim.stop_speed) with finite signals and the aircraft's speed falling
    # monotonically over the last metre (1 mm/s of slack). No wheel may spin faster than
    # its centre moves, |ω·R| ≤ 1.01·|v| + 5 mm/s (a free wheel being slowed by its tyre
    # carries a driving slip of ≈ −5e-4; an unstable spin solve rings far beyond; a free
    # tug wheel does turn backwards at the end, when the tug rocks back on the PUHS), and
    # where the slip is defined (v > 1 m/s) it lies in [−0.01, 1.01].
    p = _paper()
    r = _standard_unbraked()
    c = r.columns
    assert r.stopped and not r.partial
    w = r.window()
    x = c["aircraft_x_m"][w]
    last = x >= x[-1] - 1.0
    v = c["aircraft_speed_mps"][w][last]
    assert np.all(np.diff(v) < 1e-3)
    assert v[-1] < p.sim.stop_speed
    for name, vcol, R in (("tug_front", "tug_speed_mps", p.tug.wheel_radius),
                          ("tug_rear", "tug_speed_mps", p.tug.wheel_radius),
                          ("main", "aircraft_speed_mps", p.gear.main_wheel_radius)):
        om, vc = c[f"{name}_omega_radps"][w], c[vcol][w]
        assert np.all(np.isfinite(om)), name
        assert np.all(np.abs(om * R) <= 1.01 * np.abs(vc) + 5e-3), name
        lam = c[f"{name}_slip"][w][vc > 1.0]
        assert np.min(lam) > -0.01 and np.max(lam) < 1.01, name


def test_rigid_coupling_magnitude():
    # docs/model.md §10: with the tug unbraked the NLG carries about m1/(m1 + mA)·F3 plus ringing.
    # Averaged over the stop the ringing mostly cancels: within 10 % (the mean of a 2 Hz
    # ring over 2.2 s leaves a few %; the tug's rolling inertia and the spin-down of the
    # wheels add < 1 %). A sign error in Eq. 1 or 2 gives the wrong sign or 5x the value.
    r = _standard_unbraked()
    c = r.columns
    m1, mA = longitudinal_masses(_paper())
    w = r.window()
    ratio = np.mean(c["ft_N"][w]) / np.mean(c["main_braking_force_N"][w])
    assert ratio == pytest.approx(m1 / (m1 + mA), rel=0.10)


def test_prescribed_main_brake_torque():
    # A prescribed main-wheel friction brake instead of the anti-skid: with 1e5 N·m
    # (≈ 179 kN at the tyre, below its adhesion) the quasi-steady braking force is T/R2;
    # averaged over 0.5-1.5 s after onset within 3 % (the tyre's spin-down takes ~0.1 s and
    # the bristle and 2 Hz ringing average out), and zero before onset.
    p = _paper()
    T = 1.0e5
    r = simulate(p, "standard", "none", 1, tug_brake_torque=(0.0, 0.0), main_brake_torque=T, duration=2.5)
    c = r.columns
    t = c["time_s"]
    on = p.sim.brake_onset
    sel = (t >= on + 0.5) & (t <= on + 1.5)
    assert np.mean(c["main_braking_force_N"][sel]) == pytest.approx(T / p.gear.main_wheel_radius, rel=0.03)
    assert np.max(np.abs(c["main_brake_torque_Nm"][t < on])) == 0.0
    assert np.max(c["main_brake_torque_Nm"]) == pytest.approx(T, rel=1e-9)


def test_off_runway_is_an_error():
    # A runway shorter than the train: the first evaluation reads outside it.
    p = _paper()
    short = terrain.Profile(x0=-5.0, dx=0.05, heights=np.zeros(101))
    with pytest.raises(SimulationFailed, match="runway"):
        simulate(p, "standard", "none", 1, profile=short, duration=0.05)


def test_bad_inputs():
    p = _paper()
    with pytest.raises(ParamError):
        simulate(p, "standard", "none", 1, tug_brake_torque=(-1.0, 0.0), duration=0.05)
    with pytest.raises(ParamError):
        simulate(p, "standard", "no-such-controller", 1, duration=0.05)
    with pytest.raises(ParamError):
        simulate(p, "standard", "none", 1, duration=-1.0)


def test_columns_are_the_result_columns():
    # Same column names and sample times (multiples of the control period) as sim.Result.
    from aeotts_mj.core.result import COLUMNS
    r = _standard_unbraked()
    assert set(r.columns) == set(COLUMNS)
    t = r.columns["time_s"]
    period = _paper().sim.timestep * _paper().sim.control_substeps
    np.testing.assert_allclose(t, period * np.arange(len(t)), atol=1e-12)
    for col in ("ft_N", "tug_speed_mps", "aircraft_x_m", "main_normal_load_N", "tug_front_slip",
                "qpos_aircraft_pitch"):
        assert np.all(np.isfinite(r.columns[col])), col


@pytest.mark.parametrize("module", [A, analytic_loop, period, physics], ids=lambda m: m.__name__)
def test_no_multibody_code_is_shared(module):
    # The brief: share force laws and parameters, never the multibody dynamics. The
    # analytic engine, its run (loop.analytic), the loop both engines share (loop.period)
    # and the engine interface (engines.physics) must not import mujoco, model, plant or
    # callbacks (test_layers.py checks the whole import graph).
    tree = ast.parse(inspect.getsource(module))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names.add((node.module or "").lstrip("."))
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    assert not names & {"mujoco", "model", "plant", "callbacks"}


def test_both_engines_implement_the_physics_interface():
    # The loop (loop.period) reaches an engine only through engines.physics.Physics: each
    # engine class must have every member the protocol declares, methods with the protocol's
    # parameter names and properties as properties (a missing or renamed one fails here, not
    # in the middle of a run).
    from aeotts_mj.engines.mujoco_physics import MujocoPhysics
    members = {n: v for n, v in vars(physics.Physics).items() if not n.startswith("_")}
    assert {"set_inputs", "advance", "time", "speeds", "wheel_spins", "normal_loads", "antiskid_load",
            "wheel_x", "record", "meta", "stepping"} <= set(members)
    for cls in (A.AnalyticPhysics, MujocoPhysics):
        for name, proto in members.items():
            impl = getattr(cls, name)
            if isinstance(proto, property):
                assert isinstance(impl, property), (cls.__name__, name)
            else:
                assert list(inspect.signature(impl).parameters) == list(inspect.signature(proto).parameters), \
                    (cls.__name__, name)
        assert "period" in physics.Physics.__annotations__


def test_wheel_x_is_the_geometry_in_the_runway_frame():
    # At the start the wheels stand where Table 1 puts them about the tug's CG at x = 0:
    # front l1 = 0.5 m ahead, rear lr = 3.5 m behind, the main wheel l2 + l4 + l5 = 18 m
    # behind (within 1 mm: the start's pitch, 1e-5 rad over 3.5 m, and the clamp's settling);
    # the same frame as MuJoCo's wheel bodies (test_crosscheck's patch tests compare the two).
    # Moved forward by 5 m, each wheel is 5 m further (the pitch kept).
    am = A.AnalyticModel(_paper())
    y = am.initial_state()
    x0 = A.AnalyticPhysics(am).wheel_x()
    assert x0 == pytest.approx((0.5, -3.5, -18.0), abs=1e-3)
    y = y.copy()
    y[A.I["x1"]] += 5.0
    y[A.I["x2"]] += 5.0
    assert am.wheel_x(y) == pytest.approx(tuple(x + 5.0 for x in x0), abs=1e-12)
