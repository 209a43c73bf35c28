"""Tests of aeotts_mj/engines/plant_jit.py: the compiled force laws cannot drift from the Python ones.

The Python code (``laws/lugre.py``, ``laws/puhs.py``, ``plant.Plant.passive``) is the
reference; the compiled code is numba's translation of the same kernel functions plus
``plant_jit.passive_arrays``. Compared here on a grid of kernel inputs, on random plant
states, and on a full braking case; the selection switch and the fallback are checked too.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import subprocess
import sys

import numpy as np
import pytest

from aeotts_mj.core.errors import UserError
from aeotts_mj.core.params import Params
from aeotts_mj.engines import plant, plant_jit
from aeotts_mj.laws import lugre
from aeotts_mj.loop.simulation import Simulation

numba = pytest.importorskip("numba")
P = Params()
EPS = np.finfo(float).eps
KERNEL_REL = 4 * EPS
"""Compiled against Python kernel, per value: the same operations in the same order give the
same double (numba does not fuse a·b + c without fastmath); 4 eps admits a libm whose exp
or pow rounds differently in the last place, nothing more."""
CASE_REL = 1e-9
"""Case metrics, compiled against Python plant. Measured: identical bits (standard, wet,
class-c). 1e-9 leaves room for libm roundings amplified by the closed loop (a 1e-9
relative shift of g moved the peak NLG force by 3e-9, so ulp-level roundings stay near
1e-15), while a drift of the law does not fit: the 1e-9 offset on g that the plant once
had moved the peak by 3e-9, and a mistyped coefficient by orders more."""


@pytest.fixture(scope="module")
def law():
    law = plant_jit.compiled_law()
    if law is None:
        pytest.skip("the compiled kernel is unavailable here (one line on stderr said why)")
    return law


def test_compiled_kernel_matches_python_over_a_grid(law):
    for name in ("tug", "main"):
        s0, s1, s2, muc, dmu, ivs, psi, kap = lugre.constants(getattr(P, f"{name}_tire"))
        for v_r, wR, sc, z, psi_ in itertools.product((-9.0, -0.3, -1e-6, 0.0, 2e-3, 1.5), (0.0, 0.7, 11.1),
                                                      (0.0, 0.05, 1.0), (-1e-3, 0.0, 4e-4), (psi, 1.0)):
            g = lugre.stribeck_g(v_r, sc, muc, dmu, ivs, psi_)
            assert law["stribeck_g"](v_r, sc, muc, dmu, ivs, psi_) == pytest.approx(g, rel=KERNEL_REL, abs=0.0)
            beta = lugre.bristle_beta(v_r, wR, g, s0, kap)
            assert law["bristle_beta"](v_r, wR, g, s0, kap) == pytest.approx(beta, rel=KERNEL_REL, abs=0.0)
            for dt in (1e-3, 0.01):
                zn = lugre.bristle_update(z, v_r, beta, dt)
                assert law["bristle_update"](z, v_r, beta, dt) == pytest.approx(zn, rel=KERNEL_REL, abs=1e-300)


def test_compiled_clamp_matches_python(law):
    normals = ((-0.8, 0.6), (0.8, 0.6), (0.0, 1.0))
    for rx, rz, vx, vz in itertools.product((-2e-3, 0.0, 1e-3), (-1e-3, 5e-4), (-0.1, 0.2), (-0.05, 0.0)):
        a = law["clamp_forces"](rx, rz, vx, vz, normals, (2e-3, 2e-3, 1e-3), 2e6, 2e4)
        b = plant_jit.puhs.clamp_forces(rx, rz, vx, vz, normals, (2e-3, 2e-3, 1e-3), 2e6, 2e4)
        np.testing.assert_allclose(np.r_[a[0], a[1], a[2]], np.r_[b[0], b[1], b[2]], rtol=KERNEL_REL, atol=0.0)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_compiled_passive_matches_python_on_random_states(law, seed):
    """plant_jit.passive_arrays: compiled against the same function run by CPython."""
    a = plant_jit._self_check_inputs(seed)
    b = plant_jit._self_check_inputs(seed)
    plant_jit.passive_arrays(*a)
    law["passive_arrays"](*b)
    for i in (4, 5, 9, 14):                 # qfrc, ctrl, wheel state, outputs
        scale = np.max(np.abs(a[i]))
        # each entry is a short sum of products of the kernel's values: a few roundings of
        # the largest term at most
        np.testing.assert_allclose(b[i], a[i], rtol=0.0, atol=16 * EPS * scale)


def test_every_wheel_field_has_a_column():
    assert set(plant._STATE_COLUMNS) == {f.name for f in dataclasses.fields(plant.WheelState)}
    assert len(set(plant._STATE_COLUMNS.values())) == plant_jit.S_N


def test_unknown_kernel_name_is_a_user_error(monkeypatch):
    monkeypatch.setenv(plant_jit.KERNEL_ENV, "fortran")
    with pytest.raises(UserError, match="AEOTTS_KERNEL must be one of python, compiled"):
        plant_jit.choice()
    assert plant_jit.choice("python") == "python"


def test_missing_numba_falls_back_with_one_line():
    code = ("import sys; sys.modules['numba'] = None\n"
            "from aeotts_mj.engines import plant_jit\n"
            "print(plant_jit.choice(), plant_jit.choice())\n")
    env = dict(os.environ)
    env.pop(plant_jit.KERNEL_ENV, None)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["python", "python"]
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "pure-Python" in lines[0] and "numba" in lines[0]


def _case(kernel: str, monkeypatch):
    monkeypatch.setenv(plant_jit.KERNEL_ENV, kernel)
    s = Simulation(P, "standard", "opt-fuzzy", seed=1)
    assert s.plant.kernel == kernel
    return s.run().metrics()


@pytest.mark.slow
def test_compiled_and_python_plants_give_the_same_braking_case(law, monkeypatch):
    ref = _case("python", monkeypatch)
    got = _case("compiled", monkeypatch)
    for key in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m", "stop_time_s"):
        assert got[key] == pytest.approx(ref[key], rel=CASE_REL), key
