r"""Studies at scale: parameter grids and Monte Carlo studies on ``dask.distributed``.

``run_sweep(spec_path, out)`` expands a study spec (TOML, below) into cases, runs every
case not already done on a Dask cluster (a local cluster of worker processes by default,
or the running scheduler at ``scheduler``), stores one row per case, and writes the
study's table, summary and plots into ``out``.

Spec format
-----------
::

    [study]
    name = "mc-wet"                  # a label (default: the spec file's stem)
    mode = "monte-carlo"             # optional check: "grid" (no [random]) or "monte-carlo"
    seed = 2026                      # study seed, integer >= 0 (default 0)
    preset = "paper"                 # "paper" or "b737-800" (default "paper")
    params = "overrides.toml"        # optional [group] field = value file, relative to the spec
    conditions = ["standard", "wet"] # default ["standard"]; standard, wet, class-c, patch-wet, dry-to-wet
    controllers = ["none", "opt-fuzzy"]  # default ["opt-fuzzy"]; none, avg-pi, avg-fuzzy, opt-fuzzy,
                                     # or a user's "path/to/file.py:Class" (relative to the spec's
                                     # folder) or "package.module:Class"
    samples = 100                    # draws of [random] (and of the derived seed) per grid point
                                     # (default 1); without [random], replicates on other seeds
    operator_limit_N = 60000.0       # optional operator limit on |Ft| for the assessment

    [fixed]                          # applied to every case
    "sim.max_duration" = 8.0

    [grid]                           # full factorial over the lists, in the order written
    "aircraft.mass" = [55000.0, 60000.0, 65000.0]
    "runway.class" = ["A", "C"]

    [random]                         # one draw per sample, the same across the grid,
    "wet.film_thickness" = { dist = "normal", mean = 1.0e-3, std = 3.0e-4, low = 0.0 }
    "initial_speed"      = { dist = "uniform", low = 8.33, high = 13.89 }
    "runway.seed"        = { dist = "integers", low = 1, high = 100000 }   # inclusive

Cases are grid point × sample × condition × controller, in that nesting order.

Parameter names are dotted ``group.field`` names of :mod:`aeotts_mj.core.params` (``tug.mass``,
``aircraft.mass``, ``wet.film_thickness``, ...; TOML needs the quotes, or write the
nested form ``aircraft.mass = [...]`` unquoted, which TOML reads as a table and we
flatten), plus four names that are not fields:

* ``initial_speed``: ``sim.initial_speed`` [m/s].
* ``seed``: the run's seed, as ``aeotts run --seed`` (sensor noise, and the runway unless
  ``runway.seed`` is given). By default it is derived, see below.
* ``runway.seed``: the seed of the runway profile alone (the field of the same name in
  ``RunwayParams`` only names the shipped runways; the simulator takes the runway seed
  from the run's seed). Default: the run's seed, as ``aeotts run`` does.
* ``runway.class``: the roughness class A..H of the runway profile. Default: the
  condition's (standard and wet: A, class-c: C). The condition still decides wet or dry
  and is reported under its own name; the row carries ``runway_class``.

Distributions (``dist``): ``uniform`` (low, high), ``normal`` (mean, std; optional low,
high truncate it by redrawing), ``lognormal`` (median, sigma of the logarithm),
``integers`` (low, high, both inclusive) and ``choice`` (values = [...]).

Seeds
-----
Everything random about a case comes from the study seed and the sample index ``i``:
the run's seed is ``SeedSequence([study_seed, i]).generate_state(1)[0]`` (a uint32), and
the draw of each random parameter comes from its own generator
``default_rng(SeedSequence([study_seed, i, h(name)]))`` with h the first 8 bytes of the
name's SHA-256. A case therefore gives the same numbers wherever and in whatever order it
runs; adding samples or a random parameter leaves the other draws unchanged; every grid
point, condition and controller of a sample sees the same runway and the same draws
(common random numbers, so that differences between controllers are not runway noise).

Execution and storage
---------------------
One Dask task per case (``client.submit``, ``as_completed``), each run in a worker process
(MuJoCo's callbacks are process-global: the local cluster has one thread per worker, and a
process-wide lock serialises cases in a worker that has more). The task returns the row;
the client writes it at once to ``out/parts/<case_id>.parquet`` (a temporary file and a
rename, so an interruption never leaves half a part). The case id is a SHA-256 of the
case's inputs (base parameters, overrides, condition, controller, seeds, runway class,
operator limit): running the same spec again into the same folder skips every case that
has a part (resume); a changed input is a new case. The id does not cover the simulator's
code: after an update that changes results, run into a new folder. When all cases are
done the parts of the current cases are combined into ``results.parquet`` and
``results.csv``; parts of other studies in the same folder are left alone and left out.

One sweep at a time writes a folder: a running sweep holds ``out/.lock`` (its PID,
created with O_EXCL), and a second sweep on the same folder stops at once with a one-line
error; a lock left by a killed sweep (SIGKILL) is reported as stale with the command that
removes it. Ctrl-C or SIGTERM (``aeotts sweep`` exits 130 or 143), a lost cluster or a
full disk (one line, exit 2) end the sweep with every finished case stored: the same
command resumes it. With ``scheduler`` the connection is made (within
:data:`SCHEDULER_TIMEOUT_S`) before ``out`` is created.

A case that fails does not stop the study: a simulation that diverges is recorded with
``status = "failed"``, its partial metrics and the reason; any other exception in the
case (say, a drawn parameter outside its valid range) with ``status = "error"`` and the
reason; a case that kills its worker repeatedly is recorded as an error too. Recorded
failures are done cases: ``retry_failed=True`` runs them again.

Outputs: ``results.parquet`` (also the per-case rainflow spectrum as list columns),
``results.csv`` (scalars), ``summary.json`` (per controller × condition: counts, mean,
std and percentiles of the peak and RMS NLG force, the NLG limit ratio and the braking
distance; Spearman rank correlations of the peak NLG force with each swept parameter, per
controller × condition, a parameter of the ``wet`` group over the wet conditions only
(it has no effect on a dry runway, where any correlation would be chance); the failures),
``hist_peak_nlg_force.png`` (one panel per controller × condition, the spread across
samples, with F_TOW of 14 CFR 25.509 as the band of the cases' own values when the
aircraft mass varies) and ``sensitivity_<param>.png`` (peak NLG force against each swept
parameter but the seeds, axes with units, one panel per controller, Spearman ρ per
condition, each case's own F_TOW as a red tick), ``spec.toml`` (a copy of the spec),
``base_params.json`` (the base parameter set every case starts from) and ``cases.json``
(the expanded cases). ``aeotts sweep`` without ``--json`` prints :func:`summary_text`.

Shipped specs (:func:`examples`): ``examples/*.toml`` of the checkout, installed with the
wheel as ``aeotts_mj/data/examples``; ``aeotts sweep --example monte-carlo`` runs one from
any working directory, ``aeotts sweep --list-examples`` lists them.

Row columns: ``case_id``, ``case_index``, ``point``, ``sample``, ``condition``,
``controller``, ``seed``, ``runway_class``, ``runway_seed``, one column per parameter of
[fixed], [grid] and [random] under its spec name, ``status``, ``error``, every metric of
``aeotts run --json`` (``outputs`` and ``pi_gains`` excepted), the NLG assessment
(``nlg_limit_ratio``, ``f_tow_N``, ... from :mod:`aeotts_mj.core.assessment`), ``worker``,
``case_wall_s`` and ``pi_gains_digest``.

The controller
--------------
Every case of a study runs the controller designed for the study's base parameter set:
its PI gains come from the Ziegler-Nichols experiment of the preset with the ``params``
file and [fixed] applied (``tune.gains_for``), and [grid] and [random] vary the plant
under that one design, as a robustness study asks (a drawn aircraft mass moves the tug's
rear-wheel load, but a built tug keeps its gains). To design for a value, put it in
[fixed] or the params file (one study per design). ``pi_gains_digest`` names the
experiment (``tune.inputs_digest``).

A user's controller (an entry ``"path/to/file.py:ClassName"`` or
``"package.module:ClassName"`` of ``controllers``, written against
:mod:`aeotts_mj.control.interface`; a relative path is relative to the spec file's folder) is
loaded when the spec is read (a spec that does not load is a :class:`SweepError`), and
built by each case from the case's parameter set, as ``aeotts run --controller`` does; its
rows' ``controller`` is the entry as written. Its case ids include the sha256 of the
class's source file, so that an edited controller runs again. The workers load the class
from the file's absolute path: on a remote ``--scheduler`` the file must be there too.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import hashlib
import io
import itertools
import json
import logging
import math
import os
import re
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import psutil

from aeotts_mj.core import assessment, presets
from aeotts_mj.laws import terrain
from aeotts_mj.apps.batch import ClaimError, check_jobs, claim_file, sigint_ignored, worker_count
from aeotts_mj.control.controllers import make_controller
from aeotts_mj.core.errors import UserError
from aeotts_mj.control.interface import load_controller
from aeotts_mj.core.resources import data_dir
from aeotts_mj.core.result import jsonable, make_output_dir, write_atomic
from aeotts_mj.core.params import (CONDITIONS, CONTROLLERS, G, Params, ParamError, apply_overrides, as_dict,
                                   describe, longitudinal_masses, read_toml)
from aeotts_mj.loop.period import run_keeping_partial
from aeotts_mj.loop.simulation import Simulation
from aeotts_mj.apps.study import absolute_spec
from aeotts_mj.control.tune import gains_for

__all__ = [
    "SWEEP_FORMAT", "VIRTUAL", "ALIASES", "RUNWAY_CLASSES", "DISTRIBUTIONS", "STUDY_KEYS", "TABLES",
    "MAX_CASES", "SCHEDULER_TIMEOUT_S", "CLOSE_TIMEOUT_S", "TERMINATE_GRACE_S", "LOCK_FILE", "SUMMARY_METRICS", "PERCENTILES",
    "LIST_COLUMNS", "ID_COLUMNS", "NONDETERMINISTIC", "SweepError", "Distribution", "Spec",
    "load_spec", "Case", "derived_seed", "draw", "case_id", "expand", "design_gains", "run_case",
    "write_table", "summarise", "plot", "examples", "example_path", "example_lines",
    "summary_text", "run_sweep",
]

WORKER_LOG_LEVEL = logging.CRITICAL
"""Log level of a local cluster's scheduler and workers. A case's own error is recorded in
its row (``status``, ``error``); what Dask logs below CRITICAL is its own machinery, such
as the heartbeat tracebacks a worker prints when Ctrl-C closes the cluster under it
(seen at ERROR level), which would read as a crash of the sweep."""

DASHBOARD_ADDRESS = "127.0.0.1:0"
"""Where a local cluster's scheduler serves HTTP (the dashboard and /metrics): loopback, on
a free port. Dask's default, port 8787 on every interface, is reachable from outside the
machine and collides when two sweeps (or two test workers) run at once; with the dashboard
switched off (None) the scheduler still binds its HTTP server to 8787."""

SWEEP_FORMAT = 1
"""Version of the case-id recipe and the row layout (part of every case id)."""
VIRTUAL = ("seed", "runway.seed", "runway.class", "initial_speed")
"""Sweepable names that are not parameter fields (module doc)."""
ALIASES = {"initial_speed": "sim.initial_speed"}
"""Short spec names and the parameter field each stands for."""
RUNWAY_CLASSES = tuple("ABCDEFGH")
"""Roughness classes a ``runway.class`` may take."""
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma"),
                 "integers": ("low", "high"), "choice": ("values",)}
"""The distributions of a [random] parameter and the keys each needs."""
STUDY_KEYS = {"name", "mode", "seed", "preset", "params", "conditions", "controllers", "samples",
              "operator_limit_N"}
"""The keys a [study] table may have."""
TABLES = {"study", "fixed", "grid", "random"}
"""The tables a spec may have."""
MAX_CASES = 1_000_000
"""Largest number of cases a study may expand to (a larger one is refused as a typo)."""
TRUNCATION_TRIES = 10_000
"""Redraws of a truncated normal before the case is recorded as an error."""
SCHEDULER_TIMEOUT_S = 10
"""Connect timeout for ``--scheduler`` [s]: the time Dask's client may take to reach the
scheduler and complete the handshake; a loopback or LAN scheduler answers in
milliseconds, a starting one within a few seconds."""
CONNECT_GRACE_S = 2.0
"""Time beyond :data:`SCHEDULER_TIMEOUT_S` given to Dask's client to report its own
timeout before the connection is given up on [s] (its timers run on a loaded machine)."""
CLOSE_TIMEOUT_S = 20.0
"""Longest wait for the sweep's Dask client and local cluster to close [s]. Measured here:
0.4-1.1 s for 2 workers (the nannies give their worker processes 5 s to stop before killing
them). A close that takes longer (one hung in CI, in distributed's LoopRunner.stop) is given
up on: the local workers are terminated (:data:`TERMINATE_GRACE_S`), one line on standard
error says so, and the sweep's outputs, all stored before the close, stand."""
TERMINATE_GRACE_S = 5.0
"""Time a local worker process is given to exit after SIGTERM before it is killed [s]
(Dask's own grace for a nanny's worker is 5 s)."""
LOCK_FILE = ".lock"
"""The claim of a running sweep on its output folder (``out/.lock``, our PID inside,
created with O_EXCL and removed at the end, also on Ctrl-C or SIGTERM)."""
SUMMARY_METRICS = ("peak_nlg_force_N", "rms_nlg_force_N", "nlg_limit_ratio", "braking_distance_m")
"""The metrics the summary gives statistics of, per controller and condition."""
PERCENTILES = (5, 25, 50, 75, 95)
"""Percentiles [%] of each summary metric."""
LIST_COLUMNS = ("nlg_spectrum_range_N", "nlg_spectrum_mean_N", "nlg_spectrum_count")
"""Per-case rainflow spectrum, kept in the Parquet table only (not in the CSV)."""
ID_COLUMNS = ("case_id", "case_index", "point", "sample", "condition", "controller", "seed",
              "runway_class", "runway_seed")
"""The leading columns of every row: what identifies the case."""
NONDETERMINISTIC = ("wall_time_s", "realtime_factor", "worker", "case_wall_s")
"""Row columns that depend on where and when a case ran (everything else is reproducible)."""


class SweepError(UserError, ValueError):
    """A user mistake in a sweep (spec, parameter names, scheduler): one line."""


# ------------------------------------------------------------------ the spec
@dataclass(frozen=True)
class Distribution:
    """A distribution of one random parameter (module doc).

    Parameters
    ----------
    name : str
        The parameter's spec name (``group.field`` or one of :data:`VIRTUAL`).
    dist : str
        The distribution, a key of :data:`DISTRIBUTIONS`.
    args : dict
        Its arguments (:data:`DISTRIBUTIONS`' keys, plus ``low``/``high`` truncating a
        normal), in the parameter's unit.
    """

    name: str
    dist: str
    args: dict[str, Any]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value of the distribution (a float, an int for ``integers``, an element for ``choice``).

        Parameters
        ----------
        rng : numpy.random.Generator
            The generator to draw from.

        Raises
        ------
        ParamError
            A truncated normal with no draw inside its bounds in :data:`TRUNCATION_TRIES` tries.
        """
        a = self.args
        if self.dist == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.dist == "normal":
            lo, hi = a.get("low", -math.inf), a.get("high", math.inf)
            for _ in range(TRUNCATION_TRIES):
                x = float(rng.normal(a["mean"], a["std"]))
                if lo <= x <= hi:
                    return x
            raise ParamError(f"{self.name}: no draw of the truncated normal fell inside [{lo}, {hi}]")
        if self.dist == "lognormal":
            return float(a["median"] * math.exp(rng.normal(0.0, a["sigma"])))
        if self.dist == "integers":
            return int(rng.integers(a["low"], a["high"], endpoint=True))
        values = a["values"]
        return values[int(rng.integers(0, len(values)))]


@dataclass(frozen=True)
class Spec:
    """A parsed, checked study spec.

    Parameters
    ----------
    path : Path
        The spec file.
    name : str
        The study's name (default output folder ``aeotts-out/sweeps/<name>``).
    seed : int
        The study seed the cases' seeds and draws derive from.
    preset : str
        The base preset.
    params_file : Path or None
        Parameter file applied to the preset.
    conditions : tuple of str
        The conditions every case runs in.
    controllers : tuple of str
        The controllers (built-in names or user specs as written).
    samples : int
        Random samples per grid point.
    operator_limit_N : float or None
        Operator limit on the NLG force for the assessment [N].
    fixed : dict
        [fixed]: spec name -> value, applied to every case.
    grid : dict
        [grid]: spec name -> list of values (a full factorial).
    random : dict of str to Distribution
        [random]: spec name -> distribution.
    base : Params
        The base parameter set (preset and parameter file).
    user_controllers : dict
        User controllers: entry as written -> (absolute spec the workers load, sha256 of
        its source file).
    """

    path: Path
    name: str
    seed: int
    preset: str
    params_file: Path | None
    conditions: tuple[str, ...]
    controllers: tuple[str, ...]
    samples: int
    operator_limit_N: float | None
    fixed: dict[str, Any]
    grid: dict[str, list]
    random: dict[str, Distribution]
    base: Params = field(repr=False)
    user_controllers: dict[str, tuple[str, str]] = field(default_factory=dict)
    """User controllers: entry as written -> (absolute spec the workers load, sha256 of its source file)."""

    @property
    def swept(self) -> list[str]:
        """Names that vary across the study (grid and random), in spec order."""
        return list(self.grid) + list(self.random)


def _flatten(table: Mapping[str, Any], where: str, leaf_is_table: bool = False, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping) and not (leaf_is_table and "dist" in v):
            out.update(_flatten(v, where, leaf_is_table, prefix=f"{name}."))
        else:
            out[name] = v
    return out


def _field_kind(base: Params, name: str) -> type | None:
    """The Python type of a parameter field (float, int, str, bool), or None if unknown."""
    name = ALIASES.get(name, name)
    if name == "seed" or name == "runway.seed":
        return int
    if name == "runway.class":
        return str
    if name.count(".") != 1:
        return None
    group, key = name.split(".")
    obj = getattr(base, group, None)
    if obj is None or not dataclasses.is_dataclass(obj) or key not in {f.name for f in dataclasses.fields(obj)}:
        return None
    return type(getattr(obj, key))


def _check_name(base: Params, name: str, where: str) -> None:
    if _field_kind(base, name) is not None:
        return
    names = list(VIRTUAL) + [r["name"] for r in _describe(base)]
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise SweepError(f"{where}: unknown parameter {name!r}{hint}; parameters are group.field (e.g. tug.mass) "
                     f"or one of {', '.join(VIRTUAL)}")


def _describe(base: Params) -> list[dict[str, Any]]:
    return describe(base)


def _coerce(base: Params, name: str, value: Any, where: str) -> Any:
    """``value`` as the field's type (an integer for a float field becomes a float)."""
    kind = _field_kind(base, name)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is float and not (isinstance(value, float) and not isinstance(value, bool)):
        raise SweepError(f"{where}: {name} must be a number, got {value!r}")
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise SweepError(f"{where}: {name} must be an integer, got {value!r}")
    if kind is str and not isinstance(value, str):
        raise SweepError(f"{where}: {name} must be a string, got {value!r}")
    if kind is bool and not isinstance(value, bool):
        raise SweepError(f"{where}: {name} must be true or false, got {value!r}")
    if name == "runway.class" and value not in RUNWAY_CLASSES:
        raise SweepError(f"{where}: runway.class must be one of {', '.join(RUNWAY_CLASSES)}, got {value!r}")
    if name in ("seed", "runway.seed") and not 0 <= value < 2 ** 32:
        raise SweepError(f"{where}: {name} must lie in [0, 2**32), got {value}")
    return value


def _base_params(preset_name: str) -> Params:
    try:
        return presets.preset(preset_name)
    except ParamError:
        if preset_name == "b737-800":
            return presets.b737_800()
        raise SweepError(f"unknown preset {preset_name!r}; choose paper or b737-800") from None


def _number(where: str, value: Any, integer: bool = False) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise SweepError(f"{where} must be {'an integer' if integer else 'a number'}, got {value!r}")
    if not math.isfinite(value):
        raise SweepError(f"{where} must be finite, got {value!r}")
    return value


def _distribution(base: Params, name: str, table: Any) -> Distribution:
    where = f"[random] {name}"
    if not isinstance(table, Mapping) or "dist" not in table:
        raise SweepError(f"{where} must be a table with dist = one of {', '.join(DISTRIBUTIONS)}")
    dist = table["dist"]
    if dist not in DISTRIBUTIONS:
        raise SweepError(f"{where}: unknown dist {dist!r}; choose one of {', '.join(DISTRIBUTIONS)}")
    args = {k: v for k, v in table.items() if k != "dist"}
    allowed = set(DISTRIBUTIONS[dist]) | ({"low", "high"} if dist == "normal" else set())
    for k in DISTRIBUTIONS[dist]:
        if k not in args:
            raise SweepError(f"{where}: dist = {dist!r} needs {', '.join(DISTRIBUTIONS[dist])}")
    for k in args:
        if k not in allowed:
            raise SweepError(f"{where}: unknown key {k!r} for dist = {dist!r}")
    kind = _field_kind(base, name)
    if dist == "choice":
        vals = args["values"]
        if not isinstance(vals, list) or not vals:
            raise SweepError(f"{where}: values must be a non-empty list")
        args["values"] = [_coerce(base, name, v, where) for v in vals]
    else:
        for k in args:
            args[k] = _number(f"{where}.{k}", args[k], integer=(dist == "integers"))
        if dist == "integers":
            if kind is not int:
                raise SweepError(f"{where}: dist = 'integers' needs an integer parameter")
            if args["low"] > args["high"]:
                raise SweepError(f"{where}: low must not exceed high")
        else:
            if kind is not float:
                raise SweepError(f"{where}: dist = {dist!r} needs a real-valued parameter; use integers or choice")
            if dist == "uniform" and not args["low"] < args["high"]:
                raise SweepError(f"{where}: low must be below high")
            if dist == "normal" and not args["std"] > 0:
                raise SweepError(f"{where}: std must be positive")
            if dist == "normal" and args.get("low", -math.inf) >= args.get("high", math.inf):
                raise SweepError(f"{where}: low must be below high")
            if dist == "lognormal" and not (args["median"] > 0 and args["sigma"] > 0):
                raise SweepError(f"{where}: median and sigma must be positive")
    return Distribution(name, dist, args)


def load_spec(path: str | os.PathLike) -> Spec:
    """Parse and check the spec at ``path``; :class:`SweepError` names the first mistake.

    Parameters
    ----------
    path : str or PathLike
        The spec (TOML, module doc).
    """
    p = Path(path)
    data = read_toml(p, "sweep spec", SweepError)
    for k in data:
        if k not in TABLES:
            raise SweepError(f"{p}: unknown table [{k}]; tables are {', '.join(sorted(TABLES))}")
        if not isinstance(data[k], Mapping):
            raise SweepError(f"{p}: {k} must be a table [{k}]")
    st = data.get("study", {})
    for k in st:
        if k not in STUDY_KEYS:
            raise SweepError(f"{p}: unknown key {k!r} in [study]; keys are {', '.join(sorted(STUDY_KEYS))}")
    name = st.get("name", p.stem)
    if not isinstance(name, str) or not name:
        raise SweepError(f"{p}: [study] name must be a non-empty string")
    seed = _number("[study] seed", st.get("seed", 0), integer=True)
    if seed < 0:
        raise SweepError(f"[study] seed must be non-negative, got {seed}")
    samples = _number("[study] samples", st.get("samples", 1), integer=True)
    if samples < 1:
        raise SweepError(f"[study] samples must be at least 1, got {samples}")
    preset_name = st.get("preset", "paper")
    if not isinstance(preset_name, str):
        raise SweepError("[study] preset must be a string")
    base = _base_params(preset_name)
    params_file = None
    if "params" in st:
        if not isinstance(st["params"], str):
            raise SweepError("[study] params must be a file name")
        params_file = (p.parent / st["params"]).resolve()
        overrides = read_toml(params_file, "parameter file", SweepError)
        try:
            base = apply_overrides(base, overrides, origin=str(params_file))
        except ParamError as exc:
            raise SweepError(str(exc)) from None

    def names(key: str, default: tuple[str, ...], choices, user: bool = False) -> tuple[str, ...]:
        v = st.get(key, list(default))
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
            raise SweepError(f"[study] {key} must be a non-empty list of names")
        for x in v:
            if x not in choices and not (user and ":" in x):
                raise SweepError(f"[study] {key}: unknown {key[:-1]} {x!r}; choose from {', '.join(choices)}")
        if len(set(v)) != len(v):
            raise SweepError(f"[study] {key} lists a name twice")
        return tuple(v)

    conditions = names("conditions", ("standard",), list(CONDITIONS))
    controllers = names("controllers", ("opt-fuzzy",), list(CONTROLLERS), user=True)
    users = {}
    for x in controllers:
        if ":" in x:
            full = absolute_spec(x, p.parent)
            try:
                cls = load_controller(full)
            except ParamError as exc:
                raise SweepError(f"[study] controllers: {exc}") from None
            users[x] = (full, _source_digest(cls))
    op = st.get("operator_limit_N")
    if op is not None:
        op = float(_number("[study] operator_limit_N", op))
        if op <= 0:
            raise SweepError("[study] operator_limit_N must be positive")

    seen: dict[str, str] = {}

    def claim(name: str, table: str) -> None:
        canon = ALIASES.get(name, name)
        if canon in seen:
            raise SweepError(f"parameter {name!r} appears in [{seen[canon]}] and [{table}]; give it once")
        seen[canon] = table

    fixed = {}
    for k, v in _flatten(data.get("fixed", {}), "[fixed]").items():
        _check_name(base, k, "[fixed]")
        claim(k, "fixed")
        fixed[k] = _coerce(base, k, v, f"[fixed] {k}")
    grid = {}
    for k, v in _flatten(data.get("grid", {}), "[grid]").items():
        _check_name(base, k, "[grid]")
        claim(k, "grid")
        if not isinstance(v, list) or not v:
            raise SweepError(f"[grid] {k} must be a non-empty list of values")
        vals = [_coerce(base, k, x, f"[grid] {k}") for x in v]
        if len(set(map(repr, vals))) != len(vals):
            raise SweepError(f"[grid] {k} lists a value twice")
        grid[k] = vals
    random = {}
    for k, v in _flatten(data.get("random", {}), "[random]", leaf_is_table=True).items():
        _check_name(base, k, "[random]")
        claim(k, "random")
        random[k] = _distribution(base, k, v)
    mode = st.get("mode")
    if mode is not None:
        if mode not in ("grid", "monte-carlo"):
            raise SweepError(f"[study] mode must be 'grid' or 'monte-carlo', got {mode!r}")
        if mode == "grid" and random:
            raise SweepError("[study] mode = 'grid' but the spec has a [random] table")
        if mode == "monte-carlo" and not random:
            raise SweepError("[study] mode = 'monte-carlo' needs a [random] table")
    n = samples * len(conditions) * len(controllers) * math.prod(len(v) for v in grid.values())
    if n > MAX_CASES:
        raise SweepError(f"the spec expands to {n} cases, more than {MAX_CASES}")
    # Values of [fixed] and of each [grid] value must make a valid parameter set on their own
    # (a user mistake, reported now); combinations and random draws are checked per case.
    _params_for(base, fixed, "[fixed]")
    for k, vals in grid.items():
        for v in vals:
            _params_for(base, {**fixed, k: v}, f"[grid] {k} = {v!r}")
    return Spec(path=p, name=name, seed=int(seed), preset=preset_name, params_file=params_file,
                conditions=conditions, controllers=controllers, samples=int(samples), operator_limit_N=op,
                fixed=fixed, grid=grid, random=random, base=base, user_controllers=users)


def _source_digest(cls: type) -> str:
    """sha256 of the source file of a user's controller class ('' if it has none)."""
    import inspect
    try:
        src = inspect.getsourcefile(cls)
        return hashlib.sha256(Path(src).read_bytes()).hexdigest() if src else ""
    except (OSError, TypeError):
        return ""


def _field_overrides(values: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``{group: {field: value}}`` of the parameter fields among ``values`` (no virtual names)."""
    out: dict[str, dict[str, Any]] = {}
    for k, v in values.items():
        if k in ("seed", "runway.seed", "runway.class"):
            continue
        group, key = ALIASES.get(k, k).split(".")
        out.setdefault(group, {})[key] = v
    return out


def _params_for(base: Params, values: Mapping[str, Any], where: str | None = None) -> Params:
    try:
        return apply_overrides(base, _field_overrides(values), origin="sweep")
    except ParamError as exc:
        if where is None:
            raise
        raise SweepError(f"{where}: {exc}") from None


# ------------------------------------------------------------------ cases
@dataclass(frozen=True)
class Case:
    """One run of a study.

    Parameters
    ----------
    case_id : str
        Stable hash of everything that defines the case's result (:func:`case_id`).
    index : int
        Position in the study's case list.
    point : int
        Index of the grid point.
    sample : int
        Index of the random sample.
    condition : str
        The condition.
    controller : str
        The controller as the spec names it.
    seed : int
        Sensor-noise seed.
    runway_class : str
        Runway roughness class.
    runway_seed : int
        Runway seed.
    values : dict
        Spec name -> value: [fixed], [grid] and [random] of this case.
    error : str
        Why a draw could not be made ('' if it was): the case is recorded, not run.
    controller_spec : str
        A user's controller: the absolute spec the worker loads ('' for a built-in one).
    """

    case_id: str
    index: int
    point: int
    sample: int
    condition: str
    controller: str
    seed: int
    runway_class: str
    runway_seed: int
    values: dict[str, Any]          # spec name -> value, [fixed] + [grid] + [random]
    error: str = ""                 # a draw that cannot be made (recorded, not run)
    controller_spec: str = ""       # a user's controller: the absolute spec the worker loads


def _name_hash(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "big")


def derived_seed(study_seed: int, sample: int) -> int:
    """The run seed of sample ``sample`` of a study (a uint32; module doc).

    Parameters
    ----------
    study_seed : int
        The study's seed.
    sample : int
        The sample's index.
    """
    return int(np.random.SeedSequence([int(study_seed), int(sample)]).generate_state(1)[0])


def draw(spec: Spec, sample: int) -> tuple[dict[str, Any], str]:
    """The random parameters of sample ``sample`` and an error message ('' if all drawn).

    Parameters
    ----------
    spec : Spec
        The study.
    sample : int
        The sample's index (with the study seed and each name, it seeds the draw).
    """
    out: dict[str, Any] = {}
    for name, d in spec.random.items():
        rng = np.random.default_rng(np.random.SeedSequence([spec.seed, int(sample), _name_hash(name)]))
        try:
            out[name] = d.draw(rng)
        except ParamError as exc:
            return out, str(exc)
    return out, ""


def _fingerprint(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def case_id(base_fp: str, condition: str, controller: str, seed: int, runway_class: str, runway_seed: int,
            values: Mapping[str, Any], operator_limit_N: float | None) -> str:
    """A stable hash (16 hex digits) of everything that defines a case's result.

    Parameters
    ----------
    base_fp : str
        Fingerprint of the base parameter set.
    condition : str
        The condition.
    controller : str
        The controller (a user's with the digest of its source).
    seed : int
        Sensor-noise seed.
    runway_class : str
        Runway roughness class.
    runway_seed : int
        Runway seed.
    values : mapping
        Spec name -> value of the case.
    operator_limit_N : float or None
        Operator limit on the NLG force [N].
    """
    canon = {ALIASES.get(k, k): v for k, v in values.items() if k not in ("seed", "runway.seed", "runway.class")}
    return _fingerprint({"format": SWEEP_FORMAT, "base": base_fp, "condition": condition,
                         "controller": controller, "seed": seed, "runway_class": runway_class,
                         "runway_seed": runway_seed, "overrides": canon,
                         "operator_limit_N": operator_limit_N})[:16]


def expand(spec: Spec) -> list[Case]:
    """Every case of the study, grid point × sample × condition × controller.

    Parameters
    ----------
    spec : Spec
        The study.
    """
    base_fp = _fingerprint(as_dict(spec.base))
    grid_names = list(spec.grid)
    points = list(itertools.product(*(spec.grid[k] for k in grid_names))) if grid_names else [()]
    draws = [draw(spec, i) for i in range(spec.samples)]
    cases: list[Case] = []
    for ip, point in enumerate(points):
        for i in range(spec.samples):
            rnd, err = draws[i]
            values = {**spec.fixed, **dict(zip(grid_names, point)), **rnd}
            seed = int(values["seed"]) if "seed" in values else derived_seed(spec.seed, i)
            rseed = int(values["runway.seed"]) if "runway.seed" in values else seed
            for cond in spec.conditions:
                rclass = values.get("runway.class", CONDITIONS[cond].runway_class)
                for ctrl in spec.controllers:
                    full, digest = spec.user_controllers.get(ctrl, ("", ""))
                    cid = case_id(base_fp, cond, f"{ctrl}#sha256:{digest}" if full else ctrl, seed, rclass, rseed,
                                  values, spec.operator_limit_N)
                    if err:
                        cid = _fingerprint({"id": cid, "error": err})[:16]
                    cases.append(Case(cid, len(cases), ip, i, cond, ctrl, seed, rclass, rseed, values, err, full))
    return cases


# ------------------------------------------------------------------ one case (in a worker)
_CASE_LOCK = threading.Lock()
"""MuJoCo's callbacks are process-global: one case at a time per process."""


def _task(base: Params, case: Case, operator_limit_N: float | None, gains: dict | None) -> dict[str, Any]:
    """Run one case (in a Dask worker) and return its row; never raises for a case's own failure."""
    with _CASE_LOCK:
        return run_case(base, case, operator_limit_N, gains)


def design_gains(spec: "Spec") -> dict[str, Any]:
    """The PI gains every case of ``spec`` runs with: the Ziegler-Nichols experiment of the
    base parameter set with [fixed] applied (module doc, "The controller").

    Parameters
    ----------
    spec : Spec
        The study.
    """
    try:
        return gains_for(_params_for(spec.base, spec.fixed))
    except ParamError as exc:
        raise SweepError(f"the study's base parameters: {exc}") from None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"{type(exc).__name__}: {text}"[:1000]


def run_case(base: Params, case: Case, operator_limit_N: float | None = None,
             gains: dict | None = None) -> dict[str, Any]:
    """The row of one case: inputs, status, error, metrics, assessment (module doc). The
    braking controllers run with ``gains`` (:func:`design_gains`; None: the case's own
    parameter set's, as ``aeotts run`` does).

    Parameters
    ----------
    base : Params
        The study's base parameter set.
    case : Case
        The case.
    operator_limit_N : float, optional
        Operator limit on the NLG force for the assessment [N].
    gains : dict, optional
        PI gains of the braking controllers.
    """
    t0 = time.perf_counter()
    row = _row_head(case)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    try:
        if case.error:
            raise ParamError(case.error)
        params = _params_for(base, case.values)
        cond = CONDITIONS[case.condition]
        profile = None
        if case.runway_class != cond.runway_class or case.runway_seed != case.seed:
            profile = terrain.load_runway(case.runway_class, case.runway_seed, params.runway)
        g = None
        if case.controller != "none" and not case.controller_spec:
            g = gains if gains is not None else gains_for(params)
        row["pi_gains_digest"] = g["experiment"].get("inputs_digest", "") if g is not None else ""
        if case.controller_spec:    # a user's controller, built from the case's parameter set
            sim = Simulation(params, case.condition, case.controller_spec, case.seed, profile=profile)
        else:
            sim = Simulation(params, case.condition, case.controller, case.seed, profile=profile,
                             controller_factory=lambda name, p, period: make_controller(name, p, period, g))
        result, failed = run_keeping_partial(sim.run)
        if result is None:
            raise failed
        row["status"], row["error"] = ("failed", _one_line(failed)) if failed else ("ok", "")
        metrics = result.metrics()
        metrics.pop("outputs", None)
        failure = metrics.pop("failure", "")
        if failure and not row["error"]:
            row["error"] = failure
        for k in ("condition", "controller", "seed"):
            metrics.pop(k, None)
        c, w = result.columns, result.window()
        _, m_ac = longitudinal_masses(params)
        a = assessment.assess(c["time_s"][w], c["ft_N"][w], m_ac * G, operator_limit_N)
        for k, v in a.items():
            metrics.setdefault(k, v)
        spec_rows = assessment.load_spectrum(c["ft_N"][w])
        row.update(metrics)
        row["nlg_spectrum_range_N"] = [r for r, _, _ in spec_rows]
        row["nlg_spectrum_mean_N"] = [m for _, m, _ in spec_rows]
        row["nlg_spectrum_count"] = [n for _, _, n in spec_rows]
    except Exception as exc:  # recorded, never fatal to the study
        row["status"], row["error"] = "error", _one_line(exc)
    row["case_wall_s"] = time.perf_counter() - t0
    return row


def _row_head(case: Case) -> dict[str, Any]:
    row: dict[str, Any] = {"case_id": case.case_id, "case_index": case.index, "point": case.point,
                           "sample": case.sample, "condition": case.condition, "controller": case.controller,
                           "seed": case.seed, "runway_class": case.runway_class, "runway_seed": case.runway_seed}
    for k, v in case.values.items():
        if k not in ("seed",):
            row[k] = v
    row["status"], row["error"] = "error", ""
    return row


# ------------------------------------------------------------------ storage
def _write_part(parts: Path, row: dict[str, Any]) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq
    path = parts / f"{row['case_id']}.parquet"
    tmp = parts / f".{row['case_id']}.{os.getpid()}.tmp"
    try:
        pq.write_table(pa.Table.from_pylist([_arrow_safe(row)]), tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _arrow_safe(row: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in row.items():
        if isinstance(v, (np.floating, np.integer, np.bool_)):
            v = v.item()
        out[k] = v
    return out


def _read_part(path: Path) -> dict[str, Any] | None:
    import pyarrow.parquet as pq
    try:
        rows = pq.read_table(path).to_pylist()
    except Exception:  # an unreadable part is a case to run again
        return None
    return rows[0] if len(rows) == 1 else None


def _columns(rows: list[dict[str, Any]], spec: Spec) -> list[str]:
    cols = list(ID_COLUMNS)
    for k in list(spec.fixed) + spec.swept:
        if k != "seed" and k not in cols:
            cols.append(k)
    cols += ["status", "error"]
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    return cols


def write_table(out: Path, rows: list[dict[str, Any]], spec: Spec) -> list[Path]:
    """``results.parquet`` (all columns) and ``results.csv`` (scalar columns), atomically.

    Parameters
    ----------
    out : Path
        The output folder.
    rows : list of dict
        One row per case.
    spec : Spec
        The study (column order).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = _columns(rows, spec)
    table = pa.Table.from_pylist([{k: _arrow_safe(r).get(k) for k in cols} for r in rows]) if rows else pa.table({})
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    write_atomic(out / "results.parquet", buf.getvalue().to_pybytes())
    scalar = [k for k in cols if k not in LIST_COLUMNS]
    text = io.StringIO()
    wr = csv.writer(text, lineterminator="\n")
    wr.writerow(scalar)
    for r in rows:
        wr.writerow([_csv(r.get(k)) for k in scalar])
    write_atomic(out / "results.csv", text.getvalue())
    return [out / "results.parquet", out / "results.csv"]


def _csv(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


# ------------------------------------------------------------------ summary
def _stats(values: list[float]) -> dict[str, Any]:
    x = np.array([v for v in values if v is not None and isinstance(v, (int, float)) and math.isfinite(v)], float)
    if not x.size:
        return {"n": 0}
    out = {"n": int(x.size), "mean": float(np.mean(x)), "std": float(np.std(x, ddof=1)) if x.size > 1 else 0.0,
           "min": float(np.min(x)), "max": float(np.max(x))}
    for q, v in zip(PERCENTILES, np.percentile(x, PERCENTILES)):
        out[f"p{q}"] = float(v)
    return out


def _spearman(x: list, y: list) -> float | None:
    pairs = [(a, b) for a, b in zip(x, y) if isinstance(a, (int, float)) and not isinstance(a, bool)
             and b is not None and math.isfinite(a) and math.isfinite(b)]
    if len(pairs) < 3 or len({a for a, _ in pairs}) < 2 or len({b for _, b in pairs}) < 2:
        return None
    from scipy.stats import spearmanr
    rho = spearmanr([a for a, _ in pairs], [b for _, b in pairs]).statistic
    return float(rho) if math.isfinite(rho) else None


def summarise(rows: list[dict[str, Any]], spec: Spec) -> dict[str, Any]:
    """The study summary (module doc) from the rows of the current cases.

    Parameters
    ----------
    rows : list of dict
        One row per case.
    spec : Spec
        The study.
    """
    groups = []
    sens: dict[str, dict[str, Any]] = {k: {} for k in _sensitivity_params(spec)}
    for ctrl in spec.controllers:
        for cond in spec.conditions:
            g = [r for r in rows if r["controller"] == ctrl and r["condition"] == cond]
            ok = [r for r in g if r.get("status") == "ok"]
            entry = {"controller": ctrl, "condition": cond, "cases": len(g), "ok": len(ok),
                     "failed": sum(r.get("status") == "failed" for r in g),
                     "errors": sum(r.get("status") == "error" for r in g)}
            for m in SUMMARY_METRICS:
                entry[m] = _stats([r.get(m) for r in ok])
            entry["exceeds_f_tow"] = sum(bool(r.get("nlg_limit_ratio") is not None and r["nlg_limit_ratio"] > 1.0)
                                         for r in ok)
            if spec.operator_limit_N:
                entry["exceeds_operator_limit"] = sum(bool(r.get("operator_limit_ratio") is not None
                                                           and r["operator_limit_ratio"] > 1.0) for r in ok)
            groups.append(entry)
            for k in sens:
                if cond not in _sensitivity_conditions(spec, k):
                    continue
                sens[k][f"{ctrl}/{cond}"] = _spearman([r.get(k) for r in ok],
                                                      [r.get("peak_nlg_force_N") for r in ok])
    failures = [{"case_id": r["case_id"], "condition": r["condition"], "controller": r["controller"],
                 "sample": r["sample"], "point": r["point"], "status": r["status"], "error": r.get("error", "")}
                for r in rows if r.get("status") != "ok"]
    return {"study": spec.name, "spec": str(spec.path), "seed": spec.seed, "preset": spec.preset,
            "samples": spec.samples, "conditions": list(spec.conditions), "controllers": list(spec.controllers),
            "swept": spec.swept, "cases": len(rows), "ok": sum(r.get("status") == "ok" for r in rows),
            "failed": sum(r.get("status") == "failed" for r in rows),
            "errors": sum(r.get("status") == "error" for r in rows),
            "groups": groups, "spearman_peak_nlg_force": sens,
            "spearman_notes": {k: WET_ONLY_NOTE for k in sens if _wet_only(k)}, "failures": failures[:200],
            "failures_left_out": max(0, len(failures) - 200)}


def _sensitivity_params(spec: Spec) -> list[str]:
    """Swept names worth a sensitivity: all but the seeds (identifiers, not magnitudes)."""
    return [k for k in spec.swept if k not in ("seed", "runway.seed")]


WET_ONLY_NOTE = "wet cases only: the [wet] parameters act on a wet runway only"
"""Why the sensitivity to a ``wet.*`` parameter leaves the dry conditions out: there the
parameter has no effect, and any correlation is chance (a spurious sensitivity)."""


def _wet_only(name: str) -> bool:
    """Whether the swept ``name`` acts on wet conditions only (the ``wet`` group)."""
    return ALIASES.get(name, name).startswith("wet.")


def _sensitivity_conditions(spec: Spec, name: str) -> list[str]:
    """The conditions over which the sensitivity to ``name`` is computed and drawn."""
    return [c for c in spec.conditions if CONDITIONS[c].has_water or not _wet_only(name)]


def _unit(base: Params, name: str) -> str:
    """The unit of a swept name for an axis label ('' for none or a class)."""
    if name == "initial_speed":
        return "m/s"
    canon = ALIASES.get(name, name)
    for r in _describe(base):
        if r["name"] == canon:
            return "" if r.get("unit") in (None, "", "-") else str(r["unit"])
    return ""


# ------------------------------------------------------------------ plots
F_TOW_BAND_MIN = 0.005
"""Relative spread of the cases' F_TOW [-] below which the histogram draws one line
instead of a band (0.5 %: narrower than a line at the figure's resolution)."""
COLORS = {"none": "0.55", "avg-pi": "tab:blue", "avg-fuzzy": "tab:orange", "opt-fuzzy": "tab:green"}
MARKERS = {"standard": "o", "wet": "s", "class-c": "^", "patch-wet": "D", "dry-to-wet": "v"}


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, path)
    return path


def plot(out: Path, rows: list[dict[str, Any]], spec: Spec) -> list[Path]:
    """``hist_peak_nlg_force.png`` and one ``sensitivity_<param>.png`` per swept parameter.

    Parameters
    ----------
    out : Path
        The output folder.
    rows : list of dict
        One row per case (only the ``ok`` ones are drawn).
    spec : Spec
        The study.

    Returns
    -------
    list of Path
        The files written (none without a successful case).
    """
    from matplotlib.figure import Figure
    ok = [r for r in rows if r.get("status") == "ok" and r.get("peak_nlg_force_N") is not None]
    files: list[Path] = []
    if not ok:
        return files
    conds = list(spec.conditions)
    ctrls = [k for k in spec.controllers if any(r["controller"] == k for r in ok)]
    fig = Figure(figsize=(4.6 * len(conds), 2.9 * len(ctrls)))
    axes = fig.subplots(len(ctrls), len(conds), squeeze=False)
    for i, ctrl in enumerate(ctrls):
        for j, cond in enumerate(conds):
            ax = axes[i][j]
            g = [r for r in ok if r["condition"] == cond and r["controller"] == ctrl]
            x = np.array([r["peak_nlg_force_N"] for r in g], float) / 1e3
            if x.size:
                ax.hist(x, bins=min(30, max(5, int(math.sqrt(x.size)) + 1)), color=COLORS.get(ctrl, "tab:blue"),
                        alpha=0.8, label=f"n = {x.size}, median {np.median(x):.1f} kN")
                f_tow = [r["f_tow_N"] / 1e3 for r in g if r.get("f_tow_N")]
                if f_tow and min(f_tow) <= 1.3 * float(np.max(x)):
                    lo, hi = min(f_tow), max(f_tow)
                    if hi - lo > F_TOW_BAND_MIN * hi:
                        ax.axvspan(lo, hi, color="tab:red", alpha=0.15, lw=0,
                                   label=f"F_TOW {lo:.0f}-{hi:.0f} kN, the cases' masses (14 CFR 25.509)")
                    else:
                        ax.axvline(hi, color="tab:red", ls="--", lw=1, label=f"F_TOW {hi:.0f} kN (14 CFR 25.509)")
                ax.legend(fontsize=7)
            ax.set_title(f"{ctrl} / {cond}", fontsize=9)
            ax.set_xlabel("peak NLG force |Ft| [kN]")
            ax.set_ylabel("cases [-]")
    fig.suptitle(f"{spec.name}: peak NLG force across {spec.samples} sample(s) (seeds and draws)", fontsize=10)
    files.append(_save(fig, out / "hist_peak_nlg_force.png"))
    for name in _sensitivity_params(spec):
        sconds = _sensitivity_conditions(spec, name)
        if not sconds:
            continue
        cats = sorted({str(r.get(name)) for r in ok if isinstance(r.get(name), str)})
        fig = Figure(figsize=(6.4, 2.6 * len(ctrls) + 0.6))
        axes = fig.subplots(len(ctrls), 1, squeeze=False, sharex=True)[:, 0]
        for ax, ctrl in zip(axes, ctrls):
            tow_x, tow_y, top = [], [], 0.0
            for cond in sconds:
                g = [r for r in ok if r["controller"] == ctrl and r["condition"] == cond and r.get(name) is not None]
                if not g:
                    continue
                xs = [cats.index(r[name]) if cats else r[name] for r in g]
                ys = [r["peak_nlg_force_N"] / 1e3 for r in g]
                top = max(top, max(ys))
                tow_x += [x for x, r in zip(xs, g) if r.get("f_tow_N")]
                tow_y += [r["f_tow_N"] / 1e3 for r in g if r.get("f_tow_N")]
                rho = _spearman(xs, ys)
                lab = f"{cond}" + (f", Spearman ρ = {rho:+.2f}" if rho is not None else "")
                ax.scatter(xs, ys, s=14, alpha=0.7, color=COLORS.get(ctrl), marker=MARKERS.get(cond, "o"),
                           edgecolors="none" if cond == sconds[0] else "k", linewidths=0.3, label=lab)
            if tow_y and min(tow_y) <= 1.3 * top:
                ax.scatter(tow_x, tow_y, s=18, marker="_", color="tab:red", linewidths=1,
                           label="F_TOW of each case's mass (14 CFR 25.509)")
            ax.set_title(ctrl, fontsize=9)
            ax.set_ylabel("peak NLG force |Ft| [kN]")
            ax.legend(fontsize=7)
        if cats:
            axes[-1].set_xticks(range(len(cats)), cats)
        unit = _unit(spec.base, name)
        axes[-1].set_xlabel(f"{name} [{unit}]" if unit else name)
        note = f"\n({WET_ONLY_NOTE})" if _wet_only(name) else ""
        fig.suptitle(f"{spec.name}: sensitivity of the peak NLG force to {name}{note}", fontsize=10)
        files.append(_save(fig, out / f"sensitivity_{_safe(name)}.png"))
    return files


# ------------------------------------------------------------------ cluster
def _connect(client_type, address: str):
    """A client of the scheduler at ``address``, or :class:`SweepError` within
    :data:`SCHEDULER_TIMEOUT_S` + :data:`CONNECT_GRACE_S`. Dask's own timeout covers the
    TCP connection but not a server that accepts and then never answers the handshake, so
    the client is made in a thread that is given up on at that bound."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["client"] = client_type(address, timeout=f"{SCHEDULER_TIMEOUT_S}s")
        except BaseException as exc:  # handed to the caller below
            box["error"] = exc

    t = threading.Thread(target=target, name="aeotts-sweep-connect", daemon=True)
    t.start()
    t.join(SCHEDULER_TIMEOUT_S + CONNECT_GRACE_S)
    if t.is_alive():
        raise SweepError(f"no Dask scheduler at {address}: the server there accepted the connection but did not "
                         f"answer Dask's handshake within {SCHEDULER_TIMEOUT_S} s")
    exc = box.get("error")
    if exc is None:
        return box["client"]
    if isinstance(exc, ValueError):
        raise SweepError(f"bad scheduler address {address!r}: {' '.join(str(exc).split())}") from None
    if isinstance(exc, (OSError, TimeoutError)):
        raise SweepError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}") from None
    if isinstance(exc, Exception):  # something answered, not with Dask's protocol (e.g. a MemoryError)
        raise SweepError(f"no Dask scheduler at {address}: the server there does not speak Dask's protocol "
                         f"({type(exc).__name__})") from None
    raise exc


class _Cluster:
    """A Dask client on a new local cluster of processes, or on the scheduler at ``address``."""

    def __init__(self, address: str | None, jobs: int | None):
        from distributed import Client, LocalCluster
        self.cluster = None
        if address:
            self.client = _connect(Client, address)
            self.workers = len(self.client.scheduler_info().get("workers", {}))
            self.address = address
        else:
            n = jobs or 1
            with sigint_ignored():  # Ctrl-C reaches the workers too: the client stops them
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                            dashboard_address=DASHBOARD_ADDRESS, silence_logs=WORKER_LOG_LEVEL)
            self.client = Client(self.cluster)
            self.workers = n
            self.address = self.cluster.scheduler_address
        self._procs = self._worker_processes()

    def _nannies(self) -> list:
        """The local cluster's nannies (none on a remote scheduler)."""
        return list((getattr(self.cluster, "workers", None) or {}).values())

    def _worker_processes(self) -> list["psutil.Process"]:
        """The local cluster's worker processes (none on a remote scheduler), each as a
        psutil.Process, which remembers the process's start time, so that a PID reused
        after the worker's end is never signalled."""
        procs = []
        for nanny in self._nannies():
            try:
                pid = nanny.pid
                if pid:
                    procs.append(psutil.Process(pid))
            except (AttributeError, psutil.Error):  # no process (any more): nothing to stop
                continue
        return procs

    def _give_up(self) -> None:
        """Before the workers are terminated: tell each nanny not to restart its worker
        (``Nanny.close_gracefully``, "used as part of the cluster shutdown process") and
        tell distributed not to close the cluster again at exit (``shutdown_on_close``: its
        atexit hook would wait another 10 s on it, or print a traceback)."""
        if self.cluster is None:
            return
        for nanny in self._nannies():
            with contextlib.suppress(Exception):
                nanny.close_gracefully(reason="aeotts-sweep-close-timeout")
        with contextlib.suppress(Exception):
            self.cluster.shutdown_on_close = False

    def _close_all(self, box: dict[str, Any]) -> None:
        try:
            try:
                self.client.close(timeout=CLOSE_TIMEOUT_S)
            finally:
                if self.cluster is not None:
                    self.cluster.close(timeout=CLOSE_TIMEOUT_S)
        except BaseException as exc:  # reported by close(), in one line
            box["error"] = exc

    def close(self) -> None:
        """Close the client and the local cluster we started, within :data:`CLOSE_TIMEOUT_S`.

        Dask's closes run in a daemon thread that is given up on at that bound (their own
        ``timeout`` does not cover ``LoopRunner.stop``). If it is not done by then, or fails,
        every local worker process still alive is terminated (SIGTERM, then SIGKILL after
        :data:`TERMINATE_GRACE_S`) and one line on standard error says what happened; this
        never raises and never waits longer than ``CLOSE_TIMEOUT_S + 2 TERMINATE_GRACE_S``.
        """
        procs = {p.pid: p for p in self._procs}
        for p in self._worker_processes():      # a worker restarted by its nanny has a new PID
            procs.setdefault(p.pid, p)
        box: dict[str, Any] = {}
        t = threading.Thread(target=self._close_all, args=(box,), name="aeotts-sweep-close", daemon=True)
        t.start()
        try:
            t.join(CLOSE_TIMEOUT_S)
        except KeyboardInterrupt:               # a second Ctrl-C: stop waiting, leave no worker behind
            self._give_up()
            _terminate(list(procs.values()))
            raise
        if not t.is_alive() and "error" not in box:
            return
        why = (f"did not close within {CLOSE_TIMEOUT_S:g} s" if t.is_alive()
               else f"failed to close ({type(box['error']).__name__}: {' '.join(str(box['error']).split())})")
        self._give_up()
        stopped = _terminate(list(procs.values()))
        what = "the Dask client" if self.cluster is None else "the local Dask cluster"
        tail = f"; {stopped} worker process(es) terminated" if stopped else ""
        print(f"aeotts sweep: {what} {why}{tail} (the cases already stored are not affected)",
              file=sys.stderr)


def _terminate(procs: list["psutil.Process"]) -> int:
    """SIGTERM to every process of ``procs`` still running, SIGKILL to those left after
    :data:`TERMINATE_GRACE_S`; returns how many were running."""
    alive = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                p.terminate()
                alive.append(p)
        except psutil.Error:
            continue
    _, left = psutil.wait_procs(alive, timeout=TERMINATE_GRACE_S)
    for p in left:
        with contextlib.suppress(psutil.Error):
            p.kill()
    psutil.wait_procs(left, timeout=TERMINATE_GRACE_S)
    return len(alive)


# ------------------------------------------------------------------ shipped examples
def examples() -> dict[str, Path]:
    """The example specs shipped with aeotts-mj (``examples/`` of a checkout,
    ``aeotts_mj/data/examples`` of a wheel): name -> path, the name being the file's stem
    with ``-`` for ``_`` (``monte_carlo.toml`` is ``monte-carlo``)."""
    try:
        folder = data_dir("examples")
    except FileNotFoundError as exc:
        raise SweepError(str(exc)) from None
    return {f.stem.replace("_", "-"): f for f in sorted(folder.glob("*.toml"))}


def example_path(name: str) -> Path:
    """The shipped spec ``name`` (:func:`examples`); :class:`SweepError` for an unknown name.

    Parameters
    ----------
    name : str
        The example's name (``monte-carlo``, ...).
    """
    found = examples()
    if name not in found:
        close = difflib.get_close_matches(name, list(found), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SweepError(f"unknown example {name!r}{hint}; shipped examples: {', '.join(found) or 'none'}")
    return found[name]


def example_lines() -> list[str]:
    """One line per shipped example: its name and the first line of its leading comment."""
    lines = []
    for name, path in examples().items():
        first = ""
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith("#"):
                first = line.lstrip("# ").strip()
                break
        lines.append(f"{name:<14} {first}  [{path}]")
    return lines


def summary_text(obj: Mapping[str, Any]) -> str:
    """The result of :func:`run_sweep` as text: key: value lines, a table of the groups
    (controller × condition) and the rank correlations.

    Parameters
    ----------
    obj : mapping
        The summary :func:`run_sweep` returns.
    """
    rate = obj.get("cases_per_s")
    lines = [f"out: {obj['out']}",
             f"cases: {obj['cases']} (ran {obj['ran']}, skipped {obj['skipped']} already done): "
             f"{obj['ok']} ok, {obj['failed']} failed, {obj['errors']} errors",
             f"wall time: {obj['wall_time_s']:.1f} s (cluster {obj['run_time_s']:.1f} s"
             + (f", {rate:.3g} cases/s" if rate else "") + ")"
             + (f" on {obj['workers']} workers at {obj['scheduler']}" if obj.get("scheduler") else "")]
    head = ("controller", "condition", "ok/cases", "peak |Ft| median [kN]", "p95 [kN]", "> F_TOW",
            "distance median [m]")
    table = [head]
    for g in obj.get("groups", []):
        peak, dist = g["peak_nlg_force_N"], g["braking_distance_m"]
        kn = (lambda st, k: f"{st[k] / 1e3:.1f}" if st.get("n") else "-")
        table.append((g["controller"], g["condition"], f"{g['ok']}/{g['cases']}", kn(peak, "p50"), kn(peak, "p95"),
                      str(g["exceeds_f_tow"]), f"{dist['p50']:.2f}" if dist.get("n") else "-"))
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    lines += ["", *("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in table)]
    sens = obj.get("spearman_peak_nlg_force") or {}
    if sens:
        lines += ["", "Spearman rank correlation of the peak NLG force with:"]
        for name, by_group in sens.items():
            vals = ", ".join(f"{k} {v:+.2f}" if v is not None else f"{k} -" for k, v in by_group.items())
            lines.append(f"  {name}: {vals or '-'}" + (f" ({WET_ONLY_NOTE})" if _wet_only(name) else ""))
    files = obj.get("files", [])
    lines += ["", f"files: {len(files)} in {obj['out']}: " + ", ".join(Path(f).name for f in files)]
    return "\n".join(lines)


# ------------------------------------------------------------------ the study
def run_sweep(spec_path: str | os.PathLike, out: str | os.PathLike | None = None, scheduler: str | None = None,
              jobs: int | None = None, progress: bool = True, retry_failed: bool = False) -> dict[str, Any]:
    """Run the study of ``spec_path`` into ``out`` (created or resumed); return its summary.

    Parameters
    ----------
    spec_path : str or PathLike
        The study spec (TOML, module doc).
    out : str or PathLike, optional
        Output folder; default ``aeotts-out/sweeps/<study name>``. An existing folder is
        resumed: cases with a part in ``out/parts`` are not run again.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a local
        cluster of ``jobs`` worker processes with one thread each.
    jobs : int, optional
        Workers of the local cluster, at most :data:`aeotts_mj.apps.batch.MAX_JOBS` (default:
        one per usable CPU); capped at ``min(cases to run, usable CPUs)`` with a note on
        standard error; ignored with ``scheduler``.
    progress : bool
        A tqdm bar over finished cases on standard error.
    retry_failed : bool
        Run the recorded failed and error cases again.

    Returns
    -------
    dict
        ``out``, ``cases``, ``ran``, ``skipped``, ``ok``, ``failed``, ``errors``,
        ``wall_time_s``, ``run_time_s`` (the cluster part), ``cases_per_s``, ``scheduler``,
        ``workers``, ``files``, ``groups`` (the summary's per controller × condition entries).

    Raises
    ------
    SweepError
        A mistake in the spec, an unknown parameter, an unreachable scheduler or a server
        there that is not one (checked before ``out`` is created), an output folder that
        cannot be written or is claimed by another sweep (``out/.lock``), a full disk (the
        cases stored so far stay valid: run again to resume).
    """
    t_start = time.perf_counter()
    if jobs is not None:
        try:
            check_jobs(jobs)
        except ValueError as exc:
            raise SweepError(str(exc)) from None
    spec = load_spec(spec_path)
    cases = expand(spec)
    out = Path(out) if out is not None else Path("aeotts-out/sweeps") / _safe(spec.name)
    parts = out / "parts"
    cl = _Cluster(scheduler, None) if scheduler else None   # before anything is written
    rows: dict[str, dict[str, Any]] = {}
    try:
        make_output_dir(parts, SweepError, label=str(out))
        with claim_file(out / LOCK_FILE, out):
            return _sweep_into(spec, cases, out, cl, jobs, progress, retry_failed, rows, t_start)
    except ClaimError as exc:
        raise SweepError(str(exc)) from None
    except OSError as exc:  # a full disk, a folder gone read-only: the stored parts stay valid
        stored = sum(1 for c in cases if (parts / f"{c.case_id}.parquet").exists())
        what = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        raise SweepError(f"cannot write{what} in {out}: {exc.strerror or exc}; {stored} of {len(cases)} cases "
                         f"are stored in {parts}: make room and run the same command again to resume") from None
    finally:
        if cl is not None:
            cl.close()


def _sweep_into(spec: Spec, cases: list[Case], out: Path, cl: "_Cluster | None", jobs: int | None,
                progress: bool, retry_failed: bool, rows: dict[str, dict[str, Any]], t_start: float
                ) -> dict[str, Any]:
    """The body of :func:`run_sweep`, with ``out`` claimed (and ``cl`` connected if given)."""
    parts = out / "parts"
    write_atomic(out / "spec.toml", spec.path.read_bytes())
    write_atomic(out / "base_params.json", json.dumps(jsonable(as_dict(spec.base)), indent=1) + "\n")
    write_atomic(out / "cases.json", json.dumps(
        [{"case_id": c.case_id, "index": c.index, "point": c.point, "sample": c.sample, "condition": c.condition,
          "controller": c.controller, "seed": c.seed, "runway_class": c.runway_class,
          "runway_seed": c.runway_seed, "values": c.values} for c in cases], indent=1) + "\n")

    for c in cases:
        path = parts / f"{c.case_id}.parquet"
        if path.exists():
            r = _read_part(path)
            if r is not None and not (retry_failed and r.get("status") != "ok"):
                rows[c.case_id] = r
    todo = [c for c in cases if c.case_id not in rows]
    skipped = len(cases) - len(todo)
    t_run = time.perf_counter()
    workers, address = (cl.workers, cl.address) if cl is not None else (0, None)
    if todo:
        own = None
        if cl is None:
            own = cl = _Cluster(None, worker_count(jobs, len(todo), "aeotts sweep"))
            workers, address = cl.workers, cl.address
        try:
            _execute(cl.client, spec, todo, parts, rows, progress)
        finally:
            if own is not None:
                own.close()
    run_time = time.perf_counter() - t_run
    ordered = [rows[c.case_id] for c in cases]
    files = write_table(out, ordered, spec)
    summary = summarise(ordered, spec)
    summary.update(ran=len(todo), skipped=skipped, run_time_s=run_time, workers=workers, scheduler=address,
                   cases_per_s=(len(todo) / run_time if todo and run_time > 0 else None))
    files += plot(out, ordered, spec)
    files.append(out / "summary.json")
    summary["files"] = [str(f) for f in files]
    summary["wall_time_s"] = time.perf_counter() - t_start
    write_atomic(out / "summary.json", json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n")
    return {"out": str(out), "cases": len(cases), "ran": len(todo), "skipped": skipped, "ok": summary["ok"],
            "failed": summary["failed"], "errors": summary["errors"], "wall_time_s": summary["wall_time_s"],
            "run_time_s": run_time, "cases_per_s": summary["cases_per_s"], "scheduler": address,
            "workers": workers, "files": summary["files"], "groups": summary["groups"],
            "spearman_peak_nlg_force": summary["spearman_peak_nlg_force"]}


def _execute(client, spec: Spec, todo: list[Case], parts: Path, rows: dict[str, dict[str, Any]],
             progress: bool) -> None:
    from distributed import as_completed
    try:
        from distributed import KilledWorker
    except ImportError:  # older layout
        from distributed.scheduler import KilledWorker
    base = client.scatter(spec.base, broadcast=True)
    gains = design_gains(spec)
    futures = {client.submit(_task, base, c, spec.operator_limit_N, gains, key=f"aeotts-case-{c.case_id}",
                             pure=False): c
               for c in todo}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), desc=f"aeotts sweep {spec.name}", unit="case", file=sys.stderr)
    try:
        for fut in as_completed(futures):
            c = futures[fut]
            try:
                row = fut.result()
            except KilledWorker as exc:
                row = _row_head(c)
                row["status"], row["error"] = "error", f"the case killed its worker repeatedly: {_one_line(exc)}"
            except Exception as exc:
                raise SweepError(f"lost the Dask cluster while running case {c.case_id} ({_one_line(exc)}); "
                                 f"run the same command again to resume") from None
            _write_part(parts, row)
            rows[c.case_id] = row
            fut.release()
            if bar is not None:
                bar.set_postfix_str(f"{c.condition}/{c.controller} {row['status']}", refresh=False)
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
