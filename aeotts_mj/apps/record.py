"""Rerun recordings of a braking run: 3D scene, force arrows, time series, blueprint.

This is the one module of the package that imports ``rerun`` (rerun-sdk 0.41.0); no
``rr.`` call lives anywhere else. Everything is written headless to an ``.rrd`` file:

* **3D** (``/world/...``): the runway surface as a :class:`rr.Mesh3D` built from the
  heightfield (static: only the stretch the train uses plus a margin, decimated to at
  most ``max_runway_columns`` samples along x); every visual geom of the compiled model
  as a static box, cylinder or capsule under its body's entity
  (``/world/<body>/<geom>``, sizes read from ``model.geom_*``); each body's world pose
  as a :class:`rr.Transform3D` over time, recomputed from the ``qpos_*`` columns with
  ``mujoco.mj_kinematics`` on a private ``MjData`` (every ``pose_stride``-th sample,
  sent in columns); the NLG towing force at the nose wheel and the tyre braking and
  normal forces at each wheel contact as :class:`rr.Arrows3D` scaled by
  ``force_scale`` [m/N] (default :data:`FORCE_SCALE_M_PER_N`, 1 m per 100 kN), drawn
  just beside their tyre (:data:`ARROW_SIDE_OFFSET_M`) so that the struts do not hide
  them. The tug chassis is drawn see-through (:data:`ALPHA`) to show the clamp.
* **Time series** (``/signals/<quantity>_<unit>/<series>``): every sample of the
  result, sent with ``send_columns`` on the ``sim_time`` timeline (a duration), with
  static :class:`rr.SeriesLines` styling. Columns that are all NaN (no estimator; the
  onboard estimates under ``oracle`` sensing) are skipped; :func:`entity_paths` tells
  which paths a given result writes.
* **Blueprint** (:data:`LAYOUT`, :func:`blueprint`): the paper's Figure 8 (tug wheel
  slip with targets, Ft true vs estimated, speeds, distances) beside the 3D view, plus
  tabs for loads, brakes, sensors and the onboard estimates (each beside its truth).
  It is stored in the same file. :data:`NOT_RECORDED` names the columns that are not
  plotted, with the reason.

Importing this module imports rerun (about 0.7 s here): the CLI should import it only
when a recording is asked for.

Frames: x forward, y left, z up (MuJoCo's world frame, ``RIGHT_HAND_Z_UP``). Rerun
quaternions are (x, y, z, w); MuJoCo's are (w, x, y, z).

Force arrows (world frame, origins in m, vectors = force [N] · ``force_scale``):

* ``/world/forces/nlg_towing_force``: the force of the PUHS on the NLG,
  ``(+Ft, 0, 0)`` at the nose wheel centre (Ft > 0: NLG in tension, tug pulls forward);
* ``/world/forces/<wheel>_braking``: the road's longitudinal force on the tyre,
  ``(−F_braking, 0, 0)`` (backwards when braking);
* ``/world/forces/<wheel>_normal``: the road's normal force on the tyre,
  ``(0, 0, F_n)``; both at the contact point (wheel centre x, runway height there).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from aeotts_mj.core.errors import UserError
from aeotts_mj.core.lazy import LazyModule
from aeotts_mj.core.names import JOINTS, WHEELS

rr = LazyModule("rerun")
rrb = LazyModule("rerun.blueprint")
rr_chunk = LazyModule("rerun.chunk")
"""rerun, imported when a recording is first written or read (1.0 s, :mod:`aeotts_mj.core.lazy`)."""

__all__ = [
    "ALPHA", "ARROW_SIDE_OFFSET_M", "ENTITY_PATHS", "FORCE_SCALE_M_PER_N", "GEOMETRY", "LAYOUT", "NOT_RECORDED", "SERIES",
    "TIMELINE", "VIEW_BIND", "VIEW_NO_DISPLAY", "RecordingError",
    "blueprint", "check_rrd", "display_available", "entity_paths", "read_scalar_series",
    "recorded_entity_paths", "recording_cost", "recording_id", "view", "write_recording",
]


class RecordingError(UserError, ValueError):
    """A recording cannot be written, read or opened (missing or not an ``.rrd`` file, a
    result without the columns a recording needs, an unknown entity). The CLI maps it to
    exit code 2 (bad input)."""


TIMELINE = "sim_time"
"""The one timeline of a recording: simulated time, a duration (ns resolution)."""

FORCE_SCALE_M_PER_N = 1e-5
"""Default length of a force arrow per newton: 1 m per 100 kN (a main-gear normal load
of about 520 kN is a 5.2 m arrow, beside a 37 m fuselage)."""

VIEW_NO_DISPLAY = 1
"""What :func:`view` returns when it cannot open a viewer (no display, no X server behind
``DISPLAY``, viewer missing): ``aeotts view``'s exit code 1."""

VIEW_BIND = "127.0.0.1"
"""Address the viewer's gRPC server listens on unless ``aeotts view --bind`` says otherwise:
the loopback interface, so that opening a file does not expose a server to the network
(the ``rerun`` program's own default is ``0.0.0.0``, every interface)."""

RRD_MAGIC = b"RRF"
"""First bytes of an ``.rrd`` file (``RRF2`` for rerun 0.41)."""

# ----------------------------------------------------------------- what is drawn
GEOMETRY: dict[str, tuple[str, ...]] = {
    "tug": ("tug_chassis", "tug_cab", "puhs_front_baffle", "puhs_rear_baffle", "puhs_baseplate"),
    "tug_front_wheel": ("tug_front_tire",),
    "tug_rear_wheel": ("tug_rear_tire",),
    "aircraft": ("fuselage", "nlg_strut_upper", "mlg_strut_upper"),
    "nlg": ("nlg_strut_lower", "nose_tire"),
    "mlg": ("mlg_strut_lower",),
    "main_wheel": ("main_tire",),
}
"""Bodies drawn (each gets a ``Transform3D`` at ``/world/<body>``) and their visual
geoms (a static shape each at ``/world/<body>/<geom>``). Every geom of the compiled
model but the runway heightfield is listed (tests/test_record.py checks it). The
massless ``aircraft_frame`` carrier has no geometry and is not drawn."""

SPOKE_BODIES = ("tug_front_wheel", "tug_rear_wheel", "main_wheel")
"""Wheels that spin: a static cross on each side face (``/world/<body>/spokes``) makes
the rotation visible (a plain cylinder looks the same at every angle). The nose wheel
is clamped and does not spin."""

ALPHA = {"tug_chassis": 0.35}
"""Opacity overrides of the MJCF colours: the chassis is drawn see-through so that the
PUHS clamp, the nose wheel and the force arrows inside it show."""

ARROW_SIDE_OFFSET_M = 0.05
"""Force arrows are drawn beside the tyre they act on, at y = −(tyre half-width + this)
[m] (the default camera's side), not in the symmetry plane y = 0 where the struts and
tyres would hide them. Their x and z are the physical point of application."""

_NLG_ARROW = "/world/forces/nlg_towing_force"
_WHEEL_BODY = {"tug_front": "tug_front_wheel", "tug_rear": "tug_rear_wheel", "main": "main_wheel"}
_WHEEL_LABEL = {"tug_front": "tug front", "tug_rear": "tug rear", "main": "aircraft main"}

# Colours (RGB): one hue per wheel / vehicle; estimates and targets in a lighter tint.
_C = {
    "front": (31, 119, 180), "front_l": (140, 190, 230),
    "rear": (214, 39, 40), "rear_l": (245, 150, 150),
    "main": (44, 160, 44), "main_l": (150, 220, 150),
    "tug": (230, 140, 20), "tug_l": (250, 200, 120),
    "aircraft": (90, 90, 200), "aircraft_l": (170, 170, 240),
    "ft": (235, 235, 235), "ft_l": (255, 127, 14),
    "other": (148, 103, 189),
}

SERIES: tuple[tuple[str, str, str, str], ...] = (
    # (entity path, Result column, series name with unit, colour key)
    ("/signals/slip/tug_front", "tug_front_slip", "tug front λ1 [-]", "front"),
    ("/signals/slip/tug_front_target", "tug_front_slip_target", "tug front target λ1* [-]", "front_l"),
    ("/signals/slip/tug_rear", "tug_rear_slip", "tug rear λ2 [-]", "rear"),
    ("/signals/slip/tug_rear_target", "tug_rear_slip_target", "tug rear target λ2* [-]", "rear_l"),
    ("/signals/slip/main", "main_slip", "aircraft main λ3 [-]", "main"),
    ("/signals/slip/main_target", "main_slip_target", "aircraft anti-skid target λ3* [-]", "main_l"),
    ("/signals/nlg_force_N/true", "ft_N", "Ft true [N]", "ft"),
    ("/signals/nlg_force_N/est", "ft_est_N", "Ft estimated [N]", "ft_l"),
    ("/signals/speed_mps/tug_true", "tug_speed_mps", "tug ẋ1 true [m/s]", "tug"),
    ("/signals/speed_mps/tug_est", "tug_speed_est_mps", "tug ẋ1 estimated [m/s]", "tug_l"),
    ("/signals/speed_mps/aircraft_true", "aircraft_speed_mps", "aircraft ẋ2 true [m/s]", "aircraft"),
    ("/signals/speed_mps/aircraft_est", "aircraft_speed_est_mps", "aircraft ẋ2 estimated [m/s]", "aircraft_l"),
    ("/signals/distance_m/tug_true", "tug_x_m", "tug x1 true [m]", "tug"),
    ("/signals/distance_m/tug_est", "tug_x_est_m", "tug x1 estimated [m]", "tug_l"),
    ("/signals/distance_m/aircraft_true", "aircraft_x_m", "aircraft x2 true [m]", "aircraft"),
    ("/signals/distance_m/aircraft_est", "aircraft_x_est_m", "aircraft x2 estimated [m]", "aircraft_l"),
    ("/signals/brake_torque_Nm/tug_front", "tug_front_brake_torque_Nm", "tug front Tb1 [N·m]", "front"),
    ("/signals/brake_torque_Nm/tug_rear", "tug_rear_brake_torque_Nm", "tug rear Tb2 [N·m]", "rear"),
    ("/signals/brake_torque_Nm/main", "main_brake_torque_Nm", "aircraft main Tb3 [N·m]", "main"),
    ("/signals/normal_load_N/tug_front", "tug_front_normal_load_N", "tug front FN1 [N]", "front"),
    ("/signals/normal_load_N/tug_front_est", "tug_front_load_est_N", "tug front FN1 estimated [N]", "front_l"),
    ("/signals/normal_load_N/tug_rear", "tug_rear_normal_load_N", "tug rear FN2 [N]", "rear"),
    ("/signals/normal_load_N/tug_rear_est", "tug_rear_load_est_N", "tug rear FN2 estimated [N]", "rear_l"),
    ("/signals/normal_load_N/main", "main_normal_load_N", "aircraft main FN3 [N]", "main"),
    ("/signals/braking_force_N/tug_front", "tug_front_braking_force_N", "tug front F1 [N]", "front"),
    ("/signals/braking_force_N/tug_rear", "tug_rear_braking_force_N", "tug rear F2 [N]", "rear"),
    ("/signals/braking_force_N/main", "main_braking_force_N", "aircraft main F3 [N]", "main"),
    ("/signals/braking_force_N/tug_required", "required_force_N", "tug required F_tol [N]", "other"),
    ("/signals/brake_pressure_Pa/tug_front", "brake_pressure_front_Pa", "tug front brake pressure [Pa]", "front"),
    ("/signals/brake_pressure_Pa/tug_rear", "brake_pressure_rear_Pa", "tug rear brake pressure [Pa]", "rear"),
    ("/signals/puhs_force_N/front_baffle", "puhs_front_N", "PUHS front baffle Ft1 [N]", "front"),
    ("/signals/puhs_force_N/rear_baffle", "puhs_rear_N", "PUHS rear baffle Ft2 [N]", "rear"),
    ("/signals/puhs_force_N/baseplate", "puhs_base_N", "PUHS baseplate Ft3 [N]", "other"),
    ("/signals/puhs_force_N/vertical", "fgf_N", "PUHS vertical F_GF [N]", "ft"),
    ("/signals/accel_mps2/tug_meas", "tug_accel_meas_mps2", "tug ẍ1 measured [m/s²]", "tug"),
    ("/signals/accel_mps2/aircraft_meas", "aircraft_accel_meas_mps2", "aircraft ẍ2 measured [m/s²]", "aircraft"),
    ("/signals/omega_radps/tug_front_true", "tug_front_omega_radps", "tug front ω true [rad/s]", "front"),
    ("/signals/omega_radps/tug_front_meas", "tug_front_omega_meas_radps", "tug front ω measured [rad/s]", "front_l"),
    ("/signals/omega_radps/tug_rear_true", "tug_rear_omega_radps", "tug rear ω true [rad/s]", "rear"),
    ("/signals/omega_radps/tug_rear_meas", "tug_rear_omega_meas_radps", "tug rear ω measured [rad/s]", "rear_l"),
    ("/signals/omega_radps/main_true", "main_omega_radps", "aircraft main ω true [rad/s]", "main"),
    ("/signals/omega_radps/main_meas", "main_omega_meas_radps", "aircraft main ω measured [rad/s]", "main_l"),
    ("/signals/surface_scale/tug_front", "tug_front_surface_scale", "tug front surface scale true [-]", "front"),
    ("/signals/surface_scale/tug_front_est", "tug_front_scale_est", "tug front surface scale estimated [-]",
     "front_l"),
    ("/signals/surface_scale/tug_rear", "tug_rear_surface_scale", "tug rear surface scale true [-]", "rear"),
    ("/signals/surface_scale/tug_rear_est", "tug_rear_scale_est", "tug rear surface scale estimated [-]", "rear_l"),
    ("/signals/surface_scale/main", "main_surface_scale", "aircraft main surface scale true [-]", "main"),
    ("/signals/mu_peak/tug_front", "tug_front_mu_peak", "tug front peak friction μ1* true [-]", "front"),
    ("/signals/mu_peak/tug_front_est", "tug_front_mu_peak_est", "tug front peak friction μ1* estimated [-]",
     "front_l"),
    ("/signals/mu_peak/tug_rear", "tug_rear_mu_peak", "tug rear peak friction μ2* true [-]", "rear"),
    ("/signals/mu_peak/tug_rear_est", "tug_rear_mu_peak_est", "tug rear peak friction μ2* estimated [-]", "rear_l"),
    ("/signals/friction_excited/tug", "friction_excited", "friction estimate excited (1 yes, 0 no) [-]", "other"),
)
"""Every time series: entity path (unit in the path), the Result column it plots
sample for sample, its legend name (unit in brackets) and colour. An estimate sits under
the same entity as its truth (``<truth>_est``), so that one panel shows both. The onboard
estimates (axle loads, surface scales, peak friction, the excitation flag) are NaN under
``oracle`` sensing and at the first row under ``onboard`` (before the estimator's first
step): an all-NaN column is not written, a NaN sample is a gap in the line."""

NOT_RECORDED: dict[str, str] = {
    "time_s": "it is the sim_time timeline of every sample, not a series",
    "ft_est_valid": "its 0 rows are the NaN gaps of the estimate series (/signals/*/..._est)",
    **{c: "the 3D view draws it: the body poses at /world/<body> are rebuilt from the qpos_* columns"
       for c in ("tug_z_m", "tug_pitch_rad", "aircraft_z_m", "aircraft_pitch_rad", "nlg_strut_m", "mlg_strut_m")},
    **{f"qpos_{j}": "the body poses at /world/<body> are rebuilt from it (mujoco.mj_kinematics)" for j in JOINTS},
    **{f"{w}_bristle_m": "the LuGre bristle deflection, a tyre-model state of micrometres whose effect is the "
       "recorded braking force" for w in WHEELS},
}
"""The Result columns (core/result.py's ``COLUMNS``) that are not plotted as a series, each
with the reason; every other column is in :data:`SERIES` (tests/test_record.py checks that
the two cover ``COLUMNS`` exactly, and docs/recordings.md lists them)."""

_FORCE_ARROWS: tuple[str, ...] = (_NLG_ARROW,) + tuple(
    f"/world/forces/{w}_{kind}" for w in WHEELS for kind in ("braking", "normal"))

_PROPERTIES = ("/__properties", "/__properties/aeotts", "/__properties/provenance")
"""Rerun's recording properties (the recording name and start time) and ours (condition,
controller, seed, metrics, the drawing scales; what produced the run)."""

SPECTRUM_PATH = "/assessment/nlg_load_spectrum_kN"
"""Static bar chart: rainflow cycle counts of the NLG force (ASTM E1049) per range bin, the
bins' centres as abscissa in kN (assessment.load_spectrum)."""
SPECTRUM_BINS = 20
"""Range bins of the spectrum bar chart (equal width from 0 to the largest range)."""

ENTITY_PATHS: tuple[str, ...] = (
    _PROPERTIES
    + ("/world", "/world/runway")
    + tuple(p for b, geoms in GEOMETRY.items()
            for p in (f"/world/{b}", *(f"/world/{b}/{g}" for g in geoms),
                      *((f"/world/{b}/spokes",) if b in SPOKE_BODIES else ())))
    + _FORCE_ARROWS
    + tuple(s[0] for s in SERIES)
    + (SPECTRUM_PATH,)
)
"""Every entity path a recording can write (static and temporal), in a stable order.
A result whose column is all NaN (no estimate) skips that series: see :func:`entity_paths`."""

LAYOUT: tuple[tuple[str, tuple[tuple[str, str, tuple[str, ...]], ...]], ...] = (
    # (tab name, ((panel name, origin, contents: entity paths, empty = everything under origin), ...))
    ("Figure 8", (
        ("tug wheel slip λ [-]", "/signals/slip", ("/signals/slip/tug_front", "/signals/slip/tug_front_target",
                                                   "/signals/slip/tug_rear", "/signals/slip/tug_rear_target")),
        ("NLG force Ft [N]: true vs estimated", "/signals/nlg_force_N", ()),
        ("speed [m/s]: true vs estimated", "/signals/speed_mps", ()),
        ("distance [m]: true vs estimated", "/signals/distance_m", ()),
    )),
    ("Loads", (
        ("normal loads [N]", "/signals/normal_load_N", ()),
        ("braking forces [N]", "/signals/braking_force_N", ()),
        ("PUHS contact forces [N]", "/signals/puhs_force_N", ()),
        ("NLG force Ft [N]", "/signals/nlg_force_N", ()),
    )),
    ("Brakes", (
        ("brake torques [N·m]", "/signals/brake_torque_Nm", ()),
        ("tug brake pressures [Pa]", "/signals/brake_pressure_Pa", ()),
        ("slip of every wheel λ [-]", "/signals/slip", ()),
    )),
    ("Sensors", (
        ("accelerometers [m/s²]", "/signals/accel_mps2", ()),
        ("wheel speeds [rad/s]", "/signals/omega_radps", ()),
    )),
    ("Onboard estimates", (
        ("tug axle loads [N]: true vs estimated", "/signals/normal_load_N",
         ("/signals/normal_load_N/tug_front", "/signals/normal_load_N/tug_front_est",
          "/signals/normal_load_N/tug_rear", "/signals/normal_load_N/tug_rear_est")),
        ("surface friction scale [-]: true vs estimated", "/signals/surface_scale", ()),
        ("tug peak friction μ* [-]: true vs estimated", "/signals/mu_peak", ()),
        ("friction estimate excited [-] (1 yes, 0 no)", "/signals/friction_excited", ()),
    )),
)
"""The blueprint as data. The first tab is the paper's Figure 8 (its four panels in a
2 × 2 grid) beside the 3D view; the others are plain grids of time-series panels. The
"Onboard estimates" tab puts each onboard estimate beside its truth (under ``oracle``
sensing only the true surface scales are there: the estimates are not written)."""


# ----------------------------------------------------------------- small helpers
def _rgb(key: str) -> list[int]:
    return list(_C[key])


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) quaternion(s) → Rerun (x, y, z, w)."""
    q = np.asarray(q_wxyz, dtype=np.float64)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def _rgba_u8(rgba: np.ndarray) -> list[int]:
    return [int(round(float(c) * 255)) for c in np.clip(rgba, 0.0, 1.0)]


def _time_column(t_s: np.ndarray) -> rr.TimeColumn:
    """``sim_time`` as durations rounded to the nearest nanosecond (rerun's own float
    conversion truncates: 0.0299999999999 s would become 29 999 999 ns)."""
    ns = np.rint(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def recording_id(condition: str, controller: str, seed: int) -> str:
    """A recording id that depends only on (condition, controller, seed): a UUID-5, so
    that two recordings of the same case are recognised as the same recording.

    Parameters
    ----------
    condition : str
        The run's condition.
    controller : str
        The run's controller label.
    seed : int
        The run's seed.
    """
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"aeotts-mj/{condition}/{controller}/{int(seed)}"))


def _written_series(result) -> list[tuple[str, str, str, str]]:
    cols = result.columns
    out = []
    for s in SERIES:
        col = cols.get(s[1])
        if col is None:
            continue
        if np.all(np.isnan(np.asarray(col, dtype=np.float64))):
            continue
        out.append(s)
    return out


def entity_paths(result) -> tuple[str, ...]:
    """The entity paths :func:`write_recording` writes for ``result``: :data:`ENTITY_PATHS`
    without the series whose column is absent or all NaN.

    Parameters
    ----------
    result : Result
        The run.
    """
    skipped = {s[0] for s in SERIES} - {s[0] for s in _written_series(result)}
    return tuple(p for p in ENTITY_PATHS if p not in skipped)


# ----------------------------------------------------------------- blueprint
def blueprint(x_range_m: tuple[float, float] | None = None) -> rrb.Blueprint:
    """The layout of :data:`LAYOUT` as a Rerun blueprint.

    The first tab puts the 3D view beside the Figure 8 grid. The 3D camera is fixed
    (a side view from −y): given the x range [m] the train covers over the run, it
    frames all of it; without it, the train at rest.

    Parameters
    ----------
    x_range_m : tuple of (float, float), optional
        The x range the train covers over the run [m].
    """
    lo, hi = x_range_m if x_range_m is not None else (-40.0, 2.0)
    xc, span = 0.5 * (lo + hi), max(hi - lo, 10.0)
    eye = rrb.EyeControls3D(position=(xc, -0.62 * span, 0.18 * span), look_target=(xc, 0.0, 2.0))
    tabs = []
    for i, (tab_name, panels) in enumerate(LAYOUT):
        views = [rrb.TimeSeriesView(origin=origin, contents=list(contents) if contents else "$origin/**",
                                    name=name, plot_legend=rrb.PlotLegend(visible=True))
                 for name, origin, contents in panels]
        grid = rrb.Grid(*views, grid_columns=2, name=tab_name)
        if i == 0:
            view3d = rrb.Spatial3DView(origin="/world", name="3D: tug, PUHS, aircraft, forces", eye_controls=eye)
            tabs.append(rrb.Horizontal(view3d, grid, column_shares=[1.0, 1.2], name=tab_name))
        else:
            tabs.append(grid)
    tabs.append(rrb.BarChartView(origin=SPECTRUM_PATH, name="NLG load spectrum (rainflow)"))
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=0),
                         rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(timeline=TIMELINE, state="expanded"))


def _spectrum_bars(result) -> tuple[np.ndarray, np.ndarray, float]:
    """Cycle counts per range bin [-], bin centres [kN] and bin width [kN]."""
    spec = result.load_spectrum()
    ranges = np.array([r for r, _, _ in spec], dtype=float)
    counts = np.array([c for _, _, c in spec], dtype=float)
    top = float(ranges.max()) if ranges.size else 1.0
    edges = np.linspace(0.0, top, SPECTRUM_BINS + 1)
    hist = np.zeros(SPECTRUM_BINS)
    if ranges.size:
        idx = np.clip(np.searchsorted(edges, ranges, side="right") - 1, 0, SPECTRUM_BINS - 1)
        np.add.at(hist, idx, counts)
    width = (edges[1] - edges[0]) / 1e3
    return hist, 0.5 * (edges[:-1] + edges[1:]) / 1e3, width


# ----------------------------------------------------------------- kinematics
def _poses(result, am, stride: int):
    """World poses of the drawn bodies at every ``stride``-th sample (and the last).

    Returns (sample indices (n,), {body: xpos (n, 3) [m]}, {body: xquat (n, 4), MuJoCo
    w-x-y-z}, (lo, hi): the world x extent [m] of every geom's bounding sphere over those
    samples). Samples with a non-finite joint coordinate are left out.
    """
    m = am.mj
    cols = result.columns
    n = len(cols["time_s"])
    idx = np.arange(0, n, stride)
    if idx.size == 0 or idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    qcols = {}
    for name, adr in am.handles.qpos.items():
        key = f"qpos_{name}"
        if key not in cols:
            raise RecordingError(f"the result has no column {key!r}: cannot rebuild the body poses")
        qcols[adr] = np.asarray(cols[key], dtype=np.float64)
    ok = np.ones(idx.size, dtype=bool)
    for c in qcols.values():
        ok &= np.isfinite(c[idx])
    idx = idx[ok]
    if idx.size == 0:
        raise RecordingError("the result has no finite joint coordinates: nothing to draw")
    d = mujoco.MjData(m)
    bodies = {b: am.handles.body[b] if b in am.handles.body else _body_id(m, b) for b in GEOMETRY}
    pos = {b: np.empty((idx.size, 3)) for b in bodies}
    quat = {b: np.empty((idx.size, 4)) for b in bodies}
    gids = [g for g in range(m.ngeom) if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_HFIELD]
    rb = m.geom_rbound[gids]
    lo, hi = np.inf, -np.inf
    for k, i in enumerate(idx):
        d.qpos[:] = m.qpos0
        for adr, c in qcols.items():
            d.qpos[adr] = c[i]
        mujoco.mj_kinematics(m, d)
        for b, bid in bodies.items():
            pos[b][k] = d.xpos[bid]
            quat[b][k] = d.xquat[bid]
        gx = d.geom_xpos[gids, 0]
        lo = min(lo, float(np.min(gx - rb)))
        hi = max(hi, float(np.max(gx + rb)))
    return idx, pos, quat, (lo, hi)


def _body_id(m, name: str) -> int:
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        raise RecordingError(f"the model has no body named {name!r}")
    return int(i)


def _geom_id(m, name: str) -> int:
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    if i < 0:
        raise RecordingError(f"the model has no geom named {name!r} (record.GEOMETRY is out of date)")
    return int(i)


def _shape(m, gid: int):
    """The static Rerun archetype of MuJoCo geom ``gid``, in its body's frame."""
    gtype = int(m.geom_type[gid])
    size = np.asarray(m.geom_size[gid], dtype=np.float64)
    p = np.asarray(m.geom_pos[gid], dtype=np.float64)
    q = np.asarray(m.geom_quat[gid], dtype=np.float64)
    qx = rr.Quaternion(xyzw=_xyzw(q))
    name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, gid)
    rgba = np.array(m.geom_rgba[gid], dtype=np.float64)
    if name in ALPHA:
        rgba[3] = ALPHA[name]
    color = [_rgba_u8(rgba)]
    if gtype == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], centers=[p], quaternions=[qx], colors=color,
                          fill_mode=rr.components.FillMode.Solid, labels=[name], show_labels=False)
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        # MuJoCo and Rerun cylinders both lie along the local z axis, centred.
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[p], quaternions=[qx],
                              colors=color, fill_mode=rr.components.FillMode.Solid, labels=[name],
                              show_labels=False)
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        # MuJoCo: centred at pos, half-length size[1] along local z. Rerun: one end at the
        # translation, the capsule running along +z of its rotation.
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q)
        end = p - R.reshape(3, 3) @ np.array([0.0, 0.0, size[1]])
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[end], quaternions=[qx],
                             colors=color, fill_mode=rr.components.FillMode.Solid, labels=[name],
                             show_labels=False)
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[p], colors=color,
                               fill_mode=rr.components.FillMode.Solid)
    raise RecordingError(f"geom {name!r}: MuJoCo geom type {gtype} is not drawn by record.py")


def _spokes(m, body: str) -> rr.LineStrips3D:
    """A cross on each side face of the wheel of ``body`` (wheel frame, spin about y)."""
    (gname,) = GEOMETRY[body]
    r, hw = (float(v) for v in m.geom_size[_geom_id(m, gname)][:2])
    a, y = 0.85 * r, hw + 0.01
    strips = [[[-a, s * y, 0.0], [a, s * y, 0.0]] for s in (-1, 1)]
    strips += [[[0.0, s * y, -a], [0.0, s * y, a]] for s in (-1, 1)]
    return rr.LineStrips3D(strips, colors=[[235, 235, 235]], radii=[0.025 * r / 0.39])


def _runway_mesh(am, x_lo: float, x_hi: float, exaggeration: float, max_columns: int) -> rr.Mesh3D:
    """The runway between ``x_lo`` and ``x_hi`` [m] as a two-row triangle strip.

    The profile is constant across the runway (a planar model), so two rows at
    y = ±(hfield half-width) carry all its information; along x the heightfield samples
    are kept one in ``stride`` so that at most ``max_columns`` remain (the last sample
    of the range is always kept). z is the runway height × ``exaggeration``.
    """
    prof = am.profile
    heights = np.asarray(prof.heights, dtype=np.float64)
    x0, dx = float(prof.x0), float(prof.dx)
    n = heights.size
    j0 = int(np.clip(np.floor((x_lo - x0) / dx), 0, n - 2))
    j1 = int(np.clip(np.ceil((x_hi - x0) / dx), j0 + 1, n - 1))
    stride = max(1, int(np.ceil((j1 - j0 + 1) / max(2, max_columns))))
    j = np.arange(j0, j1 + 1, stride)
    if j[-1] != j1:
        j = np.append(j, j1)
    x = x0 + dx * j
    z = heights[j] * exaggeration
    hid = am.handles.hfield
    hw = float(am.mj.hfield_size[hid][1])
    nc = j.size
    verts = np.empty((2 * nc, 3))
    verts[:nc, 0], verts[:nc, 1], verts[:nc, 2] = x, -hw, z
    verts[nc:, 0], verts[nc:, 1], verts[nc:, 2] = x, hw, z
    slope = np.gradient(z, x)
    nrm = np.stack([-slope, np.zeros_like(slope), np.ones_like(slope)], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    normals = np.concatenate([nrm, nrm])
    a = np.arange(nc - 1)
    b = a + 1
    tri = np.concatenate([np.stack([a, b, b + nc], axis=1), np.stack([a, b + nc, a + nc], axis=1)])
    span = float(np.ptp(heights[j])) or 1.0
    shade = (95 + 90 * (heights[j] - heights[j].min()) / span).astype(np.uint8)
    rgb = np.stack([shade, shade, np.minimum(shade.astype(int) + 8, 255).astype(np.uint8)], axis=1)
    colors = np.concatenate([rgb, rgb])
    return rr.Mesh3D(vertex_positions=verts, triangle_indices=tri.astype(np.uint32), vertex_normals=normals,
                     vertex_colors=colors)


# ----------------------------------------------------------------- the recording
def _check_result(result) -> None:
    cols = getattr(result, "columns", None)
    if not isinstance(cols, dict) or "time_s" not in cols:
        raise RecordingError("not a Result: no 'time_s' column")
    if len(cols["time_s"]) == 0:
        raise RecordingError("the result has no samples: nothing to record")
    t = np.asarray(cols["time_s"], dtype=np.float64)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise RecordingError("the result's time_s column is not finite and non-decreasing")


def _property_values(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` as recording properties: numbers, booleans and strings as they are; None
    as the string ``"null"`` and anything else (lists) as its JSON text."""
    import json
    out: dict[str, Any] = {}
    for k, v in values.items():
        if v is None:
            out[k] = "null"
        elif isinstance(v, (bool, int, float, str)):
            out[k] = v
        else:
            out[k] = json.dumps(v)
    return out


def _target(path) -> Path:
    path = Path(path)
    if path.suffix != ".rrd":
        raise RecordingError(f"{path}: a Rerun recording must be named *.rrd")
    return path


def _record(rec: rr.RecordingStream, result, am, poses, *, pose_stride: int, force_scale: float,
            vertical_exaggeration: float, max_runway_columns: int, margin_m: float,
            provenance: dict[str, Any] | None = None) -> dict[str, Any]:
    m = am.mj
    cols = result.columns
    t = np.asarray(cols["time_s"], dtype=np.float64)

    # ---- properties: what this recording is
    label = f"{result.condition} / {result.controller} / seed {result.seed}"
    if getattr(result, "partial", False):
        label += " (PARTIAL)"
    rec.send_recording_name(label)
    props: dict[str, Any] = {
        "condition": result.condition, "controller": result.controller, "seed": int(result.seed),
        "brake_onset_s": float(result.brake_onset_s), "partial": bool(getattr(result, "partial", False)),
        "failure": str(getattr(result, "failure", "")), "force_scale_m_per_N": float(force_scale),
        "vertical_exaggeration": float(vertical_exaggeration), "pose_stride": int(pose_stride),
    }
    try:
        for k, v in result.metrics().items():
            if isinstance(v, (bool, int, float, str)) and k not in props:
                props[f"metric_{k}"] = v
    except Exception:  # metrics are a courtesy: a recording of a broken result is still useful
        pass
    rec.send_property("aeotts", rr.AnyValues(**props))
    rec.send_property("provenance", rr.AnyValues(**_property_values(
        provenance or {"given": False})))  # written outside `aeotts run`: nothing to say

    # ---- the NLG load spectrum (static)
    counts, centres, width = _spectrum_bars(result)
    rec.log(SPECTRUM_PATH, rr.BarChart(counts, abscissa=centres, widths=np.full(len(counts), width)), static=True)

    # ---- static 3D scene
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    idx, pos, quat, (x_lo, x_hi) = poses
    rec.log("/world/runway", _runway_mesh(am, x_lo - margin_m, x_hi + margin_m, vertical_exaggeration,
                                          max_runway_columns), static=True)
    for body, geoms in GEOMETRY.items():
        for g in geoms:
            rec.log(f"/world/{body}/{g}", _shape(m, _geom_id(m, g)), static=True)
        if body in SPOKE_BODIES:
            rec.log(f"/world/{body}/spokes", _spokes(m, body), static=True)

    # ---- body poses over time
    tcol = _time_column(t[idx])
    for body in GEOMETRY:
        rec.send_columns(f"/world/{body}", indexes=[tcol],
                         columns=rr.Transform3D.columns(translation=pos[body], quaternion=_xyzw(quat[body])))

    # ---- force arrows (world frame), at the pose samples
    def arrow(path: str, origins: np.ndarray, vectors: np.ndarray, color: list[int], label_: str) -> None:
        rec.log(path, rr.Arrows3D.from_fields(colors=[color], radii=[0.04], labels=[label_], show_labels=False),
                static=True)
        good = np.all(np.isfinite(vectors), axis=1)
        vectors = np.where(good[:, None], vectors, 0.0)
        rec.send_columns(path, indexes=[tcol], columns=rr.Arrows3D.columns(origins=origins, vectors=vectors))

    zeros = np.zeros(idx.size)

    def side(body: str) -> float:  # y of the arrows beside the tyre of ``body`` [m]
        (gname,) = [g for g in GEOMETRY[body] if g.endswith("_tire")]
        return -(float(m.geom_size[_geom_id(m, gname)][1]) + ARROW_SIDE_OFFSET_M)

    ft = np.asarray(cols["ft_N"], dtype=np.float64)[idx]
    nose = pos["nlg"].copy()
    nose[:, 1] = side("nlg")
    arrow(_NLG_ARROW, nose, np.stack([ft * force_scale, zeros, zeros], axis=1), _rgb("ft_l"),
          "NLG towing force Ft")
    for w in WHEELS:
        wc = pos[_WHEEL_BODY[w]]
        z_road = np.asarray(am.profile.height_at(wc[:, 0]), dtype=np.float64) * vertical_exaggeration
        origin = np.stack([wc[:, 0], np.full(idx.size, side(_WHEEL_BODY[w])), z_road], axis=1)
        fb = np.asarray(cols[f"{w}_braking_force_N"], dtype=np.float64)[idx]
        fn = np.asarray(cols[f"{w}_normal_load_N"], dtype=np.float64)[idx]
        key = {"tug_front": "front", "tug_rear": "rear", "main": "main"}[w]
        arrow(f"/world/forces/{w}_braking", origin, np.stack([-fb * force_scale, zeros, zeros], axis=1),
              _rgb(key), f"{_WHEEL_LABEL[w]} braking force")
        arrow(f"/world/forces/{w}_normal", origin, np.stack([zeros, zeros, fn * force_scale], axis=1),
              _rgb(key + "_l"), f"{_WHEEL_LABEL[w]} normal load")

    # ---- time series, every sample, in columns
    tfull = _time_column(t)
    written = _written_series(result)
    for path, col, name, ckey in written:
        rec.log(path, rr.SeriesLines(names=[name], colors=[_rgb(ckey)], widths=[1.5]), static=True)
        rec.send_columns(path, indexes=[tfull],
                         columns=rr.Scalars.columns(scalars=np.asarray(cols[col], dtype=np.float64)))
    return {"samples": int(t.size), "pose_samples": int(idx.size), "series": len(written),
            "runway_x_m": (x_lo - margin_m, x_hi + margin_m)}


def write_recording(result, am, path, *, app_id: str = "aeotts-mj", pose_stride: int = 1,
                    force_scale: float = FORCE_SCALE_M_PER_N, vertical_exaggeration: float = 1.0,
                    max_runway_columns: int = 2000, margin_m: float = 10.0,
                    provenance: dict[str, Any] | None = None) -> Path:
    """Write the Rerun recording of one run to ``path`` and return the path written.

    Parameters
    ----------
    result : Result
        The run (its columns, condition, controller, seed).
    am : AeottsModel
        The compiled model the run used (geometry, joint addresses, runway profile).
    path : str or Path
        Target ``*.rrd`` file. A partial result (``result.partial``) is written to
        ``*.partial.rrd`` instead, as the CSV is, and its recording name says PARTIAL.
    app_id : str
        Rerun application id (the blueprint is stored for it).
    pose_stride : int
        Body poses and force arrows are sent at every ``pose_stride``-th sample (and the
        last); the time series always get every sample.
    force_scale : float
        Arrow length per newton [m/N] (default 1e-5: 1 m per 100 kN).
    vertical_exaggeration : float
        Factor on the runway height in the mesh and the contact points (default 1; the
        bodies are not exaggerated).
    max_runway_columns : int
        At most this many heightfield samples along x in the mesh (2 triangles each).
    margin_m : float
        Runway drawn beyond the train's extent over the run, at each end [m].
    provenance : dict, optional
        What produced the run (``aeotts run``'s provenance: version, preset, parameter
        file and digest, runway, command line, sensing model), stored as the recording
        property ``provenance`` (``/__properties/provenance``).

    Notes
    -----
    The file is written atomically: the stream goes to a temporary file in the same
    directory, which is flushed, closed (the footer is written on close, not on flush)
    and renamed over ``path`` with ``os.replace``. On any error the temporary file is
    removed and ``path`` is untouched.
    """
    _check_result(result)
    path = _target(path)
    if getattr(result, "partial", False) and not path.name.endswith(".partial.rrd"):
        path = path.with_name(path.name[: -len(".rrd")] + ".partial.rrd")
    if not (isinstance(pose_stride, int) and pose_stride >= 1):
        raise RecordingError(f"pose_stride must be a positive integer, got {pose_stride!r}")
    for name, v in (("force_scale", force_scale), ("vertical_exaggeration", vertical_exaggeration),
                    ("margin_m", margin_m)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
            raise RecordingError(f"{name} must be a finite number >= 0, got {v!r}")
    if not (isinstance(max_runway_columns, int) and max_runway_columns >= 2):
        raise RecordingError(f"max_runway_columns must be an integer >= 2, got {max_runway_columns!r}")
    poses = _poses(result, am, pose_stride)
    lo, hi = poses[3]
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    rec = rr.RecordingStream(app_id, recording_id=recording_id(result.condition, result.controller, result.seed),
                             make_default=False, make_thread_default=False)
    closed = False
    try:
        rec.save(tmp, default_blueprint=blueprint((lo - margin_m, hi + margin_m)))
        _record(rec, result, am, poses, pose_stride=pose_stride, force_scale=float(force_scale),
                vertical_exaggeration=float(vertical_exaggeration), max_runway_columns=max_runway_columns,
                margin_m=float(margin_m), provenance=provenance)
        rec.flush()
        rec.disconnect()  # closes the file sink: writes the footer
        closed = True
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a recording is an ordinary file
        os.replace(tmp, path)
    finally:
        if not closed:
            try:
                rec.disconnect()
            except Exception:
                pass
        if tmp.exists():
            tmp.unlink()
    return path


# ----------------------------------------------------------------- reading back
def check_rrd(path) -> Path:
    """``path`` as a Path if it is an existing ``*.rrd`` file that starts like one, else
    :class:`RecordingError` with a one-line message.

    Parameters
    ----------
    path : str or Path
        The file to check.
    """
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such file")
    if not p.is_file():
        raise RecordingError(f"{p}: not a file")
    if p.suffix != ".rrd":
        raise RecordingError(f"{p}: not a Rerun recording (expected a *.rrd file)")
    try:
        with open(p, "rb") as fh:
            head = fh.read(len(RRD_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{p}: cannot read ({exc.strerror or exc})") from None
    if head != RRD_MAGIC:
        raise RecordingError(f"{p}: not a Rerun recording (no RRF header)")
    return p


def _reader(path) -> "rr_chunk.RrdReader":
    p = check_rrd(path)
    try:
        return rr_chunk.RrdReader(p)
    except Exception as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RecordingError(f"{p}: cannot read the recording: {msg}") from None


def recorded_entity_paths(path) -> set[str]:
    """The entity paths of the recording store of ``path`` (not the blueprint's).

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    """
    return {ch.entity_path for ch in _reader(path).stream()}


def read_scalar_series(path, entity: str, timeline: str = TIMELINE) -> tuple[np.ndarray, np.ndarray]:
    """The scalar series logged at ``entity`` in the recording ``path``, read back with
    rerun's own reader (``rerun.chunk.RrdReader``).

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    entity : str
        Entity path of the series (one of :data:`ENTITY_PATHS`).
    timeline : str
        The timeline the times are read on.

    Returns
    -------
    t : numpy.ndarray
        Times on ``timeline`` [s] (float64 from integer nanoseconds), sorted.
    values : numpy.ndarray
        The ``Scalars:scalars`` values (float64, as logged), in the same order.
    """
    ts, vs = [], []
    for ch in _reader(path).stream():
        if ch.entity_path != entity or ch.is_static:
            continue
        batch = ch.to_record_batch()
        names = batch.schema.names
        if "Scalars:scalars" not in names or timeline not in names:
            continue
        tcol = batch.column(timeline).cast("int64").to_numpy(zero_copy_only=False)
        vals = batch.column("Scalars:scalars").to_pylist()
        ts.append(np.asarray(tcol, dtype=np.int64))
        vs.append(np.array([v[0] if v else np.nan for v in vals], dtype=np.float64))
    if not ts:
        raise RecordingError(f"{path}: no scalar series at {entity!r} on timeline {timeline!r}")
    t_ns = np.concatenate(ts)
    v = np.concatenate(vs)
    order = np.argsort(t_ns, kind="stable")
    return t_ns[order] * 1e-9, v[order]


# ----------------------------------------------------------------- viewer
def display_available(env: dict | None = None) -> bool:
    """Whether a GUI can open here: on Linux (and other X11/Wayland systems) only with
    ``DISPLAY`` or ``WAYLAND_DISPLAY`` set; macOS and Windows always have one.

    Parameters
    ----------
    env : dict, optional
        The environment to look in (default ``os.environ``).
    """
    env = os.environ if env is None else env
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def _viewer_command(path: Path, bind: str = VIEW_BIND) -> list[str]:
    # The venv's own viewer: rerun-sdk ships it as the rerun_cli package. rr.spawn() has no
    # bind address (it passes only --port and extra_args), so the program is run directly.
    return [sys.executable, "-m", "rerun_cli", "--bind", bind, str(path)]


def _check_bind(bind: str) -> str:
    import ipaddress
    try:
        ipaddress.ip_address(bind)
    except ValueError:
        raise RecordingError(f"--bind {bind!r} is not an IP address (e.g. 127.0.0.1, 0.0.0.0 or ::)") from None
    return bind


def _viewer_error(stderr: str) -> str:
    """The viewer's own error line (it prints ``Error: ...`` and may still exit with 0,
    e.g. when ``DISPLAY`` names no X server), or ''."""
    for line in stderr.splitlines():
        if line.startswith("Error:"):
            return line[len("Error:"):].strip()
    return ""


def view(path, *, env: dict | None = None, bind: str = VIEW_BIND) -> int:
    """Open the Rerun viewer on ``path``, wait until it is closed, and return its exit code.

    The viewer is the one rerun-sdk installs (``python -m rerun_cli FILE``, the same
    program as the ``rerun`` command of this environment).

    A missing file, or one that is not an ``.rrd`` recording, raises
    :class:`RecordingError` (one line; the CLI maps it to exit code 2). Without a display
    (Linux with neither ``DISPLAY`` nor ``WAYLAND_DISPLAY``) nothing is started: a message
    on standard error says how to open the file elsewhere, and :data:`VIEW_NO_DISPLAY`
    (1) is returned. The viewer's gRPC server listens on ``bind`` (default
    :data:`VIEW_BIND`, the loopback interface). The viewer's own output is kept; if it
    fails (its ``Error:`` line, or a non-zero exit, e.g. ``DISPLAY=:99`` with no X server)
    one line says why and :data:`VIEW_NO_DISPLAY` is returned.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` recording.
    env : dict, optional
        The environment the viewer runs in (default ``os.environ``).
    bind : str
        Address the viewer's gRPC server listens on.
    """
    p = check_rrd(path)
    bind = _check_bind(bind)
    if not display_available(env):
        print(f"aeotts view: no display here (DISPLAY and WAYLAND_DISPLAY are unset), so the Rerun viewer "
              f"cannot open. Copy {p} to a machine with a display and run `rerun {p.name}` there "
              f"(the file was written by Rerun {rr.__version__}: pip install rerun-sdk=={rr.__version__}), or open "
              f"it in the web viewer at https://rerun.io/viewer.", file=sys.stderr)
        return VIEW_NO_DISPLAY
    cmd = _viewer_command(p, bind)
    try:
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              errors="replace", env=None if env is None else dict(env))
    except OSError as exc:
        print(f"aeotts view: cannot start the Rerun viewer ({' '.join(cmd)}): {exc}", file=sys.stderr)
        return VIEW_NO_DISPLAY
    err = _viewer_error(done.stderr or "")
    if done.returncode != 0 or err:
        reason = err or f"exit code {done.returncode}"
        print(f"aeotts view: the Rerun viewer could not open {p.name}: {' '.join(reason.split())}",
              file=sys.stderr)
        return VIEW_NO_DISPLAY
    return 0


# ----------------------------------------------------------------- cost
def recording_cost(result, am, *, repeats: int = 3, **options) -> dict[str, Any]:
    """What a recording adds to a run: the best of ``repeats`` timed
    :func:`write_recording` calls to a temporary directory, against the run's own wall
    time (``result.wall_time_s``).

    Parameters
    ----------
    result : Result
        The run.
    am : AeottsModel
        The compiled model the run used.
    repeats : int
        Number of timed writes.
    **options
        Keyword arguments of :func:`write_recording`.

    Returns
    -------
    dict
        ``write_s`` (best) [s], ``write_s_all`` [s], ``run_wall_s`` [s], ``ratio``
        (write_s / run_wall_s), ``file_bytes``, ``samples``, ``us_per_sample`` [µs],
        ``sim_time_s`` [s].
    """
    if not (isinstance(repeats, int) and repeats >= 1):
        raise RecordingError(f"repeats must be a positive integer, got {repeats!r}")
    times = []
    size = 0
    with tempfile.TemporaryDirectory(prefix="aeotts-rrd-cost-") as tmpdir:
        for r in range(repeats):
            t0 = time.perf_counter()
            out = write_recording(result, am, Path(tmpdir) / f"cost{r}.rrd", **options)
            times.append(time.perf_counter() - t0)
            size = out.stat().st_size
    best = min(times)
    n = len(result.columns["time_s"])
    wall = float(getattr(result, "wall_time_s", 0.0) or 0.0)
    return {
        "write_s": best,
        "write_s_all": times,
        "run_wall_s": wall,
        "ratio": best / wall if wall > 0 else float("nan"),
        "file_bytes": int(size),
        "samples": int(n),
        "us_per_sample": best / n * 1e6,
        "sim_time_s": float(result.columns["time_s"][-1]),
    }
