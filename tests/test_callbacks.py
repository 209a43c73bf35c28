"""The global MuJoCo callbacks are installed and removed in exactly one place."""

from __future__ import annotations

import ctypes

import mujoco
import pytest

from aeotts_mj.engines import callbacks
from aeotts_mj.laws import terrain


def _noop(m, d):
    pass


def test_installed_and_removed():
    assert mujoco.get_mjcb_passive() is None and mujoco.get_mjcb_control() is None
    with callbacks.installed("a", _noop, _noop):
        assert mujoco.get_mjcb_passive() is _noop and callbacks.current_owner() == "a"
    assert mujoco.get_mjcb_passive() is None and mujoco.get_mjcb_control() is None
    assert callbacks.current_owner() is None


def test_removed_when_the_body_raises():
    with pytest.raises(ZeroDivisionError):
        with callbacks.installed("a", _noop, _noop):
            1 / 0
    assert mujoco.get_mjcb_passive() is None and callbacks.current_owner() is None


def test_nesting_is_refused():
    with callbacks.installed("a", _noop, _noop):
        with pytest.raises(callbacks.CallbackConflict, match="already installed by 'a'"):
            with callbacks.installed("b", _noop, _noop):
                pass
        assert mujoco.get_mjcb_passive() is _noop  # the outer pair is untouched
    assert mujoco.get_mjcb_passive() is None


def test_exception_inside_a_callback_propagates_and_cleans_up():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint type='slide'/>"
                                       "<geom size='.1'/></body></worldbody></mujoco>")
    d = mujoco.MjData(m)

    def boom(m_, d_):
        raise RuntimeError("inside")

    with pytest.raises(RuntimeError, match="inside"):
        with callbacks.installed("a", boom, None):
            mujoco.mj_step(m, d)
    assert mujoco.get_mjcb_passive() is None
    mujoco.mj_step(m, d)  # a later simulation steps with no callback


def test_no_model_is_compiled_while_callbacks_are_installed(paper):
    """MuJoCo runs the installed callbacks inside ``MjSpec.compile()`` (measured with MuJoCo
    4.0.1: 'engine error: Python exception raised'); model.build refuses first, naming the
    owner, and works again once the simulation is done."""
    from aeotts_mj.engines import model
    profile = terrain.flat_profile(paper.runway)
    with callbacks.installed("sim-a", _noop, _noop):
        with pytest.raises(callbacks.CallbackConflict, match="sim-a"):
            model.build(paper, profile)
    assert model.build(paper, profile).mj.nv > 0


def test_a_c_function_pointer_is_installed_and_removed():
    """A ctypes function pointer (what plant_jit.native gives MuJoCo) goes through the same
    owner: installed as that object, removed on exit, and MuJoCo calls it in mj_step."""
    calls = []
    proto = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)
    native = proto(lambda m_, d_: calls.append(1))   # a C pointer, here to a ctypes thunk
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint type='slide'/>"
                                       "<geom size='.1'/></body></worldbody></mujoco>")
    d = mujoco.MjData(m)
    with callbacks.installed("c", native, None):
        assert mujoco.get_mjcb_passive() is native and callbacks.current_owner() == "c"
        mujoco.mj_step(m, d, nstep=3)
    assert len(calls) == 3                  # once per Euler step
    assert mujoco.get_mjcb_passive() is None and callbacks.current_owner() is None
