"""Tests of aeotts_mj/apps/bench.py: ``aeotts bench`` returns what its docstring documents.

One ``bench.run(include_reproduce=False)`` (about 6 s here: four controllers' standard
case five times each, the components, the analytic model) is shared by the module. The
figures are checked for presence, for being positive finite numbers, and for the
identities that tie them together (real-time factor = simulated / wall time, per-step
cost = wall time / physics steps, ratio to the bare step, the stage breakdown inside the
wall time, the recording's share of the run it recorded). No figure is compared with a
speed: speed is what ``aeotts bench`` measures, never what a test asserts.
"""

from __future__ import annotations

import math

import pytest

from aeotts_mj.apps import bench
from aeotts_mj.engines import callbacks
from aeotts_mj.core.params import CONTROLLERS
from aeotts_mj.loop.simulation import STAGES

TOP = {"cpu_count", "timestep_s", "control_substeps", "bare_step_us", "closed_loop", "components", "analytic",
       "targets", "kernel", "compile_s", "native_callback", "sensing_model", "compile_control_s",
       "compiled_estimator", "compiled_controller", "compiled_onboard_estimators", "closed_loop_onboard"}
TARGETS = {"opt_fuzzy_realtime_factor_at_least_20", "opt_fuzzy_ratio_to_bare_step_at_most_5"}
LOOP = {"wall_time_s", "sim_time_s", "realtime_factor", "per_physics_step_us", "stage_per_physics_step_us",
        "ratio_to_bare_step"}
COMPONENTS = {"plant_passive_us", "fuzzy_surface_call_us", "estimator_step_us", "controller_step_us",
              "recording_write_s", "recording_size_MB", "recording_us_per_sample", "recording_vs_run_pct", "terrain_synthesis_s"}
# The identities below recompute a quotient of the same doubles the bench divided; the
# simulated time is an accumulated clock (≈ 1e-13 s off k·dt after 3000 steps), so
# 1e-9 relative is round-off with a wide margin; a wrong count of steps (by one period of
# 10 steps in ~3000) would be 3e-3 off.
IDENTITY_REL = 1e-9


@pytest.fixture(scope="module")
def bench_run(paper):
    log: list[str] = []
    out = bench.run(paper, include_reproduce=False, log=log.append)
    return out, log


def _positive_finite(x, where=""):
    if isinstance(x, dict):
        for k, v in x.items():
            _positive_finite(v, f"{where}/{k}")
    else:
        assert isinstance(x, (int, float)) and not isinstance(x, bool), where
        assert math.isfinite(x) and x > 0, (where, x)


def test_documented_keys(bench_run, paper):
    out, _ = bench_run
    assert set(out) == TOP                                  # no reproduce time when not asked for
    assert set(out["closed_loop"]) == set(CONTROLLERS)
    for k, res in out["closed_loop"].items():
        assert set(res) == LOOP, k
        assert tuple(res["stage_per_physics_step_us"]) == STAGES, k
    assert set(out["components"]) == COMPONENTS
    assert out["analytic"] and all("time" in k for k in out["analytic"])
    assert set(out["targets"]) == TARGETS
    assert out["kernel"] in ("python", "compiled")
    assert out["timestep_s"] == paper.sim.timestep and out["control_substeps"] == paper.sim.control_substeps


def test_figures_are_positive_finite(bench_run):
    out, _ = bench_run
    _positive_finite({k: v for k, v in out.items() if k not in ("targets", "kernel", "compile_s", "native_callback",
                                                                   "sensing_model", "compiled_estimator",
                                                                   "compiled_controller", "compile_control_s",
                                                                   "compiled_onboard_estimators")})
    assert out["sensing_model"] == "oracle" and out["compile_control_s"] >= 0.0
    assert set(out["closed_loop_onboard"]) == {"opt-fuzzy"} and set(out["closed_loop_onboard"]["opt-fuzzy"]) == LOOP
    # the C callback runs only with the compiled kernel
    assert isinstance(out["native_callback"], bool) and (out["kernel"] == "compiled" or not out["native_callback"])
    # one switch (AEOTTS_KERNEL, numba's presence) selects every compiled path alike
    assert out["compiled_onboard_estimators"] is (out["kernel"] == "compiled")
    assert all(isinstance(out["targets"][k], bool) for k in TARGETS)
    # compile_s: the first use's cost, positive when the compiled kernel ran, 0 otherwise
    assert (out["compile_s"] > 0.0) if out["kernel"] == "compiled" else (out["compile_s"] == 0.0)


def test_closed_loop_identities(bench_run, paper):
    out, _ = bench_run
    dt = paper.sim.timestep
    for k, res in out["closed_loop"].items():
        steps = res["sim_time_s"] / dt
        assert res["realtime_factor"] == pytest.approx(res["sim_time_s"] / res["wall_time_s"], rel=IDENTITY_REL), k
        assert res["per_physics_step_us"] == pytest.approx(1e6 * res["wall_time_s"] / steps, rel=IDENTITY_REL), k
        assert res["ratio_to_bare_step"] == pytest.approx(res["per_physics_step_us"] / out["bare_step_us"],
                                                          rel=IDENTITY_REL), k
        # the stages are disjoint intervals inside the run's wall time
        assert sum(res["stage_per_physics_step_us"].values()) <= res["per_physics_step_us"] * (1 + IDENTITY_REL), k
        # each run is a whole braking case: past the onset (and a stop within the default duration)
        assert paper.sim.brake_onset < res["sim_time_s"] < paper.sim.max_duration, k
    target = out["targets"]["opt_fuzzy_realtime_factor_at_least_20"]
    assert target == (out["closed_loop"]["opt-fuzzy"]["realtime_factor"] >= 20.0)
    target = out["targets"]["opt_fuzzy_ratio_to_bare_step_at_most_5"]
    assert target == (out["closed_loop"]["opt-fuzzy"]["ratio_to_bare_step"] <= 5.0)


def test_recording_is_compared_with_the_run_it_records(bench_run, paper):
    out, _ = bench_run
    c, of = out["components"], out["closed_loop"]["opt-fuzzy"]
    assert c["recording_vs_run_pct"] == pytest.approx(100.0 * c["recording_write_s"] / of["wall_time_s"],
                                                      rel=IDENTITY_REL)
    period = paper.sim.timestep * paper.sim.control_substeps
    samples = round(of["sim_time_s"] / period) + 1          # one row per control period, row 0 included
    assert c["recording_us_per_sample"] == pytest.approx(1e6 * c["recording_write_s"] / samples, rel=IDENTITY_REL)


def test_progress_goes_to_the_log_not_stdout(bench_run, capsys):
    _, log = bench_run
    assert log and all(m.startswith("bench: ") for m in log)
    assert any("components" in m for m in log) and not any("reproduce" in m for m in log)
    assert capsys.readouterr().out == ""


def test_bare_step_refuses_installed_callbacks(paper):
    """bench.py: "callbacks are installed: the bare step would not be bare" (a clear refusal)."""
    try:
        with (callbacks.installed("test_bench", lambda m, d: None, lambda m, d: None),
              pytest.raises(RuntimeError, match="not be bare")):
            bench.bare_step(paper)
    finally:
        assert callbacks.current_owner() is None
