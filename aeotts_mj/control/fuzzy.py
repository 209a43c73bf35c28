"""The fuzzy rule base of the fuzzy-PID slip controller and its fast evaluation.

The slip controller of each tug wheel (paper §3.2, docs/model.md §6.5) is a PID on the
slip error e = λ* − λ whose gains are adapted on-line,

    Kp = Kp0 + ΔKp·qp,    Ki = Ki0 + ΔKi·qi,    Kd = Kd0 + ΔKd·qd,

with (ΔKp, ΔKi, ΔKd) the output of the Mamdani fuzzy system defined here. Its two
inputs are e and ec = de/dt, each already normalised by the controller's scale
factors to the universe [−3, 3]; its three outputs lie on [−3, 3] too. The scale
factors, base gains and the q factors belong to ``control.py``.

Fuzzy system
------------
Every variable (inputs ``e``, ``ec``; outputs ``dkp``, ``dki``, ``dkd``) has the seven
sets NB, NM, NS, ZO, PS, PM, PB with peaks at −3, −2, …, 3 (one unit apart):

- NM … PM are symmetric triangles of half-width 1, ``trimf(c − 1, c, c + 1)``;
- NB and PB are shoulders, ``trapmf(−4, −4, −3, −2)`` and ``trapmf(2, 3, 4, 4)``:
  membership 1 at the edge of the universe (and beyond it, where clipped inputs
  land), falling linearly to 0 at the neighbouring peak. On the universe they are
  right triangles.

The sets form a uniform (Ruspini) partition: at every point of the universe the
memberships sum to 1 and at most two are non-zero, so at every (e, ec) at most four
rules fire, and at a point where e and ec both sit on set peaks exactly one rule
fires with strength 1. Inference is skfuzzy's Mamdani default: AND = min, implication
= min (clipping), accumulation = max, centroid defuzzification. The centroid of a
shoulder on the universe is ±(3 − 1/3) = ±8/3, so the outputs span [−8/3, 8/3],
not the whole [−3, 3].

The rule base is 49 rules, one per (e, ec) cell, each with the three consequents
(ΔKp, ΔKi, ΔKd). Because the three tables share the same antecedent grid and the
firing strength of a rule depends on its antecedent only, this is identical to three
49-rule systems (one per output) but evaluates each firing strength once, which
makes skfuzzy's ``compute()`` three times cheaper in the rule stage.

Rule tables
-----------
The three tables are the classic tables of fuzzy self-tuning PID control as printed
in Liu Jinkun, *Advanced PID Control and MATLAB Simulation* (先进PID控制MATLAB仿真,
Publishing House of Electronics Industry), section on fuzzy self-tuning PID
(模糊自适应整定PID控制), and reproduced in much of the fuzzy-PID literature. Rows are
e, columns ec, both NB … PB. One cell differs between copies: ΔKd(e = PM, ec = NM)
is NS in the printed table and in most reproductions, PS in a copy of the book's
MATLAB rule list (``rulelist`` row "6 2 4 4 5"); we follow the printed table.

The textbook's tuning principles behind the tables:

1. |e| large: a larger Kp for a fast response, a small Kd to avoid the derivative
   kick of a sudden error, and a small Ki (zero) to avoid integral windup and a
   large overshoot;
2. |e| and |ec| medium: a smaller Kp to limit the overshoot, Ki and Kd moderate
   (Kd has the largest effect on the response here);
3. |e| small: larger Kp and Ki for good steady-state accuracy; Kd chosen against
   oscillation about the set-point: larger when |ec| is small, smaller when |ec|
   is large (medium on the whole).

What the printed tables actually are (read them below, and see the tests): they are
signed tables, not functions of |e| and |ec|. ΔKp is non-increasing in e and in ec
(roughly −(e + ec)/2 in set steps), so it is largest where e and ec are both
negative (the output above the set-point and moving further away, with e = r − y)
and most negative where both are positive; ΔKi is non-decreasing in e and ec
(roughly +(e + ec)/2); ΔKd is negative for e ≤ ZO, zero on the whole row e = PS and
positive for e ≥ PM, largest in magnitude at the large-|ec| corners. None of them
has an exact symmetry: ΔKi is centrally antisymmetric, ΔKi(−e, −ec) = −ΔKi(e, ec),
except in the pair of cells (NS, PB)/(PS, NB); ΔKp is centrally antisymmetric except
in the four pairs (NB, PS)/(PB, NS), (NM, NM)/(PM, PM), (NM, ZO)/(PM, ZO),
(NS, NS)/(PS, PS); ΔKd has rows ZO and PS symmetric in ec, so
ΔKd(e, −ec) = ΔKd(e, ec) for 0 ≤ e ≤ 1.

Sign convention: the book's plant has a positive gain (u up → y up) and e = r − y.
The slip loop has the same structure (brake pressure up → slip λ up, e = λ* − λ), so
the tables apply as printed.

Fast evaluation
---------------
One scalar ``compute()`` of skfuzzy costs tens of milliseconds (docs/stack.md: ~100 ms),
far too slow for a 100 Hz loop on four wheels. :class:`FuzzySurface` holds the three
outputs computed by skfuzzy itself (array inputs, one ``compute()``) on a uniform
``n × n`` grid over [−3, 3]² and interpolates them bilinearly with plain Python
floats (about a microsecond a call). The grid is aligned with the set peaks and the
midpoints between them (h = 1/20), where the surface has its axis-parallel kinks; the
remaining interpolation error comes from the kinks along the diagonals of each cell
(where μ_e = μ_ec switches the min of a rule) and from the curvature. The grid is
cached on disk and in-process (:func:`get_surface`).

Although the ΔKp and ΔKi tables are monotone, the min–max–centroid surface is not
exactly so: ΔKp rises by up to 0.028 between neighbouring nodes in places (e.g. near
e = 2.5, ec = −1.7), a known property of Mamdani centroid inference, not an error.

Measured here (``python -m aeotts_mj.control.fuzzy``): building the control system ~1 s; one
direct scalar ``compute()`` ~90 ms; the 121 × 121 grid ~9 s (once per machine, then
~20 ms to load from disk); one surface call ~1 µs.

Thread safety: skfuzzy keeps simulation state on the shared control system, so
:func:`skfuzzy_compute` must not run in two threads at once; a :class:`FuzzySurface`
is read-only and safe to share.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import random
import tempfile
import time
import timeit
import warnings
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from aeotts_mj.core.lazy import LazyModule

__all__ = [
    "LABELS", "INPUTS", "OUTPUTS", "UNIVERSE_MIN", "UNIVERSE_MAX", "SET_SPACING", "MEMBERSHIP",
    "SET_CENTROIDS", "DKP_TABLE", "DKI_TABLE", "DKD_TABLE", "RULE_TABLES", "GRID_POINTS",
    "CACHE_DIR_ENV", "NO_CACHE_ENV", "table_set", "build_control_system", "skfuzzy_compute",
    "skfuzzy_compute_array", "FuzzySurface", "build_surface", "cache_key", "default_cache_dir",
    "cache_path", "load_or_build_surface", "get_surface", "measure",
]

skfuzzy = LazyModule("skfuzzy")
ctrl = LazyModule("skfuzzy.control")

# --------------------------------------------------------------------- variables
LABELS: tuple[str, ...] = ("NB", "NM", "NS", "ZO", "PS", "PM", "PB")
"""The seven linguistic sets of every variable, negative big … positive big."""

INPUTS: tuple[str, str] = ("e", "ec")
"""Antecedent labels: slip error and its rate, both normalised (docs/model.md §6.5)."""

OUTPUTS: tuple[str, str, str] = ("dkp", "dki", "dkd")
"""Consequent labels: ΔKp, ΔKi, ΔKd, in the order every function returns them."""

UNIVERSE_MIN = -3.0
"""Lower end of every universe (the brief: inputs and outputs on [−3, 3])."""

UNIVERSE_MAX = 3.0
"""Upper end of every universe."""

SET_SPACING = 1.0
"""Distance between neighbouring set peaks: seven sets evenly over [−3, 3]."""

SHOULDER_OUTER = UNIVERSE_MAX + SET_SPACING
"""Outer corner of the NB/PB shoulder trapezoids (4): outside the universe, so the
shoulder is flat at 1 up to the universe edge; its value only documents the shape."""

INPUT_UNIVERSE_POINTS = 61
"""Samples of the e and ec universes (step 0.1). Every breakpoint of the input sets
is a sample, so skfuzzy's linear ``interp_membership`` reproduces the triangles
exactly; a finer universe changes nothing."""

OUTPUT_UNIVERSE_POINTS = 121
"""Samples of the output universes (step 0.05). skfuzzy's centroid integrates the
sampled aggregate exactly as piecewise-linear and inserts the clip points, but not
the crossings of one clipped set with another's flank; at 121 points the centroid is
within 1.1e-3 of the 6001-point value (measured), below the interpolation error of
the surface, and finer than MATLAB's default 101-point defuzzification of the
textbook's example. 601 points (4.5e-5) would double the grid build time."""

DEFUZZIFY_METHOD = "centroid"
"""Defuzzification (the textbook's choice and skfuzzy's default)."""


def _membership_parameters() -> dict[str, tuple[str, tuple[float, ...]]]:
    params: dict[str, tuple[str, tuple[float, ...]]] = {}
    for k, label in enumerate(LABELS):
        peak = UNIVERSE_MIN + k * SET_SPACING
        if k == 0:
            params[label] = ("trapmf", (-SHOULDER_OUTER, -SHOULDER_OUTER, peak, peak + SET_SPACING))
        elif k == len(LABELS) - 1:
            params[label] = ("trapmf", (peak - SET_SPACING, peak, SHOULDER_OUTER, SHOULDER_OUTER))
        else:
            params[label] = ("trimf", (peak - SET_SPACING, peak, peak + SET_SPACING))
    return params


MEMBERSHIP: Mapping[str, tuple[str, tuple[float, ...]]] = _membership_parameters()
"""Shape of each set, the same for all five variables: label -> (skfuzzy function,
parameters). NB = trapmf(−4, −4, −3, −2), NM = trimf(−3, −2, −1), …,
PB = trapmf(2, 3, 4, 4)."""

SET_CENTROIDS: Mapping[str, float] = {
    label: (UNIVERSE_MIN + k * SET_SPACING if 0 < k < len(LABELS) - 1
            else math.copysign(UNIVERSE_MAX - SET_SPACING / 3.0, k - len(LABELS) // 2))
    for k, label in enumerate(LABELS)}
"""Centroid of each whole output set on the universe: the peak for the triangles,
±(3 − 1/3) for the shoulders (a right triangle's centroid lies a third of its base
from the right angle). The output where exactly one rule fires."""

# ------------------------------------------------------------------ rule tables
# Rows: e = NB … PB (top to bottom); columns: ec = NB … PB (left to right).
# Source: Liu Jinkun, Advanced PID Control and MATLAB Simulation, fuzzy self-tuning
# PID (see the module docstring).
DKP_TABLE: tuple[tuple[str, ...], ...] = (
    # ec: NB    NM    NS    ZO    PS    PM    PB         e
    ("PB", "PB", "PM", "PM", "PS", "ZO", "ZO"),  # NB
    ("PB", "PB", "PM", "PS", "PS", "ZO", "NS"),  # NM
    ("PM", "PM", "PM", "PS", "ZO", "NS", "NS"),  # NS
    ("PM", "PM", "PS", "ZO", "NS", "NM", "NM"),  # ZO
    ("PS", "PS", "ZO", "NS", "NS", "NM", "NM"),  # PS
    ("PS", "ZO", "NS", "NM", "NM", "NM", "NB"),  # PM
    ("ZO", "ZO", "NM", "NM", "NM", "NB", "NB"),  # PB
)
"""ΔKp rule table (Liu Jinkun, fuzzy self-tuning PID): ``DKP_TABLE[i][j]`` is the
consequent set for e = LABELS[i], ec = LABELS[j]."""

DKI_TABLE: tuple[tuple[str, ...], ...] = (
    # ec: NB    NM    NS    ZO    PS    PM    PB         e
    ("NB", "NB", "NM", "NM", "NS", "ZO", "ZO"),  # NB
    ("NB", "NB", "NM", "NS", "NS", "ZO", "ZO"),  # NM
    ("NB", "NM", "NS", "NS", "ZO", "PS", "PS"),  # NS
    ("NM", "NM", "NS", "ZO", "PS", "PM", "PM"),  # ZO
    ("NM", "NS", "ZO", "PS", "PS", "PM", "PB"),  # PS
    ("ZO", "ZO", "PS", "PS", "PM", "PB", "PB"),  # PM
    ("ZO", "ZO", "PS", "PM", "PM", "PB", "PB"),  # PB
)
"""ΔKi rule table (Liu Jinkun, fuzzy self-tuning PID), indexed like :data:`DKP_TABLE`."""

DKD_TABLE: tuple[tuple[str, ...], ...] = (
    # ec: NB    NM    NS    ZO    PS    PM    PB         e
    ("PS", "NS", "NB", "NB", "NB", "NM", "PS"),  # NB
    ("PS", "NS", "NB", "NM", "NM", "NS", "ZO"),  # NM
    ("ZO", "NS", "NM", "NM", "NS", "NS", "ZO"),  # NS
    ("ZO", "NS", "NS", "NS", "NS", "NS", "ZO"),  # ZO
    ("ZO", "ZO", "ZO", "ZO", "ZO", "ZO", "ZO"),  # PS
    ("PB", "NS", "PS", "PS", "PS", "PS", "PB"),  # PM  (NS at ec = NM: printed table)
    ("PB", "PM", "PM", "PM", "PS", "PS", "PB"),  # PB
)
"""ΔKd rule table (Liu Jinkun, fuzzy self-tuning PID), indexed like :data:`DKP_TABLE`."""

RULE_TABLES: Mapping[str, tuple[tuple[str, ...], ...]] = {
    "dkp": DKP_TABLE, "dki": DKI_TABLE, "dkd": DKD_TABLE}
"""The three tables by output label."""

# ----------------------------------------------------------- surface and cache
GRID_POINTS = 121
"""Default nodes per axis of :class:`FuzzySurface` (h = 0.05, aligned with the set
peaks and their midpoints). Measured against skfuzzy at 20 000 random points
(ΔKp / ΔKi / ΔKd, outputs spanning ±8/3):

====  =======  =====================  ========================
n     build    max |error|            mean |error|
====  =======  =====================  ========================
61    2.2 s    0.043 / 0.053 / 0.33   1.9e-3 / 2.0e-3 / 3.1e-3
97    6.3 s    0.034 / 0.018 / 0.18   7.4e-4 / 7.7e-4 / 1.2e-3
121   8.8 s    0.028 / 0.017 / 0.084  5.5e-4 / 5.6e-4 / 8.3e-4
====  =======  =====================  ========================

The worst ΔKd errors sit in the corner e ≈ 3, ec ≈ −3, where the table puts NS
(centroid −1) between PB cells, so a weakly firing rule moves the centroid steeply;
elsewhere the ΔKd error is below 0.02 at 99.8 % of the points. 121 keeps the worst
case under 2 % of the output span for a one-off ~9 s build (cached on disk)."""

CACHE_FORMAT = 1
"""Version of the on-disk cache layout; part of the cache key."""

CACHE_DIR_ENV = "AEOTTS_MJ_CACHE_DIR"
"""Environment variable naming the cache directory (overrides the XDG default)."""

NO_CACHE_ENV = "AEOTTS_MJ_NO_CACHE"
"""Environment variable: set to anything but ``""`` or ``"0"`` to bypass the disk
and in-process caches of :func:`get_surface` (tests, benchmarks)."""

CACHE_NAME_HASH_CHARS = 16
"""Hex digits of :func:`cache_key` in the cache file name (64 bits: collisions are
irrelevant, and the full key is checked inside the file anyway)."""

SURFACE_LRU_SIZE = 8
"""Surfaces kept in-process by :func:`get_surface`: one per (grid size, cache
directory) actually used; a study uses one."""

CACHE_SUBDIR = "aeotts-mj"
"""Directory under ``$XDG_CACHE_HOME`` (or ``~/.cache``) holding the cache files."""


def table_set(output: str, e_label: str, ec_label: str) -> str:
    """The consequent set of ``output`` for the rule (e = ``e_label``, ec = ``ec_label``).

    Parameters
    ----------
    output : str
        Output label, one of :data:`OUTPUTS` (``dkp``, ``dki``, ``dkd``).
    e_label, ec_label : str
        Sets of the slip error and of its rate, each one of :data:`LABELS`.

    Returns
    -------
    str
        One of :data:`LABELS`.
    """
    return RULE_TABLES[output][LABELS.index(e_label)][LABELS.index(ec_label)]


def _variable(cls, label: str, n_points: int):
    universe = np.linspace(UNIVERSE_MIN, UNIVERSE_MAX, n_points)
    var = cls(universe, label)
    for name, (func, params) in MEMBERSHIP.items():
        var[name] = getattr(skfuzzy, func)(universe, list(params))
    return var


def build_control_system() -> ctrl.ControlSystem:
    """The Mamdani fuzzy system as a new skfuzzy ``ControlSystem`` (1–2 s).

    Antecedents ``e``, ``ec`` and consequents ``dkp``, ``dki``, ``dkd``, each with
    the sets of :data:`MEMBERSHIP`; 49 rules ``IF e is A AND ec is B THEN dkp is
    DKP_TABLE[A][B], dki is DKI_TABLE[A][B], dkd is DKD_TABLE[A][B]``; centroid
    defuzzification.

    Returns
    -------
    skfuzzy.control.ControlSystem
        A fresh system; callers may keep or modify it.
    """
    e = _variable(ctrl.Antecedent, INPUTS[0], INPUT_UNIVERSE_POINTS)
    ec = _variable(ctrl.Antecedent, INPUTS[1], INPUT_UNIVERSE_POINTS)
    outs = [_variable(ctrl.Consequent, name, OUTPUT_UNIVERSE_POINTS) for name in OUTPUTS]
    for out in outs:
        out.defuzzify_method = DEFUZZIFY_METHOD
    rules = []
    for i, a in enumerate(LABELS):
        for j, b in enumerate(LABELS):
            rules.append(ctrl.Rule(e[a] & ec[b],
                                   [out[RULE_TABLES[out.label][i][j]] for out in outs],
                                   label=f"e={a} & ec={b}"))
    return ctrl.ControlSystem(rules)


@functools.lru_cache(maxsize=1)
def _shared_control_system() -> ctrl.ControlSystem:
    return build_control_system()


def _clip(x: float) -> float:
    if x < UNIVERSE_MIN:
        return UNIVERSE_MIN
    if x > UNIVERSE_MAX:
        return UNIVERSE_MAX
    if x != x:
        raise ValueError("fuzzy input is NaN")
    return x


def skfuzzy_compute(e: float, ec: float) -> tuple[float, float, float]:
    """(ΔKp, ΔKi, ΔKd) at one point by direct skfuzzy ``compute()`` (slow reference).

    About 90 ms a call here (docs/stack.md: ~100 ms); the first call also builds the
    control system (~1 s). Use :func:`get_surface` in the loop.

    Parameters
    ----------
    e, ec : float
        Normalised slip error and its rate [-]; clipped to [−3, 3].

    Returns
    -------
    tuple of float
        (dkp, dki, dkd), each in [−8/3, 8/3].
    """
    sim = ctrl.ControlSystemSimulation(_shared_control_system(), cache=False)
    sim.input[INPUTS[0]] = _clip(float(e))
    sim.input[INPUTS[1]] = _clip(float(ec))
    sim.compute()
    return tuple(float(sim.output[name]) for name in OUTPUTS)  # type: ignore[return-value]


def skfuzzy_compute_array(e: np.ndarray, ec: np.ndarray) -> np.ndarray:
    """(ΔKp, ΔKi, ΔKd) at many points with one array ``compute()`` of skfuzzy.

    About a millisecond a point. Used to build :class:`FuzzySurface`.

    Parameters
    ----------
    e, ec : array_like
        Normalised inputs of one shape; clipped to [−3, 3].

    Returns
    -------
    numpy.ndarray
        Shape ``e.shape + (3,)``, last axis (dkp, dki, dkd).
    """
    e = np.clip(np.asarray(e, dtype=np.float64), UNIVERSE_MIN, UNIVERSE_MAX)
    ec = np.clip(np.asarray(ec, dtype=np.float64), UNIVERSE_MIN, UNIVERSE_MAX)
    if e.shape != ec.shape:
        raise ValueError(f"e and ec must have one shape, got {e.shape} and {ec.shape}")
    if np.isnan(e).any() or np.isnan(ec).any():
        raise ValueError("fuzzy input is NaN")
    sim = ctrl.ControlSystemSimulation(_shared_control_system(), cache=False)
    sim.input[INPUTS[0]] = e.copy()
    sim.input[INPUTS[1]] = ec.copy()
    sim.compute()
    return np.stack([np.asarray(sim.output[name], dtype=np.float64) for name in OUTPUTS], axis=-1)


# ------------------------------------------------------------------ the surface
class FuzzySurface:
    """(ΔKp, ΔKi, ΔKd) tabulated on an ``n × n`` grid over [−3, 3]², interpolated.

    Call it as ``dkp, dki, dkd = surface(e, ec)``: inputs are clipped to [−3, 3] and
    the three outputs are interpolated bilinearly between the four surrounding nodes,

        f(e, ec) = (1−t)(1−u)·f00 + t(1−u)·f10 + (1−t)u·f01 + tu·f11,

    with t, u the fractional positions of e, ec in their grid cell, using plain
    Python floats only (no numpy in the call), about a microsecond a call.

    Parameters
    ----------
    n : int
        Nodes per axis (≥ 2); node k is at −3 + 6k/(n − 1).
    values : sequence of float
        ``3·n·n`` numbers, node (i, j) (e index i, ec index j) at ``3·(i·n + j)``,
        followed by its dki and dkd.
    source : str
        Where the values came from (``"computed"`` or ``"disk:<path>"``).
    """

    __slots__ = ("n", "source", "_values", "_scale", "_last", "_row")

    def __init__(self, n: int, values: Sequence[float], source: str = "computed") -> None:
        if n < 2:
            raise ValueError(f"a surface needs at least 2 nodes per axis, got {n}")
        if len(values) != 3 * n * n:
            raise ValueError(f"expected {3 * n * n} values for a {n} x {n} grid, got {len(values)}")
        self.n = n
        self.source = source
        self._values = [float(v) for v in values]
        self._scale = (n - 1) / (UNIVERSE_MAX - UNIVERSE_MIN)
        self._last = n - 2
        self._row = 3 * n

    @classmethod
    def from_array(cls, grid: np.ndarray, source: str = "computed") -> "FuzzySurface":
        """A surface from an ``(n, n, 3)`` array of node values (axis 0: e, axis 1: ec).

        Parameters
        ----------
        grid : numpy.ndarray
            Node values, shape ``(n, n, 3)``, last axis (dkp, dki, dkd) [-].
        source : str, optional
            Where the values came from (as in :class:`FuzzySurface`).
        """
        grid = np.asarray(grid, dtype=np.float64)
        if grid.ndim != 3 or grid.shape[0] != grid.shape[1] or grid.shape[2] != 3:
            raise ValueError(f"expected an (n, n, 3) array, got shape {grid.shape}")
        return cls(grid.shape[0], grid.ravel().tolist(), source)

    def nodes(self) -> np.ndarray:
        """The node coordinates of either axis, ``linspace(−3, 3, n)``."""
        return np.linspace(UNIVERSE_MIN, UNIVERSE_MAX, self.n)

    def to_array(self) -> np.ndarray:
        """The node values as an ``(n, n, 3)`` array (axis 0: e, axis 1: ec)."""
        return np.array(self._values, dtype=np.float64).reshape(self.n, self.n, 3)

    def __call__(self, e: float, ec: float) -> tuple[float, float, float]:
        """(ΔKp, ΔKi, ΔKd) at (e, ec) [-], inputs clipped to [−3, 3]; NaN raises ValueError."""
        e = float(e)
        ec = float(ec)
        if not UNIVERSE_MIN <= e <= UNIVERSE_MAX:
            e = _clip(e)
        if not UNIVERSE_MIN <= ec <= UNIVERSE_MAX:
            ec = _clip(ec)
        x = (e - UNIVERSE_MIN) * self._scale
        y = (ec - UNIVERSE_MIN) * self._scale
        i = int(x)
        j = int(y)
        last = self._last
        if i > last:
            i = last
        if j > last:
            j = last
        t = x - i
        u = y - j
        w11 = t * u
        w10 = t - w11            # t·(1 − u)
        w01 = u - w11            # (1 − t)·u
        w00 = 1.0 - t - w01      # (1 − t)·(1 − u)
        v = self._values           # node (i, j) at 3·(i·n + j): dkp, dki, dkd
        k00 = 3 * (i * self.n + j)
        k10 = k00 + self._row
        return (w00 * v[k00] + w01 * v[k00 + 3] + w10 * v[k10] + w11 * v[k10 + 3],
                w00 * v[k00 + 1] + w01 * v[k00 + 4] + w10 * v[k10 + 1] + w11 * v[k10 + 4],
                w00 * v[k00 + 2] + w01 * v[k00 + 5] + w10 * v[k10 + 2] + w11 * v[k10 + 5])

    def __repr__(self) -> str:
        return f"FuzzySurface(n={self.n}, source={self.source!r})"


def build_surface(n: int = GRID_POINTS) -> FuzzySurface:
    """Compute a :class:`FuzzySurface` with skfuzzy on an ``n × n`` grid (no cache).

    About 0.6 ms a node here: ~9 s for the default 121 × 121 grid.

    Parameters
    ----------
    n : int, optional
        Nodes per axis (≥ 2; default :data:`GRID_POINTS`).
    """
    if n < 2:
        raise ValueError(f"a surface needs at least 2 nodes per axis, got {n}")
    return FuzzySurface.from_array(_compute_grid(n), source="computed")


def _compute_grid(n: int) -> np.ndarray:
    nodes = np.linspace(UNIVERSE_MIN, UNIVERSE_MAX, n)
    e, ec = np.meshgrid(nodes, nodes, indexing="ij")
    return skfuzzy_compute_array(e, ec)


def cache_key(n: int = GRID_POINTS) -> str:
    """SHA-256 (hex) of everything the surface depends on.

    The rule tables, the set shapes, the universe bounds and sampling, the
    defuzzification, the grid size, the skfuzzy version and :data:`CACHE_FORMAT`.

    Parameters
    ----------
    n : int, optional
        Nodes per axis of the surface (default :data:`GRID_POINTS`).
    """
    spec = {
        "format": CACHE_FORMAT,
        "labels": LABELS,
        "inputs": INPUTS,
        "outputs": OUTPUTS,
        "tables": {k: RULE_TABLES[k] for k in OUTPUTS},
        "membership": {k: [f, list(p)] for k, (f, p) in MEMBERSHIP.items()},
        "universe": [UNIVERSE_MIN, UNIVERSE_MAX, INPUT_UNIVERSE_POINTS, OUTPUT_UNIVERSE_POINTS],
        "defuzzify": DEFUZZIFY_METHOD,
        "grid": n,
        "skfuzzy": skfuzzy.__version__,
    }
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def default_cache_dir() -> Path:
    """``$AEOTTS_MJ_CACHE_DIR``, else ``$XDG_CACHE_HOME/aeotts-mj``, else ``~/.cache/aeotts-mj``."""
    explicit = os.environ.get(CACHE_DIR_ENV)
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / CACHE_SUBDIR


def cache_path(n: int = GRID_POINTS, cache_dir: Path | str | None = None) -> Path:
    """The cache file of the ``n × n`` surface in ``cache_dir`` (default :func:`default_cache_dir`).

    Parameters
    ----------
    n : int, optional
        Nodes per axis of the surface (default :data:`GRID_POINTS`).
    cache_dir : path, optional
        Directory of the cache files; default :func:`default_cache_dir`.
    """
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return directory / f"fuzzy-surface-n{n}-{cache_key(n)[:CACHE_NAME_HASH_CHARS]}.json"


def _digest(values: Sequence[float]) -> str:
    return hashlib.sha256(np.asarray(values, dtype="<f8").tobytes()).hexdigest()


def _read_cache(path: Path, n: int) -> FuzzySurface | None:
    """The surface stored at ``path``, or None if it is missing or not to be trusted."""
    try:
        with open(path, "r", encoding="utf-8") as fh:
            doc = json.load(fh)
        values = doc["values"]
        if (doc["key"] != cache_key(n) or doc["n"] != n or not isinstance(values, list)
                or len(values) != 3 * n * n
                or not all(isinstance(v, float) and math.isfinite(v) for v in values)
                or doc["sha256"] != _digest(values)):
            return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return FuzzySurface(n, values, source=f"disk:{path}")


def _write_cache(path: Path, surface: FuzzySurface) -> None:
    """Write ``surface`` to ``path`` atomically (temporary file, fsync, rename)."""
    values = surface._values
    doc = {"key": cache_key(surface.n), "n": surface.n, "outputs": OUTPUTS,
           "skfuzzy": skfuzzy.__version__, "sha256": _digest(values), "values": values}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def load_or_build_surface(n: int = GRID_POINTS, cache_dir: Path | str | None = None) -> FuzzySurface:
    """The ``n × n`` surface from the disk cache, computing and storing it if needed.

    A missing, unreadable, truncated or inconsistent cache file (wrong key, size,
    non-finite values or checksum) is recomputed and replaced, never trusted. If the
    cache cannot be written, a ``RuntimeWarning`` says so and the computed surface is
    returned anyway.

    Parameters
    ----------
    n : int
        Nodes per axis.
    cache_dir : path, optional
        Directory of the cache files; default :func:`default_cache_dir`.
    """
    path = cache_path(n, cache_dir)
    surface = _read_cache(path, n)
    if surface is not None:
        return surface
    surface = build_surface(n)
    try:
        _write_cache(path, surface)
    except OSError as exc:
        warnings.warn(f"could not write the fuzzy surface cache {path}: {exc}", RuntimeWarning,
                      stacklevel=2)
    return surface


@functools.lru_cache(maxsize=SURFACE_LRU_SIZE)
def _cached_surface(n: int, cache_dir: str) -> FuzzySurface:
    return load_or_build_surface(n, cache_dir)


def get_surface(n: int = GRID_POINTS, *, use_cache: bool | None = None) -> FuzzySurface:
    """The fuzzy surface the controller uses: computed once per machine and process.

    Parameters
    ----------
    n : int
        Nodes per axis (default :data:`GRID_POINTS`).
    use_cache : bool, optional
        False computes a fresh surface, touching neither the disk cache nor the
        in-process one. Default: True unless the environment variable
        ``AEOTTS_MJ_NO_CACHE`` is set (to anything but ``""`` or ``"0"``).

    Returns
    -------
    FuzzySurface
        Shared between callers when cached: treat it as read-only.
    """
    if use_cache is None:
        use_cache = os.environ.get(NO_CACHE_ENV, "") in ("", "0")
    if not use_cache:
        return build_surface(n)
    return _cached_surface(n, str(default_cache_dir()))


# ----------------------------------------------------------------- measurement
def measure(n: int = GRID_POINTS, n_points: int = 30, seed: int = 0,
            calls: int = 200_000) -> dict[str, float]:
    """Build times, per-call cost and accuracy of the fast evaluation.

    Parameters
    ----------
    n : int
        Nodes per axis of the surface (built fresh, no cache).
    n_points : int
        Random points (uniform on [−3, 3]², off the grid with probability 1) at which
        the surface is compared with direct scalar :func:`skfuzzy_compute`.
    seed : int
        Seed of the random points.
    calls : int
        Calls timed with ``timeit`` for the per-call cost.

    Returns
    -------
    dict
        ``control_system_s``, ``grid_s``, ``direct_call_s``, ``surface_call_s`` and
        ``max_abs_<out>``, ``mean_abs_<out>`` for each output.
    """
    result: dict[str, float] = {"n": float(n)}
    t0 = time.perf_counter()
    _shared_control_system.cache_clear()
    _shared_control_system()
    result["control_system_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    surface = build_surface(n)
    result["grid_s"] = time.perf_counter() - t0
    rng = random.Random(seed)
    points = [(rng.uniform(UNIVERSE_MIN, UNIVERSE_MAX), rng.uniform(UNIVERSE_MIN, UNIVERSE_MAX))
              for _ in range(n_points)]
    t0 = time.perf_counter()
    reference = [skfuzzy_compute(e, ec) for e, ec in points]
    result["direct_call_s"] = (time.perf_counter() - t0) / n_points
    errors = [[abs(a - b) for a, b in zip(surface(e, ec), ref)] for (e, ec), ref in zip(points, reference)]
    for k, name in enumerate(OUTPUTS):
        col = [err[k] for err in errors]
        result[f"max_abs_{name}"] = max(col)
        result[f"mean_abs_{name}"] = sum(col) / len(col)
    e0, ec0 = points[0]
    result["surface_call_s"] = min(timeit.repeat(lambda: surface(e0, ec0), number=calls, repeat=3)) / calls
    return result


if __name__ == "__main__":  # python -m aeotts_mj.control.fuzzy [n ...]
    import sys

    for size in [int(a) for a in sys.argv[1:]] or [GRID_POINTS]:
        m = measure(size)
        print(f"n={size}: control system {m['control_system_s']:.2f} s, grid {m['grid_s']:.1f} s, "
              f"direct compute {m['direct_call_s'] * 1e3:.0f} ms/call, "
              f"surface {m['surface_call_s'] * 1e6:.2f} us/call")
        for name in OUTPUTS:
            print(f"  {name}: max |err| {m[f'max_abs_{name}']:.4f}, mean {m[f'mean_abs_{name}']:.5f}")
