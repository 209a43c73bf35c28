"""The public controller interface (aeotts_mj.control.interface): the paper's controllers on it, what a
controller is given, and every bad input from a user's controller code."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from aeotts_mj.control import estimator as E, interface as I, tune
from aeotts_mj.core.params import CONTROLLERS, ParamError
from aeotts_mj.loop.simulation import Simulation, SimulationFailed

from conftest import cli_env

FAIL_AT_S = 0.1
"""Simulated time from which the misbehaving controllers below misbehave [s]: ten control
periods, so that the partial result has rows before the failure."""

PERIOD_TOL_S = 0.0101
"""The failure must be reported within one control period (10 ms, the paper preset's) of the
period in which the controller misbehaved, plus rounding of the time sum."""


# ------------------------------------------------------------- the paper's controllers
@pytest.mark.parametrize("name", CONTROLLERS)
def test_builtin_controllers_implement_the_interface(paper, name):
    ctl = tune.make_tuned_controller(name, paper, 0.01)
    assert isinstance(ctl, I.Controller)
    m = I.Measurements(t=0.0, t_onset=0.5, estimate=None, omega_meas=(20.0, 20.0, 14.0),
                       brake_pressure_Pa=(0.0, 0.0), brake_torque_Nm=(0.0, 0.0), speed_meas=8.0,
                       oracle=I.Oracle((1.9e5, 1.2e5, 4e5), (1.0, 1.0, 1.0)))
    cmd = ctl.step(m)
    # before the brake onset every built-in controller commands exactly 0 Pa
    assert type(cmd) is I.Command and (cmd.front_Pa, cmd.rear_Pa) == (0.0, 0.0)
    assert set(cmd.diagnostics) == set(I.RECORDED_DIAGNOSTICS)


def test_ukf_implements_the_estimator_interface():
    assert issubclass(E.UKFEstimator, I.Estimator)
    assert E.Estimate is I.Estimate
    assert I.INTERFACE_VERSION == "2"   # version 2: the onboard sensing model (interface.INTERFACE_VERSION)


def test_interface_records_are_frozen():
    cmd = I.Command(1.0, 2.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cmd.front_Pa = 3.0


# ------------------------------------------------------------- what a controller is given
class _Spy:
    calls: list = []

    def __init__(self, params, period_s):
        self.period_s = period_s

    def step(self, *args, **kwargs):
        type(self).calls.append((args, kwargs))
        return I.Command(0.0, 0.0, {"my_signal": 1.5})


def _leaves(obj, path="m"):
    """Every value reachable through the fields of the interface's dataclasses and tuples."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from _leaves(getattr(obj, f.name), f"{path}.{f.name}")
    elif isinstance(obj, tuple):
        for i, v in enumerate(obj):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, obj


def test_controller_receives_only_measurements(paper):
    _Spy.calls = []
    s = Simulation(paper, "standard", _Spy, 1)
    assert s.controller.period_s == pytest.approx(paper.sim.timestep * paper.sim.control_substeps, rel=1e-12)
    r = s.run(0.6)
    assert len(_Spy.calls) == len(r) - 1                    # one call per control period
    for args, kwargs in _Spy.calls:
        assert kwargs == {} and len(args) == 1 and type(args[0]) is I.Measurements
    m = _Spy.calls[-1][0][0]
    # the fields the interface documents, nothing more (no MjData, model or plant)
    assert [f.name for f in dataclasses.fields(m)] == ["t", "t_onset", "estimate", "omega_meas",
                                                       "brake_pressure_Pa", "brake_torque_Nm",
                                                       "speed_meas", "oracle", "sensing"]
    assert m.sensing == "oracle" and m.oracle is not None     # the paper's model's sensing
    assert not hasattr(m, "__dict__")                       # slots: nothing can be attached
    for path, v in _leaves(m):
        # plain numbers only (numpy.float64 is a float): no array, MuJoCo or plant object;
        # the one string is the sensing model's name
        if path.endswith("sensing"):
            continue
        assert v is None or isinstance(v, (float, int)), f"{path} is a {type(v).__name__}"
    assert type(m.estimate) is I.Estimate and type(m.oracle) is I.Oracle
    # the extra diagnostic is recorded in memory, not in the CSV's fixed columns
    assert r.columns["diag_my_signal"][1:] == pytest.approx([1.5] * (len(r) - 1), abs=0.0)
    assert "diag_my_signal" not in r.to_csv_text()


# ------------------------------------------------------------- loading: bad input
def _write(tmp_path, body, name="user_ctl.py"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(body), encoding="utf-8")
    return p


GOOD = """
from aeotts_mj import Command
class Good:
    def __init__(self, params, period_s):
        pass
    def step(self, m):
        return Command(0.0, 0.0)
class NoStep:
    def __init__(self, params, period_s):
        pass
class Boom:
    def __init__(self, params, period_s):
        raise RuntimeError("no gains for this tug")
    def step(self, m):
        return Command(0.0, 0.0)
NOT_A_CLASS = 3
"""


@pytest.mark.parametrize("spec,words", [
    ("{dir}/missing.py:Good", ["file not found", "missing.py"]),
    ("no_such_pkg_xyz.mod:Good", ["no module", "no_such_pkg_xyz"]),
    ("{file}:Absent", ["has no Absent"]),
    ("{file}:NoStep", ["NoStep", "no step"]),
    ("{file}:NOT_A_CLASS", ["not a class"]),
    ("{file}", ["expected path/to/file.py:ClassName"]),
    ("{file}:", ["expected path/to/file.py:ClassName"]),
])
def test_load_controller_bad_input(tmp_path, spec, words):
    p = _write(tmp_path, GOOD)
    spec = spec.format(dir=tmp_path, file=p)
    with pytest.raises(ParamError) as exc:
        I.load_controller(spec)
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_load_controller_file_and_module(tmp_path, monkeypatch):
    p = _write(tmp_path, GOOD, "my_user_mod.py")
    assert I.load_controller(f"{p}:Good").__name__ == "Good"
    monkeypatch.syspath_prepend(str(tmp_path))
    assert I.load_controller("my_user_mod:Good").__name__ == "Good"


def test_load_controller_file_that_raises(tmp_path):
    p = _write(tmp_path, "raise ImportError('needs torch')\n")
    with pytest.raises(ParamError, match="cannot load .*needs torch"):
        I.load_controller(f"{p}:Good")


def test_constructor_that_raises_is_bad_input(tmp_path, paper):
    cls = I.load_controller(f"{_write(tmp_path, GOOD)}:Boom")
    with pytest.raises(ParamError) as exc:
        I.controller_factory(cls)("Boom", paper, 0.01)
    assert "Boom" in str(exc.value) and "no gains for this tug" in str(exc.value)


# ------------------------------------------------------------- run time: failures
def _bad(kind):
    class Bad:
        def __init__(self, params, period_s):
            self.p_max = params.brakes.tug_pressure_max

        def step(self, m):
            if m.t < FAIL_AT_S:
                return I.Command(0.0, 0.0)
            if kind == "raises":
                raise ZeroDivisionError("gain schedule at zero speed")
            return {"nan": I.Command(math.nan, 0.0), "negative": I.Command(0.0, -1.0),
                    "above": I.Command(self.p_max * (1 + 1e-9), 0.0), "tuple": (0.0, 0.0, {}),
                    "diag": I.Command(0.0, 0.0, {"required_force_N": "lots"})}[kind]
    Bad.__name__ = f"Bad_{kind}"
    return Bad


@pytest.mark.parametrize("kind,words", [
    ("raises", ["step raised ZeroDivisionError", "gain schedule"]),
    ("nan", ["front brake pressure", "nan"]),
    ("negative", ["rear brake pressure", "-1.0"]),
    ("above", ["front brake pressure", "tug_pressure_max"]),
    ("tuple", ["returned tuple", "Command"]),
    ("diag", ["diagnostics"]),
])
def test_misbehaving_step_is_a_simulation_failure(paper, kind, words):
    cls = _bad(kind)
    with pytest.raises(SimulationFailed) as exc:
        Simulation(paper, "standard", cls, 1).run(0.5)
    e = exc.value
    msg = str(e)
    assert f"controller Bad_{kind}" in msg and "\n" not in msg
    for w in words:
        assert w in msg
    assert FAIL_AT_S - 1e-9 <= e.time_s <= FAIL_AT_S + PERIOD_TOL_S
    r = e.result
    assert r.partial and r.failure == msg.split(": ", 1)[1]
    # the rows before the failing period, none after it
    assert r.columns["time_s"][-1] < e.time_s and len(r) >= 10


# ------------------------------------------------------------- CLI: exit codes
def _cli(args, cwd):
    return subprocess.run([sys.executable, "-m", "aeotts_mj", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600, env=cli_env())


def test_cli_missing_controller_file_exit_2(tmp_path):
    r = _cli(["run", "--controller", "nowhere.py:Ctl", "--duration", "0.2", "--quiet"], tmp_path)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "nowhere.py" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "aeotts-out").exists()


def test_cli_unknown_builtin_name_exit_2(tmp_path):
    r = _cli(["run", "--controller", "bang-bang", "--quiet"], tmp_path)
    assert r.returncode == 2 and "bang-bang" in r.stderr and r.stderr.count("\n") == 1


def test_cli_crosscheck_refuses_a_user_controller_exit_2(tmp_path):
    r = _cli(["crosscheck", "--controller", "x.py:Ctl"], tmp_path)
    assert r.returncode == 2 and "x.py:Ctl" in r.stderr and r.stderr.count("\n") == 1


RAISES = """
from aeotts_mj import Command, Controller
class Raises(Controller):
    def step(self, m):
        if m.t >= 0.1:
            raise KeyError("slip_table")
        return Command(0.0, 0.0)
"""


@pytest.mark.parametrize("debug", [False, True])
def test_cli_step_that_raises_exit_3_partial(tmp_path, debug):
    _write(tmp_path, RAISES, "raises_controller.py")
    r = _cli(["run", "--controller", "raises_controller.py:Raises", "--duration", "0.3", "--quiet",
              "--out", "out"] + (["--debug"] if debug else []), tmp_path)
    assert r.returncode == 3
    assert "controller Raises" in r.stderr and "t = 0.1" in r.stderr and "slip_table" in r.stderr
    assert ("Traceback" in r.stderr) == debug
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert files == ["paper_standard_Raises_seed1.partial.csv"]
    assert (tmp_path / "out" / files[0]).read_text(encoding="utf-8").startswith("# PARTIAL")


# ------------------------------------------------------------- a user's estimator
UKF_SUBCLASS = """
from aeotts_mj.control.estimator import UKFEstimator
class MyUKF(UKFEstimator):
    '''The package's UKF, as a user's estimator class: the public path must give the same run.'''
"""

BAD_ESTIMATORS = """
import math
from aeotts_mj import Estimate, Estimator
class Raises(Estimator):
    def step(self, t, accel, omega, normal_loads, tug_brake_torques, scales, braking):
        if t >= 0.1:
            raise ZeroDivisionError("covariance")
        return None
class NaNForce(Estimator):
    def step(self, t, accel, omega, normal_loads, tug_brake_torques, scales, braking):
        return Estimate(t, math.nan, 11.1, 11.1, 0, 0, 0, 0, 0, 0, 0, 0) if t >= 0.1 else None
class WrongType(Estimator):
    def step(self, t, accel, omega, normal_loads, tug_brake_torques, scales, braking):
        return {"Ft": 0.0} if t >= 0.1 else None
class NoStep:
    pass
class BadInit(Estimator):
    def __init__(self, params, period_s, statics):
        raise RuntimeError("no calibration file")
    def step(self, *a):
        return None
"""


@pytest.mark.slow
def test_user_estimator_through_the_public_path_equals_the_builtin_ukf(tmp_path, paper):
    """The UKF loaded as a user's class (a subclass adding nothing) runs the same case as the
    built-in path to the last bit: the public estimator interface has no back door."""
    _write(tmp_path, UKF_SUBCLASS, "my_ukf.py")
    a = Simulation(paper, "standard", "opt-fuzzy", 1).run(1.6)
    b = Simulation(paper, "standard", "opt-fuzzy", 1, estimator=f"{tmp_path / 'my_ukf.py'}:MyUKF").run(1.6)
    for k in ("ft_N", "ft_est_N", "brake_pressure_rear_Pa", "aircraft_speed_est_mps"):
        assert np.array_equal(a.columns[k], b.columns[k], equal_nan=True), k


@pytest.mark.parametrize("cls, words", [
    ("Raises", ["estimator Raises", "step raised ZeroDivisionError", "covariance"]),
    ("NaNForce", ["estimator NaNForce", "Ft = nan", "not a finite number"]),
    ("WrongType", ["estimator WrongType", "returned dict", "Estimate or None"]),
])
def test_user_estimator_that_fails_ends_the_run_as_a_failure(tmp_path, paper, cls, words):
    _write(tmp_path, BAD_ESTIMATORS, "bad_est.py")
    sim = Simulation(paper, "standard", "none", 1, estimator=f"{tmp_path / 'bad_est.py'}:{cls}")
    with pytest.raises(SimulationFailed) as e:
        sim.run(0.5)
    msg = str(e.value)
    assert "\n" not in msg and all(w in msg for w in words), msg
    # the period at t = 0.1 s fails: the rows before it are kept, marked partial
    assert e.value.result.partial and e.value.result.columns["time_s"][-1] < 0.1 + 1e-9


@pytest.mark.parametrize("spec, words", [
    ("{dir}/bad_est.py:NoStep", ["estimator", "NoStep", "has no step"]),
    ("{dir}/bad_est.py:Absent", ["estimator", "has no Absent"]),
    ("{dir}/nowhere.py:X", ["estimator", "file not found"]),
    ("{dir}/bad_est.py:BadInit", ["estimator BadInit", "constructor", "no calibration file"]),
])
def test_user_estimator_bad_input_is_a_param_error(tmp_path, paper, spec, words):
    _write(tmp_path, BAD_ESTIMATORS, "bad_est.py")
    with pytest.raises(ParamError) as e:
        Simulation(paper, "standard", "none", 1, estimator=spec.format(dir=tmp_path))
    assert all(w in str(e.value) for w in words), str(e.value)


def test_cli_user_estimator_exit_codes(tmp_path):
    """--estimator: a class that cannot be loaded is exit 2 (one line); one whose step raises
    is exit 3 with the estimator named and the partial CSV (named for the estimator)."""
    _write(tmp_path, BAD_ESTIMATORS, "bad_est.py")
    r = _cli(["run", "--controller", "none", "--estimator", "bad_est.py:NoStep", "--quiet"], tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "NoStep" in r.stderr, r.stderr
    r = _cli(["run", "--controller", "none", "--estimator", "bad_est.py:Raises", "--duration", "0.3",
              "--quiet", "--out", "out"], tmp_path)
    assert r.returncode == 3 and "estimator Raises" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["paper_standard_none_seed1_est-Raises.partial.csv"]
