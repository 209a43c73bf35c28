"""Tests of aeotts_mj/core/result.py: metrics, extrema and estimator metrics, CSV, atomic writes.

Everything here runs on synthetic columns whose metrics are known by hand: a cosine of
known amplitude for the peak and RMS force, a uniform deceleration for the braking
distance and stop time, a cosine with a stepped envelope for the extrema, and an
estimate with a known offset for the estimator metrics. The sampling (control period,
brake onset, initial speed) is the paper preset's, read from ``preset("paper")``.
Real runs' CSV determinism and a real divergence's partial CSV are covered by
tests/test_sim.py; this file covers the format itself.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import errno
import os
import signal
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from aeotts_mj.core import result as R
from aeotts_mj.core.assessment import f_tow_N
from aeotts_mj.core.params import G, longitudinal_masses
from aeotts_mj.core.presets import preset

PARAMS = preset("paper")
DT = PARAMS.sim.timestep * PARAMS.sim.control_substeps   # one sample per control period
ONSET = PARAMS.sim.brake_onset
V0 = PARAMS.sim.initial_speed
N_PRE = round(ONSET / DT)          # samples before onset
N_WIN = 200                             # samples from onset on: 2 s = 4 periods of a 2 Hz cosine
F_HZ = 2.0                              # the clamp's ringing frequency (README), any would do
A = 3.0e4                               # force amplitude [N], of Table 3's order
X0 = 12.0                               # aircraft position at t = 0 [m]

# Round-off: metrics are sums and differences of a few hundred doubles of order 1e4 N or
# 10 m; 1e-12 relative is ~100 ulps of margin and far below any real error (one sample
# more or less in the window changes them by > 1e-3).
ROUND_OFF_REL = 1e-12


def _time() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(N_PRE + N_WIN) * DT
    return t, t - ONSET


def _envelope_force() -> np.ndarray:
    """Window part of a cosine at F_HZ whose amplitude is constant over each half period
    around its peaks (τ = j/(2·F_HZ)) and steps at the zero crossings (between samples),
    so that the local extrema are exactly the peaks, of magnitude ENVELOPE[j]·A."""
    _, tau = _time()
    tau = tau[N_PRE:]
    j = np.rint(tau * 2 * F_HZ).astype(int)
    return A * ENVELOPE[j] * np.cos(2 * math.pi * F_HZ * tau)


ENVELOPE = np.array([1.0, 0.9, 0.2, 0.6, 0.05, 0.3, 0.08, 0.5, 0.15])
# interior peaks j = 1..7 at window samples 25·j; above 10 % of the peak (A, at τ = 0, the
# window's first sample, not an interior extremum): j = 1, 2, 3, 5, 7
SAMPLES_PER_HALF_PERIOD = round(1 / (2 * F_HZ * DT))
EXTREMA_ABOVE_10PCT = SAMPLES_PER_HALF_PERIOD * np.array([1, 2, 3, 5, 7])


def _result(ft_window: np.ndarray, *, estimate: bool = False, **kw) -> R.Result:
    """A Result with a pre-onset stretch (ft = 5·A there, which no metric may see), the
    window force ``ft_window`` and a uniform deceleration from V0 to rest over the window."""
    t, tau = _time()
    tw = tau[-1]
    decel = V0 / tw
    x = np.where(tau < 0, X0 + V0 * tau, X0 + V0 * tau - 0.5 * decel * np.maximum(tau, 0) ** 2)
    v = np.where(tau < 0, V0, V0 - decel * np.maximum(tau, 0))
    c = {"time_s": t, "ft_N": np.r_[np.full(N_PRE, 5 * A), ft_window], "aircraft_x_m": x,
         "aircraft_speed_mps": v, "tug_speed_mps": v.copy(), "tug_x_m": x + 19.0}
    if estimate:
        c["ft_est_N"] = c["ft_N"] + EST_OFFSET_N
        c["tug_speed_est_mps"] = c["tug_speed_mps"] + EST_TUG_SPEED_OFFSET
        c["aircraft_speed_est_mps"] = c["aircraft_speed_mps"] + EST_AIRCRAFT_SPEED_OFFSET
        c["aircraft_x_est_m"] = c["aircraft_x_m"] + EST_DRIFT_MPS * np.maximum(tau, 0)
        c["tug_x_est_m"] = c["tug_x_m"].copy()
        c["ft_est_valid"] = (tau >= 0).astype(float)
    args = {"condition": "standard", "controller": "opt-fuzzy", "seed": 1, "columns": c,
            "brake_onset_s": ONSET, "stopped": True}
    args.update(kw)
    return R.Result(**args)


EST_OFFSET_N = 300.0
EST_TUG_SPEED_OFFSET = 0.1
EST_AIRCRAFT_SPEED_OFFSET = -0.2
EST_DRIFT_MPS = 0.02


def _cosine() -> np.ndarray:
    _, tau = _time()
    return A * np.cos(2 * math.pi * F_HZ * tau[N_PRE:])


# ------------------------------------------------------------------ metrics
def test_window_starts_at_onset_within_clock_round_off():
    r = _result(_cosine())
    assert int(np.sum(r.window())) == N_WIN
    # a clock accumulated over hundreds of steps lands a few 1e-14 s off the onset: it counts
    t = r.columns["time_s"].copy()
    t[N_PRE] = ONSET - 1e-13
    r2 = dataclasses.replace(r, columns=dict(r.columns, time_s=t))
    assert bool(r2.window()[N_PRE]) and not bool(r2.window()[N_PRE - 1])


def test_metrics_of_a_cosine_and_a_uniform_deceleration():
    r = _result(_cosine(), wall_time_s=0.25)
    m = r.metrics()
    # the pre-onset 5·A stretch is not in the window: the peak is the cosine's amplitude,
    # reached at the window's first sample (τ = 0)
    assert m["peak_nlg_force_N"] == pytest.approx(A, rel=ROUND_OFF_REL)
    # 200 samples over exactly 4 periods: the discrete mean of cos² is exactly 1/2
    assert m["rms_nlg_force_N"] == pytest.approx(A / math.sqrt(2), rel=ROUND_OFF_REL)
    t_stop = (N_WIN - 1) * DT
    assert m["stop_time_s"] == pytest.approx(t_stop, rel=ROUND_OFF_REL)
    assert m["braking_distance_m"] == pytest.approx(0.5 * V0 * t_stop, rel=ROUND_OFF_REL)
    sim_t = (N_PRE + N_WIN - 1) * DT
    assert m["sim_time_s"] == pytest.approx(sim_t, rel=ROUND_OFF_REL)
    assert m["realtime_factor"] == pytest.approx(sim_t / 0.25, rel=ROUND_OFF_REL)
    assert m["wall_time_s"] == 0.25
    assert (m["condition"], m["controller"], m["seed"]) == ("standard", "opt-fuzzy", 1)
    assert m["stopped"] is True and m["partial"] is False and "failure" not in m
    # no estimate columns, no weight in meta: no estimator or assessment metrics
    assert not any(k.startswith("est_") for k in m) and "nlg_limit_ratio" not in m


def test_airborne_share_counts_the_window_samples_without_load():
    """Rear wheel off the runway for 50 of the window's 200 samples (and for the whole
    pre-onset stretch, which must not count): 25 %; the front wheel always loaded: 0 %."""
    r = _result(_cosine())
    c = dict(r.columns)
    n = c["time_s"].size
    rear = np.full(n, 2.0e4)
    rear[:N_PRE] = 0.0
    rear[N_PRE + 10:N_PRE + 60] = 0.0
    c["tug_rear_normal_load_N"], c["tug_front_normal_load_N"] = rear, np.full(n, 1.5e5)
    m = dataclasses.replace(r, columns=c).metrics()
    assert m["tug_rear_airborne_pct"] == pytest.approx(100.0 * 50 / N_WIN, rel=ROUND_OFF_REL)
    assert m["tug_front_airborne_pct"] == 0.0
    assert "tug_rear_airborne_pct" not in r.metrics()      # no load columns, no share


def test_metrics_without_wall_time_or_window():
    m = _result(_cosine(), stopped=False).metrics()
    assert math.isnan(m["realtime_factor"]) and m["stopped"] is False
    late = _result(_cosine(), brake_onset_s=10.0)       # onset after the last sample
    m = late.metrics()
    for k in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m", "stop_time_s"):
        assert math.isnan(m[k]), k


def test_metrics_carry_the_nlg_assessment_of_the_window():
    w = longitudinal_masses(PARAMS)[1] * G
    limit = 4.0e4
    r = _result(_cosine(), meta={"aircraft_weight_N": w, "nlg_operator_limit_N": limit})
    m = r.metrics()
    f_tow = f_tow_N(w)[0]
    # the window's peak (A), not the pre-onset 5·A: same samples as peak_nlg_force_N
    assert m["f_tow_N"] == pytest.approx(f_tow, rel=ROUND_OFF_REL)
    assert m["nlg_limit_ratio"] == pytest.approx(A / f_tow, rel=ROUND_OFF_REL)
    assert m["operator_limit_ratio"] == pytest.approx(A / limit, rel=ROUND_OFF_REL)
    # the paper preset has no operator limit (0 = none): no operator ratio
    m0 = _result(_cosine(), meta={"aircraft_weight_N": w,
                                  "nlg_operator_limit_N": PARAMS.aircraft.nlg_operator_limit}).metrics()
    assert PARAMS.aircraft.nlg_operator_limit == 0.0 and "operator_limit_ratio" not in m0


def test_partial_result_is_marked_in_metrics_and_csv(tmp_path):
    full = _result(_cosine())
    part = dataclasses.replace(full, partial=True, failure="NaN in the state", stopped=False)
    m = part.metrics()
    assert m["partial"] is True and m["failure"] == "NaN in the state"
    text = part.to_csv_text()
    first, rest = text.split("\n", 1)
    assert first == "# PARTIAL RESULT: NaN in the state"
    assert rest == full.to_csv_text()            # the marker line is the only difference
    # the name gets '.partial' once, whether or not the caller already asked for it
    assert part.write_csv(tmp_path / "run.csv").name == "run.partial.csv"
    assert part.write_csv(tmp_path / "b.partial.csv").name == "b.partial.csv"
    assert not (tmp_path / "run.csv").exists() and not (tmp_path / "b.partial.partial.csv").exists()
    # a complete run keeps its name
    assert full.write_csv(tmp_path / "ok.csv").name == "ok.csv"


# ------------------------------------------------------------ extrema, estimator
def test_force_extrema_of_a_stepped_cosine():
    ft = _envelope_force()
    np.testing.assert_array_equal(R.force_extrema(ft), EXTREMA_ABOVE_10PCT)
    # every interior peak without the threshold, and only the two above 55 %
    np.testing.assert_array_equal(R.force_extrema(ft, 0.0), SAMPLES_PER_HALF_PERIOD * np.arange(1, 8))
    np.testing.assert_array_equal(R.force_extrema(ft, 0.55), SAMPLES_PER_HALF_PERIOD * np.array([1, 3]))
    for short in (np.zeros(0), np.array([1.0, -1.0])):
        e = R.force_extrema(short)
        assert e.size == 0 and e.dtype.kind == "i"


def test_estimator_metrics_with_a_known_offset():
    r = _result(_envelope_force(), estimate=True)
    got = R.estimator_metrics(r.columns, r.window())
    # a constant offset δ: over the three largest extrema (0.9, 0.6, 0.5 A) the worst
    # relative error is at 0.5·A (the paper's measure); over every extremum above 10 %,
    # as a share of the window's peak |Ft| (A, at its first sample), it is δ/A
    small = np.min(np.abs(ENVELOPE[[1, 2, 3, 5, 7]]))
    third = np.sort(np.abs(ENVELOPE[[1, 2, 3, 5, 7]]))[-R.PAPER_EXTREMA]
    peak = np.max(np.abs(ENVELOPE))
    expect = {
        "est_peak_force_error_pct": 100.0 * EST_OFFSET_N / (third * A),
        "est_extrema_error_pct_of_peak": 100.0 * EST_OFFSET_N / (peak * A),
        "est_extrema_abs_error_N": EST_OFFSET_N,
        "est_force_rmse_N": EST_OFFSET_N,
        "est_speed_rmse_mps": math.sqrt((EST_TUG_SPEED_OFFSET ** 2 + EST_AIRCRAFT_SPEED_OFFSET ** 2) / 2),
        "est_distance_error_m": EST_DRIFT_MPS * (N_WIN - 1) * DT,
    }
    assert small == 0.2 and third == 0.5 and peak == 1.0    # the hand values the comment above names
    assert set(got) == set(expect)
    for k, v in expect.items():
        # offsets of 300 N on forces of 1e4 N: the subtraction loses ~7 bits, 1e-9 is ample
        assert got[k] == pytest.approx(v, rel=1e-9), k
    # Result.metrics reports the same numbers
    m = r.metrics()
    for k in expect:
        assert m[k] == got[k], k


def test_estimator_metrics_need_a_valid_estimate_in_the_window():
    r = _result(_envelope_force(), estimate=True)
    c = dict(r.columns, ft_est_valid=np.zeros(len(r)))
    assert R.estimator_metrics(c, r.window()) == {}
    c = {k: v for k, v in r.columns.items() if k != "ft_est_valid"}
    assert R.estimator_metrics(c, r.window()) == {}


def test_record_estimate():
    c = {k: np.full(3, np.nan) for k in ("ft_est_N", "tug_speed_est_mps", "aircraft_speed_est_mps",
                                         "tug_x_est_m", "aircraft_x_est_m", "ft_est_valid")}
    R.record_estimate(c, 1, SimpleNamespace(Ft=1.0, v1=2.0, v2=3.0, x1=4.0, x2=5.0))
    R.record_estimate(c, 2, None)
    assert [c[k][1] for k in ("ft_est_N", "tug_speed_est_mps", "aircraft_speed_est_mps", "tug_x_est_m",
                              "aircraft_x_est_m", "ft_est_valid")] == [1.0, 2.0, 3.0, 4.0, 5.0, 1.0]
    assert c["ft_est_valid"][2] == 0.0 and math.isnan(c["ft_est_N"][2])   # no estimate: nothing written


def test_load_spectrum_of_the_window(tmp_path):
    """Rainflow of 0, 30k, −45k, 10k (the start of the window; a NaN tail and the pre-onset
    samples left out): three half cycles, by hand (ASTM E1049): 30k about 15k, 75k about
    −7.5k, 55k about −17.5k; sorted by decreasing range."""
    t, _ = _time()
    ft = np.full(t.size, np.nan)
    ft[:N_PRE] = 1e6
    ft[N_PRE:N_PRE + 4] = [0.0, 30e3, -45e3, 10e3]
    r = _result(np.zeros(N_WIN))
    r.columns["ft_N"] = ft
    expect = [(75e3, -7.5e3, 0.5), (55e3, -17.5e3, 0.5), (30e3, 15e3, 0.5)]
    assert r.load_spectrum() == expect
    path = r.write_spectrum_csv(tmp_path / "s.csv")
    assert path.read_text() == "range_N,mean_N,count\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in expect)
    r.columns["ft_N"] = np.r_[ft[:N_PRE], 1.0, 2.0, np.full(N_WIN - 2, np.nan)]
    assert r.load_spectrum() == []          # fewer than three finite samples


# ------------------------------------------------------------------------ CSV
def test_csv_exact_bytes():
    r = R.Result("standard", "none", 1, {"ft_N": np.array([1.5, -2.25, 0.1 + 0.2]),
                                         "time_s": np.array([0, 1, 2]),        # integers: written as floats
                                         "not_a_column": np.ones(3)},
                 brake_onset_s=0.0, stopped=True)
    # columns in COLUMNS order (time first), unknown keys dropped, shortest round-trip repr
    assert r.to_csv_text() == "time_s,ft_N\n0.0,1.5\n1.0,-2.25\n2.0,0.30000000000000004\n"
    assert R.COLUMNS[0] == "time_s" and len(set(R.COLUMNS)) == len(R.COLUMNS)


def test_csv_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(20251213)
    n = 7
    cols = {name: rng.normal(scale=10.0 ** rng.integers(-6, 7), size=n) for name in R.COLUMNS}
    cols["time_s"] = np.arange(n) * DT
    cols["ft_N"][:6] = [np.nan, np.inf, -np.inf, -0.0, 5e-324, 1.7976931348623157e308]
    r = R.Result("wet", "avg-pi", 3, cols, brake_onset_s=ONSET, stopped=False)
    path = r.write_csv(tmp_path / "r.csv")
    rows = list(csv.reader(io.StringIO(path.read_text())))
    assert rows[0] == list(R.COLUMNS) and len(rows) == n + 1
    back = {name: np.array([float(row[i]) for row in rows[1:]]) for i, name in enumerate(rows[0])}
    for name in R.COLUMNS:
        # bit for bit: the same doubles, NaN in the same places, the sign of −0.0 kept
        np.testing.assert_array_equal(back[name], cols[name], err_msg=name)
        assert np.array_equal(np.signbit(back[name]), np.signbit(cols[name])), name
    # the same input gives the same bytes
    again = R.Result("wet", "avg-pi", 3, {k: v.copy() for k, v in cols.items()}, ONSET, False)
    assert again.write_csv(tmp_path / "again.csv").read_bytes() == path.read_bytes()


# --------------------------------------------------------------- atomic write
def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_write_atomic_writes_text_and_bytes_with_the_usual_mode(tmp_path):
    p = tmp_path / "deep" / "er" / "f.txt"                # parents created
    R.write_atomic(p, "µ = 0.8\n")
    assert p.read_bytes() == "µ = 0.8\n".encode()
    R.write_atomic(p, b"\x00\xff")                        # bytes verbatim, replacing the file
    assert p.read_bytes() == b"\x00\xff"
    umask = os.umask(0)
    os.umask(umask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~umask     # not mkstemp's 0600
    assert _leftovers(p.parent) == []


def test_write_atomic_leaves_no_partial_file_when_the_writer_raises(tmp_path):
    p = tmp_path / "out.csv"
    with pytest.raises(UnicodeEncodeError):
        R.write_atomic(p, "half written \ud800")          # a lone surrogate cannot be encoded
    assert not p.exists() and _leftovers(tmp_path) == []
    # an existing file survives a failed replacement untouched
    R.write_atomic(p, "old\n")
    with pytest.raises(UnicodeEncodeError):
        R.write_atomic(p, "new \ud800")
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []


@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()], ids=["OSError", "interrupt"])
def test_write_atomic_cleans_up_after_a_failed_rename(tmp_path, monkeypatch, exc):
    p = tmp_path / "out.csv"
    R.write_atomic(p, "old\n")

    def boom(*_a, **_k):
        raise exc
    monkeypatch.setattr(R.os, "replace", boom)
    with pytest.raises(type(exc)):
        R.write_atomic(p, "new\n")
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []


def test_make_output_dir(tmp_path):
    class Bad(Exception):
        pass
    p = R.make_output_dir(tmp_path / "a" / "b", Bad)
    assert p.is_dir() and p == tmp_path / "a" / "b"
    assert R.make_output_dir(p, Bad) == p                 # an existing folder is fine
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(Bad, match=r"cannot create output folder .*file/sub"):
        R.make_output_dir(blocker / "sub", Bad)
    with pytest.raises(Bad, match=r"^cannot create output folder the results folder: "):
        R.make_output_dir(blocker / "sub", Bad, label="the results folder")


def test_jsonable():
    x = {1: (np.float64(1.5), np.int64(2), np.bool_(True)), "p": Path("/a/b"),
         "bad": [math.nan, np.float32(np.inf), -math.inf], "ok": "s"}
    y = R.jsonable(x)
    assert y == {"1": [1.5, 2, True], "p": "/a/b", "bad": [None, None, None], "ok": "s"}
    assert type(y["1"][0]) is float and type(y["1"][1]) is int and type(y["1"][2]) is bool
    json.dumps(y, allow_nan=False)                        # what every --json writes


def test_write_atomic_leaves_nothing_on_a_full_disk(tmp_path, monkeypatch):
    """ENOSPC in the middle of the data: the error reaches the caller, the old file is
    untouched and no temporary file (named or not) is left."""
    p = tmp_path / "out.csv"
    R.write_atomic(p, "old\n")
    real_write = os.write

    def full(fd, data):
        real_write(fd, bytes(data[:1]))
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(R.os, "write", full)
    with pytest.raises(OSError, match="No space left"):
        R.write_atomic(p, "new\n" * 1000)
    monkeypatch.undo()
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the unnamed temporary file is Linux's O_TMPFILE")
def test_write_atomic_leaves_no_tmp_file_when_killed_mid_write(tmp_path):
    """A SIGTERM while the bytes are being written kills the process (no handler is
    installed, so no cleanup code can run): the data lives in an unnamed file until it is
    complete, so nothing is left in the folder (a mkstemp file would be left as .tmp)."""
    target = tmp_path / "out.csv"
    code = ("import os, signal, sys\n"
            "from aeotts_mj.core import result\n"
            "real = os.write\n"
            "def w(fd, data):\n"
            "    real(fd, bytes(data[:10]))\n"
            "    os.kill(os.getpid(), signal.SIGTERM)\n"
            "    return 10\n"
            "os.write = w\n"
            f"result.write_atomic({str(target)!r}, 'x' * 100000)\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(os.path.abspath(x) for x in env.get("PYTHONPATH", ".").split(os.pathsep))
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == -signal.SIGTERM, p.stderr
    assert list(tmp_path.iterdir()) == []


def test_write_atomic_keeps_no_global_state(tmp_path):
    """No signal handler is installed and the umask is what it was."""
    before = (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT))
    umask = os.umask(0o022)
    try:
        R.write_atomic(tmp_path / "a.txt", "a")
        assert os.umask(0o022) == 0o022
    finally:
        os.umask(umask)
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


# ------------------------------------------------------------- issue 16
def test_a_capped_run_has_no_braking_distance_or_stop_time():
    """A run that reached its cap before the stop: the distance and time since onset are
    kept under their own names (½·V0·t of the uniform deceleration), the stop metrics are
    NaN (null in JSON) and the reason names the cap and the speed left."""
    m = _result(_cosine(), stopped=False).metrics()
    t_win = (N_WIN - 1) * DT
    assert m["braking_distance_m"] is None and m["stop_time_s"] is None
    assert m["distance_since_onset_m"] == pytest.approx(0.5 * V0 * t_win, rel=ROUND_OFF_REL)
    assert m["time_since_onset_s"] == pytest.approx(t_win, rel=ROUND_OFF_REL)
    assert m["incomplete_reason"].startswith(f"the duration cap ({(N_PRE + N_WIN - 1) * DT:.6g} s) was reached")
    assert R.jsonable(m)["braking_distance_m"] is None
    stopped = _result(_cosine()).metrics()
    assert "incomplete_reason" not in stopped and "distance_since_onset_m" not in stopped
    failed = _result(_cosine(), stopped=False, partial=True, failure="NaN in the state").metrics()
    assert failed["incomplete_reason"] == "the simulation failed: NaN in the state"


def test_provenance_heads_both_csvs_and_reads_back(tmp_path):
    prov = {"aeotts_version": "9.9", "params_file": None, "params_set": ["tug.mass=1.4e4"], "runway_seed": 3,
            "command_line": "aeotts run --seed 3"}
    r = dataclasses.replace(_result(_cosine()), provenance=prov)
    path = r.write_csv(tmp_path / "a.csv")
    lines = path.read_text().splitlines()
    assert lines[:5] == ["# aeotts_version: 9.9", "# params_file: null", '# params_set: ["tug.mass=1.4e4"]',
                         "# runway_seed: 3", "# command_line: aeotts run --seed 3"]
    assert lines[5].startswith("time_s,")
    cols, head = R.read_csv(path)
    assert head == {k: v for k, v in zip(prov, ["9.9", "null", '["tug.mass=1.4e4"]', "3", "aeotts run --seed 3"])}
    np.testing.assert_array_equal(cols["ft_N"], r.columns["ft_N"])   # repr() floats: exact
    spec = r.write_spectrum_csv(tmp_path / "a.spectrum.csv")
    assert spec.read_text().splitlines()[5] == "range_N,mean_N,count"
    scols, shead = R.read_csv(spec)
    assert shead == head and len(scols["count"]) == len(r.load_spectrum())


def test_a_complete_result_removes_a_stale_partial_file(tmp_path):
    full = _result(_cosine())
    part = dataclasses.replace(full, partial=True, failure="NaN in the state", stopped=False)
    assert part.write_csv(tmp_path / "run.csv").name == "run.partial.csv"
    full.write_csv(tmp_path / "other.csv")                      # another name: left alone
    assert (tmp_path / "run.partial.csv").exists()
    full.write_csv(tmp_path / "run.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.csv", "run.csv"]
    part.write_csv(tmp_path / "run.csv")                        # a partial never removes the full file
    assert (tmp_path / "run.csv").exists() and (tmp_path / "run.partial.csv").exists()


def test_preallocation_is_what_a_capped_run_allocates(paper):
    """A capped run keeps every preallocated row: its row count, times the columns, twice
    (the arrays and the Result's copy), 8 bytes each, is preallocation_bytes."""
    from aeotts_mj.loop.simulation import Simulation
    s = Simulation(paper, "standard", "none", seed=1)
    r = s.run(duration=0.3)
    assert not r.stopped
    period = paper.sim.timestep * paper.sim.control_substeps
    assert R.preallocation_bytes(0.3, period) == 2 * len(r) * len(r.columns) * 8
    # the default cap is far inside the budget; an hour at a 1e-5 s step (1e-4 s period) is not
    assert R.preallocation_bytes(paper.sim.max_duration, period) < R.MEMORY_BUDGET_BYTES / 1000
    assert R.preallocation_bytes(3600.0, 1e-4) > 10 * R.MEMORY_BUDGET_BYTES


def test_onboard_metrics_convergence_counts_changes_above_the_estimator_s_speed_only():
    """mu_convergence_time_s: a 30 % drop of the plant's μ* at 8 m/s is a change, tracked
    from the sample it happens (the estimate follows 0.05 s later: 0.05 s, to the 0.01 s
    sampling); the same drop at 1 m/s, below the friction estimator's min_speed (where it
    makes no update and μ* moves with the speed itself), is not counted."""
    from aeotts_mj.core.result import MU_CHANGE_REL, onboard_metrics
    t = np.arange(0.0, 2.0, 0.01)
    n = t.size

    def cols(v_change):
        v = np.where(t < 1.0, 8.0, v_change)
        mu = np.where(t < 1.0, 0.8, 0.8 * (1.0 - 6 * MU_CHANGE_REL))
        mu_e = np.where(t < 1.05, 0.8, mu)
        c = {"time_s": t, "tug_speed_mps": v, "friction_excited": np.ones(n)}
        for w in ("tug_front", "tug_rear"):
            c[f"{w}_load_est_N"] = c[f"{w}_normal_load_N"] = np.full(n, 5e4)
            c[f"{w}_mu_peak"], c[f"{w}_mu_peak_est"] = mu, mu_e
        return c

    w = np.ones(n, dtype=bool)
    fast = onboard_metrics(cols(8.0), w, min_speed=1.5)["mu_convergence_time_s"]
    assert [(x["wheel"], x["change_t_s"]) for x in fast] == [("tug_front", pytest.approx(1.0)),
                                                             ("tug_rear", pytest.approx(1.0))]
    assert all(x["time_s"] == pytest.approx(0.05) for x in fast)
    assert onboard_metrics(cols(1.0), w, min_speed=1.5)["mu_convergence_time_s"] == []
    assert len(onboard_metrics(cols(1.0), w)["mu_convergence_time_s"]) == 2      # the default counts every change
