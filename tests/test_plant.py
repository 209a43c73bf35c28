"""The plant's force laws as applied to MuJoCo: generalized forces, tyre law, brakes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from aeotts_mj.engines import callbacks, model
from aeotts_mj.laws import terrain, tire
from aeotts_mj.engines.plant import Plant


def _state(am, rng):
    d = am.home()
    d.qpos[:] += rng.normal(0, 1e-3, am.mj.nq)
    d.qvel[:] += rng.normal(0, 0.3, am.mj.nv)
    return d


def test_generalized_forces_equal_mj_applyFT(paper):
    """The hand-written planar Jacobians give what mujoco.mj_applyFT gives."""
    prof = terrain.load_runway("C", 1, paper.runway)
    am = model.build(paper, prof)
    pl = Plant(am)
    m, h = am.mj, am.handles
    rng = np.random.default_rng(0)
    for _ in range(5):
        d = _state(am, rng)
        for w in pl.wheels:
            w.z = rng.normal(0, 1e-3)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        d.qfrc_passive[:] = 0.0
        pl.passive(m, d)
        mine = d.qfrc_passive.copy()
        ref = np.zeros(m.nv)
        tq = np.zeros(3)
        for w, cfg in zip(pl.wheels, pl.wheel_cfg):
            px, _, pz = d.xpos[cfg["body"]]
            pt = np.array([px, 0.0, pz - cfg["R"]])
            if cfg["on_carrier"]:
                mujoco.mj_applyFT(m, d, np.array([w.F_x, 0, 0]), tq, pt, h.body["aircraft"], ref)
                mujoco.mj_applyFT(m, d, np.array([0, 0, w.F_n]), np.array([0, -cfg["R"] * w.F_x, 0]), pt,
                                  cfg["body"], ref)
            else:
                mujoco.mj_applyFT(m, d, np.array([w.F_x, 0, w.F_n]), tq, pt, cfg["body"], ref)
        fx, fz = pl.Ft, pl.F_GF  # the plant reports the world components
        pn = d.xpos[h.body["nlg"]].copy()
        mujoco.mj_applyFT(m, d, np.array([fx, 0, 0]), tq, pn, h.body["aircraft"], ref)
        mujoco.mj_applyFT(m, d, np.array([0, 0, fz]), tq, pn, h.body["nlg"], ref)
        mujoco.mj_applyFT(m, d, np.array([-fx, 0, -fz]), tq, pn, h.body["tug"], ref)
        assert mine == pytest.approx(ref, rel=1e-10, abs=1e-6)  # round-off only


def test_braked_wheel_settles_on_the_steady_tyre_curve(paper):
    """Constant brake torque on the tug's front wheel, aircraft and rear wheel free: the
    front wheel's force settles where R·F = T on the stable branch (tire.inverse_slip),
    the implicit wheel solve being consistent with the tyre law."""
    am = model.build(paper, terrain.flat_profile(paper.runway))
    d = am.home()
    pl = Plant(am)
    T = 20e3  # N·m: 51 kN at R1 = 0.39 m, well below the front axle's adhesion
    pl.set_inputs((T, 0.0, 0.0), (1.0, 1.0, 1.0))
    with callbacks.installed("test", pl.passive, pl.control):
        for _ in range(600):
            mujoco.mj_step(am.mj, d)
            pl.commit()
    w = pl.wheels[0]
    R = paper.tug.wheel_radius
    lam = (w.v - w.omega * R) / w.v
    lam_ref, sat = tire.inverse_slip(T / R, w.F_n, w.v, paper.tug_tire, 1.0)
    assert not sat
    # the train decelerates slowly (J·ω̇ ≈ 0.1 % of the torque) and the bristles follow
    # the slip within milliseconds: the wheel sits on the steady curve to 2 % in slip
    assert lam == pytest.approx(lam_ref, rel=0.02)
    assert -w.F_x * R == pytest.approx(T, rel=0.01)
    assert -w.tau_b == pytest.approx(T, rel=1e-12)  # slipping: the full capacity acts


def test_strong_brake_locks_the_wheel_without_chatter(paper):
    am = model.build(paper, terrain.flat_profile(paper.runway))
    d = am.home()
    pl = Plant(am)
    pl.set_inputs((2e5, 0.0, 0.0), (1.0, 1.0, 1.0))
    spins = []
    with callbacks.installed("test", pl.passive, pl.control):
        for _ in range(1000):
            mujoco.mj_step(am.mj, d)
            pl.commit()
            spins.append(d.qvel[am.handles.dof["tug_front_wheel_spin"]])
    spins = np.array(spins[200:])
    # locked: the spin relative to the tug stays at zero up to the pitch-coupling residue
    assert np.max(np.abs(spins)) < 1e-3
    w = pl.wheels[0]
    assert -w.F_x / w.F_n == pytest.approx(tire.steady_mu_lumped(1.0, w.v, paper.tug_tire), rel=0.02)


def test_tyre_force_acts_on_the_end_of_step_slip(paper):
    """The slip velocity a wheel's force is computed with (the implicit solve's end of the
    step) is the slip velocity the state has after the step."""
    am = model.build(paper, terrain.flat_profile(paper.runway))
    d = am.home()
    pl = Plant(am)
    R = paper.tug.wheel_radius
    pl.set_inputs((20e3, 8e3, 0.0), (1.0, 1.0, 1.0), (-1.0, -1.0, 0.1))
    errs = []
    with callbacks.installed("test", pl.passive, pl.control):
        for i in range(400):
            mujoco.mj_step(am.mj, d)
            pl.commit()
            used = [w.v_r for w in pl.wheels[:2]]
            mujoco.mj_forward(am.mj, d)  # the state after the step, seen by the callback
            if i > 50:
                for w, u in zip(pl.wheels[:2], used):
                    errs.append(abs((w.omega * R - w.v) - u) / w.v)
    # the carrier's acceleration is predicted from the previous step: what remains is the
    # change of acceleration over one step, far below the |a|·dt/v ≈ 1e-3 of splitting it
    assert max(errs) < 5e-5


def test_rough_under_one_vehicle_puts_the_other_on_the_level_runway(paper):
    """``runway.rough_under``: the wheels of the named vehicle read the heightfield, the
    other's the level runway z = 0. Their normal loads must be, wheel by wheel, those of the
    class-C runway or of a flat one (same state, same heightfield otherwise)."""
    import dataclasses
    prof = terrain.load_runway("C", 1, paper.runway)
    d0 = _state(model.build(paper, prof), np.random.default_rng(1))

    def loads(params, profile):
        am = model.build(params, profile)
        pl = Plant(am)
        d = am.home()
        d.qpos[:], d.qvel[:] = d0.qpos, d0.qvel
        mujoco.mj_kinematics(am.mj, d)
        pl.passive(am.mj, d)
        return [w.F_n for w in pl.wheels]

    rough, flat = loads(paper, prof), loads(paper, terrain.flat_profile(paper.runway))
    assert all(abs(a - b) > 1.0 for a, b in zip(rough, flat))   # the runway matters under every wheel
    for who, expect in (("tug", rough[:2] + flat[2:]), ("aircraft", flat[:2] + rough[2:])):
        p = dataclasses.replace(paper, runway=dataclasses.replace(paper.runway, rough_under=who))
        assert loads(p, prof) == pytest.approx(expect, rel=1e-12, abs=1e-9), who
