"""Sweeps on dask.distributed: equality with `aeotts run`, resume, recorded failures, spec errors."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from aeotts_mj.apps import sweep

pytestmark = pytest.mark.slow
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


SCHEDULER_START_S = 60.0
"""Longest wait for the test scheduler to write its address file [s] (it starts in 2-5 s)."""


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A running Dask scheduler with 2 worker processes (the --scheduler route), as separate
    processes that are terminated at the end. (A LocalCluster owned by the test process
    hung once in CI on its close, in distributed's LoopRunner.stop; terminating processes
    cannot hang.)"""
    import time

    folder = tmp_path_factory.mktemp("dask")
    info = folder / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file", str(info)], **quiet)]
    try:
        t0 = time.monotonic()
        while not info.exists() or not info.read_text(encoding="utf-8").strip():
            if time.monotonic() - t0 > SCHEDULER_START_S or procs[0].poll() is not None:
                pytest.fail("the test Dask scheduler did not start")
            time.sleep(0.1)
        time.sleep(0.2)                      # the file is written in one go; let it land
        address = json.loads(info.read_text(encoding="utf-8"))["address"]
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                                       str(info), "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                                       "--local-directory", str(folder)], **quiet))
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def _same(a, b) -> bool:
    """Equal, with NaN (JSON null in `aeotts run --json`) equal to NaN or None."""
    na = a is None or (isinstance(a, float) and math.isnan(a))
    nb = b is None or (isinstance(b, float) and math.isnan(b))
    return (na and nb) or a == b


# ---------------------------------------------------------------- 1. equality with aeotts run
def test_grid_on_two_workers_equals_aeotts_run(tmp_path):
    spec = _write(tmp_path / "grid.toml", """
[study]
name = "eq"
seed = 11
conditions = ["standard"]
controllers = ["none"]
samples = 2

[grid]
"aircraft.mass" = [60000.0, 70000.0]
""")
    out = tmp_path / "out"
    r = sweep.run_sweep(spec, out, jobs=2, progress=False)
    assert (r["cases"], r["ran"], r["ok"], r["workers"]) == (4, 4, 4, 2)
    import pyarrow.parquet as pq
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == 4 and len({(x["aircraft.mass"], x["seed"]) for x in rows}) == 4
    for row in rows:
        params = _write(tmp_path / f"p{row['case_index']}.toml", f"[aircraft]\nmass = {row['aircraft.mass']!r}\n")
        proc = subprocess.run(
            [sys.executable, "-m", "aeotts_mj.cli", "run", "--condition", "standard", "--controller", "none",
             "--seed", str(row["seed"]), "--params", str(params), "--out", str(tmp_path / "runs"), "--quiet",
             "--json"], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        ref = json.loads(proc.stdout)
        compared = 0
        for key, value in ref.items():
            if key in ("outputs", "provenance") + sweep.NONDETERMINISTIC:  # a run's own provenance
                continue
            assert key in row, key
            # Exactly: the same inputs give the same floating-point numbers in any process
            # (JSON and Parquet both carry doubles exactly).
            assert _same(row[key], value), (key, row[key], value)
            compared += 1
        assert compared >= 10
        # The seed is derived from the study seed and the sample only.
        assert row["seed"] == sweep.derived_seed(11, row["sample"])


# ---------------------------------------------------------------- 2. resume
def _mtimes(out: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in (out / "parts").glob("*.parquet")}


def test_resume_skips_finished_cases(tmp_path, scheduler):
    text = """
[study]
name = "resume"
seed = 5
conditions = ["standard"]
controllers = ["none"]
samples = {n}

[fixed]
"sim.max_duration" = 1.5
"""
    spec = _write(tmp_path / "s.toml", text.format(n=2))
    out = tmp_path / "out"
    r1 = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (r1["ran"], r1["skipped"], r1["ok"]) == (2, 0, 2)
    m1 = _mtimes(out)
    assert len(m1) == 2
    # The same study again: nothing runs, no part is rewritten.
    r2 = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (r2["ran"], r2["skipped"]) == (0, 2)
    assert _mtimes(out) == m1
    # One more sample: only the new case runs, the old parts stay as they were.
    _write(spec, text.format(n=3))
    r3 = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (r3["ran"], r3["skipped"], r3["cases"]) == (1, 2, 3)
    m3 = _mtimes(out)
    assert {k: m3[k] for k in m1} == m1
    # An interrupted study (a part missing): exactly that case runs again, with the same numbers.
    import pyarrow.parquet as pq
    before = {x["case_id"]: x for x in pq.read_table(out / "results.parquet").to_pylist()}
    victim = sorted(m1)[0]
    os.unlink(out / "parts" / victim)
    r4 = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (r4["ran"], r4["skipped"]) == (1, 2)
    after = {x["case_id"]: x for x in pq.read_table(out / "results.parquet").to_pylist()}
    cid = victim.removesuffix(".parquet")
    for k, v in before[cid].items():
        if k not in sweep.NONDETERMINISTIC:
            assert _same(after[cid][k], v), k
    assert len((out / "results.csv").read_text().strip().splitlines()) == 1 + 3


# ---------------------------------------------------------------- 3. failures are recorded
def test_failing_cases_are_recorded_and_the_rest_complete(tmp_path, scheduler):
    # Random draws of an invalid mass (-1 kg raises ParamError inside the case) and a grid point
    # whose runway ends before the stop (the simulation fails: a wheel leaves the heightfield
    # at 0.86 s; a runway that starts in front of the train is refused at the start instead). Study seed 3 draws both masses among the 3 samples (checked below).
    spec = _write(tmp_path / "f.toml", """
[study]
name = "failures"
seed = 3
conditions = ["standard"]
controllers = ["none"]
samples = 3

[fixed]
"sim.max_duration" = 1.5

[grid]
"runway.length" = [400.0, 70.0]

[random]
"aircraft.mass" = { dist = "choice", values = [60000.0, -1.0] }
""")
    s = sweep.load_spec(spec)
    masses = [sweep.draw(s, i)[0]["aircraft.mass"] for i in range(3)]
    assert set(masses) == {60000.0, -1.0}, masses
    out = tmp_path / "out"
    r = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    import pyarrow.parquet as pq
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == r["cases"] == 6
    for row in rows:
        if row["aircraft.mass"] == -1.0:
            assert row["status"] == "error"
            assert "aircraft.mass must be positive" in row["error"]
        elif row["runway.length"] == 70.0:
            assert row["status"] == "failed"
            assert "left the runway" in row["error"]
            assert row["partial"] is True
        else:
            assert row["status"] == "ok" and row["error"] == ""
            assert row["peak_nlg_force_N"] > 0 and row["nlg_limit_ratio"] > 0
    n_bad_mass = masses.count(-1.0) * 2
    assert r["errors"] == n_bad_mass
    assert r["failed"] == masses.count(60000.0)
    assert r["ok"] == masses.count(60000.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["errors"] == n_bad_mass and len(summary["failures"]) == 6 - r["ok"]
    # Recorded failures are done cases: a resume runs nothing, unless asked to retry them.
    assert sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)["ran"] == 0
    assert sweep.run_sweep(spec, out, scheduler=scheduler, progress=False, retry_failed=True)["ran"] == 6 - r["ok"]


# ---------------------------------------------------------------- 4. user mistakes
@pytest.mark.parametrize("text, message", [
    ('[grid]\n"tug.mas" = [1.0]\n', "unknown parameter 'tug.mas' (did you mean 'tug.mass'?)"),
    ('[grid]\n"aircraft.mass" = [60000.0, -5.0]\n', "aircraft.mass must be positive"),
    ('[study]\nconditions = ["icy"]\n', "unknown condition 'icy'"),
    ('[study]\nmode = "grid"\n[random]\n"tug.mass" = { dist = "uniform", low = 1.0, high = 2.0 }\n', "mode = 'grid'"),
    ('[random]\n"tug.mass" = { dist = "gamma" }\n', "unknown dist 'gamma'"),
    ('[random]\n"runway.seed" = { dist = "uniform", low = 1.0, high = 2.0 }\n', "real-valued"),
    ('[grid]\n"initial_speed" = [10.0]\n"sim.initial_speed" = [11.0]\n', "appears in [grid] and [grid]"),
    ('[study\n', "malformed TOML"),
    ('[stduy]\n', "unknown table [stduy]"),
    ('[study]\ncontrollers = ["nope.py:X"]\n', "file not found"),
    ('[study]\ncontrollers = ["./bad.toml:X"]\n', "cannot load"),
    ('[study]\ncontrollers = ["no_such_module_aeotts:X"]\n', "no module named"),
])
def test_spec_mistakes_are_one_line_sweep_errors(tmp_path, text, message):
    spec = _write(tmp_path / "bad.toml", text)
    with pytest.raises(sweep.SweepError) as exc:
        sweep.run_sweep(spec, tmp_path / "out", jobs=1, progress=False)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_unreachable_scheduler_is_a_sweep_error(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT_S", 1)
    spec = _write(tmp_path / "s.toml", '[study]\ncontrollers = ["none"]\n')
    with pytest.raises(sweep.SweepError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:1"):
        sweep.run_sweep(spec, tmp_path / "out", scheduler="tcp://127.0.0.1:1", progress=False)
    with pytest.raises(sweep.SweepError, match="bad scheduler address"):
        sweep.run_sweep(spec, tmp_path / "out", scheduler="nonsense://x", progress=False)


def test_missing_spec(tmp_path):
    with pytest.raises(sweep.SweepError, match="sweep spec not found"):
        sweep.load_spec(tmp_path / "nope.toml")


# ---------------------------------------------------------------- 5. expansion and seeds
def test_seeds_and_draws_are_stable(tmp_path):
    # SeedSequence's output is stable across numpy versions by numpy's policy: a changed
    # value here means the recipe changed, and every stored study would re-run.
    assert sweep.derived_seed(2026, 0) == 2727543821
    base = """
[study]
seed = 9
samples = {n}
controllers = ["none", "opt-fuzzy"]
conditions = ["standard", "wet"]
[random]
"wet.film_thickness" = {{ dist = "normal", mean = 1.0e-3, std = 3.0e-4, low = 0.0 }}
{extra}
"""
    a = sweep.load_spec(_write(tmp_path / "a.toml", base.format(n=3, extra="")))
    b = sweep.load_spec(_write(tmp_path / "b.toml", base.format(
        n=5, extra='"initial_speed" = { dist = "uniform", low = 8.0, high = 12.0 }')))
    ca, cb = sweep.expand(a), sweep.expand(b)
    assert len(ca) == 3 * 4 and len(cb) == 5 * 4
    # More samples and another random parameter leave the earlier draws and seeds unchanged.
    for x, y in zip(ca, cb):
        assert x.seed == y.seed and x.values["wet.film_thickness"] == y.values["wet.film_thickness"]
    # Common random numbers: every condition and controller of a sample shares its draws and seed.
    for i in range(3):
        group = [c for c in ca if c.sample == i]
        assert len({c.seed for c in group}) == 1 and len({repr(c.values) for c in group}) == 1
        assert len({c.case_id for c in group}) == 4
    assert all(c.values["wet.film_thickness"] >= 0 for c in cb)
    # Ids depend on inputs only: the same spec under another file name gives the same ids.
    again = sweep.expand(sweep.load_spec(_write(tmp_path / "c.toml", base.format(n=3, extra=""))))
    assert [c.case_id for c in again] == [c.case_id for c in ca]


def test_nested_names_virtual_names_and_examples(tmp_path):
    s = sweep.load_spec(_write(tmp_path / "n.toml", """
[study]
controllers = ["none"]
conditions = ["standard", "class-c"]
[grid]
aircraft.mass = [60000, 65000]
"runway.class" = ["B"]
initial_speed = [10.0]
"""))
    assert s.grid == {"aircraft.mass": [60000.0, 65000.0], "runway.class": ["B"], "initial_speed": [10.0]}
    cases = sweep.expand(s)
    # runway.class overrides the condition's class (class-c keeps its name, dry, on class B).
    assert {c.runway_class for c in cases} == {"B"}
    assert {c.condition for c in cases} == {"standard", "class-c"}
    assert sweep.load_spec(EXAMPLES / "sweep_grid.toml") and len(sweep.expand(sweep.load_spec(EXAMPLES / "sweep_grid.toml"))) == 12
    mc = sweep.load_spec(EXAMPLES / "monte_carlo.toml")
    assert len(sweep.expand(mc)) == 400 and mc.preset == "b737-800"


# ---------------------------------------------------------------- the controller of a study
def test_every_case_runs_the_base_design(tmp_path, scheduler):
    """A grid over the aircraft mass moves the tug's rear-wheel load, so each point would get
    other ZN gains if it were tuned on its own; a study runs the controller of its base
    parameters ([fixed] applied) in every case, and says so in ``pi_gains_digest``. The row
    equals run_case with those gains, and differs from the case run with its own gains."""
    from aeotts_mj.control import tune
    spec_path = _write(tmp_path / "design.toml", """
[study]
name = "design"
seed = 3
controllers = ["opt-fuzzy"]

[fixed]
"sim.max_duration" = 1.2

[grid]
"aircraft.mass" = [62000.0, 66000.0]
""")
    spec = sweep.load_spec(spec_path)
    gains = sweep.design_gains(spec)
    base_digest = tune.inputs_digest(sweep._params_for(spec.base, spec.fixed))
    assert gains["experiment"]["inputs_digest"] == base_digest
    for case in sweep.expand(spec):
        own = tune.inputs_digest(sweep._params_for(spec.base, case.values))
        assert own != base_digest                                      # the mass moves the rear-wheel load
        row = sweep.run_case(spec.base, case, None, gains)
        assert row["status"] == "ok" and row["pi_gains_digest"] == base_digest
        mine = sweep.run_case(spec.base, case)                          # tuned on the case itself
        assert mine["pi_gains_digest"] == own
        assert mine["peak_nlg_force_N"] != row["peak_nlg_force_N"]
    out = tmp_path / "out"
    sweep.run_sweep(spec_path, out, scheduler=scheduler, progress=False)
    import pyarrow.parquet as pq
    assert {r["pi_gains_digest"] for r in pq.read_table(out / "results.parquet").to_pylist()} == {base_digest}
    assert tune.gains_for(spec.base) == tune.load_gains()       # the paper preset: the data file


# ---------------------------------------------------------------- full disk, Ctrl-C
def test_full_disk_is_one_line_and_the_resume_is_correct(tmp_path, scheduler, monkeypatch, capsys):
    import errno

    import pyarrow.parquet as pq

    from aeotts_mj import cli
    spec = _write(tmp_path / "s.toml", """
[study]
name = "enospc"
seed = 9
conditions = ["standard"]
controllers = ["none"]
samples = 3
[fixed]
"sim.max_duration" = 1.0
""")
    real, calls = pq.write_table, []

    def full_after_one(table, where, *a, **kw):
        """The Parquet writer on a disk that fills up after the first part: half a file, ENOSPC."""
        calls.append(where)
        if len(calls) == 1:
            return real(table, where, *a, **kw)
        Path(where).write_bytes(b"PAR1 half a file")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full_after_one)
    out = tmp_path / "out"
    code = cli.main([str(x) for x in ("sweep", spec, "--out", out, "--scheduler", scheduler, "--quiet")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "No space left on device" in err[0], err
    assert "1 of 3 cases are stored" in err[0] and "run the same command again" in err[0]
    assert len(list((out / "parts").glob("*.parquet"))) == 1
    assert not [p for p in (out / "parts").iterdir() if p.suffix != ".parquet"]    # no half-written part
    assert not (out / "results.parquet").exists() and not (out / sweep.LOCK_FILE).exists()
    monkeypatch.setattr(pq, "write_table", real)
    resumed = sweep.run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (resumed["ran"], resumed["skipped"], resumed["ok"]) == (2, 1, 3)
    sweep.run_sweep(spec, tmp_path / "fresh", scheduler=scheduler, progress=False)   # never interrupted
    a = pq.read_table(out / "results.parquet").to_pylist()
    b = pq.read_table(tmp_path / "fresh" / "results.parquet").to_pylist()
    assert [r["case_id"] for r in a] == [r["case_id"] for r in b]
    for ra, rb in zip(a, b):
        for k, v in rb.items():
            if k not in sweep.NONDETERMINISTIC:
                assert _same(ra[k], v), k


def test_ctrl_c_to_the_group_stops_the_sweep_cleanly(tmp_path):
    """Ctrl-C reaches every process of the group: exit 130 within EXIT_WITHIN_S, no worker
    traceback (the local workers start with SIGINT ignored), no process left, the lock
    released, every stored part readable (so that the same command resumes)."""
    import signal
    import time
    EXIT_WITHIN_S = 15.0  # as tests/test_batch.py: about 3 s measured (the client closes the cluster)
    spec = _write(tmp_path / "s.toml", """
[study]
name = "ctrl-c"
controllers = ["none"]
samples = 400
[fixed]
"sim.max_duration" = 1.0
""")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    proc = subprocess.Popen([sys.executable, "-m", "aeotts_mj", "sweep", str(spec), "--out", str(out), "--jobs", "2",
                             "--quiet"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 180
    while not ((out / "parts").exists() and list((out / "parts").glob("*.parquet"))):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the sweep stored no case: {proc.communicate()[1][-2000:]}")
        time.sleep(0.2)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - t0
    assert proc.returncode == 130 and took < EXIT_WITHIN_S, err
    assert "Traceback" not in err and "run the same command again" in err
    for _ in range(50):
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("processes of the sweep are left")
    assert not (out / sweep.LOCK_FILE).exists()
    parts = list((out / "parts").glob("*.parquet"))
    assert 0 < len(parts) < 400 and all(sweep._read_part(p) is not None for p in parts)
