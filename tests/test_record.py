"""Tests of aeotts_mj.apps.record: a recording read back with rerun's own reader and CLI.

One short standard case (controller ``none``, 3 s: brake onset, the aircraft's ramp and
the NLG force peak) is simulated once per module and recorded once; the tests read
that file back.

Tolerances, once:
- Scalars: rerun 0.41 stores ``Scalars:scalars`` as float64 (checked below from the
  arrow schema), so every series must come back *bit-identical* (NaN where NaN).
- Times: ``sim_time`` is an integer number of nanoseconds; record.py rounds to the
  nearest one, so |t_read − time_s| ≤ 0.5 ns (plus 1e-15 s for the float64 product).
- Poses and arrows: rerun stores Vec3D and quaternions as float32, relative rounding
  6e-8; positions up to about 30 m → 1e-5 m absolute; unit quaternions → 1e-6.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader

from aeotts_mj.apps import record as R
from aeotts_mj.loop.simulation import Simulation

DURATION_S = 3.0
ESTIMATE_SERIES = {"/signals/nlg_force_N/est", "/signals/speed_mps/tug_est", "/signals/speed_mps/aircraft_est",
                   "/signals/distance_m/tug_est", "/signals/distance_m/aircraft_est"}
ONBOARD_COLUMNS = ("tug_front_load_est_N", "tug_rear_load_est_N", "tug_front_scale_est", "tug_rear_scale_est",
                   "friction_excited", "tug_front_mu_peak", "tug_front_mu_peak_est", "tug_rear_mu_peak",
                   "tug_rear_mu_peak_est")
"""The columns only ``onboard`` sensing fills (core/result.py, loop/period.py): all NaN under
``oracle``, which the module's case uses."""
ONBOARD_SERIES = {"/signals/normal_load_N/tug_front_est", "/signals/normal_load_N/tug_rear_est",
                  "/signals/surface_scale/tug_front_est", "/signals/surface_scale/tug_rear_est",
                  "/signals/mu_peak/tug_front", "/signals/mu_peak/tug_front_est", "/signals/mu_peak/tug_rear",
                  "/signals/mu_peak/tug_rear_est", "/signals/friction_excited/tug"}
"""Their entity paths, written out by hand (not derived from record.SERIES)."""
TIME_TOL_S = 0.5e-9 + 1e-15


class _NoEstimate:
    """An estimator that never estimates (Simulation's own is not needed here)."""

    def step(self, *args):
        return None


def _estimator_factory():
    """The package's estimator when it exists, else the stub: the recording must work
    with and without estimates (the skipped series are computed, not assumed)."""
    if importlib.util.find_spec("aeotts_mj.control.estimator") is not None:
        return None
    return lambda *args: _NoEstimate()


@pytest.fixture(scope="module")
def case(paper):
    s = Simulation(paper, "standard", "none", seed=1, estimator_factory=_estimator_factory())
    result = s.run(duration=DURATION_S)
    return result, s.am


@pytest.fixture(scope="module")
def rrd(case, tmp_path_factory):
    result, am = case
    return R.write_recording(result, am, tmp_path_factory.mktemp("rec") / "standard.rrd")


def _with_estimates(result):
    """A copy of ``result`` whose estimate columns are filled (every series present)."""
    c = dict(result.columns)
    c["ft_est_N"] = c["ft_N"] * 0.97 + 10.0
    for name in ("tug_speed", "aircraft_speed"):
        c[f"{name}_est_mps"] = c[f"{name}_mps"] + 0.01
    for name in ("tug_x", "aircraft_x"):
        c[f"{name}_est_m"] = c[f"{name}_m"] - 0.02
    c["ft_est_valid"] = np.ones_like(c["time_s"])
    for w in ("tug_front", "tug_rear"):
        c[f"{w}_load_est_N"] = c[f"{w}_normal_load_N"] * 1.05
        c[f"{w}_scale_est"] = c[f"{w}_surface_scale"] * 0.9
        c[f"{w}_mu_peak"] = np.full_like(c["time_s"], 0.8)
        c[f"{w}_mu_peak_est"] = np.full_like(c["time_s"], 0.7)
    c["friction_excited"] = (c["time_s"] > 1.0).astype(np.float64)
    return dataclasses.replace(result, columns=c)


def _without_estimates(result):
    c = dict(result.columns)
    for col in ("ft_est_N", "tug_speed_est_mps", "aircraft_speed_est_mps", "tug_x_est_m", "aircraft_x_est_m"):
        c[col] = np.full_like(c["time_s"], np.nan)
    c["ft_est_valid"] = np.zeros_like(c["time_s"])
    return dataclasses.replace(result, columns=c)


def _batches(path, entity, static=False):
    return [ch.to_record_batch() for ch in RrdReader(path).stream()
            if ch.entity_path == entity and ch.is_static == static]


def _rerun_exe() -> str:
    exe = Path(sys.executable).with_name("rerun")
    return str(exe) if exe.exists() else shutil.which("rerun") or "rerun"


# ------------------------------------------------------------------ series read back
def test_nlg_force_is_logged_sample_for_sample(case, rrd):
    result, _ = case
    t, ft = R.read_scalar_series(rrd, "/signals/nlg_force_N/true")
    assert ft.size == len(result) == int(round(DURATION_S / result.meta["control_period_s"])) + 1
    np.testing.assert_array_equal(ft, result.columns["ft_N"])  # float64 both ways: exact
    assert np.max(np.abs(t - result.columns["time_s"])) <= TIME_TOL_S
    assert np.max(np.abs(result.columns["ft_N"])) > 1e4  # the case did load the NLG


def test_scalars_are_float64_in_the_file(rrd):
    (batch,) = _batches(rrd, "/signals/nlg_force_N/true")
    assert str(batch.schema.field("Scalars:scalars").type) == "list<item: double>"
    assert str(batch.schema.field(R.TIMELINE).type) == "duration[ns]"


def test_every_series_round_trips(case, rrd):
    result, _ = case
    written = [s for s in R.SERIES if s[0] in R.entity_paths(result)]
    assert len(written) >= len(R.SERIES) - len(ESTIMATE_SERIES) - len(ONBOARD_SERIES)
    for path, col, _name, _colour in written:
        t, v = R.read_scalar_series(rrd, path)
        np.testing.assert_array_equal(v, result.columns[col], err_msg=path)
        assert np.max(np.abs(t - result.columns["time_s"])) <= TIME_TOL_S, path


def test_series_styling_is_static(rrd):
    (batch,) = _batches(rrd, "/signals/nlg_force_N/true", static=True)
    assert batch.column("SeriesLines:names").to_pylist() == [["Ft true [N]"]]


def test_read_scalar_series_rejects_unknown_entity(rrd):
    with pytest.raises(R.RecordingError, match="no scalar series"):
        R.read_scalar_series(rrd, "/signals/nope")


# ------------------------------------------------------------------ entity paths
def test_entity_paths_in_file_equal_the_list(case, rrd):
    result, _ = case
    in_file = R.recorded_entity_paths(rrd)
    skipped = {s[0] for s in R.SERIES if np.all(np.isnan(result.columns[s[1]]))}
    assert in_file == set(R.ENTITY_PATHS) - skipped
    assert in_file == set(R.entity_paths(result))


def test_full_result_writes_every_listed_path(case, tmp_path):
    result, am = case
    full = _with_estimates(result)
    path = R.write_recording(full, am, tmp_path / "full.rrd")
    assert len(set(R.ENTITY_PATHS)) == len(R.ENTITY_PATHS)
    assert R.recorded_entity_paths(path) == set(R.ENTITY_PATHS)
    t, fe = R.read_scalar_series(path, "/signals/nlg_force_N/est")
    np.testing.assert_array_equal(fe, full.columns["ft_est_N"])


def test_no_estimate_skips_exactly_the_estimate_series(case):
    result, _ = case
    assert set(R.ENTITY_PATHS) - set(R.entity_paths(_without_estimates(result))) == ESTIMATE_SERIES | ONBOARD_SERIES
    assert set(R.ENTITY_PATHS) - set(R.entity_paths(_with_estimates(result))) == set()


def test_oracle_run_writes_no_onboard_series(case, rrd):
    """Under ``oracle`` sensing the onboard columns are all NaN: none of their series is in
    the file (no all-NaN line), while the true surface scales, always filled, are."""
    result, _ = case
    assert result.meta["sensing_model"] == "oracle"
    assert all(np.all(np.isnan(result.columns[c])) for c in ONBOARD_COLUMNS)
    in_file = R.recorded_entity_paths(rrd)
    assert not in_file & ONBOARD_SERIES
    assert {"/signals/surface_scale/tug_front", "/signals/surface_scale/tug_rear",
            "/signals/surface_scale/main"} <= in_file


def test_every_column_is_recorded_or_said_not_to_be():
    """Every column of a Result (core/result.py's COLUMNS) is plotted by exactly one series or
    listed in NOT_RECORDED with a reason; neither lists a column that does not exist. A column
    added to COLUMNS without a decision here fails this test."""
    from aeotts_mj.core.result import COLUMNS
    series_cols = [s[1] for s in R.SERIES]
    assert len(series_cols) == len(set(series_cols)), "a column plotted twice"
    assert set(series_cols) <= set(COLUMNS) and set(R.NOT_RECORDED) <= set(COLUMNS)
    assert not set(series_cols) & set(R.NOT_RECORDED)
    missing = set(COLUMNS) - set(series_cols) - set(R.NOT_RECORDED)
    assert not missing, f"columns neither recorded nor in record.NOT_RECORDED: {sorted(missing)}"
    assert all(isinstance(why, str) and len(why) > 20 for why in R.NOT_RECORDED.values())
    assert set(ONBOARD_COLUMNS) <= set(series_cols)


def test_not_recorded_columns_are_listed_in_the_docs():
    text = (Path(__file__).resolve().parents[1] / "docs" / "recordings.md").read_text(encoding="utf-8")
    block = text.split("<!-- not-recorded:start -->")[1].split("<!-- not-recorded:end -->")[0]
    listed = set(re.findall(r"`([a-z0-9_]+)`", block))
    expected = {c for c in R.NOT_RECORDED if not c.startswith("qpos_") and not c.endswith("_bristle_m")}
    assert expected <= listed and "qpos_<joint>" in block and "<wheel>_bristle_m" in block


def test_every_estimate_shares_a_panel_with_its_truth():
    """Each ``<truth>_est`` series is drawn in a panel that also draws ``<truth>`` (the
    blueprint's panels list their contents, or take everything under their origin)."""
    paths = [s[0] for s in R.SERIES]
    estimates = [p for p in paths if p.endswith("_est")]
    assert {"/signals/normal_load_N/tug_front_est", "/signals/surface_scale/tug_rear_est",
            "/signals/mu_peak/tug_front_est"} <= set(estimates)

    def shown(panel, p):
        _name, origin, contents = panel
        return p in contents if contents else p.startswith(origin + "/")

    panels = [panel for _tab, tab_panels in R.LAYOUT for panel in tab_panels]
    for est in estimates:
        truth = est[: -len("_est")] if est[: -len("_est")] in paths else est[: -len("_est")] + "_true"
        assert truth in paths, est
        assert any(shown(pl, est) and shown(pl, truth) for pl in panels), est
    # every series is in at least one panel
    assert all(any(shown(pl, p) for pl in panels) for p in paths)


@pytest.fixture(scope="module")
def onboard_case(paper_onboard):
    """A short ``onboard`` case (1 s: the estimator runs from the second row)."""
    s = Simulation(paper_onboard, "standard", "none", seed=1)
    return s.run(duration=1.0), s.am


def test_onboard_series_round_trip(onboard_case, tmp_path):
    """Under ``onboard`` every onboard column is written, sample for sample, bit-identical,
    its first-row NaN (before the estimator's first step) kept as NaN."""
    result, am = onboard_case
    path = R.write_recording(result, am, tmp_path / "onboard.rrd")
    assert ONBOARD_SERIES <= R.recorded_entity_paths(path)
    by_path = {s[0]: s[1] for s in R.SERIES}
    for p in sorted(ONBOARD_SERIES | {"/signals/surface_scale/main"}):
        col = result.columns[by_path[p]]
        assert np.isfinite(col).sum() >= len(col) - 1, p  # the case did estimate
        t, v = R.read_scalar_series(path, p)
        np.testing.assert_array_equal(v, col, err_msg=p)
        assert np.max(np.abs(t - result.columns["time_s"])) <= TIME_TOL_S, p


def test_geometry_lists_every_visual_geom(case):
    _, am = case
    m = am.mj
    listed = {g for geoms in R.GEOMETRY.values() for g in geoms}
    in_model = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom)
                if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_HFIELD}
    assert listed == in_model
    for body, geoms in R.GEOMETRY.items():
        for g in geoms:
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
            assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[gid]) == body, g


def test_blueprint_is_stored_and_names_only_recorded_paths(rrd):
    reader = RrdReader(rrd)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    assert reader.recordings()[0].application_id == reader.blueprints()[0].application_id == "aeotts-mj"
    paths = set(R.ENTITY_PATHS)
    for _tab, panels in R.LAYOUT:
        for _name, origin, contents in panels:
            assert any(p.startswith(origin + "/") for p in paths), origin
            assert set(contents) <= paths
    assert R.LAYOUT[0][0] == "Figure 8" and len(R.LAYOUT[0][1]) == 4


def test_recording_id_is_deterministic(case, rrd):
    result, _ = case
    rid = R.recording_id(result.condition, result.controller, result.seed)
    assert rid == R.recording_id("standard", "none", 1)
    assert rid != R.recording_id("standard", "none", 2) != R.recording_id("wet", "none", 1)
    assert RrdReader(rrd).recordings()[0].recording_id == rid


# ------------------------------------------------------------------ 3D
def _temporal(path, entity, component):
    (batch,) = _batches(path, entity)
    return (batch.column(R.TIMELINE).cast("int64").to_numpy() * 1e-9,
            np.array([v[0] for v in batch.column(component).to_pylist()], dtype=np.float64))


def test_body_poses_follow_the_joints(case, rrd, paper):
    """Independent of mj_kinematics: the tug frame is at (x1, 0, h + z1), pitched by θ1
    about +y; the front wheel adds its spin θ3 (both hinges about y). Rerun's xyzw order
    makes the y component sin(θ/2) and the last cos(θ/2)."""
    result, _ = case
    c = result.columns
    t, q_tug = _temporal(rrd, "/world/tug", "Transform3D:quaternion")
    _, p_tug = _temporal(rrd, "/world/tug", "Transform3D:translation")
    assert t.size == len(result)  # pose_stride 1: every sample
    th = c["qpos_tug_pitch"]
    np.testing.assert_allclose(q_tug, np.stack([0 * th, np.sin(th / 2), 0 * th, np.cos(th / 2)], axis=1), atol=1e-6)
    expect = np.stack([c["qpos_tug_x"], 0 * th, paper.tug.cg_height + c["qpos_tug_z"]], axis=1)
    np.testing.assert_allclose(p_tug, expect, atol=1e-5)
    _, q_w = _temporal(rrd, "/world/tug_front_wheel", "Transform3D:quaternion")
    a = th + c["qpos_tug_front_wheel_spin"]
    sign = np.sign(q_w[:, 3] * np.cos(a / 2) + q_w[:, 1] * np.sin(a / 2))  # q and −q are one rotation
    np.testing.assert_allclose(q_w * sign[:, None], np.stack([0 * a, np.sin(a / 2), 0 * a, np.cos(a / 2)], axis=1),
                               atol=1e-6)


def test_pose_stride_decimates_poses_not_series(case, tmp_path):
    result, am = case
    path = R.write_recording(result, am, tmp_path / "s2.rrd", pose_stride=2)
    t, _ = _temporal(path, "/world/aircraft", "Transform3D:translation")
    assert t.size == (len(result) + 1) // 2 + (0 if (len(result) - 1) % 2 == 0 else 1)
    assert abs(t[-1] - result.columns["time_s"][-1]) <= TIME_TOL_S
    t2, _ = R.read_scalar_series(path, "/signals/nlg_force_N/true")
    assert t2.size == len(result)


def test_force_arrows_are_scaled_forces(case, rrd):
    result, _ = case
    c = result.columns
    _, v = _temporal(rrd, "/world/forces/nlg_towing_force", "Arrows3D:vectors")
    np.testing.assert_allclose(v[:, 0], c["ft_N"] * R.FORCE_SCALE_M_PER_N, rtol=1e-6, atol=1e-6)
    assert np.all(v[:, 1:] == 0)
    _, v = _temporal(rrd, "/world/forces/main_normal", "Arrows3D:vectors")
    np.testing.assert_allclose(v[:, 2], c["main_normal_load_N"] * R.FORCE_SCALE_M_PER_N, rtol=1e-6, atol=1e-6)
    _, v = _temporal(rrd, "/world/forces/main_braking", "Arrows3D:vectors")
    np.testing.assert_allclose(v[:, 0], -c["main_braking_force_N"] * R.FORCE_SCALE_M_PER_N, rtol=1e-6, atol=1e-6)
    _, o = _temporal(rrd, "/world/forces/main_normal", "Arrows3D:origins")
    np.testing.assert_allclose(o[:, 0], c["qpos_aircraft_x"] + (-18.0), atol=1e-5)  # main gear 18 m behind the tug CG


def test_runway_mesh_covers_the_train_with_few_triangles(case, rrd, tmp_path):
    result, am = case
    (batch,) = _batches(rrd, "/world/runway", static=True)
    verts = np.array(batch.column("Mesh3D:vertex_positions").to_pylist()[0])
    tris = np.array(batch.column("Mesh3D:triangle_indices").to_pylist()[0])
    assert tris.max() < len(verts) and len(tris) <= 2 * (2000 - 1)
    # the train spans from the fuselage tail (about 39 m behind the tug CG) to the tug front wheel
    assert verts[:, 0].min() <= -39.0 - 5.0
    assert verts[:, 0].max() >= result.columns["tug_x_m"][-1] + 1.0 + 5.0
    np.testing.assert_allclose(verts[:, 2], am.profile.height_at(verts[:, 0]), atol=1e-6)  # float32 heights of mm
    path = R.write_recording(result, am, tmp_path / "ex.rrd", vertical_exaggeration=50.0, max_runway_columns=100)
    (batch,) = _batches(path, "/world/runway", static=True)
    v2 = np.array(batch.column("Mesh3D:vertex_positions").to_pylist()[0])
    assert len(v2) <= 2 * 101
    np.testing.assert_allclose(v2[:, 2], 50.0 * am.profile.height_at(v2[:, 0]), atol=1e-5)


# ------------------------------------------------------------------ file integrity
def test_rerun_rrd_verify_passes(rrd):
    out = subprocess.run([_rerun_exe(), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]


def test_failure_mid_write_leaves_no_file(case, tmp_path, monkeypatch):
    result, am = case
    target = tmp_path / "atomic.rrd"
    seen = {}

    def failing(rec, *args, **kwargs):
        rec.log("/world", R.rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.flush()
        seen["target_exists"] = target.exists()
        seen["temps"] = [p.name for p in tmp_path.iterdir()]
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(R, "_record", failing)
    with pytest.raises(RuntimeError, match="disk on fire"):
        R.write_recording(result, am, target)
    assert seen["target_exists"] is False and len(seen["temps"]) == 1  # in progress: a hidden temp file only
    assert seen["temps"][0].startswith(".atomic.rrd.") and seen["temps"][0].endswith(".tmp")
    assert list(tmp_path.iterdir()) == []  # nothing left
    # an older complete recording at the target survives a failed rewrite untouched
    target.write_bytes(b"RRF2 an older recording")
    with pytest.raises(RuntimeError):
        R.write_recording(result, am, target)
    assert target.read_bytes() == b"RRF2 an older recording" and len(list(tmp_path.iterdir())) == 1


def test_written_file_is_ordinary_and_reusable(case, tmp_path, monkeypatch):
    result, am = case
    sizes = []
    replace = os.replace

    def spy(src, dst):  # the file must be complete (closed, footer written) before the rename
        sizes.append(os.path.getsize(src))
        replace(src, dst)

    monkeypatch.setattr(R.os, "replace", spy)
    a = R.write_recording(result, am, tmp_path / "a.rrd")
    assert sizes == [a.stat().st_size]
    b = R.write_recording(result, am, tmp_path / "a.rrd")  # rewrite in place
    assert a == b and a.stat().st_size > 0
    umask = os.umask(0)
    os.umask(umask)
    assert a.stat().st_mode & 0o777 == 0o666 & ~umask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.rrd"]


def test_partial_result_is_marked(case, tmp_path):
    result, am = case
    part = dataclasses.replace(result, partial=True, failure="NaN in the state")
    path = R.write_recording(part, am, tmp_path / "p.rrd")
    assert path.name == "p.partial.rrd" and path.exists() and not (tmp_path / "p.rrd").exists()


def test_bad_arguments_are_recording_errors(case, tmp_path):
    result, am = case
    with pytest.raises(R.RecordingError, match=r"\*\.rrd"):
        R.write_recording(result, am, tmp_path / "x.csv")
    with pytest.raises(R.RecordingError, match="pose_stride"):
        R.write_recording(result, am, tmp_path / "x.rrd", pose_stride=0)
    c = {k: v for k, v in result.columns.items() if k != "qpos_tug_x"}
    with pytest.raises(R.RecordingError, match="qpos_tug_x"):
        R.write_recording(dataclasses.replace(result, columns=c), am, tmp_path / "x.rrd")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ cost
def test_recording_cost_is_reported(case):
    result, am = case
    cost = R.recording_cost(result, am, repeats=1)
    assert cost["samples"] == len(result) and cost["file_bytes"] > 10_000
    assert 0 < cost["write_s"] < 10 and math.isfinite(cost["ratio"])
    assert cost["us_per_sample"] == pytest.approx(cost["write_s"] / len(result) * 1e6)


# ------------------------------------------------------------------ viewer
def test_view_missing_file_is_a_recording_error(tmp_path):
    with pytest.raises(R.RecordingError) as ei:
        R.view(tmp_path / "nope.rrd")
    assert isinstance(ei.value, ValueError) and "\n" not in str(ei.value) and "no such file" in str(ei.value)


def test_view_rejects_files_that_are_not_recordings(tmp_path):
    txt = tmp_path / "run.csv"
    txt.write_text("time_s\n0\n")
    with pytest.raises(R.RecordingError, match=r"\*\.rrd"):
        R.view(txt)
    fake = tmp_path / "fake.rrd"
    fake.write_text("time_s\n0\n")
    with pytest.raises(R.RecordingError, match="not a Rerun recording"):
        R.view(fake)
    with pytest.raises(R.RecordingError, match="not a file"):
        R.view(tmp_path)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="display detection by DISPLAY is Linux's")
def test_view_headless_says_how_to_open_it(rrd, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)

    def no_viewer(*a, **k):
        raise AssertionError("no viewer may be started without a display")

    monkeypatch.setattr(R.subprocess, "run", no_viewer)
    code = R.view(rrd)
    err = capsys.readouterr().err
    assert code != 0
    assert f"rerun {rrd.name}" in err and "https://rerun.io/viewer" in err and "DISPLAY" in err
    assert not re.search(r"pypi|pythonhosted", err, re.I)


def _fake_viewer(calls, returncode=0, stderr=""):
    def run(cmd, **k):
        calls.append(cmd)
        return subprocess.CompletedProcess(cmd, returncode, None, stderr)
    return run


def test_view_with_a_display_runs_the_viewer_on_the_file(rrd, monkeypatch):
    calls = []
    monkeypatch.setattr(R.subprocess, "run", _fake_viewer(calls))
    assert R.view(rrd, env={"DISPLAY": ":0"}) == 0
    (cmd,) = calls
    assert cmd[-1] == str(rrd) and "rerun_cli" in cmd
    # the viewer's gRPC server listens on the loopback interface unless asked otherwise
    # (the rerun program's own default is 0.0.0.0)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" == R.VIEW_BIND
    assert R.view(rrd, env={"DISPLAY": ":0"}, bind="::") == 0
    assert calls[-1][calls[-1].index("--bind") + 1] == "::"
    with pytest.raises(R.RecordingError, match="not an IP address"):
        R.view(rrd, env={"DISPLAY": ":0"}, bind="everywhere")


# what rerun 0.41's viewer prints (and exits 0 after) with DISPLAY=:99 and no X server there
_NO_X_SERVER = ("INFO re_grpc_server: Listening for gRPC connections on 127.0.0.1:9876.\n"
                "Error: winit EventLoopError: os error at winit-0.30.13/src/platform_impl/linux/mod.rs:788: "
                "Failed to open connection to X server\n")


@pytest.mark.parametrize("returncode,stderr,needle", [
    (0, _NO_X_SERVER, "Failed to open connection to X server"),
    (101, "thread 'main' panicked\n", "exit code 101"),
])
def test_view_that_cannot_open_is_one_line_and_non_zero(rrd, monkeypatch, capsys, returncode, stderr, needle):
    monkeypatch.setattr(R.subprocess, "run", _fake_viewer([], returncode, stderr))
    assert R.view(rrd, env={"DISPLAY": ":99"}) == R.VIEW_NO_DISPLAY == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and rrd.name in lines[0]


def test_recording_carries_the_provenance(case, tmp_path):
    """The provenance of the run is the recording property 'provenance', read back with
    rerun's reader: strings and numbers as given, None as 'null', a list as its JSON."""
    result, am = case
    prov = {"params_digest": "ab" * 32, "params_file": None, "runway_seed": 3, "params_set": ["tug.mass=1.4e4"],
            "sensing_model": "oracle"}
    path = R.write_recording(result, am, tmp_path / "p.rrd", provenance=prov)
    (batch,) = _batches(path, "/__properties/provenance", static=True)
    got = {n: batch.column(n).to_pylist()[0][0] for n in batch.schema.names if not n.startswith("rerun.")}
    assert got == {"params_digest": "ab" * 32, "params_file": "null", "runway_seed": 3,
                   "params_set": '["tug.mass=1.4e4"]', "sensing_model": "oracle"}


# ------------------------------------------------------------------ the one rerun module
def test_record_is_the_only_module_that_uses_rerun():
    pkg = Path(R.__file__).parent
    offenders = []
    for f in sorted(pkg.glob("*.py")):
        if f.name == "record.py":
            continue
        text = f.read_text(encoding="utf-8")
        if re.search(r"^\s*(import rerun|from rerun)", text, re.M) or re.search(r"\brr\.\w", text):
            offenders.append(f.name)
    assert offenders == []


def test_load_spectrum_in_the_recording(tmp_path, paper):
    """The rainflow spectrum is in the file as a static bar chart whose counts add up to the
    result's cycle count (full-cycle equivalents, binned by range)."""
    s = Simulation(paper, "standard", "none", seed=1)
    r = s.run(duration=2.0)
    path = R.write_recording(r, s.am, tmp_path / "spec.rrd")
    total = None
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == R.SPECTRUM_PATH:
            batch = chunk.to_record_batch()
            total = float(sum(batch.column("BarChart:values").to_pylist()[0][0]["buffer"]))
    assert total is not None
    expected = sum(c for _, _, c in r.load_spectrum())
    assert total == pytest.approx(expected, rel=1e-9)
