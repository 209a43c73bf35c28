"""The paper's study: 3 control methods × 3 conditions (plus ``none``), tables, figures, report.

``reproduce(out, jobs)`` runs every case in parallel processes, then writes into ``out``:
``results.json``, ``results.csv`` (every metric of every case), ``report.md`` (our
Tables 3 and 4 beside the paper's, the paper's claims checked, the modelling decisions),
``fig8_standard.png``, ``fig9_nlg_force.png``, ``fig10_distance.png``, one CSV per case of
the tables and one Rerun recording per case of the headline variant.

Beyond the tables (seed 1), two sets of metrics-only cases: the seed spread (the
paper's-model variants over :data:`SPREAD_SEEDS`, the claims on other runways and noise)
and the estimator-requirement grid (:func:`requirement_variants`: the wet case's
estimator error, the worse of its two measures, against the control and estimator rate
and the sensor-noise level), which measures what it would take to meet the 2.7 % on
every seed. The section on the oracle (:func:`oracle_dependence`) runs the headline variant
in all five conditions under both sensing models, the oracle's and the onboard tug's, and
two attribution rows (known loads, known friction), and says how much of the paper's
results owes to knowing the loads and μ.

User controllers (``reproduce(..., controllers=[spec, ...])``, ``aeotts reproduce
--controller FILE.py:CLASS``, :func:`user_controllers`) run in the headline variant on
every case of the tables and of the seed spread, as their own rows in Tables 3-4,
Figures 9-10 and the seed spread; :func:`ranking` ranks every controller on the same cases
by peak NLG force (the report's "Ranking of every controller on the same cases"). A case
whose controller fails keeps its partial metrics and is listed (``failed_cases``); the
study still completes.

Everything is written into a sibling folder ``<out>.partial`` first and renamed to
``out`` at the very end, so an interrupted study leaves no folder that looks complete; an
existing ``out`` is never overwritten (the caller picks another name). Creating
``<out>.partial`` (an atomic ``mkdir``, our PID inside) is the run's claim on ``out``: a
second study into the same ``out`` stops at once with a one-line error
(:mod:`aeotts_mj.apps.batch`). On an exception, Ctrl-C or SIGTERM the pending cases are
cancelled, the worker processes are stopped and ``<out>.partial`` is removed.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from aeotts_mj.core.errors import UserError
from aeotts_mj.apps import figures
from aeotts_mj.apps.batch import CLAIM_PID_FILE, ClaimError, claim_folder, signals_deferred, worker_count, worker_signals
from aeotts_mj.apps.comparison import compare, compare_markdown
from aeotts_mj.apps.record import write_recording
from aeotts_mj.control.interface import controller_factory, controller_file_label, load_controller
from aeotts_mj.core.params import (CONDITIONS, CONTROLLERS, PAPER_CONDITIONS, G, ParamError, Params, apply_overrides,
                                   digest)
from aeotts_mj.core.presets import PAPER_LOAD_SPLIT, TABLE1_LOAD_SPLIT, b737_800
from aeotts_mj.core.result import jsonable
from aeotts_mj.loop.period import run_keeping_partial
from aeotts_mj.loop.simulation import Simulation

__all__ = [
    "METHODS", "CASES", "PAPER_PEAK_1E4N", "PAPER_RMS_1E4N", "PAPER_DISTANCE_M",
    "PAPER_EST_ERROR_PCT", "ESTIMATOR_MEASURES", "ESTIMATOR_CLAIMS", "PEAK_REDUCTION_TARGET",
    "DISTANCE_TOLERANCE", "DEFAULT_OUT", "CONSUMER_ACCEL_NOISE_DENSITY",
    "DAMPED_TYRES_ZETA", "DAMPED_TYRES", "Variant", "VARIANTS", "HEADLINE", "SPREAD_SEEDS",
    "SPREAD_VARIANTS", "REQUIREMENT_CONDITION", "REQUIREMENT_VARIANTS", "REQUIREMENT_NOISE_SCALES",
    "REQUIREMENT_RATE_FACTORS", "ROUGH_UNDER", "attribution_variants", "BRAKE_LAGS",
    "brake_lag_variants", "requirement_variants", "tuning_sets", "StudyError", "UserController",
    "absolute_spec", "user_controllers", "user_tasks", "CaseResult", "free_folder", "reproduce",
    "summarise", "RANKING_METRICS", "ranking", "user_seed_spread", "seed_spread",
    "class_c_attribution", "brake_lag_requirement", "estimator_requirement", "ORACLE_CONDITIONS",
    "ORACLE_CONTROLLERS", "SENSING_ROWS", "SENSING_MODELS", "ORACLE_ATTRIBUTION", "ONBOARD_SENSORS",
    "ATTRIBUTION_CONTROLLER", "PROBE_ROWS", "CONVERGENCE_TARGET_S", "convergence_counts",
    "ONBOARD_PEAK_RATIO_TARGET", "UNBRAKED_SHARE_TARGET", "ORACLE_METRICS", "oracle_variants", "oracle_reused",
    "oracle_controllers", "oracle_tasks", "oracle_cases", "oracle_dependence", "write_outputs",
    "report_markdown",
]

METHODS = ("avg-pi", "avg-fuzzy", "opt-fuzzy")
"""The paper's three follow-up braking methods, in the paper's column order."""
CASES = tuple((c, k) for c in PAPER_CONDITIONS for k in ("none",) + METHODS)
"""(condition, controller) of one variant."""

# Paper, Table 3 (NLG towing force, 1e4 N) and Table 4 (braking distance, m).
PAPER_PEAK_1E4N = {"standard": (2.56, 1.59, 0.99), "wet": (2.18, 2.29, 0.71), "class-c": (3.25, 3.37, 1.57)}
"""Paper, Table 3: peak NLG towing force [1e4 N] per condition, in the order of :data:`METHODS`."""
PAPER_RMS_1E4N = {"standard": (0.89, 0.66, 0.46), "wet": (1.17, 0.83, 0.34), "class-c": (1.30, 1.24, 0.59)}
"""Paper, Table 3: RMS NLG towing force [1e4 N] per condition, in the order of :data:`METHODS`."""
PAPER_DISTANCE_M = {"standard": (16.26, 16.09, 16.03), "wet": (19.83, 19.41, 19.27),
                    "class-c": (17.66, 15.93, 15.91)}
"""Paper, Table 4: braking distance [m] per condition, in the order of :data:`METHODS`."""
PAPER_EST_ERROR_PCT = 2.7
"""The estimator target [%]: the paper's worst error at the force extrema (§4.1: 1.6, 1.2,
2.7 %), for both measures of :data:`ESTIMATOR_CLAIMS`, in every condition (the command
contract's decision of 2026-12-17, docs/cli.md)."""
ESTIMATOR_MEASURES = ("est_peak_force_error_pct", "est_extrema_error_pct_of_peak")
"""The two estimator measures of the target (``result.estimator_metrics``)."""
ESTIMATOR_CLAIMS = (
    ("est_peak_force_error_pct", "estimator error at the three largest force extrema at most 2.7 % "
                                 "(the paper's measure; paper: 1.6, 1.2, 2.7 %)"),
    ("est_extrema_error_pct_of_peak", "estimator error at every extremum above 10 % of the peak at most "
                                      "2.7 % of the peak"),
)
"""Paper §4.1: worst estimator error at the force extrema, standard condition."""
PEAK_REDUCTION_TARGET = 0.5
"""Issue 7: opt-fuzzy's peak at least 50 % below the worse of the other two methods."""
DISTANCE_TOLERANCE = 0.10
"""Issue 7: braking distances within 10 % of Table 4."""
DEFAULT_OUT = Path("aeotts-out/reproduce")
"""Default output folder of ``aeotts reproduce`` (``-2``, ``-3``, ... if it exists)."""
SIGNAL_POLL_S = 0.1
"""How often the parent of a running study looks for a Ctrl-C or SIGTERM [s]: the signals
are recorded and acted on between the executor's calls (``batch.signals_deferred``), so
an interrupt stops the study at most this late, well inside the 15 s that
tests/test_batch.py allows."""
WORKER_STOP_S = 2.0
"""Wait for a worker process to end after SIGTERM (then SIGKILL) when a study is
interrupted [s]: a worker dies at once on SIGTERM (its default action), the wait only
covers a loaded machine."""

CONSUMER_ACCEL_NOISE_DENSITY = 290e-6 * G
"""Noise density of a consumer MEMS accelerometer [m/s²/√Hz]: 290 µg/√Hz, the ADXL345
datasheet's x/y-axis figure (0.020 m/s² over the 10 ms period), against the default
low-noise part's 75 µg/√Hz (``SensorParams.accel_noise_density``). The variant shows what
the estimator's accuracy at the force extrema owes to the sensor."""


DAMPED_TYRES_ZETA = 0.05
"""Damping ratio of the variant ``paper-model+damped-tyres`` [-]: 5 % of critical, a usual
figure for a pneumatic tyre, against Table 1's 0.25-0.6 %."""
DAMPED_TYRES = {"tug": {"front_tire_damping": 24.5e3, "rear_tire_damping": 10.5e3},
                "gear": {"main_tire_damping": 76.3e3}}
"""Tyre radial damping [N·s/m] at :data:`DAMPED_TYRES_ZETA` of critical, c = 2·ζ·√(k·F_N/g)
with Table 1's k and the paper-model preset's static loads (tests/test_study.py recomputes
them). The variant asks how much of the class-C result is Table 1's light tyre damping."""


@dataclass(frozen=True)
class Variant:
    """One configuration of the study: parameter overrides of the base parameter set, each
    variant stating its load split and whether the Ft feedback is on
    (``control.ft_correction``), so that it means the same on any base preset.

    Parameters
    ----------
    name : str
        The variant's name (its cases' folder and column in the report).
    overrides : dict
        ``{group: {field: value}}`` applied to the base parameter set; its ``control``
        table sets ``ft_correction``.
    label : str
        A sentence saying what the variant is, for the report.
    """

    name: str
    overrides: dict
    label: str

    @property
    def ft_correction(self) -> bool:
        return bool(self.overrides["control"]["ft_correction"])


def _merged(*parts: dict) -> dict:
    """Override tables ``{group: {field: value}}`` merged field by field into a new one (a
    group given twice keeps the fields of both, the later value winning)."""
    out: dict[str, dict] = {}
    for part in parts:
        for group, fields in part.items():
            out.setdefault(group, {}).update(fields)
    return out


def _v(split: dict, ft_correction: bool, **more: dict) -> dict:
    """The overrides of a variant: the load split, the feedback switch and more groups."""
    return _merged(split, {"control": {"ft_correction": ft_correction}}, more)


VARIANTS = (
    Variant("paper-model", _v(PAPER_LOAD_SPLIT, False),
            "the paper's model: Eq. 6 load split, the three methods as published (F_tol = m1·F3/m2); "
            "preset paper-model"),
    Variant("paper-model+ft-feedback", _v(PAPER_LOAD_SPLIT, True),
            "the paper's model, every method with our feedback of the estimated Ft (control.FtCorrection)"),
    Variant("paper-model+consumer-accelerometer",
            _v(PAPER_LOAD_SPLIT, False, sensors={"accel_noise_density": CONSUMER_ACCEL_NOISE_DENSITY}),
            "the paper's model with a consumer-grade accelerometer (290 µg/√Hz, ADXL345) instead of the "
            "low-noise one (75 µg/√Hz)"),
    Variant("paper-model+damped-tyres", _v(PAPER_LOAD_SPLIT, False, **DAMPED_TYRES),
            "the paper's model with the tyres damped at 5 % of critical instead of Table 1's 0.25-0.6 %"),
    Variant("consistent", _v(TABLE1_LOAD_SPLIT, True),
            "Table 1's geometry (lever-rule load split, erratum fixed), every method with the Ft feedback"),
    Variant("consistent-as-published", _v(TABLE1_LOAD_SPLIT, False),
            "Table 1's geometry, the three methods as published"),
)
HEADLINE = "paper-model"
"""The variant whose numbers stand beside the paper's in Tables 3 and 4, and whose cases
get figures and Rerun recordings."""


SPREAD_SEEDS = (1, 2, 3, 4, 5)
"""Seeds of the seed spread: each seed is another runway profile (for both runway classes)
and another sensor-noise sequence. The tables are seed 1; the spread says which of the
paper's claims survive a change of runway and noise."""
SPREAD_VARIANTS = ("paper-model", "paper-model+ft-feedback")
"""The variants run over :data:`SPREAD_SEEDS` (the three methods in every condition)."""


REQUIREMENT_CONDITION = "wet"
"""The condition of the estimator-requirement grid: the one where the estimator target is
hardest to meet (the wet stop's smaller force extrema make the same absolute error a
larger share; measured: the only condition where the headline misses it on a seed)."""
REQUIREMENT_VARIANTS = ("paper-model", "consistent")
"""Variants of the estimator-requirement grid: the headline, and ``consistent``, which is
the default ``paper`` preset itself (Table 1's split with the Ft feedback, what ``aeotts
run`` runs; tests/test_study.py checks the identity)."""
REQUIREMENT_NOISE_SCALES = (1.0, 0.3, 0.1, 0.03, 0.0)
"""Factors on both sensor-noise levels of the base parameter set
(``SensorParams.accel_noise_density`` and ``wheel_speed_noise_std`` together): from the
chosen low-noise parts down to a thirtieth of them (navigation-grade accelerometers are
about a tenth of 75 µg/√Hz) and no noise at all."""
REQUIREMENT_RATE_FACTORS = (1, 2)
"""Factors on the control and estimator rates of the base parameter set (100 Hz: the
issue's minimum, and 200 Hz, a usual rate of a brake controller); the control period is
``sim.control_substeps // factor`` physics steps, so a factor that does not divide the
base's substeps is left out."""


ROUGH_UNDER = ("tug", "aircraft")
"""The class-C attribution: the headline variant with the runway's roughness under one
vehicle only (``RunwayParams.rough_under``; the other's wheels on the level runway), class
C, the three methods, every seed of :data:`SPREAD_SEEDS`. The seed spread's headline is
the case with the roughness under both. It measures whose ride makes class C's NLG force."""


def attribution_variants() -> list[tuple[Variant, str]]:
    """``(variant, rough_under)`` of the class-C attribution (:data:`ROUGH_UNDER`)."""
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    out = []
    for who in ROUGH_UNDER:
        over = _merged(head.overrides, {"runway": {"rough_under": who}})
        out.append((Variant(f"{HEADLINE}+rough-under-{who}-only", over,
                            f"{HEADLINE} with the runway's roughness under the {who}'s wheels only"), who))
    return out


BRAKE_LAGS = (0.03, 0.02)
"""Tug brake time constants [s] of the brake-lag requirement, against the chosen
``BrakeParams.tug_time_constant`` (50 ms): the headline variant in every condition, the
three methods, every seed of :data:`SPREAD_SEEDS`, each lag with its own Ziegler-Nichols
gains (``tune.gains_for``). 30 ms is the fast end of vehicle hydraulics (30-80 ms),
20 ms an electro-hydraulic or electromechanical brake. It measures what issue 7's 50 %
takes of the brake."""


def brake_lag_variants(params: Params) -> list[tuple[Variant, float]]:
    """``(variant, lag [s])`` of the brake-lag requirement: each of :data:`BRAKE_LAGS` other
    than the lag of ``params`` (whose cases are the seed spread's).

    Parameters
    ----------
    params : Params
        The study's base parameter set.
    """
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    out = []
    for lag in BRAKE_LAGS:
        if lag == params.brakes.tug_time_constant:
            continue
        over = _merged(head.overrides, {"brakes": {"tug_time_constant": lag}})
        out.append((Variant(f"{HEADLINE}+brake-lag-{lag * 1e3:g}ms", over,
                            f"{HEADLINE} with a tug brake lag of {lag * 1e3:g} ms"), lag))
    return out


ORACLE_CONDITIONS = tuple(CONDITIONS)
"""Conditions of the section "What the paper's results owe to the oracle": the paper's
three (:data:`PAPER_CONDITIONS`) and the two whose friction changes along the runway
(``patch-wet``, ``dry-to-wet``), every condition of ``core.params.CONDITIONS``."""
ORACLE_CONTROLLERS = ("none",) + METHODS
"""Controllers of that section: the paper's three methods and the unbraked tug (``none``,
the reference of issue 18's "at most a third of the unbraked tug's")."""
_NO_SENSORS = {"known_loads": False, "known_friction": False, "axle_deflection": False, "clamp_load_cell": False,
               "data_link": False}
"""Every switch a row of :data:`SENSING_ROWS` is about, off."""
SENSING_ROWS = (
    ("oracle", {"model": "oracle", **_NO_SENSORS},
     "the paper's assumption: the true tyre loads, surface friction and brake onset"),
    ("onboard", {"model": "onboard", **_NO_SENSORS},
     "only what the tug measures: loads, friction and onset estimated on the tug"),
    ("onboard+known-loads", {"model": "onboard", **_NO_SENSORS, "known_loads": True},
     "onboard, but the estimator is given the plant's tyre loads (what axle-load sensing is worth)"),
    ("onboard+known-friction", {"model": "onboard", **_NO_SENSORS, "known_friction": True},
     "onboard, but the estimator is given the plant's surface friction (what a known μ is worth)"),
    ("onboard+axle-deflection", {"model": "onboard", **_NO_SENSORS, "axle_deflection": True},
     "onboard with tyre-deflection sensors on the tug's axles (a real sensor for the loads)"),
    ("onboard+load-cell", {"model": "onboard", **_NO_SENSORS, "clamp_load_cell": True},
     "onboard with a load cell in the clamp (the towing force measured, not estimated)"),
    ("onboard+data-link", {"model": "onboard", **_NO_SENSORS, "data_link": True},
     "onboard with a data link from the aircraft (main-wheel speed and brake onset, with latency)"),
    ("onboard+axle-deflection+probe", {"model": "onboard", **_NO_SENSORS, "axle_deflection": True},
     "onboard with the tyre-deflection sensors and the friction probe (the rear axle takes at least "
     "0.7 of the required force, so that the friction estimate is excited)"),
)
"""``(label, sensing overrides, what it is)`` of the section on the oracle
(``SensingParams``, docs/sensing.md). Each sets every field it is about, so that a row
means the same on any base parameter set (``aeotts reproduce --sensing``)."""
SENSING_MODELS = ("oracle", "onboard")
"""The rows of :data:`SENSING_ROWS` run with every controller of :data:`ORACLE_CONTROLLERS`."""
ORACLE_ATTRIBUTION = ("onboard+known-loads", "onboard+known-friction")
"""The attribution rows of :data:`SENSING_ROWS`, run with :data:`ATTRIBUTION_CONTROLLER` only."""
ONBOARD_SENSORS = ("onboard+axle-deflection", "onboard+load-cell", "onboard+data-link", "onboard+axle-deflection+probe")
"""The rows of :data:`SENSING_ROWS` with one of the optional onboard sensors, run with
:data:`ATTRIBUTION_CONTROLLER` only: what a real sensor recovers of the gap."""
PROBE_ROWS = {"onboard+axle-deflection+probe": 0.7}
"""``control.friction_probe_share`` of the rows of :data:`SENSING_ROWS` that probe the
friction (every other row sets it to 0, so that a row means the same on any base): 0.7,
the share docs/sensing.md measures (the rear axle then works near the bend of its curve
on the patch conditions' wet film)."""
CONVERGENCE_TARGET_S = 0.3
"""Issue 18: after a friction change during braking, the peak-μ estimate within 10 % of the
plant's within this time [s] (``mu_convergence_time_s``; the study's cases are MuJoCo's,
``tools/friction_convergence.py`` measures both engines)."""
ATTRIBUTION_CONTROLLER = "opt-fuzzy"
"""The method of the attribution rows: the paper's proposed one, whose targets issue 18 sets."""
ONBOARD_PEAK_RATIO_TARGET = 1.5
"""Issue 18: onboard opt-fuzzy's median peak NLG force over seeds 1-5 at most 1.5 × the
oracle's, in every condition [-]."""
UNBRAKED_SHARE_TARGET = 1.0 / 3.0
"""Issue 18: onboard opt-fuzzy's median peak NLG force at most a third of the unbraked
tug's (``none``) [-]."""


def oracle_variants() -> list[tuple[Variant, str]]:
    """``(variant, sensing label)`` of the section on the oracle: the headline variant under
    each sensing row of :data:`SENSING_ROWS`. Their tug brake and tyre are the headline's,
    so their Ziegler-Nichols experiment is the headline's (``tune.experiment_inputs`` does
    not read ``sensing``, tests/test_study.py checks it): they are not in :func:`tuning_sets`."""
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    return [(Variant(f"{HEADLINE}+sensing-{label}",
                     _merged(head.overrides, {"sensing": over,
                                              "control": {"friction_probe_share": PROBE_ROWS.get(label, 0.0)}}),
                     f"{HEADLINE}, sensing {label}: {what}"), label) for label, over, what in SENSING_ROWS]


def oracle_reused(params: Params) -> str | None:
    """The sensing label of :func:`oracle_variants` whose parameter set is the headline
    variant's on ``params`` (``oracle`` for the study's default ``--sensing oracle``): its
    cases in the paper's conditions are the seed spread's (and the tables' ``none``), not
    run again. None if no row is the headline (a base with an attribution switch on).

    Parameters
    ----------
    params : Params
        The study's base parameter set.
    """
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    want = digest(apply_overrides(params, head.overrides, origin=f"study variant {HEADLINE}"))
    for v, label in oracle_variants():
        if digest(apply_overrides(params, v.overrides, origin=f"study variant {v.name}")) == want:
            return label
    return None


def oracle_controllers(label: str) -> tuple[str, ...]:
    """The controllers a sensing row of :data:`SENSING_ROWS` runs.

    Parameters
    ----------
    label : str
        The row's label (``oracle``, ``onboard``, or one of :data:`ORACLE_ATTRIBUTION`).
    """
    return ORACLE_CONTROLLERS if label in SENSING_MODELS else (ATTRIBUTION_CONTROLLER,)


def _in_spread(condition: str, controller: str, seed: int, table_seed: int) -> bool:
    """Whether the headline variant's case is already in the seed spread (a method in one of
    the paper's conditions, any of :data:`SPREAD_SEEDS`) or the tables (``none`` at the
    tables' seed)."""
    return condition in PAPER_CONDITIONS and (controller in METHODS or seed == table_seed)


def oracle_tasks(params: Params, seed: int) -> list[tuple]:
    """The cases (:func:`_run_case`'s arguments, metrics only) of the section on the oracle:
    every row of :func:`oracle_variants` × :data:`ORACLE_CONDITIONS` × its controllers ×
    :data:`SPREAD_SEEDS`, less those of the row that is the headline (:func:`oracle_reused`)
    that the seed spread or the tables at ``seed`` already run.

    Parameters
    ----------
    params : Params
        The study's base parameter set.
    seed : int
        The tables' seed.
    """
    reused = oracle_reused(params)
    return [(params, v, c, k, sd, None, False, None) for v, label in oracle_variants() for c in ORACLE_CONDITIONS
            for k in oracle_controllers(label) for sd in SPREAD_SEEDS
            if not (label == reused and _in_spread(c, k, sd, seed))]


def requirement_variants(params: Params) -> list[tuple[Variant, str, float, float]]:
    """The cases of the estimator-requirement grid (:data:`REQUIREMENT_CONDITION`,
    opt-fuzzy, every seed of :data:`SPREAD_SEEDS`): ``(variant, base variant name, rate [Hz], noise scale)``, each
    variant one of :data:`REQUIREMENT_VARIANTS` with the sensor noise scaled by one of
    :data:`REQUIREMENT_NOISE_SCALES` and the rates multiplied by one of
    :data:`REQUIREMENT_RATE_FACTORS`. Everything else is the base variant's.

    Parameters
    ----------
    params : Params
        The study's base parameter set (its estimator rate, sensor noise and control
        substeps are what the grid scales).
    """
    by_name = {v.name: v for v in VARIANTS}
    sens, n = params.sensors, params.sim.control_substeps
    out = []
    for vn in REQUIREMENT_VARIANTS:
        for f in REQUIREMENT_RATE_FACTORS:
            if n % f:
                continue
            rate = params.estimator.rate * f
            for s in REQUIREMENT_NOISE_SCALES:
                over = _merged(by_name[vn].overrides,
                               {"sensors": {"accel_noise_density": sens.accel_noise_density * s,
                                            "wheel_speed_noise_std": sens.wheel_speed_noise_std * s},
                                "sim": {"control_substeps": n // f}, "estimator": {"rate": rate}})
                name = f"{vn}@{rate:g}Hz,noise×{s:g}"
                out.append((Variant(name, over, f"{vn} at {rate:g} Hz with {s:g} × the sensor noise"),
                            vn, rate, s))
    return out


def tuning_sets(params: Params) -> list[tuple[str, Params]]:
    """``(label, parameter set)`` of every Ziegler-Nichols experiment the study runs on the
    base ``params``: the base itself first, then every variant of :data:`VARIANTS`, the
    class-C attribution, the brake-lag requirement and the estimator-requirement grid.
    ``aeotts tune --write`` ships their gains as data, so that the study never tunes per
    machine (``tests/test_tune.py`` checks that each has an entry). The 737-800
    comparison's preset comes last.

    Parameters
    ----------
    params : Params
        The study's base parameter set.
    """
    out = [("base parameter set", params)]
    variants = ([v for v in VARIANTS] + [v for v, _ in attribution_variants()]
                + [v for v, _ in brake_lag_variants(params)] + [v for v, *_ in requirement_variants(params)])
    for v in variants:
        out.append((f"study variant {v.name}", apply_overrides(params, v.overrides, origin=f"study variant {v.name}")))
    out.append(("preset b737-800 (the 737-800 comparison)", b737_800()))
    return out


class StudyError(UserError, ValueError):
    """A user mistake about the study's output folder."""


# ------------------------------------------------------------------ user controllers
@dataclass(frozen=True)
class UserController:
    """A user's controller in the study: its row name and the spec the workers load it by.

    Attributes
    ----------
    label : str
        The row name in the tables, figures, seed spread and ranking, and the case CSVs'
        name: the class's ``name`` (or class name), characters other than letters, digits,
        ``-`` and ``.`` replaced by ``-``.
    spec : str
        ``/absolute/path/file.py:Class`` or ``package.module:Class`` (each worker process
        loads the class itself from it).
    class_name : str
        The class's name (named in a failed case's message).
    """

    label: str
    spec: str
    class_name: str


def absolute_spec(spec: str, folder: str | os.PathLike | None = None) -> str:
    """``spec`` with its file path made absolute, relative paths taken from ``folder``
    (default: the working folder); a ``package.module:Class`` spec is returned unchanged.

    Parameters
    ----------
    spec : str
        ``path/to/file.py:ClassName`` or ``package.module:ClassName``.
    folder : path, optional
        The folder a relative file path is relative to (a sweep's spec file's folder).

    Returns
    -------
    str
    """
    where, sep, cls = spec.rpartition(":")
    if not sep or not (where.endswith(".py") or "/" in where or "\\" in where):
        return spec
    path = Path(where).expanduser()
    if not path.is_absolute():
        path = Path(folder or Path.cwd()) / path
    return f"{path.resolve()}:{cls}"


def user_controllers(specs: Sequence[str], params: Params) -> tuple[UserController, ...]:
    """The user's controllers of ``aeotts reproduce --controller``, each loaded and built
    once now, in the headline variant, so that a bad spec stops the study before any case.

    Parameters
    ----------
    specs : sequence of str
        ``path/to/file.py:ClassName`` (relative to the working folder) or
        ``package.module:ClassName``, each once.
    params : Params
        The study's base parameter set (the headline variant is applied to it).

    Returns
    -------
    tuple of UserController

    Raises
    ------
    ParamError
        A spec that does not load (:func:`aeotts_mj.control.interface.load_controller`), a class
        whose constructor raises, a label that is a built-in controller's name or another
        user controller's.
    """
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    hp = apply_overrides(params, head.overrides, origin=f"study variant {HEADLINE}")
    period = hp.sim.timestep * hp.sim.control_substeps
    out: list[UserController] = []
    for spec in specs:
        full = absolute_spec(spec)
        cls = load_controller(full)
        controller_factory(cls)("", hp, period)          # a constructor that raises: ParamError now
        label = controller_file_label(cls)
        if label in CONTROLLERS:
            raise ParamError(f"controller {spec!r}: its name {label!r} is a built-in controller's; give the class "
                             f"another name (its 'name' attribute)")
        if any(u.label == label for u in out):
            raise ParamError(f"controller {spec!r}: another --controller has the same name {label!r}")
        out.append(UserController(label, full, cls.__name__))
    return tuple(out)


def user_tasks(params: Params, users: Sequence[UserController], seed: int, folder: str | None,
               record: bool) -> list[tuple]:
    """The study's cases of the user controllers (:func:`_run_case`'s arguments): each in
    the headline variant, every condition at ``seed`` (the tables, with ``folder``), and at
    every other seed of :data:`SPREAD_SEEDS` (the seed spread, metrics only).

    Parameters
    ----------
    params : Params
        The study's base parameter set.
    users : sequence of UserController
        The user controllers (:func:`user_controllers`).
    seed : int
        The tables' seed.
    folder : str, optional
        The partial output folder the tables' cases write their CSVs to.
    record : bool
        Whether the tables' cases write Rerun recordings.
    """
    head = {v.name: v for v in VARIANTS}[HEADLINE]
    out = [(params, head, c, u.label, seed, folder, record, u.spec) for u in users for c in PAPER_CONDITIONS]
    out += [(params, head, c, u.label, sd, None, False, u.spec) for u in users for c in PAPER_CONDITIONS
            for sd in SPREAD_SEEDS if sd != seed]
    return out


def _failed_metrics(condition: str, controller: str, seed: int, failure: str) -> dict[str, Any]:
    """The metrics of a case that could not start (a user's constructor that raised in a worker)."""
    return {"condition": condition, "controller": controller, "seed": seed, "peak_nlg_force_N": math.nan,
            "rms_nlg_force_N": math.nan, "braking_distance_m": None, "stopped": False, "partial": True,
            "failure": failure}


@dataclass
class CaseResult:
    """One case of the study, as a worker returns it.

    Parameters
    ----------
    variant : str
        The variant's name.
    condition : str
        The condition.
    controller : str
        The controller's name or a user controller's label.
    metrics : dict
        The run's metrics (``Result.metrics``) plus ``variant`` and ``onset_s`` [s].
    columns : dict of str to numpy.ndarray
        The columns the figures need (empty for a seed-spread case or a case that could
        not start).
    outputs : list of str
        Files written, relative to the output folder (CSV, recording).
    """

    variant: str
    condition: str
    controller: str
    metrics: dict[str, Any]
    columns: dict[str, np.ndarray]
    outputs: list[str]


def _run_case(args) -> CaseResult:
    """Worker: one case. With a partial ``folder`` its CSV (and, for the headline, its Rerun
    recording) are written there and the figure columns kept; with ``folder=None`` (a
    seed-spread case) only its metrics are returned."""
    base, variant, condition, controller, seed, folder, record, spec = args
    params = apply_overrides(base, variant.overrides, origin=f"study variant {variant.name}")
    try:
        sim = Simulation(params, condition, spec or controller, seed)
    except ParamError as exc:
        if spec is None:
            raise
        m = _failed_metrics(condition, controller, seed, str(exc)) | {"variant": variant.name, "onset_s": math.nan}
        return CaseResult(variant.name, condition, controller, m, {}, [])
    result, _ = run_keeping_partial(sim.run)
    m = result.metrics()
    m["controller"] = controller
    m["variant"] = variant.name
    m["onset_s"] = result.brake_onset_s
    if folder is None:
        return CaseResult(variant.name, condition, controller, m, {}, [])
    stem = f"{variant.name}/{condition}_{controller}"
    outputs = [str(result.write_csv(Path(folder) / "cases" / f"{stem}.csv"))]
    if record and not result.partial and variant.name == HEADLINE:
        outputs.append(str(write_recording(result, sim.am, Path(folder) / "recordings" / f"{stem}.rrd")))
    keep = ("time_s", "ft_N", "ft_est_N", "aircraft_x_m", "aircraft_x_est_m", "tug_x_m", "tug_x_est_m",
            "aircraft_speed_mps", "aircraft_speed_est_mps", "tug_speed_mps", "tug_speed_est_mps",
            "tug_front_slip", "tug_rear_slip", "tug_front_slip_target", "tug_rear_slip_target", "main_slip")
    cols = {k: result.columns[k] for k in keep if k in result.columns}
    return CaseResult(variant.name, condition, controller, m, cols,
                      [str(Path(o).relative_to(folder)) for o in outputs])


def free_folder(out: Path) -> Path:
    """``out`` if neither it nor its claim ``<out>.partial`` exists, else the first such of
    ``out-2``, ``out-3``, ... (never overwrite, never collide with a running study).

    Parameters
    ----------
    out : Path
        The output folder asked for.
    """
    for i in range(1, 10000):
        cand = out if i == 1 else out.with_name(f"{out.name}-{i}")
        if not cand.exists() and not cand.with_name(f"{cand.name}.partial").exists():
            return cand
    raise StudyError(f"no free output folder next to {out}")


def reproduce(params: Params, out: Path, jobs: int = 0, seed: int = 1, record: bool = True,
              progress: bool = True, controllers: Sequence[str] = ()) -> dict[str, Any]:
    """Run the study into ``out`` (which must not exist); return the summary dict.

    ``jobs`` worker processes (0: one per usable CPU) run the cases; more than
    ``min(cases, usable CPUs)`` are capped with a note on standard error
    (:func:`aeotts_mj.apps.batch.worker_count`).

    ``controllers``: user controllers (specs, :func:`user_controllers`), each run in the
    headline variant on every case of the tables and of the seed spread, as its own row
    beside the paper's methods. A case whose controller fails (its ``step`` raises or
    returns an invalid command) is kept with its partial metrics and listed in the
    summary's ``failed_cases``; the study still completes.

    Parameters
    ----------
    params : Params
        The study's base parameter set (every variant's overrides apply to it).
    out : Path
        The output folder; written as ``<out>.partial`` and renamed when complete.
    jobs : int
        Worker processes (0: one per usable CPU).
    seed : int
        The seed of the tables' cases.
    record : bool
        Write the headline variant's Rerun recordings.
    progress : bool
        Progress lines on standard error.
    controllers : sequence of str
        User controller specs (``path/to/file.py:ClassName`` or ``package.module:ClassName``).

    Raises
    ------
    StudyError
        ``out`` exists, another run claims it (``<out>.partial``), the folder cannot be
        created, or ``jobs`` is out of range.
    ParamError
        A user controller that does not load or build (before anything is written).
    """
    users = user_controllers(controllers, params)
    out = Path(out)
    if out.exists():
        raise StudyError(f"output folder {out} exists; choose another --out (results are never overwritten)")
    partial = out.with_name(f"{out.name}.partial")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        claim_folder(partial, out)
    except ClaimError as exc:
        raise StudyError(str(exc)) from None
    except OSError as exc:
        raise StudyError(f"cannot create output folder {partial}: {exc.strerror or exc}") from None
    if progress:
        print(f"aeotts reproduce: writing {out} (into {partial} until complete)", file=sys.stderr)
    try:
        summary = _reproduce_into(params, partial, jobs, seed, record, progress, users)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    (partial / CLAIM_PID_FILE).unlink()
    try:
        os.rename(partial, out)
    except OSError as exc:  # out appeared meanwhile (not through a claim): keep the results
        raise StudyError(f"cannot rename {partial} to {out} ({exc.strerror or exc}); the complete study is "
                         f"in {partial}") from None
    summary["out"] = str(out)
    return summary


def _stop_pool(ex: ProcessPoolExecutor) -> None:
    """Cancel the pending cases and stop the worker processes now (not after their cases)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(WORKER_STOP_S)
        if p.is_alive():
            p.kill()
            p.join(WORKER_STOP_S)


def _reproduce_into(params: Params, partial: Path, jobs: int, seed: int, record: bool,
                    progress: bool, users: Sequence[UserController] = ()) -> dict[str, Any]:
    (partial / "cases").mkdir()
    (partial / "recordings").mkdir()
    for v in VARIANTS:
        (partial / "cases" / v.name).mkdir()
    t0 = time.perf_counter()
    tasks = [(params, v, c, k, seed, str(partial), record, None) for v in VARIANTS for c, k in CASES]
    tasks += user_tasks(params, users, seed, str(partial), record)
    by_name = {v.name: v for v in VARIANTS}
    tasks += [(params, by_name[vn], c, k, sd, None, False, None) for vn in SPREAD_VARIANTS for c in PAPER_CONDITIONS
              for k in METHODS for sd in SPREAD_SEEDS if sd != seed]
    grid = requirement_variants(params)
    req = {v.name: (vn, rate, s) for v, vn, rate, s in grid}
    tasks += [(params, v, REQUIREMENT_CONDITION, "opt-fuzzy", sd, None, False, None) for v, *_ in grid
              for sd in SPREAD_SEEDS]
    attr = {v.name: who for v, who in attribution_variants()}
    tasks += [(params, v, "class-c", k, sd, None, False, None) for v, _ in attribution_variants() for k in METHODS
              for sd in SPREAD_SEEDS]
    lags = {v.name: lag for v, lag in brake_lag_variants(params)}
    tasks += [(params, v, c, k, sd, None, False, None) for v, _ in brake_lag_variants(params) for c in PAPER_CONDITIONS
              for k in METHODS for sd in SPREAD_SEEDS]
    onames = {v.name: label for v, label in oracle_variants()}
    tasks += oracle_tasks(params, seed)
    results: dict[tuple[str, str, str], CaseResult] = {}
    spread: dict[tuple[str, str, str, int], dict] = {}
    requirement: dict[tuple[str, float, float, int], dict] = {}
    attribution: dict[tuple[str, str, int], dict] = {}
    braking: dict[tuple[float, str, str, int], dict] = {}
    sensing: dict[tuple[str, str, str, int], dict] = {}
    failed: list[dict] = []
    user_labels = tuple(u.label for u in users)

    def collect(r: CaseResult) -> None:
        if r.metrics.get("partial"):
            failed.append({"variant": r.variant, "condition": r.condition, "controller": r.controller,
                           "seed": int(r.metrics["seed"]), "failure": r.metrics.get("failure", ""),
                           "sim_time_s": r.metrics.get("sim_time_s")})
        if r.variant in req:
            requirement[req[r.variant] + (int(r.metrics["seed"]),)] = r.metrics
            return
        if r.variant in attr:
            attribution[(attr[r.variant], r.controller, int(r.metrics["seed"]))] = r.metrics
            return
        if r.variant in lags:
            braking[(lags[r.variant], r.condition, r.controller, int(r.metrics["seed"]))] = r.metrics
            return
        if r.variant in onames:
            sensing[(onames[r.variant], r.condition, r.controller, int(r.metrics["seed"]))] = r.metrics
            return
        if int(r.metrics["seed"]) == seed:
            results[(r.variant, r.condition, r.controller)] = r
        if r.variant in SPREAD_VARIANTS and (r.controller in METHODS or r.controller in user_labels):
            spread[(r.variant, r.condition, r.controller, int(r.metrics["seed"]))] = r.metrics
    try:
        jobs = worker_count(jobs or None, len(tasks), "aeotts reproduce")
    except ValueError as exc:
        raise StudyError(str(exc)) from None
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc="aeotts reproduce", unit="case", file=sys.stderr)
    try:
        if jobs == 1:
            for t in tasks:
                collect(_run_case(t))
                if bar:
                    bar.update(1)
        else:
            with signals_deferred() as pending:
                ex = ProcessPoolExecutor(max_workers=jobs, initializer=worker_signals)
                try:
                    index = {}
                    for i, t in enumerate(tasks):
                        index[ex.submit(_run_case, t)] = i
                        pending.check()
                    todo = set(index)
                    while todo:
                        done, todo = wait(todo, timeout=SIGNAL_POLL_S, return_when=FIRST_COMPLETED)
                        for f in sorted(done, key=index.__getitem__):
                            r = f.result()
                            collect(r)
                            if bar:
                                bar.set_postfix_str(f"{r.variant}/{r.condition}/{r.controller}")
                                bar.update(1)
                        pending.check()
                except BaseException:
                    _stop_pool(ex)
                    raise
                ex.shutdown(wait=True)
    finally:
        if bar:
            bar.close()
    wall = time.perf_counter() - t0
    summary = summarise(results, wall, jobs, user_labels)
    summary["seed_spread"] = seed_spread(spread)
    summary["user_controllers"] = [{"name": u.label, "class": u.class_name, "spec": u.spec} for u in users]
    summary["user_seed_spread"] = user_seed_spread(spread, user_labels)
    summary["ranking"] = ranking(results, spread, user_labels, seed)
    summary["failed_cases"] = sorted(failed, key=lambda f: (f["variant"], f["condition"], f["controller"], f["seed"]))
    summary["estimator_requirement"] = estimator_requirement(requirement, params)
    summary["class_c_attribution"] = class_c_attribution(attribution, spread)
    summary["brake_lag_requirement"] = brake_lag_requirement(braking, spread, params)
    summary["oracle_dependence"] = oracle_dependence(oracle_cases(sensing, spread, results, params, seed),
                                                     oracle_reused(params))
    summary["seed"] = seed
    summary["preset_comparison_md"] = compare_markdown(compare())
    write_outputs(partial, results, summary)
    return summary


# ------------------------------------------------------------------ analysis
def _pct(ours: float, paper: float) -> float:
    return 100.0 * (ours - paper) / paper


def _variant_tables(res: dict) -> tuple[dict, dict, list]:
    """Tables 3, 4 and the claims for one variant; ``res[(condition, controller)]``."""
    tables3, tables4, claims = {}, {}, []
    for cond in PAPER_CONDITIONS:
        row3, row4 = {}, {}
        for i, k in enumerate(METHODS):
            m = res[(cond, k)].metrics
            row3[k] = {"peak_1e4N": m["peak_nlg_force_N"] / 1e4, "paper_peak_1e4N": PAPER_PEAK_1E4N[cond][i],
                       "peak_diff_pct": _pct(m["peak_nlg_force_N"] / 1e4, PAPER_PEAK_1E4N[cond][i]),
                       "rms_1e4N": m["rms_nlg_force_N"] / 1e4, "paper_rms_1e4N": PAPER_RMS_1E4N[cond][i],
                       "rms_diff_pct": _pct(m["rms_nlg_force_N"] / 1e4, PAPER_RMS_1E4N[cond][i])}
            row4[k] = {"distance_m": m["braking_distance_m"], "paper_distance_m": PAPER_DISTANCE_M[cond][i],
                       "diff_pct": _pct(m["braking_distance_m"], PAPER_DISTANCE_M[cond][i])}
        none = res[(cond, "none")].metrics
        row3["none"] = {"peak_1e4N": none["peak_nlg_force_N"] / 1e4, "rms_1e4N": none["rms_nlg_force_N"] / 1e4}
        row4["none"] = {"distance_m": none["braking_distance_m"]}
        tables3[cond], tables4[cond] = row3, row4
        peaks = {k: res[(cond, k)].metrics["peak_nlg_force_N"] for k in METHODS}
        rmss = {k: res[(cond, k)].metrics["rms_nlg_force_N"] for k in METHODS}
        worse = max(peaks["avg-pi"], peaks["avg-fuzzy"])
        claims.append({"condition": cond, "claim": "opt-fuzzy has the lowest peak NLG force",
                       "holds": peaks["opt-fuzzy"] < min(peaks["avg-pi"], peaks["avg-fuzzy"])})
        claims.append({"condition": cond, "claim": "opt-fuzzy has the lowest RMS NLG force",
                       "holds": rmss["opt-fuzzy"] < min(rmss["avg-pi"], rmss["avg-fuzzy"])})
        red = 1.0 - peaks["opt-fuzzy"] / worse
        claims.append({"condition": cond, "claim": "peak reduced by at least 50 % against the worse other method "
                       "(paper: 53-69 %)", "holds": red >= PEAK_REDUCTION_TARGET, "value_pct": 100 * red})
        claims.append({"condition": cond, "claim": "every method far below 'none' (peak at most half)",
                       "holds": all(p <= 0.5 * none["peak_nlg_force_N"] for p in peaks.values())})
        dist = {k: res[(cond, k)].metrics["braking_distance_m"] for k in METHODS}
        claims.append({"condition": cond, "claim": "opt-fuzzy has the shortest braking distance (paper §4.3)",
                       "holds": dist["opt-fuzzy"] <= min(dist["avg-pi"], dist["avg-fuzzy"])})
        within = all(abs(row4[k]["diff_pct"]) <= 100 * DISTANCE_TOLERANCE for k in METHODS)
        claims.append({"condition": cond, "claim": "braking distances within 10 % of Table 4", "holds": within})
    d_wet = res[("wet", "opt-fuzzy")].metrics["braking_distance_m"]
    d_std = res[("standard", "opt-fuzzy")].metrics["braking_distance_m"]
    claims.append({"condition": "wet vs standard", "claim": "wet stops are longer than dry", "holds": d_wet > d_std})
    for cond in PAPER_CONDITIONS:
        m = res[(cond, "opt-fuzzy")].metrics
        for key, claim in ESTIMATOR_CLAIMS:
            est = m.get(key, math.nan)
            claims.append({"condition": cond, "claim": claim, "holds": bool(est <= PAPER_EST_ERROR_PCT),
                           "value_pct": est})
    return tables3, tables4, claims


def _finite(x: Any) -> float:
    """``x`` as a float, NaN for None (a run that did not stop has no braking distance)."""
    return math.nan if x is None else float(x)


def _failed(m: dict) -> bool:
    """Whether a case's metrics are of a failed (partial) run."""
    return bool(m.get("partial")) or not math.isfinite(_finite(m.get("peak_nlg_force_N")))


def summarise(results: dict, wall: float, jobs: int, users: Sequence[str] = ()) -> dict[str, Any]:
    """Tables, claims and targets from the case results, per variant; the rows of the user
    controllers ``users`` (labels, headline variant) are added to the headline's Tables 3
    and 4 (``user_controller`` true, ``failed`` and ``failure`` for a failed case).

    Parameters
    ----------
    results : dict
        The tables' cases by ``(variant, condition, controller)`` (:class:`CaseResult`).
    wall : float
        Wall time of the study [s].
    jobs : int
        Worker processes used.
    users : sequence of str
        Labels of the user controllers.
    """
    # in the study's own order (variants, conditions, controllers, then the users'), not in the
    # order the worker processes finished them: results.json is the same from run to run
    order = {v.name: i for i, v in enumerate(VARIANTS)}
    ctl = {c: i for i, c in enumerate(tuple(CONTROLLERS) + tuple(users))}
    cond = {c: i for i, c in enumerate(PAPER_CONDITIONS)}
    keys = sorted(results, key=lambda k: (order.get(k[0], len(order)), cond.get(k[1], len(cond)),
                                          ctl.get(k[2], len(ctl)), k))
    cases = [results[k].metrics | {"outputs": results[k].outputs} for k in keys]
    variants = {}
    for v in VARIANTS:
        res = {(c, k): results[(v.name, c, k)] for c, k in CASES}
        t3, t4, claims = _variant_tables(res)
        variants[v.name] = {"label": v.label, "overrides": v.overrides, "ft_correction": v.ft_correction,
                            "table3": t3, "table4": t4, "claims": claims}
    head = variants[HEADLINE]
    for label in users:
        for cond in PAPER_CONDITIONS:
            m = results[(HEADLINE, cond, label)].metrics
            extra = {"user_controller": True, "failed": _failed(m), "failure": m.get("failure", "")}
            head["table3"][cond][label] = {"peak_1e4N": _finite(m.get("peak_nlg_force_N")) / 1e4,
                                           "rms_1e4N": _finite(m.get("rms_nlg_force_N")) / 1e4} | extra
            head["table4"][cond][label] = {"distance_m": m.get("braking_distance_m")} | extra
    return {"cases": cases, "headline": HEADLINE, "tables": {"table3": head["table3"], "table4": head["table4"]},
            "claims": head["claims"], "variants": variants, "wall_time_s": wall, "jobs": jobs}


def _reduction(m: dict[str, dict]) -> tuple[float, float, float]:
    """(opt-fuzzy's peak [N], the worse other method's peak [N], opt-fuzzy's reduction
    against it [%]) from one seed's case metrics per method ``m``."""
    opt = m["opt-fuzzy"]["peak_nlg_force_N"]
    worse = max(m["avg-pi"]["peak_nlg_force_N"], m["avg-fuzzy"]["peak_nlg_force_N"])
    return opt, worse, 100.0 * (1.0 - opt / worse)


RANKING_METRICS = ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m", "nlg_limit_ratio",
                   "est_peak_force_error_pct")
"""The ranking's measures of each controller: peak and RMS NLG towing force [N] (braking
window), braking distance [m], peak / F_TOW [-] (``nlg_limit_ratio``: F_TOW the limit design
tow load of 14 CFR 25.509(a)(3) for the aircraft's weight m2·g, ``assessment.f_tow_N``) and
the estimator's error at the three largest force extrema [%] (the paper's measure)."""


def _rank(rows: list[dict]) -> list[dict]:
    """``rows`` sorted by peak NLG force, lowest first, with ``rank`` 1, 2, ...; a row with
    ``failed`` true is put last without a rank (None)."""
    ok = sorted((r for r in rows if not r["failed"]), key=lambda r: (r["peak_nlg_force_N"], r["controller"]))
    bad = sorted((r for r in rows if r["failed"]), key=lambda r: r["controller"])
    return [r | {"rank": i + 1} for i, r in enumerate(ok)] + [r | {"rank": None} for r in bad]


def ranking(results: dict, spread: dict[tuple[str, str, str, int], dict], users: Sequence[str],
            seed: int) -> dict[str, Any]:
    """Every controller (the paper's :data:`METHODS` and the user controllers ``users``) on
    the same cases of the headline variant, ranked by peak NLG force per condition: at
    ``seed`` (``results[(variant, condition, controller)]``, :class:`CaseResult`), and over
    :data:`SPREAD_SEEDS` by the medians of :data:`RANKING_METRICS`
    (``spread[(variant, condition, controller, seed)]``, case metrics).

    A failed case (partial) is unranked at the table's seed; over the seeds a controller
    with a failed seed is unranked and its medians are over its complete seeds.

    Parameters
    ----------
    results : dict
        The tables' cases by ``(variant, condition, controller)``.
    spread : dict
        The seed spread's case metrics by ``(variant, condition, controller, seed)``.
    users : sequence of str
        Labels of the user controllers.
    seed : int
        The tables' seed.

    Returns
    -------
    dict
        ``variant``, ``seed``, ``seeds``, ``f_tow_N`` (F_TOW [N]), ``metrics``,
        ``conditions`` and ``over_seeds`` (per condition a list of rows: ``rank``,
        ``controller``, ``user_controller``, ``failed``, the measures, and over the seeds
        ``failed_seeds``).
    """
    ctrls = list(METHODS) + list(users)
    f_tow = [m.get("f_tow_N") for m in spread.values() if m.get("f_tow_N")]
    out: dict[str, Any] = {"variant": HEADLINE, "seed": seed, "seeds": list(SPREAD_SEEDS),
                           "f_tow_N": f_tow[0] if f_tow else None, "metrics": list(RANKING_METRICS),
                           "conditions": {}, "over_seeds": {}}
    for cond in PAPER_CONDITIONS:
        rows = []
        for k in ctrls:
            m = results[(HEADLINE, cond, k)].metrics
            rows.append({"controller": k, "user_controller": k not in METHODS, "failed": _failed(m),
                         "failure": m.get("failure", "")} | {key: _finite(m.get(key)) for key in RANKING_METRICS})
        out["conditions"][cond] = _rank(rows)
        rows = []
        for k in ctrls:
            ms = [spread[(HEADLINE, cond, k, sd)] for sd in SPREAD_SEEDS if (HEADLINE, cond, k, sd) in spread]
            bad = [int(m["seed"]) for m in ms if _failed(m)]
            good = [m for m in ms if not _failed(m)]
            med = {}
            for key in RANKING_METRICS:
                vals = [_finite(m.get(key)) for m in good]
                vals = [x for x in vals if math.isfinite(x)]
                med[key] = float(np.median(vals)) if vals else math.nan
            rows.append({"controller": k, "user_controller": k not in METHODS,
                         "failed": bool(bad) or len(ms) < len(SPREAD_SEEDS), "failed_seeds": bad} | med)
        out["over_seeds"][cond] = _rank(rows)
    return out


def user_seed_spread(spread: dict[tuple[str, str, str, int], dict], users: Sequence[str]) -> dict[str, Any]:
    """Per user controller and condition over :data:`SPREAD_SEEDS` (headline variant): its
    peak NLG force [N] per seed and their median, its peak reduction [%] against the worse
    of avg-pi and avg-fuzzy (opt-fuzzy's measure in the seed spread), whether it has the
    lowest peak of the paper's three and itself, the estimator's error and the failed seeds.

    Parameters
    ----------
    spread : dict
        The seed spread's case metrics by ``(variant, condition, controller, seed)``.
    users : sequence of str
        Labels of the user controllers.
    """
    out: dict[str, Any] = {}
    for label in users:
        out[label] = {}
        for cond in PAPER_CONDITIONS:
            peak, red, lowest, est, bad = [], [], [], [], []
            for sd in SPREAD_SEEDS:
                m = spread[(HEADLINE, cond, label, sd)]
                p = _finite(m.get("peak_nlg_force_N"))
                others = {k: spread[(HEADLINE, cond, k, sd)]["peak_nlg_force_N"] for k in METHODS}
                peak.append(p)
                red.append(100.0 * (1.0 - p / max(others["avg-pi"], others["avg-fuzzy"])))
                lowest.append(bool(p < min(others.values())) and not _failed(m))
                est.append(_finite(m.get("est_peak_force_error_pct")))
                if _failed(m):
                    bad.append(sd)
            fin = [x for x in peak if math.isfinite(x)]
            out[label][cond] = {"seeds": list(SPREAD_SEEDS), "peak_nlg_force_N": peak,
                                "peak_median_N": float(np.median(fin)) if fin else math.nan,
                                "reduction_pct": red, "lowest_peak": lowest,
                                "est_peak_force_error_pct": est, "failed_seeds": bad}
    return out


def seed_spread(spread: dict[tuple[str, str, str, int], dict]) -> dict[str, Any]:
    """Per spread variant and condition, over :data:`SPREAD_SEEDS`: opt-fuzzy's peak
    reduction against the worse other method, whether opt-fuzzy has the lowest peak and
    RMS, and the estimator's two measures (:data:`ESTIMATOR_MEASURES`).

    Parameters
    ----------
    spread : dict
        The seed spread's case metrics by ``(variant, condition, controller, seed)``.
    """
    out: dict[str, Any] = {}
    for vn in SPREAD_VARIANTS:
        out[vn] = {}
        for cond in PAPER_CONDITIONS:
            red, lowest_peak, lowest_rms, est3, est_cli, air = [], [], [], [], [], []
            for sd in SPREAD_SEEDS:
                m = {k: spread[(vn, cond, k, sd)] for k in METHODS}
                pk = {k: m[k]["peak_nlg_force_N"] for k in METHODS}
                rms = {k: m[k]["rms_nlg_force_N"] for k in METHODS}
                red.append(_reduction(m)[2])
                lowest_peak.append(pk["opt-fuzzy"] < min(pk["avg-pi"], pk["avg-fuzzy"]))
                lowest_rms.append(rms["opt-fuzzy"] < min(rms["avg-pi"], rms["avg-fuzzy"]))
                est3.append(m["opt-fuzzy"].get("est_peak_force_error_pct", math.nan))
                est_cli.append(m["opt-fuzzy"].get("est_extrema_error_pct_of_peak", math.nan))
                air.append(m["opt-fuzzy"].get("tug_rear_airborne_pct", math.nan))
            out[vn][cond] = {"seeds": list(SPREAD_SEEDS), "reduction_pct": red,
                             "reduction_median_pct": float(np.median(red)),
                             "opt_lowest_peak": lowest_peak, "opt_lowest_rms": lowest_rms,
                             "est_peak_force_error_pct": est3,
                             "est_peak_force_error_median_pct": float(np.median(est3)),
                             "est_extrema_error_pct_of_peak": est_cli,
                             "opt_tug_rear_airborne_pct": air}
    return out


def class_c_attribution(attribution: dict[tuple[str, str, int], dict],
                        spread: dict[tuple[str, str, str, int], dict]) -> dict[str, Any]:
    """Class C, headline variant, over :data:`SPREAD_SEEDS`, with the roughness under both
    vehicles (the seed spread's cases) and under one only (``attribution[(rough_under,
    controller, seed)]``, :data:`ROUGH_UNDER`): per seed opt-fuzzy's peak, the worse other
    method's peak, the reduction between them and opt-fuzzy's rear-wheel airborne share;
    and, for reference, opt-fuzzy's peak in the standard condition (class A under both).

    Parameters
    ----------
    attribution : dict
        The attribution's case metrics by ``(rough_under, controller, seed)``.
    spread : dict
        The seed spread's case metrics by ``(variant, condition, controller, seed)``.
    """
    rows = []
    for who in ("both",) + ROUGH_UNDER:
        opt, worse, red, air = [], [], [], []
        for sd in SPREAD_SEEDS:
            m = {k: spread[(HEADLINE, "class-c", k, sd)] if who == "both" else attribution[(who, k, sd)]
                 for k in METHODS}
            o, w, r = _reduction(m)
            opt.append(o)
            worse.append(w)
            red.append(r)
            air.append(m["opt-fuzzy"].get("tug_rear_airborne_pct", math.nan))
        rows.append({"rough_under": who, "seeds": list(SPREAD_SEEDS), "opt_peak_N": opt,
                     "opt_peak_median_N": float(np.median(opt)), "opt_peak_mean_N": float(np.mean(opt)),
                     "worse_other_peak_N": worse,
                     "worse_other_peak_median_N": float(np.median(worse)), "reduction_pct": red,
                     "reduction_median_pct": float(np.median(red)), "opt_tug_rear_airborne_pct": air})
    std = [spread[(HEADLINE, "standard", "opt-fuzzy", sd)]["peak_nlg_force_N"] for sd in SPREAD_SEEDS]
    return {"variant": HEADLINE, "rows": rows, "standard_opt_peak_N": std,
            "standard_opt_peak_median_N": float(np.median(std)), "standard_opt_peak_mean_N": float(np.mean(std))}


def brake_lag_requirement(braking: dict[tuple[float, str, str, int], dict],
                          spread: dict[tuple[str, str, str, int], dict], params: Params) -> dict[str, Any]:
    """Opt-fuzzy's reduction against the worse other method per tug brake lag and condition
    over :data:`SPREAD_SEEDS` (headline variant): at the chosen lag of ``params`` from the
    seed spread, at each of :data:`BRAKE_LAGS` from ``braking[(lag, condition, controller,
    seed)]``; and the largest lag at which every condition's median meets the target (None
    if none does).

    Parameters
    ----------
    braking : dict
        The brake-lag cases' metrics by ``(lag [s], condition, controller, seed)``.
    spread : dict
        The seed spread's case metrics by ``(variant, condition, controller, seed)``.
    params : Params
        The study's base parameter set (its ``brakes.tug_time_constant`` [s] is the chosen lag).
    """
    chosen = float(params.brakes.tug_time_constant)
    rows, meets = [], []
    for lag in [chosen] + [lag for _, lag in brake_lag_variants(params)]:
        row: dict[str, Any] = {"tug_time_constant_s": lag, "chosen": lag == chosen, "conditions": {}}
        for cond in PAPER_CONDITIONS:
            red, opt = [], []
            for sd in SPREAD_SEEDS:
                m = {k: spread[(HEADLINE, cond, k, sd)] if lag == chosen else braking[(lag, cond, k, sd)]
                     for k in METHODS}
                o, _, r = _reduction(m)
                red.append(r)
                opt.append(o)
            row["conditions"][cond] = {"reduction_pct": red, "reduction_median_pct": float(np.median(red)),
                                       "opt_peak_N": opt}
        if all(c["reduction_median_pct"] >= 100.0 * PEAK_REDUCTION_TARGET for c in row["conditions"].values()):
            meets.append(lag)
        rows.append(row)
    return {"variant": HEADLINE, "seeds": list(SPREAD_SEEDS), "target_pct": 100.0 * PEAK_REDUCTION_TARGET,
            "rows": rows, "largest_lag_meeting_target_s": max(meets) if meets else None}


def _brake_lag_markdown(bl: dict[str, Any]) -> list[str]:
    L = ["## What issue 7's 50 % takes of the tug's brake", "",
         f"Variant {bl['variant']}, the three methods, seeds " + ", ".join(map(str, bl["seeds"])) + ": opt-fuzzy's "
         "peak reduction against the worse other method, median over the seeds (per seed in brackets), in %, "
         "against the tug brake's first-order lag `brakes.tug_time_constant`; each lag has its own "
         "Ziegler-Nichols gains. **Bold**: the median meets the target of "
         f"{bl['target_pct']:.0f} %.", "",
         "| tug brake lag | " + " | ".join(PAPER_CONDITIONS) + " |", "|---|" + "---|" * len(PAPER_CONDITIONS)]
    for row in bl["rows"]:
        cells = []
        for cond in PAPER_CONDITIONS:
            c = row["conditions"][cond]
            txt = f"{c['reduction_median_pct']:.0f} (" + ", ".join(f"{x:.0f}" for x in c["reduction_pct"]) + ")"
            cells.append(f"**{txt}**" if c["reduction_median_pct"] >= bl["target_pct"] else txt)
        name = f"{row['tug_time_constant_s'] * 1e3:g} ms" + (" (chosen)" if row["chosen"] else "")
        L.append(f"| {name} | " + " | ".join(cells) + " |")
    lag = bl["largest_lag_meeting_target_s"]
    L += ["", ("* Every condition meets it on the median with a brake lag of at most "
               f"{lag * 1e3:g} ms." if lag is not None else "* No brake lag of the table meets it in every condition.")]
    return L + [""]


ORACLE_METRICS = ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m", "est_peak_force_error_pct",
                  "est_extrema_error_pct_of_peak", "load_est_rmse_tug_front_N", "load_est_rmse_tug_rear_N",
                  "mu_est_error_pct", "mu_excited_pct", "onset_detect_delay_s")
"""The measures of the section on the oracle, per case and as medians over the seeds: peak
and RMS NLG towing force [N], braking distance [m], the estimator's two measures
(:data:`ESTIMATOR_MEASURES`) [%], and the onboard estimates' errors (``aeotts run --json``;
NaN under ``oracle``, which has no estimates of them): the tug axles' load RMSE [N], the
peak-friction estimate's RMS error [%] and excited share [%], and the onset detection's
delay [s]."""


def _oracle_value(m: dict, key: str) -> float:
    """One of :data:`ORACLE_METRICS` of a case's metrics ``m`` (NaN when it has none)."""
    if key.startswith("load_est_rmse_"):
        return _finite((m.get("load_est_rmse_N") or {}).get(key[len("load_est_rmse_"):-len("_N")]))
    return _finite(m.get(key))


def oracle_cases(sensing: dict[tuple[str, str, str, int], dict], spread: dict[tuple[str, str, str, int], dict],
                 results: dict, params: Params, seed: int) -> dict[tuple[str, str, str, int], dict]:
    """Every case of the section on the oracle by ``(sensing label, condition, controller,
    seed)``: those it ran (``sensing``) and, for the row that is the headline
    (:func:`oracle_reused`), those of the seed spread (``spread[(variant, condition,
    controller, seed)]``) and of the tables (``results[(variant, condition, controller)]``,
    :class:`CaseResult`, ``none`` at ``seed``).

    Parameters
    ----------
    sensing : dict
        The section's own case metrics.
    spread : dict
        The seed spread's case metrics.
    results : dict
        The tables' cases.
    params : Params
        The study's base parameter set.
    seed : int
        The tables' seed.
    """
    out = dict(sensing)
    reused = oracle_reused(params)
    if reused is not None:
        for c in PAPER_CONDITIONS:
            for k in ORACLE_CONTROLLERS:
                for sd in SPREAD_SEEDS:
                    if _in_spread(c, k, sd, seed):
                        out[(reused, c, k, sd)] = (spread[(HEADLINE, c, k, sd)] if k in METHODS
                                                   else results[(HEADLINE, c, k)].metrics)
    return out


def _median(vals: Sequence[float]) -> float:
    """The median of the finite values of ``vals`` (NaN if there is none)."""
    ok = [x for x in vals if math.isfinite(x)]
    return float(np.median(ok)) if ok else math.nan


def _ratio(a: float, b: float) -> float:
    """``a / b``, NaN when either is not finite or ``b`` is not positive."""
    return a / b if math.isfinite(a) and math.isfinite(b) and b > 0 else math.nan


def _oracle_cell(ms: Sequence[dict]) -> dict[str, Any]:
    """One (condition, controller, sensing row) over the seeds: :data:`ORACLE_METRICS` per
    seed and their medians (a failed seed is left out of the medians), the worse of the
    estimator's two measures per seed, its worst seed and whether every seed meets
    :data:`PAPER_EST_ERROR_PCT`."""
    bad = [int(m["seed"]) for m in ms if _failed(m)]
    per = {key: [_oracle_value(m, key) for m in ms] for key in ORACLE_METRICS}
    med = {key: _median([x for x, m in zip(vals, ms) if not _failed(m)]) for key, vals in per.items()}
    e0, e1 = (per[k] for k in ESTIMATOR_MEASURES)
    worse = [max(a, b) if math.isfinite(a) and math.isfinite(b) else math.nan for a, b in zip(e0, e1)]
    # a seed without extrema: unknown
    worst = max(worse) if worse and all(math.isfinite(x) for x in worse) else math.nan
    return {"seeds": [int(m["seed"]) for m in ms], "failed_seeds": bad, "per_seed": per, "median": med,
            "est_worse_of_measures_pct": worse, "est_error_max_pct": worst,
            "est_within_target": bool(worst <= PAPER_EST_ERROR_PCT)}


def convergence_counts(times: Sequence[float | None]) -> dict[str, Any]:
    """Friction changes and how the estimate followed them: ``changes`` (every time),
    ``within_target`` (at most :data:`CONVERGENCE_TARGET_S`), ``never`` (None: not within
    10 % before the stop) and ``slowest_s``, the largest time that is not None [s] (None if
    there is none).

    Parameters
    ----------
    times : sequence of float or None
        ``mu_convergence_time_s``'s ``time_s`` of each change [s].
    """
    finite = [float(t) for t in times if t is not None]
    return {"changes": len(times), "within_target": sum(t <= CONVERGENCE_TARGET_S for t in finite),
            "never": len(times) - len(finite), "slowest_s": max(finite) if finite else None}


def _convergence(ms: Sequence[dict]) -> dict[str, Any]:
    """:func:`convergence_counts` of every friction change of the cases ``ms``."""
    return convergence_counts([c.get("time_s") for m in ms for c in (m.get("mu_convergence_time_s") or [])])


def oracle_dependence(cases: dict[tuple[str, str, str, int], dict], reused: str | None) -> dict[str, Any]:
    """What the paper's results owe to the oracle: the headline variant in every condition
    of :data:`ORACLE_CONDITIONS` over :data:`SPREAD_SEEDS`, under each sensing row of
    :data:`SENSING_ROWS`.

    * ``rows[condition][controller]``: per sensing row the measures of
      :data:`ORACLE_METRICS` per seed and their medians (``sensing``), and the onboard
      median's ratio to the oracle's for the peak and RMS NLG force and its change of the
      braking distance [m];
    * ``targets[condition]``: issue 18's targets on onboard opt-fuzzy: its median peak at
      most :data:`ONBOARD_PEAK_RATIO_TARGET` × the oracle's and :data:`UNBRAKED_SHARE_TARGET`
      of the onboard unbraked tug's, and the estimator's error within
      :data:`PAPER_EST_ERROR_PCT` on every seed (both models);
    * ``claims[sensing model][condition]``: the paper's claims under each model: opt-fuzzy's
      median reduction against the worse other method (per seed, as the seed spread) against
      :data:`PEAK_REDUCTION_TARGET`, the methods' order by median peak, the median
      distances against Table 4 (the paper's conditions; :data:`DISTANCE_TOLERANCE`) and the
      estimator target;
    * ``attribution[condition]``: opt-fuzzy's median peak under every row, its ratio to the
      oracle's and the share of the onboard excess over the oracle that each attribution
      row (:data:`ORACLE_ATTRIBUTION`) recovers.

    Parameters
    ----------
    cases : dict
        Case metrics by ``(sensing label, condition, controller, seed)``, every one
        (:func:`oracle_cases`).
    reused : str or None
        The sensing row whose paper-condition cases are the seed spread's (:func:`oracle_reused`).
    """
    labels = [label for label, *_ in SENSING_ROWS]
    rows: dict[str, dict] = {}
    for c in ORACLE_CONDITIONS:
        rows[c] = {}
        for k in ORACLE_CONTROLLERS:
            cells = {label: _oracle_cell([cases[(label, c, k, sd)] for sd in SPREAD_SEEDS])
                     for label in labels if k in oracle_controllers(label)}
            orc, onb = cells["oracle"]["median"], cells["onboard"]["median"]
            rows[c][k] = {"sensing": cells,
                          "peak_ratio_onboard_over_oracle": _ratio(onb["peak_nlg_force_N"], orc["peak_nlg_force_N"]),
                          "rms_ratio_onboard_over_oracle": _ratio(onb["rms_nlg_force_N"], orc["rms_nlg_force_N"]),
                          "distance_change_onboard_minus_oracle_m": onb["braking_distance_m"]
                          - orc["braking_distance_m"]}
    targets = {}
    for c in ORACLE_CONDITIONS:
        opt = rows[c][ATTRIBUTION_CONTROLLER]
        unbraked = rows[c]["none"]["sensing"]["onboard"]["median"]["peak_nlg_force_N"]
        share = _ratio(opt["sensing"]["onboard"]["median"]["peak_nlg_force_N"], unbraked)
        r = opt["peak_ratio_onboard_over_oracle"]
        targets[c] = {"peak_ratio_onboard_over_oracle": r, "within_ratio": bool(r <= ONBOARD_PEAK_RATIO_TARGET),
                      "unbraked_peak_median_N": unbraked, "onboard_share_of_unbraked": share,
                      "within_unbraked_share": bool(share <= UNBRAKED_SHARE_TARGET),
                      "est_error_max_pct": {s: opt["sensing"][s]["est_error_max_pct"] for s in SENSING_MODELS},
                      "est_within_target": {s: opt["sensing"][s]["est_within_target"] for s in SENSING_MODELS}}
    claims: dict[str, dict] = {}
    for s in SENSING_MODELS:
        claims[s] = {}
        for c in ORACLE_CONDITIONS:
            red = [_reduction({k: cases[(s, c, k, sd)] for k in METHODS})[2] for sd in SPREAD_SEEDS]
            med = {k: rows[c][k]["sensing"][s]["median"] for k in METHODS}
            order = sorted(METHODS, key=lambda k: (med[k]["peak_nlg_force_N"], k))
            entry: dict[str, Any] = {"reduction_pct": red, "reduction_median_pct": _median(red),
                                     "reduction_holds": bool(_median(red) >= 100.0 * PEAK_REDUCTION_TARGET),
                                     "order_by_median_peak": order, "opt_lowest_peak": order[0] == "opt-fuzzy",
                                     "est_within_target": targets[c]["est_within_target"][s]}
            if c in PAPER_DISTANCE_M:
                diff = {k: _pct(med[k]["braking_distance_m"], PAPER_DISTANCE_M[c][i]) for i, k in enumerate(METHODS)}
                entry["distance_diff_pct"] = diff
                entry["distances_within"] = all(abs(d) <= 100.0 * DISTANCE_TOLERANCE for d in diff.values())
            claims[s][c] = entry
    attribution = {}
    for c in ORACLE_CONDITIONS:
        cells = rows[c][ATTRIBUTION_CONTROLLER]["sensing"]
        peak = {label: cells[label]["median"]["peak_nlg_force_N"] for label in labels}
        o, b = peak["oracle"], peak["onboard"]
        gap = b - o
        attribution[c] = {"peak_median_N": peak, "peak_ratio_to_oracle": {lb: _ratio(x, o) for lb, x in peak.items()},
                          "gap_recovered": {lb: (b - peak[lb]) / gap if gap > 0 else math.nan
                                            for lb in ORACLE_ATTRIBUTION},
                          "reaches_ratio_target": {lb: bool(_ratio(peak[lb], o) <= ONBOARD_PEAK_RATIO_TARGET)
                                                   for lb in ORACLE_ATTRIBUTION},
                          "sensor_gap_recovered": {lb: (b - peak[lb]) / gap if gap > 0 else math.nan
                                                   for lb in ONBOARD_SENSORS},
                          "sensor_reaches_ratio_target": {lb: bool(_ratio(peak[lb], o) <= ONBOARD_PEAK_RATIO_TARGET)
                                                          for lb in ONBOARD_SENSORS},
                          "est_error_max_pct": {lb: cells[lb]["est_error_max_pct"] for lb in labels},
                          "convergence": {lb: _convergence([cases[(lb, c, ATTRIBUTION_CONTROLLER, sd)]
                                                            for sd in SPREAD_SEEDS])
                                          for lb in ("onboard",) + ONBOARD_SENSORS}}
    return {"variant": HEADLINE, "seeds": list(SPREAD_SEEDS), "conditions": list(ORACLE_CONDITIONS),
            "controllers": list(ORACLE_CONTROLLERS), "attribution_controller": ATTRIBUTION_CONTROLLER,
            "sensing_rows": [{"label": label, "sensing": over, "what": what} for label, over, what in SENSING_ROWS],
            "reused_from_seed_spread": reused,
            "target": {"peak_ratio_max": ONBOARD_PEAK_RATIO_TARGET, "unbraked_share_max": UNBRAKED_SHARE_TARGET,
                       "est_error_max_pct": PAPER_EST_ERROR_PCT,
                       "peak_reduction_min_pct": 100.0 * PEAK_REDUCTION_TARGET,
                       "distance_tolerance_pct": 100.0 * DISTANCE_TOLERANCE},
            "rows": rows, "targets": targets, "claims": claims, "attribution": attribution,
            "targets_met": all(t["within_ratio"] and t["within_unbraked_share"] and t["est_within_target"]["onboard"]
                               for t in targets.values())}


def _pair(a: float, b: float, fmt: str, scale: float = 1.0) -> str:
    """``a / b`` formatted (each divided by ``scale``), ``–`` for a missing one."""
    return f"{_num(_finite(a) / scale, fmt)} / {_num(_finite(b) / scale, fmt)}"


def _yes(ok: bool, text: str) -> str:
    """``text``, marked **no** where a target is missed."""
    return text if ok else f"**{text}, no**"


def _span(vals: Sequence[float], fmt: str) -> str:
    """``min–max`` of the finite ``vals`` formatted, ``–`` if there is none."""
    ok = [x for x in vals if math.isfinite(x)]
    return "–" if not ok else (format(min(ok), fmt) + ("" if min(ok) == max(ok) else "–" + format(max(ok), fmt)))


def _nan_for_none(x: Any) -> Any:
    """``x`` with every None (a non-finite number in results.json) as NaN, recursively."""
    if isinstance(x, dict):
        return {k: _nan_for_none(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nan_for_none(v) for v in x]
    return math.nan if x is None else x


def _oracle_markdown(od: dict[str, Any]) -> list[str]:
    """The report's section "What the paper's results owe to the oracle", every number from
    ``od`` (:func:`oracle_dependence`, in memory or as results.json holds it)."""
    od = od | {k: _nan_for_none(od[k]) for k in ("rows", "targets", "claims", "attribution")}
    conds, seeds, tg = od["conditions"], od["seeds"], od["target"]
    what = {r["label"]: r["what"] for r in od["sensing_rows"]}
    opt = od["attribution_controller"]
    L = ["## What the paper's results owe to the oracle", "",
         f"Variant {od['variant']}, the conditions " + ", ".join(conds) + ", seeds " + ", ".join(map(str, seeds))
         + f", under two sensing models (`sensing.model`, docs/sensing.md): `oracle`, {what['oracle']}; "
         f"`onboard`, {what['onboard']}. For {opt} two attribution rows: `onboard+known-loads`, "
         f"{what['onboard+known-loads']}, and `onboard+known-friction`, {what['onboard+known-friction']}. "
         "Medians over the seeds." + (f" The `{od['reused_from_seed_spread']}` cases in the paper's conditions are "
                                      "the seed spread's and the tables'." if od["reused_from_seed_spread"] else ""),
         "", "| condition | method | peak (kN) oracle / onboard | onboard / oracle | RMS (kN) oracle / onboard | "
         "distance (m) oracle / onboard | estimator error, 3 largest extrema (%) oracle / onboard | every "
         "extremum, of the peak (%) oracle / onboard | load RMSE front / rear (kN), onboard | μ* error / excited "
         "(%), onboard |", "|---|---|---|---|---|---|---|---|---|---|"]
    for c in conds:
        for k in od["controllers"]:
            r = od["rows"][c][k]
            o, b = r["sensing"]["oracle"]["median"], r["sensing"]["onboard"]["median"]
            L.append(f"| {c} | {k} | {_pair(o['peak_nlg_force_N'], b['peak_nlg_force_N'], '.1f', 1e3)} | "
                     f"{_num(r['peak_ratio_onboard_over_oracle'], '.2f')} | "
                     f"{_pair(o['rms_nlg_force_N'], b['rms_nlg_force_N'], '.1f', 1e3)} | "
                     f"{_pair(o['braking_distance_m'], b['braking_distance_m'], '.2f')} | "
                     f"{_pair(o['est_peak_force_error_pct'], b['est_peak_force_error_pct'], '.1f')} | "
                     f"{_pair(o['est_extrema_error_pct_of_peak'], b['est_extrema_error_pct_of_peak'], '.1f')} | "
                     f"{_pair(b['load_est_rmse_tug_front_N'], b['load_est_rmse_tug_rear_N'], '.2f', 1e3)} | "
                     f"{_pair(b['mu_est_error_pct'], b['mu_excited_pct'], '.0f')} |")
    L += ["", f"Issue 18's targets on onboard {opt}: its median peak at most {tg['peak_ratio_max']:g} × the "
          f"oracle's and at most {tg['unbraked_share_max']:.2f} of the unbraked tug's (`none`, onboard); the "
          f"estimator's error (the worse of its two measures) at most {tg['est_error_max_pct']:g} % on every seed "
          "(worst seed shown).", "",
          "| condition | onboard / oracle peak | onboard peak / unbraked | estimator error, worst seed (%): oracle | "
          "onboard |", "|---|---|---|---|---|"]
    for c in conds:
        t = od["targets"][c]
        L.append(f"| {c} | {_yes(t['within_ratio'], _num(t['peak_ratio_onboard_over_oracle'], '.2f'))} | "
                 f"{_yes(t['within_unbraked_share'], _num(t['onboard_share_of_unbraked'], '.2f'))} | "
                 + " | ".join(_yes(t["est_within_target"][s], _num(t["est_error_max_pct"][s], ".1f"))
                              for s in SENSING_MODELS) + " |")
    labels = [r["label"] for r in od["sensing_rows"]]
    L += ["", f"Attribution, {opt}: median peak (kN) under each row, and the share of the onboard peak's excess "
          "over the oracle's that each attribution row recovers.", "",
          "| condition | " + " | ".join(labels) + " | recovered by known loads / known friction (%) |",
          "|---|" + "---|" * (len(labels) + 1)]
    for c in conds:
        a = od["attribution"][c]
        L.append(f"| {c} | " + " | ".join(_num(a["peak_median_N"][lb] / 1e3, ".1f") for lb in labels) + " | "
                 + " / ".join(_num(100.0 * a["gap_recovered"][lb], ".0f") for lb in ORACLE_ATTRIBUTION) + " |")
    if all("sensor_gap_recovered" in od["attribution"][c] for c in conds):
        sensors = list(od["attribution"][conds[0]]["sensor_gap_recovered"])
        L += ["", f"Real sensors, {opt}: the share of the onboard excess over the oracle each optional onboard "
              f"sensor recovers, and whether it brings the median peak within {tg['peak_ratio_max']:g} × the "
              "oracle's.", "",
              "| condition | " + " | ".join(sensors) + " |", "|---|" + "---|" * len(sensors)]
        for c in conds:
            a = od["attribution"][c]
            L.append(f"| {c} | " + " | ".join(
                _yes(a["sensor_reaches_ratio_target"][lb], _num(100.0 * a["sensor_gap_recovered"][lb], ".0f") + " %")
                for lb in sensors) + " |")
    changing = [c for c in conds if any(v["changes"] for v in od["attribution"][c].get("convergence", {}).values())]
    if changing:
        rows_c = list(od["attribution"][changing[0]]["convergence"])
        L += ["", f"Friction after a change, {opt} (MuJoCo, seeds {od['seeds'][0]}-{od['seeds'][-1]}): the changes of μ* under a tug "
              f"tyre after which the estimate came within 10 % of the plant's within {CONVERGENCE_TARGET_S:g} s, "
              "of all changes (slowest; `tools/friction_convergence.py` measures both engines).", "",
              "| condition | " + " | ".join(rows_c) + " |", "|---|" + "---|" * len(rows_c)]
        for c in changing:
            cv = od["attribution"][c]["convergence"]
            L.append(f"| {c} | " + " | ".join(
                f"{cv[lb]['within_target']} of {cv[lb]['changes']} ({_num(cv[lb]['slowest_s'], '.2f')} s)"
                for lb in rows_c) + " |")
    L += [""] + _oracle_sentences(od) + [""]
    return L


def _reach_phrase(reach: Sequence[str]) -> str:
    """Which attribution rows of :data:`ORACLE_ATTRIBUTION` reach a target, in words."""
    if len(reach) == len(ORACLE_ATTRIBUTION):
        return "either alone reaches the target"
    if not reach:
        return "neither alone reaches the target"
    return ("axle-load sensing alone reaches the target" if list(reach) == [ORACLE_ATTRIBUTION[0]]
            else "a known runway friction alone reaches the target")


def _oracle_sentences(od: dict[str, Any]) -> list[str]:
    """The section's conclusions in measured numbers (bullets), from ``od``."""
    conds, tg, opt = od["conditions"], od["target"], od["attribution_controller"]
    n = len(conds)
    cl, T, A = od["claims"], od["targets"], od["attribution"]
    kl, kf = ORACLE_ATTRIBUTION

    def per_cond(f, fmt):
        return ", ".join(f"{c} {_num(f(c), fmt)}" for c in conds)
    out = []
    held = {s: sum(cl[s][c]["reduction_holds"] for c in conds) for s in SENSING_MODELS}
    out.append(f"* **Peak reduction of at least {tg['peak_reduction_min_pct']:.0f} %** ({opt} against the worse "
               "other method, median of the seeds' reductions, %): oracle "
               + per_cond(lambda c: cl["oracle"][c]["reduction_median_pct"], ".0f") + "; onboard "
               + per_cond(lambda c: cl["onboard"][c]["reduction_median_pct"], ".0f")
               + f". It holds in {held['oracle']} of {n} conditions with the oracle and in {held['onboard']} onboard.")
    low = {s: sum(cl[s][c]["opt_lowest_peak"] for c in conds) for s in SENSING_MODELS}
    diff = [c for c in conds if cl["onboard"][c]["order_by_median_peak"] != cl["oracle"][c]["order_by_median_peak"]]
    out.append(f"* **The ranking**: {opt} has the lowest median peak in {low['oracle']} of {n} conditions with the "
               f"oracle and in {low['onboard']} onboard; the onboard order of the three methods is the oracle's in "
               f"{n - len(diff)} of {n}" + ("" if not diff else " (not in " + "; ".join(
                   f"{c}: " + " < ".join(cl["onboard"][c]["order_by_median_peak"]) for c in diff) + ")")
               + ". Onboard over oracle, median peak per method over the conditions: " + "; ".join(
                   f"{k} {_span([od['rows'][c][k]['peak_ratio_onboard_over_oracle'] for c in conds], '.2f')} ×"
                   for k in METHODS) + ".")
    paper = [c for c in conds if "distances_within" in cl["oracle"][c]]
    within = {s: sum(sum(abs(d) <= tg["distance_tolerance_pct"] for d in cl[s][c]["distance_diff_pct"].values())
                     for c in paper) for s in SENSING_MODELS}
    moves = [od["rows"][c][k]["distance_change_onboard_minus_oracle_m"] for c in conds for k in METHODS]
    out.append(f"* **Braking distances within {tg['distance_tolerance_pct']:.0f} % of Table 4** (the paper's "
               f"conditions, median distances): {within['oracle']} of {len(paper) * len(METHODS)} with the oracle, "
               f"{within['onboard']} onboard; onboard changes the three methods' median distances by "
               f"{_num(min(moves), '+.2f')} to {_num(max(moves), '+.2f')} m in the {n} conditions.")
    est_ok = {s: [c for c in conds if T[c]["est_within_target"][s]] for s in SENSING_MODELS}

    def misses(s):
        bad = [c for c in conds if c not in est_ok[s]]
        return "" if not bad else " (missed in " + ", ".join(
            f"{c}: {_num(T[c]['est_error_max_pct'][s], '.1f')} %" for c in bad) + ")"
    est_kl = [A[c]["est_error_max_pct"][kl] for c in conds]
    est_kf = [A[c]["est_error_max_pct"][kf] for c in conds]
    out.append(f"* **The estimator's {tg['est_error_max_pct']:g} %** ({opt}, the worse of its two measures on "
               f"every seed) holds in {len(est_ok['oracle'])} of {n} conditions with the oracle{misses('oracle')} "
               f"and in {len(est_ok['onboard'])} onboard{misses('onboard')}. Onboard, without the main wheel's "
               "spin, the towing force is pinned by the tug's own equation of motion with the sensed brake torques "
               "and the estimated loads and friction (docs/sensing.md): with the loads known the worst seed's error "
               f"is {_span(est_kl, '.1f')} % over the conditions, with the friction known {_span(est_kf, '.1f')} %.")
    ok_r = [c for c in conds if T[c]["within_ratio"]]
    ok_u = [c for c in conds if T[c]["within_unbraked_share"]]
    out.append(f"* **Issue 18's targets**: onboard {opt}'s median peak is within {tg['peak_ratio_max']:g} × the "
               f"oracle's in {len(ok_r)} of {n} conditions (ratios: "
               + per_cond(lambda c: T[c]["peak_ratio_onboard_over_oracle"], ".2f") + f") and at most a third of the "
               f"unbraked tug's in {len(ok_u)} of {n} (shares: "
               + per_cond(lambda c: T[c]["onboard_share_of_unbraked"], ".2f") + ").")
    for c in conds:
        a = A[c]
        if not T[c]["within_unbraked_share"]:
            un = T[c]["unbraked_peak_median_N"]
            out.append(f"  * {c} misses a third of the unbraked tug's "
                       f"({_num(T[c]['onboard_share_of_unbraked'], '.2f')}; the oracle's "
                       f"{_num(_ratio(a['peak_median_N']['oracle'], un), '.2f')}): known loads give "
                       f"{_num(_ratio(a['peak_median_N'][kl], un), '.2f')}, known friction "
                       f"{_num(_ratio(a['peak_median_N'][kf], un), '.2f')}: "
                       + _reach_phrase([lb for lb in ORACLE_ATTRIBUTION
                                        if _ratio(a["peak_median_N"][lb], un) <= tg["unbraked_share_max"]])
                       + (", nor does the oracle" if _ratio(a["peak_median_N"]["oracle"], un) > tg["unbraked_share_max"]
                          else "") + ".")
        if T[c]["within_ratio"]:
            continue
        verdict = _reach_phrase([lb for lb in ORACLE_ATTRIBUTION if a["reaches_ratio_target"][lb]])
        out.append(f"  * {c} misses the {tg['peak_ratio_max']:g} × "
                   f"({_num(T[c]['peak_ratio_onboard_over_oracle'], '.2f')} ×): "
                   f"known loads bring it to {_num(a['peak_ratio_to_oracle'][kl], '.2f')} × (axle-load sensing "
                   f"recovers {_num(100.0 * a['gap_recovered'][kl], '.0f')} % of the gap), known friction to "
                   f"{_num(a['peak_ratio_to_oracle'][kf], '.2f')} × ({_num(100.0 * a['gap_recovered'][kf], '.0f')} "
                   f"%): {verdict}.")
    gl = [A[c]["gap_recovered"][kl] for c in conds]
    gf = [A[c]["gap_recovered"][kf] for c in conds]
    exc = [od["rows"][c][opt]["sensing"]["onboard"]["median"]["mu_excited_pct"] for c in conds]
    out.append(f"* **What each oracle input is worth** ({opt}'s peak): knowing the loads recovers "
               f"{_span([100 * x for x in gl], '.0f')} % of the onboard excess over the oracle (median "
               f"{_num(100 * _median(gl), '.0f')} %), knowing the friction {_span([100 * x for x in gf], '.0f')} % "
               f"(median {_num(100 * _median(gf), '.0f')} %). The friction estimate is excited in "
               f"{_span(exc, '.0f')} % of the braking window's samples (medians per condition)"
               + (": at follow-up braking's low slip it mostly stays on its conservative prior (the wet film's scale)."
                  if _median(exc) < 50.0 else "."))
    return out


def _attribution_markdown(att: dict[str, Any]) -> list[str]:
    L = ["## Class C: whose ride makes the NLG force", "",
         f"Variant {att['variant']}, class C, seeds " + ", ".join(map(str, SPREAD_SEEDS)) + ", with the "
         "runway's roughness under both vehicles or under one only (`runway.rough_under`: the other "
         "vehicle's wheels roll on the level runway). Peaks in kN; reduction: opt-fuzzy against the worse "
         "of the other two methods (target ≥ 50 %). For reference, opt-fuzzy's peak in the standard "
         "condition (class A under both): " + ", ".join(f"{x / 1e3:.1f}" for x in att["standard_opt_peak_N"])
         + f" kN (median {att['standard_opt_peak_median_N'] / 1e3:.1f}, mean "
         f"{att['standard_opt_peak_mean_N'] / 1e3:.1f}).", "",
         "| roughness under | opt-fuzzy peak per seed | median / mean | worse other method, median | "
         "reduction per seed (%) | median | tug rear wheel airborne, opt-fuzzy (%) |",
         "|---|---|---|---|---|---|---|"]
    for r in att["rows"]:
        L.append(f"| {r['rough_under']} | " + ", ".join(f"{x / 1e3:.1f}" for x in r["opt_peak_N"])
                 + f" | {r['opt_peak_median_N'] / 1e3:.1f} / {r['opt_peak_mean_N'] / 1e3:.1f} | "
                 f"{r['worse_other_peak_median_N'] / 1e3:.1f} | "
                 + ", ".join(f"{x:.0f}" for x in r["reduction_pct"]) + f" | {r['reduction_median_pct']:.0f} | "
                 + ", ".join(f"{x:.0f}" for x in r["opt_tug_rear_airborne_pct"]) + " |")
    return L + [""]


def _grid_key(variant: str, rate: float) -> str:
    """Key of one (variant, rate) row pair in ``largest_noise_scale_meeting_target``."""
    return f"{variant}@{rate:g}Hz"


def estimator_requirement(requirement: dict[tuple[str, float, float, int], dict], params: Params) -> dict[str, Any]:
    """The estimator's two measures (:data:`ESTIMATOR_MEASURES`; :data:`REQUIREMENT_CONDITION`,
    opt-fuzzy) over :data:`SPREAD_SEEDS` per requirement variant, rate and noise scale
    (``requirement[(variant, rate, scale, seed)]`` the case metrics), with the absolute error
    at the extrema; the worst of both measures and seeds (``max_pct``); per variant and
    rate the largest noise scale at which every seed meets :data:`PAPER_EST_ERROR_PCT` by
    both measures (None if none does); and the noise levels of ``params`` that the scales
    multiply.

    Parameters
    ----------
    requirement : dict
        The grid's case metrics by ``(variant, rate [Hz], noise scale, seed)``.
    params : Params
        The study's base parameter set.
    """
    cells = sorted({k[:3] for k in requirement}, key=lambda k: (REQUIREMENT_VARIANTS.index(k[0]), k[1], -k[2]))
    rows, meets = [], {}
    for vn, rate, s in cells:
        ms = [requirement[(vn, rate, s, sd)] for sd in SPREAD_SEEDS]
        per = {key: [m.get(key, math.nan) for m in ms] for key in ESTIMATOR_MEASURES}
        both = [max(vals) for vals in zip(*per.values())]
        worst = max(both) if all(math.isfinite(e) for e in both) else math.nan   # a seed without extrema: unknown
        rows.append({"variant": vn, "rate_hz": rate, "noise_scale": s, "seeds": list(SPREAD_SEEDS),
                     **per, "worst_of_measures_pct": both, "max_pct": worst,
                     "est_extrema_abs_error_N": [m.get("est_extrema_abs_error_N", math.nan) for m in ms],
                     "peak_nlg_force_N": [m["peak_nlg_force_N"] for m in ms]})
        key = _grid_key(vn, rate)
        meets.setdefault(key, None)
        if worst <= PAPER_EST_ERROR_PCT and (meets[key] is None or s > meets[key]):
            meets[key] = s
    return {"target_pct": PAPER_EST_ERROR_PCT, "condition": REQUIREMENT_CONDITION,
            "noise_scales": list(REQUIREMENT_NOISE_SCALES), "rows": rows,
            "largest_noise_scale_meeting_target": meets,
            "accel_noise_density": params.sensors.accel_noise_density,
            "wheel_speed_noise_std": params.sensors.wheel_speed_noise_std}


def _requirement_markdown(req: dict[str, Any]) -> list[str]:
    scales = req["noise_scales"]
    L = ["## What the estimator's 2.7 % takes: estimator rate and sensor noise", "",
         "The worse of the estimator's two measures (`est_peak_force_error_pct`, the paper's three largest "
         "extrema; `est_extrema_error_pct_of_peak`, every extremum above 10 % of the peak as a share of the "
         f"peak), condition {req['condition']}, opt-fuzzy, "
         "worst of seeds " + ", ".join(map(str, SPREAD_SEEDS)) + " (median in brackets), in %. "
         f"Noise × 1 is the chosen sensors ({req['accel_noise_density'] / G * 1e6:.0f} µg/√Hz accelerometers, "
         f"{req['wheel_speed_noise_std']:g} rad/s wheel speeds); both are scaled together. Rate: the estimator's; "
         "the control rate is scaled with it. **Bold**: every seed within 2.7 %.", "",
         "| variant | rate | " + " | ".join(f"noise × {s:g}" for s in scales) + " |",
         "|---|---|" + "---|" * len(scales)]
    by = {(r["variant"], r["rate_hz"], r["noise_scale"]): r for r in req["rows"]}
    pairs = list(dict.fromkeys((r["variant"], r["rate_hz"]) for r in req["rows"]))
    for vn, rate in pairs:
        cells = []
        for s in scales:
            r = by.get((vn, rate, s))
            if r is None:
                cells.append("–")
                continue
            c = f"{r['max_pct']:.1f} ({float(np.median(r['worst_of_measures_pct'])):.1f})"
            cells.append(f"**{c}**" if r["max_pct"] <= req["target_pct"] else c)
        L.append(f"| {vn} | {rate:g} Hz | " + " | ".join(cells) + " |")
    L.append("")
    meets = req["largest_noise_scale_meeting_target"]
    for vn, rate in pairs:
        L.append(f"* {vn} at {rate:g} Hz: " + _meets_phrase(meets[_grid_key(vn, rate)]) + ".")
    return L + [""]


def _meets_phrase(scale: float | None) -> str:
    """How much sensor noise still meets the estimator target on every seed, in words."""
    if scale is None:
        return "not met on every seed at any noise level, not even without noise"
    if scale == 0:
        return "met on every seed only without sensor noise"
    return f"met on every seed up to {scale:g} × the chosen sensor noise"


def _num(x: Any, fmt: str) -> str:
    """``x`` formatted, or ``–`` for None or NaN."""
    return "–" if x is None or not math.isfinite(float(x)) else format(float(x), fmt)


def _user_spread_markdown(usp: dict[str, Any]) -> list[str]:
    L = ["### Your controllers over the seeds", "",
         f"Variant {HEADLINE}, seeds " + ", ".join(map(str, SPREAD_SEEDS)) + ". Reduction: the controller's peak "
         "against the worse of avg-pi and avg-fuzzy (opt-fuzzy's measure above).", "",
         "| controller | condition | peak per seed (kN) | median (kN) | reduction per seed (%) | "
         "lowest peak of the four | estimator error at the 3 largest extrema (%) | failed seeds |",
         "|---|---|---|---|---|---|---|---|"]
    for label, conds in usp.items():
        for cond, r in conds.items():
            L.append(f"| {label} | {cond} | " + ", ".join(_num(x / 1e3, ".1f") for x in r["peak_nlg_force_N"])
                     + f" | {_num(r['peak_median_N'] / 1e3, '.1f')} | "
                     + ", ".join(_num(x, ".0f") for x in r["reduction_pct"])
                     + f" | {sum(r['lowest_peak'])}/{len(r['seeds'])} | "
                     + ", ".join(_num(x, ".1f") for x in r["est_peak_force_error_pct"])
                     + " | " + (", ".join(map(str, r["failed_seeds"])) or "none") + " |")
    return L + [""]


def _ranking_table(rows: list[dict], median: bool) -> list[str]:
    L = ["| rank | controller | peak (kN) | RMS (kN) | braking distance (m) | peak / F_TOW | "
         "estimator error (%) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        name = r["controller"] + (" (yours)" if r["user_controller"] else "")
        if r["failed"]:
            name += (f" **failed** (seeds {', '.join(map(str, r['failed_seeds']))}; medians of the others)"
                     if median and r.get("failed_seeds") else " **failed** (partial)")
        L.append(f"| {r['rank'] if r['rank'] is not None else '–'} | {name} | "
                 f"{_num(r['peak_nlg_force_N'] / 1e3, '.1f')} | {_num(r['rms_nlg_force_N'] / 1e3, '.1f')} | "
                 f"{_num(r['braking_distance_m'], '.2f')} | {_num(r['nlg_limit_ratio'], '.3f')} | "
                 f"{_num(r['est_peak_force_error_pct'], '.1f')} |")
    return L


def _ranking_markdown(rk: dict[str, Any]) -> list[str]:
    f_tow = rk.get("f_tow_N")
    L = ["## Ranking of every controller on the same cases", "",
         f"Variant {rk['variant']}: the paper's three methods and every `--controller` on the same runways and "
         "sensor noise, ranked by peak NLG towing force (lowest first). Peak and RMS over the braking window; "
         "F_TOW is the limit design tow load of 14 CFR 25.509(a)(3) for the aircraft's weight"
         + (f" ({f_tow / 1e3:.1f} kN)" if f_tow else "") + "; estimator error: the UKF's error at the three "
         "largest force extrema (`est_peak_force_error_pct`, the paper's measure). A failed case is not ranked.",
         ""]
    for cond in PAPER_CONDITIONS:
        L += [f"### {cond}, seed {rk['seed']}", ""] + _ranking_table(rk["conditions"][cond], False) + [""]
    for cond in PAPER_CONDITIONS:
        L += [f"### {cond}, medians over seeds " + ", ".join(map(str, rk["seeds"])), ""]
        L += _ranking_table(rk["over_seeds"][cond], True) + [""]
    return L


def _failed_markdown(failed: list[dict]) -> list[str]:
    L = ["## Failed cases", "",
         "A case whose controller failed (its `step` raised, or returned NaN, a negative pressure or one above "
         "the hydraulic limit) is kept with its metrics up to the failure: its CSV in `cases/` is "
         "`*.partial.csv` and starts with `# PARTIAL RESULT`, its rows above are marked failed and left out "
         "of the ranking. The rest of the study ran to the end; `aeotts reproduce` exits 3.", "",
         "| variant | condition | controller | seed | simulated time (s) | failure |", "|---|---|---|---|---|---|"]
    for f in failed:
        L.append(f"| {f['variant']} | {f['condition']} | {f['controller']} | {f['seed']} | "
                 f"{_num(f.get('sim_time_s'), '.3f')} | {f['failure']} |")
    return L + [""]


def _spread_markdown(sp: dict[str, Any]) -> list[str]:
    L = ["## Over runways and sensor noise: seeds " + ", ".join(map(str, SPREAD_SEEDS)), "",
         "Every seed is another runway profile of the same class and another noise sequence. "
         "Reduction: opt-fuzzy's peak against the worse of the other two methods (target ≥ 50 %).", "",
         "| variant | condition | reduction per seed (%) | median | opt-fuzzy lowest peak / RMS | "
         "estimator error at the 3 largest extrema (%) | estimator error at every extremum, of the peak (%) | "
         "tug rear wheel airborne, opt-fuzzy (%) |",
         "|---|---|---|---|---|---|---|---|"]
    for vn, conds in sp.items():
        for cond, r in conds.items():
            red = ", ".join(f"{x:.0f}" for x in r["reduction_pct"])
            low = f"{sum(r['opt_lowest_peak'])}/{len(r['seeds'])} / {sum(r['opt_lowest_rms'])}/{len(r['seeds'])}"
            est = ", ".join(f"{x:.1f}" for x in r["est_peak_force_error_pct"])
            cli = ", ".join(f"{x:.1f}" for x in r["est_extrema_error_pct_of_peak"])
            air = ", ".join(f"{x:.0f}" for x in r["opt_tug_rear_airborne_pct"])
            L.append(f"| {vn} | {cond} | {red} | {r['reduction_median_pct']:.0f} | {low} | {est} | {cli} | {air} |")
    return L + [""]


# ------------------------------------------------------------------- outputs
def write_outputs(folder: Path, results: dict, summary: dict) -> None:
    """Write the study's ``results.json``, ``results.csv`` (one row per case), Figures 8-10
    (headline variant) and ``report.md`` into ``folder``.

    Parameters
    ----------
    folder : Path
        The (partial) output folder.
    results : dict
        The tables' cases by ``(variant, condition, controller)`` (:class:`CaseResult`).
    summary : dict
        The study's summary (:func:`summarise` and the rest), with its ``cases``.
    """
    (folder / "results.json").write_text(json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n")
    keys: list[str] = []
    for c in summary["cases"]:
        for k in c:
            if k not in keys and k != "outputs":
                keys.append(k)
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(keys)
    for c in summary["cases"]:
        wr.writerow([c.get(k, "") for k in keys])
    (folder / "results.csv").write_text(buf.getvalue())
    head = {(c, k): r for (v, c, k), r in results.items() if v == HEADLINE}
    figures.fig8(head, folder / "fig8_standard.png")
    figures.fig9(head, folder / "fig9_nlg_force.png")
    figures.fig10(head, folder / "fig10_distance.png")
    (folder / "report.md").write_text(report_markdown(summary))


def report_markdown(summary: dict) -> str:
    """The study's ``report.md``: Tables 3 and 4 against the paper, the claims per variant,
    the seed spread, the requirements and the explanations.

    Parameters
    ----------
    summary : dict
        The study's summary, as ``results.json`` holds it.
    """
    t3, t4 = summary["tables"]["table3"], summary["tables"]["table4"]
    V = summary["variants"]
    L = ["# aeotts-mj: reproduction of Qi et al. 2025 (Symmetry 17, 2131)", "",
         f"{len(summary['cases'])} cases ({len(V)} variants × 3 conditions × 4 controllers"
         + (f", and {len(summary['user_controllers'])} user controller(s) × 3 conditions: "
            + ", ".join(f"`{u['name']}` ({u['spec']})" for u in summary["user_controllers"])
            if summary.get("user_controllers") else "") + ") at seed "
         f"{summary.get('seed', 1)}, and the seed spread, the class-C attribution, the brake-lag requirement, "
         "the estimator-requirement grid and the section on the oracle below, "
         f"{summary['jobs']} processes, "
         f"{summary['wall_time_s']:.0f} s wall time.", "",
         f"Tables 3 and 4 are the variant **{summary['headline']}**: {V[summary['headline']]['label']}. "
         "The other variants switch one modelling choice each (below).", "",
         "## Table 3: NLG towing force (1e4 N), ours vs the paper", "",
         "| condition | method | peak (ours) | peak (paper) | diff | RMS (ours) | RMS (paper) | diff |",
         "|---|---|---|---|---|---|---|---|"]
    for cond, row in t3.items():
        for k in METHODS:
            r = row[k]
            L.append(f"| {cond} | {k} | {r['peak_1e4N']:.2f} | {r['paper_peak_1e4N']:.2f} | {r['peak_diff_pct']:+.0f} % "
                     f"| {r['rms_1e4N']:.2f} | {r['paper_rms_1e4N']:.2f} | {r['rms_diff_pct']:+.0f} % |")
        L.append(f"| {cond} | none (tug not braking) | {row['none']['peak_1e4N']:.2f} | – | – "
                 f"| {row['none']['rms_1e4N']:.2f} | – | – |")
        for k, r in row.items():
            if isinstance(r, dict) and r.get("user_controller"):
                L.append(f"| {cond} | {k} (yours{', **failed**' if r['failed'] else ''}) | "
                         f"{_num(r['peak_1e4N'], '.2f')} | – | – | {_num(r['rms_1e4N'], '.2f')} | – | – |")
    L += ["", "## Table 4: braking distance (m), ours vs the paper", "",
          "| condition | method | ours | paper | diff |", "|---|---|---|---|---|"]
    for cond, row in t4.items():
        for k in METHODS:
            r = row[k]
            L.append(f"| {cond} | {k} | {r['distance_m']:.2f} | {r['paper_distance_m']:.2f} | {r['diff_pct']:+.1f} % |")
        L.append(f"| {cond} | none | {row['none']['distance_m']:.2f} | – | – |")
        for k, r in row.items():
            if isinstance(r, dict) and r.get("user_controller"):
                L.append(f"| {cond} | {k} (yours{', **failed**' if r['failed'] else ''}) | "
                         f"{_num(r['distance_m'], '.2f')} | – | – |")
    L += ["", "## The paper's claims, per variant", "",
          "| claim | condition | " + " | ".join(V) + " |", "|---|---|" + "---|" * len(V)]
    first = next(iter(V.values()))["claims"]
    for i, c in enumerate(first):
        cells = []
        for v in V.values():
            ci = v["claims"][i]
            val = f" ({ci['value_pct']:.0f} %)" if ci.get("value_pct") is not None and "value_pct" in ci else ""
            cells.append(("yes" if ci["holds"] else "**no**") + val)
        L.append(f"| {c['claim']} | {c['condition']} | " + " | ".join(cells) + " |")
    L += ["", "## Peak NLG force per variant (1e4 N: avg-pi / avg-fuzzy / opt-fuzzy)", "",
          "| variant | what it changes | " + " | ".join(PAPER_CONDITIONS) + " |", "|---|---|" + "---|" * len(PAPER_CONDITIONS)]
    for name, v in V.items():
        cells = [" / ".join(f"{v['table3'][c][k]['peak_1e4N']:.2f}" for k in METHODS) for c in PAPER_CONDITIONS]
        L.append(f"| {name} | {v['label']} | " + " | ".join(cells) + " |")
    L += [""]
    if summary.get("seed_spread"):
        L += _spread_markdown(summary["seed_spread"])
    if summary.get("user_seed_spread"):
        L += _user_spread_markdown(summary["user_seed_spread"])
    if summary.get("ranking"):
        L += _ranking_markdown(summary["ranking"])
    if summary.get("failed_cases"):
        L += _failed_markdown(summary["failed_cases"])
    if summary.get("class_c_attribution"):
        L += _attribution_markdown(summary["class_c_attribution"])
    if summary.get("brake_lag_requirement"):
        L += _brake_lag_markdown(summary["brake_lag_requirement"])
    if summary.get("estimator_requirement"):
        L += _requirement_markdown(summary["estimator_requirement"])
    if summary.get("oracle_dependence"):
        L += _oracle_markdown(summary["oracle_dependence"])
    L += ["## Why our numbers differ", "", _explanations(summary) if summary.get("seed_spread") else "", ""]
    if summary.get("preset_comparison_md"):
        L += [summary["preset_comparison_md"], ""]
    L += [
          "Figures (variant " + summary["headline"] + "): `fig8_standard.png` (paper Figure 8), "
          "`fig9_nlg_force.png` (Figure 9), `fig10_distance.png` (Figure 10). Per-case CSV in "
          "`cases/<variant>/`, Rerun recordings of the headline variant in `recordings/` "
          "(`aeotts view recordings/" + summary["headline"] + "/standard_opt-fuzzy.rrd`).", ""]
    return "\n".join(L)


EXPLANATIONS = """\
Each explanation below is measured by a variant of this study that switches one choice
(the variant table above), or by the project's tests; the modelling decisions are listed
in the project's docs/decisions.md.

* **The load split decides the ranking.** With Table 1's geometry (the PUHS seat 2 m behind
  the tug CG) the lever rule puts 5/8 of the nose-gear load, and of its growth under
  braking, on the tug's rear axle: both axles have adhesion to spare, the average
  distribution rarely saturates and the three methods end close together (variants
  `consistent*`). The paper's Eq. 6 gives the rear axle the tug-CG share instead (21 kN at
  rest): then the average distribution asks the rear wheels for more than they can grip,
  the tug cannot follow the aircraft, and the optimized distribution wins by the margins
  the paper reports (variants `paper-model*`).
* **Our Ft feedback beats the paper's methods** in every case: it lowers the peak NLG force
  by a factor of {fb_pm_min:.1f}-{fb_pm_max:.1f} in the paper's model and {fb_c_min:.1f}-{fb_c_max:.1f}
  with Table 1's geometry (per method and condition, variants `paper-model` against
  `paper-model+ft-feedback` and `consistent-as-published` against `consistent`): the
  required force m1·F3/m2 alone leaves the clamp's lightly damped 2 Hz mode and every force
  estimate error in Ft; an integral and rate feedback of the estimated Ft removes them
  (control.FtCorrection).
* **Our forces are larger than the paper's** in the paper's model: the paper's CG height of
  10 m pitches the aircraft by several degrees at 6 m/s², the main-gear load (and with it
  the aircraft's braking force) swings with the 0.45 Hz pitch mode, and the tug has to
  follow a braking force that oscillates by ±40 %. The paper's Figure 8b shows smaller
  oscillations; its vertical model is excited by the runway only (Eqs. 9-14 have no
  longitudinal forcing), which removes this coupling.
* **Braking distances** follow from the aircraft's main-tyre friction and anti-skid, which
  the paper does not give: Table 2's constants on the main tyre's own patch, an ideal slip
  servo that ramps the force to the peak adhesion in 1 s; the wet film was calibrated to
  Table 4's mean wet stop (docs/decisions.md, decision 12), so the wet distances are not independent.
* **Class C** is the tug's own ride. The tug has no suspension: on Table 1's stiff tyres,
  damped at 0.25-0.6 % of critical, its axle loads swing with the old runway, and its
  lightly loaded rear wheel is airborne for {air_min:.0f}-{air_max:.0f} % of the stop under
  opt-fuzzy over the {n} seeds and lands locked. The methods as published feed the
  aircraft's force forward and cannot hold the tug's achieved braking force on that demand.
  opt-fuzzy has the lowest peak for {c_lowpk} and the lowest RMS for {c_lowrms} of {n} seeds,
  but its reduction against the worse method is {c_pub_min:.0f}-{c_pub_max:.0f} % as published
  (median {c_pub_med:.0f} %, seed spread above) and {c_fb_min:.0f}-{c_fb_max:.0f} % with the Ft
  feedback (median {c_fb_med:.0f} %), against the paper's 53 %. Putting the roughness under one
  vehicle only (the attribution table above) says whose ride it is: under the tug only,
  opt-fuzzy's peak is {a_tug:.1f} kN on the mean of the seeds against {a_both:.1f} kN under
  both, and the median reduction {r_tug:.0f} %; under the aircraft only (the tug on a level
  runway) the peak is {a_ac:.1f} kN, as in the standard condition ({a_std:.1f} kN), and the
  reduction {r_ac:.0f} %.
  Tyres damped at 5 % of critical (variant `paper-model+damped-tyres`) cut the rear
  wheel's airborne time from {air_1:.0f} % to {air_d:.0f} % and opt-fuzzy's class-C peak from
  {c_peak:.1f} to {c_peak_d:.1f} × 1e4 N, and move the reduction from {c_red_pub:.0f} % to
  {c_red_d:.0f} % (seed {seed}): {damped_phrase}. A faster tug brake (the brake-lag table
  above, each lag with its own ZN gains) gives class-C medians of {cc_by_lag} at
  {lags_ms} ms: {lag_phrase}.
* **The estimator's error at the force extrema** depends on the accelerometer, which the
  paper does not specify. With a low-noise part (75 µg/√Hz, the default), the paper's
  measure (the three largest extrema, each error over its own extremum) is, over the {n}
  seeds, {e_std} % in the standard condition, {e_wet} % wet and {e_cc} % on class C
  (paper 1.2-2.7 %); with a consumer part (290 µg/√Hz, variant
  `paper-model+consumer-accelerometer`) {e_cons:.1f} % (standard, seed {seed}). The measure
  over every extremum above 10 % of the peak, as a share of the peak, is {p_std} / {p_wet} /
  {p_cc} % (standard / wet / class C). {misses} The rate-and-noise table above measures what
  the 2.7 % takes in the {req_cond} condition, by the worse of the two measures on every
  seed. At {rate1:g} Hz, the default rate, the paper's model: {m1_pm} (without noise the
  estimator's step alone leaves {floor1:.1f} %, a part that falls in proportion to the step,
  tests/test_estimator.py); the default preset: {m1_c}. At {rate2:g} Hz, the paper's model:
  {m2_pm}; the default preset: {m2_c}. The default preset's Ft feedback keeps the extrema at
  a few kN, so the same absolute error ({e_abs:.0f} N at the extrema in the headline's
  standard case) is a larger share."""


def _explanations(summary: dict) -> str:
    """:data:`EXPLANATIONS` with this study's measured numbers filled in."""
    sp = summary["seed_spread"]
    pub, fb = sp["paper-model"]["class-c"], sp["paper-model+ft-feedback"]["class-c"]

    def span(cond, key):
        vals = sp[HEADLINE][cond][key]
        return f"{min(vals):.1f}-{max(vals):.1f}"
    misses = []
    for vn, conds in sp.items():
        for cond, r in conds.items():
            worst = [max(r[k][i] for k in ESTIMATOR_MEASURES) for i in range(len(r["seeds"]))]
            bad = [(sd, w) for sd, w in zip(r["seeds"], worst) if w > PAPER_EST_ERROR_PCT]
            if bad:
                lo, hi = min(w for _, w in bad), max(w for _, w in bad)
                misses.append(f"{vn}, {cond}, seed{'s' if len(bad) > 1 else ''} "
                              + ", ".join(str(sd) for sd, _ in bad)
                              + (f" ({lo:.1f} %)" if len(bad) == 1 else f" ({lo:.1f}-{hi:.1f} %)"))
    miss_text = ("The target of 2.7 % by both measures holds on every seed of the seed spread's variants."
                 if not misses else "The target of 2.7 % by both measures is missed in: " + "; ".join(misses) + ".")

    def case(variant):
        return next(c for c in summary["cases"] if c["variant"] == variant and c["condition"] == "standard"
                    and c["controller"] == "opt-fuzzy")
    head = case(HEADLINE)
    V = summary["variants"]

    def c_case(variant):
        return next(c for c in summary["cases"] if c["variant"] == variant and c["condition"] == "class-c"
                    and c["controller"] == "opt-fuzzy")

    def ratios(without, with_):
        return [V[without]["table3"][c][k]["peak_1e4N"] / V[with_]["table3"][c][k]["peak_1e4N"]
                for c in PAPER_CONDITIONS for k in METHODS]
    r_pm, r_c = ratios("paper-model", "paper-model+ft-feedback"), ratios("consistent-as-published", "consistent")
    red, red_pub = ({c["condition"]: c.get("value_pct") for c in V[v]["claims"] if c["claim"].startswith("peak reduced")}
                    for v in ("paper-model+damped-tyres", HEADLINE))
    air = pub["opt_tug_rear_airborne_pct"]
    req = summary["estimator_requirement"]
    meets = req["largest_noise_scale_meeting_target"]
    rates = sorted({r["rate_hz"] for r in req["rows"]})
    rate1, rate2 = rates[0], rates[-1]
    pm, dflt = REQUIREMENT_VARIANTS
    floor1 = next(r["max_pct"] for r in req["rows"] if r["variant"] == pm and r["rate_hz"] == rate1
                  and r["noise_scale"] == 0.0)
    att = {r["rough_under"]: r for r in summary["class_c_attribution"]["rows"]}
    bl = summary["brake_lag_requirement"]
    lag_ok = bl["largest_lag_meeting_target_s"]
    lag_rows = sorted(bl["rows"], key=lambda r: -r["tug_time_constant_s"])
    return EXPLANATIONS.format(
        cc_by_lag=", ".join(f"{r['conditions']['class-c']['reduction_median_pct']:.0f} %" for r in lag_rows),
        lags_ms=", ".join(f"{r['tug_time_constant_s'] * 1e3:g}" for r in lag_rows),
        lag_phrase=(f"every condition's median meets the 50 % with a lag of at most {lag_ok * 1e3:g} ms"
                    if lag_ok is not None else "no lag of the table brings every condition's median to the 50 %"),
        damped_phrase=("damping the hops brings this seed to the target" if red["class-c"] >= 50.0
                       else "damping the hops does not bring this seed to the target"),
        c_red_pub=red_pub["class-c"],
        c_lowpk=sum(pub["opt_lowest_peak"]), c_lowrms=sum(pub["opt_lowest_rms"]),
        a_both=att["both"]["opt_peak_mean_N"] / 1e3, a_tug=att["tug"]["opt_peak_mean_N"] / 1e3,
        a_ac=att["aircraft"]["opt_peak_mean_N"] / 1e3,
        a_std=summary["class_c_attribution"]["standard_opt_peak_mean_N"] / 1e3,
        r_tug=att["tug"]["reduction_median_pct"], r_ac=att["aircraft"]["reduction_median_pct"],
        rate1=rate1, rate2=rate2, floor1=floor1,
        m1_pm=_meets_phrase(meets[_grid_key(pm, rate1)]), m1_c=_meets_phrase(meets[_grid_key(dflt, rate1)]),
        m2_pm=_meets_phrase(meets[_grid_key(pm, rate2)]), m2_c=_meets_phrase(meets[_grid_key(dflt, rate2)]),
        air_min=min(air), air_max=max(air), air_1=c_case(HEADLINE)["tug_rear_airborne_pct"],
        air_d=c_case("paper-model+damped-tyres")["tug_rear_airborne_pct"],
        c_peak=V[HEADLINE]["table3"]["class-c"]["opt-fuzzy"]["peak_1e4N"],
        c_peak_d=V["paper-model+damped-tyres"]["table3"]["class-c"]["opt-fuzzy"]["peak_1e4N"],
        c_red_d=red["class-c"],
        fb_pm_min=min(r_pm), fb_pm_max=max(r_pm), fb_c_min=min(r_c), fb_c_max=max(r_c),
        n=len(pub["seeds"]), seed=summary.get("seed", 1),
        c_pub_min=min(pub["reduction_pct"]), c_pub_max=max(pub["reduction_pct"]),
        c_pub_med=pub["reduction_median_pct"], c_fb_min=min(fb["reduction_pct"]),
        c_fb_max=max(fb["reduction_pct"]), c_fb_med=fb["reduction_median_pct"],
        e_std=span("standard", ESTIMATOR_MEASURES[0]), e_wet=span("wet", ESTIMATOR_MEASURES[0]),
        e_cc=span("class-c", ESTIMATOR_MEASURES[0]), p_std=span("standard", ESTIMATOR_MEASURES[1]),
        p_wet=span("wet", ESTIMATOR_MEASURES[1]), p_cc=span("class-c", ESTIMATOR_MEASURES[1]), misses=miss_text,
        req_cond=req["condition"],
        e_cons=case("paper-model+consumer-accelerometer")["est_peak_force_error_pct"],
        e_abs=head["est_extrema_abs_error_N"])
