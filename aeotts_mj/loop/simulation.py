"""One braking run in the MuJoCo engine: the model, its plant, and the control-period loop.

:class:`Simulation` builds a case (the MJCF model on its runway, the plant at the static
equilibrium, the sensors, estimator, controller and brakes) and runs it with the loop of
:mod:`aeotts_mj.loop.period`, the same loop that runs the analytic engine
(:mod:`aeotts_mj.loop.analytic`)::

    Simulation.run():
      for each control period (sim.control_substeps × sim.timestep):
        physics : N × (mj_step; plant.commit())   tyre + PUHS forces and brakes via callbacks.py
        check   : NaN / MuJoCo warnings / wheels on the runway -> SimulationFailed
        sense, estimate, control, actuate, record   (loop.period.ControlLoop)
      until the aircraft, after brake onset, is slower than sim.stop_speed, or the duration ends.

The engine's side of a period is :class:`aeotts_mj.engines.mujoco_physics.MujocoPhysics`.
"""

from __future__ import annotations

import math
from typing import Callable

from aeotts_mj.control import tune
from aeotts_mj.control.estimator import make_estimator
from aeotts_mj.control.interface import (Measurements, Oracle,
                                         controller_factory as user_controller_factory, controller_label,
                                         estimator_factory as user_estimator_factory, load_controller,
                                         load_estimator)
from aeotts_mj.core.errors import SimulationFailed
from aeotts_mj.core.params import CONTROLLERS, Params, ParamError, get_condition
from aeotts_mj.core.result import Result
from aeotts_mj.engines import model as model_mod
from aeotts_mj.engines.mujoco_physics import MujocoPhysics
from aeotts_mj.engines.plant import Plant
from aeotts_mj.laws import surface, terrain, tire
from aeotts_mj.laws.brakes import AntiSkid, HydraulicBrake
from aeotts_mj.laws.sensors import Sensors
from aeotts_mj.loop.period import STAGES, ControlLoop, record_diagnostics

__all__ = ["Simulation", "SimulationFailed", "STAGES", "ControlInput", "record_diagnostics"]


def ControlInput(t: float, t_onset: float, estimate, omega_meas, normal_loads, scale, speed_meas,
                 brake_pressure_Pa=(0.0, 0.0), brake_torque_Nm=(0.0, 0.0)) -> Measurements:
    """The :class:`interface.Measurements` of code written before the public interface.

    Parameters
    ----------
    t, t_onset : float
        Time and brake onset time [s].
    estimate : interface.Estimate or None
        The estimator's output.
    omega_meas : (float, float, float)
        Measured spin rates [rad/s].
    normal_loads : (float, float, float)
        True tyre normal loads [N] (``Measurements.oracle.normal_loads_N``).
    scale : (float, float, float)
        True surface friction scales [-] (``Measurements.oracle.friction_scales``).
    speed_meas : float
        Tug speed as the tug knows it [m/s].
    brake_pressure_Pa, brake_torque_Nm : (float, float), optional
        The tug brakes' pressures [Pa] and torque capacities [N·m] (default 0: released).
    """
    return Measurements(t=t, t_onset=t_onset, estimate=estimate, omega_meas=tuple(omega_meas),
                        brake_pressure_Pa=tuple(brake_pressure_Pa), brake_torque_Nm=tuple(brake_torque_Nm),
                        speed_meas=speed_meas, oracle=Oracle(tuple(normal_loads), tuple(scale)))


class Simulation:
    """A braking case: model, plant, sensors, estimator, controller and brakes.

    Parameters
    ----------
    params : Params
        The parameter set of the case.
    condition : str
        ``params.CONDITIONS`` name.
    controller : str or type
        A built-in controller (``params.CONTROLLERS``), a user's controller
        ``path/to/file.py:ClassName`` or ``package.module:ClassName``
        (:func:`interface.load_controller`), or a controller class (built as
        ``cls(params, period_s)``, :mod:`aeotts_mj.control.interface`).
    seed : int
        Runway and sensor-noise seed, in [0, 2**32).
    profile : terrain.Profile, optional
        The runway profile (default: ``terrain.load_runway`` of the condition's class).
    estimator_factory, controller_factory : callable, optional
        ``(params, period_s, statics) -> Estimator`` and ``(name, params, period_s) ->
        Controller`` (default :func:`estimator.make_estimator`, :func:`control.make_controller`).
    estimator : str or type, optional
        A user's estimator instead of the UKF: ``path/to/file.py:ClassName``,
        ``package.module:ClassName`` (:func:`interface.load_estimator`) or an
        :class:`interface.Estimator` class (built as ``cls(params, period_s, statics)``);
        not together with ``estimator_factory``.

    Raises
    ------
    ParamError
        On an unknown controller or a bad seed, or a user's controller or estimator that
        cannot be loaded or built.
    """

    def __init__(self, params: Params, condition: str = "standard", controller: str | type = "opt-fuzzy",
                 seed: int = 1, profile=None, estimator_factory: Callable | None = None,
                 controller_factory: Callable | None = None, estimator: str | type | None = None):
        if estimator is not None:
            if estimator_factory is not None:
                raise ParamError("give an estimator or an estimator_factory, not both")
            est_cls = estimator if isinstance(estimator, type) else load_estimator(estimator)
            estimator_factory = user_estimator_factory(est_cls)
        user_cls = None
        if isinstance(controller, type):
            user_cls = controller
        elif isinstance(controller, str) and ":" in controller:
            user_cls = load_controller(controller)
        elif controller not in CONTROLLERS:
            raise ParamError(f"unknown controller {controller!r}; choose one of {', '.join(CONTROLLERS)} "
                             f"or give path/to/file.py:ClassName")
        if user_cls is not None:
            controller = controller_label(user_cls)
            if controller_factory is None:
                controller_factory = user_controller_factory(user_cls)
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
            raise ParamError(f"seed must be an integer in [0, 2**32), got {seed!r}")
        self.params = params
        self.cond = get_condition(condition)
        self.controller_name = controller
        self.seed = seed
        if profile is None:
            profile = terrain.load_runway(self.cond.runway_class, seed, params.runway)
        self.patches = surface.run_patches(params, self.cond, (profile.x0, profile.x_end))
        self.am = model_mod.build(params, profile)
        self.m = self.am.mj
        self.d = self.am.home()
        self.plant = Plant(self.am)
        # the start: the static equilibrium on the runway under each wheel, rolling at the
        # initial speed along its quasi-static path (Plant.start_on_road; the home keyframe
        # is the equilibrium on the level runway only)
        self.start = self.plant.start_on_road(self.d)
        sp = params.sim
        self.N = sp.control_substeps
        self.period = sp.timestep * sp.control_substeps
        self.sensors = Sensors(params.sensors, seed, self.period)
        self.brakes = (HydraulicBrake(params.brakes, self.period), HydraulicBrake(params.brakes, self.period))
        main_tire = params.main_tire
        self.antiskid = AntiSkid(params.brakes, main_tire)
        # build the tyre models' peak tables now (tire.peak builds them on first use, about
        # 0.1 s): set-up, not part of the run loop's wall time
        for tp in (params.tug_tire, main_tire):
            tire.peak(params.sim.initial_speed, tp, 1.0)
        if estimator_factory is None:
            estimator_factory = make_estimator
        if controller_factory is None:
            controller_factory = tune.make_tuned_controller
        self.estimator = estimator_factory(params, self.period, self.am.statics)
        self.controller = controller_factory(controller, params, self.period)
        self.sensing = params.sensing.model
        self.physics = MujocoPhysics(params, self.am, self.d, self.plant, owner=self)

    # ------------------------------------------------------------------ run
    def run(self, duration: float | None = None, progress: Callable[[float], None] | None = None) -> Result:
        """Simulate until the aircraft stops or ``duration`` [s] of simulated time.

        Parameters
        ----------
        duration : float, optional
            Simulated time cap [s], in (0, 3600] (default ``sim.max_duration``).
        progress : callable, optional
            Called with the simulated time [s] after each control period.

        Returns
        -------
        result.Result

        Raises
        ------
        ParamError
            On a bad ``duration``.
        SimulationFailed
            The run diverged, a wheel left the runway, or the controller failed; its
            ``result`` is the partial result.
        """
        sp = self.params.sim
        duration = sp.max_duration if duration is None else duration
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and 0 < duration <= 3600):
            raise ParamError(f"duration must be a number of seconds in (0, 3600], got {duration!r}")
        loop = ControlLoop(self.physics, self.params, self.cond, self.controller_name, self.seed, self.sensors,
                           self.estimator, self.controller, self.brakes, self.antiskid,
                           first_estimate=getattr(self.estimator, "last", None), first_accel_meas=(0.0, 0.0),
                           patches=self.patches)
        return loop.run(duration, progress)
