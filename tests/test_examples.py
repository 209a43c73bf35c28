"""The examples/ run as a user runs them: the example controller through ``aeotts run`` from a
scratch folder, and the API script."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

from conftest import cli_env

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

DURATION_S = "1.5"
"""Simulated time of the runs [s]: one second of braking after the onset at 0.5 s, enough
for the tug's brakes to act, short enough for the suite."""

NO_BRAKING_PEAK_N = 2.0e4
"""Peak NLG force of ``none`` in the same 1.5 s [N] is above this (measured 6.5e4 N at 1.5 s,
standard, seed 1; 1e5 N by the stop): a controller that brakes the tug at all keeps the peak
below it (the example's: 3.9 kN measured)."""


def test_example_controller_uses_only_the_public_interface():
    tree = ast.parse((EXAMPLES / "pid_controller.py").read_text(encoding="utf-8"))
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert {m for m in mods if m and m.startswith("aeotts_mj")} == {"aeotts_mj.control.interface"}
    first = next(n for n in tree.body if isinstance(n, ast.ClassDef))
    assert first.name == "TowingForcePID"


def test_example_controller_through_the_cli(tmp_path):
    spec = f"{EXAMPLES / 'pid_controller.py'}:TowingForcePID"
    r = subprocess.run([sys.executable, "-m", "aeotts_mj", "run", "--controller", spec, "--duration", DURATION_S,
                        "--json", "--quiet", "--out", "out"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=600, env=cli_env())
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)
    assert obj["controller"] == "towing-force-pid"
    assert 0.0 < obj["peak_nlg_force_N"] < NO_BRAKING_PEAK_N
    assert [Path(p).name for p in obj["outputs"]][0] == "paper_standard_towing-force-pid_seed1.csv"


def test_api_script(tmp_path):
    env = dict(cli_env(), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(EXAMPLES / "api_script.py"), "--duration", DURATION_S, "--png",
                        "nlg.png"], capture_output=True, text=True, cwd=tmp_path, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    assert "opt-fuzzy" in r.stdout and "towing-force-pid" in r.stdout
    png = tmp_path / "nlg.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 1000
