"""Tests of aeotts_mj.control.fuzzy: the rule base, the fast surface against skfuzzy itself,
the symmetries of the textbook tables, clipping, and the surface caches.

Direct skfuzzy compute costs tens of milliseconds a call, so reference points are
few (30 random points, a handful of nodes and symmetry checks); the default surface
is built once, fresh (no cache), by the module fixture (~9 s).
"""

from __future__ import annotations

import json
import math
import random

import numpy as np
import pytest

from aeotts_mj.control import fuzzy
from aeotts_mj.control.fuzzy import LABELS, OUTPUTS, RULE_TABLES, SET_CENTROIDS

EXACT = 1e-9
"""Agreement where the two computations are the same arithmetic up to rounding
(surface nodes vs direct compute, mirrored points of an exactly symmetric system):
observed ~1e-15, so 1e-9 leaves rounding room but catches any real difference."""

LEVEL = {label: k - 3 for k, label in enumerate(LABELS)}
"""Set index as a signed level, NB = −3 … PB = +3, for reasoning about the tables."""


@pytest.fixture(scope="module")
def surface() -> fuzzy.FuzzySurface:
    s = fuzzy.get_surface(use_cache=False)
    assert s.source == "computed"
    return s


@pytest.fixture
def fresh_lru():
    fuzzy._cached_surface.cache_clear()
    yield
    fuzzy._cached_surface.cache_clear()


def _level_table(output: str) -> np.ndarray:
    return np.array([[LEVEL[c] for c in row] for row in RULE_TABLES[output]])


# --------------------------------------------------------------- rule base
def test_rule_base_has_49_rules_and_7_sets_per_variable():
    cs = fuzzy._shared_control_system()
    rules = list(cs.rules)
    assert len(rules) == 49
    variables = list(cs.antecedents) + list(cs.consequents)
    assert sorted(v.label for v in variables) == sorted(fuzzy.INPUTS + OUTPUTS)
    for var in variables:
        assert list(var.terms) == list(LABELS)
    seen = set()
    for rule in rules:
        ante = {t.parent.label: t.label for t in rule.antecedent_terms}
        seen.add((ante["e"], ante["ec"]))
        cons = {c.term.parent.label: c.term.label for c in rule.consequent}
        assert cons == {out: fuzzy.table_set(out, ante["e"], ante["ec"]) for out in OUTPUTS}
    assert len(seen) == 49


def test_membership_functions_are_a_uniform_partition():
    cs = fuzzy._shared_control_system()
    for var in list(cs.antecedents) + list(cs.consequents):
        u = var.universe
        total = sum(var[label].mf for label in LABELS)
        assert np.allclose(total, 1.0, atol=1e-12)  # Ruspini partition, exact up to rounding
        for k, label in enumerate(LABELS):
            peak = fuzzy.UNIVERSE_MIN + k * fuzzy.SET_SPACING
            assert var[label].mf[np.argmin(np.abs(u - peak))] == pytest.approx(1.0, abs=1e-12)
        assert var["NB"].mf[0] == 1.0 and var["PB"].mf[-1] == 1.0  # shoulders at the edges


def test_tables_as_printed_spot_checks():
    # A few cells quoted from the textbook, including the one cell that differs
    # between copies (module docstring): ΔKd(PM, NM) = NS in the printed table.
    assert fuzzy.table_set("dkp", "NB", "NB") == "PB"
    assert fuzzy.table_set("dkp", "PB", "PB") == "NB"
    assert fuzzy.table_set("dki", "ZO", "ZO") == "ZO"
    assert fuzzy.table_set("dkd", "ZO", "ZO") == "NS"
    assert fuzzy.table_set("dkd", "PM", "NM") == "NS"
    assert all(c == "ZO" for c in RULE_TABLES["dkd"][LABELS.index("PS")])


# ------------------------------------------------------- symmetry of the tables
def _antisymmetry_exceptions(output: str) -> set[tuple[str, str]]:
    t = _level_table(output)
    return {(LABELS[i], LABELS[j]) for i in range(7) for j in range(7) if t[i, j] != -t[6 - i, 6 - j]}


def test_table_central_antisymmetry_and_its_exceptions():
    # No textbook table is exactly symmetric; ΔKi and ΔKp are centrally antisymmetric
    # except in these cell pairs. Any transcription error in a table changes the sets.
    assert _antisymmetry_exceptions("dki") == {("NS", "PB"), ("PS", "NB")}
    assert _antisymmetry_exceptions("dkp") == {
        ("NB", "PS"), ("PB", "NS"), ("NM", "NM"), ("PM", "PM"),
        ("NM", "ZO"), ("PM", "ZO"), ("NS", "NS"), ("PS", "PS")}
    assert len(_antisymmetry_exceptions("dkd")) > 30  # ΔKd: not even nearly


def test_table_monotonicity_and_dkd_rows():
    kp, ki, kd = (_level_table(o) for o in OUTPUTS)
    assert (np.diff(kp, axis=0) <= 0).all() and (np.diff(kp, axis=1) <= 0).all()
    assert (np.diff(ki, axis=0) >= 0).all() and (np.diff(ki, axis=1) >= 0).all()
    symmetric_rows = [LABELS[i] for i in range(7) if (kd[i] == kd[i, ::-1]).all()]
    assert symmetric_rows == ["ZO", "PS"]


def _cells_where(output: str, holds) -> list[tuple[int, int]]:
    """Unit cells (i, j) = [i−3, i−2] × [j−3, j−2] whose four corner rules satisfy ``holds``."""
    t = _level_table(output)
    return [(i, j) for i in range(6) for j in range(6)
            if all(holds(t, i + di, j + dj) for di in (0, 1) for dj in (0, 1))]


def _points_in(cells, count: int, rng: random.Random) -> list[tuple[float, float]]:
    pts = []
    for _ in range(count):
        i, j = rng.choice(cells)
        pts.append((i - 3 + rng.random(), j - 3 + rng.random()))
    return pts


@pytest.mark.parametrize("output", ["dki", "dkp"])
def test_surface_central_antisymmetry_where_the_table_has_it(surface, output):
    # In a cell whose four rules all have antisymmetric partners, the mirrored point
    # fires the mirrored rules with the same strengths, and the output sets are mirror
    # images, so out(−e, −ec) = −out(e, ec) exactly (grid and universe are symmetric).
    k = OUTPUTS.index(output)
    cells = _cells_where(output, lambda t, i, j: t[i, j] == -t[6 - i, 6 - j])
    assert len(cells) >= 12
    rng = random.Random(11 + k)
    for e, ec in _points_in(cells, 300, rng):
        assert surface(-e, -ec)[k] == pytest.approx(-surface(e, ec)[k], abs=EXACT)
    for e, ec in _points_in(cells, 2, rng):
        assert fuzzy.skfuzzy_compute(-e, -ec)[k] == pytest.approx(-fuzzy.skfuzzy_compute(e, ec)[k], abs=EXACT)
    # ... and it really fails at an exception cell: ΔKi at the rule centres (NS, PB)
    # = PS (+1) and (PS, NB) = NM (−2); ΔKp at (NS, NS) = PM, (PS, PS) = NS.
    e, ec = {"dki": (-1.0, 3.0), "dkp": (-1.0, -1.0)}[output]
    assert abs(surface(-e, -ec)[k] + surface(e, ec)[k]) > 0.5


def test_surface_dkd_mirror_symmetric_in_ec_for_e_between_zo_and_ps(surface):
    # Rows ZO and PS of the ΔKd table are symmetric in ec, and only they fire for
    # 0 ≤ e ≤ 1, so ΔKd(e, −ec) = ΔKd(e, ec) there; row PS is all ZO, so ΔKd(1, ec) = 0.
    rng = random.Random(5)
    for _ in range(300):
        e, ec = rng.random(), rng.uniform(-3, 3)
        assert surface(e, -ec)[2] == pytest.approx(surface(e, ec)[2], abs=EXACT)
        assert surface(1.0, ec)[2] == pytest.approx(0.0, abs=EXACT)
    e, ec = 0.37, 1.61
    assert fuzzy.skfuzzy_compute(e, -ec)[2] == pytest.approx(fuzzy.skfuzzy_compute(e, ec)[2], abs=EXACT)
    assert fuzzy.skfuzzy_compute(1.0, -2.3)[2] == pytest.approx(0.0, abs=EXACT)
    # Outside that strip the symmetry does not hold (row NB: PS NS ... NM PS).
    assert abs(surface(-3.0, -2.0)[2] - surface(-3.0, 2.0)[2]) > 0.5


# ------------------------------------------------------ what the tables say
def test_outputs_at_rule_centres_are_the_table_sets(surface):
    # At e, ec on set peaks exactly one rule fires with strength 1 and the output is
    # the centroid of that rule's consequent set (its peak; ±8/3 for the shoulders).
    for i, a in enumerate(LABELS):
        for j, b in enumerate(LABELS):
            got = surface(i - 3.0, j - 3.0)
            want = tuple(SET_CENTROIDS[fuzzy.table_set(out, a, b)] for out in OUTPUTS)
            assert got == pytest.approx(want, abs=EXACT), (a, b)


def test_origin_is_the_zo_zo_rule(surface):
    # ZO row, ZO column: ΔKp = ZO, ΔKi = ZO, ΔKd = NS.
    want = (0.0, 0.0, -1.0)
    assert fuzzy.skfuzzy_compute(0.0, 0.0) == pytest.approx(want, abs=EXACT)
    assert surface(0.0, 0.0) == pytest.approx(want, abs=EXACT)


# ----------------------------------------------------- surface vs skfuzzy
def test_surface_exact_at_grid_nodes(surface):
    # Node values are skfuzzy's own (array compute); interpolation must return them.
    rng = random.Random(3)
    nodes = surface.nodes()
    picks = [(0, 0), (surface.n - 1, surface.n - 1), (surface.n - 1, 0)]
    picks += [(rng.randrange(surface.n), rng.randrange(surface.n)) for _ in range(5)]
    for i, j in picks:
        e, ec = float(nodes[i]), float(nodes[j])
        assert surface(e, ec) == pytest.approx(fuzzy.skfuzzy_compute(e, ec), abs=EXACT), (e, ec)


MAX_ERROR = {"dkp": 0.04, "dki": 0.025, "dkd": 0.12}
"""Off-grid tolerance per output for the default 121-node grid: the largest errors
measured at 20 000 random points were 0.028 / 0.017 / 0.084 (GRID_POINTS docstring;
ΔKd's in the steep e ≈ 3, ec ≈ −3 corner), plus ~40 % for peaks between samples.
An interpolation off by one cell gives errors of ~0.1–1 and fails."""

MEAN_ERROR = 0.006
"""Mean over the 30 points and three outputs: measured ~7e-4 on average; a single
unlucky point in the ΔKd corner adds ≤ 0.12/90 ≈ 1.3e-3, so 0.006 is robust to the
draw yet 10× below what a mis-registered grid produces."""


def test_surface_agrees_with_direct_compute_off_grid(surface):
    rng = random.Random(2025)
    errors = []
    for _ in range(30):
        e, ec = rng.uniform(-3, 3), rng.uniform(-3, 3)
        fast, ref = surface(e, ec), fuzzy.skfuzzy_compute(e, ec)
        for k, out in enumerate(OUTPUTS):
            assert abs(fast[k] - ref[k]) <= MAX_ERROR[out], (out, e, ec, fast, ref)
        errors.extend(abs(a - b) for a, b in zip(fast, ref))
    assert sum(errors) / len(errors) <= MEAN_ERROR


def test_surface_call_is_plain_python_floats(surface):
    out = surface(np.float64(0.3), 1)
    assert len(out) == 3 and all(type(v) is float for v in out)


# ---------------------------------------------------------------- clipping
def test_inputs_outside_the_universe_are_clipped(surface):
    assert surface(5.0, -7.0) == surface(3.0, -3.0)
    assert surface(-1e9, 0.4) == surface(-3.0, 0.4)
    assert surface(0.4, math.inf) == surface(0.4, 3.0)
    assert fuzzy.skfuzzy_compute(4.0, -0.5) == pytest.approx(fuzzy.skfuzzy_compute(3.0, -0.5), abs=EXACT)
    with pytest.raises(ValueError, match="NaN"):
        surface(math.nan, 0.0)
    with pytest.raises(ValueError, match="NaN"):
        surface(0.0, math.nan)


# ------------------------------------------------------------------- caches
SMALL = 13
"""Grid for the cache tests: 169 nodes, ~0.2 s to build; the cache logic does not
depend on the size."""


def test_disk_cache_round_trips(tmp_path, monkeypatch):
    built = fuzzy.load_or_build_surface(SMALL, tmp_path)
    path = fuzzy.cache_path(SMALL, tmp_path)
    assert built.source == "computed" and path.is_file()
    assert not list(tmp_path.glob("*.tmp"))  # atomic write leaves no temporary file

    def no_rebuild(n):
        raise AssertionError("the cached surface was rebuilt")

    monkeypatch.setattr(fuzzy, "_compute_grid", no_rebuild)
    loaded = fuzzy.load_or_build_surface(SMALL, tmp_path)
    assert loaded.source == f"disk:{path}"
    assert np.array_equal(loaded.to_array(), built.to_array())  # JSON floats round-trip exactly
    assert loaded(0.123, -2.5) == built(0.123, -2.5)


def _corrupt_truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _corrupt_garbage(path):
    path.write_bytes(b"\x00\xff not json")


def _corrupt_value(path):
    doc = json.loads(path.read_text())
    doc["values"][7] += 0.5  # still valid JSON of the right size: only the checksum tells
    path.write_text(json.dumps(doc))


def _corrupt_nan(path):
    doc = json.loads(path.read_text())
    doc["values"][0] = float("nan")
    path.write_text(json.dumps(doc))


def _corrupt_key(path):
    doc = json.loads(path.read_text())
    doc["key"] = "0" * 64
    path.write_text(json.dumps(doc))


def _corrupt_short(path):
    doc = json.loads(path.read_text())
    doc["values"] = doc["values"][:-3]
    doc["sha256"] = fuzzy._digest(doc["values"])
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize("corrupt", [_corrupt_truncate, _corrupt_garbage, _corrupt_value,
                                     _corrupt_nan, _corrupt_key, _corrupt_short])
def test_corrupted_cache_file_is_rebuilt(tmp_path, corrupt):
    good = fuzzy.load_or_build_surface(SMALL, tmp_path)
    path = fuzzy.cache_path(SMALL, tmp_path)
    corrupt(path)
    rebuilt = fuzzy.load_or_build_surface(SMALL, tmp_path)
    assert rebuilt.source == "computed"
    assert np.array_equal(rebuilt.to_array(), good.to_array())
    assert fuzzy.load_or_build_surface(SMALL, tmp_path).source.startswith("disk:")  # file repaired


def test_cache_key_covers_grid_tables_and_skfuzzy_version(monkeypatch):
    base = fuzzy.cache_key(SMALL)
    assert fuzzy.cache_key(SMALL + 12) != base
    changed = tuple(row if k != 5 else ("PB", "PS") + row[2:] for k, row in enumerate(fuzzy.DKD_TABLE))
    monkeypatch.setitem(fuzzy.RULE_TABLES, "dkd", changed)
    assert fuzzy.cache_key(SMALL) != base
    monkeypatch.undo()
    assert fuzzy.cache_key(SMALL) == base
    monkeypatch.setattr(fuzzy.skfuzzy, "__version__", "0.0.0")
    assert fuzzy.cache_key(SMALL) != base


def test_get_surface_caches_in_process_and_can_be_bypassed(tmp_path, monkeypatch, fresh_lru):
    monkeypatch.setenv(fuzzy.CACHE_DIR_ENV, str(tmp_path / "cache"))
    monkeypatch.delenv(fuzzy.NO_CACHE_ENV, raising=False)
    first = fuzzy.get_surface(SMALL)
    assert fuzzy.get_surface(SMALL) is first  # built (or loaded) once per process
    assert fuzzy.cache_path(SMALL).is_file()
    monkeypatch.setenv(fuzzy.NO_CACHE_ENV, "1")
    monkeypatch.setenv(fuzzy.CACHE_DIR_ENV, str(tmp_path / "other"))
    bypassed = fuzzy.get_surface(SMALL)
    assert bypassed is not first and bypassed.source == "computed"
    assert not (tmp_path / "other").exists()  # bypass writes nothing


def test_default_cache_dir_follows_xdg(tmp_path, monkeypatch):
    monkeypatch.delenv(fuzzy.CACHE_DIR_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert fuzzy.default_cache_dir() == tmp_path / "aeotts-mj"
    monkeypatch.setenv(fuzzy.CACHE_DIR_ENV, str(tmp_path / "x"))
    assert fuzzy.default_cache_dir() == tmp_path / "x"
