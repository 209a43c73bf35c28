"""Tests of aeotts_mj/engines/plant_jit.py: the compiled force laws cannot drift from the Python ones.

The Python code (``laws/lugre.py``, ``laws/puhs.py``, ``plant.Plant.passive``) is the
reference; the compiled code is numba's translation of the same kernel functions plus
``plant_jit.passive_arrays``. Compared here on a grid of kernel inputs, on random plant
states, and on a full braking case; the selection switch and the fallback are checked too.
"""

from __future__ import annotations

import ctypes
import dataclasses
import gc
import itertools
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from aeotts_mj.core.errors import UserError
from aeotts_mj.core.params import Params, apply_overrides
from aeotts_mj.engines import callbacks, plant, plant_jit
from aeotts_mj.laws import lugre
from aeotts_mj.loop.simulation import Simulation

numba = pytest.importorskip("numba")
P = apply_overrides(Params(), {"sensing": {"model": "oracle"}})   # the paper's oracle loop (the numbers below are its)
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


COLUMN_REL = 1e-9
"""A short case's columns, native against Python plant, per column relative to its largest
magnitude. Measured: identical bits in every column; 1e-9 is CASE_REL's allowance for libm
roundings, while a commit of the bristles one step early or late (the native callback's
own bookkeeping) moves the tyre forces by percent."""


def _sim(kernel: str, monkeypatch) -> Simulation:
    monkeypatch.setenv(plant_jit.KERNEL_ENV, kernel)
    s = Simulation(P, "standard", "opt-fuzzy", seed=1)
    assert s.plant.kernel == kernel
    return s


def _case(kernel: str, monkeypatch):
    s = _sim(kernel, monkeypatch)
    metrics = s.run().metrics()
    if kernel == "compiled" and plant_jit.native() is not None:
        assert s.plant._native is not None      # the C callback stepped this case
    return metrics


@pytest.mark.slow
def test_compiled_and_python_plants_give_the_same_braking_case(law, monkeypatch):
    ref = _case("python", monkeypatch)
    got = _case("compiled", monkeypatch)
    for key in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m", "stop_time_s"):
        assert got[key] == pytest.approx(ref[key], rel=CASE_REL), key


@pytest.fixture(scope="module")
def native():
    nat = plant_jit.native()
    if nat is None:
        pytest.skip("the native callback is unavailable here (one line on stderr said why)")
    return nat


def _assert_same_columns(got, ref):
    assert set(got.columns) == set(ref.columns)
    for key, x in ref.columns.items():
        x, y = np.asarray(x, dtype=float), np.asarray(got.columns[key], dtype=float)
        scale = float(np.max(np.abs(x))) if x.size else 0.0
        np.testing.assert_allclose(y, x, rtol=0.0, atol=COLUMN_REL * scale, err_msg=key)


def test_native_callback_matches_python_on_a_short_case(native, monkeypatch):
    """1 s of the standard opt-fuzzy case (brake onset inside it): every column of the
    native plant (one mj_step(nstep=N) a period, the bristle commit in the C callback)
    against the pure-Python plant (N × mj_step + commit)."""
    duration = 1.0
    ref = _sim("python", monkeypatch).run(duration)
    s = _sim("compiled", monkeypatch)
    got = s.run(duration)
    assert s.plant._native is not None
    _assert_same_columns(got, ref)
    # the C function ran once per physics step, once per period's readout and once at the
    # start (MuJoCo calls mjcb_passive once per mj_forward, and Euler's mj_step is one)
    periods = len(got.columns["time_s"]) - 1
    assert s.plant._clock[plant_jit.C_CALLS] == got.meta["physics_steps"] + periods + 1


def test_compiled_kernel_from_a_python_callback_when_native_is_unavailable(native, monkeypatch):
    """The fallback between the two: the compiled kernel called from a Python callable and
    the Python loop of steps and commits gives the same columns."""
    ref = _sim("python", monkeypatch).run(0.3)
    monkeypatch.setitem(plant_jit._STATE, "native", None)
    s = _sim("compiled", monkeypatch)
    assert s.plant._native is None
    _assert_same_columns(s.run(0.3), ref)


def test_mjdata_offsets_locate_the_simulation_data_fields(native):
    """The offsets found on the probe model, checked on a simulation's own MjData: the word
    at the userdata offset is that array's address, the double at the time offset follows
    mj_step's clock."""
    s = Simulation(P, "standard", "none", seed=1)
    u, t = plant_jit.mjdata_offsets()
    assert ctypes.c_int64.from_address(s.d._address + u).value == s.d.userdata.ctypes.data
    mujoco.mj_step(s.m, s.d, nstep=3)
    assert ctypes.c_double.from_address(s.d._address + t).value == s.d.time > 0.0


def test_native_callback_leaves_other_data_alone(native):
    """The callback is process-global: on an MjData whose userdata does not hold a plant's
    table (zero, or no userdata at all), it must change nothing. Compared with the same
    steps taken with no callback installed."""
    s = Simulation(P, "standard", "none", seed=1)
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint type='slide'/><geom size='.1'/>"
                                           "</body></worldbody></mujoco>")
    for m in (s.m, other):
        a, b = mujoco.MjData(m), mujoco.MjData(m)
        with callbacks.installed("test", native["callback"], None):
            mujoco.mj_step(m, a, nstep=5)
        mujoco.mj_step(m, b, nstep=5)
        np.testing.assert_array_equal(a.qpos, b.qpos)
        np.testing.assert_array_equal(a.qfrc_passive, b.qfrc_passive)


def test_a_reset_userdata_is_a_failed_step_not_missing_forces(native):
    """mj_resetData zeroes userdata: the callback then does nothing, and the stepper says so."""
    s = Simulation(P, "standard", "none", seed=1)
    passive, control, step = s.plant.stepper(s.d)
    with callbacks.installed("test", passive, control):
        step(s.m, s.d, 2)                       # bound: runs
        s.d.userdata[:] = 0.0
        with pytest.raises(RuntimeError, match="userdata"):
            step(s.m, s.d, 2)


def test_a_plant_that_lets_its_data_go_clears_the_address(native):
    """The table lives in the plant: rebinding to another MjData, or the plant's end, zeroes
    the userdata it had written, so that the callback never follows a dead address."""
    s = Simulation(P, "standard", "none", seed=1)
    pl, d = s.plant, s.d
    pl.stepper(d)
    assert pl.native and d.userdata.view(np.int64)[plant_jit.U_TABLE] == pl._tab.ctypes.data
    pl.stepper(mujoco.MjData(s.m))                 # bound elsewhere
    assert not d.userdata.any()
    d2 = pl._d
    del s, pl
    gc.collect()
    assert not d2.userdata.any()
