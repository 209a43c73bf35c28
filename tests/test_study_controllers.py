"""User controllers in the study (aeotts reproduce --controller) and in the sweep.

The full study is not run here (tests/test_study.py runs it once per session): these tests
check the pieces -- the spec checks and the CLI's exit 2 before any work, the task list, a
failing user case kept partial, the ranking from synthetic metrics, the report's rows and
sections, the figures' extra curve -- and run a sweep of the example controller on two
short cases.
"""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from aeotts_mj.apps import figures, study
from aeotts_mj.core.params import PAPER_CONDITIONS, ParamError

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pid_controller.py"
EXAMPLE_SPEC = f"{EXAMPLE}:TowingForcePID"


def _write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# ---------------------------------------------------------------- specs and the CLI
def test_user_controllers_load_and_name(paper, tmp_path, monkeypatch):
    # A relative file path is taken from the working folder and made absolute for the workers.
    shutil.copy(EXAMPLE, tmp_path / "mine.py")
    monkeypatch.chdir(tmp_path)
    (u,) = study.user_controllers(["mine.py:TowingForcePID"], paper)
    assert u.label == "towing-force-pid" and u.class_name == "TowingForcePID"
    assert u.spec == f"{tmp_path.resolve() / 'mine.py'}:TowingForcePID"
    assert study.absolute_spec("aeotts_mj.control.controllers:X") == "aeotts_mj.control.controllers:X"   # a module spec: unchanged


@pytest.mark.parametrize("body, specs, message", [
    ("", ["missing.py:X"], "file not found"),
    ("class A:\n    pass\n", ["c.py:B"], "has no B"),
    ("class A:\n    pass\n", ["c.py:A"], "no step"),
    ("class A:\n    name = 'opt-fuzzy'\n    def __init__(self, p, T): pass\n    def step(self, m): pass\n",
     ["c.py:A"], "built-in controller"),
    ("class A:\n    def __init__(self, p, T): pass\n    def step(self, m): pass\n"
     "class B(A):\n    name = 'A'\n", ["c.py:A", "c.py:B"], "same name"),
    ("class A:\n    def __init__(self, p, T): raise RuntimeError('boom')\n    def step(self, m): pass\n",
     ["c.py:A"], "constructor"),
])
def test_bad_user_controllers_are_param_errors(paper, tmp_path, monkeypatch, body, specs, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.py").write_text(body)
    with pytest.raises(ParamError, match=message):
        study.user_controllers(specs, paper)


def test_cli_bad_controller_is_exit_2_before_any_work(tmp_path, monkeypatch, capsys):
    from aeotts_mj.cli import main
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "study"
    rc = main(["reproduce", "--controller", "nowhere.py:Nope", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "nowhere.py" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []       # no folder, no claim


# ---------------------------------------------------------------- the task list
def test_user_tasks_cover_the_tables_and_the_seed_spread(paper):
    (u,) = study.user_controllers([EXAMPLE_SPEC], paper)
    tasks = study.user_tasks(paper, [u], 1, "/tmp/partial", True)
    # 3 conditions at seed 1 with their CSV (the tables), 3 x 4 other seeds metrics-only
    assert len(tasks) == 3 + 3 * 4
    assert all(t[1].name == study.HEADLINE and t[3] == "towing-force-pid" and t[7] == u.spec for t in tasks)
    for cond in PAPER_CONDITIONS:
        seeds = sorted(t[4] for t in tasks if t[2] == cond)
        assert seeds == [1, 2, 3, 4, 5]
        assert [t[5] for t in tasks if t[2] == cond and t[4] == 1] == ["/tmp/partial"]


class Failing:
    """Commands 0 Pa, then raises at FAIL_AT_S (a user's step failing at run time)."""

    FAIL_AT_S = 0.2

    def __init__(self, params, period_s):
        pass

    def step(self, m):
        from aeotts_mj.control.interface import Command
        if m.t >= self.FAIL_AT_S:
            raise ZeroDivisionError("user bug")
        return Command(0.0, 0.0)


def test_a_failing_user_case_is_kept_partial(paper, tmp_path):
    src = Path(__file__).resolve()
    head = {v.name: v for v in study.VARIANTS}[study.HEADLINE]
    r = study._run_case((paper, head, "standard", "failing", 1, str(tmp_path), False, f"{src}:Failing"))
    m = r.metrics
    assert m["partial"] is True and m["controller"] == "failing"
    assert "Failing" in m["failure"] and "ZeroDivisionError" in m["failure"]
    # the run ends in the control period of the failing step: within one period (10 ms) of 0.2 s
    period = paper.sim.timestep * paper.sim.control_substeps
    assert abs(m["sim_time_s"] - Failing.FAIL_AT_S) <= period + 1e-9
    (csv,) = (tmp_path / "cases" / study.HEADLINE).iterdir()
    assert csv.name == "standard_failing.partial.csv"
    assert csv.read_text().startswith("# PARTIAL RESULT")


# ---------------------------------------------------------------- ranking and report (synthetic)
F_TOW = 80_000.0


def _m(cond, k, seed, peak, rms=1.0e4, dist=16.0, est=1.0, partial=False):
    m = {"condition": cond, "controller": k, "seed": seed, "peak_nlg_force_N": peak, "rms_nlg_force_N": rms,
         "braking_distance_m": None if partial else dist, "est_peak_force_error_pct": est,
         "est_extrema_error_pct_of_peak": est, "f_tow_N": F_TOW, "nlg_limit_ratio": peak / F_TOW,
         "partial": partial, "variant": study.HEADLINE, "onset_s": 1.0, "tug_rear_airborne_pct": 0.0}
    if partial:
        m["failure"] = "controller Mine: step raised ValueError: x"
    return m


PEAKS = {"avg-pi": 30e3, "avg-fuzzy": 20e3, "opt-fuzzy": 10e3, "mine": 5e3, "none": 60e3}
"""Peak NLG force [N] of each controller at seed s: PEAKS[k] * s (mine fails on seed 3, class-c)."""


def _synthetic():
    results, spread = {}, {}
    for v in study.VARIANTS:
        for cond in PAPER_CONDITIONS:
            for k in PEAKS:
                if k == "mine" and v.name != study.HEADLINE:
                    continue
                for sd in study.SPREAD_SEEDS:
                    failed = k == "mine" and cond == "class-c" and sd == 3
                    m = _m(cond, k, sd, PEAKS[k] * sd, est=float(sd), partial=failed)
                    m["variant"] = v.name
                    if sd == 1:
                        results[(v.name, cond, k)] = study.CaseResult(v.name, cond, k, m, {}, [])
                    if v.name == study.HEADLINE:
                        spread[(v.name, cond, k, sd)] = m
    return results, spread


def test_ranking_from_synthetic_metrics():
    results, spread = _synthetic()
    rk = study.ranking(results, spread, ["mine"], 1)
    assert rk["f_tow_N"] == F_TOW
    rows = rk["conditions"]["standard"]
    assert [r["controller"] for r in rows] == ["mine", "opt-fuzzy", "avg-fuzzy", "avg-pi"]
    assert [r["rank"] for r in rows] == [1, 2, 3, 4]
    assert rows[0]["nlg_limit_ratio"] == pytest.approx(5e3 / F_TOW, rel=1e-12)   # exact division
    # over seeds 1-5 the peaks are PEAKS[k] * (1..5): median PEAKS[k] * 3, estimator error median 3 %
    med = {r["controller"]: r for r in rk["over_seeds"]["standard"]}
    assert med["avg-pi"]["peak_nlg_force_N"] == pytest.approx(90e3, rel=1e-12)
    assert med["mine"]["est_peak_force_error_pct"] == pytest.approx(3.0, rel=1e-12)
    assert "none" not in med
    # class-c: mine failed on seed 3 -> unranked over the seeds, medians of seeds 1, 2, 4, 5 (3 x 5 kN)
    cc = rk["over_seeds"]["class-c"]
    assert cc[-1]["controller"] == "mine" and cc[-1]["rank"] is None and cc[-1]["failed_seeds"] == [3]
    assert cc[-1]["peak_nlg_force_N"] == pytest.approx(15e3, rel=1e-12)
    assert [r["rank"] for r in cc[:3]] == [1, 2, 3]
    assert rk["conditions"]["class-c"][0]["controller"] == "mine"       # seed 1 did not fail


def test_report_has_user_rows_ranking_and_failures():
    results, spread = _synthetic()
    # the user's standard case fails at seed 1: its rows are marked, unranked, and listed
    results[(study.HEADLINE, "standard", "mine")].metrics.update(partial=True, failure="controller Mine: boom",
                                                                 braking_distance_m=None)
    s = study.summarise(results, 1.0, 1, ["mine"])
    assert s["tables"]["table3"]["wet"]["mine"]["peak_1e4N"] == pytest.approx(0.5, rel=1e-12)
    assert s["tables"]["table3"]["standard"]["mine"]["failed"] is True
    assert s["tables"]["table4"]["wet"]["mine"]["distance_m"] == 16.0
    s["user_controllers"] = [{"name": "mine", "class": "Mine", "spec": "/x/mine.py:Mine"}]
    s["user_seed_spread"] = study.user_seed_spread(spread, ["mine"])
    s["ranking"] = study.ranking(results, spread, ["mine"], 1)
    s["failed_cases"] = [{"variant": study.HEADLINE, "condition": "standard", "controller": "mine", "seed": 1,
                          "failure": "controller Mine: boom", "sim_time_s": 2.5}]
    md = study.report_markdown(s)
    assert "| wet | mine (yours) | 0.50 | – | – | 1.00 | – | – |" in md
    assert "| standard | mine (yours, **failed**) | 0.50 |" in md
    assert "| wet | mine (yours) | 16.00 | – | – |" in md
    assert "## Ranking of every controller on the same cases" in md
    assert "| 1 | mine (yours) | 5.0 | 10.0 | 16.00 | 0.062 | 1.0 |" in md       # wet, seed 1
    assert "| – | mine (yours) **failed** (partial) |" in md                     # standard, seed 1
    assert "## Failed cases" in md and "controller Mine: boom" in md and "exits 3" in md
    # reduction of mine against the worse of avg-pi/avg-fuzzy: 1 - 5/30 = 83 %, every seed
    assert s["user_seed_spread"]["mine"]["wet"]["reduction_pct"] == pytest.approx([100 * (1 - 5 / 30)] * 5)
    assert "### Your controllers over the seeds" in md


def test_figures_9_and_10_get_the_user_curve(monkeypatch, tmp_path):
    t = np.linspace(0.0, 3.0, 31)
    res = {}
    for cond in PAPER_CONDITIONS:
        for i, k in enumerate(("avg-pi", "avg-fuzzy", "opt-fuzzy", "mine")):
            cols = {"time_s": t, "ft_N": (i + 1) * 1e4 * np.ones_like(t), "aircraft_x_m": (i + 1) * t}
            res[(cond, k)] = study.CaseResult(study.HEADLINE, cond, k, {"onset_s": 1.0}, cols, [])
    seen = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: seen.append(fig))
    figures.fig9(res, tmp_path / "f9.png")
    figures.fig10(res, tmp_path / "f10.png")
    for fig, first in zip(seen, (4.0, 0.0)):
        for ax in fig.axes:
            lines = {ln.get_label(): ln for ln in ax.get_lines()}
            assert "mine" in lines and lines["mine"].get_linestyle() == "--"
            # Figure 9 in 1e4 N (4e4 N -> 4); Figure 10 the distance since onset (4·t - 4·1 s at t = 1 s: 0)
            y = lines["mine"].get_ydata()
            assert y[10] == pytest.approx(first, abs=1e-12)


# ---------------------------------------------------------------- the sweep
@pytest.mark.slow
def test_sweep_runs_the_example_controller(tmp_path, monkeypatch):
    from aeotts_mj.apps import sweep
    from aeotts_mj.loop.simulation import Simulation
    (tmp_path / "ctl").mkdir()
    shutil.copy(EXAMPLE, tmp_path / "ctl" / "pid.py")
    spec = _write(tmp_path / "s.toml", """
        [study]
        name = "user"
        seed = 3
        conditions = ["standard"]
        controllers = ["ctl/pid.py:TowingForcePID"]
        samples = 2

        [fixed]
        "sim.max_duration" = 1.0
        """)
    monkeypatch.chdir(tmp_path / "ctl")          # the path is the spec folder's, not the working folder's
    r = sweep.run_sweep(spec, tmp_path / "out", jobs=1, progress=False)
    assert (r["cases"], r["ok"]) == (2, 2)
    import pyarrow.parquet as pq
    rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    assert {x["controller"] for x in rows} == {"ctl/pid.py:TowingForcePID"}
    # each row equals the same case run directly (aeotts run's path) with the class from the file
    from aeotts_mj.core.params import apply_overrides
    from aeotts_mj.core.presets import preset
    p = apply_overrides(preset("paper"), {"sim": {"max_duration": 1.0}})
    for row in rows:
        m = Simulation(p, "standard", f"{tmp_path / 'ctl' / 'pid.py'}:TowingForcePID", row["seed"]).run().metrics()
        for k in ("peak_nlg_force_N", "rms_nlg_force_N", "sim_time_s"):
            assert row[k] == m[k], k           # the same code on the same inputs: bit-equal
    # a spec naming a missing controller is a one-line SweepError, before anything runs
    bad = _write(tmp_path / "bad.toml", '[study]\ncontrollers = ["ctl/nope.py:X"]\n')
    with pytest.raises(sweep.SweepError, match="file not found"):
        sweep.load_spec(bad)


def test_cli_a_failed_case_is_exit_3_with_the_study_kept(tmp_path, monkeypatch, capsys):
    # The study itself is replaced by a stub whose summary lists one failed case: the command
    # prints the report, then one line naming the case, and exits 3 (the contract of --help).
    from aeotts_mj.cli import main
    out = tmp_path / "study"
    seen = {}

    def fake(params, out_, jobs=0, seed=1, record=True, progress=True, controllers=()):
        seen["controllers"] = list(controllers)
        Path(out_).mkdir()
        (Path(out_) / "report.md").write_text("# report\n")
        return {"out": str(out_), "wall_time_s": 1.0, "jobs": 1, "claims": [], "tables": {}, "seed_spread": {},
                "estimator_requirement": {}, "class_c_attribution": {}, "brake_lag_requirement": {},
                "user_controllers": [], "ranking": {}, "oracle_dependence": {},
                "failed_cases": [{"variant": "paper-model", "condition": "wet", "controller": "towing-force-pid",
                                  "seed": 2, "failure": "controller TowingForcePID: step raised ValueError: x"}]}
    monkeypatch.setattr(study, "reproduce", fake)
    rc = main(["reproduce", "--controller", EXAMPLE_SPEC, "--out", str(out), "--quiet"])
    cap = capsys.readouterr()
    assert rc == 3
    assert seen["controllers"] == [EXAMPLE_SPEC]
    assert cap.out.startswith("# report")
    assert cap.err.count("\n") == 1 and "TowingForcePID" in cap.err and "wet" in cap.err
