"""One braking run: a control period is N physics substeps, then sense, estimate, control, actuate.

::

    Simulation.run():
      for each control period (sim.control_substeps × sim.timestep):
        physics : N × (mj_step; plant.commit())   tyre + PUHS forces and brakes via callbacks.py
        check   : NaN / MuJoCo warnings / wheels on the runway -> SimulationFailed
        sense   : sensors.measure()                -> accelerations, wheel speeds (noisy)
        estimate: estimator.step()                 -> Ft, speeds, distances
        control : controller.step()                -> brake pressure commands
        actuate : brakes.step(), anti-skid target  -> plant inputs held for the next period
        record  : one row of every signal
      until the aircraft, after brake onset, is slower than sim.stop_speed, or the duration ends.
"""

from __future__ import annotations

import math
import time
from typing import Callable

import mujoco
import numpy as np

from aeotts_mj.engines import callbacks, model as model_mod
from aeotts_mj.laws import terrain, tire
from aeotts_mj.control import tune
from aeotts_mj.laws.brakes import AntiSkid, HydraulicBrake
from aeotts_mj.control.interface import (DEFAULT_SENSING, RECORDED_DIAGNOSTICS, CommandError, Measurements,
                                         Oracle, check_command, controller_factory as user_controller_factory,
                                         controller_label, load_controller)
from aeotts_mj.core.errors import SimulationError
from aeotts_mj.control.estimator import make_estimator
from aeotts_mj.core.params import CONTROLLERS, G, Params, ParamError, get_condition, longitudinal_masses
from aeotts_mj.engines.plant import Plant
from aeotts_mj.core.result import COLUMNS, Result, record_estimate
from aeotts_mj.laws.sensors import Sensors


STAGES = ("inputs", "physics", "sense", "estimate", "control", "actuate", "record")
"""The stages of a control period whose wall time a run accounts in ``Result.meta``:
anti-skid target and plant inputs; N physics steps with the plant callbacks; sensors;
estimator; controller; brake actuators; recording the row."""


class SimulationFailed(SimulationError, RuntimeError):
    """The simulation diverged or left its domain; ``time`` is the simulated time [s]."""

    def __init__(self, message: str, time_s: float, result: Result | None = None):
        super().__init__(f"simulation failed at t = {time_s:.4f} s: {message}")
        self.time_s = time_s
        self.result = result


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


_SLIP_FRONT, _SLIP_REAR, _REQUIRED = "slip_target_front", "slip_target_rear", "required_force_N"


def record_diagnostics(diag, slip_targets: list[float], extra: dict[str, np.ndarray], k: int,
                       n_periods: int) -> float:
    """Take a :class:`interface.Command`'s diagnostics for row ``k``.

    Sets ``slip_targets[0:2]`` (front, rear) [-] and returns the required force [N] (0 for
    an absent key, :data:`interface.RECORDED_DIAGNOSTICS`); any other key goes to
    ``extra["diag_<key>"]``, a column of ``n_periods + 1`` rows made on first sight (NaN
    where not given).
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


class Simulation:
    """A braking case: model, plant, sensors, estimator, controller and brakes.

    Parameters
    ----------
    params : Params
    condition : str
        ``params.CONDITIONS`` name.
    controller : str or type
        A built-in controller (``params.CONTROLLERS``), a user's controller
        ``path/to/file.py:ClassName`` or ``package.module:ClassName``
        (:func:`interface.load_controller`), or a controller class (built as
        ``cls(params, period_s)``, :mod:`aeotts_mj.control.interface`).
    seed : int
        Runway and sensor-noise seed, in [0, 2**32).
    profile : optional
        The runway profile (default: ``terrain.load_runway`` of the condition's class).
    estimator_factory, controller_factory : callable, optional
        ``(params, period_s, statics) -> Estimator`` and ``(name, params, period_s) ->
        Controller`` (default :func:`estimator.make_estimator`, :func:`control.make_controller`).

    Raises
    ------
    ParamError
        On an unknown controller or a bad seed, or a user's controller that cannot be
        loaded or built.
    """

    def __init__(self, params: Params, condition: str = "standard", controller: str | type = "opt-fuzzy",
                 seed: int = 1, profile=None, estimator_factory: Callable | None = None,
                 controller_factory: Callable | None = None):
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
        self.am = model_mod.build(params, profile)
        self.m = self.am.mj
        self.d = self.am.home()
        self.plant = Plant(self.am)
        # the start: the static equilibrium on the runway under each wheel, rolling at the
        # initial speed along its quasi-static path (Plant.start_on_road; the home keyframe
        # is the equilibrium on the level runway only)
        self.start = self.plant.start_on_road(self.d)
        self._ten = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_TENDON, n) for n in model_mod.TENDONS]
        # the recorder's column names, formatted once
        self._qpos_keys = [(f"qpos_{j}", self.am.handles.qpos[j]) for j in model_mod.JOINTS]
        self._wheel_keys = [(cfg["R"],) + tuple(f"{name}_{s}" for s in (
            "slip", "slip_target", "normal_load_N", "braking_force_N", "brake_torque_Nm", "omega_radps",
            "omega_meas_radps", "bristle_m")) for name, cfg in zip(model_mod.WHEELS, self.plant.wheel_cfg)]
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
        self.sensing = DEFAULT_SENSING
        self._who = type(self.controller).__name__

    # ------------------------------------------------------------------ run
    def run(self, duration: float | None = None, progress: Callable[[float], None] | None = None) -> Result:
        """Simulate until the aircraft stops or ``duration`` [s] of simulated time."""
        sp = self.params.sim
        duration = sp.max_duration if duration is None else duration
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and 0 < duration <= 3600):
            raise ParamError(f"duration must be a number of seconds in (0, 3600], got {duration!r}")
        m, d, pl, h = self.m, self.d, self.plant, self.am.handles
        n_periods = int(math.ceil(duration / self.period - 1e-9))
        cols = {name: np.full(n_periods + 1, np.nan) for name in COLUMNS}
        dof = h.dof
        i_tx, i_ax = dof["tug_x"], dof["aircraft_x"]
        onset = sp.brake_onset
        stop_v = sp.stop_speed
        bp = self.params.brakes
        wet = self.cond.wet
        caps = [0.0, 0.0, 0.0]
        slip_targets = [0.0, 0.0, 0.0]
        est = None
        required = 0.0
        stopped = False
        failure = ""
        cause: BaseException | None = None
        p_max = float(bp.tug_pressure_max)
        extra: dict[str, np.ndarray] = {}   # diagnostics other than RECORDED_DIAGNOSTICS, by column
        k_last = 0
        wall0 = time.perf_counter()
        v_prev = (float(d.qvel[i_tx]), float(d.qvel[i_ax]))
        clock = time.perf_counter
        stage = [0.0] * len(STAGES)   # wall time per stage of the period [s]
        with callbacks.installed(self, pl.passive, pl.control):
            mujoco.mj_forward(m, d)   # the plant's forces at the initial state, for row 0
            self._record(cols, 0, getattr(self.estimator, "last", None), (0.0, 0.0), pl.wheels_omega(),
                         slip_targets, required)
            for k in range(1, n_periods + 1):
                c0 = clock()
                t = d.time
                v_ac = float(d.qvel[i_ax])
                scales = tire.wheel_scales(self.params, wet, max(v_ac, 0.0))
                lam_ref = self.antiskid.target_slip(t - onset, max(v_ac, 0.0), pl.wheels[2].F_n, scales[2])
                slip_targets[2] = lam_ref
                braking = t >= onset - 1e-12
                caps[2] = bp.aircraft_torque_max if braking else 0.0
                pl.set_inputs(caps, scales, (-1.0, -1.0, lam_ref if braking else -1.0))
                c1 = clock()
                try:
                    for _ in range(self.N):
                        mujoco.mj_step(m, d)
                        pl.commit()
                except Exception as exc:  # an exception inside a callback propagates out of mj_step
                    failure = f"{type(exc).__name__}: {exc}"
                    k_last = k - 1
                    break
                bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
                # a NaN or inf anywhere in the state makes the sum non-finite
                if bad or not math.isfinite(d.qpos.sum().item() + d.qvel.sum().item()):
                    failure = "MuJoCo reported bad accelerations (divergence)" if bad else "NaN in the state"
                    k_last = k - 1
                    break
                if pl.off_runway:
                    failure = "a wheel left the runway heightfield (runway too short for this run)"
                    k_last = k - 1
                    break
                # the plant's forces at the state reached, so that the recorded forces and
                # positions belong to the same instant (the callbacks are pure: this
                # changes nothing for the next step)
                mujoco.mj_forward(m, d)
                c2 = clock()
                # sense
                v_now = (float(d.qvel[i_tx]), float(d.qvel[i_ax]))
                a_true = ((v_now[0] - v_prev[0]) / self.period, (v_now[1] - v_prev[1]) / self.period)
                v_prev = v_now
                a1m, a2m, om = self.sensors.measure(a_true[0], a_true[1], pl.wheels_omega())
                loads = tuple(w.F_n for w in pl.wheels)
                c3 = clock()
                # estimate
                tb_tug = (self.brakes[0].torque, self.brakes[1].torque)
                est = self.estimator.step(d.time, (a1m, a2m), om, loads, tb_tug, scales, d.time >= onset)
                c4 = clock()
                # control
                b0, b1 = self.brakes
                ms = Measurements(t=d.time, t_onset=onset, estimate=est, omega_meas=om,
                                  brake_pressure_Pa=(b0.p, b1.p), brake_torque_Nm=tb_tug,
                                  speed_meas=est.v1 if est is not None else v_now[0],
                                  oracle=Oracle(loads, scales))
                try:
                    cmd = check_command(self.controller.step(ms), p_max, self._who)
                    required = record_diagnostics(cmd.diagnostics, slip_targets, extra, k, n_periods)
                except CommandError as exc:   # an invalid command: a failure of the run
                    failure, cause = (str(exc) if str(exc).startswith("controller ") else
                                      f"controller {self._who}: {exc}"), exc
                    k_last = k - 1
                    break
                except Exception as exc:      # the controller's own code raised
                    failure, cause = f"controller {self._who}: step raised {type(exc).__name__}: {exc}", exc
                    k_last = k - 1
                    break
                c5 = clock()
                # actuate
                caps[0] = b0.step(cmd.front_Pa)
                caps[1] = b1.step(cmd.rear_Pa)
                c6 = clock()
                self._record(cols, k, est, (a1m, a2m), om, slip_targets, required)
                c7 = clock()
                for i_, dt_ in enumerate((c1 - c0, c2 - c1, c3 - c2, c4 - c3, c5 - c4, c6 - c5, c7 - c6)):
                    stage[i_] += dt_
                k_last = k
                if progress is not None:
                    progress(d.time)
                if d.time >= onset and v_now[1] < stop_v:
                    stopped = True
                    break
        n = k_last + 1
        cols.update(extra)
        result = Result(condition=self.cond.name, controller=self.controller_name, seed=self.seed,
                        columns={k_: v[:n].copy() for k_, v in cols.items()}, brake_onset_s=onset,
                        stopped=stopped, partial=bool(failure), failure=failure,
                        wall_time_s=time.perf_counter() - wall0,
                        meta={"timestep_s": sp.timestep, "control_period_s": self.period,
                              "aircraft_weight_N": longitudinal_masses(self.params)[1] * G,
                              "nlg_operator_limit_N": self.params.aircraft.nlg_operator_limit,
                              "physics_steps": k_last * self.N,
                              "stage_wall_time_s": dict(zip(STAGES, stage))})
        if failure:
            raise SimulationFailed(failure, float(d.time), result) from cause
        return result

    # --------------------------------------------------------------- record
    def _record(self, cols, k, est, acc_meas, omega_meas, slip_targets, required) -> None:
        d, pl, h = self.d, self.plant, self.am.handles
        qpos, qvel = d.qpos, d.qvel
        c = cols
        c["time_s"][k] = d.time
        c["ft_N"][k] = pl.Ft
        c["fgf_N"][k] = pl.F_GF
        c["puhs_front_N"][k], c["puhs_rear_N"][k], c["puhs_base_N"][k] = pl.contact
        c["tug_speed_mps"][k] = qvel[h.dof["tug_x"]]
        c["aircraft_speed_mps"][k] = qvel[h.dof["aircraft_x"]]
        c["tug_x_m"][k] = qpos[h.qpos["tug_x"]]
        c["aircraft_x_m"][k] = qpos[h.qpos["aircraft_x"]]
        c["tug_z_m"][k] = qpos[h.qpos["tug_z"]]
        c["tug_pitch_rad"][k] = qpos[h.qpos["tug_pitch"]]
        c["aircraft_z_m"][k] = qpos[h.qpos["aircraft_z"]]
        c["aircraft_pitch_rad"][k] = qpos[h.qpos["aircraft_pitch"]]
        c["nlg_strut_m"][k] = d.ten_length[self._ten[0]]
        c["mlg_strut_m"][k] = d.ten_length[self._ten[1]]
        c["tug_accel_meas_mps2"][k], c["aircraft_accel_meas_mps2"][k] = acc_meas
        c["brake_pressure_front_Pa"][k] = self.brakes[0].p
        c["brake_pressure_rear_Pa"][k] = self.brakes[1].p
        c["required_force_N"][k] = required
        record_estimate(c, k, est)
        for key, i in self._qpos_keys:
            c[key][k] = qpos[i]
        v_eps = self.params.tug_tire.v_eps
        for (R, ks, kt, kn, kf, kb, ko, km, kz), w, lam_t, om in zip(self._wheel_keys, pl.wheels, slip_targets,
                                                                   omega_meas):
            v = w.v
            c[ks][k] = (v - w.omega * R) / v if v > v_eps else 0.0
            c[kt][k] = lam_t
            c[kn][k] = w.F_n
            c[kf][k] = -w.F_x
            c[kb][k] = -w.tau_b
            c[ko][k] = w.omega
            c[km][k] = om
            c[kz][k] = w.z
