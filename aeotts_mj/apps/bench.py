"""``aeotts bench``: where the time goes, measured in one process and one run.

All figures come from the same process, one after the other, so that their ratios are
meaningful on a noisy machine:

* ``kernel``: the force-law implementation that ran (``python`` or ``compiled``,
  ``plant_jit.choice``: ``$AEOTTS_KERNEL``, compiled by default) and ``compile_s``, the
  wall time of its first use in this process (numba's import, the compilation or the
  load of the cached machine code, the self-check; 0 for ``python``), measured before
  and kept out of every loop figure; ``native_callback``: whether MuJoCo called the
  compiled force laws as a C function (``plant.Plant.native``) in the closed loops;
  ``compile_control_s``: the same first use of the estimator's, the controllers' and the
  onboard load and friction estimators' compiled kernels (``compiled_estimator``,
  ``compiled_controller``, ``compiled_onboard_estimators``: whether they run);
* ``bare_step_us``: ``mj_step`` of the compiled model with no Python in the loop
  (``mujoco.mj_step(m, d, nstep=N)``, callbacks removed): the limit.
* per controller, the standard case end to end (the fastest of :data:`LOOP_REPEAT` identical
  runs): wall time per physics step, the real-time factor, and the stage breakdown of the
  run loop (``loop.period.STAGES``), under the paper's ``oracle`` sensing model (the loop
  issue 19 measures); ``closed_loop_onboard``: opt-fuzzy under ``onboard`` sensing, with
  its load, friction and onset estimation;
* components timed on their own on states of a real run: the plant's passive
  callback (tyre and PUHS forces), one estimator step, one fuzzy-surface evaluation,
  one controller step (distribution, inverse tyre model, slip loops), the synthesis of a
  400 m runway (2000 harmonics), and the cost of writing the run's Rerun recording;
* the analytic model's time on the same case (``crosscheck``);
* the wall time of the whole study (``aeotts reproduce``) in a temporary folder.
"""

from __future__ import annotations

import copy
import os
import sys
import tempfile
import time
import timeit
from pathlib import Path

import mujoco

from aeotts_mj.engines import callbacks, plant_jit
from aeotts_mj.control import fuzzy
from aeotts_mj.apps import record
from aeotts_mj.laws import terrain
from aeotts_mj.apps.crosscheck import crosscheck
from aeotts_mj.control.controllers import compiled_targets_available
from aeotts_mj.control.estimator import compiled_filter_available
from aeotts_mj.control.friction import compiled_friction_available
from aeotts_mj.control.loads import compiled_loads_available
from aeotts_mj.core.params import Params, apply_overrides
from aeotts_mj.core.presets import preset
from aeotts_mj.loop.simulation import ControlInput, Simulation
from aeotts_mj.apps.study import reproduce

__all__ = [
    "BARE_STEPS", "REPEAT", "LOOP_REPEAT", "bare_step", "closed_loop", "components",
    "analytic_time", "reproduce_time", "run",
]

BARE_STEPS = 20000
"""Physics steps of the bare-step measurement (20 s of simulated time at 1 ms)."""
REPEAT = 3
"""Repetitions of each component timing; the minimum is reported (the least disturbed run)."""
LOOP_REPEAT = 5
"""Identical closed-loop runs per controller; the fastest is reported. A standard case is
0.15 s of wall time, short enough for one scheduling hiccup of this virtual machine to
cost 10-20 % of it."""


def _min_time(fn, number: int, repeat: int = REPEAT) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def bare_step(params: Params) -> float:
    """Seconds per ``mj_step`` of the model with no callbacks (class A runway).

    Parameters
    ----------
    params : Params
        The parameter set of the model.
    """
    if callbacks.current_owner() is not None:
        raise RuntimeError("callbacks are installed: the bare step would not be bare")
    s = Simulation(params, "standard", "none", seed=1)
    m, d = s.m, s.d
    mujoco.mj_step(m, d, nstep=100)
    return _min_time(lambda: mujoco.mj_step(m, d, nstep=BARE_STEPS), 1) / BARE_STEPS


def closed_loop(params: Params, controller: str, repeat: int = LOOP_REPEAT) -> tuple[dict, object, object]:
    """The standard case end to end, run ``repeat`` times; the fastest run is reported
    (the runs are identical, so they differ only by what else the machine did).

    Parameters
    ----------
    params : Params
        The parameter set.
    controller : str
        The controller of the case (``none``, ``avg-pi``, ``avg-fuzzy``, ``opt-fuzzy``).
    repeat : int
        Number of identical runs.

    Returns
    -------
    tuple of (dict, Simulation, Result)
        The timings (``wall_time_s``, ``sim_time_s``, ``realtime_factor``,
        ``per_physics_step_us``, ``stage_per_physics_step_us``) and the fastest run's
        simulation and result.
    """
    best = None
    for _ in range(repeat):
        s = Simulation(params, "standard", controller, seed=1)
        r = s.run()
        if best is None or r.wall_time_s < best[1].wall_time_s:
            best = (s, r)
    s, r = best
    steps = r.meta["physics_steps"]
    stage = r.meta["stage_wall_time_s"]
    out = {
        "wall_time_s": r.wall_time_s,
        "sim_time_s": float(r.columns["time_s"][-1]),
        "realtime_factor": float(r.columns["time_s"][-1] / r.wall_time_s),
        "per_physics_step_us": 1e6 * r.wall_time_s / steps,
        "stage_per_physics_step_us": {k: 1e6 * v / steps for k, v in stage.items()},
    }
    return out, s, r


def components(sim, result) -> dict[str, float]:
    """Per-call costs [µs] of the pieces, on the final state of a real run.

    Parameters
    ----------
    sim : Simulation
        A simulation that has run (its final state is the one timed).
    result : Result
        Its result (for the recording's cost).
    """
    m, d, pl = sim.m, sim.d, sim.plant
    out = {}
    with callbacks.installed("bench", pl.passive, pl.control):
        mujoco.mj_forward(m, d)
        out["plant_passive_us"] = 1e6 * _min_time(lambda: pl.passive(m, d), 2000)
    surf = fuzzy.get_surface()
    out["fuzzy_surface_call_us"] = 1e6 * _min_time(lambda: surf(0.7, -1.3), 20000)
    est = sim.estimator
    loads = tuple(w.F_n for w in pl.wheels)
    args = (float(d.time), (0.1, 0.1), pl.wheels_omega(), loads, (0.0, 0.0), (1.0, 1.0, 1.0), True)
    e2 = copy.deepcopy(est)
    out["estimator_step_us"] = 1e6 * _min_time(lambda: e2.step(*args), 200)
    estimate = e2.step(*args)
    ci = ControlInput(t=float(d.time), t_onset=sim.params.sim.brake_onset, estimate=estimate,
                      omega_meas=pl.wheels_omega(), normal_loads=loads, scale=(1.0, 1.0, 1.0),
                      speed_meas=estimate.v1)
    ctl = copy.deepcopy(sim.controller)
    out["controller_step_us"] = 1e6 * _min_time(lambda: ctl.step(ci), 2000)
    terrain.synthesize("A", 2, sim.params.runway)             # warm-up (imports, BLAS threads)
    out["terrain_synthesis_s"] = _min_time(lambda: terrain.synthesize("A", 2, sim.params.runway), 1)
    cost = record.recording_cost(result, sim.am)
    out["recording_write_s"] = cost["write_s"]
    out["recording_size_MB"] = cost["file_bytes"] / 1e6
    out["recording_us_per_sample"] = cost["us_per_sample"]
    out["recording_vs_run_pct"] = 100.0 * cost["ratio"]
    return out


def analytic_time(params: Params) -> dict:
    """The analytic model's wall times [s] on the standard case (``crosscheck``'s ``*time*`` keys).

    Parameters
    ----------
    params : Params
        The parameter set.
    """
    rep = crosscheck("standard", "none", 1, params)
    return {k: v for k, v in rep.items() if "time" in k}


def reproduce_time(params: Params) -> float:
    """Wall time [s] of the whole study (``aeotts reproduce``) in a temporary folder.

    Parameters
    ----------
    params : Params
        The parameter set of the study.
    """
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        reproduce(params, Path(tmp) / "study", progress=False)
        return time.perf_counter() - t0


def run(params: Params | None = None, include_reproduce: bool = True, log=None) -> dict:
    """Every figure of ``aeotts bench`` as one dict.

    Parameters
    ----------
    params : Params, optional
        The parameter set (default: the ``paper`` preset).
    include_reproduce : bool
        Also time the whole study (minutes).
    log : callable, optional
        ``log(message)`` for progress; default a line on standard error.
    """
    params = params or preset()
    # the closed loop of issue 19 is the paper's (oracle) loop; the onboard one is measured beside it
    onboard = apply_overrides(params, {"sensing": {"model": "onboard"}}, origin="bench")
    params = apply_overrides(params, {"sensing": {"model": "oracle"}}, origin="bench")
    log = log or (lambda msg: print(msg, file=sys.stderr))
    out: dict = {"cpu_count": os.cpu_count(), "timestep_s": params.sim.timestep,
                 "control_substeps": params.sim.control_substeps, "sensing_model": "oracle"}
    log("bench: force-law kernel")
    out["kernel"] = plant_jit.choice()
    out["compile_s"] = plant_jit.compile_seconds() if out["kernel"] == "compiled" else 0.0
    # the estimator's and the controllers' compiled kernels: their first use in this process
    t0 = time.perf_counter()
    compiled_ukf, compiled_ctl = compiled_filter_available(), compiled_targets_available(params)
    compiled_onb = compiled_loads_available() and compiled_friction_available(params)
    out["compile_control_s"] = time.perf_counter() - t0
    out["compiled_estimator"], out["compiled_controller"] = bool(compiled_ukf), bool(compiled_ctl)
    out["compiled_onboard_estimators"] = bool(compiled_onb)
    log("bench: bare mj_step")
    out["bare_step_us"] = 1e6 * bare_step(params)
    out["closed_loop"] = {}
    keep = None
    for k in ("none", "avg-pi", "avg-fuzzy", "opt-fuzzy"):
        log(f"bench: closed loop, standard / {k}")
        res, s, r = closed_loop(params, k)
        res["ratio_to_bare_step"] = res["per_physics_step_us"] / out["bare_step_us"]
        out["closed_loop"][k] = res
        if k == "opt-fuzzy":
            keep = (s, r)
    log("bench: closed loop, standard / opt-fuzzy, onboard sensing")
    res, _, _ = closed_loop(onboard, "opt-fuzzy")
    res["ratio_to_bare_step"] = res["per_physics_step_us"] / out["bare_step_us"]
    out["closed_loop_onboard"] = {"opt-fuzzy": res}
    out["native_callback"] = bool(keep[0].plant.native)
    log("bench: components")
    out["components"] = components(*keep)
    log("bench: analytic model")
    out["analytic"] = analytic_time(params)
    if include_reproduce:
        log("bench: aeotts reproduce")
        out["reproduce_wall_time_s"] = reproduce_time(params)
    of = out["closed_loop"]["opt-fuzzy"]
    out["targets"] = {"opt_fuzzy_realtime_factor_at_least_20": of["realtime_factor"] >= 20.0,
                      "opt_fuzzy_ratio_to_bare_step_at_most_5": of["ratio_to_bare_step"] <= 5.0}
    return out
