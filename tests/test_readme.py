"""The README: its first two commands are the main job and the tests, CI runs the latter,
and its headline table is what the study measures."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _readme_commands():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```sh\n(.*?)```", text, re.S)
    assert block, "README must start with a shell block"
    return [line for line in block.group(1).splitlines() if line.strip()]


@pytest.mark.skipif(not (ROOT / "README.md").exists(), reason="run from a source checkout")
def test_first_two_commands():
    main, tests = _readme_commands()[:2]
    assert main.endswith("aeotts reproduce")
    assert tests.endswith("pytest")
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^pytest$", ci, re.M), ".ci/run must run the README's test command"
    assert "pip install --quiet \".[test]\"" in ci


@pytest.mark.skipif(not (ROOT / "README.md").exists(), reason="run from a source checkout")
def test_entity_paths_listed_in_the_docs():
    from aeotts_mj.apps.record import ENTITY_PATHS
    text = (ROOT / "docs" / "recordings.md").read_text()
    block = text.split("<!-- entity-paths:start -->")[1].split("<!-- entity-paths:end -->")[0]
    listed = tuple(line.strip() for line in block.splitlines() if line.strip())
    assert listed == tuple(ENTITY_PATHS)


README_KN_ROUNDING = 0.05
"""Half of the last printed digit of the README's forces [kN] (one decimal)."""
README_M_ROUNDING = 0.005
"""Half of the last printed digit of its distances [m] (two decimals)."""
README_REL_TOL = 5e-3
"""Cross-machine tolerance [relative] beyond the rounding: the headline case moves by less
than 1e-5 under 1e-12 perturbations of its inputs (tests/test_study_reproducibility.py);
half a percent leaves a wide margin for another CPU's last bits over a 3 s stop."""


def _headline_rows():
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- headline:start -->")[1].split("<!-- headline:end -->")[0]
    rows = [ln for ln in block.splitlines() if ln.startswith("| ") and not ln.startswith("| condition")]
    out = {}
    for ln in rows:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        out[cells[0]] = ([float(x) for x in cells[1].split("/")], [float(x) for x in cells[2].split("/")],
                         float(cells[3]), float(cells[4]))
    return out


@pytest.mark.skipif(not (ROOT / "README.md").exists(), reason="run from a source checkout")
def test_readme_headline_table_is_the_studys(study_run):
    """Every number of the README's headline table against this run's results.json (the
    headline variant's Tables 3 and 4), within the README's rounding and a stated
    cross-machine tolerance: a README that was not updated after a change fails here."""
    from aeotts_mj.apps import study
    t3, t4 = study_run.summary["tables"]["table3"], study_run.summary["tables"]["table4"]
    rows = _headline_rows()
    assert set(rows) == set(t3) == set(study.PAPER_CONDITIONS)
    for cond, (ours, paper, dist, paper_dist) in rows.items():
        for k, x, px in zip(study.METHODS, ours, paper):
            measured = t3[cond][k]["peak_1e4N"] * 10.0
            assert abs(x - measured) <= README_KN_ROUNDING + README_REL_TOL * measured, (cond, k, x, measured)
            assert px == pytest.approx(t3[cond][k]["paper_peak_1e4N"] * 10.0, abs=1e-9), (cond, k)
        measured = t4[cond]["opt-fuzzy"]["distance_m"]
        assert abs(dist - measured) <= README_M_ROUNDING + README_REL_TOL * measured, (cond, dist, measured)
        assert paper_dist == t4[cond]["opt-fuzzy"]["paper_distance_m"]


@pytest.mark.skipif(not (ROOT / "README.md").exists(), reason="run from a source checkout")
def test_readme_oracle_numbers_are_the_studys(study_run):
    """The README's sentence on the section "What the paper's results owe to the oracle":
    opt-fuzzy's median peaks onboard and oracle in the standard condition and every
    condition's onboard/oracle ratio (standard named and checked as the worst), against this
    run's results.json within the README's rounding and cross-machine tolerance."""
    text = " ".join((ROOT / "README.md").read_text().split())
    m = re.search(r"median peak NLG force is ([\d.]+) kN against the oracle's ([\d.]+) kN on the standard "
                  r"runway \(([\d.]+) ×, the worst condition; ([^)]*)\)", text)
    assert m, "README: the oracle sentence is missing or reworded"
    od = study_run.summary["oracle_dependence"]
    ratios = {c: od["targets"][c]["peak_ratio_onboard_over_oracle"] for c in od["conditions"]}
    cells = od["rows"]["standard"]["opt-fuzzy"]["sensing"]
    for x, s in ((m.group(1), "onboard"), (m.group(2), "oracle")):
        measured = cells[s]["median"]["peak_nlg_force_N"] / 1e3
        assert abs(float(x) - measured) <= README_KN_ROUNDING + README_REL_TOL * measured, (s, x, measured)
    quoted = {"standard": float(m.group(3))}
    quoted.update({c: float(r) for c, r in (p.split() for p in m.group(4).split(", "))})
    assert set(quoted) == set(ratios)
    for c, r in quoted.items():
        assert abs(r - ratios[c]) <= 0.05 + README_REL_TOL * ratios[c], (c, r, ratios[c])
    # "the worst": no other condition's ratio is clearly above the standard one's
    assert all(r <= ratios["standard"] + 0.05 for r in ratios.values()), ratios
