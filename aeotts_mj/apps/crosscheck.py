r"""The MuJoCo model against the independent analytic model, on the same inputs.

``crosscheck(condition, controller, seed, params)`` runs one braking case twice: with
``loop.simulation.Simulation`` (MuJoCo, ``plant.py``) and with ``loop.analytic.simulate`` (the paper's
equations as an ODE, ``solve_ivp``), on the same runway profile, the same parameter
set, the same anti-skid law, and either the same controller (a fresh instance of the
same factory in each loop, with the same seeded sensor noise) or the same prescribed tug
brake torques; and compares the signals sample by sample. ``aeotts crosscheck`` prints
the dict it returns (JSON-serialisable; NaN becomes None).

Comparison (per signal, over the samples from brake onset to the first of the two stops)
-----------------------------------------------------------------------------------------
For the MuJoCo trace b and the analytic trace a on the common sample times::

    peak_*      = max |·|,   rms_* = sqrt(mean(·²))
    peak_diff   = max |a − b|
    nrmse       = sqrt(mean((a − b)²)) / sqrt(mean(b²))          (relative L2 error)
    nrmse_range = sqrt(mean((a − b)²)) / (max b − min b)
    peak_rel_diff = (peak_a − peak_b) / peak_b

``nrmse`` (normalised by the RMS of the MuJoCo trace) is the figure the tests bound;
``nrmse_range`` is given for signals that sit on a large offset (axle loads) or cross
zero (slips of free-rolling wheels), where the relative L2 error says little.

The MuJoCo run records its force signals (Ft, F_GF, tyre loads and forces) in the
callback of the last physics step of each control period, i.e. from the state 1 ms
(one ``sim.timestep``) before ``time_s``, while positions and speeds are at ``time_s``.
``crosscheck`` samples the analytic model at ``time_s`` (no correction) and reports
this lag as ``mujoco_force_lag_s``.

Also here: :func:`statics_check` (static loads: analytic equations, MuJoCo at rest,
``model.statics``), :func:`frequencies` (the linearised vertical model's natural
frequencies from the analytic M, C, K against MuJoCo linearised by
``mujoco.mjd_transitionFD``) and :func:`passive_response` (both models rolling unbraked
over a runway: dominant frequencies of the vertical signals by Welch's method).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable

import numpy as np

import mujoco

from aeotts_mj.engines import analytic, callbacks, model as model_mod
from aeotts_mj.loop import analytic as analytic_loop, simulation as sim_mod
from aeotts_mj.laws import terrain
from aeotts_mj.core.params import CONTROLLERS, G, ParamError, Params, get_condition
from aeotts_mj.engines.plant import Plant
from aeotts_mj.core.presets import preset

__all__ = [
    "ONBOARD_MEASURES",
    "SIGNALS", "SLIP_MIN_SPEED", "PRESCRIBED_CASES", "TOLERANCES", "compare_signal", "run_mujoco",
    "compare_results", "mujoco_slip_split", "crosscheck", "statics_check", "paper_static_loads",
    "VERTICAL_JOINTS", "frequencies", "PASSIVE_SIGNALS", "dominant_frequency", "passive_runs",
    "compare_passive", "passive_response",
]

SIGNALS = {
    "nlg_force": "ft_N",
    "puhs_vertical_force": "fgf_N",
    "tug_speed": "tug_speed_mps",
    "aircraft_speed": "aircraft_speed_mps",
    "tug_distance": "tug_x_m",
    "aircraft_distance": "aircraft_x_m",
    "tug_front_load": "tug_front_normal_load_N",
    "tug_rear_load": "tug_rear_normal_load_N",
    "main_load": "main_normal_load_N",
    "tug_front_slip": "tug_front_slip",
    "tug_rear_slip": "tug_rear_slip",
    "main_slip": "main_slip",
    "tug_front_braking_force": "tug_front_braking_force_N",
    "tug_rear_braking_force": "tug_rear_braking_force_N",
    "main_braking_force": "main_braking_force_N",
    "tug_pitch": "tug_pitch_rad",
    "aircraft_pitch": "aircraft_pitch_rad",
}
"""Compared signals: report name → ``result.COLUMNS`` name."""

ONBOARD_MEASURES = ("mu_convergence_time_s", "mu_excited_pct", "mu_est_error_pct", "load_est_rmse_N",
                    "onset_detect_delay_s")
"""The measures of the onboard estimates (``core.result.onboard_metrics``) reported for both
engines under ``sensing.model = onboard`` (issue 18's friction-convergence target is stated
for MuJoCo and for the analytic model)."""

SLIP_SIGNALS = {"tug_front_slip": "tug_speed_mps", "tug_rear_slip": "tug_speed_mps", "main_slip": "aircraft_speed_mps"}
SLIP_MIN_SPEED = 1.0
"""Slips are compared only where both models' speeds exceed this [m/s]: near standstill the
slip ratio is a ratio of vanishing speeds (MuJoCo's column is set to 0 below v_eps), and
one sample of the last 10 ms, when the two stops differ by a period, would dominate."""

PRESCRIBED_CASES = {
    "tug-unbraked": (0.0, 0.0),
    "tug-constant": (2.0e4, 6.0e3),
}
"""Named prescribed-torque cases: tug brake torque capacities (front, rear) [N·m] held
from brake onset, the aircraft on its anti-skid. ``tug-unbraked``: the tug rolls free
(the problem of the paper's introduction: Ft ≈ m1/(m1 + mA)·F3 plus ringing).
``tug-constant``: 20 kN·m / 6 kN·m, 51 kN / 15 kN at the tug tyres, below both wheels'
adhesion; the tug trails (Ft > 0) while the main gear is loaded and out-brakes the
aircraft (Ft < 0, the peak) late in the stop when h2 = 10 m has moved the main-gear load
onto the nose, so Ft crosses zero and both PUHS baffles work."""

TOLERANCES = {
    "open_loop": {"braking_distance_rel": 0.01, "nlg_peak_rel": 0.05, "nlg_nrmse": 0.05},
    "closed_loop": {"nlg_peak_rel": 0.10, "braking_distance_rel": 0.01},
}
"""The agreement the tests require (tests/test_crosscheck.py gives the reason of each):
``checks`` in the :func:`crosscheck` output applies them."""


class _PrescribedBrake:
    """Stands in for ``brakes.HydraulicBrake`` in ``loop.simulation.Simulation``: the torque capacity is
    a prescribed function of the time since onset, sampled when the brake steps (at the end
    of each control period) and held over the next one, as the analytic model does."""

    def __init__(self, sim, fn: Callable[[float], tuple[float, float]], index: int, gain: float):
        self.sim, self.fn, self.index, self.gain = sim, fn, index, gain
        self._T = 0.0

    def step(self, p_cmd: float) -> float:
        # The sample time on the control-period grid: MuJoCo's clock is a sum of steps
        # (500 × 1e-3 s is 0.5000000000000003 s, 2000 × 2.5e-4 s is 0.49999999999997 s),
        # and a prescribed onset must not slip by a period on it.
        period = self.sim.period
        t = round(float(self.sim.d.time) / period) * period
        self._T = float(self.fn(t - self.sim.params.sim.brake_onset)[self.index])
        return self._T

    @property
    def torque(self) -> float:
        return self._T

    @property
    def p(self) -> float:
        return self._T / self.gain


def _nan_to_none(x):
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_none(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def compare_signal(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """The figures of the module docstring for analytic trace ``a`` and MuJoCo trace ``b``.

    Parameters
    ----------
    a, b : numpy.ndarray
        The analytic and the MuJoCo trace on the same sample times [the signal's unit].
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = a - b
    rms_b = float(np.sqrt(np.mean(b ** 2)))
    rng = float(np.max(b) - np.min(b))
    rmsd = float(np.sqrt(np.mean(d ** 2)))
    pa, pb = float(np.max(np.abs(a))), float(np.max(np.abs(b)))
    return {
        "peak_analytic": pa, "peak_mujoco": pb,
        "rms_analytic": float(np.sqrt(np.mean(a ** 2))), "rms_mujoco": rms_b,
        "peak_diff": float(np.max(np.abs(d))),
        "peak_rel_diff": (pa - pb) / pb if pb > 0 else math.nan,
        "nrmse": rmsd / rms_b if rms_b > 0 else math.nan,
        "nrmse_range": rmsd / rng if rng > 0 else math.nan,
    }


def run_mujoco(params: Params, condition: str, controller: str, seed: int, *, profile=None,
               tug_brake_torque=None, duration: float | None = None, controller_factory=None,
               estimator_factory=None):
    """The MuJoCo run of a cross-check case (``loop.simulation.Simulation``), with prescribed tug brake
    torques substituted for the hydraulic brakes when given.

    Parameters
    ----------
    params : Params
        The parameter set.
    condition : str
        ``standard``, ``wet`` or ``class-c``.
    controller : str
        A controller name (ignored, ``none``, with prescribed torques).
    seed : int
        Runway and sensor-noise seed.
    profile : terrain.Profile, optional
        The runway (default: the condition's).
    tug_brake_torque : pair or callable, optional
        Prescribed tug brake torques [N·m] (``analytic._as_torque_fn``).
    duration : float, optional
        Largest simulated time [s].
    controller_factory, estimator_factory : callable, optional
        As ``loop.simulation.Simulation`` takes them; default its controller and, without a controller
        or with prescribed torques, no estimator (else the UKF).
    """
    fn = analytic._as_torque_fn(tug_brake_torque)
    name = controller if fn is None else "none"
    if estimator_factory is None:
        estimator_factory = (analytic.null_estimator_factory if (fn is not None or controller == "none")
                             else analytic.default_estimator_factory())
    s = sim_mod.Simulation(params, condition, name, seed, profile=profile, estimator_factory=estimator_factory,
                           controller_factory=controller_factory)
    if fn is not None:
        g = params.brakes.tug_torque_gain
        s.brakes = (_PrescribedBrake(s, fn, 0, g), _PrescribedBrake(s, fn, 1, g))
    t0 = time.perf_counter()
    r = s.run(duration)
    r.wall_time_s = time.perf_counter() - t0
    if fn is not None:
        r.controller = "prescribed"
    return r


def compare_results(ra, rm) -> dict[str, Any]:
    """Per-signal comparison and the braking figures of an analytic and a MuJoCo result.

    Parameters
    ----------
    ra, rm : Result
        The analytic and the MuJoCo result of the same case (same sample times).
    """
    ca, cm = ra.columns, rm.columns
    n = min(len(ca["time_s"]), len(cm["time_s"]))
    ta, tm = ca["time_s"][:n], cm["time_s"][:n]
    if not np.allclose(ta, tm, atol=1e-9):
        raise RuntimeError("the two runs are not sampled at the same times")
    win = tm >= rm.brake_onset_s - 1e-12
    signals = {}
    for name, col in SIGNALS.items():
        a, b = ca[col][:n][win], cm[col][:n][win]
        if col in ("tug_x_m", "aircraft_x_m"):
            a, b = a - a[0], b - b[0]          # distance from brake onset
        if col in SLIP_SIGNALS:
            vcol = SLIP_SIGNALS[col]
            fast = (ca[vcol][:n][win] > SLIP_MIN_SPEED) & (cm[vcol][:n][win] > SLIP_MIN_SPEED)
            a, b = a[fast], b[fast]
        if a.size == 0 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        signals[name] = compare_signal(a, b)
    ma, mm = ra.metrics(), rm.metrics()
    summary = {}
    for key in ("braking_distance_m", "stop_time_s", "peak_nlg_force_N", "rms_nlg_force_N"):
        va, vm = ma.get(key, math.nan), mm.get(key, math.nan)
        summary[key] = {"analytic": va, "mujoco": vm,
                        "rel_diff": (va - vm) / vm if vm not in (0, None) and math.isfinite(vm) else math.nan}
    out = {"signals": signals, "summary": summary, "n_samples_compared": int(np.sum(win)),
           "stopped": {"analytic": bool(ra.stopped), "mujoco": bool(rm.stopped)}}
    if mm.get("sensing_model") == "onboard":       # the onboard estimates' measures, of each engine
        out["onboard"] = {key: {"analytic": ma.get(key), "mujoco": mm.get(key)} for key in ONBOARD_MEASURES}
    return out


def mujoco_slip_split(rm, timestep: float, R: float) -> dict[str, float]:
    """How far MuJoCo's tyre slip runs ahead of the slip its sensors see (tug wheels).

    ``plant.py`` evaluates each tyre force at v_r = R·ω' − v with ω' the spin after the
    step and v the wheel-centre speed *before* it; ``*_slip`` records that slip, while the
    sensors (and the estimator, and a controller) see ω' with the speed after the step.
    The two differ by ≈ |a|·dt/v. Returns, over the braking window at speeds above
    ``SLIP_MIN_SPEED``, the mean of (recorded slip − post-step slip) per tug wheel and the
    mean of |a|·dt/v that the splitting predicts.

    Parameters
    ----------
    rm : Result
        The MuJoCo result.
    timestep : float
        Physics step dt [s].
    R : float
        Tug wheel radius [m].
    """
    c = rm.columns
    t = c["time_s"]
    v = c["tug_speed_mps"]
    a = np.gradient(v, t)
    sel = (t >= rm.brake_onset_s) & (v > SLIP_MIN_SPEED)
    out = {"predicted_mean": float(np.mean(np.abs(a[sel]) * timestep / v[sel])) if np.any(sel) else math.nan}
    for w in ("tug_front", "tug_rear"):
        post = (v - c[f"{w}_omega_radps"] * R) / v
        out[f"{w}_mean"] = float(np.mean(c[f"{w}_slip"][sel] - post[sel])) if np.any(sel) else math.nan
    return out


def _checks(out: dict, closed_loop: bool) -> dict[str, Any]:
    s, sig = out["summary"], out["signals"]
    tol = TOLERANCES["closed_loop" if closed_loop else "open_loop"]
    res: dict[str, Any] = {"tolerances": tol}
    res["braking_distance"] = abs(s["braking_distance_m"]["rel_diff"]) <= tol["braking_distance_rel"]
    res["nlg_peak"] = abs(s["peak_nlg_force_N"]["rel_diff"]) <= tol["nlg_peak_rel"]
    if "nlg_nrmse" in tol:
        res["nlg_nrmse"] = sig["nlg_force"]["nrmse"] <= tol["nlg_nrmse"]
    res["all"] = all(v for k, v in res.items() if k != "tolerances")
    return res


def crosscheck(condition: str = "standard", controller: str = "none", seed: int = 1,
               params: Params | None = None, *, tug_brake_torque=None, paper_literal: bool = False,
               duration: float | None = None, profile=None, method: str = analytic.DEFAULT_METHOD,
               controller_factory: Callable | None = None, estimator_factory: Callable | None = None,
               with_literal: bool = False, align_force_lag: bool = False) -> dict[str, Any]:
    """Run both models on one case and compare them (module docstring); a JSON-ready dict.

    Parameters
    ----------
    condition : str
        ``standard``, ``wet`` or ``class-c``.
    controller : str
        A controller name of ``params.CONTROLLERS`` (the same factory makes one instance
        for each loop), or a key of :data:`PRESCRIBED_CASES`.
    seed : int
        Runway and sensor-noise seed.
    params : Params, optional
        Default: the paper preset.
    tug_brake_torque : pair or callable, optional
        Prescribed tug brake torques [N·m] (``analytic._as_torque_fn``), instead of a controller.
    paper_literal : bool
        Compare MuJoCo with the paper-literal analytic variant instead.
    with_literal : bool
        Also run the paper-literal variant and report its differences from the consistent one.
    align_force_lag : bool
        Sample the analytic force signals one ``sim.timestep`` before each sample time, as
        MuJoCo records them (module docstring); default False (both at ``time_s``).
    duration : float, optional
        Largest simulated time [s].
    method : str
        ``solve_ivp`` method of the analytic model.
    profile : terrain.Profile, optional
        The runway of both models (default: the condition's, ``terrain.load_runway``).
    controller_factory, estimator_factory : callable, optional
        ``(name, params, period_s) -> Controller`` and ``(params, period_s, statics) ->
        Estimator``, used by both models (default: each model's own).

    Returns
    -------
    dict
        ``case`` (inputs), ``signals`` (per signal: peaks, RMS, peak difference, nrmse,
        nrmse_range), ``summary`` (braking distance, stop time, NLG peak and RMS of each
        model, relative differences), under onboard sensing ``onboard`` (each engine's
        :data:`ONBOARD_MEASURES`), ``checks`` (the :data:`TOLERANCES` applied),
        ``mujoco_slip_split`` (:func:`mujoco_slip_split`), ``run_time_s`` (wall time of each model),
        ``analytic_solver`` (function evaluations, Jacobians, LU decompositions),
        ``normalisation`` (a sentence), ``mujoco_force_lag_s``, optionally ``paper_literal``.
    """
    params = preset("paper") if params is None else params
    get_condition(condition)
    if tug_brake_torque is None and controller in PRESCRIBED_CASES:
        tug_brake_torque = PRESCRIBED_CASES[controller]
        case_name = controller
        controller = "none"
        prescribed = tug_brake_torque is not None
    elif tug_brake_torque is not None:
        case_name = "prescribed"
        prescribed = True
    else:
        if controller not in CONTROLLERS:
            raise ParamError(f"unknown controller {controller!r}; choose one of "
                             f"{', '.join(CONTROLLERS + tuple(PRESCRIBED_CASES))}")
        case_name = controller
        prescribed = False
    if profile is None:
        profile = terrain.load_runway(get_condition(condition).runway_class, seed, params.runway)
    rm = run_mujoco(params, condition, controller, seed, profile=profile,
                    tug_brake_torque=tug_brake_torque if prescribed else None, duration=duration,
                    controller_factory=controller_factory, estimator_factory=estimator_factory)
    ra = analytic_loop.simulate(params, condition, controller, seed, profile=profile, duration=duration,
                           paper_literal=paper_literal, tug_brake_torque=tug_brake_torque if prescribed else None,
                           controller_factory=controller_factory, estimator_factory=estimator_factory,
                           method=method, force_sample_lag=params.sim.timestep if align_force_lag else 0.0)
    out = compare_results(ra, rm)
    out["checks"] = _checks(out, closed_loop=not prescribed and controller != "none")
    out["mujoco_slip_split"] = mujoco_slip_split(rm, params.sim.timestep, params.tug.wheel_radius)
    out["case"] = {"condition": condition, "controller": case_name, "seed": seed,
                   "tug_brake_torque_Nm": list(tug_brake_torque) if (prescribed and not callable(tug_brake_torque))
                   else ("callable" if prescribed else None),
                   "paper_literal": bool(paper_literal), "method": method,
                   "align_force_lag": bool(align_force_lag), "mujoco_timestep_s": params.sim.timestep}
    out["run_time_s"] = {"mujoco": rm.wall_time_s, "analytic": ra.wall_time_s,
                         "analytic_integration": ra.meta.get("integrate_s", math.nan)}
    out["analytic_solver"] = {k: ra.meta[k] for k in ("method", "rtol", "nfev", "njev", "nlu")}
    out["normalisation"] = ("nrmse = RMS(analytic - mujoco) / RMS(mujoco) over the samples from brake onset to "
                            "the first stop; nrmse_range divides by (max - min) of the MuJoCo trace instead")
    out["mujoco_force_lag_s"] = params.sim.timestep
    if with_literal and not paper_literal:
        rl = analytic_loop.simulate(params, condition, controller, seed, profile=profile, duration=duration,
                               paper_literal=True, tug_brake_torque=tug_brake_torque if prescribed else None,
                               controller_factory=controller_factory, estimator_factory=estimator_factory,
                               method=method)
        lit = compare_results(rl, ra)
        out["paper_literal"] = {"against": "analytic (consistent)", "summary": lit["summary"],
                                "signals": {k: lit["signals"][k] for k in
                                            ("nlg_force", "tug_front_load", "tug_rear_load", "main_load",
                                             "aircraft_distance") if k in lit["signals"]},
                                "run_time_s": rl.wall_time_s}
    return _nan_to_none(out)


# --------------------------------------------------------------------- statics
def statics_check(params: Params | None = None) -> dict[str, Any]:
    """Static loads [N] three ways: the analytic equations' own equilibrium
    (``AnalyticModel.solve_statics``), the MuJoCo model at rest (``plant.Plant`` forces after
    0.2 s at rest on a flat runway, and the largest |qacc| at the home keyframe), and
    ``model.statics``; with the relative differences [-].

    Parameters
    ----------
    params : Params, optional
        Default: the paper preset.
    """
    params = preset("paper") if params is None else params
    am = analytic.AnalyticModel(params)
    sa = am.statics
    flat = terrain.flat_profile(params.runway)
    mm = model_mod.build(params, flat)
    d = mm.home()
    d.qvel[:] = 0.0
    pl = Plant(mm)
    with callbacks.installed("crosscheck.statics_check", pl.passive, pl.control):
        mujoco.mj_forward(mm.mj, d)
        qacc0 = float(np.max(np.abs(d.qacc)))
        for _ in range(int(round(0.2 / mm.mj.opt.timestep))):
            mujoco.mj_step(mm.mj, d)
            pl.commit()
    w = pl.wheels
    mj = {"tug_front": w[0].F_n, "tug_rear": w[1].F_n, "puhs": pl.F_GF, "main_gear": w[2].F_n}
    st = mm.statics
    closed = {"tug_front": st.tug_front, "tug_rear": st.tug_rear, "puhs": st.puhs, "main_gear": st.main_gear}
    an = {"tug_front": sa.tug_front, "tug_rear": sa.tug_rear, "puhs": sa.puhs, "main_gear": sa.main_gear}
    lit = paper_static_loads(params)
    out = {
        "analytic_N": an, "mujoco_N": mj, "closed_form_N": closed,
        "analytic_vs_closed": {k: (an[k] - closed[k]) / closed[k] for k in an},
        "mujoco_vs_closed": {k: (mj[k] - closed[k]) / closed[k] for k in an},
        "analytic_vs_mujoco": {k: (an[k] - mj[k]) / mj[k] for k in an},
        "paper_eq6_8_N": lit,
        "paper_eq6_8_vs_analytic": {k: (lit[k] - an[k]) / an[k] for k in lit},
        "analytic_residual_accel": sa.residual,
        "mujoco_home_max_abs_qacc": qacc0,
        "puhs_contacts_N": {"analytic": [sa.baffle_front, sa.baffle_rear, sa.baseplate],
                            "closed_form": [st.baffle_front, st.baffle_rear, st.baseplate]},
    }
    return _nan_to_none(out)


def paper_static_loads(params: Params) -> dict[str, float]:
    """The static parts of the paper's printed Eqs. 6-8 [N] (the nose load split by lr/(l1+lr)).

    Parameters
    ----------
    params : Params
        The parameter set.
    """
    t, a = params.tug, params.aircraft
    W, L = t.cg_to_front_axle + t.cg_to_rear_axle, a.cg_to_nose_wheel + a.cg_to_main_wheel
    base = t.mass * G + a.cg_to_main_wheel / L * a.mass * G
    return {"tug_front": t.cg_to_rear_axle / W * base, "tug_rear": t.cg_to_front_axle / W * base,
            "main_gear": a.cg_to_nose_wheel / L * a.mass * G}


# ---------------------------------------------------------------- frequencies
VERTICAL_JOINTS = ("tug_z", "tug_pitch", "aircraft_z", "aircraft_pitch", "nlg_z", "mlg_z")
"""The vertical coordinates (z1, θ1, z2, θ2, z3, z4) whose modes are compared."""


def frequencies(params: Params | None = None) -> dict[str, Any]:
    """Vertical natural frequencies [Hz]: the analytic M, C, K (written out, and by finite
    differences of the analytic right-hand side) against MuJoCo linearised about the
    rolling equilibrium on a flat runway by ``mujoco.mjd_transitionFD``.

    MuJoCo's discrete transition matrix A (dt = sim.timestep) has eigenvalues μ = e^{s·dt};
    s = log(μ)/dt. Each analytic vertical mode s_a is matched with the MuJoCo eigenvalue
    nearest to it among those whose eigenvector lies mostly (> 50 %) in the vertical
    coordinates; both damped frequencies |Im s|/2π and ω_n = |s|/2π are reported.

    Parameters
    ----------
    params : Params, optional
        Default: the paper preset.
    """
    params = preset("paper") if params is None else params
    am = analytic.AnalyticModel(params)
    M, C, K = am.vertical_matrices()
    hand = analytic.natural_frequencies(M, K, C)
    Kn, Cn = am.numerical_vertical_matrices()
    num = analytic.natural_frequencies(M, Kn, Cn)
    s_an = np.array([complex(*v) for v in num["eigenvalues"]])
    s_an = s_an[s_an.imag > 1e-9]
    s_an = s_an[np.argsort(s_an.imag)]
    # MuJoCo
    mm = model_mod.build(params, terrain.flat_profile(params.runway))
    m, d = mm.mj, mm.home()
    pl = Plant(mm)
    nv = m.nv
    A = np.zeros((2 * nv + m.na, 2 * nv + m.na))
    with callbacks.installed("crosscheck.frequencies", pl.passive, pl.control):
        mujoco.mj_forward(m, d)
        mujoco.mjd_transitionFD(m, d, 1e-6, True, A, None, None, None)
    mu, vec = np.linalg.eig(A)
    dt = float(m.opt.timestep)
    keep = np.abs(mu) > 1e-12
    s_mj = np.log(mu[keep].astype(complex)) / dt
    vec = vec[:, keep]
    vdofs = [mm.handles.dof[j] for j in VERTICAL_JOINTS]
    vidx = vdofs + [nv + i for i in vdofs]   # tangent-space position and velocity rows
    frac = np.sum(np.abs(vec[vidx, :]) ** 2, axis=0) / np.maximum(np.sum(np.abs(vec) ** 2, axis=0), 1e-300)
    cand = np.where((s_mj.imag > 1e-6) & (frac > 0.5))[0]
    modes = []
    for sa in s_an:
        j = cand[np.argmin(np.abs(s_mj[cand] - sa))] if cand.size else None
        sm = s_mj[j] if j is not None else complex(math.nan, math.nan)
        modes.append({
            "analytic_damped_Hz": sa.imag / (2 * math.pi), "mujoco_damped_Hz": sm.imag / (2 * math.pi),
            "analytic_natural_Hz": abs(sa) / (2 * math.pi), "mujoco_natural_Hz": abs(sm) / (2 * math.pi),
            "analytic_damping_ratio": -sa.real / abs(sa), "mujoco_damping_ratio": -sm.real / abs(sm),
            "rel_diff_damped": (sa.imag - sm.imag) / sm.imag,
        })
    lit = analytic.AnalyticModel(params, paper_literal=True)
    Ml, Cl, Kl = lit.vertical_matrices()
    lit_f = analytic.natural_frequencies(Ml, Kl, Cl)
    out = {
        "analytic_hand_MCK": {k: v for k, v in hand.items() if k != "eigenvalues"},
        "analytic_numerical": {k: num[k] for k in ("undamped_Hz", "damped_Hz", "damping_ratio")},
        "modes": modes,
        "mujoco_timestep_s": dt,
        "paper_literal_MCK": {k: v for k, v in lit_f.items() if k != "eigenvalues"},
        "paper_literal_max_real_part": float(max(complex(*v).real for v in lit_f["eigenvalues"])),
        "note": ("analytic_hand_MCK: the written-out M, C, K of AnalyticModel.vertical_matrices (no geometric "
                 "terms); analytic_numerical and modes: finite differences of the full analytic right-hand side "
                 "(with the preload moment-arm terms), matched to mjd_transitionFD of MuJoCo, whose semi-implicit "
                 "Euler step with explicit tyre damping shifts a mode by O(ω·dt): +0.6 % at 12 Hz, +0.7 % at "
                 "17 Hz for dt = 1 ms, ten times less at 0.1 ms"),
    }
    return _nan_to_none(out)


# ----------------------------------------------------------- passive response
PASSIVE_SIGNALS = ("tug_z_m", "tug_pitch_rad", "aircraft_z_m", "aircraft_pitch_rad", "nlg_strut_m",
                   "mlg_strut_m", "tug_front_normal_load_N", "tug_rear_normal_load_N", "main_normal_load_N",
                   "fgf_N", "ft_N")
"""The signals (``result.COLUMNS`` names) of the passive-response comparison."""


def dominant_frequency(x: np.ndarray, fs: float, fmin: float = 0.2, nperseg: int | None = None) -> float:
    """Frequency [Hz] of the largest peak of the Welch PSD of ``x`` above ``fmin``, refined by
    a parabola through the peak bin and its neighbours (in log power).

    Parameters
    ----------
    x : numpy.ndarray
        The signal (its mean is removed).
    fs : float
        Sample rate [Hz].
    fmin : float
        Lowest frequency considered [Hz].
    nperseg : int, optional
        Welch segment length [samples] (default ``min(len(x), 512)``).
    """
    from scipy.signal import welch

    x = np.asarray(x, dtype=float) - np.mean(x)
    nperseg = nperseg or min(len(x), 512)
    f, P = welch(x, fs=fs, nperseg=nperseg, detrend="linear")
    sel = np.where(f >= fmin)[0]
    i = sel[np.argmax(P[sel])]
    if 0 < i < len(P) - 1 and P[i - 1] > 0 and P[i + 1] > 0:
        a, b, c = np.log(P[i - 1]), np.log(P[i]), np.log(P[i + 1])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(f[i] + shift * (f[1] - f[0]))
    return float(f[i])


def passive_runs(params: Params | None = None, condition: str = "class-c", seed: int = 1, duration: float = 8.0,
                 mujoco_timestep: float | None = None, models: tuple = ("analytic", "mujoco")) -> dict[str, Any]:
    """Both models rolling unbraked (brake onset moved past the end) over the condition's
    runway for ``duration`` [s]; {model name: result.Result}. ``mujoco_timestep`` runs MuJoCo at
    another physics step (the control period kept).

    Parameters
    ----------
    params : Params, optional
        Default: the paper preset.
    condition : str
        The condition whose runway is rolled over.
    seed : int
        Runway seed.
    duration : float
        Simulated time [s].
    mujoco_timestep : float, optional
        MuJoCo's physics step [s] (default ``sim.timestep``).
    models : tuple of str
        Which models to run, ``"analytic"`` and/or ``"mujoco"``.
    """
    params = preset("paper") if params is None else params
    p = dataclasses.replace(params, sim=dataclasses.replace(params.sim, brake_onset=duration + 10.0))
    profile = terrain.load_runway(get_condition(condition).runway_class, seed, p.runway)
    out = {}
    if "mujoco" in models:
        pm = p
        if mujoco_timestep is not None:
            period = p.sim.timestep * p.sim.control_substeps
            pm = dataclasses.replace(p, sim=dataclasses.replace(
                p.sim, timestep=float(mujoco_timestep), control_substeps=int(round(period / mujoco_timestep))))
        out["mujoco"] = run_mujoco(pm, condition, "none", seed, profile=profile, duration=duration)
    if "analytic" in models:
        out["analytic"] = analytic_loop.simulate(p, condition, "none", seed, profile=profile, duration=duration,
                                            stop=False)
    return out


def compare_passive(ra, rm, skip: float = 1.0) -> dict[str, Any]:
    """Per vertical signal (:data:`PASSIVE_SIGNALS`), after ``skip`` [s] of start-up transient:
    the dominant frequency of each (:func:`dominant_frequency`), the RMS of each about its
    mean and ``nrmse_ac`` = RMS of the difference of the mean-free traces / RMS of MuJoCo's.

    Parameters
    ----------
    ra, rm : Result
        The analytic and the MuJoCo run of :func:`passive_runs`.
    skip : float
        Start-up time left out [s].
    """
    n = min(len(ra), len(rm))
    t = rm.columns["time_s"][:n]
    sel = t >= skip
    fs = 1.0 / float(np.median(np.diff(t)))
    out: dict[str, Any] = {"skip_s": skip, "sample_rate_Hz": fs, "signals": {},
                           "frequency_resolution_Hz": fs / min(int(np.sum(sel)), 512),
                           "run_time_s": {"mujoco": rm.wall_time_s, "analytic": ra.wall_time_s}}
    for col in PASSIVE_SIGNALS:
        a, b = ra.columns[col][:n][sel], rm.columns[col][:n][sel]
        fa, fb = dominant_frequency(a, fs), dominant_frequency(b, fs)
        da, db = a - np.mean(a), b - np.mean(b)
        out["signals"][col] = {
            "dominant_Hz_analytic": fa, "dominant_Hz_mujoco": fb, "rel_diff_dominant": (fa - fb) / fb,
            "rms_ac_analytic": float(np.sqrt(np.mean(da ** 2))), "rms_ac_mujoco": float(np.sqrt(np.mean(db ** 2))),
            "nrmse_ac": float(np.sqrt(np.mean((da - db) ** 2)) / max(np.sqrt(np.mean(db ** 2)), 1e-300)),
        }
    for name, col in (("tug_rear", "tug_rear_normal_load_N"), ("tug_front", "tug_front_normal_load_N")):
        out[f"{name}_airborne_fraction"] = {"analytic": float(np.mean(ra.columns[col][:n][sel] <= 0.0)),
                                            "mujoco": float(np.mean(rm.columns[col][:n][sel] <= 0.0))}
    return out


def passive_response(params: Params | None = None, condition: str = "class-c", seed: int = 1,
                     duration: float = 8.0, skip: float = 1.0,
                     mujoco_timestep: float | None = None) -> dict[str, Any]:
    """Both models rolling unbraked over the condition's runway (:func:`passive_runs`),
    compared by :func:`compare_passive`; JSON-ready.

    Parameters
    ----------
    params : Params, optional
        Default: the paper preset.
    condition : str
        The condition whose runway is rolled over.
    seed : int
        Runway seed.
    duration : float
        Simulated time [s].
    skip : float
        Start-up time left out of the comparison [s].
    mujoco_timestep : float, optional
        MuJoCo's physics step [s] (default ``sim.timestep``).
    """
    runs = passive_runs(params, condition, seed, duration, mujoco_timestep)
    out = compare_passive(runs["analytic"], runs["mujoco"], skip)
    out.update(condition=condition, seed=seed, duration_s=duration,
               mujoco_timestep_s=float(runs["mujoco"].meta.get("timestep_s", math.nan)))
    return _nan_to_none(out)
