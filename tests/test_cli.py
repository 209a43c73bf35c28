"""The console script: help, JSON output, and bad input as one line with exit 2."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_env
from aeotts_mj.core.presets import preset
from aeotts_mj.core.result import read_csv


def aeotts(*args, cwd=None, timeout=300):
    """Run the CLI in a scratch folder (MuJoCo writes MUJOCO_LOG.TXT into the working
    directory on a divergence; the default output folders land there too)."""
    if cwd is None:
        cwd = tempfile.mkdtemp(prefix="aeotts-cli-")
    return subprocess.run([sys.executable, "-m", "aeotts_mj", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=cli_env())


def _one_line_error(p, code=2):
    assert p.returncode == code, (p.returncode, p.stderr)
    lines = [ln for ln in p.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("aeotts: error:"), p.stderr
    assert "Traceback" not in p.stderr
    return lines[0]


@pytest.mark.parametrize("cmd", [[], ["info"], ["run"], ["terrain", "generate"], ["terrain", "check"], ["tune"],
                                 ["crosscheck"], ["reproduce"], ["bench"], ["view"]])
def test_help(cmd):
    p = aeotts(*cmd, "--help")
    assert p.returncode == 0 and "usage: aeotts" in p.stdout


def test_run_help_says_when_a_run_stops():
    assert "0.05 m/s" in aeotts("run", "--help").stdout


def test_info_json(tmp_path):
    p = aeotts("info", "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    assert obj["degrees_of_freedom"] == 11
    assert obj["static_loads_N"]["tug_front"] == pytest.approx(126.9e3, rel=1e-3)


@pytest.mark.parametrize("args,needle", [
    (["run", "--condition", "icy"], "invalid choice"),
    (["run", "--controller", "magic"], "invalid choice"),
    (["run", "--seed", "-3"], "seed"),
    (["run", "--duration", "nan"], "duration"),
    (["run", "--duration", "0"], "duration"),
    (["terrain", "generate", "--class", "Z", "--seed", "1"], "invalid choice"),
    (["info", "--preset", "boeing"], "invalid choice"),
])
def test_bad_arguments(args, needle):
    assert needle in _one_line_error(aeotts(*args))


@pytest.mark.parametrize("toml,needle", [
    ("[tug]\nmass = -5\n", "tug.mass must be positive"),
    ("[tug]\nmass = nan\n", "tug.mass must be finite"),
    ("[tug]\nmass = inf\n", "tug.mass must be finite"),
    ("[tug]\nmass = 0\n", "tug.mass must be positive"),
    ("[tug\nmass = 1\n", "malformed TOML"),
    ("[tugg]\nmass = 1\n", "unknown parameter group"),
    ("[puhs]\nfront_angle = 120\n", "puhs.front_angle"),
    ("[[runway.friction_patches]]\nstart_x_m = 10\nend_x_m = 5\nmu_scale = 0.5\n",
     "runway.friction_patches[0]: end_x_m (5 m) must be above start_x_m (10 m)"),
    ("[[runway.friction_patches]]\nstart_x_m = 300\nend_x_m = 350\nfilm_m = 1e-3\n", "lies outside the runway"),
    ("[runway]\nfriction_patches = [{start_x_m = 0, end_x_m = 9, mu_scale = 0.5}, "
     "{start_x_m = 8, end_x_m = 12, mu_scale = 0.7}]\n", "[0, 9] m and runway.friction_patches[1] [8, 12] m overlap"),
    ("[[runway.friction_patches]]\nstart_x_m = 0\nend_x_m = 9\n", "exactly one of film_m"),
])
def test_bad_parameter_files(tmp_path, toml, needle):
    f = tmp_path / "p.toml"
    f.write_text(toml)
    assert needle in _one_line_error(aeotts("info", "--params", str(f)))


def test_untunable_brake_is_one_line(tmp_path):
    """A brake so weak that the slip loop never oscillates has no Ziegler-Nichols gains: the
    run says so in one line, exit 2, and writes nothing."""
    f = tmp_path / "p.toml"
    f.write_text("[brakes]\ntug_torque_gain = 1e-7\n")
    out = tmp_path / "out"
    line = _one_line_error(aeotts("run", "--params", str(f), "--quiet", "--out", str(out)))
    assert "cannot tune the PI slip loop" in line and "no sustained oscillation" in line
    assert not out.exists()


def test_missing_parameter_file(tmp_path):
    assert "not found" in _one_line_error(aeotts("info", "--params", str(tmp_path / "nope.toml")))


def test_terrain_files(tmp_path):
    p = aeotts("terrain", "generate", "--class", "B", "--seed", "5", "--length", "120", "--out",
               str(tmp_path / "r.bin"), "--json")
    assert p.returncode == 0, p.stderr
    p = aeotts("terrain", "check", str(tmp_path / "r.bin"), "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["class"] in ("A", "B", "C")
    data = (tmp_path / "r.bin").read_bytes()
    (tmp_path / "r.bin").write_bytes(data[:-7])
    assert "r.bin" in _one_line_error(aeotts("terrain", "check", str(tmp_path / "r.bin")))
    assert "nope.bin" in _one_line_error(aeotts("terrain", "check", str(tmp_path / "nope.bin")))


def test_run_json_names_the_pi_gains(tmp_path):
    """A braking run says whose Ziegler-Nichols experiment its PI gains come from: the
    paper's load split is tuned at its own 21.5 kN rear wheel and shipped in the data file
    (the study's parameter sets are); a brake of the user's gets its own experiment."""
    p = aeotts("run", "--preset", "paper-model", "--duration", "0.6", "--json", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 0, p.stderr
    g = json.loads(p.stdout)["pi_gains"]
    assert g["source"] == "data file" and g["tuning_load_N"] == pytest.approx(21.5e3, rel=0.01)
    f = tmp_path / "lag.toml"
    f.write_text("[brakes]\ntug_time_constant = 0.04\n")
    p = aeotts("run", "--params", str(f), "--duration", "0.6", "--json", "--out", str(tmp_path / "b"), "--quiet")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["pi_gains"]["source"] == "own experiment"


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = _one_line_error(aeotts("run", "--controller", "none", "--duration", "0.6", "--out",
                                  str(blocker / "sub"), "--quiet"))
    assert "output folder" in line


def test_run_json_and_csv(tmp_path):
    p = aeotts("run", "--controller", "none", "--json", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    for key in ("condition", "controller", "seed", "peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m",
                "stop_time_s", "est_peak_force_error_pct", "est_force_rmse_N", "est_speed_rmse_mps",
                "est_distance_error_m", "sim_time_s", "wall_time_s", "realtime_factor", "outputs"):
        assert key in obj, key
    csv_path = Path(obj["outputs"][0])
    assert csv_path.exists() and csv_path.read_text().startswith("# aeotts_version: ")
    header = [ln for ln in csv_path.read_text().splitlines() if not ln.startswith("#")][0]
    assert header.startswith("time_s,")


def test_divergence_exits_3_with_a_partial_csv(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[puhs]\ncontact_stiffness = 1e13\n")
    p = aeotts("run", "--controller", "none", "--params", str(f), "--out", str(tmp_path), "--quiet", "--json")
    assert p.returncode == 3, p.stderr
    assert "simulation failed at t =" in p.stderr
    obj = json.loads(p.stdout)
    assert obj["partial"] is True and obj["outputs"][0].endswith(".partial.csv")
    assert Path(obj["outputs"][0]).read_text().startswith("# PARTIAL RESULT")
    # the simulated time reached, not the time of the last complete row (0.0 at a first-step failure)
    assert obj["sim_time_s"] == obj["failed_at_s"] > 0.0
    assert obj["stopped"] is False and obj["braking_distance_m"] is None and "failed" in obj["incomplete_reason"]
    assert obj["provenance"]["params_file_sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()


def test_corrupt_mjcf_is_one_line(tmp_path, paper):
    from aeotts_mj.engines import model
    from aeotts_mj.laws import terrain
    bad = tmp_path / "scene.xml"
    bad.write_text("<mujoco><worldbody>")
    with pytest.raises(model.ModelError) as e:
        model.build(paper, terrain.flat_profile(paper.runway), scene=bad)
    assert "\n" not in str(e.value)


def test_reproduce_json_and_refusal_to_overwrite(study_run):
    """The main job from the command line (the session's one run, tests/conftest.py): one
    JSON object (tables, claims, seed spread, the estimator-requirement grid, the class-C
    attribution, the brake-lag requirement, the section on the oracle) on standard output,
    the report on disk, and a second run into the same folder refused."""
    out, obj = study_run.out, study_run.stdout
    assert Path(obj["out"]) == out and (out / "report.md").is_file()
    assert set(obj["tables"]) == {"table3", "table4"}
    assert set(obj["seed_spread"]) == {"paper-model", "paper-model+ft-feedback"}
    assert obj["estimator_requirement"]["largest_noise_scale_meeting_target"]
    assert [r["rough_under"] for r in obj["class_c_attribution"]["rows"]] == ["both", "tug", "aircraft"]
    assert obj["brake_lag_requirement"]["rows"][0]["chosen"]
    assert obj["oracle_dependence"] == study_run.summary["oracle_dependence"]
    assert set(obj["oracle_dependence"]["targets"]) == set(obj["oracle_dependence"]["conditions"])
    assert all("holds" in c for c in obj["claims"])
    assert obj["tables"] == study_run.summary["tables"]          # the JSON is the results file's
    assert "exists" in _one_line_error(aeotts("reproduce", "--out", str(out), "--quiet"))


# ------------------------------------------------------------------ issue 16: aeotts run
def _provenance_lines(path: Path) -> dict:
    out = {}
    for line in path.read_text().splitlines():
        if not line.startswith("# "):
            break
        key, _, value = line[2:].partition(": ")
        out[key] = value
    return out


def test_run_help_shows_every_default():
    from aeotts_mj import cli
    run = cli.build_parser()._subparsers._group_actions[0].choices["run"]
    for action in run._actions:
        if action.option_strings and action.nargs != 0 and action.dest != "help":
            assert "default" in (action.help or ""), action.dest
    text = aeotts("run", "--help").stdout
    assert "(default: standard)" in text and "0.05 m/s" in text and "Exit codes" in text
    assert "--force" in text and "--runway" in text and "--speed-kmh" in text and "--set" in text


def test_run_provenance_everywhere_and_no_silent_overwrite(tmp_path):
    """One capped run with a recording: every output says what produced it, a second run
    refuses to replace anything before simulating, --force replaces."""
    from aeotts_mj import __version__
    from aeotts_mj.core import params, result
    from aeotts_mj.apps import record
    out, rrd = tmp_path / "runs", tmp_path / "rec" / "case.rrd"
    args = ("run", "--controller", "none", "--duration", "0.6", "--out", str(out), "--rerun", str(rrd), "--quiet")
    p = aeotts(*args, "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    prov = obj["provenance"]
    assert prov["aeotts_version"] == __version__ and prov["preset"] == "paper" and prov["sensing_model"] == "onboard"   # the preset's default
    assert prov["params_file"] is None and prov["params_file_sha256"] is None
    assert prov["params_digest"] == params.digest(preset("paper"))  # computed here, in this process
    assert (prov["runway_source"], prov["runway_class"], prov["runway_seed"]) == ("condition", "A", 1)
    assert prov["command_line"].startswith("aeotts run --controller none --duration 0.6")
    csv_path, spectrum = (Path(x) for x in obj["outputs"][:2])
    assert csv_path.name == "paper_standard_none_seed1.csv" and spectrum.name == "paper_standard_none_seed1.spectrum.csv"
    for f in (csv_path, spectrum):
        head = _provenance_lines(f)
        assert head["params_digest"] == prov["params_digest"] and head["params_file"] == "null"
        assert head["command_line"] == prov["command_line"] and head["sensing_model"] == "onboard"
    # numpy's reader, told how many comment lines head the file (genfromtxt takes a first
    # comment line for the names), and the package's own reader agree
    head = _provenance_lines(csv_path)
    data = np.genfromtxt(csv_path, delimiter=",", names=True, skip_header=len(head))
    cols, head2 = result.read_csv(csv_path)
    assert head2 == head and set(cols) == set(data.dtype.names)
    np.testing.assert_array_equal(cols["ft_N"], data["ft_N"])
    assert data["time_s"][0] == 0.0 and data["time_s"][-1] == pytest.approx(0.6, abs=0.011)  # one control period
    # the capped run: no stop, so no braking distance or stop time, and the reason; exit 0
    assert obj["stopped"] is False and obj["braking_distance_m"] is None and obj["stop_time_s"] is None
    assert "duration cap" in obj["incomplete_reason"]
    assert "/__properties/provenance" in record.recorded_entity_paths(rrd)
    # the same command again: refused before simulating, nothing touched
    stamps = {f: f.stat().st_mtime_ns for f in (csv_path, spectrum, rrd)}
    line = _one_line_error(aeotts(*args))
    assert str(csv_path) in line and "--force" in line
    assert {f: f.stat().st_mtime_ns for f in stamps} == stamps
    csv_path.unlink()
    assert "spectrum.csv exists" in _one_line_error(aeotts(*args))
    spectrum.unlink()  # the recording alone also blocks
    assert "case.rrd exists" in _one_line_error(aeotts(*args))
    p = aeotts(*args, "--force")
    assert p.returncode == 0, p.stderr
    assert rrd.stat().st_mtime_ns != stamps[rrd]


def test_run_names_carry_the_preset_and_a_params_digest(tmp_path):
    """A paper-model run and a default run of the same case, or a run with --set, never share
    a file name."""
    from aeotts_mj import cli
    from aeotts_mj.core import params
    def stem(*argv):
        a = cli.build_parser().parse_args(["run", *argv])
        p = cli._load_params(a)
        return cli._run_stem(a, p, cli._runway(a, p)[1] if a.runway is None else
                             {"runway_source": "class", "runway_class": a.runway})
    d = params.digest(preset("paper"))
    assert stem() == "paper_standard_opt-fuzzy_seed1"
    assert stem("--preset", "paper-model") == "paper-model_standard_opt-fuzzy_seed1"
    with_set = stem("--set", "tug.mass=1.4e4")
    assert with_set.startswith("paper_standard_opt-fuzzy_seed1_p") and with_set[-8:] != d[:8]
    assert stem("--set", "tug.mass=1.3e4") == "paper_standard_opt-fuzzy_seed1"  # the default value: same set
    assert stem("--speed-kmh", "30") != stem()
    assert stem("--runway", "D").endswith("_runwayD")


def test_run_on_a_terrain_file_at_another_speed(tmp_path):
    from aeotts_mj.core import result
    from aeotts_mj.laws import terrain
    doc = terrain.cli_generate("B", 7, 150.0, 0.05, tmp_path / "rw")
    sha = hashlib.sha256(Path(doc["bin_path"]).read_bytes()).hexdigest()
    p = aeotts("run", "--controller", "none", "--duration", "0.6", "--runway", doc["bin_path"], "--speed-kmh", "30",
               "--out", str(tmp_path / "o"), "--quiet", "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    prov = obj["provenance"]
    assert (prov["runway_source"], prov["runway_class"], prov["runway_seed"]) == ("file", "B", 7)
    assert prov["runway_file_sha256"] == sha
    # 30 km/h is 8.333 m/s: the first row of the CSV (the initial state) moves at it. The
    # tug exactly; the aircraft at it plus the rate at which the clamp's equilibrium
    # position moves along the rough runway (Plant.start_on_road; measured 8e-5 relative)
    assert prov["initial_speed_mps"] == pytest.approx(30 / 3.6, rel=1e-12)
    data, _ = result.read_csv(obj["outputs"][0])
    assert data["tug_speed_mps"][0] == pytest.approx(30 / 3.6, rel=1e-9)
    assert data["aircraft_speed_mps"][0] == pytest.approx(30 / 3.6, rel=1e-3)


@pytest.mark.parametrize("breakage,needle", [
    ("no sidecar", "sidecar not found"), ("corrupt sidecar", "malformed JSON"), ("short bin", "truncated"),
])
def test_run_refuses_a_broken_terrain_file(tmp_path, breakage, needle):
    from aeotts_mj.laws import terrain
    doc = terrain.cli_generate("B", 7, 60.0, 0.05, tmp_path / "rw")
    bp, jp = Path(doc["bin_path"]), Path(doc["json_path"])
    if breakage == "no sidecar":
        jp.unlink()
    elif breakage == "corrupt sidecar":
        jp.write_text("{not json")
    else:
        bp.write_bytes(bp.read_bytes()[:-8])
    for cmd in ("run", "crosscheck"):
        extra = ["--out", str(tmp_path / "o"), "--quiet"] if cmd == "run" else []
        line = _one_line_error(aeotts(cmd, "--runway", str(bp), *extra))
        assert needle in line, line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args,needle", [
    (["--runway", "Q"], "roughness class A..H"),
    (["--runway", "runway.txt"], "roughness class A..H"),
    (["--speed-kmh", "0"], "speed-kmh"),
    (["--speed-kmh", "-5"], "speed-kmh"),
    (["--speed-kmh", "nan"], "speed-kmh"),
    (["--speed-kmh", "500"], "at most 108 km/h"),
    (["--set", "tug.mass"], "group.field=value"),
    (["--set", "tugg.mass=1"], "unknown parameter group"),
    (["--set", "tug.weight=1"], "unknown parameter tug.weight"),
    (["--set", "tug.mass=heavy"], "tug.mass must be a number"),
    (["--set", "tug.mass=1e308"], "plausible range"),
    (["--rerun", "rec.txt"], "FILE.rrd"),
    (["--set", "runway.friction_patches=[{start_x_m = 10, end_x_m = 20, mu_scale = -1}]"],
     "runway.friction_patches[0].mu_scale must be non-negative"),
    (["--set", "runway.friction_patches=[{start_x_m = 10, end_x_m = 20, film_m = nan}]"],
     "runway.friction_patches[0].film_m must be finite"),
    (["--condition", "patch-wet", "--set", "runway.friction_patches=[{start_x_m = 20, end_x_m = 40, mu_scale = 1}]"],
     "runway.friction_patches[0] [20, 40] m and condition patch-wet's patch 0 [3, 27] m overlap"),
])
def test_run_and_crosscheck_options_are_validated(tmp_path, args, needle):
    for cmd in ("run", "crosscheck"):
        if cmd == "crosscheck" and args[0] == "--rerun":
            continue
        extra = ["--out", str(tmp_path / "o"), "--quiet"] if cmd == "run" else []
        assert needle in _one_line_error(aeotts(cmd, *args, *extra)), (cmd, args)
    assert not (tmp_path / "o").exists()


def test_runway_class_in_a_params_file_points_to_the_option(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[runway]\nclass = "D"\n')
    line = _one_line_error(aeotts("run", "--params", str(f), "--quiet", "--out", str(tmp_path / "o")))
    assert "runway.class" in line and "--runway" in line


def test_run_refuses_a_run_above_the_memory_budget(tmp_path):
    """sim.timestep = 1e-5 for an hour: 3.6e7 rows of every column, far above the budget;
    refused in one line before anything is built or written."""
    from aeotts_mj.core.result import COLUMNS
    line = _one_line_error(aeotts("run", "--set", "sim.timestep=1e-5", "--duration", "3600", "--quiet",
                                  "--out", str(tmp_path / "o")))
    need_gib = 2 * (3600 / 1e-4 + 1) * len(COLUMNS) * 8 / 2 ** 30
    assert f"{need_gib:.1f} GiB" in line and "budget of 2 GiB" in line
    assert not (tmp_path / "o").exists()


def test_read_only_output_folders(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: a 0o555 folder is still writable")
        assert "not writable" in _one_line_error(aeotts("run", "--out", str(ro), "--quiet"))
        assert "cannot create output folder" in _one_line_error(aeotts("run", "--out", str(ro / "sub"), "--quiet"))
        assert "(of --rerun)" in _one_line_error(aeotts("run", "--rerun", str(ro / "x.rrd"), "--quiet",
                                                        "--out", str(tmp_path / "o")))
    finally:
        ro.chmod(0o755)


def test_full_disk_is_refused_before_simulating(tmp_path, monkeypatch, capsys):
    import shutil
    from aeotts_mj import cli
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10 ** 9, 10 ** 9, 0))

    def no_sim(*a, **k):
        raise AssertionError("nothing may be simulated")
    monkeypatch.setattr("aeotts_mj.loop.simulation.Simulation", no_sim)
    assert cli.main(["run", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no space left" in err[0]


@pytest.mark.parametrize("failing", ["write_csv", "write_spectrum_csv"])
def test_full_disk_after_the_run_is_exit_3(tmp_path, monkeypatch, capsys, failing):
    """ENOSPC while the outputs are written: one line naming the file, exit 3, no traceback."""
    import errno
    from aeotts_mj import cli
    from aeotts_mj.core import result

    def full(self, path, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(result.Result, failing, full)
    code = cli.main(["run", "--controller", "none", "--duration", "0.6", "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3 and len(err) == 1, err
    name = "paper_standard_none_seed1" + (".csv" if failing == "write_csv" else ".spectrum.csv")
    assert err[0].startswith(f"aeotts: error: cannot write {tmp_path / name}: No space left on device")


def test_progress_is_speed_lost_and_ends_at_100_percent():
    """Progress: 0 before onset, (v_onset − v)/(v_onset − stop_speed) after, 100 % at the stop."""
    from types import SimpleNamespace
    from aeotts_mj import cli
    p = preset("paper")
    sim = SimpleNamespace(params=p, am=SimpleNamespace(handles=SimpleNamespace(dof={"aircraft_x": 0})),
                          d=SimpleNamespace(qvel=np.array([11.0])))
    bar = cli._progress(sim, "x", enabled=False)
    assert bar.fraction(0.1, 11.1) == 0.0
    v0, vs = 11.0, p.sim.stop_speed
    assert bar.fraction(0.6, v0) == 0.0
    assert bar.fraction(1.0, (v0 + vs) / 2) == pytest.approx(0.5, abs=1e-12)
    assert bar.fraction(3.0, vs) == pytest.approx(1.0, abs=1e-12) and bar.fraction(3.0, 0.0) == 1.0
    shown = cli._progress(sim, "x", enabled=True)
    shown.update(0.6)
    sim.d.qvel[0] = 5.0
    shown.update(1.0)
    assert 40.0 < shown.bar.n < 60.0       # (11 − 5)/(11 − 0.05) = 54.8 %, less the 0.5 % drawing step
    shown.close(done=True)
    assert shown.bar.n == pytest.approx(100.0)


def test_tune_json_names_carry_units():
    p = aeotts("tune", "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    assert {"kp_Pa", "ki_Pa_per_s", "ultimate_gain_Pa", "kd_pid_Pa_s"} <= set(obj)
    assert not {"kp", "ki", "ultimate_gain"} & set(obj)
    # the names hold what they say: the Ziegler-Nichols PI rule Kp = 0.45·Ku, Ti = Tu/1.2
    # (textbook constants, typed here), to round-off
    assert obj["kp_Pa"] == pytest.approx(0.45 * obj["ultimate_gain_Pa"], rel=1e-12)
    assert obj["ki_Pa_per_s"] == pytest.approx(obj["kp_Pa"] * 1.2 / obj["ultimate_period_s"], rel=1e-12)


def test_terrain_generate_never_replaces_without_force(tmp_path):
    args = ("terrain", "generate", "--class", "B", "--seed", "5", "--length", "60", "--out", str(tmp_path / "r.bin"))
    assert aeotts(*args).returncode == 0
    line = _one_line_error(aeotts(*args))
    assert "r.bin exists" in line and "--force" in line
    assert aeotts(*args, "--force").returncode == 0
    check = json.loads(aeotts("terrain", "check", str(tmp_path / "r.bin"), "--json").stdout)
    assert "start_x_m" in check and "x_start_m" not in check


def test_view_options(tmp_path):
    assert "127.0.0.1" in aeotts("view", "--help").stdout and "1 it cannot open" in aeotts("view", "--help").stdout
    f = tmp_path / "x.rrd"
    f.write_bytes(b"RRF2" + b"\0" * 16)
    assert "not an IP address" in _one_line_error(aeotts("view", "--bind", "everywhere", str(f)))


def test_crosscheck_takes_the_runway_speed_and_set_options():
    """--runway, --speed-kmh and --set reach both models: a class-B runway, 30 km/h; the
    braking distance of a stop whose deceleration only grows (the aircraft's brake ramp)
    lies between v0·t/2 and v0·t."""
    p = aeotts("crosscheck", "--controller", "none", "--runway", "B", "--speed-kmh", "30",
               "--set", "tug.mass=1.35e4", "--json")
    assert p.returncode == 0, p.stderr
    obj = json.loads(p.stdout)
    prov = obj["provenance"]
    assert (prov["runway_source"], prov["runway_class"]) == ("class", "B")
    assert prov["initial_speed_mps"] == pytest.approx(30 / 3.6, rel=1e-12) and prov["params_set"] == ["tug.mass=1.35e4"]
    assert obj["stopped"] == {"analytic": True, "mujoco": True}
    v0 = 30 / 3.6
    for model in ("analytic", "mujoco"):
        d, t = obj["summary"]["braking_distance_m"][model], obj["summary"]["stop_time_s"][model]
        assert 0.5 * v0 * t < d < v0 * t, (model, d, t)


@pytest.mark.parametrize("which", ["--out", "--rerun"])
def test_unwritable_folders_are_refused_before_simulating(tmp_path, monkeypatch, capsys, which):
    """The same refusal as the 0o555 test, runnable as root: the folder reports itself not
    writable (os.access), and nothing is built or simulated."""
    from aeotts_mj import cli
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **k: False if Path(p) == ro else real(p, mode, **k))

    def no_sim(*a, **k):
        raise AssertionError("nothing may be simulated")
    monkeypatch.setattr("aeotts_mj.loop.simulation.Simulation", no_sim)
    argv = ["run", "--quiet"] + (["--out", str(ro)] if which == "--out"
                                 else ["--out", str(tmp_path / "o"), "--rerun", str(ro / "sub" / "x.rrd")])
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not writable" in err[0] and str(ro) in err[0], err
    assert not (ro / "sub").exists() and not (tmp_path / "o").exists()


@pytest.mark.parametrize("cmd", [["crosscheck", "--controller", "none"], ["tune"]])
def test_failures_of_other_commands_are_one_line(tmp_path, cmd):
    """A clamp so stiff that the run diverges, in crosscheck: one line with the simulated
    time, exit 3 (it was a traceback and exit 1); an untunable brake in tune: one line,
    exit 2, as in run."""
    f = tmp_path / "p.toml"
    if cmd[0] == "crosscheck":
        f.write_text("[puhs]\ncontact_stiffness = 1e13\n")
        line = _one_line_error(aeotts(*cmd, "--params", str(f), "--json"), code=3)
        assert "simulated time reached" in line
    else:
        f.write_text("[brakes]\ntug_torque_gain = 1e-7\n")
        line = _one_line_error(aeotts(*cmd, "--params", str(f), "--json"), code=2)
        assert "cannot tune the PI slip loop" in line


def test_a_runway_that_does_not_cover_the_train_is_bad_input(tmp_path):
    """A runway starting in front of the train (runway.start_x = 0): the start finds a
    wheel off the heightfield, one line, exit 2, nothing written (it was a traceback)."""
    out = tmp_path / "o"
    line = _one_line_error(aeotts("run", "--controller", "none", "--set", "runway.start_x=0", "--quiet",
                                  "--out", str(out)))
    assert "off the runway heightfield at the start" in line and not out.exists()


def test_patch_wet_run_records_the_front_wheel_entering_the_patch(tmp_path):
    # 0.3 s of patch-wet: the tug's front wheel, 0.5 m ahead of the tug's CG (tug_x_m = 0 at
    # the start), reaches the patch at world x = 3 m near t = 0.22 s at 11.1 m/s. Its scale
    # column is 1 before and the 3 mm film's after, held per 10 ms period: it changes on the
    # first row whose period began on the patch, so within one period's travel (0.11 m) past
    # the edge; the rear wheel (4 m behind) and the main wheel stay dry.
    out = tmp_path / "o"
    p = aeotts("run", "--condition", "patch-wet", "--duration", "0.3", "--quiet", "--json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["condition"] == "patch-wet"
    cols, _ = read_csv(out / "paper_patch-wet_opt-fuzzy_seed1.csv")
    front = cols["tug_front_surface_scale"]
    k = int(np.argmax(front < 1.0))
    assert k > 0 and np.all(front[:k] == 1.0) and np.all(front[k:] == pytest.approx(0.60, abs=0.02))
    x_prev = cols["tug_x_m"][k - 1] + 0.5          # the front wheel at the start of row k's period
    assert 3.0 - 0.01 <= x_prev <= 3.0 + 0.12, x_prev
    assert cols["tug_x_m"][k - 2] + 0.5 < 3.0
    assert np.all(cols["tug_rear_surface_scale"] == 1.0) and np.all(cols["main_surface_scale"] == 1.0)
