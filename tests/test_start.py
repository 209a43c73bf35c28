"""The start of a run: the static equilibrium on the runway under each wheel, rolling.

``plant.Plant.start_on_road`` (MuJoCo, from the plant's own forces) and
``analytic.AnalyticModel.initial_state`` (from the analytic equations) solve it
independently. The vehicles are statically determinate (tug on two wheels, aircraft on
the PUHS and the main gear), so on any road the loads of that equilibrium are the
level-runway closed form ``model.statics`` up to the cosines of the pitch angles: that
is the independent reference here.
"""

from __future__ import annotations

import numpy as np
import pytest

from aeotts_mj.engines import analytic as A, model as model_mod
from aeotts_mj.loop import simulation as sim
from aeotts_mj.laws import terrain

LOADS = (("tug_front", "tug_front_normal_load_N"), ("tug_rear", "tug_rear_normal_load_N"),
         ("main_gear", "main_normal_load_N"), ("puhs", "fgf_N"))

GRADE = 0.005
"""A 0.5 % runway grade (steeper than ICAO's 0.8 %-per-30 m change limit allows over the
train's 19 m): a road with no curvature, on which the quasi-static path is exact."""
OFFSET = 0.007
"""[m] Height of that graded runway at x = 0: 7 mm, the class C heights under the wheels."""


def _graded(p):
    flat = terrain.flat_profile(p.runway)
    x = flat.x0 + flat.dx * np.arange(flat.heights.size)
    return terrain.Profile(x0=flat.x0, dx=flat.dx, heights=OFFSET + GRADE * x, meta={"class": "graded", "seed": 0})


def _pre_onset(p, profile=None, condition="standard"):
    s = sim.Simulation(p, condition, "none", seed=1, profile=profile)
    c = s.run(duration=p.sim.brake_onset).columns
    return s, c


def _static(p):
    st = model_mod.statics(p)
    return {k: getattr(st, k) for k, _ in LOADS}


def test_flat_runway_loads_at_onset_are_the_statics(paper):
    # Level runway: the start is the home keyframe, an exact equilibrium; nothing moves
    # before onset. 1e-6 relative: Newton stops at 1e-10 m (5e-4 N on a tyre spring).
    _, c = _pre_onset(paper, terrain.flat_profile(paper.runway))
    st = _static(paper)
    for key, col in LOADS:
        assert c[col][-1] == pytest.approx(st[key], rel=1e-6), key
        assert np.ptp(c[col]) < 1e-6 * st[key], key


def test_graded_runway_rolls_at_the_statics(paper):
    # 0.5 % grade + 7 mm: each wheel on its own height, the road linear. From the
    # equilibrium on it, rolling along its rate, every load stays at the statics within
    # 0.1 % up to onset (the tilt moves the lever arms by 5 mrad x 5 cm on 4 m, 1e-4;
    # measured below 1e-4). The level-runway start put the rear tug wheel 17.5 mm out.
    _, c = _pre_onset(paper, _graded(paper))
    st = _static(paper)
    for key, col in LOADS:
        assert np.max(np.abs(c[col] - st[key])) < 1e-3 * st[key], (key, c[col].min(), c[col].max())


def test_class_a_start_is_at_the_statics_and_the_ride_is_bounded(paper):
    # t = 0 on class A: the loads are the statics within 0.1 % (statically determinate; the
    # struts' damping at the quasi-static strut rates adds ~20 N; measured 1e-4). It was
    # 51.5 kN on the rear wheel against 41.4 kN from the level-runway start.
    # Before onset the rear wheel's load moves with the tug's ride on class A (its pitch
    # mode, 2.7 Hz at 0.45 % damping, is forced from rest by the road): within ±25 kN of
    # the static 41.4 kN (measured 26.3-63.6 kN; rolling on unbraked for 8 s the 0.5-s
    # windows reach 2.6-88 kN, so this is the ride's first half second, not a transient of
    # the start).
    _, c = _pre_onset(paper)
    st = _static(paper)
    for key, col in LOADS:
        assert c[col][0] == pytest.approx(st[key], rel=1e-3), key
    rear = c["tug_rear_normal_load_N"]
    assert np.max(np.abs(rear - st["tug_rear"])) < 25e3, (rear.min(), rear.max())


def test_mujoco_and_analytic_start_from_the_same_equilibrium(paper):
    # The two solves are independent (MuJoCo's generalized forces with the plant's
    # callbacks; the analytic right-hand side): on class C seed 1 their coordinates agree
    # within 1e-8 m / rad (the 3-8 mm road heights under the wheels; both Newton solves
    # stop at 1e-10, the finite-difference Jacobians are exact for these piecewise-linear
    # forces) and the start's vertical velocities within 1e-6 m/s (central differences
    # over ±1 mm of the same road).
    prof = terrain.load_runway("C", 1, paper.runway)
    s = sim.Simulation(paper, "class-c", "none", seed=1, profile=prof)
    y = A.AnalyticModel(paper, prof).initial_state()
    h = s.am.handles
    pairs = (("tug_z", "z1"), ("tug_pitch", "th1"), ("aircraft_z", "z2"), ("aircraft_pitch", "th2"),
             ("nlg_z", "z3"), ("mlg_z", "z4"))
    for mj, an in pairs:
        assert s.d.qpos[h.qpos[mj]] == pytest.approx(y[A.I[an]], abs=1e-8), mj
        assert s.d.qvel[h.dof[mj]] == pytest.approx(y[A.NQ + A.I[an]], abs=1e-6), mj
    # not the level geometry: the tug sits millimetres off it
    assert abs(y[A.I["z1"]]) > 1e-3


def test_analytic_start_is_at_rest_in_the_vertical_on_a_graded_runway(paper):
    # On the linear road the equilibrium rolls without acceleration: every vertical
    # acceleration at the start below 1e-6 m/s² (the accelerations of the level-runway
    # start are of order k·Δz/m = 5e6 N/m x 17 mm / 13 t = 7 m/s²).
    am = A.AnalyticModel(paper, _graded(paper))
    dy = am.rhs(0.0, am.initial_state())
    vert = [A.NQ + A.I[n] for n in A.VERTICAL]
    assert np.max(np.abs(dy[vert])) < 1e-6
