"""The public interface of a follow-up braking controller and of a state estimator (version 1).

A controller is a class built once per run with the parameter set and the control
period, whose :meth:`Controller.step` is called once per control period with the period's
:class:`Measurements` and returns a :class:`Command`::

    class MyController:
        def __init__(self, params, period_s):      # once, at the start of a run
            ...
        def step(self, m: Measurements) -> Command:
            return Command(front_Pa=..., rear_Pa=..., diagnostics={"required_force_N": ...})

It is given only what the tug measures or estimates: the estimator's output
(:class:`Estimate`), the measured wheel spin rates, the tug brakes' pressures and torque
capacities and the measured tug speed. Inputs no tug has (the true tyre normal loads and
the true surface friction scales, which the paper's controllers use as its inputs u) are
in the separate field :attr:`Measurements.oracle`, None unless the run's sensing model
gives them (:data:`SENSING_MODELS`). Nothing of the simulator (MuJoCo data, the plant,
the model) is reachable from a :class:`Measurements`.

The paper's three controllers and ``none`` (:func:`aeotts_mj.control.controllers.make_controller`)
and the UKF (:func:`aeotts_mj.control.estimator.make_estimator`) implement this interface, and a
run calls them through it exactly as it calls a user's class
(``aeotts run --controller path/to/file.py:ClassName``, :func:`load_controller`).

A command outside [0, ``params.brakes.tug_pressure_max``] Pa, a NaN, anything but a
:class:`Command`, or an exception from ``step`` ends the run as a simulation failure
(``core.errors.SimulationFailed``: exit 3 on the command line, the partial result marked partial)
naming the controller's class.

This module imports nothing of the package but :mod:`aeotts_mj.core.params` (the exception of
bad input, and :func:`longitudinal_masses`, the tug's and aircraft's masses m1, m2 [kg]
every model uses, re-exported for controllers), so that a user's controller file can
import it cheaply.
"""

from __future__ import annotations

import abc
import importlib
import math
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from aeotts_mj.core.params import ParamError, Params, longitudinal_masses

__all__ = ["INTERFACE_VERSION", "SENSING_MODELS", "DEFAULT_SENSING", "RECORDED_DIAGNOSTICS",
           "Estimate", "Oracle", "OnboardReadings", "Measurements", "Command", "Controller", "Estimator",
           "CommandError", "check_command", "load_controller", "controller_factory",
           "controller_label", "controller_file_label", "load_estimator", "estimator_factory",
           "EstimateError", "check_estimate", "longitudinal_masses"]

INTERFACE_VERSION = "2"
"""Version of this interface. A change of a field's name, meaning or unit, or of a method's
signature, makes a new version; adding an optional field does not. Version 2 (the
``onboard`` sensing model): under it :attr:`Measurements.oracle` is None,
:attr:`Measurements.t_onset` is the onset as the tug knows it (inf before), the main
wheel's entry of ``omega_meas`` is NaN without a data link, and an :class:`Estimator`
gets None for the normal loads and the surface scales; the :class:`Estimate` gains the
optional load and friction estimates. A version-1 controller runs unchanged under
``oracle``."""

SENSING_MODELS = ("oracle", "onboard")
"""The sensing models (``SensingParams.model``; docs/sensing.md): ``"oracle"`` gives
:attr:`Measurements.oracle` (the true tyre normal loads and surface friction scales, the
paper's inputs u) and the true brake onset; ``"onboard"`` gives only what the tug measures
(``oracle=None``): its loads and the friction are estimated."""

DEFAULT_SENSING = "oracle"
"""The sensing model of a parameter set that does not name one (the paper's: its
controllers take the loads and the surface as known inputs)."""

RECORDED_DIAGNOSTICS = {
    "required_force_N": "required_force_N",
    "slip_target_front": "tug_front_slip_target",
    "slip_target_rear": "tug_rear_slip_target",
}
"""Diagnostics keys written to the run's CSV columns (key -> column): the total tug
braking force demanded [N] and the target slips of the front and rear tug wheels [-]
(absent keys are recorded as 0). Any other key is kept in the run's in-memory columns
(``Result.columns``) as ``diag_<key>``, not in the CSV."""


# ------------------------------------------------------------------ data
@dataclass(frozen=True, slots=True)
class Estimate:
    """One estimate of the train's longitudinal state (SI units), as the UKF gives it.

    Attributes
    ----------
    t : float
        Time of the estimate [s].
    Ft : float
        Towing force on the NLG, world-horizontal, > 0 when the tug pulls [N]; equal to ``H``.
    v1, v2 : float
        Tug and aircraft speeds ẋ1, ẋ2 [m/s].
    x1, x2 : float
        Tug and aircraft positions, world x, 0 at the start [m].
    F1, F2, F3 : float
        Braking forces of the tug front, tug rear and aircraft main tyres, > 0 backwards,
        means over the last estimator step [N].
    a1, a2 : float
        Filtered accelerations ẍ1, ẍ2 over the last step, < 0 when braking [m/s²].
    H : float
        World-horizontal coupling force [N].
    Ft_axis : float
        The towing force along the tug's axis [N] (the UKF's state).
    N1, N2 : float or None
        Estimated normal loads of the tug's front and rear tyres [N] (``onboard``; None
        when the loads are given, ``oracle``).
    s1, s2 : float or None
        Estimated surface friction scales under the tug's front and rear tyres [-]
        (``onboard``: the conservative prior until the estimate is excited).
    s_excited : bool or None
        Whether the friction estimate is excited (observable) this step.
    """

    t: float
    Ft: float
    v1: float
    v2: float
    x1: float
    x2: float
    F1: float
    F2: float
    F3: float
    a1: float
    a2: float
    H: float
    Ft_axis: float = 0.0
    N1: float | None = None
    N2: float | None = None
    s1: float | None = None
    s2: float | None = None
    s_excited: bool | None = None

    def __iter__(self):
        """The values of the thirteen state fields t … Ft_axis in their order (as the named
        tuple of before version 1); the optional onboard estimates N1 … s_excited are not
        part of it."""
        return iter([getattr(self, name) for name in _STATE_FIELDS])


_STATE_FIELDS = ("t", "Ft", "v1", "v2", "x1", "x2", "F1", "F2", "F3", "a1", "a2", "H", "Ft_axis")
"""The fields of an :class:`Estimate` that every estimator gives (its iteration order)."""


@dataclass(frozen=True, slots=True)
class Oracle:
    """Inputs no tug measures, given only by the ``"oracle"`` sensing model.

    Attributes
    ----------
    normal_loads_N : (float, float, float)
        True tyre normal loads F_N1, F_N2, F_N3 of the tug front, tug rear and aircraft
        main wheels [N] (the paper's inputs u).
    friction_scales : (float, float, float)
        True surface friction scale of each of those wheels [-] (1 dry; the wet surface's
        factor on a wet runway).
    """

    normal_loads_N: tuple[float, float, float]
    friction_scales: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class OnboardReadings:
    """The optional onboard sensors' readings of one period, given to an estimator whose
    ``step`` takes a ``readings`` keyword (``onboard`` sensing, docs/sensing.md).

    Attributes
    ----------
    axle_deflection_m : (float, float) or None
        Radial deflections of the tug's front and rear tyres [m] (``sensing.axle_deflection``).
    clamp_force_N : float or None
        The clamp load cell's towing force [N] (``sensing.clamp_load_cell``).
    """

    axle_deflection_m: tuple[float, float] | None = None
    clamp_force_N: float | None = None


@dataclass(frozen=True, slots=True)
class Measurements:
    """What the tug measures and estimates in one control period.

    Attributes
    ----------
    t : float
        Time at the end of the period's physics steps [s].
    t_onset : float
        The pilot's brake onset as the tug knows it [s]: the true onset
        (``params.sim.brake_onset``) under ``oracle``; under ``onboard`` the data link's
        report (onset + latency) or, without a link, the time the estimator detected the
        aircraft's braking (:func:`aeotts_mj.control.onset.OnsetDetector`); ``inf`` before.
    estimate : Estimate or None
        The estimator's output for this period (None: the run has no estimator).
    omega_meas : (float, float, float)
        Measured spin rates of the tug front, tug rear and aircraft main wheels [rad/s]
        (``onboard``: the main wheel's from the data link, NaN without one).
    brake_pressure_Pa : (float, float)
        Pressures of the tug's front and rear brakes [Pa], as sensed: ``oracle``, the
        brake actuators' true state after the previous period's command; ``onboard``, the
        pressure transducers' readings (``laws.sensors.OnboardSensors``).
    brake_torque_Nm : (float, float)
        Torque capacities of the tug's front and rear brakes at those pressures [N·m]
        (``onboard``: the torque gain times the sensed pressure).
    speed_meas : float
        The tug speed as the tug knows it [m/s]: the estimate's ``v1``, or, without an
        estimator, the true tug speed.
    oracle : Oracle or None
        The true loads and surface (:class:`Oracle`), given by the ``"oracle"`` sensing
        model; None under ``"onboard"``.
    sensing : str
        The run's sensing model (:data:`SENSING_MODELS`).
    """

    t: float
    t_onset: float
    estimate: Estimate | None
    omega_meas: tuple[float, float, float]
    brake_pressure_Pa: tuple[float, float]
    brake_torque_Nm: tuple[float, float]
    speed_meas: float
    oracle: Oracle | None = None
    sensing: str = DEFAULT_SENSING


@dataclass(frozen=True, slots=True)
class Command:
    """A controller's output for one control period.

    Attributes
    ----------
    front_Pa, rear_Pa : float
        Brake pressure commands of the tug's front and rear axles [Pa], each a finite
        number in [0, ``params.brakes.tug_pressure_max``].
    diagnostics : Mapping[str, float] or None
        Signals to record (:data:`RECORDED_DIAGNOSTICS`); None records zeros.
    """

    front_Pa: float
    rear_Pa: float
    diagnostics: Mapping[str, float] | None = None


# ------------------------------------------------------------------ roles
class Controller(abc.ABC):
    """A follow-up braking controller (the interface; subclassing it is optional).

    A class is a controller if it is built as ``Class(params, period_s)`` and has a
    ``step`` method. The run builds it once, at the start, and calls :meth:`step` once
    per control period, from the first period on (before the brake onset too: a
    controller should then command 0 Pa, the paper's do).

    Parameters
    ----------
    params : Params
        The run's parameter set (read-only).
    period_s : float
        The control period [s].
    """

    name: str = ""
    """A short label of the controller (the result's ``controller``; default the class name)."""

    def __init__(self, params: Params, period_s: float):
        pass

    @abc.abstractmethod
    def step(self, m: Measurements) -> Command:
        """The brake pressure commands for one control period.

        Parameters
        ----------
        m : Measurements
            This period's measurements and estimate.

        Returns
        -------
        Command
        """


class Estimator(abc.ABC):
    """A state estimator of the train (the interface).

    Built once per run as ``Class(params, period_s, statics)`` (``statics``: the
    parameter set's static loads, :class:`aeotts_mj.engines.model.Statics`); :meth:`step` is
    called once per control period with what the UKF takes. ``last`` is the estimate
    before the first step (recorded in the run's first row), or None.

    Parameters
    ----------
    params : Params
        The run's parameter set.
    period_s : float
        The control period [s].
    statics : model.Statics
        Static tyre loads and clamp precompressions of the parameter set.
    """

    last: Estimate | None = None

    def __init__(self, params: Params, period_s: float, statics: Any):
        pass

    @abc.abstractmethod
    def step(self, t: float, accel: tuple[float, float], omega: tuple[float, float, float],
             normal_loads: tuple[float, float, float] | None, tug_brake_torques: tuple[float, float],
             scales: tuple[float, float, float] | None, braking: bool) -> Estimate | None:
        """One control period's estimate.

        Parameters
        ----------
        t : float
            Time at the end of the control period [s].
        accel : (float, float)
            Measured mean accelerations of tug and aircraft over the period [m/s²].
        omega : (float, float, float)
            Measured spin rates of the tug front, tug rear and main wheels [rad/s].
        normal_loads : (float, float, float) or None
            Tyre normal loads F_N1, F_N2, F_N3 [N]: the true loads (``oracle``), None
            (``onboard``: the estimator estimates them).
        tug_brake_torques : (float, float)
            Torque capacities of the tug's front and rear brakes over the period [N·m].
        scales : (float, float, float) or None
            Surface friction scale per wheel [-]: the true surface (``oracle``), None
            (``onboard``).
        braking : bool
            Whether the pilot's braking has begun, as the tug knows it (:attr:`Measurements.t_onset`).

        Returns
        -------
        Estimate or None
        """


# ------------------------------------------------------------------ checks
class CommandError(ValueError):
    """A controller's ``step`` raised or returned an invalid command; the message names
    the controller's class (a run turns it into a simulation failure)."""


def check_command(cmd: Any, p_max: float, who: str) -> Command:
    """``cmd`` if it is a valid :class:`Command`, else :class:`CommandError`.

    Parameters
    ----------
    cmd : object
        What ``step`` returned.
    p_max : float
        The hydraulic limit ``params.brakes.tug_pressure_max`` [Pa].
    who : str
        The controller, for the message (e.g. its class name).

    Raises
    ------
    CommandError
        If ``cmd`` is not a Command, or a pressure is not a number in [0, p_max].
    """
    if type(cmd) is not Command:
        if not isinstance(cmd, Command):
            raise CommandError(f"controller {who}: step returned {type(cmd).__name__}, not an "
                               f"aeotts_mj.control.interface.Command")
    for axle, p in (("front", cmd.front_Pa), ("rear", cmd.rear_Pa)):
        # a NaN fails both comparisons
        if not (isinstance(p, (int, float)) and 0.0 <= p <= p_max):
            raise CommandError(f"controller {who}: {axle} brake pressure command {p!r} Pa is not a number "
                               f"in [0, {p_max:g}] Pa (brakes.tug_pressure_max)")
    return cmd


# ------------------------------------------------------------------ loading
def _load_class(spec: str, kind: str, call: str) -> type:
    """The class named by ``spec`` (:func:`load_controller`), ``kind`` naming it in messages
    and ``call`` its required method's signature."""
    form = "path/to/file.py:ClassName or package.module:ClassName"
    if not isinstance(spec, str) or spec.count(":") < 1:
        raise ParamError(f"{kind} {spec!r}: expected {form}")
    where, _, cls_name = spec.rpartition(":")
    if not where or not cls_name.isidentifier():
        raise ParamError(f"{kind} {spec!r}: expected {form}")
    if where.endswith(".py") or "/" in where or "\\" in where:
        path = Path(where)
        if not path.is_file():
            raise ParamError(f"{kind} {spec!r}: file not found: {path}")
        mod_name = f"aeotts_user_{kind}_{abs(hash(str(path.resolve()))):x}"
        try:
            s = importlib.util.spec_from_file_location(mod_name, path)
            if s is None or s.loader is None:
                raise ImportError(f"not a Python file: {path}")
            module = importlib.util.module_from_spec(s)
            sys.modules[mod_name] = module
            s.loader.exec_module(module)
        except Exception as exc:
            sys.modules.pop(mod_name, None)
            raise ParamError(f"{kind} {spec!r}: cannot load {path}: {type(exc).__name__}: {exc}") from exc
    else:
        try:
            module = importlib.import_module(where)
        except ModuleNotFoundError as exc:
            raise ParamError(f"{kind} {spec!r}: no module named {exc.name or where!r}") from exc
        except Exception as exc:
            raise ParamError(f"{kind} {spec!r}: cannot import {where}: {type(exc).__name__}: {exc}") from exc
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise ParamError(f"{kind} {spec!r}: {where} has no {cls_name}")
    if not isinstance(cls, type):
        raise ParamError(f"{kind} {spec!r}: {cls_name} is not a class")
    if not callable(getattr(cls, "step", None)):
        raise ParamError(f"{kind} {spec!r}: class {cls_name} has no {call} method")
    if getattr(cls, "__abstractmethods__", None):
        raise ParamError(f"{kind} {spec!r}: class {cls_name} leaves abstract "
                         f"{', '.join(sorted(cls.__abstractmethods__))}")
    return cls


def load_controller(spec: str) -> type:
    """The controller class named by ``spec``.

    Parameters
    ----------
    spec : str
        ``path/to/file.py:ClassName`` (a Python file, relative to the working folder or
        absolute) or ``package.module:ClassName`` (an importable module).

    Returns
    -------
    type
        The class (not yet built: :func:`controller_factory` builds it).

    Raises
    ------
    ParamError
        If the spec has no ``:``, the file or module is not there or fails to import, the
        class is missing, or it is not a class with a callable ``step``.
    """
    return _load_class(spec, "controller", "step(measurements)")


def load_estimator(spec: str) -> type:
    """The estimator class named by ``spec``, as :func:`load_controller` for a controller.

    Parameters
    ----------
    spec : str
        ``path/to/file.py:ClassName`` or ``package.module:ClassName``; the class is an
        :class:`Estimator` (built as ``Class(params, period_s, statics)``, with ``step``).

    Returns
    -------
    type
        The class (not yet built: :func:`estimator_factory` builds it).

    Raises
    ------
    ParamError
        As :func:`load_controller`.
    """
    return _load_class(spec, "estimator", "step(t, accel, omega, ...)")


def controller_label(cls: type) -> str:
    """A controller class's label: its ``name`` attribute if a non-empty string, else its class name."""
    name = getattr(cls, "name", "")
    return name if isinstance(name, str) and name else cls.__name__


def controller_file_label(cls: type) -> str:
    """:func:`controller_label` as it goes into output file names and tables: every
    character other than a letter, a digit, ``-`` or ``.`` replaced by ``-``."""
    return "".join(ch if ch.isalnum() or ch in "-." else "-" for ch in controller_label(cls))


def controller_factory(cls: type) -> Callable[[str, Params, float], Any]:
    """A ``loop.simulation.Simulation`` controller factory ``(name, params, period_s) -> cls(params, period_s)``.

    Parameters
    ----------
    cls : type
        A controller class (:func:`load_controller`).

    Returns
    -------
    callable
        The factory; it raises :class:`ParamError` (naming the class) if the constructor
        raises.
    """
    def build(name: str, params: Params, period_s: float):
        try:
            return cls(params, period_s)
        except Exception as exc:
            raise ParamError(f"controller {cls.__name__}: constructor {cls.__name__}(params, period_s) raised "
                             f"{type(exc).__name__}: {exc}") from exc
    return build


def estimator_factory(cls: type) -> Callable[[Params, float, Any], Any]:
    """A ``Simulation`` estimator factory ``(params, period_s, statics) -> cls(params, period_s, statics)``.

    Parameters
    ----------
    cls : type
        An estimator class (:func:`load_estimator`).

    Returns
    -------
    callable
        The factory; it raises :class:`ParamError` (naming the class) if the constructor
        raises.
    """
    def build(params: Params, period_s: float, statics: Any):
        try:
            return cls(params, period_s, statics)
        except Exception as exc:
            raise ParamError(f"estimator {cls.__name__}: constructor {cls.__name__}(params, period_s, statics) "
                             f"raised {type(exc).__name__}: {exc}") from exc
    return build


_OPTIONAL_ESTIMATE_FIELDS = frozenset({"N1", "N2", "s1", "s2", "s_excited"})
"""The :class:`Estimate` fields an estimator may leave None."""


class EstimateError(ValueError):
    """An estimator's ``step`` raised or returned something that is not an estimate; the
    message names the estimator's class (a run turns it into a simulation failure)."""


def check_estimate(est: Any, who: str) -> Estimate | None:
    """``est`` if it is None or an :class:`Estimate` of finite numbers, else :class:`EstimateError`.

    Parameters
    ----------
    est : object
        What the estimator's ``step`` returned.
    who : str
        The estimator, for the message (e.g. its class name).

    Raises
    ------
    EstimateError
        If ``est`` is neither None nor an Estimate, or one of its fields is not a finite number.
    """
    if est is None:
        return None
    if not isinstance(est, Estimate):
        raise EstimateError(f"estimator {who}: step returned {type(est).__name__}, not an "
                            f"aeotts_mj.control.interface.Estimate or None")
    for name in Estimate.__slots__:
        v = getattr(est, name)
        if v is None and name in _OPTIONAL_ESTIMATE_FIELDS:
            continue
        # a NaN or an infinity fails isfinite; a non-number raises TypeError
        try:
            ok = math.isfinite(v)
        except TypeError:
            ok = False
        if not ok:
            raise EstimateError(f"estimator {who}: estimate field {name} = {v!r} is not a finite number")
    return est
