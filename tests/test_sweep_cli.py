"""`aeotts sweep` without running cases: the scheduler check, the folder claim, the text
summary, the wet-only sensitivity, the plots' units and F_TOW, the shipped examples, the
help text. Everything here takes milliseconds to a second (no simulation)."""

from __future__ import annotations

import os
import shutil
import socket
import threading
from pathlib import Path

import pytest

from aeotts_mj import cli
from aeotts_mj.apps import sweep
from aeotts_mj.core import resources

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _cli(capsys, *argv) -> tuple[int, str, str]:
    try:
        code = cli.main(list(argv))
    except SystemExit as exc:
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


# ------------------------------------------------------------------ --scheduler at a non-Dask server
class _Server:
    """A loopback TCP server that answers every connection with ``reply`` (or nothing)."""

    def __init__(self, reply: bytes | None):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.reply, self.conns = reply, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                c, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(c)
            if self.reply is not None:
                try:
                    c.sendall(self.reply)
                except OSError:
                    pass

    def close(self):
        for c in self.conns:
            c.close()
        self.sock.close()


# Junk that Dask reads as a frame length of about 3 EiB (an HTTP server's answer).
HTTP_REPLY = b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello" * 4


@pytest.mark.parametrize("reply", [HTTP_REPLY, None], ids=["junk-bytes", "silent"])
def test_a_non_dask_server_is_one_line_and_no_output_folder(tmp_path, capsys, monkeypatch, reply):
    # the silent server is only given up on at the connect timeout: 1 s here, so that the
    # test is short (the default sweep.SCHEDULER_TIMEOUT_S is 10 s)
    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT_S", 1)
    spec = _write(tmp_path / "s.toml", '[study]\ncontrollers = ["none"]\n')
    server = _Server(reply)
    try:
        code, out, err = _cli(capsys, "sweep", str(spec), "--scheduler", server.address, "--out",
                              str(tmp_path / "out"), "--quiet")
    finally:
        server.close()
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("aeotts: error:") and server.address in lines[0]
    assert "Traceback" not in err and out == ""
    assert not (tmp_path / "out").exists()     # nothing is written before the scheduler answered


# ------------------------------------------------------------------ the bounded close of a local cluster
class _Nanny:
    """Stands for a Dask nanny: the PID of its worker process, and the no-restart signal."""

    def __init__(self, pid):
        self.pid, self.told = pid, False

    def close_gracefully(self, reason=""):
        self.told = True


class _FakeCluster:
    def __init__(self, pids, close):
        self.workers = {i: _Nanny(pid) for i, pid in enumerate(pids)}
        self.shutdown_on_close = True
        self.close = close


class _FakeClient:
    def close(self, timeout=None):
        return None


def _worker(ignore_term=False):
    """A real process standing for a worker (sleeps; optionally ignores SIGTERM), started and
    ready (it has printed 'ready', so a SIGTERM handler is in place)."""
    import subprocess
    import sys
    code = ("import signal, time\n"
            + ("signal.signal(signal.SIGTERM, signal.SIG_IGN)\n" if ignore_term else "")
            + "print('ready', flush=True)\ntime.sleep(120)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    return p


def _reap(procs):
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()


def _cluster_with(procs, close):
    cl = object.__new__(sweep._Cluster)
    cl.client, cl.cluster = _FakeClient(), _FakeCluster([p.pid for p in procs], close)
    cl._procs = cl._worker_processes()
    return cl


CLOSE_SLACK_S = 3.0
"""Allowance beyond the close's own bound for thread start, psutil polling (its wait_procs
sleeps up to 40 ms per round) and process start-up on a loaded 2-core machine [s]."""


@pytest.mark.parametrize("ignore_term", [False, True])
def test_a_hung_cluster_close_is_bounded_and_terminates_the_workers(monkeypatch, capsys, ignore_term):
    """A cluster close that never returns (as LoopRunner.stop did once in CI) is given up on
    after CLOSE_TIMEOUT_S; the worker processes, real ones here, end (SIGTERM, or SIGKILL
    for one that ignores SIGTERM: its return code says which), the nannies are told not to
    restart them, distributed's exit hook is switched off, one line on stderr, no raise."""
    import time
    monkeypatch.setattr(sweep, "CLOSE_TIMEOUT_S", 0.3)
    monkeypatch.setattr(sweep, "TERMINATE_GRACE_S", 0.5)
    procs = [_worker(ignore_term), _worker()]
    hang = threading.Event()
    try:
        cl = _cluster_with(procs, lambda timeout=None: hang.wait())
        t0 = time.monotonic()
        cl.close()
        took = time.monotonic() - t0
        codes = [p.wait(timeout=5) for p in procs]
    finally:
        hang.set()
        _reap(procs)
    # both ended (p.wait did not time out; psutil reaps them, so Popen reads no signal number):
    # the one that ignores SIGTERM only after the grace, by SIGKILL
    assert len(codes) == 2
    assert took < 0.3 + 2 * 0.5 + CLOSE_SLACK_S
    assert (took >= 0.3 + 0.5) if ignore_term else (took < 0.3 + 0.5 + CLOSE_SLACK_S)
    assert all(n.told for n in cl.cluster.workers.values()) and cl.cluster.shutdown_on_close is False
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did not close within 0.3 s" in err[0] and "2 worker process(es) terminated" in err[0]


def test_a_failing_cluster_close_is_one_line_not_a_traceback(monkeypatch, capsys):
    monkeypatch.setattr(sweep, "TERMINATE_GRACE_S", 0.5)
    procs = [_worker()]

    def boom(timeout=None):
        raise OSError("comm closed")

    try:
        _cluster_with(procs, boom).close()
        code = procs[0].wait(timeout=5)
    finally:
        _reap(procs)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code is not None and len(lines) == 1 and "failed to close (OSError: comm closed)" in lines[0]
    assert "Traceback" not in err


def test_a_cluster_that_closes_is_left_alone(capsys):
    """A close that returns in time signals no process and prints nothing."""
    procs = [_worker()]
    try:
        seen = {}
        _cluster_with(procs, lambda timeout=None: seen.setdefault("timeout", timeout)).close()
        assert procs[0].poll() is None                 # still running: not ours to stop
        assert seen["timeout"] == sweep.CLOSE_TIMEOUT_S  # Dask's own close is bounded too
    finally:
        _reap(procs)
    assert capsys.readouterr().err == ""


# ------------------------------------------------------------------ the folder claim
def test_a_second_sweep_on_the_same_folder_is_refused(tmp_path, capsys):
    spec = _write(tmp_path / "s.toml", '[study]\ncontrollers = ["none"]\n')
    out = tmp_path / "out"
    out.mkdir()
    (out / sweep.LOCK_FILE).write_text(f"{os.getpid()}\n")   # a running sweep: this process
    code, _, err = _cli(capsys, "sweep", str(spec), "--out", str(out), "--quiet")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert f"being written by another aeotts run (PID {os.getpid()}" in err
    assert (out / sweep.LOCK_FILE).exists() and not (out / "spec.toml").exists()


def test_a_stale_sweep_lock_is_reported_not_taken(tmp_path, capsys):
    import subprocess
    import sys
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    spec = _write(tmp_path / "s.toml", '[study]\ncontrollers = ["none"]\n')
    out = tmp_path / "out"
    out.mkdir()
    (out / sweep.LOCK_FILE).write_text(f"{p.pid}\n")
    code, _, err = _cli(capsys, "sweep", str(spec), "--out", str(out), "--quiet")
    assert code == 2 and "stale claim" in err and f"rm {out / sweep.LOCK_FILE}" in err
    assert (out / sweep.LOCK_FILE).read_text().strip() == str(p.pid)


# ------------------------------------------------------------------ summary and plots (synthetic rows)
WET_DRY_SPEC = """
[study]
name = "wd"
conditions = ["standard", "wet"]
controllers = ["opt-fuzzy"]
samples = 8
[random]
"wet.film_thickness" = { dist = "uniform", low = 0.5e-3, high = 1.5e-3 }
"aircraft.mass" = { dist = "uniform", low = 60000.0, high = 70000.0 }
"""


def _rows(spec):
    """One ok row per case: in the dry cases the peak force rises exactly with the film
    thickness (the spurious correlation a dry case could show by chance), in the wet cases
    it falls exactly with it; F_TOW proportional to each case's own mass."""
    rows = []
    for c in sweep.expand(spec):
        h, m = c.values["wet.film_thickness"], c.values["aircraft.mass"]
        peak = 40e3 + (1e7 * h if c.condition == "standard" else -1e7 * h)
        rows.append({**sweep._row_head(c), "status": "ok", "peak_nlg_force_N": peak, "rms_nlg_force_N": 1e4,
                     "nlg_limit_ratio": 0.5, "braking_distance_m": 16.0, "f_tow_N": 0.6 * m * 9.81 / 10})
    return rows


def test_film_sensitivity_is_over_wet_cases_only(tmp_path):
    spec = sweep.load_spec(_write(tmp_path / "wd.toml", WET_DRY_SPEC))
    summ = sweep.summarise(_rows(spec), spec)
    film = summ["spearman_peak_nlg_force"]["wet.film_thickness"]
    assert list(film) == ["opt-fuzzy/wet"]          # the dry condition is left out ...
    assert film["opt-fuzzy/wet"] == pytest.approx(-1.0, abs=1e-12)   # exact ranks by construction
    assert "wet cases only" in summ["spearman_notes"]["wet.film_thickness"]
    # ... while a parameter that acts everywhere keeps both conditions
    assert set(summ["spearman_peak_nlg_force"]["aircraft.mass"]) == {"opt-fuzzy/standard", "opt-fuzzy/wet"}


def test_plots_have_units_per_case_f_tow_and_wet_only_film(tmp_path, monkeypatch):
    spec = sweep.load_spec(_write(tmp_path / "wd.toml", WET_DRY_SPEC))
    rows = _rows(spec)
    figs = {}
    monkeypatch.setattr(sweep, "_save", lambda fig, path: figs.setdefault(path.name, fig) and path)
    sweep.plot(tmp_path, rows, spec)
    mass = figs["sensitivity_aircraft_mass.png"].axes[0]
    assert mass.get_xlabel() == "aircraft.mass [kg]" and mass.get_ylabel() == "peak NLG force |Ft| [kN]"
    # F_TOW drawn per case: one marker per case at that case's own mass and F_TOW
    tow = [c for c in mass.collections if "F_TOW" in c.get_label()]
    assert len(tow) == 1
    got = sorted(map(tuple, tow[0].get_offsets().tolist()))
    want = sorted((r["aircraft.mass"], r["f_tow_N"] / 1e3) for r in rows if r["controller"] == "opt-fuzzy")
    assert len(got) == len(want) == 16                # 8 samples x 2 conditions, each its own F_TOW
    for (gx, gy), (wx, wy) in zip(got, want):         # float32 offsets: 1e-6 relative
        assert gx == pytest.approx(wx, rel=1e-6) and gy == pytest.approx(wy, rel=1e-6)
    film = figs["sensitivity_wet_film_thickness.png"]
    ax = film.axes[0]
    assert ax.get_xlabel() == "wet.film_thickness [m]"
    labels = [c.get_label() for c in ax.collections if "F_TOW" not in c.get_label()]
    assert len(labels) == 1 and labels[0].startswith("wet")    # no dry scatter
    assert "wet cases only" in film.texts[0].get_text()
    # the histogram: F_TOW as the band of the cases' own values, not one line
    hist = figs["hist_peak_nlg_force.png"].axes[0]
    assert hist.get_xlabel() == "peak NLG force |Ft| [kN]"
    band = [p for p in hist.patches if "F_TOW" in str(p.get_label())]
    assert len(band) == 1
    x0, x1 = band[0].get_x(), band[0].get_x() + band[0].get_width()   # axvspan's Rectangle
    g = [r["f_tow_N"] / 1e3 for r in rows if r["condition"] == "standard"]
    assert (x0, x1) == pytest.approx((min(g), max(g)), rel=1e-9)      # float64 arithmetic of x + w


def test_text_summary_is_readable_not_a_dict(tmp_path):
    spec = sweep.load_spec(_write(tmp_path / "wd.toml", WET_DRY_SPEC))
    summ = sweep.summarise(_rows(spec), spec)
    obj = {"out": "o", "cases": 16, "ran": 16, "skipped": 0, "ok": 16, "failed": 0, "errors": 0,
           "wall_time_s": 3.0, "run_time_s": 2.0, "cases_per_s": 8.0, "scheduler": "tcp://x:1", "workers": 2,
           "files": ["o/results.csv"], "groups": summ["groups"],
           "spearman_peak_nlg_force": summ["spearman_peak_nlg_force"]}
    text = sweep.summary_text(obj)
    assert "{" not in text and "'" not in text
    lines = text.splitlines()
    assert "cases: 16 (ran 16, skipped 0 already done): 16 ok, 0 failed, 0 errors" in lines
    row = next(ln for ln in lines if ln.startswith("opt-fuzzy") and "wet" in ln).split()
    # the median peak of the wet rows, recomputed here: 40 kN - 1e7 N/m * h
    wet = sorted(40e3 - 1e7 * r["wet.film_thickness"] for r in _rows(spec) if r["condition"] == "wet")
    assert float(row[3]) == pytest.approx((wet[3] + wet[4]) / 2 / 1e3, abs=0.05)   # printed to 0.1 kN


# ------------------------------------------------------------------ shipped examples
def test_examples_resolve_from_the_installed_layout(tmp_path, monkeypatch, capsys):
    pkg = tmp_path / "site" / "aeotts_mj"
    shutil.copytree(EXAMPLES, pkg / "data" / "examples")
    monkeypatch.setattr(resources, "_PKG", pkg)
    monkeypatch.chdir(tmp_path)                       # outside the checkout
    assert sweep.example_path("sweep-grid") == pkg / "data" / "examples" / "sweep_grid.toml"
    code, out, _ = _cli(capsys, "sweep", "--list-examples")
    assert code == 0
    names = [ln.split()[0] for ln in out.splitlines()]
    assert names == sorted(f.stem.replace("_", "-") for f in EXAMPLES.glob("*.toml"))
    seen = {}
    monkeypatch.setattr(sweep, "run_sweep", lambda spec, out, **kw: seen.setdefault("spec", spec) and {})
    monkeypatch.setattr(sweep, "summary_text", lambda obj: "")
    assert _cli(capsys, "sweep", "--example", "monte-carlo", "--quiet")[0] == 0
    assert seen["spec"] == pkg / "data" / "examples" / "monte_carlo.toml"
    assert sweep.load_spec(seen["spec"]).name == "monte-carlo"   # the file's own [study] name


@pytest.mark.parametrize("argv, message", [
    (["--example", "monte_karlo"], "unknown example 'monte_karlo' (did you mean 'monte-carlo'?)"),
    ([], "give a SPEC.toml or --example NAME"),
    (["s.toml", "--example", "sweep-grid"], "give a SPEC.toml or --example NAME"),
])
def test_example_mistakes_are_one_line(capsys, argv, message):
    code, _, err = _cli(capsys, "sweep", *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err


# ------------------------------------------------------------------ help
@pytest.mark.parametrize("command", ["reproduce", "sweep"])
def test_help_names_no_missing_option(capsys, command):
    code, out, _ = _cli(capsys, command, "--help")
    assert code == 0
    assert "--duration" not in out and "sim.max_duration" in out
    assert "aeotts_mj/" not in out                    # no pointer into the source tree


def test_sweep_help_describes_the_spec_format(capsys):
    _, out, _ = _cli(capsys, "sweep", "--help")
    for word in ("[study]", "[fixed]", "[grid]", "[random]", "dist = \"uniform\"", "lognormal", "integers",
                 "choice", "runway.class", "--list-examples"):
        assert word in out, word
