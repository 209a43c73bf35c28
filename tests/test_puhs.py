"""The PUHS clamp law (paper Eqs. 15-22) and its stiffness in the compiled model."""

from __future__ import annotations

import math

import mujoco
import pytest

from aeotts_mj.engines import callbacks
from aeotts_mj.laws import puhs
from aeotts_mj.engines.plant import Plant


def _geometry(a1=45.0, a2=45.0, d0=(0.01, 0.01, 0.001)):
    r1, r2 = math.radians(a1), math.radians(a2)
    return ((-math.cos(r1), math.sin(r1)), (math.cos(r2), math.sin(r2)), (0.0, 1.0)), d0


def test_no_force_when_separated():
    normals, d0 = _geometry()
    # wheel lifted 5 cm out of the clamp: every deformation is negative
    ft, fgf, forces = puhs.clamp_forces(0.0, 0.05, 0.0, 0.0, normals, d0, 2e6, 900.0)
    assert forces == (0.0, 0.0, 0.0) and ft == 0.0 and fgf == 0.0
    # compressed but separating fast: the damper may not pull
    assert puhs.contact_force(0.001, -10.0, 2e6, 900.0) == 0.0


def test_symmetric_clamp_at_rest_gives_zero_towing_force():
    normals, d0 = _geometry()
    ft, fgf, forces = puhs.clamp_forces(0.0, 0.0, 0.0, 0.0, normals, d0, 2e6, 900.0)
    assert ft == pytest.approx(0.0, abs=1e-9)
    assert forces[0] == pytest.approx(forces[1])
    assert fgf == pytest.approx(sum(f * n[1] for f, n in zip(forces, normals)))


@pytest.mark.parametrize("a1,a2", [(45.0, 45.0), (30.0, 60.0), (20.0, 35.0)])
def test_longitudinal_stiffness_of_the_law(a1, a2):
    normals, d0 = _geometry(a1, a2)
    h = 1e-6
    fp = puhs.clamp_forces(h, 0.0, 0.0, 0.0, normals, d0, 2e6, 0.0)[0]
    fm = puhs.clamp_forces(-h, 0.0, 0.0, 0.0, normals, d0, 2e6, 0.0)[0]
    k = -(fp - fm) / (2 * h)
    # linear law: only round-off separates the finite difference from the closed form
    assert k == pytest.approx(puhs.longitudinal_stiffness(2e6, a1, a2), rel=1e-6)


def test_longitudinal_stiffness_in_the_compiled_model(flat_model, paper):
    """Move the aircraft's carrier relative to the tug; dFt/dx from the plant forces."""
    am = flat_model
    d = am.home()
    d.qvel[:] = 0.0
    pl = Plant(am)
    ix = am.handles.qpos["aircraft_x"]
    h = 1e-5
    out = []
    with callbacks.installed("test", pl.passive, pl.control):
        for s in (h, -h):
            d.qpos[ix] = s
            mujoco.mj_forward(am.mj, d)
            out.append(pl.Ft)
    k = -(out[0] - out[1]) / (2 * h)
    pu = paper.puhs
    expected = puhs.longitudinal_stiffness(pu.contact_stiffness, pu.front_angle, pu.rear_angle)
    # the sites of the compiled MJCF define the normals; they are exact to round-off
    assert k == pytest.approx(expected, rel=1e-6)
    assert am.puhs.angles_deg == pytest.approx((pu.front_angle, pu.rear_angle), abs=1e-9)
