"""The compiled MuJoCo model equals the parameter set; its passive physics is verified.

Analytic references here read their parameters from the parameter set and compare them
with what MuJoCo compiled, so the two can never drift apart.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aeotts_mj.engines import callbacks, model
from aeotts_mj.apps import info
from aeotts_mj.laws import terrain
from aeotts_mj.core.params import G, longitudinal_masses
from aeotts_mj.engines.plant import Plant


def _full_mass_matrix(am):
    d = am.home()
    M = np.zeros((am.mj.nv, am.mj.nv))
    mujoco.mj_fullM(am.mj, d, M)
    return M


def test_compiled_inertia_equals_parameters(flat_model, paper):
    am, p = flat_model, paper
    M = _full_mass_matrix(am)
    dof = am.handles.dof
    m1, m_ac = longitudinal_masses(p)
    carrier = am.mj.body_mass[am.handles.body["aircraft_frame"]]
    # exact up to round-off: the builder compensates the wheels' share
    assert M[dof["tug_x"], dof["tug_x"]] == pytest.approx(m1, rel=1e-12)
    assert M[dof["tug_z"], dof["tug_z"]] == pytest.approx(m1, rel=1e-12)
    assert M[dof["tug_pitch"], dof["tug_pitch"]] == pytest.approx(p.tug.pitch_inertia, rel=1e-12)
    assert M[dof["tug_x"], dof["tug_pitch"]] == pytest.approx(0.0, abs=1e-9)  # CG at the pitch axis
    assert M[dof["aircraft_x"], dof["aircraft_x"]] == pytest.approx(m_ac + carrier, rel=1e-12)
    assert carrier < 1e-6 * m_ac
    assert M[dof["aircraft_z"], dof["aircraft_z"]] == pytest.approx(p.aircraft.mass, rel=1e-12)
    assert M[dof["aircraft_pitch"], dof["aircraft_pitch"]] == pytest.approx(p.aircraft.pitch_inertia, rel=1e-12)
    assert M[dof["nlg_z"], dof["nlg_z"]] == pytest.approx(p.gear.nlg_unsprung_mass, rel=1e-12)
    assert M[dof["mlg_z"], dof["mlg_z"]] == pytest.approx(p.gear.mlg_unsprung_mass, rel=1e-12)
    for j in ("tug_front_wheel_spin", "tug_rear_wheel_spin"):
        assert M[dof[j], dof[j]] == pytest.approx(p.tug.wheel_inertia, rel=1e-12)
    assert M[dof["main_wheel_spin"], dof["main_wheel_spin"]] == pytest.approx(p.gear.main_wheel_inertia, rel=1e-12)


def test_compiled_struts_and_geometry_equal_parameters(flat_model, paper):
    am, p, m = flat_model, paper, flat_model.mj
    t, a, g = p.tug, p.aircraft, p.gear
    for name, k, c, coef in (("nlg_strut", g.nlg_stiffness, g.nlg_damping, a.cg_to_nose_wheel),
                             ("mlg_strut", g.mlg_stiffness, g.mlg_damping, -a.cg_to_main_wheel)):
        tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, name)
        assert m.tendon_stiffness[tid] == k and m.tendon_damping[tid] == c
        adr = m.tendon_adr[tid]
        coefs = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.wrap_objid[w]): m.wrap_prm[w]
                 for w in range(adr, adr + m.tendon_num[tid])}
        assert coefs["aircraft_pitch"] == pytest.approx(coef)
    d = am.home()
    site = lambda n: d.site_xpos[am.handles.site[n]]  # noqa: E731
    # wheel centres at the axles and at their rolling radii; CG heights
    assert site("tug_front_wheel_centre")[0] - site("tug_cg")[0] == pytest.approx(t.cg_to_front_axle)
    assert site("tug_cg")[0] - site("tug_rear_wheel_centre")[0] == pytest.approx(t.cg_to_rear_axle)
    assert site("tug_cg")[0] - site("puhs_seat")[0] == pytest.approx(t.cg_to_nose_wheel)
    assert site("tug_front_wheel_centre")[2] == pytest.approx(t.wheel_radius)
    assert site("tug_cg")[2] == pytest.approx(t.cg_height)
    assert site("aircraft_cg")[2] == pytest.approx(a.cg_height)
    assert site("nose_wheel_centre")[0] - site("aircraft_cg")[0] == pytest.approx(a.cg_to_nose_wheel)
    assert site("aircraft_cg")[0] - site("main_wheel_centre")[0] == pytest.approx(a.cg_to_main_wheel)
    assert site("main_wheel_centre")[2] == pytest.approx(g.main_wheel_radius)
    assert site("nose_wheel_centre")[2] == pytest.approx(a.nose_lift_height + a.nose_wheel_radius)
    assert np.allclose(site("nose_wheel_centre"), site("puhs_seat"))
    # home keyframe: rolling at the initial speed, wheels at zero slip
    v0 = p.sim.initial_speed
    dof = am.handles.dof
    assert d.qvel[dof["tug_x"]] == d.qvel[dof["aircraft_x"]] == pytest.approx(v0)
    assert d.qvel[dof["tug_front_wheel_spin"]] * t.wheel_radius == pytest.approx(v0)
    assert d.qvel[dof["main_wheel_spin"]] * g.main_wheel_radius == pytest.approx(v0)


@pytest.mark.parametrize("runway_class", ["A", "C"])
def test_scene_compiles_and_steps_without_warnings(paper, runway_class):
    prof = terrain.load_runway(runway_class, paper.runway.seed, paper.runway)
    am = model.build(paper, prof)
    d = am.home()
    pl = Plant(am)
    with callbacks.installed("test", pl.passive, pl.control):
        for _ in range(500):
            mujoco.mj_step(am.mj, d)
            pl.commit()
    assert all(w.number == 0 for w in d.warning)
    # the heightfield as compiled is the profile, at the grid nodes (float32 storage)
    x0, inv_dx, heights = am.road_arrays()
    assert x0 == pytest.approx(prof.x0) and 1 / inv_dx == pytest.approx(prof.dx)
    span = float(np.ptp(prof.heights))
    assert np.max(np.abs(np.array(heights) - prof.heights)) <= 1e-6 * span + 1e-12


def test_static_loads_match_closed_form(flat_model, paper):
    am, p = flat_model, paper
    t, a, g = p.tug, p.aircraft, p.gear
    # closed-form statics typed here from the geometry (docs/model.md §10)
    w_nose = (a.mass * a.cg_to_main_wheel / (a.cg_to_nose_wheel + a.cg_to_main_wheel) + g.nlg_unsprung_mass) * G
    w_main = (a.mass * a.cg_to_nose_wheel / (a.cg_to_nose_wheel + a.cg_to_main_wheel) + g.mlg_unsprung_mass) * G
    wb = t.cg_to_front_axle + t.cg_to_rear_axle
    front = (t.mass * G * t.cg_to_rear_axle + w_nose * t.nose_wheel_to_rear_axle) / wb
    rear = t.mass * G + w_nose - front
    loads = info.simulated_static_loads(am)
    # issue 2: within 0.5 %
    for key, ref in (("tug_front", front), ("tug_rear", rear), ("puhs", w_nose), ("main_gear", w_main)):
        assert loads[key] == pytest.approx(ref, rel=5e-3), key
    # and docs/model.md §10's numbers for the paper preset
    assert front == pytest.approx(126.9e3, rel=1e-3) and rear == pytest.approx(41.4e3, rel=1e-3)
    assert w_nose == pytest.approx(40.7e3, rel=1e-3) and w_main == pytest.approx(571.4e3, rel=1e-3)


def _linear_vertical_model(p):
    """An independent linear model of the vertical dynamics (paper Eqs. 9-14, signs from
    the geometry): coordinates z1, θ1, z2, θ2, z3, z4; pitch positive = front down."""
    t, a, g, pu = p.tug, p.aircraft, p.gear, p.puhs
    l1, lr, l2, l4, l5 = t.cg_to_front_axle, t.cg_to_rear_axle, t.cg_to_nose_wheel, a.cg_to_nose_wheel, a.cg_to_main_wheel
    kv = pu.contact_stiffness * (math.sin(math.radians(pu.front_angle)) ** 2
                                 + math.sin(math.radians(pu.rear_angle)) ** 2 + 1.0)
    springs = [  # (stiffness, coefficient vector of the deflection)
        (t.front_tire_stiffness, [1, -l1, 0, 0, 0, 0]),
        (t.rear_tire_stiffness, [1, lr, 0, 0, 0, 0]),
        (kv, [-1, -l2, 0, 0, 1, 0]),                     # nose wheel z3 against the seat z1 + l2·θ1
        (g.nlg_stiffness, [0, 0, -1, l4, 1, 0]),          # z3 − (z2 − l4·θ2)
        (g.mlg_stiffness, [0, 0, -1, -l5, 0, 1]),         # z4 − (z2 + l5·θ2)
        (g.main_tire_stiffness, [0, 0, 0, 0, 0, 1]),
    ]
    K = sum(k * np.outer(c, c) for k, c in springs)
    M = np.diag([t.mass, t.pitch_inertia, a.mass, a.pitch_inertia, g.nlg_unsprung_mass, g.mlg_unsprung_mass])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    return np.sqrt(w2) / (2 * math.pi)


def test_vertical_frequencies_match_linear_model(flat_model, paper):
    freqs, _ = info.vertical_modes(flat_model)
    ref = _linear_vertical_model(paper)
    # same parameters, same linear springs: only the 1e-6 finite-difference step and the
    # tiny horizontal offsets of the tug's wheel centres separate them
    assert freqs == pytest.approx(ref, rel=1e-3)


def test_free_rolling_on_flat_runway(paper):
    from aeotts_mj.laws.terrain import flat_profile
    am = model.build(paper, flat_profile(paper.runway))
    d = am.home()
    pl = Plant(am)
    v0 = paper.sim.initial_speed
    dof = am.handles.dof
    seat_err = 0.0
    with callbacks.installed("test", pl.passive, pl.control):
        for i in range(10000):  # 10 s
            mujoco.mj_step(am.mj, d)
            pl.commit()
            if i % 100 == 0:
                seat_err = max(seat_err, float(np.linalg.norm(d.site_xpos[am.handles.site["nose_wheel_centre"]]
                                                              - d.site_xpos[am.handles.site["puhs_seat"]])))
    # issue 2: speed kept within 0.5 % over 10 s, nose wheel seated
    assert d.qvel[dof["tug_x"]] == pytest.approx(v0, rel=5e-3)
    assert d.qvel[dof["aircraft_x"]] == pytest.approx(v0, rel=5e-3)
    assert seat_err < 1e-3  # m: a millimetre against a 0.34 m tyre


def test_rolling_over_class_c_runway(paper):
    """20 s at 40 km/h on the class C runway: stable, and every wheel follows the surface.

    With Table 1's tyre damping (c1 = c2 = 1200 N·s/m, a damping ratio of about 0.4 %)
    the tug's pitch and heave modes resonate on a class C runway and its lightly loaded
    rear wheel (41 kN static, 8 mm static deflection) hops: a property of the paper's
    parameters (docs/decisions.md). "Following the surface" is therefore
    checked as: the wheel never sinks into the road beyond a physical deflection, never
    flies far above it, every airborne phase is short, and it is on the ground most of
    the time.
    """
    prof = terrain.load_runway("C", paper.runway.seed, paper.runway)
    am = model.build(paper, prof)
    d = am.home()
    pl = Plant(am)
    dt = am.mj.opt.timestep
    r0 = [c["r0"] for c in pl.wheel_cfg]
    gap_min = [math.inf] * 3
    gap_max = [-math.inf] * 3
    airborne = [0] * 3
    longest = [0] * 3
    run = [0] * 3
    n = 20000  # 20 s
    with callbacks.installed("test", pl.passive, pl.control):
        for _ in range(n):
            mujoco.mj_step(am.mj, d)
            pl.commit()
            for j, cfg in enumerate(pl.wheel_cfg):
                px, _, pz = d.xpos[cfg["body"]]
                gap = pz - pl.road_at(px)[0] - r0[j]  # < 0: tyre compressed; > 0: off the ground
                gap_min[j] = min(gap_min[j], gap)
                gap_max[j] = max(gap_max[j], gap)
                if pl.wheels[j].F_n <= 0.0:
                    airborne[j] += 1
                    run[j] += 1
                    longest[j] = max(longest[j], run[j])
                else:
                    run[j] = 0
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert not pl.off_runway
    for j in range(3):
        assert gap_min[j] > -0.1, "tyre deflection beyond 10 cm: the wheel sinks into the road"
        # measured with the paper preset: hops of up to 0.17 m (tug rear wheel); a wheel
        # higher than its own radius above the road would have left the surface for good
        assert gap_max[j] < pl.wheel_cfg[j]["R"], "wheel more than its radius above the road"
        # measured: up to 0.35 s; longer than ~1.5 periods of the tug's slowest vertical
        # mode (2.7 Hz, 0.37 s) would be a lost wheel, not a hop
        assert longest[j] * dt < 0.55, "an airborne phase longer than 1.5 periods of the tug's pitch mode"
        assert airborne[j] / n < 0.5
    assert airborne[2] == 0  # the heavily loaded main wheel never leaves the ground
    assert d.qvel[am.handles.dof["aircraft_x"]] == pytest.approx(paper.sim.initial_speed, rel=0.02)


def test_missing_and_corrupt_mjcf(tmp_path, paper):
    prof = terrain.flat_profile(paper.runway)
    with pytest.raises(model.ModelError, match="not found"):
        model.build(paper, prof, scene=tmp_path / "nope.xml")
    bad = tmp_path / "scene.xml"
    bad.write_text("<mujoco><worldbody><body name='x'></worldbody></mujoco>")
    with pytest.raises(model.ModelError, match="cannot parse"):
        model.build(paper, prof, scene=bad)
    incomplete = tmp_path / "incomplete.xml"
    incomplete.write_text("<mujoco><asset><hfield name='runway' nrow='2' ncol='2' size='1 1 1 1'/></asset>"
                          "<worldbody><geom name='runway' type='hfield' hfield='runway'/></worldbody></mujoco>")
    with pytest.raises(model.ModelError, match="no body named 'tug'"):
        model.build(paper, prof, scene=incomplete)
