"""The control-period loop, once for either engine: sense, estimate, control, actuate, record.

::

    ControlLoop.run():
      for each control period (physics.period, 10 ms):
        inputs  : surface scales (laws.surface at each wheel's x), anti-skid target slip
                  -> physics.set_inputs (held)
        physics : physics.advance()                -> "" or why the engine failed
        sense   : sensors.measure()                -> accelerations (Δv/T), wheel speeds (noisy)
        estimate: estimator.step()                 -> Ft, speeds, distances
        control : controller.step(), check_command, record_diagnostics -> pressure commands
        actuate : brakes.step()                    -> tug brake capacities held for the next period
        record  : one row of every signal (physics.record + the loop's own columns)
      until the aircraft, after brake onset, is slower than sim.stop_speed, or the duration ends.

The engine is a :class:`aeotts_mj.engines.physics.Physics` (MuJoCo:
:class:`~aeotts_mj.engines.mujoco_physics.MujocoPhysics`, built by
:class:`aeotts_mj.loop.simulation.Simulation`; analytic:
:class:`~aeotts_mj.engines.analytic.AnalyticPhysics`, built by
:func:`aeotts_mj.loop.analytic.simulate`). A failure of either raises
:class:`~aeotts_mj.core.errors.SimulationFailed` with the partial result.

This module imports nothing of MuJoCo.
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from aeotts_mj.control.interface import (RECORDED_DIAGNOSTICS, CommandError, EstimateError, Measurements,
                                         OnboardReadings, Oracle,
                                         check_command, check_estimate)
from aeotts_mj.core.errors import SimulationFailed
from aeotts_mj.core.names import WHEELS
from aeotts_mj.core.params import Condition, Params
from aeotts_mj.core.result import COLUMNS, Result, record_estimate
from aeotts_mj.engines.physics import Physics
from aeotts_mj.laws import surface, tire
from aeotts_mj.laws.brakes import AntiSkid
from aeotts_mj.control.onset import OnsetDetector
from aeotts_mj.laws.sensors import OnboardSensors, Sensors

__all__ = ["STAGES", "ControlLoop", "record_diagnostics", "run_keeping_partial"]

STAGES = ("inputs", "physics", "sense", "estimate", "control", "actuate", "record")
"""The stages of a control period whose wall time a run accounts in ``Result.meta``
(``stage_wall_time_s``): anti-skid target and engine inputs; the engine's period (MuJoCo:
N physics steps with the plant callbacks); sensors; estimator; controller; brake
actuators; recording the row."""

_SLIP_FRONT, _SLIP_REAR, _REQUIRED = "slip_target_front", "slip_target_rear", "required_force_N"


def record_diagnostics(diag, slip_targets: list[float], extra: dict[str, np.ndarray], k: int,
                       n_periods: int) -> float:
    """Take a :class:`interface.Command`'s diagnostics for row ``k``.

    Sets ``slip_targets[0:2]`` (front, rear) [-] and returns the required force [N] (0 for
    an absent key, :data:`interface.RECORDED_DIAGNOSTICS`); any other key goes to
    ``extra["diag_<key>"]``, a column of ``n_periods + 1`` rows made on first sight (NaN
    where not given).

    Parameters
    ----------
    diag : mapping or None
        The command's ``diagnostics``: names to numbers (None or empty: no diagnostics).
    slip_targets : list of float
        The target slips of the three wheels [-]; the front and rear entries are set here.
    extra : dict of str to ndarray
        The run's extra diagnostic columns, by column name; new ones are added here.
    k : int
        The row (control period) being recorded.
    n_periods : int
        Number of control periods of the run (a column has ``n_periods + 1`` rows).

    Returns
    -------
    float
        The required braking force the controller reported [N] (0 if absent).

    Raises
    ------
    CommandError
        A diagnostic that is not a number.
    """
    if not diag:
        slip_targets[0] = slip_targets[1] = 0.0
        return 0.0
    try:
        slip_targets[0] = float(diag.get(_SLIP_FRONT, 0.0))
        slip_targets[1] = float(diag.get(_SLIP_REAR, 0.0))
        for key in diag:
            if key not in RECORDED_DIAGNOSTICS:
                col = extra.get(f"diag_{key}")
                if col is None:
                    col = extra[f"diag_{key}"] = np.full(n_periods + 1, np.nan)
                col[k] = float(diag[key])
        return float(diag.get(_REQUIRED, 0.0))
    except (TypeError, ValueError, AttributeError) as exc:
        raise CommandError(f"diagnostics must map names to numbers: {type(exc).__name__}: {exc}") from exc


_LOOP_KEYS = tuple((f"{w}_slip_target", f"{w}_omega_meas_radps") for w in WHEELS)
"""The per-wheel columns the loop writes (target slip, measured spin); the engine writes the
rest but :data:`_SCALE_KEYS`."""
_MU_KEYS = tuple((f"{w}_mu_peak", f"{w}_mu_peak_est") for w in WHEELS[:2])
"""The tug tyres' peak-friction columns the loop writes under ``onboard``: the plant's μ* at
the true speed and surface, and the estimate's at the estimated speed and surface [-]."""

_SCALE_KEYS = tuple(f"{w}_surface_scale" for w in WHEELS)
"""The per-wheel surface friction scale columns the loop writes (the scales it holds)."""


@dataclass
class ControlLoop:
    """One braking case's loop around an engine: its sensors, estimator, controller and brakes.

    Parameters
    ----------
    physics : engines.physics.Physics
        The engine, at its start state.
    params : Params
        The parameter set of the case.
    condition : params.Condition
        The case's condition (its name is recorded; ``wet`` and its patches set the surface scales).
    controller_name : str
        The controller's label in the result.
    seed : int
        The runway and sensor-noise seed (recorded).
    sensors : sensors.Sensors
        The noisy sensors (accelerations, wheel spins).
    estimator : object
        ``step(t, accel_meas, omega_meas, loads, brake_torques, scales, braking)`` -> estimate or None.
    controller : object or None
        ``step(Measurements)`` -> :class:`interface.Command`; None with ``tug_torque``.
    brakes : (HydraulicBrake, HydraulicBrake)
        The tug's front and rear brakes (``step(p_cmd)`` -> capacity [N·m], ``p``, ``torque``).
    antiskid : brakes.AntiSkid
        The aircraft's anti-skid (the main wheel's target slip).
    tug_torque : callable, optional
        Prescribed tug brake capacities [N·m]: ``(time since onset [s]) -> (front, rear)``,
        sampled at each period's end and held over the next, instead of the estimator,
        the controller and the hydraulic brakes (the recorded pressures are the capacities
        over ``brakes.tug_torque_gain``).
    main_torque : callable, optional
        A prescribed main-wheel friction-brake capacity [N·m], ``(time since onset [s]) ->
        capacity``, sampled at each period's start, instead of the anti-skid servo.
    stop : bool
        Stop when the aircraft, after brake onset, is slower than ``sim.stop_speed``
        (default); False runs the whole duration.
    first_estimate : object, optional
        The estimate recorded in row 0 (default None: none).
    first_accel_meas : (float, float)
        The measured accelerations recorded in row 0 [m/s²] (default NaN: not measured yet).
    patches : tuple of FrictionPatch, optional
        The run's friction patches (:func:`aeotts_mj.laws.surface.run_patches` against the
        runway the engine was built on); default: ``run_patches`` of ``params`` and
        ``condition`` against ``params.runway``'s extent.
    """

    physics: Physics
    params: Params
    condition: Condition
    controller_name: str
    seed: int
    sensors: Sensors
    estimator: Any
    controller: Any
    brakes: tuple
    antiskid: AntiSkid
    tug_torque: Callable[[float], tuple[float, float]] | None = None
    main_torque: Callable[[float], float] | None = None
    stop: bool = True
    first_estimate: Any = None
    first_accel_meas: tuple[float, float] = (math.nan, math.nan)
    patches: tuple | None = None

    def __post_init__(self) -> None:
        if self.patches is None:
            self.patches = surface.run_patches(self.params, self.condition)

    def run(self, duration: float, progress: Callable[[float], None] | None = None) -> Result:
        """Run until the aircraft stops or ``duration`` [s] of simulated time (validated by the caller).

        Parameters
        ----------
        duration : float
            Simulated time cap [s], in (0, 3600].
        progress : callable, optional
            Called with the simulated time [s] after each period.

        Returns
        -------
        result.Result

        Raises
        ------
        SimulationFailed
            The engine failed, the estimator raised or returned something other than an
            estimate of finite numbers, or the controller raised or returned an invalid command;
            ``result`` holds the rows up to the last complete period.
        """
        ph, params = self.physics, self.params
        sp, bp = params.sim, params.brakes
        period = ph.period
        n_periods = int(math.ceil(duration / period - 1e-9))
        cols = {name: np.full(n_periods + 1, np.nan) for name in COLUMNS}
        onset = sp.brake_onset
        stop_v = sp.stop_speed
        wet = self.condition.wet
        patches = self.patches
        sensors, estimator, antiskid = self.sensors, self.estimator, self.antiskid
        b0, b1 = self.brakes
        tug_torque, main_torque = self.tug_torque, self.main_torque
        who = type(self.controller).__name__
        who_est = type(self.estimator).__name__
        # the sensing model (docs/sensing.md): onboard adds the brake transducers and the data
        # link, and takes the loads, the surface and the onset away
        sensing = params.sensing.model
        tug_tire = params.tug_tire
        onb = detector = None
        t_link = math.inf
        t_known = onset if sensing == "oracle" else math.inf    # the onset as the tug knows it [s]
        readings = None
        # an estimator takes the optional onboard readings if its step has a `readings` keyword
        try:
            takes_readings = "readings" in inspect.signature(estimator.step).parameters
        except (TypeError, ValueError):
            takes_readings = False
        if sensing == "onboard":
            sg = params.sensing
            onb = OnboardSensors(sg, bp.tug_torque_gain, self.seed, period)
            known_loads, known_friction = sg.known_loads, sg.known_friction
            stiffness = (params.tug.front_tire_stiffness, params.tug.rear_tire_stiffness)
            # the tug runs its own detector with or without a link: with one it knows the
            # onset at the earlier of the link's report (onset + latency) and its detection,
            # so the link can only bring the onset forward (docs/sensing.md)
            if sg.data_link:
                t_link = onset + sg.link_latency
            detector = OnsetDetector(sg.onset_detect_force, sg.onset_detect_hold)
        caps = [0.0, 0.0]
        tb = [0.0, 0.0]                  # prescribed tug torque capacities, for the record
        slip_targets = [0.0, 0.0, 0.0]
        est = None
        required = 0.0
        stopped = False
        failure = ""
        cause: BaseException | None = None
        p_max = float(bp.tug_pressure_max)
        extra: dict[str, np.ndarray] = {}   # diagnostics other than RECORDED_DIAGNOSTICS, by column
        k_last = 0
        clock = time.perf_counter
        stage = [0.0] * len(STAGES)   # wall time per stage of the period [s]
        wall0 = clock()
        with ph.stepping():
            ph.record(cols, 0)
            v0 = max(ph.speeds()[1], 0.0)
            for key, s_ in zip(_SCALE_KEYS, surface.wheel_scales(params, wet, v0, ph.wheel_x(), patches)):
                cols[key][0] = s_
            self._record(cols, 0, self.first_estimate, self.first_accel_meas, ph.wheel_spins(), slip_targets,
                         required, tb)
            v_prev = ph.speeds()
            for k in range(1, n_periods + 1):
                c0 = clock()
                t = ph.time
                v_ac = ph.speeds()[1]
                scales = surface.wheel_scales(params, wet, max(v_ac, 0.0), ph.wheel_x(), patches)
                lam_ref = antiskid.target_slip(t - onset, max(v_ac, 0.0), ph.antiskid_load(), scales[2])
                slip_targets[2] = lam_ref
                braking = t >= onset - 1e-12
                if main_torque is None:
                    ph.set_inputs(caps, scales, lam_ref if braking else -1.0,
                                  bp.aircraft_torque_max if braking else 0.0)
                else:
                    slip_targets[2] = 0.0
                    ph.set_inputs(caps, scales, -1.0, float(main_torque(t - onset)))
                c1 = clock()
                failure = ph.advance()
                if failure:
                    k_last = k - 1
                    break
                c2 = clock()
                # sense
                t = ph.time
                v_now = ph.speeds()
                a_true = ((v_now[0] - v_prev[0]) / period, (v_now[1] - v_prev[1]) / period)
                v_prev = v_now
                spins = ph.wheel_spins()
                a1m, a2m, om = sensors.measure(a_true[0], a_true[1], spins)
                loads = ph.normal_loads()
                if onb is None:
                    p_sensed, tb_tug, oracle, t_known = (b0.p, b1.p), (b0.torque, b1.torque), Oracle(loads, scales), onset
                    loads_in, scales_in = loads, scales
                else:    # onboard: only what the tug measures (docs/sensing.md)
                    p_sensed, tb_tug = onb.brakes(b0.p, b1.p)
                    om = (om[0], om[1], onb.main_wheel(spins[2]))
                    oracle = None
                    # the attribution switches hand the estimator the plant's loads or surface
                    loads_in = loads if known_loads else None
                    scales_in = scales if known_friction else None
                    t_heard = t_link if t >= t_link else math.inf   # the link's report, once it has come
                    t_known = min(t_heard, detector.t_onset)
                    defl = onb.deflections(loads[:2], stiffness)
                    lc = onb.clamp_force(ph.clamp_force())
                    readings = OnboardReadings(defl, lc) if (defl is not None or lc is not None) else None
                c3 = clock()
                if tug_torque is None:
                    # estimate
                    try:
                        if readings is not None and takes_readings:
                            raw = estimator.step(t, (a1m, a2m), om, loads_in, tb_tug, scales_in, t >= t_known,
                                                 readings=readings)
                        else:
                            raw = estimator.step(t, (a1m, a2m), om, loads_in, tb_tug, scales_in, t >= t_known)
                        est = check_estimate(raw, who_est)
                    except EstimateError as exc:   # not an estimate: a failure of the run
                        failure, cause = str(exc), exc
                        k_last = k - 1
                        break
                    except Exception as exc:       # the estimator's own code raised
                        failure, cause = f"estimator {who_est}: step raised {type(exc).__name__}: {exc}", exc
                        k_last = k - 1
                        break
                    if detector is not None:   # the onset as the estimate shows it now
                        t_known = min(t_heard, detector.step(t, est.F3 if est is not None else None))
                    c4 = clock()
                    # control
                    ms = Measurements(t=t, t_onset=t_known, estimate=est, omega_meas=om,
                                      brake_pressure_Pa=p_sensed, brake_torque_Nm=tb_tug,
                                      speed_meas=est.v1 if est is not None else v_now[0],
                                      oracle=oracle, sensing=sensing)
                    try:
                        cmd = check_command(self.controller.step(ms), p_max, who)
                        required = record_diagnostics(cmd.diagnostics, slip_targets, extra, k, n_periods)
                    except CommandError as exc:   # an invalid command: a failure of the run
                        failure, cause = (str(exc) if str(exc).startswith("controller ") else
                                          f"controller {who}: {exc}"), exc
                        k_last = k - 1
                        break
                    except Exception as exc:      # the controller's own code raised
                        failure, cause = f"controller {who}: step raised {type(exc).__name__}: {exc}", exc
                        k_last = k - 1
                        break
                    c5 = clock()
                    # actuate
                    caps[0] = b0.step(cmd.front_Pa)
                    caps[1] = b1.step(cmd.rear_Pa)
                else:
                    c4 = c5 = clock()
                    tb[0], tb[1] = (float(v) for v in tug_torque(t - onset))
                    caps[0], caps[1] = tb[0], tb[1]
                c6 = clock()
                ph.record(cols, k)
                self._record(cols, k, est, (a1m, a2m), om, slip_targets, required, tb)
                for key, s_ in zip(_SCALE_KEYS, scales):
                    cols[key][k] = s_
                if onb is not None and est is not None and est.s1 is not None:
                    # the peak friction of each tug tyre, the plant's and the estimate's (docs/sensing.md)
                    v_t, v_e = max(v_now[0], 0.0), max(est.v1, 0.0)
                    for (kt, ke), s_t, s_e in zip(_MU_KEYS, scales[:2], (est.s1, est.s2)):
                        cols[kt][k] = tire.peak(v_t, tug_tire, s_t)[1]
                        cols[ke][k] = tire.peak(v_e, tug_tire, s_e)[1]
                c7 = clock()
                for i_, dt_ in enumerate((c1 - c0, c2 - c1, c3 - c2, c4 - c3, c5 - c4, c6 - c5, c7 - c6)):
                    stage[i_] += dt_
                k_last = k
                if progress is not None:
                    progress(t)
                if self.stop and t >= onset and v_now[1] < stop_v:
                    stopped = True
                    break
        n = k_last + 1
        cols.update(extra)
        wall = clock() - wall0
        meta = ph.meta(k_last)
        meta["stage_wall_time_s"] = dict(zip(STAGES, stage))
        meta["sensing_model"] = sensing
        if onb is not None:
            meta["onset_known_s"] = t_known if math.isfinite(t_known) else None
            meta["friction_min_speed_mps"] = float(self.params.friction_estimator.min_speed)
        result = Result(condition=self.condition.name, controller=self.controller_name, seed=self.seed,
                        columns={k_: v[:n].copy() for k_, v in cols.items()}, brake_onset_s=onset,
                        stopped=stopped, partial=bool(failure), failure=failure, wall_time_s=wall, meta=meta)
        if failure:
            raise SimulationFailed(failure, float(ph.time), result) from cause
        return result

    def _record(self, c, k, est, acc_meas, omega_meas, slip_targets, required, tb) -> None:
        """The loop's columns of row ``k``: measurements, estimate, brake pressures, demands."""
        c["tug_accel_meas_mps2"][k], c["aircraft_accel_meas_mps2"][k] = acc_meas
        if self.tug_torque is None:
            c["brake_pressure_front_Pa"][k] = self.brakes[0].p
            c["brake_pressure_rear_Pa"][k] = self.brakes[1].p
        else:
            g = self.params.brakes.tug_torque_gain
            c["brake_pressure_front_Pa"][k] = tb[0] / g
            c["brake_pressure_rear_Pa"][k] = tb[1] / g
        c["required_force_N"][k] = required
        record_estimate(c, k, est)
        for (kt, km), lam_t, om in zip(_LOOP_KEYS, slip_targets, omega_meas):
            c[kt][k] = lam_t
            c[km][k] = om


def run_keeping_partial(run: Callable[[], Result]) -> tuple[Result | None, SimulationFailed | None]:
    """Call ``run`` and keep what a failed run simulated: one rule for every caller.

    Parameters
    ----------
    run : callable
        ``() -> Result``, e.g. ``lambda: sim.run(duration)``; may raise
        :class:`SimulationFailed`.

    Returns
    -------
    result : Result or None
        The complete result, or the failed run's partial result (``result.partial`` is
        True; None if the run failed before its first row).
    failure : SimulationFailed or None
        The failure (its ``time_s`` is the simulated time reached), or None.
    """
    try:
        return run(), None
    except SimulationFailed as exc:
        return exc.result, exc

