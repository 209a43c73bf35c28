"""Tests of aeotts_mj/apps/figures.py: Figures 8-10 written as PNG files that read back.

On synthetic cases (no simulation): every figure is a non-empty PNG that matplotlib reads
back with the pixel size of its figure at ``figures.DPI``; the plotted curves are the
columns in the units the axis labels name (time after onset, Ft in 1e4 N, distance from
the onset position, speed in km/h); each method's curve is drawn in its documented colour;
no temporary file and no open figure are left behind. The study's own outputs are checked
for existence by tests/test_study.py.
"""

from __future__ import annotations

import math

import matplotlib.colors as mcolors
import matplotlib.image as mimage
import matplotlib.pyplot as plt
import numpy as np
import pytest

from aeotts_mj.apps import figures
from aeotts_mj.core.params import PAPER_CONDITIONS
from aeotts_mj.core.presets import preset
from aeotts_mj.apps.study import CaseResult

PARAMS = preset("paper")
DT = PARAMS.sim.timestep * PARAMS.sim.control_substeps
ONSET = PARAMS.sim.brake_onset
V0 = PARAMS.sim.initial_speed
METHODS = ("avg-pi", "avg-fuzzy", "opt-fuzzy")


def _case(condition: str, method: str, k: int) -> CaseResult:
    """A case with distinct, known curves: its index k sets the amplitude and the offset."""
    t = np.arange(round(3.0 / DT) + 1) * DT
    tau = np.maximum(t - ONSET, 0.0)
    v = np.maximum(V0 - 4.0 * tau, 0.0)
    x = 3.0 * k + V0 * np.minimum(t, ONSET) + V0 * tau - 2.0 * tau ** 2
    ft = (1 + k) * 1e4 * np.sin(2 * math.pi * 2.0 * tau) * np.exp(-tau)
    cols = {"time_s": t, "ft_N": ft, "ft_est_N": ft + 200.0,
            "aircraft_x_m": x, "aircraft_x_est_m": x + 0.01 * tau, "tug_x_m": x + 19.0, "tug_x_est_m": x + 19.0,
            "aircraft_speed_mps": v, "aircraft_speed_est_mps": v + 0.05, "tug_speed_mps": v,
            "tug_speed_est_mps": v, "tug_front_slip": 0.05 * np.tanh(tau), "tug_rear_slip": 0.08 * np.tanh(tau),
            "tug_front_slip_target": np.full(t.size, 0.05), "tug_rear_slip_target": np.full(t.size, 0.08),
            "main_slip": 0.1 * np.tanh(tau)}
    return CaseResult("paper-model", condition, method, {"onset_s": ONSET}, cols, [])


@pytest.fixture(scope="module")
def results():
    return {(c, m): _case(c, m, i * len(METHODS) + j)
            for i, c in enumerate(PAPER_CONDITIONS) for j, m in enumerate(METHODS)}


@pytest.fixture
def spy(monkeypatch):
    """Record each figure (size, and each axes' lines) as figures._save receives it."""
    seen = []
    real = figures._save

    def save(fig, path):
        seen.append({"size_in": tuple(fig.get_size_inches()),
                     "axes": [[(ln.get_xdata(), ln.get_ydata(), ln.get_color()) for ln in a.get_lines()]
                              for a in fig.axes]})
        real(fig, path)
    monkeypatch.setattr(figures, "_save", save)
    return seen


def _read_png(path, size_in) -> np.ndarray:
    assert path.is_file() and path.stat().st_size > 0
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mimage.imread(path)
    w, h = size_in
    # Agg's canvas is the figure size times the DPI, truncated to whole pixels: 4.2 in × 130
    # is 546.0000000000001 in floating point, so allow the one pixel of that truncation
    assert abs(img.shape[1] - w * figures.DPI) <= 1 and abs(img.shape[0] - h * figures.DPI) <= 1, img.shape
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    return img[..., :3]


def _has_colour(img: np.ndarray, colour) -> bool:
    """Some pixel within 2/255 per channel of ``colour`` (a line's centre is drawn in
    its exact colour; antialiased edges blend it with the background)."""
    rgb = np.array(mcolors.to_rgb(colour))
    return bool(np.any(np.all(np.abs(img - rgb) <= 2.0 / 255.0, axis=-1)))


def _no_leftovers(folder) -> None:
    assert not [p.name for p in folder.iterdir() if ".tmp" in p.name]
    assert plt.get_fignums() == []                   # every figure was closed


def test_fig8(results, spy, tmp_path):
    path = tmp_path / "fig8.png"
    figures.fig8(results, path)
    (fig,) = spy
    img = _read_png(path, fig["size_in"])
    _no_leftovers(tmp_path)
    c = results[("standard", "opt-fuzzy")].columns
    t = c["time_s"] - ONSET
    (slip, force, speed, dist) = fig["axes"]
    x, y, _ = force[0]
    np.testing.assert_array_equal(x, t)
    np.testing.assert_allclose(y, c["ft_N"] / 1e4, rtol=1e-15)          # the axis says 1e4 N
    np.testing.assert_allclose(force[1][1], c["ft_est_N"] / 1e4, rtol=1e-15)
    np.testing.assert_allclose(speed[0][1], c["aircraft_speed_mps"] * 3.6, rtol=1e-15)   # km/h
    x0 = c["aircraft_x_m"][t >= 0][0]
    np.testing.assert_allclose(dist[0][1], c["aircraft_x_m"] - x0, rtol=1e-15, atol=1e-12)
    assert dist[0][1][t >= 0][0] == 0.0                                   # from the onset position
    np.testing.assert_array_equal(slip[0][1], c["tug_front_slip"])
    np.testing.assert_array_equal(slip[3][1], c["tug_rear_slip_target"])
    for colour in ("k", "tab:orange", "tab:blue", "tab:red"):
        assert _has_colour(img, colour), colour


def test_fig8_of_another_case(results, spy, tmp_path):
    path = tmp_path / "wet.png"
    figures.fig8(results, path, condition="wet", method="avg-pi")
    c = results[("wet", "avg-pi")].columns
    np.testing.assert_allclose(spy[0]["axes"][1][0][1], c["ft_N"] / 1e4, rtol=1e-15)
    _read_png(path, spy[0]["size_in"])


@pytest.mark.parametrize("which", ["fig9", "fig10"])
def test_per_condition_figures(results, spy, tmp_path, which):
    path = tmp_path / f"{which}.png"
    path.write_bytes(b"an older figure")                # replaced, not appended to
    getattr(figures, which)(results, path)
    (fig,) = spy
    img = _read_png(path, fig["size_in"])
    _no_leftovers(tmp_path)
    assert len(fig["axes"]) == len(PAPER_CONDITIONS)          # one panel per condition, in order
    for cond, lines in zip(PAPER_CONDITIONS, fig["axes"]):
        assert len(lines) == len(METHODS)
        for m, (x, y, colour) in zip(METHODS, lines):
            c = results[(cond, m)].columns
            t = c["time_s"] - ONSET
            np.testing.assert_array_equal(x, t)
            if which == "fig9":
                ref = c["ft_N"] / 1e4
            else:                                       # distance from the onset position
                ref = c["aircraft_x_m"] - c["aircraft_x_m"][t >= 0][0]
            # 1e4 scaling or one subtraction: a few ulps of the plotted values
            np.testing.assert_allclose(y, ref, rtol=1e-15, atol=1e-12, err_msg=f"{cond} {m}")
            assert mcolors.same_color(colour, figures.METHOD_STYLE[m][1])
    for m in METHODS:
        assert _has_colour(img, figures.METHOD_STYLE[m][1]), m


def test_a_missing_case_is_a_key_error_and_writes_nothing(results, tmp_path):
    partial = {k: v for k, v in results.items() if k != ("class-c", "opt-fuzzy")}
    with pytest.raises(KeyError):
        figures.fig9(partial, tmp_path / "fig9.png")
    plt.close("all")                                    # the half-drawn figure is not our concern here
    assert list(tmp_path.iterdir()) == []
