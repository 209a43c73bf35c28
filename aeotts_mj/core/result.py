"""The result of one braking run: every signal as columns, its metrics, and its CSV.

Signals are sampled once per control period. Column names carry their unit as a
suffix (``_N``, ``_mps``, ``_m``, ``_Nm``, ``_Pa``, ``_radps``, ``_mps2``; slip ratios
are dimensionless). Per-wheel columns are prefixed ``tug_front_``, ``tug_rear_``,
``main_``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aeotts_mj.core.assessment import assess, load_spectrum, spectrum_csv_text
from aeotts_mj.core.names import JOINTS, WHEELS
from aeotts_mj.core.resources import write_atomic  # noqa: F401  (re-exported: result.write_atomic)

__all__ = [
    "WHEEL_SIGNALS", "TRAIN_SIGNALS", "COLUMNS", "MEMORY_BUDGET_BYTES",
    "preallocation_bytes", "read_csv", "Result", "make_output_dir", "jsonable",
    "record_estimate", "onboard_metrics", "MU_CHANGE_REL", "MU_CONVERGED_REL", "EXTREMA_THRESHOLD", "PAPER_EXTREMA", "force_extrema", "estimator_metrics",
]

WHEEL_SIGNALS = ("slip", "slip_target", "normal_load_N", "braking_force_N", "brake_torque_Nm",
                 "omega_radps", "omega_meas_radps", "bristle_m", "surface_scale")
"""Per-wheel signals (column ``<wheel>_<signal>``). ``surface_scale`` [-] is the surface
friction scale held over the control period that ends at the row (row 0: the first
period's), at the wheel's x (``laws/surface.py``: 1 dry, the wet film's, a patch's)."""
TRAIN_SIGNALS = ("time_s", "ft_N", "ft_est_N", "fgf_N", "puhs_front_N", "puhs_rear_N", "puhs_base_N",
                 "tug_speed_mps", "aircraft_speed_mps", "tug_speed_est_mps", "aircraft_speed_est_mps",
                 "tug_x_m", "aircraft_x_m", "tug_x_est_m", "aircraft_x_est_m",
                 "tug_accel_meas_mps2", "aircraft_accel_meas_mps2",
                 "tug_z_m", "tug_pitch_rad", "aircraft_z_m", "aircraft_pitch_rad", "nlg_strut_m", "mlg_strut_m",
                 "brake_pressure_front_Pa", "brake_pressure_rear_Pa", "required_force_N",
                 "ft_est_valid", "tug_front_load_est_N", "tug_rear_load_est_N", "tug_front_scale_est",
                 "tug_rear_scale_est", "friction_excited", "tug_front_mu_peak", "tug_front_mu_peak_est",
                 "tug_rear_mu_peak", "tug_rear_mu_peak_est")
COLUMNS = (TRAIN_SIGNALS + tuple(f"{w}_{s}" for w in WHEELS for s in WHEEL_SIGNALS)
           + tuple(f"qpos_{j}" for j in JOINTS))
"""Every column of a Result. ``qpos_<joint>`` is the MuJoCo joint coordinate (m or rad),
enough to rebuild every body pose with ``mj_kinematics`` (record.py does)."""


MEMORY_BUDGET_BYTES = 2 * 1024 ** 3
"""Largest memory a run's result arrays may take [bytes] (2 GiB): ``loop.simulation.Simulation.run``
preallocates every column for the whole duration cap (one row per control period), and the
:class:`Result` keeps a copy of the rows used, so a run needs up to
:func:`preallocation_bytes`; ``aeotts run`` refuses a larger one before simulating (e.g.
``sim.timestep = 1e-5`` with ``--duration 3600``: 29 GiB)."""


def preallocation_bytes(duration_s: float, control_period_s: float) -> int:
    """Peak memory of a run's result arrays [bytes]: ``2 × (rows) × len(COLUMNS) × 8``, the
    preallocated float64 columns of ``ceil(duration/period) + 1`` rows and the Result's copy
    (the same row count as ``loop.simulation.Simulation.run``).

    Parameters
    ----------
    duration_s : float
        Cap on simulated time [s].
    control_period_s : float
        Control period, one result row each [s].
    """
    rows = int(math.ceil(duration_s / control_period_s - 1e-9)) + 1
    return 2 * rows * len(COLUMNS) * 8


def _provenance_lines(provenance: dict[str, Any] | None) -> str:
    """``provenance`` as ``# key: value`` comment lines (strings as they are, other values as
    JSON: ``null``, numbers, lists), the head of every CSV ``aeotts run`` writes; read the
    CSV with ``comment="#"`` (pandas ``read_csv``, numpy ``genfromtxt``)."""
    if not provenance:
        return ""
    lines = []
    for k, v in provenance.items():
        text = v if isinstance(v, str) else json.dumps(jsonable(v))
        lines.append(f"# {k}: {' '.join(str(text).split())}\n")
    return "".join(lines)


def read_csv(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The columns and the head of a CSV written by :meth:`Result.write_csv` or
    :meth:`Result.write_spectrum_csv`.

    Parameters
    ----------
    path : str or path
        The CSV file.

    Returns
    -------
    columns : dict of numpy.ndarray
        One float64 array per header name.
    head : dict of str
        The leading ``# key: value`` lines (the provenance, and ``PARTIAL RESULT`` of a
        failed run), values as written (``null``, numbers and lists as JSON text).

    Other readers skip the head with ``comment="#"`` (pandas ``read_csv``); numpy's
    ``genfromtxt(..., names=True)`` takes its first line for the names even if it is a
    comment, so give it ``skip_header=len(head)``.
    """
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    head: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].startswith("#"):
        key, _, value = lines[i][1:].strip().partition(": ")
        head[key] = value
        i += 1
    if i >= len(lines):
        return {}, head
    names = lines[i].split(",")
    body = lines[i + 1:]
    data = (np.loadtxt(body, delimiter=",", ndmin=2, dtype=np.float64) if body
            else np.zeros((0, len(names))))
    return {n: data[:, j].copy() for j, n in enumerate(names)}, head


@dataclass
class Result:
    """Columns of one run plus its description and metrics.

    Parameters
    ----------
    condition : str
        Braking condition of the run (``standard``, ``wet``, ``class-c``).
    controller : str
        Controller label of the run.
    seed : int
        Seed of the run's sensor noise.
    columns : dict of str to numpy.ndarray
        One array per column of :data:`COLUMNS` (those present), one row per control period.
    brake_onset_s : float
        Simulated time the pilot starts braking [s]; the metrics' window starts there.
    stopped : bool
        Whether the aircraft stopped (else the duration cap or a failure ended the run).
    partial : bool
        The run failed and the columns hold its samples up to the failure.
    failure : str
        The failure's message ('' if none).
    wall_time_s : float
        Wall-clock time of the run [s].
    meta : dict
        Model facts the metrics need (``aircraft_weight_N``, ``nlg_operator_limit_N``, ...).
    provenance : dict
        What produced the run (``aeotts run`` fills it): the CSVs' ``# key: value`` head.
    """

    condition: str
    controller: str
    seed: int
    columns: dict[str, np.ndarray]
    brake_onset_s: float
    stopped: bool
    partial: bool = False
    failure: str = ""
    wall_time_s: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    """What produced the run (``aeotts run`` fills it): the CSVs' ``# key: value`` head."""

    def __len__(self) -> int:
        return len(self.columns["time_s"])

    def window(self) -> np.ndarray:
        """Boolean mask of the samples from brake onset to stop."""
        t = self.columns["time_s"]
        return t >= self.brake_onset_s - 1e-12

    def metrics(self) -> dict[str, Any]:
        """The metrics of ``aeotts run --json`` (docs/cli.md) (SI units as the suffix says).

        A run that did not stop (``stopped`` false: the duration cap, or a failure) has
        ``braking_distance_m`` and ``stop_time_s`` None, ``distance_since_onset_m`` and
        ``time_since_onset_s`` instead, and ``incomplete_reason``."""
        c = self.columns
        wmask = self.window()
        t = c["time_s"]
        ft = c["ft_N"][wmask]
        out: dict[str, Any] = {"condition": self.condition, "controller": self.controller, "seed": self.seed}
        if ft.size:
            out["peak_nlg_force_N"] = float(np.max(np.abs(ft)))
            out["rms_nlg_force_N"] = float(np.sqrt(np.mean(ft ** 2)))
            x2 = c["aircraft_x_m"][wmask]
            out["braking_distance_m"] = float(x2[-1] - x2[0])
            out["stop_time_s"] = float(t[wmask][-1] - t[wmask][0])
            # the share of the braking window a tug wheel spends off the runway (F_N = 0):
            # on a rough runway the lightly loaded rear wheel hops, and a wheel in the air brakes nothing
            for w in ("tug_front", "tug_rear"):
                key = f"{w}_normal_load_N"
                if key in c:
                    out[f"{w}_airborne_pct"] = float(100.0 * np.mean(c[key][wmask] <= 0.0))
        else:
            out.update(peak_nlg_force_N=math.nan, rms_nlg_force_N=math.nan, braking_distance_m=math.nan,
                       stop_time_s=math.nan)
        out["stopped"] = bool(self.stopped)
        if not self.stopped:
            # the aircraft did not stop: there is no braking distance or stop time (None, not
            # a number: null in JSON), only how far it went before the cap or the failure
            if ft.size:
                out["distance_since_onset_m"] = out["braking_distance_m"]
                out["time_since_onset_s"] = out["stop_time_s"]
            out["braking_distance_m"] = None
            out["stop_time_s"] = None
            out["incomplete_reason"] = self.incomplete_reason()
        if ft.size and "aircraft_weight_N" in self.meta:
            limit = self.meta.get("nlg_operator_limit_N") or None
            a = assess(t[wmask], ft, self.meta["aircraft_weight_N"], limit)
            out["nlg_limit_ratio"] = a["nlg_limit_ratio"]
            out["f_tow_N"] = a["f_tow_N"]
            out["nlg_cycle_count"] = a["nlg_cycle_count"]
            if limit:
                out["operator_limit_ratio"] = a["operator_limit_ratio"]
        out.update(estimator_metrics(c, wmask))
        out["sensing_model"] = self.meta.get("sensing_model", "oracle")
        if out["sensing_model"] == "onboard":
            out.update(onboard_metrics(c, wmask, float(self.meta.get("friction_min_speed_mps", 0.0))))
            onset_known = self.meta.get("onset_known_s")
            out["onset_detect_delay_s"] = (onset_known - self.brake_onset_s) if onset_known is not None else None
        sim_t = float(t[-1]) if t.size else 0.0
        out["sim_time_s"] = sim_t
        out["wall_time_s"] = float(self.wall_time_s)
        out["realtime_factor"] = float(sim_t / self.wall_time_s) if self.wall_time_s > 0 else math.nan
        out["partial"] = bool(self.partial)
        if self.failure:
            out["failure"] = self.failure
        return out

    def incomplete_reason(self) -> str:
        """Why a run that did not stop ended ('' if it stopped)."""
        if self.stopped:
            return ""
        if self.failure:
            return f"the simulation failed: {self.failure}"
        t, v = self.columns["time_s"], self.columns["aircraft_speed_mps"]
        if not t.size:
            return "no samples"
        return (f"the duration cap ({float(t[-1]):.6g} s) was reached before the aircraft stopped "
                f"(aircraft speed {float(v[-1]):.3g} m/s)")

    # ------------------------------------------------------------------ CSV
    def to_csv_text(self) -> str:
        """The CSV: ``# PARTIAL RESULT`` (a failed run), the :attr:`provenance` lines, the
        header row and one row per sample."""
        buf = io.StringIO()
        if self.partial:
            buf.write(f"# PARTIAL RESULT: {self.failure}\n")
        buf.write(_provenance_lines(self.provenance))
        wr = csv.writer(buf, lineterminator="\n")
        names = [n for n in COLUMNS if n in self.columns]
        wr.writerow(names)
        cols = [self.columns[n] for n in names]
        for i in range(len(self)):
            wr.writerow([_fmt(col[i]) for col in cols])
        return buf.getvalue()

    def load_spectrum(self) -> list[tuple[float, float, float]]:
        """Rainflow spectrum (range N, mean N, count) of the NLG force from onset to stop."""
        ft = self.columns["ft_N"][self.window()]
        ft = ft[np.isfinite(ft)]
        return load_spectrum(ft) if ft.size >= 3 else []

    def write_spectrum_csv(self, path: str | Path) -> Path:
        """The load spectrum as its own CSV (its rows are cycles, not time samples).

        Parameters
        ----------
        path : str or path
            The CSV file, written atomically.

        Returns
        -------
        Path
            ``path``.
        """
        path = Path(path)
        write_atomic(path, _provenance_lines(self.provenance) + spectrum_csv_text(self.load_spectrum()))
        return path

    def write_csv(self, path: str | Path) -> Path:
        """Write the CSV atomically (temporary file, then rename). A partial run's file
        starts with a ``# PARTIAL RESULT`` line and is named ``*.partial.csv``; writing a
        complete ``NAME.csv`` removes a stale ``NAME.partial.csv`` of an earlier run.

        Parameters
        ----------
        path : str or path
            The CSV file (``.partial.csv`` replaces ``.csv`` for a partial run).

        Returns
        -------
        Path
            The file written (the ``.partial.csv`` name for a partial run).
        """
        path = Path(path)
        if self.partial and not path.name.endswith(".partial.csv"):
            path = path.with_name(path.stem + ".partial.csv")
        write_atomic(path, self.to_csv_text())
        stale = path.with_name(path.name[: -len(".csv")] + ".partial.csv") if path.name.endswith(".csv") else None
        if not self.partial and stale is not None and stale.exists():
            stale.unlink()  # a complete result replaces an earlier failed run's partial file
        return path


def _fmt(v) -> str:
    return repr(float(v))


def make_output_dir(path: str | Path, error: type[Exception], label: str | None = None) -> Path:
    """Create the folder ``path`` (and its parents) and check that it is writable.

    Parameters
    ----------
    path : str or path
        The output folder.
    error : type of Exception
        Raised with a one-line message if the folder cannot be created or is not writable.
    label : str, optional
        How the message names the folder (default: the path).

    Returns
    -------
    Path
        ``path``.
    """
    p = Path(path)
    name = label if label is not None else str(p)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise error(f"cannot create output folder {name}: {exc.strerror or exc}") from None
    if not os.access(p, os.W_OK):
        raise error(f"output folder {name} is not writable")
    return p


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars as Python numbers, paths as strings, tuples as lists and
    non-finite floats as None (JSON has no NaN): what every ``--json`` and results file
    writes.

    Parameters
    ----------
    x : object
        A value, or a dict, list or tuple of them (converted recursively).
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Path):
        return str(x)
    return x


def record_estimate(c: dict[str, np.ndarray], k: int, est) -> None:
    """Write the estimate ``est`` (or its absence) into row ``k`` of the columns ``c``.

    Parameters
    ----------
    c : dict of str to numpy.ndarray
        The run's preallocated columns (changed in place).
    k : int
        Row index.
    est : Estimate or None
        The estimator's output at this row; None marks the row ``ft_est_valid = 0``.
    """
    if est is not None:
        c["ft_est_N"][k] = est.Ft
        c["tug_speed_est_mps"][k] = est.v1
        c["aircraft_speed_est_mps"][k] = est.v2
        c["tug_x_est_m"][k] = est.x1
        c["aircraft_x_est_m"][k] = est.x2
        c["ft_est_valid"][k] = 1.0
        if getattr(est, "N1", None) is not None:      # the onboard estimates of the loads and the surface
            c["tug_front_load_est_N"][k] = est.N1
            c["tug_rear_load_est_N"][k] = est.N2
        if getattr(est, "s1", None) is not None:
            c["tug_front_scale_est"][k] = est.s1
            c["tug_rear_scale_est"][k] = est.s2
            c["friction_excited"][k] = 1.0 if est.s_excited else 0.0
    else:
        c["ft_est_valid"][k] = 0.0


EXTREMA_THRESHOLD = 0.1
"""Extrema of the true NLG force counted by ``est_extrema_error_pct_of_peak``: those above
this fraction of the peak |Ft| (the command contract, docs/cli.md)."""

PAPER_EXTREMA = 3
"""The paper (§4.1) reports the estimator's error at the three force extrema near 0.2, 1.1
and 2.2 s: ``est_peak_force_error_pct`` is the worst relative error at the three largest
extrema (the contract's decision of 2026-12-17)."""


def force_extrema(ft: np.ndarray, threshold_frac: float = EXTREMA_THRESHOLD) -> np.ndarray:
    """Indices of the local extrema of ``ft`` whose magnitude exceeds ``threshold_frac``
    of the peak |ft|.

    Parameters
    ----------
    ft : numpy.ndarray
        Force history [N].
    threshold_frac : float
        Smallest magnitude counted, as a fraction of the peak |ft| [-].
    """
    if ft.size < 3:
        return np.zeros(0, dtype=int)
    peak = np.max(np.abs(ft))
    d = np.diff(ft)
    idx = np.where((d[:-1] > 0) & (d[1:] <= 0) | (d[:-1] < 0) & (d[1:] >= 0))[0] + 1
    return idx[np.abs(ft[idx]) > threshold_frac * peak]


def estimator_metrics(c: dict[str, np.ndarray], wmask: np.ndarray) -> dict[str, float]:
    r"""Estimator accuracy over the braking window (empty if no estimate was made).

    With :math:`F_t` the true and :math:`\hat F_t` the estimated NLG force, :math:`E` the
    local extrema of :math:`F_t` above :data:`EXTREMA_THRESHOLD` of the peak and
    :math:`E_3 ⊆ E` the :data:`PAPER_EXTREMA` largest of them by magnitude:

    * ``est_peak_force_error_pct`` (the paper's §4.1 measure):
      :math:`\max_{k∈E_3} |\hat F_t − F_t|_k / |F_t|_k · 100`;
    * ``est_extrema_error_pct_of_peak``: :math:`\max_{k∈E} |\hat F_t − F_t|_k /
      \max|F_t| · 100` (every extremum, bounded where the extrema are small);
    * ``est_extrema_abs_error_N``: :math:`\max_{k∈E} |\hat F_t − F_t|_k`;

    NaN where the true force has no extremum. Also the force, speed and distance errors.

    Parameters
    ----------
    c : dict of str to numpy.ndarray
        The run's columns (``ft_N``, ``ft_est_N``, ``ft_est_valid``, speeds and positions).
    wmask : numpy.ndarray of bool
        The braking window (:meth:`Result.window`).
    """
    if "ft_est_valid" not in c or not np.any(c["ft_est_valid"][wmask] > 0):
        return {}
    ft, fe = c["ft_N"][wmask], c["ft_est_N"][wmask]
    idx = force_extrema(ft)
    if idx.size:
        err = np.abs(fe[idx] - ft[idx])
        top = idx[np.argsort(-np.abs(ft[idx]), kind="stable")[:PAPER_EXTREMA]]
        worst_top = float(np.max(np.abs(fe[top] - ft[top]) / np.abs(ft[top]) * 100.0))
        worst_abs = float(np.max(err))
        of_peak = 100.0 * worst_abs / float(np.max(np.abs(ft)))
    else:
        worst_top = worst_abs = of_peak = math.nan
    v_err = np.concatenate([c["tug_speed_est_mps"][wmask] - c["tug_speed_mps"][wmask],
                            c["aircraft_speed_est_mps"][wmask] - c["aircraft_speed_mps"][wmask]])
    x2 = c["aircraft_x_m"][wmask]
    x2e = c["aircraft_x_est_m"][wmask]
    return {
        "est_peak_force_error_pct": worst_top,
        "est_extrema_error_pct_of_peak": of_peak,
        "est_extrema_abs_error_N": worst_abs,
        "est_force_rmse_N": float(np.sqrt(np.mean((fe - ft) ** 2))),
        "est_speed_rmse_mps": float(np.sqrt(np.mean(v_err ** 2))),
        "est_distance_error_m": float(abs((x2e[-1] - x2e[0]) - (x2[-1] - x2[0]))),
    }


MU_CHANGE_REL = 0.05
"""A change of the plant's peak friction between two samples larger than this fraction
starts a convergence measurement (``mu_convergence_time_s``): a patch edge or the wet
film's onset, not the slow drift of μ* with the speed (< 0.1 % per sample)."""

MU_CONVERGED_REL = 0.10
"""The estimate has converged when it is within this fraction of the plant's peak friction
(issue 18's target: 10 %)."""


def onboard_metrics(c: dict[str, np.ndarray], wmask: np.ndarray, min_speed: float = 0.0) -> dict[str, Any]:
    """The measures of the onboard estimates over the braking window (``aeotts run --json``).

    * ``load_est_rmse_N``: per tug axle, the RMS of the estimated minus the plant's normal
      load [N];
    * ``mu_est_error_pct``: the RMS of the relative error of the estimated peak friction μ*
      of both tug tyres, over the samples after the friction estimate's first excitation
      [%] (None if it never was excited: it then stayed on its prior);
    * ``mu_excited_pct``: the share of the window's samples in which it was excited [%];
    * ``mu_convergence_time_s``: after each change of the plant's μ* under a tug tyre by
      more than :data:`MU_CHANGE_REL` in the window while the tug is at least ``min_speed``
      fast, the time until the estimate is within :data:`MU_CONVERGED_REL` of it (None: not
      within the window). Slower, the friction estimator makes no update and μ* moves with
      the speed itself (the last samples of a stop).

    Parameters
    ----------
    c : dict of str to numpy.ndarray
        The run's columns.
    wmask : numpy.ndarray of bool
        The braking window (:meth:`Result.window`).
    min_speed : float, optional
        Tug speed below which a change of μ* is not counted [m/s]; a run passes the friction
        estimator's ``min_speed`` (``FrictionEstimatorParams``). Default 0: every change.

    Returns
    -------
    dict
        The measures above.
    """
    out: dict[str, Any] = {}
    rmse = {}
    for w in ("tug_front", "tug_rear"):
        est, true = c[f"{w}_load_est_N"][wmask], c[f"{w}_normal_load_N"][wmask]
        ok = np.isfinite(est)
        rmse[w] = float(np.sqrt(np.mean((est[ok] - true[ok]) ** 2))) if ok.any() else None
    out["load_est_rmse_N"] = rmse
    t = c["time_s"][wmask]
    exc = c["friction_excited"][wmask] == 1.0
    out["mu_excited_pct"] = float(100.0 * np.mean(exc)) if exc.size else 0.0
    errs = []
    conv = []
    after = np.cumsum(exc) > 0
    fast = c["tug_speed_mps"][wmask] >= min_speed
    for w in ("tug_front", "tug_rear"):
        mu, mu_e = c[f"{w}_mu_peak"][wmask], c[f"{w}_mu_peak_est"][wmask]
        rel = mu_e / mu - 1.0
        ok = after & np.isfinite(rel)
        errs.append(rel[ok])
        jumps = np.flatnonzero((np.abs(np.diff(mu) / mu[:-1]) > MU_CHANGE_REL) & fast[1:]) + 1
        for j in jumps:
            within = np.flatnonzero(np.abs(rel[j:]) <= MU_CONVERGED_REL)
            conv.append({"wheel": w, "change_t_s": float(t[j]),
                         "time_s": float(t[j + within[0]] - t[j]) if within.size else None})
    e = np.concatenate(errs)
    out["mu_est_error_pct"] = float(100.0 * np.sqrt(np.mean(e ** 2))) if e.size else None
    out["mu_convergence_time_s"] = conv
    return out

