"""Shared fixtures: the paper preset and compiled models (built once per session)."""

from __future__ import annotations

import os

import pytest

# Keep the fuzzy surface cache inside the test session's temporary area when asked to.
os.environ.setdefault("MPLBACKEND", "Agg")


ONE_WORKER_MODULES = ("test_fuzzy", "test_bench", "test_sweep", "test_estimator", "test_control")
"""Test modules whose module-scoped fixtures are expensive (the skfuzzy surface, 17 s; the
bench run, 17 s; a Dask cluster; the braking runs the estimator and controller tests
share): each runs on one xdist worker, so that its fixtures are built once, not once per
worker."""


def pytest_collection_modifyitems(config, items):
    """Every test that uses the session's study run goes to one xdist worker (group
    ``study``), so that the study runs once per test session even with two workers; the
    tests of each of :data:`ONE_WORKER_MODULES` likewise stay together."""
    for item in items:
        if "study_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("study"))
        elif item.module.__name__.rsplit(".", 1)[-1] in ONE_WORKER_MODULES:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


@pytest.fixture(scope="session")
def paper():
    """The paper preset under the paper's sensing model (``oracle``: the true loads, surface
    and onset), the model the paper's claims and most physics tests are about; the preset's
    own default is ``onboard`` (tests/test_sensing.py covers it)."""
    from aeotts_mj.core.params import apply_overrides
    from aeotts_mj.core.presets import preset
    return apply_overrides(preset("paper"), {"sensing": {"model": "oracle"}}, origin="tests: the paper's oracle")


@pytest.fixture(scope="session")
def paper_onboard():
    """The paper preset as it is shipped: ``onboard`` sensing (only what the tug measures)."""
    from aeotts_mj.core.presets import preset
    return preset("paper")


@pytest.fixture(scope="session")
def flat_model(paper):
    from aeotts_mj.engines import model
    from aeotts_mj.laws import terrain
    return model.build(paper, terrain.flat_profile(paper.runway))


def cli_env() -> dict:
    """The environment for running the CLI in a subprocess: warnings off, and a relative
    PYTHONPATH entry made absolute (it would not survive a change of folder)."""
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    if env.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.pathsep.join(os.path.abspath(p) for p in env["PYTHONPATH"].split(os.pathsep))
    return env


STUDY_TIMEOUT_S = 1800
"""Upper bound on the one study run of a test session [s]: it takes 2-3 minutes on two
cores; a hang must fail the session, not stall CI until its 90 minutes."""


@pytest.fixture(scope="session")
def study_run(tmp_path_factory):
    """The main job, ``aeotts reproduce --jobs 2 --json``, run once per test session from the
    command line: ``out`` (its folder), ``stdout`` (the JSON it printed) and ``summary``
    (its ``results.json``). tests/test_study.py checks the study's results on it and
    tests/test_cli.py the command's contract, so that the suite runs the study's cases once."""
    import json
    import subprocess
    import sys
    from types import SimpleNamespace
    out = tmp_path_factory.mktemp("study") / "reproduce"
    p = subprocess.run([sys.executable, "-m", "aeotts_mj", "reproduce", "--out", str(out), "--jobs", "2",
                        "--quiet", "--json"], capture_output=True, text=True, timeout=STUDY_TIMEOUT_S,
                       env=cli_env(), cwd=str(out.parent))
    assert p.returncode == 0, p.stderr[-2000:]
    return SimpleNamespace(out=out, stdout=json.loads(p.stdout),
                           summary=json.loads((out / "results.json").read_text(encoding="utf-8")))
