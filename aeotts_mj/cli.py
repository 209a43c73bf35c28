"""The ``aeotts`` console script: argument parsing and error reporting only, no physics.

Exit codes (docs/cli.md): 0 success; 2 bad input (unknown name, invalid parameter, missing
or corrupt file), one line on standard error; 3 the simulation failed (divergence,
NaN), with the simulated time, any partial output marked as partial.
With ``--json`` a command prints one JSON object on standard output and nothing
else there; progress goes to standard error.

``aeotts run`` exits 0 whenever the simulation completes, also when it reached
``--duration`` before the aircraft stopped: then ``stopped`` is false, ``braking_distance_m``
and ``stop_time_s`` are null and ``incomplete_reason`` says why. It never replaces an output
without ``--force`` (exit 2, checked before simulating); an output that cannot be written
after the simulation (a full disk) is exit 3. ``aeotts view`` exits 1 when the viewer cannot
open (no display, no X server behind ``DISPLAY``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shlex
import sys
import textwrap
from pathlib import Path
from typing import Callable

from aeotts_mj import __version__
from aeotts_mj.core.errors import SimulationFailed, UserError
from aeotts_mj.core.params import (CONDITIONS, CONTROLLERS, DRY_TO_WET_X, PATCH_WET_END_X, PATCH_WET_FILM,
                                   PATCH_WET_START_X, PRESETS, ParamError, SimParams)
from aeotts_mj.core.result import jsonable

__all__ = ["main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_SIM_FAILED = 0, 2, 3
STUDY_STOP_HELP = ("Each case stops when the aircraft's speed, after brake onset, falls below sim.stop_speed "
                   "(0.05 m/s), or at sim.max_duration.")
JOBS_HELP = ("worker processes (default: one per usable CPU; capped at min(cases, usable CPUs) with a note on "
             "standard error; at most 1024)")
SWEEP_SPEC_HELP = """\
spec format (TOML; parameter names are group.field, e.g. tug.mass, aircraft.mass):
  [study]
  name = "mc-wet"                   # label, default the file's stem
  mode = "monte-carlo"              # optional check: "grid" or "monte-carlo"
  seed = 2026                       # study seed (derives every case's run seed)
  preset = "paper"                  # or "b737-800"
  params = "overrides.toml"         # optional parameter file, relative to the spec
  conditions = ["standard", "wet"]  # standard, wet, class-c
  controllers = ["none", "opt-fuzzy"]  # or a user's "file.py:Class" (relative to the spec)
  samples = 100                     # draws of [random] per grid point
  operator_limit_N = 60000.0        # optional limit on |Ft| [N]
  [fixed]                           # applied to every case
  "sim.max_duration" = 8.0
  [grid]                            # full factorial
  "aircraft.mass" = [55000.0, 60000.0]
  "runway.class" = ["A", "C"]
  [random]                          # one draw per sample
  "wet.film_thickness" = { dist = "normal", mean = 1.0e-3, std = 3.0e-4, low = 0.0 }
  "initial_speed" = { dist = "uniform", low = 8.33, high = 13.89 }
  "runway.seed" = { dist = "integers", low = 1, high = 100000 }
distributions: uniform (low, high), normal (mean, std; low/high truncate), lognormal
(median, sigma), integers (low, high inclusive), choice (values = [...]).
extra names: seed, runway.seed, runway.class, initial_speed.
cases: grid point x sample x condition x controller. outputs in --out: results.parquet,
results.csv, summary.json, hist_peak_nlg_force.png, sensitivity_<param>.png, parts/.
the full description: `pydoc aeotts_mj.apps.sweep`; worked specs: --list-examples."""
STOP_HELP = ("A run stops when the aircraft's speed, after brake onset, falls below sim.stop_speed "
             f"({SimParams().stop_speed:g} m/s), or at --duration.")
RUN_EXIT_HELP = ("Exit codes: 0 the run completed (also when --duration was reached before the aircraft "
                 "stopped: then stopped is false, braking_distance_m and stop_time_s are null and "
                 "incomplete_reason says why); 2 bad input, or an output that exists (pass --force), checked "
                 "before simulating; 3 the simulation failed (partial CSV *.partial.csv) or an output could not "
                 "be written.")
RUNWAY_HELP = ("roughness class A..H synthesised with --seed, or a FILE.bin made by `aeotts terrain generate` "
               "(its sidecar FILE.json is checked); default: the condition's class (standard, wet: A; class-c: C). "
               "A params file cannot set the class ([runway] class is refused): use this option")
SET_HELP = ("override one parameter, GROUP.FIELD=VALUE (a TOML value, e.g. tug.mass=1.4e4, "
            "control.ft_correction=false); repeatable; applied after --params and validated like it (default: none)")


# ------------------------------------------------------------------ helpers
def _emit(obj: dict, as_json: bool, text: Callable[[dict], str]) -> None:
    if as_json:
        sys.stdout.write(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
    else:
        sys.stdout.write(text(obj) + "\n")


def _kv_text(obj: dict, indent: int = 0) -> str:
    lines = []
    for k, v in obj.items():
        if isinstance(v, dict):
            lines.append(" " * indent + f"{k}:")
            lines.append(_kv_text(v, indent + 2))
        elif isinstance(v, float):
            lines.append(" " * indent + f"{k}: {v:.6g}")
        elif isinstance(v, list) and v and isinstance(v[0], float):
            lines.append(" " * indent + f"{k}: " + ", ".join(f"{x:.4g}" for x in v))
        else:
            lines.append(" " * indent + f"{k}: {v}")
    return "\n".join(lines)


def _load_params(args):
    from aeotts_mj.core.presets import load_params
    sets = list(getattr(args, "set", None) or [])
    speed = getattr(args, "speed_kmh", None)
    if speed is not None:
        sets.append(f"sim.initial_speed={speed / KMH_PER_MPS!r}")
    sensing = getattr(args, "sensing", None)
    if sensing is not None:
        sets.append(f'sensing.model="{sensing}"')
    return load_params(getattr(args, "params", None), getattr(args, "preset", "paper"), sets=sets)


KMH_PER_MPS = 3.6
"""km/h in one m/s (--speed-kmh is given in km/h, sim.initial_speed is in m/s)."""


def _sha256_file(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _runway(args, params):
    """(profile or None, provenance fields) of --runway CLASS|FILE.bin (None: the condition's)."""
    from aeotts_mj.core.params import get_condition
    value = getattr(args, "runway", None)
    if value is None:
        return None, {"runway_source": "condition", "runway_class": get_condition(args.condition).runway_class,
                      "runway_seed": args.seed, "runway_file": None, "runway_file_sha256": None}
    from aeotts_mj.laws import terrain
    if value.upper() in terrain.GQ_N0_CLASSES and len(value) == 1:
        cls = value.upper()
        return (terrain.load_runway(cls, args.seed, params.runway),
                {"runway_source": "class", "runway_class": cls, "runway_seed": args.seed, "runway_file": None,
                 "runway_file_sha256": None})
    if not value.endswith(".bin"):
        raise UserError(f"--runway {value!r}: expected a roughness class A..H or a FILE.bin made by "
                        f"`aeotts terrain generate`")
    profile = terrain.read_hfield(value)   # checks the sidecar: missing, corrupt, size, sha256
    return profile, {"runway_source": "file", "runway_class": profile.meta.get("class"),
                     "runway_seed": profile.meta.get("seed"), "runway_file": str(Path(value).resolve()),
                     "runway_file_sha256": _sha256_file(value)}


def _provenance(args, params, runway: dict) -> dict:
    """What produced a run (every output of ``aeotts run`` carries it)."""
    from aeotts_mj.core.params import digest
    pfile = getattr(args, "params", None)
    return {"aeotts_version": __version__, "preset": args.preset,
            "params_file": str(Path(pfile).resolve()) if pfile else None,
            "params_file_sha256": _sha256_file(pfile) if pfile else None,
            "params_set": list(getattr(args, "set", None) or []),
            "params_digest": digest(params), **runway,
            "initial_speed_mps": params.sim.initial_speed,
            "command_line": shlex.join(["aeotts", *getattr(args, "argv", [])]),
            "sensing_model": params.sensing.model,
            "estimator": getattr(args, "estimator", None) or "ukf"}


def _run_stem(args, params, runway: dict) -> str:
    """``{preset}_{condition}_{controller}_seed{seed}``, then ``_runway{CLASS}`` or
    ``_runway-{file}`` for --runway, ``_est-{class}`` for --estimator, and ``_p{digest}`` (8 hex digits of the resolved
    parameters) when --params, --set or --speed-kmh changed the preset."""
    from aeotts_mj.core.params import digest
    from aeotts_mj.core.presets import preset
    stem = f"{args.preset}_{args.condition}_{getattr(args, 'controller_label', args.controller)}_seed{args.seed}"
    if getattr(args, "estimator_label", None):
        stem += f"_est-{args.estimator_label}"
    if runway["runway_source"] == "class":
        stem += f"_runway{runway['runway_class']}"
    elif runway["runway_source"] == "file":
        stem += f"_runway-{Path(runway['runway_file']).stem}-{runway['runway_file_sha256'][:8]}"
    d = digest(params)
    if d != digest(preset(args.preset)):
        stem += f"_p{d[:8]}"
    return stem


def _refuse_existing(paths, force: bool) -> None:
    """UserError naming the first of ``paths`` that exists, unless ``force``."""
    if force:
        return
    for p in paths:
        if p is not None and Path(p).exists():
            raise UserError(f"{p} exists; pass --force to replace it")


def _check_memory(duration: float, params) -> None:
    from aeotts_mj.core.result import MEMORY_BUDGET_BYTES, preallocation_bytes
    period = params.sim.timestep * params.sim.control_substeps
    need = preallocation_bytes(duration, period)
    if need > MEMORY_BUDGET_BYTES:
        raise UserError(f"a run of {duration:g} s at a control period of {period:g} s needs {need / 2 ** 30:.1f} GiB "
                        f"of result arrays, above the budget of {MEMORY_BUDGET_BYTES / 2 ** 30:g} GiB "
                        f"(result.MEMORY_BUDGET_BYTES): shorten --duration or lengthen sim.timestep")


def _rrd_target(value: str | None) -> Path | None:
    """The --rerun path, checked before simulating: named *.rrd, its folder writable."""
    if value is None:
        return None
    p = Path(value)
    if p.suffix != ".rrd" or not p.stem:
        raise UserError(f"--rerun {value}: a Rerun recording must be named FILE.rrd")
    if p.is_dir():
        raise UserError(f"--rerun {value} is a folder; name a FILE.rrd")
    _check_out_dir(p.parent, label=f"{p.parent} (of --rerun)")
    return p


def _check_out_dir(path: str | Path, label: str | None = None) -> Path:
    """Check, without creating anything, that the folder ``path`` can be created (or
    exists) and written, and has free space: a UserError naming it otherwise."""
    import os
    p = Path(path)
    name = label if label is not None else str(p)
    probe = p
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise UserError(f"cannot create output folder {name}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UserError(f"output folder {name} is not writable" if probe == p
                        else f"cannot create output folder {name}: {probe} is not writable")
    _check_free(probe)
    return p


MIN_FREE_BYTES = 1 << 20
"""Free space an output folder must have before a run starts [bytes] (1 MiB, more than the
CSVs of a 15 s run): a full file system is refused up front instead of after simulating."""


def _check_free(folder: Path) -> Path:
    import shutil
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return folder
    if free < MIN_FREE_BYTES:
        raise UserError(f"output folder {folder} has only {free} bytes free (no space left on the device)")
    return folder


def _out_dir(path: str) -> Path:
    from aeotts_mj.core.result import make_output_dir
    return make_output_dir(path, UserError)


# ----------------------------------------------------------------- commands
def cmd_info(args) -> int:
    from aeotts_mj.apps.info import summary
    params = _load_params(args)
    obj = summary(params, preset=args.preset)
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


def cmd_terrain_generate(args) -> int:
    from aeotts_mj.laws.terrain import cli_generate
    obj = cli_generate(args.runway_class, args.seed, args.length, args.resolution, args.out, force=args.force)
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


def cmd_terrain_check(args) -> int:
    from aeotts_mj.laws.terrain import cli_check
    obj = cli_check(args.path)
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


def _user_class(args, spec: str, loader):
    """The class of a user's ``spec`` (``path/to/file.py:ClassName`` or
    ``package.module:ClassName``) loaded now by ``loader`` (``interface.load_controller`` or
    ``load_estimator``): a missing file, module, class or ``step`` is a ParamError, exit 2,
    with the user's traceback under ``--debug``."""
    try:
        return loader(spec)
    except ParamError as exc:
        _debug_traceback(args, exc.__cause__)
        raise


def _user_controller(args):
    """``args.controller`` as ``Simulation`` takes it: a built-in name, or the class of a
    user's controller (:func:`_user_class`). Sets ``args.controller_label``, the name in
    the output file names."""
    from aeotts_mj.control.interface import controller_file_label, load_controller
    if ":" not in args.controller:
        args.controller_label = args.controller
        return args.controller
    cls = _user_class(args, args.controller, load_controller)
    args.controller_label = controller_file_label(cls)
    return cls


def _user_estimator(args):
    """The class of ``args.estimator`` (:func:`_user_class`), or None for the UKF. Sets
    ``args.estimator_label``, its part of the output file names."""
    from aeotts_mj.control.interface import controller_file_label, load_estimator
    args.estimator_label = None
    if not getattr(args, "estimator", None):
        return None
    cls = _user_class(args, args.estimator, load_estimator)
    args.estimator_label = controller_file_label(cls)
    return cls


def _debug_traceback(args, exc: BaseException | None) -> None:
    """With ``--debug``, the traceback of ``exc`` (a user's code that raised) on standard error."""
    if exc is not None and getattr(args, "debug", False):
        import traceback
        traceback.print_exception(exc, file=sys.stderr)


def cmd_run(args) -> int:
    from aeotts_mj.loop.period import run_keeping_partial
    from aeotts_mj.loop.simulation import Simulation
    params = _load_params(args)
    controller = _user_controller(args)
    estimator = _user_estimator(args)
    profile, runway = _runway(args, params)
    duration = args.duration or params.sim.max_duration
    _check_memory(duration, params)
    # every output name is checked before anything is simulated
    out = _check_out_dir(args.out)   # created only when there is something to write
    stem = _run_stem(args, params, runway)
    csv_path, spectrum_path = out / f"{stem}.csv", out / f"{stem}.spectrum.csv"
    rrd = _rrd_target(args.rerun)
    _refuse_existing((csv_path, spectrum_path, rrd), args.force)
    provenance = _provenance(args, params, runway)
    try:
        sim = Simulation(params, args.condition, controller, args.seed, profile=profile, estimator=estimator)
    except ParamError as exc:      # a user's controller or estimator whose constructor raised
        _debug_traceback(args, exc.__cause__)
        raise
    progress = _progress(sim, f"{args.condition}/{args.controller_label}", enabled=not args.quiet)
    outputs: list[str] = []
    result, exc = run_keeping_partial(lambda: sim.run(args.duration, progress=progress.update))
    if exc is not None:
        progress.close()
        _debug_traceback(args, exc.__cause__)
        obj = exc.result.metrics() if exc.result is not None else {}
        try:
            if exc.result is not None:
                _out_dir(args.out)
                exc.result.provenance = provenance
                outputs.append(str(exc.result.write_csv(csv_path)))
        except OSError as wexc:
            print(f"aeotts: error: {exc}; the partial result could not be written either: "
                  f"{wexc.strerror or wexc}", file=sys.stderr)
            return EXIT_SIM_FAILED
        # the simulated time reached (the last complete row may be earlier)
        obj.update(error=str(exc), failed_at_s=exc.time_s, sim_time_s=exc.time_s, outputs=outputs,
                   provenance=provenance)
        if args.json:
            _emit(obj, True, _kv_text)
        print(f"aeotts: error: {exc} (partial result: {', '.join(outputs) or 'none'})", file=sys.stderr)
        return EXIT_SIM_FAILED
    progress.close(done=result.stopped)
    result.provenance = provenance
    target = csv_path
    try:
        _out_dir(args.out)
        outputs.append(str(result.write_csv(csv_path)))
        target = spectrum_path
        outputs.append(str(result.write_spectrum_csv(spectrum_path)))
        if rrd is not None:
            from aeotts_mj.apps.record import write_recording
            target = rrd
            outputs.append(str(write_recording(result, sim.am, rrd, provenance=provenance)))
    except OSError as exc:
        print(f"aeotts: error: cannot write {target}: {exc.strerror or exc} (written: {', '.join(outputs) or 'none'})",
              file=sys.stderr)
        return EXIT_SIM_FAILED
    obj = result.metrics()
    obj["outputs"] = outputs
    gains = getattr(sim.controller, "gains", None) if isinstance(controller, str) else None   # built-ins only
    if gains is not None:
        from aeotts_mj.control.tune import gains_provenance
        obj["pi_gains"] = gains_provenance(gains)
    obj["provenance"] = provenance
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


class _progress:
    """A tqdm bar on standard error of the speed lost since brake onset, in % of the speed
    at onset down to sim.stop_speed: it reaches 100 % when the aircraft stops (silent when
    disabled). Before onset it stays at 0 %."""

    STEP_PCT = 0.5
    """Smallest change of the bar drawn [%]."""

    def __init__(self, sim, desc: str, enabled: bool = True):
        self.bar = None
        self.last = 0.0
        self.sim = sim
        sp = sim.params.sim
        self.onset, self.stop_v = sp.brake_onset, sp.stop_speed
        self.v_onset = None
        self._dof = sim.am.handles.dof["aircraft_x"]
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=100.0, desc=desc, file=sys.stderr, leave=False,
                            bar_format="{l_bar}{bar}| {n:.0f}% of the speed lost [{elapsed}]")

    def fraction(self, t: float, v: float) -> float:
        """Progress [0, 1] at time ``t`` [s] and aircraft speed ``v`` [m/s]."""
        if t < self.onset:
            return 0.0
        if self.v_onset is None:
            self.v_onset = max(v, self.stop_v + 1e-9)
        return min(max((self.v_onset - v) / (self.v_onset - self.stop_v), 0.0), 1.0)

    def update(self, t: float) -> None:
        if self.bar is None:
            return
        pct = 100.0 * self.fraction(t, float(self.sim.d.qvel[self._dof]))
        if pct - self.last >= self.STEP_PCT:
            self.bar.update(pct - self.last)
            self.last = pct

    def close(self, done: bool = False) -> None:
        if self.bar is not None:
            if done and self.last < 100.0:
                self.bar.update(100.0 - self.last)
                self.last = 100.0
            self.bar.close()


def cmd_reproduce(args) -> int:
    from aeotts_mj.apps.batch import EXIT_SIGINT, EXIT_SIGTERM, Terminated, terminate_raises
    from aeotts_mj.apps.study import DEFAULT_OUT, free_folder, reproduce, user_controllers
    params = _load_params(args)
    try:   # a bad --controller: one line, exit 2, before any case runs or any folder is made
        users = user_controllers(args.controller, params)
    except ParamError as exc:
        _debug_traceback(args, exc.__cause__)
        raise
    if args.out is None:
        out = free_folder(DEFAULT_OUT)
    else:
        out = Path(args.out)
        if out.exists():
            raise UserError(f"output folder {out} exists; results are never overwritten: choose another --out")
    try:
        with terminate_raises():
            summary = reproduce(params, out, jobs=args.jobs or 0, seed=args.seed, record=not args.no_recordings,
                                progress=not args.quiet, controllers=[u.spec for u in users])
    except Terminated:
        print(f"aeotts: terminated (SIGTERM); the unfinished study was removed, {out} not written", file=sys.stderr)
        return EXIT_SIGTERM
    except KeyboardInterrupt:
        print(f"aeotts: interrupted; the unfinished study was removed, {out} not written", file=sys.stderr)
        return EXIT_SIGINT
    obj = {"out": summary["out"], "wall_time_s": summary["wall_time_s"], "jobs": summary["jobs"],
           "claims": summary["claims"], "tables": summary["tables"], "seed_spread": summary["seed_spread"],
           "estimator_requirement": summary["estimator_requirement"],
           "class_c_attribution": summary["class_c_attribution"],
           "brake_lag_requirement": summary["brake_lag_requirement"],
           "oracle_dependence": summary["oracle_dependence"]}
    if users:
        obj["user_controllers"] = summary["user_controllers"]
        obj["ranking"] = summary["ranking"]
    obj["failed_cases"] = summary["failed_cases"]
    if args.json:
        _emit(obj, True, _kv_text)
    else:
        print((Path(summary["out"]) / "report.md").read_text())
    failed = summary["failed_cases"]
    if failed:
        f = failed[0]
        print(f"aeotts: error: {len(failed)} case(s) failed, e.g. {f['variant']}/{f['condition']}/{f['controller']} "
              f"seed {f['seed']}: {_one_line(Exception(f['failure']))}; the study is complete in {summary['out']} "
              f"(failed cases listed in report.md, their CSVs *.partial.csv)", file=sys.stderr)
        return EXIT_SIM_FAILED
    return EXIT_OK


def cmd_tune(args) -> int:
    from aeotts_mj.apps.study import tuning_sets
    from aeotts_mj.control.tune import GAINS_FILE, run_ziegler_nichols, write_gains_file
    params = _load_params(args)
    if args.write:
        entries = write_gains_file(tuning_sets(params))
        obj = dict(entries[0][1])
        obj["written"] = str(GAINS_FILE)
        obj["entries"] = [{"label": label, "inputs_digest": r["experiment"]["inputs_digest"],
                           "ultimate_gain_Pa": r["ultimate_gain"], "ultimate_period_s": r["ultimate_period_s"]}
                          for label, r in entries]
    else:
        obj = run_ziegler_nichols(params)
    _emit(_tune_json(obj), args.json, _kv_text)
    return EXIT_OK


TUNE_KEYS = {"ultimate_gain": "ultimate_gain_Pa", "kp": "kp_Pa", "ki": "ki_Pa_per_s", "kp_pid": "kp_pid_Pa",
             "ki_pid": "ki_pid_Pa_per_s", "kd_pid": "kd_pid_Pa_s"}
"""``aeotts tune``'s output names of the gains (unit-suffixed, as ``run``'s ``pi_gains``); the
gains file keeps the experiment's own names."""


def _tune_json(obj: dict) -> dict:
    return {TUNE_KEYS.get(k, k): v for k, v in obj.items()}


def cmd_crosscheck(args) -> int:
    from aeotts_mj.apps.crosscheck import crosscheck
    if ":" in args.controller:
        raise ParamError(f"crosscheck runs the built-in controllers ({', '.join(CONTROLLERS)}); "
                         f"run a user's controller {args.controller} with 'aeotts run --controller'")
    params = _load_params(args)
    profile, runway = _runway(args, params)
    obj = crosscheck(args.condition, args.controller, args.seed, params, profile=profile)
    obj["provenance"] = _provenance(args, params, runway)
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


def cmd_bench(args) -> int:
    from aeotts_mj.apps.bench import run as run_bench
    params = _load_params(args)
    obj = run_bench(params, include_reproduce=not args.no_reproduce,
                    log=(lambda msg: None) if args.quiet else None)
    _emit(obj, args.json, _kv_text)
    return EXIT_OK


def cmd_sweep(args) -> int:
    from aeotts_mj.apps.batch import EXIT_SIGINT, EXIT_SIGTERM, Terminated, terminate_raises
    from aeotts_mj.apps.sweep import example_lines, example_path, run_sweep, summary_text
    if args.list_examples:
        print("\n".join(example_lines()))
        return EXIT_OK
    if (args.spec is None) == (args.example is None):
        raise UserError("give a SPEC.toml or --example NAME (one of them; --list-examples lists the names)")
    spec = example_path(args.example) if args.example else args.spec
    try:
        with terminate_raises():
            obj = run_sweep(spec, args.out, scheduler=args.scheduler, jobs=args.jobs, progress=not args.quiet,
                            retry_failed=args.retry_failed)
    except Terminated:
        print("aeotts: terminated (SIGTERM); finished cases are stored: run the same command again to resume",
              file=sys.stderr)
        return EXIT_SIGTERM
    except KeyboardInterrupt:
        print("aeotts: interrupted; finished cases are stored: run the same command again to resume",
              file=sys.stderr)
        return EXIT_SIGINT
    _emit(obj, args.json, summary_text)
    return EXIT_OK


def cmd_view(args) -> int:
    from aeotts_mj.apps.record import view
    return view(args.path, bind=args.bind)


# ------------------------------------------------------------------- parser
def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be an integer, got {text!r}") from None
    if not 0 <= v < 2 ** 32:
        raise argparse.ArgumentTypeError(f"seed must lie in [0, 2**32), got {v}")
    return v


def _positive_float(name: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be a positive finite number, got {text!r}")
        return v
    return parse


def _jobs(text: str) -> int:
    from aeotts_mj.apps.batch import check_jobs
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    try:
        return check_jobs(v)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--jobs ")) from None


def _speed_kmh(text: str) -> float:
    """--speed-kmh: positive, at most the bound of sim.initial_speed (params metadata)."""
    import dataclasses
    hi = next(f for f in dataclasses.fields(SimParams) if f.name == "initial_speed").metadata["bounds"][1]
    v = _positive_float("speed-kmh")(text)
    if v > hi * KMH_PER_MPS:
        raise argparse.ArgumentTypeError(f"speed-kmh must be at most {hi * KMH_PER_MPS:g} km/h "
                                         f"(a towing speed), got {text}")
    return v


def _controller_arg(text: str) -> str:
    """A built-in controller name, or a ``FILE.py:CLASS`` / ``module:CLASS`` spec (checked when loaded)."""
    if text in CONTROLLERS or ":" in text:
        return text
    raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from {', '.join(CONTROLLERS)}, "
                                     f"or give path/to/file.py:ClassName)")


def _case_args(sp) -> None:
    """--condition, --controller, --seed, --runway, --speed-kmh, --set: one braking case
    (run, crosscheck)."""
    sp.add_argument("--condition", default="standard", choices=list(CONDITIONS),
                    help=f"standard (dry, class A), wet (wet, class A), class-c (dry, class C): the paper's three; "
                    f"patch-wet (dry class A with a {PATCH_WET_FILM * 1e3:g} mm wet patch at x = "
                    f"{PATCH_WET_START_X:g}..{PATCH_WET_END_X:g} m, met by the tug first and by the main wheel as "
                    f"the stop decelerates hardest), dry-to-wet (dry class A, wet from x = {DRY_TO_WET_X:g} m on); "
                    f"runway.friction_patches adds patches to any (default: standard)")
    sp.add_argument("--controller", default="opt-fuzzy", type=_controller_arg, metavar="NAME|FILE.py:CLASS",
                    help="none (tug does not brake), avg-pi, avg-fuzzy, opt-fuzzy, or a user's controller "
                    "path/to/file.py:ClassName or package.module:ClassName written against aeotts_mj.control.interface "
                    "(run only; default: opt-fuzzy)")
    sp.add_argument("--seed", type=_seed, default=1, help="runway and sensor-noise seed (default: 1)")
    sp.add_argument("--runway", metavar="CLASS|FILE.bin", help=RUNWAY_HELP)
    sp.add_argument("--speed-kmh", type=_speed_kmh, metavar="V",
                    help="initial (towing) speed [km/h], sets sim.initial_speed (default: the preset's, 40 km/h)")
    sp.add_argument("--set", action="append", metavar="GROUP.FIELD=VALUE", default=[], help=SET_HELP)
    sp.add_argument("--sensing", choices=SENSING_CHOICES, help=SENSING_HELP + " (default: the preset's, "
                    "sensing.model)")


SENSING_CHOICES = ("oracle", "onboard")
"""The sensing models of --sensing (``interface.SENSING_MODELS``)."""

SENSING_HELP = ("what the tug's computer receives: oracle (the paper's: the true tyre loads, surface friction "
                "and brake onset) or onboard (only what the tug measures; loads, friction and onset estimated; "
                "docs/sensing.md); sets sensing.model")


def _duration(text: str) -> float:
    v = _positive_float("duration")(text)
    if v > 3600:
        raise argparse.ArgumentTypeError(f"duration must be at most 3600 s, got {text}")
    return v


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"aeotts: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="aeotts", description="MuJoCo simulator of an aircraft engine-off taxi towing system "
                "(tug + Boeing 737-800) and its follow-up braking control.")
    p.add_argument("--version", action="version", version=f"aeotts-mj {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp, params=True, json_=True):
        if params:
            sp.add_argument("--params", metavar="FILE",
                            help="TOML file of parameter overrides ([group] field = value; default: none)")
            sp.add_argument("--preset", default="paper", choices=PRESETS, help="parameter preset (default: paper)")
        if json_:
            sp.add_argument("--json", action="store_true", help="print one JSON object on standard output")

    sp = sub.add_parser("info", help="the compiled model: DOF, masses, static loads, vertical frequencies")
    common(sp)
    sp.set_defaults(func=cmd_info)

    sp = sub.add_parser("terrain", help="runway heightfields (ISO 8608 / GB/T 7031)")
    tsub = sp.add_subparsers(dest="terrain_command", required=True, parser_class=_Parser)
    g = tsub.add_parser("generate", help="synthesise a runway profile as a MuJoCo heightfield plus sidecar")
    g.add_argument("--class", dest="runway_class", required=True, choices=list("ABCDEFGH"),
                   help="roughness class A..H")
    g.add_argument("--seed", type=_seed, required=True)
    g.add_argument("--length", type=_positive_float("length"), help="runway length [m] (default: params)")
    g.add_argument("--resolution", type=_positive_float("resolution"), help="grid spacing [m] (default: params)")
    g.add_argument("--out", help="output path of the .bin (sidecar .json beside it; default: "
                   "runway_{class}_seed{seed}.bin here)")
    g.add_argument("--force", action="store_true", help="replace an existing .bin/.json (default: refuse, exit 2)")
    g.add_argument("--json", action="store_true", help="print one JSON object on standard output")
    g.set_defaults(func=cmd_terrain_generate)
    c = tsub.add_parser("check", help="PSD fit of a heightfield: Gq(n0), w, class, RMS")
    c.add_argument("path")
    c.add_argument("--json", action="store_true", help="print one JSON object on standard output")
    c.set_defaults(func=cmd_terrain_check)

    sp = sub.add_parser("run", help="one braking case, headless",
                        description="One braking case, headless. " + STOP_HELP + " Writes "
                        "{preset}_{condition}_{controller}_seed{seed}[_runway...][_p{params digest}].csv and "
                        ".spectrum.csv in --out, each headed by '# key: value' provenance lines (read with "
                        "comment='#'). " + RUN_EXIT_HELP)
    _case_args(sp)
    sp.add_argument("--duration", type=_duration, help="simulated time cap [s] (default: sim.max_duration, 15 s)")
    sp.add_argument("--rerun", metavar="FILE.rrd", help="also write a Rerun recording (default: none)")
    sp.add_argument("--out", default="aeotts-out/runs", help="folder of the CSVs (default: aeotts-out/runs)")
    sp.add_argument("--force", action="store_true",
                    help="replace existing outputs (default: refuse before simulating, exit 2)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar (default: a bar on standard error)")
    sp.add_argument("--estimator", metavar="FILE.py:CLASS",
                    help="a user's estimator instead of the UKF: path/to/file.py:ClassName or "
                    "package.module:ClassName, an aeotts_mj.control.interface.Estimator (default: the UKF)")
    sp.add_argument("--debug", action="store_true",
                    help="print the traceback of a user's controller or estimator that fails to load or raises "
                    "(default: one line)")
    common(sp)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("reproduce", help="the paper's 3 x 3 study: tables, figures, recordings, report",
                        description="Runs avg-pi, avg-fuzzy and opt-fuzzy (and none) in the standard, wet and class-c "
                        "conditions in parallel, and writes results.json, results.csv, report.md, the figures, "
                        "one CSV per case of the tables and a Rerun recording per case of the headline variant. "
                        "Default folder: aeotts-out/reproduce "
                        "(or -2, -3, ... if it exists: results are never overwritten). The study is written "
                        "into OUT.partial (the run's claim on OUT: a second run on the same OUT stops at once) "
                        "and renamed to OUT when complete; Ctrl-C or SIGTERM stops the workers, removes "
                        "OUT.partial and exits 130 or 143. " + STUDY_STOP_HELP)
    sp.add_argument("--out", help="output folder (must not exist)")
    sp.add_argument("--jobs", type=_jobs, help=JOBS_HELP)
    sp.add_argument("--seed", type=_seed, default=1, help="runway and sensor-noise seed (default 1)")
    sp.add_argument("--no-recordings", action="store_true", help="skip the Rerun recordings")
    sp.add_argument("--sensing", choices=SENSING_CHOICES, default="oracle",
                    help=SENSING_HELP + " for every case of the paper's tables and variants (default: oracle, the "
                    "paper's assumption)")
    sp.add_argument("--controller", action="append", default=[], metavar="FILE.py:CLASS",
                    help="also run a user's controller (path/to/file.py:ClassName or package.module:ClassName, "
                    "written against aeotts_mj.control.interface; repeatable) in the headline variant on every case of "
                    "Tables 3-4 and of the seed spread, as its own row in the tables, Figures 9-10, the seed "
                    "spread and the ranking. A spec that does not load or build: exit 2 before any case runs. "
                    "A case whose controller fails is kept partial and listed; the study completes and exits 3")
    sp.add_argument("--debug", action="store_true",
                    help="print the traceback of a user's controller that fails to load (default: one line)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    common(sp)
    sp.set_defaults(func=cmd_reproduce)

    sp = sub.add_parser("tune", help="the Ziegler-Nichols experiment for the PI slip controller",
                        description="Finds the ultimate gain and period of the P-only slip loop (wheel on drum "
                        "at the rear wheel's static load) and prints the Ziegler-Nichols PI gains; --write stores "
                        "them in the gains file that avg-pi and the fuzzy PID's base gains use for every "
                        "parameter set with this experiment (the file records its digest; any other set runs "
                        "its own experiment when a controller is built).")
    sp.add_argument("--write", action="store_true", help="write the gains data file of this installation: the experiments of the parameter set and of every study variant on it")
    common(sp)
    sp.set_defaults(func=cmd_tune)

    sp = sub.add_parser("crosscheck", help="MuJoCo model against the analytic model on the same inputs")
    _case_args(sp)
    common(sp)
    sp.set_defaults(func=cmd_crosscheck)

    sp = sub.add_parser("bench", help="performance figures: bare step, closed loop per controller, breakdown")
    sp.add_argument("--no-reproduce", action="store_true", help="skip timing the whole study")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on standard error")
    common(sp)
    sp.set_defaults(func=cmd_bench)

    sp = sub.add_parser("sweep", help="a grid or Monte Carlo study on dask.distributed",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description=textwrap.fill("Runs every case of SPEC.toml (or of a shipped --example) on a local Dask "
                        "cluster of processes, or on the running scheduler at --scheduler; resumable: cases "
                        "already in --out are not run again (also after Ctrl-C, SIGTERM or a full disk: run the "
                        "same command again). One sweep at a time per --out (OUT/.lock holds its PID). "
                        + STUDY_STOP_HELP, 88), epilog=SWEEP_SPEC_HELP)
    sp.add_argument("spec", metavar="SPEC.toml", nargs="?", help="the study spec (format below)")
    sp.add_argument("--example", metavar="NAME", help="run a spec shipped with aeotts-mj (see --list-examples)")
    sp.add_argument("--list-examples", action="store_true", help="list the shipped specs and exit")
    sp.add_argument("--scheduler", metavar="ADDRESS",
                    help="a running Dask scheduler, tcp://HOST:PORT (default: a local cluster); the connection "
                    "must succeed within sweep.SCHEDULER_TIMEOUT_S (10 s) before anything is written")
    sp.add_argument("--jobs", type=_jobs, help=JOBS_HELP + "; ignored with --scheduler")
    sp.add_argument("--out", help="output folder (default: aeotts-out/sweeps/<study name>)")
    sp.add_argument("--retry-failed", action="store_true", help="run failed cases again")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.add_argument("--json", action="store_true", help="print one JSON object on standard output")
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("view", help="open a recording in the Rerun viewer",
                        description="Opens FILE.rrd in the Rerun viewer of this environment and waits until it "
                        "is closed. Exit codes: 0 the viewer ran; 1 it cannot open here (no display, or DISPLAY "
                        "names no X server: one line says why); 2 FILE.rrd is missing or not a recording.")
    sp.add_argument("path", metavar="FILE.rrd")
    sp.add_argument("--bind", metavar="ADDR", default="127.0.0.1",
                    help="IP address the viewer's gRPC server listens on (default: 127.0.0.1, this machine only; "
                         "0.0.0.0 or :: for every interface)")
    sp.set_defaults(func=cmd_view)
    return p


def main(argv: list[str] | None = None) -> int:
    """The ``aeotts`` command line (``python -m aeotts_mj``): parse ``argv`` and run the command.

    A user's mistake (a :class:`~aeotts_mj.core.errors.UserError` or a missing file) is
    one line on stderr and exit 2; a failed simulation of a command without partial output
    of its own is one line with the simulated time reached and exit 3; an interrupt is
    exit 130 (``reproduce`` and ``sweep``: 130 on SIGINT, 143 on SIGTERM).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        The exit status: 0 success, 2 bad input, 3 simulation failed (``aeotts run``
        writes its partial result first), 130 or 143 interrupted.
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv  # the command line, for the provenance of a run
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("aeotts: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # map user mistakes to one line + exit 2, failed simulations + exit 3
        if _is_user_error(exc):
            print(f"aeotts: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if _is_failure(exc):
            print(f"aeotts: error: {_one_line(exc)} (simulated time reached: {exc.time_s:.3f} s)", file=sys.stderr)
            return EXIT_SIM_FAILED
        raise


def _is_failure(exc: BaseException) -> bool:
    """A simulation that failed (divergence, NaN) in a command that has no partial output
    of its own to write (crosscheck, bench, tune's rig): one line, exit 3."""
    return isinstance(exc, SimulationFailed)


def _is_user_error(exc: BaseException) -> bool:
    """A user's mistake (one line, exit 2): every :class:`errors.UserError` (the parameter,
    terrain, model, study, sweep, recording, claim and assessment errors), and a missing
    file the standard library reports."""
    return isinstance(exc, (UserError, FileNotFoundError))


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
