"""Tests of aeotts_mj.laws.terrain: synthesis (Eq. 38), PSD check, hfield files, MuJoCo loading."""

from __future__ import annotations

import dataclasses
import errno
import functools
import json
import math
import re

import mujoco
import numpy as np
import pytest

from aeotts_mj.laws import terrain as T
from aeotts_mj.core.params import RunwayParams
from aeotts_mj.core.resources import terrain_dir

DEFAULT = RunwayParams()
# A small runway for file and MuJoCo tests: 20 m at 0.05 m (401 columns), 200 harmonics.
SMALL = dataclasses.replace(DEFAULT, length=20.0, n_harmonics=200)


@functools.lru_cache(maxsize=None)
def _check(runway_class: str, seed: int) -> dict:
    return T.psd_check(T.synthesize(runway_class, seed, DEFAULT))


# ------------------------------------------------------------------ classes
def test_class_table_is_gbt7031():
    assert list(T.GQ_N0_CLASSES) == list("ABCDEFGH")
    for k, c in enumerate(T.GQ_N0_CLASSES.values()):
        assert c.gq_n0_m3 == pytest.approx(16e-6 * 4 ** k, rel=1e-12)  # exact up to rounding
    a, b, h = T.GQ_N0_CLASSES["A"], T.GQ_N0_CLASSES["B"], T.GQ_N0_CLASSES["H"]
    assert a.upper_m3 == pytest.approx(32e-6) and b.lower_m3 == pytest.approx(32e-6)
    assert b.upper_m3 == pytest.approx(128e-6)
    assert h.lower_m3 == pytest.approx(131072e-6) and h.upper_m3 == math.inf
    assert T.classify(31.9e-6) == "A" and T.classify(32.1e-6) == "B"
    assert T.classify(256e-6) == "C" and T.classify(1.0) == "H"
    for bad in (0.0, -1e-6, float("nan"), float("inf"), "A", True):
        with pytest.raises(T.TerrainError):
            T.classify(bad)


# ------------------------------------------------------------------ synthesis
def test_synthesis_is_eq38():
    """The block-wise sum equals Eq. 38 written out directly, at every sample."""
    p = SMALL
    prof = T.synthesize("C", 5, p)
    dn = (p.n_max - p.n_min) / p.n_harmonics
    n = p.n_min + (np.arange(1, p.n_harmonics + 1) - 0.5) * dn
    amp = np.sqrt(2 * 256e-6 * (n / p.n0) ** (-p.waviness) * dn)
    theta = np.random.default_rng(5).uniform(0, 2 * np.pi, p.n_harmonics)
    x = p.start_x + p.resolution * np.arange(401)
    q = (amp * np.sin(2 * np.pi * np.outer(x, n) + theta)).sum(axis=1)
    assert prof.n == 401 and prof.x0 == p.start_x and prof.dx == p.resolution
    # Heights are rounded to float32: half an ulp of a 0.05 m height is 2e-9 m.
    np.testing.assert_allclose(prof.heights, q, rtol=0, atol=4e-9)
    assert np.array_equal(prof.heights, prof.heights.astype(np.float32))


def test_deterministic_and_seeded():
    a, b = T.synthesize("A", 3), T.synthesize("A", 3)
    assert a.heights.tobytes() == b.heights.tobytes() and a == b
    assert not np.array_equal(a.heights, T.synthesize("A", 4).heights)
    assert a.meta == {"class": "A", "seed": 3, "gq_n0_m3": 16e-6, "w": 2.0, "n0": 0.1,
                      "n_min": 0.011, "n_max": 2.83, "n_harmonics": 2000, "length_m": 400.0,
                      "resolution_m": 0.05, "start_x_m": -60.0,
                      "generator_version": T.GENERATOR_VERSION}


@pytest.mark.parametrize("kwargs, word", [
    (dict(runway_class="Z"), "class"),
    (dict(runway_class="a"), "class"),
    (dict(runway_class=3), "class"),
    (dict(seed=-1), "seed"),
    (dict(seed=2 ** 32), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(seed=True), "seed"),
    (dict(params=dataclasses.replace(DEFAULT, length=-1.0)), "length"),
    (dict(params=dataclasses.replace(DEFAULT, length=float("nan"))), "length"),
    (dict(params=dataclasses.replace(DEFAULT, resolution=-0.05)), "resolution"),
    (dict(params=dataclasses.replace(DEFAULT, resolution=float("nan"))), "resolution"),
    (dict(params=dataclasses.replace(DEFAULT, resolution=0.5)), "resolution"),
    (dict(params=dataclasses.replace(DEFAULT, n_min=3.0)), "n_min"),
    (dict(params=dataclasses.replace(DEFAULT, n_harmonics=0)), "n_harmonics"),
    (dict(params=dataclasses.replace(DEFAULT, length=1e9)), "samples"),
])
def test_invalid_inputs(kwargs, word):
    args = dict(runway_class="A", seed=1, params=DEFAULT) | kwargs
    with pytest.raises(T.TerrainError) as exc:
        T.synthesize(**args)
    msg = str(exc.value)
    assert word in msg and "\n" not in msg
    assert isinstance(exc.value, ValueError)


# ------------------------------------------------------------------ PSD check
@pytest.mark.parametrize("runway_class", ["A", "C", "E", "G"])
@pytest.mark.parametrize("seed", [1, 2, 3, 1234])
def test_psd_check_recovers_class(runway_class, seed):
    r = _check(runway_class, seed)
    assert r["class"] == runway_class
    assert r["class_fixed_w"] == runway_class
    # Over 200 seeds the free fit's log2(Gq/Gq_class) scattered with std 0.15 (max 0.54);
    # a class is 2 wide in log2, so a generated profile never sits at a bound. Half a
    # class (0.75) is 5 std: a factor-2 error in the PSD scaling (1.0) would fail.
    assert abs(math.log2(r["gq_n0_m3"] / T.GQ_N0_CLASSES[runway_class].gq_n0_m3)) < 0.75


@pytest.mark.parametrize("runway_class", ["A", "C", "E", "G"])
@pytest.mark.parametrize("seed", [1, 2, 3, 1234])
def test_psd_check_fits_w(runway_class, seed):
    r = _check(runway_class, seed)
    # Over 200 seeds the fitted w was 2.010 ± 0.042 (max deviation 0.148); 0.25 is 6 std,
    # while a profile synthesised with w = 1.5 or 2.5 would fail.
    assert abs(r["w"] - 2.0) < 0.25
    assert r["fit_n_min"] < 0.1 < r["fit_n_max"]  # n0 inside the fitted band: no extrapolation


def test_psd_check_detects_other_w():
    r = T.psd_check(T.synthesize("C", 1, dataclasses.replace(DEFAULT, waviness=1.5)))
    assert abs(r["w"] - 1.5) < 0.25  # same tolerance as above: the fit follows the data


def test_psd_check_short_record():
    with pytest.raises(T.TerrainError, match="short|resolves|band"):
        T.psd_check(T.synthesize("A", 1, dataclasses.replace(DEFAULT, length=1.0)))


# ------------------------------------------------------------------ RMS
def test_discrete_variance_is_band_integral():
    """Σ A_i²/2 (the expected mean square) against ∫Gq dn: the midpoint rule's error only."""
    amp = T.amplitudes(16e-6, DEFAULT)
    ratio = float(np.sum(amp ** 2) / 2) / T.band_rms(16e-6, DEFAULT) ** 2
    # For Gq ∝ n^-2 the midpoint rule underestimates each bin by w(w+1)/24·(Δn/n)²,
    # 0.14 % overall (dominated by the first bins); 0.3 % admits it, a factor-2 slip fails.
    assert ratio == pytest.approx(T.mean_square_statistics(DEFAULT)["ms_sum_over_band"], rel=1e-9)
    assert 0.997 < ratio <= 1.0


@pytest.mark.parametrize("waviness", [2.0, 0.0])
def test_rms_scatter_matches_random_phase_statistics(waviness):
    """Mean and seed-to-seed scatter of the mean square over 400 m, against the exact formula.

    With w = 2 the power sits in a few long waves (about 23 effective harmonics) that a
    400 m record does not separate (Δn·L = 0.57): the mean square scatters by 16 % (RMS 8 %).
    With equal amplitudes (w = 0) it is nearly deterministic: 2 % (RMS 1 %).
    """
    p = dataclasses.replace(DEFAULT, waviness=waviness)
    stats = T.mean_square_statistics(p)
    ms = np.array([np.mean(T.synthesize("C", s, p).heights ** 2) for s in range(64)])
    band_ms = T.band_rms(256e-6, p) ** 2
    expected = stats["ms_sum_over_band"] * band_ms
    # The mean of 64 records is within 4 standard errors (σ/8) of E[MS].
    assert abs(ms.mean() / expected - 1) < 4 * stats["ms_rel_std"] / 8
    # The sample std of 64 skewed values is uncertain by about 12 %; 35 % is 3 such sigmas.
    assert ms.std(ddof=1) / expected == pytest.approx(stats["ms_rel_std"], rel=0.35)
    if waviness == 0.0:
        assert stats["rms_rel_std"] < 0.015       # "nearly deterministic": 1.0 %
    else:
        assert 0.06 < stats["rms_rel_std"] < 0.10  # 8 %: not deterministic at 400 m


@pytest.mark.parametrize("waviness", [2.0, 0.0])
def test_mean_square_statistics_exact_on_a_small_sum(waviness):
    """The variance formula on 4 harmonics over 1 m, where each of its three terms carries
    at least 14 % of the variance (self 50/5 %, difference 36/82 %, sum 14/14 % for
    w = 2/0), against 10000 seeds."""
    p = dataclasses.replace(DEFAULT, n_harmonics=4, length=1.0, waviness=waviness)
    stats = T.mean_square_statistics(p)
    ms = np.array([np.mean(T.synthesize("C", s, p).heights ** 2) for s in range(10000)])
    expected = stats["ms_sum_over_band"] * T.band_rms(256e-6, p) ** 2
    # Standard errors over 10000 seeds: mean σ/100 (0.25 %), std about 0.8 %; 1 % and 3 %
    # are 4 of them; dropping the sum-frequency term alone moves the std by 7 %.
    assert ms.mean() / expected == pytest.approx(1.0, abs=0.01)
    assert ms.std(ddof=1) / expected == pytest.approx(stats["ms_rel_std"], rel=0.03)


@pytest.mark.parametrize("runway_class", ["A", "C"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rms_of_400m_record_matches_band_integral(runway_class, seed):
    prof = T.synthesize(runway_class, seed)
    band = T.band_rms(T.GQ_N0_CLASSES[runway_class].gq_n0_m3)
    sigma = T.mean_square_statistics(DEFAULT)["rms_rel_std"]
    # A 400 m record's RMS scatters by σ ≈ 8 % (see above): 4σ = 32 %. Loose, but a missing
    # factor 2 under the square root (41 %) fails it; the long-record test below is tight.
    assert abs(prof.rms() / band - 1) < 4 * sigma


def test_rms_of_long_record_matches_band_integral():
    p = dataclasses.replace(DEFAULT, length=round(10 / ((DEFAULT.n_max - DEFAULT.n_min) / 2000)))
    stats = T.mean_square_statistics(p)
    prof = T.synthesize("A", 1, p)
    # Over 10/Δn = 7.1 km every pair of harmonics is separated: the RMS scatter drops to
    # 0.19 %; with the midpoint-rule bias (−0.07 % in RMS) a 1 % bound is more than 4σ.
    assert stats["rms_rel_std"] < 0.0025
    assert prof.rms() / T.band_rms(16e-6, p) == pytest.approx(1.0, abs=0.01)


# ------------------------------------------------------------------ Profile
def test_profile_interpolation():
    prof = T.synthesize("C", 2, SMALL)
    x, h = prof.x, prof.heights
    # At the nodes t = (x − x0)/dx is an integer up to one ulp: 1e-15 m covers ulp·slope.
    np.testing.assert_allclose(prof.height_at(x), h, rtol=0, atol=1e-15)
    assert prof.height_at(prof.x0) == h[0] and prof.height_at(prof.x_end) == h[-1]
    mid = 0.5 * (x[:-1] + x[1:])
    np.testing.assert_allclose(prof.height_at(mid), 0.5 * (h[:-1] + h[1:]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(prof.slope_at(mid), np.diff(h) / prof.dx, rtol=1e-12)
    assert prof.height_at(prof.x0 - 5.0) == h[0] and prof.height_at(prof.x_end + 5.0) == h[-1]
    assert prof.slope_at(prof.x0 - 5.0) == 0.0 and prof.slope_at(prof.x_end + 5.0) == 0.0
    assert prof.slope_at(prof.x_end) == pytest.approx((h[-1] - h[-2]) / prof.dx)
    assert isinstance(prof.height_at(0.3), float) and isinstance(prof.slope_at(0.3), float)
    assert prof.height_at(np.zeros((3, 2))).shape == (3, 2)
    assert math.isnan(prof.height_at(float("nan")))
    assert prof.rms() == pytest.approx(math.sqrt(np.mean(h ** 2)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        prof.dx = 1.0
    with pytest.raises(ValueError):
        prof.heights[0] = 1.0


# ------------------------------------------------------------------ files
def _write(tmp_path, name="r", runway_class="C", seed=7):
    prof = T.synthesize(runway_class, seed, SMALL)
    return prof, *T.write_hfield(prof, tmp_path / name)


def test_write_read_roundtrip(tmp_path):
    prof, bp, jp = _write(tmp_path, "r.bin")
    assert (bp.name, jp.name) == ("r.bin", "r.json")
    data = bp.read_bytes()
    assert len(data) == 8 + 4 * 2 * 401
    assert tuple(np.frombuffer(data[:8], "<i4")) == (2, 401)
    grid = np.frombuffer(data[8:], "<f4").reshape(2, 401)
    assert np.array_equal(grid[0], grid[1]) and np.array_equal(grid[0], prof.heights)
    doc = json.loads(jp.read_text())
    assert set(T.SIDECAR_KEYS) <= set(doc)
    assert doc["rms_m"] == prof.rms() and doc["z_min_m"] == prof.heights.min()
    assert doc["rms_band_m"] == T.band_rms(256e-6, SMALL)
    assert T.read_hfield(bp) == prof and T.read_hfield(tmp_path / "r") == prof
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind


def test_regenerate_is_byte_identical(tmp_path):
    _, bp, jp = _write(tmp_path, "orig")
    bp2, jp2 = T.write_hfield(T.regenerate(jp), tmp_path / "again")
    assert bp2.read_bytes() == bp.read_bytes() and jp2.read_bytes() == jp.read_bytes()


def _replace_bytes(bp, jp, data, fix_sha=False):
    bp.write_bytes(data)
    if fix_sha:
        import hashlib
        doc = json.loads(jp.read_text())
        doc["sha256"] = hashlib.sha256(data).hexdigest()
        jp.write_text(json.dumps(doc))


def _corrupt(case, bp, jp):
    data = bp.read_bytes()
    doc = json.loads(jp.read_text())
    if case == "missing bin":
        bp.unlink()
    elif case == "missing sidecar":
        jp.unlink()
    elif case == "truncated":
        bp.write_bytes(data[:-4])
    elif case == "truncated header":
        bp.write_bytes(data[:6])
    elif case == "oversize":
        bp.write_bytes(data + b"\0\0\0\0")
    elif case == "header mismatch":  # same byte count, other shape: passes the size check
        _replace_bytes(bp, jp, np.array([1, 802], "<i4").tobytes() + data[8:], fix_sha=True)
    elif case == "sha256":
        bp.write_bytes(data[:100] + bytes([data[100] ^ 1]) + data[101:])
    elif case in ("nan", "inf"):
        grid = np.frombuffer(data[8:], "<f4").copy()
        grid[[10, 411]] = np.nan if case == "nan" else np.inf
        _replace_bytes(bp, jp, data[:8] + grid.tobytes(), fix_sha=True)
    elif case == "rows differ":
        grid = np.frombuffer(data[8:], "<f4").copy()
        grid[401 + 10] += 1e-3
        _replace_bytes(bp, jp, data[:8] + grid.tobytes(), fix_sha=True)
    elif case == "malformed json":
        jp.write_text(jp.read_text()[:-10])
    elif case == "json not an object":
        jp.write_text("[1, 2]")
    elif case == "missing key":
        del doc["sha256"]
        jp.write_text(json.dumps(doc))
    elif case == "bad value":
        doc["ncol"] = "401"
        jp.write_text(json.dumps(doc))
    elif case == "z range":
        doc["z_max_m"] += 1e-3
        jp.write_text(json.dumps(doc))
    else:  # pragma: no cover
        raise AssertionError(case)


# case: (the file the message must name, a word of the message naming the problem)
CORRUPT_CASES = {
    "missing bin": ("bin", "not found"), "missing sidecar": ("json", "sidecar not found"),
    "truncated": ("bin", "truncated"), "truncated header": ("bin", "truncated"),
    "oversize": ("bin", "oversize"), "header mismatch": ("bin", "header"),
    "sha256": ("bin", "sha256"), "nan": ("bin", "non-finite"), "inf": ("bin", "non-finite"),
    "rows differ": ("bin", "rows differ"), "malformed json": ("json", "malformed JSON"),
    "json not an object": ("json", "JSON object"), "missing key": ("json", "lacks key"),
    "bad value": ("json", "invalid value"), "z range": ("bin", "height range"),
}


@pytest.mark.parametrize("case", list(CORRUPT_CASES))
def test_corrupt_files_raise(tmp_path, case):
    _, bp, jp = _write(tmp_path)
    T.read_hfield(bp)  # intact before
    _corrupt(case, bp, jp)
    with pytest.raises(T.TerrainError) as exc:
        T.read_hfield(bp)
    msg = str(exc.value)
    which, word = CORRUPT_CASES[case]
    assert str(bp if which == "bin" else jp) in msg
    assert word in msg and "\n" not in msg


def test_regenerate_refuses_other_generator(tmp_path):
    _, bp, jp = _write(tmp_path)
    doc = json.loads(jp.read_text())
    doc["generator_version"] = "someone-else/9"
    jp.write_text(json.dumps(doc))
    with pytest.raises(T.TerrainError, match="generator"):
        T.regenerate(jp)


# ------------------------------------------------------------------ shipped runways
def _readme_rows() -> dict[str, list[str]]:
    text = (terrain_dir() / "README.md").read_text(encoding="utf-8")
    rows = {}
    for line in text.splitlines():
        m = re.match(r"\|\s*(runway_\w+\.bin)\s*\|(.*)\|\s*$", line)
        if m:
            rows[m.group(1)] = [c.strip() for c in m.group(2).split("|")]
    return rows


def _assert_same_runway(a, b):
    """The same runway up to the last bits of its float32 heights: grid equal, heights
    within two float32 spacings of the largest height (a float64 last-bit difference can
    round a height to the neighbouring float32)."""
    assert (a.x0, a.dx, a.heights.shape) == (b.x0, b.dx, b.heights.shape)
    tol = 2.0 * float(np.spacing(np.float32(np.max(np.abs(b.heights)))))
    np.testing.assert_allclose(a.heights, b.heights, rtol=0, atol=tol)


@pytest.mark.parametrize("runway_class", T.SHIPPED_CLASSES)
def test_shipped_runway(runway_class, tmp_path):
    bp = T.shipped_runway(runway_class)
    assert bp.name == f"runway_{runway_class}_seed{DEFAULT.seed}.bin"
    prof = T.read_hfield(bp)
    doc = json.loads(bp.with_suffix(".json").read_text())
    for f, key in [("n0", "n0"), ("waviness", "w"), ("n_min", "n_min"), ("n_max", "n_max"),
                   ("n_harmonics", "n_harmonics"), ("length", "length_m"),
                   ("resolution", "resolution_m"), ("start_x", "start_x_m"), ("seed", "seed")]:
        assert doc[key] == getattr(DEFAULT, f), key
    assert doc["class"] == runway_class and doc["generator_version"] == T.GENERATOR_VERSION
    # The README's table says what the sidecar says.
    cls, seed, gq, rms_mm, band_mm, sha = _readme_rows()[bp.name]
    assert (cls, int(seed), float(gq), sha) == (runway_class, doc["seed"], doc["gq_n0_m3"], doc["sha256"])
    assert rms_mm == f"{doc['rms_m'] * 1e3:.3f}" and band_mm == f"{doc['rms_band_m'] * 1e3:.3f}"
    # The current generator reproduces the shipped file, to the float32 heights' last bits:
    # the file was made on another machine, whose sin() may differ in the last bits of a
    # 2000-term sum (docs/stack.md, "Floating point across machines"); byte identity holds
    # on one machine (test_regenerate_is_byte_identical).
    bp2, jp2 = T.write_hfield(T.regenerate(bp.with_suffix(".json")), tmp_path / bp.stem)
    _assert_same_runway(T.read_hfield(bp2), prof)
    again = json.loads(jp2.read_text())
    assert set(again) == set(doc)
    for key, val in doc.items():
        if key == "sha256":
            continue                      # of the bytes, which may differ in a last bit
        if isinstance(val, float):
            assert again[key] == pytest.approx(val, rel=1e-9), key
        else:
            assert again[key] == val, key
    # load_runway: the shipped file for the defaults, a fresh synthesis otherwise.
    assert T.load_runway(runway_class, DEFAULT.seed, DEFAULT) == prof
    _assert_same_runway(T.synthesize(runway_class, 1), prof)
    other = T.load_runway(runway_class, 2, DEFAULT)
    assert other == T.synthesize(runway_class, 2) and other != prof
    longer = T.load_runway(runway_class, 1, dataclasses.replace(DEFAULT, length=450.0))
    assert longer.n == 9001
    # The runway is defined in world x: the overlap with the shipped one agrees to float32.
    np.testing.assert_allclose(longer.heights[:8001], prof.heights, rtol=0, atol=1e-9)
    assert T.psd_check(bp)["class"] == runway_class


def test_shipped_runway_other_class():
    with pytest.raises(T.TerrainError, match="shipped"):
        T.shipped_runway("E")
    assert T.load_runway("E", 1, SMALL).meta["class"] == "E"


# ------------------------------------------------------------------ MuJoCo
def _compile(bp, placement):
    rx, ry, rz, base = placement["size"]
    px, py, pz = placement["pos"]
    xml = f"""<mujoco><asset><hfield name="runway" file="{bp}" size="{rx!r} {ry!r} {rz!r} {base!r}"/></asset>
    <worldbody><geom name="runway" type="hfield" hfield="runway" pos="{px!r} {py!r} {pz!r}"/></worldbody>
    </mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def test_mujoco_loads_the_heights(tmp_path):
    prof, bp, _ = _write(tmp_path, "mj_runway", runway_class="E", seed=11)
    placement = T.hfield_placement(prof)
    m = _compile(bp, placement)
    nrow, ncol = int(m.hfield_nrow[0]), int(m.hfield_ncol[0])
    assert (nrow, ncol) == (2, prof.n)
    data = np.asarray(m.hfield_data, dtype=np.float64).reshape(nrow, ncol)
    assert data.min() == 0.0 and data.max() == 1.0  # MuJoCo normalises to [0, 1]
    sx, sy, sz, _ = m.hfield_size[0]
    gx, gy, gz = m.geom_pos[0]
    x_nodes = gx - sx + np.arange(ncol) * 2 * sx / (ncol - 1)
    z_nodes = gz + sz * data
    np.testing.assert_allclose(x_nodes, prof.x, rtol=0, atol=1e-9)  # column j at start_x + j·dx
    # MuJoCo holds the normalised data in float32: an ulp of 1 (1.2e-7) times the elevation
    # range is its resolution; 4 ulps bound the rounding of the normalisation.
    tol = 4 * np.finfo(np.float32).eps * sz
    for row in range(nrow):
        np.testing.assert_allclose(z_nodes[row], prof.height_at(x_nodes), rtol=0, atol=tol)
    # The collision surface between nodes is linear in x, as height_at: cast rays down.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geomid = np.zeros(1, dtype=np.int32)
    for x in np.linspace(prof.x0 + 0.013, prof.x_end - 0.013, 37):
        dist = mujoco.mj_ray(m, d, np.array([x, 0.3 * sy, 1.0]), np.array([0.0, 0.0, -1.0]),
                             None, 1, -1, geomid)
        # Ray arithmetic is double precision on the float32 grid: same bound plus 1e-12 m.
        assert 1.0 - dist == pytest.approx(prof.height_at(x), abs=tol + 1e-12)


def test_mujoco_rows_along_y(tmp_path):
    """Row 0 lies at y = −size[1] (verified on a file whose rows differ)."""
    bp = tmp_path / "rows.bin"
    grid = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], "<f4")
    bp.write_bytes(np.array([2, 3], "<i4").tobytes() + grid.tobytes())
    m = _compile(bp, {"size": (1.0, 1.0, 1.0, 0.1), "pos": (0.0, 0.0, 0.0)})
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    g = np.zeros(1, dtype=np.int32)
    z = [2.0 - mujoco.mj_ray(m, d, np.array([0.0, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, g)
         for y in (-0.999, 0.999)]
    # Linear across y between the rows, z = (y + 1)/2: 1e-9 m is float32 data in a double ray.
    assert z == pytest.approx([0.0005, 0.9995], abs=1e-9)


# ------------------------------------------------------------------ CLI back-ends
def test_cli_generate_and_check(tmp_path):
    out = tmp_path / "deep" / "dir" / "run"
    doc = T.cli_generate("C", 9, 100.0, 0.05, out)
    assert doc["bin_path"] == str(out) + ".bin" and doc["ncol"] == 2001 and doc["class"] == "C"
    chk = T.cli_check(doc["bin_path"])
    for key in ("gq_n0_m3", "w", "class", "rms_m", "bin_path", "json_path", "sha256"):
        assert key in chk
    assert chk["sha256"] == doc["sha256"] and chk["rms_m"] == doc["rms_m"]
    json.dumps(chk)  # serialisable for --json
    short = T.cli_generate("C", 9, 30.0, 0.05, tmp_path / "short")
    with pytest.raises(T.TerrainError, match="band"):  # 30 m: too few bands for a fit
        T.cli_check(short["bin_path"])
    with pytest.raises(T.TerrainError, match="class"):
        T.cli_generate("X", 1, 30.0, 0.05, out)
    with pytest.raises(T.TerrainError, match="resolution"):
        T.cli_generate("C", 1, 30.0, 0.0, out)
    with pytest.raises(T.TerrainError, match="not found"):
        T.cli_check(tmp_path / "nothing.bin")
    assert chk["start_x_m"] == doc["start_x_m"] == RunwayParams().start_x  # the sidecar's key name
    assert "x_start_m" not in chk


def test_cli_generate_never_replaces_without_force(tmp_path):
    out = tmp_path / "r"
    doc = T.cli_generate("B", 2, 30.0, 0.05, out)
    before = (tmp_path / "r.bin").read_bytes()
    with pytest.raises(T.TerrainError, match=r"r\.bin exists; pass --force"):
        T.cli_generate("C", 3, 30.0, 0.05, out)
    assert (tmp_path / "r.bin").read_bytes() == before
    (tmp_path / "r.bin").rename(tmp_path / "kept.bin")  # the sidecar alone also blocks
    with pytest.raises(T.TerrainError, match=r"r\.json exists; pass --force"):
        T.cli_generate("C", 3, 30.0, 0.05, out)
    assert not (tmp_path / "r.bin").exists()
    again = T.cli_generate("C", 3, 30.0, 0.05, out, force=True)
    assert again["class"] == "C" and again["sha256"] != doc["sha256"]
    assert T.read_hfield(tmp_path / "r.bin").meta["class"] == "C"


def test_generate_writes_the_pair_or_nothing(tmp_path, monkeypatch):
    """A full disk while the sidecar is written: no .bin is left without its sidecar, no
    temporary file either, and the error is one TerrainError line naming the file."""
    real = T.write_atomic

    def full_on_json(path, data, **kw):
        if str(path).endswith(".json"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data, **kw)
    monkeypatch.setattr(T, "write_atomic", full_on_json)
    with pytest.raises(T.TerrainError, match=r"r\.bin: cannot write: No space left on device") as e:
        T.cli_generate("B", 2, 30.0, 0.05, tmp_path / "r")
    assert "\n" not in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_old_sidecar_key_name_is_read(tmp_path):
    bp, jp = T.write_hfield(T.synthesize("B", 4, RunwayParams(length=30.0)), tmp_path / "r")
    doc = json.loads(jp.read_text())
    doc["x_start_m"] = doc.pop("start_x_m")
    jp.write_text(json.dumps(doc))
    assert T.read_hfield(bp).x0 == RunwayParams().start_x
