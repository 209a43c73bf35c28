"""One braking run in the analytic engine, in the same control-period loop as MuJoCo's.

:func:`simulate` builds the analytic model (:class:`aeotts_mj.engines.analytic.AnalyticModel`)
on the case's runway, its :class:`~aeotts_mj.engines.analytic.AnalyticPhysics`, the
sensors, estimator, controller and brakes, and runs them with
:class:`aeotts_mj.loop.period.ControlLoop`, the loop of :class:`aeotts_mj.loop.simulation.Simulation`.

This module never imports MuJoCo: the cross-check of the two engines stays independent.
"""

from __future__ import annotations

import math
from typing import Callable

from aeotts_mj.control import tune
from aeotts_mj.core.params import CONTROLLERS, ParamError, Params, get_condition
from aeotts_mj.core.result import Result
from aeotts_mj.engines.analytic import (DEFAULT_METHOD, DEFAULT_RTOL, AnalyticModel, AnalyticPhysics,
                                        _as_torque_fn, default_estimator_factory, null_estimator_factory)
from aeotts_mj.laws import surface, terrain
from aeotts_mj.laws.brakes import AntiSkid, HydraulicBrake
from aeotts_mj.laws.sensors import Sensors
from aeotts_mj.loop.period import ControlLoop

__all__ = ["simulate"]


def simulate(params: Params, condition: str = "standard", controller: str = "none", seed: int = 1, *,
             profile=None, duration: float | None = None, paper_literal: bool = False,
             tug_brake_torque=None, main_brake_torque=None, controller_factory: Callable | None = None,
             estimator_factory: Callable | None = None, method: str = DEFAULT_METHOD,
             rtol: float = DEFAULT_RTOL, atol=None, stop: bool = True, reuse_jacobian: bool = True,
             force_sample_lag: float = 0.0) -> Result:
    """One braking case with the analytic model, in the loop of ``Simulation.run``.

    Per control period of ``sim.control_substeps × sim.timestep`` (10 ms): the anti-skid's
    target slip and the surface scales are computed at the period's start and held; the
    ODE is integrated over the period by ``solve_ivp``; then the sensors, the estimator
    and the controller run and the tug's hydraulic brakes step (their torque capacities
    are held over the next period): :class:`aeotts_mj.loop.period.ControlLoop`, as for
    MuJoCo. The run stops when the aircraft, after brake onset, is slower than
    ``sim.stop_speed``.

    Parameters
    ----------
    params : Params
        The parameter set of the case.
    condition : str
        ``standard``, ``wet`` or ``class-c`` (the runway class and the wet film).
    controller : str
        A controller name (``params.CONTROLLERS``), made by ``controller_factory``
        (default ``tune.make_tuned_controller``: the named controller with its parameter
        set's tuned gains); ignored when ``tug_brake_torque`` is given.
    seed : int
        Runway seed (and the sensors' noise seed).
    profile : terrain.Profile, optional
        The runway (default: ``terrain.load_runway`` of the condition's class and ``seed``).
    duration : float, optional
        Largest simulated time [s] (default ``sim.max_duration``).
    paper_literal : bool
        The paper-literal variant (:mod:`aeotts_mj.engines.analytic`).
    tug_brake_torque : pair or callable, optional
        Prescribed tug brake torque capacities [N·m] (``analytic._as_torque_fn``), sampled
        at each period's end and held over the next (as MuJoCo's brakes are).
    main_brake_torque : float or callable, optional
        A prescribed main-wheel friction-brake capacity [N·m] (constant from onset, or a
        callable of the time since onset), held per period, instead of the anti-skid
        servo. Analytic side only: ``Simulation`` always runs the anti-skid.
    controller_factory, estimator_factory : callable, optional
        As ``Simulation``'s (default estimator: the UKF without the accelerometer window's
        lag, ``analytic.default_estimator_factory``; none for ``none`` or prescribed torques).
    method : str, optional
        ``solve_ivp`` method (implicit: Radau, BDF or LSODA; default ``analytic.DEFAULT_METHOD``).
    rtol : float, optional
        ``solve_ivp`` relative tolerance [-] (default ``analytic.DEFAULT_RTOL``).
    atol : float or array_like, optional
        ``solve_ivp`` absolute tolerance, per state in the state's unit (default None: the
        engine's per-state tolerances).
    stop : bool
        Stop at the aircraft's stop (else run the whole duration).
    reuse_jacobian : bool
        Radau/BDF: start each period with the previous period's Jacobian (``analytic.JacobianCache``).
    force_sample_lag : float
        Record the force signals (Ft, F_GF, PUHS contacts, tyre loads, forces, brake torques)
        from the state this long [s] before each sample time, as MuJoCo's run loop does
        (its callbacks see the state at the start of the last physics step, one
        ``sim.timestep`` before ``time_s``); positions, speeds and spins stay at the sample
        time. 0 (default): everything at the sample time.

    Returns
    -------
    result.Result
        The columns of ``result.COLUMNS`` that apply (the others NaN), at the MuJoCo run's
        sample times; ``meta`` holds the solver statistics and the statics.

    Raises
    ------
    ParamError
        On an unknown controller, a bad duration or a bad prescribed torque.
    SimulationFailed
        The integration failed, a wheel left the runway profile, or the controller failed;
        its ``result`` is the partial result.
    """
    cond = get_condition(condition)
    torque_fn = _as_torque_fn(tug_brake_torque)
    if main_brake_torque is None:
        main_fn = None
    elif callable(main_brake_torque):
        main_fn = main_brake_torque
    else:
        T3 = float(main_brake_torque)
        if not math.isfinite(T3) or T3 < 0:
            raise ParamError(f"a prescribed main brake torque must be finite and >= 0, got {main_brake_torque!r}")
        main_fn = lambda s: T3 if s >= -1e-9 else 0.0  # noqa: E731
    if torque_fn is None and controller not in CONTROLLERS:
        raise ParamError(f"unknown controller {controller!r}; choose one of {', '.join(CONTROLLERS)}")
    if profile is None:
        profile = terrain.load_runway(cond.runway_class, seed, params.runway)
    patches = surface.run_patches(params, cond, (profile.x0, profile.x_end))
    am = AnalyticModel(params, profile, paper_literal=paper_literal)
    sp = params.sim
    period = sp.timestep * sp.control_substeps
    duration = sp.max_duration if duration is None else float(duration)
    if not (math.isfinite(duration) and 0 < duration <= 3600):
        raise ParamError(f"duration must be a number of seconds in (0, 3600], got {duration!r}")
    sensors = Sensors(params.sensors, seed, period)
    brakes = (HydraulicBrake(params.brakes, period), HydraulicBrake(params.brakes, period))
    antiskid = AntiSkid(params.brakes, params.main_tire)
    if torque_fn is None:
        if controller_factory is None:
            controller_factory = tune.make_tuned_controller
        ctrl = controller_factory(controller, params, period)
        if estimator_factory is None:
            estimator_factory = null_estimator_factory if controller == "none" else default_estimator_factory()
    else:
        ctrl = None
        estimator_factory = estimator_factory or null_estimator_factory
    estimator = estimator_factory(params, period, am.statics)
    physics = AnalyticPhysics(am, method=method, rtol=rtol, atol=atol, reuse_jacobian=reuse_jacobian,
                              force_sample_lag=force_sample_lag)
    loop = ControlLoop(physics, params, cond, controller if torque_fn is None else "prescribed", seed, sensors,
                       estimator, ctrl, brakes, antiskid, tug_torque=torque_fn, main_torque=main_fn, stop=stop,
                       patches=patches)
    return loop.run(duration)
