"""The surface friction under each wheel (aeotts_mj.laws.surface): patches, edges, the merge."""

from __future__ import annotations

import dataclasses
import math

import pytest

from aeotts_mj.core import params as P
from aeotts_mj.core.presets import preset
from aeotts_mj.laws import surface, tire

V = 40.0 / 3.6
"""The towing speed [m/s] the scales are evaluated at here."""


@pytest.fixture(scope="module")
def paper():
    return preset("paper")


def _horne_film_scale(v, inflation_Pa, h, wet):
    """The wet law written out independently: f_h·(1 − (v/V_P)²), V_P = 9 kn·√(p/psi) (Horne),
    f_h = 1 − r_max·(1 − exp(−h/h_ref))."""
    vp = 9.0 * 1852.0 / 3600.0 * math.sqrt(inflation_Pa / 6894.757)
    fh = 1.0 - wet.max_film_reduction * (1.0 - math.exp(-h / wet.film_reference))
    return fh * max(0.0, 1.0 - (v / vp) ** 2)


def test_no_patch_is_the_condition_surface_exactly(paper):
    # No patch: the very floats of tire.wheel_scales (the runs of the paper's conditions
    # stay byte-identical), wherever the wheels are.
    for wet in (False, True):
        for v in (0.0, 3.0, V):
            got = surface.wheel_scales(paper, wet, v, (1e3, -1e3, 0.0), ())
            assert got == tire.wheel_scales(paper, wet, v)
    assert surface.wheel_scales(paper, False, V, (0.0, 0.0, 0.0)) == (1.0, 1.0, 1.0)


def test_patch_edges_film_and_mu_scale(paper):
    # [10, 20) carries 3 mm of water, [20, 30) a direct scale 0.4: a wheel at the start edge
    # is on the patch, at the end edge on the next one, 1 µm before the start on the dry runway.
    patches = (P.FrictionPatch(10.0, 20.0, film_m=3e-3), P.FrictionPatch(20.0, 30.0, mu_scale=0.4))
    tug_film = _horne_film_scale(V, paper.tug_tire.inflation_pressure, 3e-3, paper.wet)
    main_film = _horne_film_scale(V, paper.main_tire.inflation_pressure, 3e-3, paper.wet)
    # rel 1e-12: the same formula, only the constants' rounding (knot, psi) may differ
    s = surface.wheel_scales(paper, False, V, (10.0, 10.0 - 1e-6, 10.0), patches)
    assert s[0] == pytest.approx(tug_film, rel=1e-6)
    assert s[1] == 1.0
    assert s[2] == pytest.approx(main_film, rel=1e-6)
    assert s[2] != s[0]                           # the main tyre's higher inflation: its own V_P
    assert surface.wheel_scales(paper, False, V, (20.0, 29.999, 30.0), patches) == (0.4, 0.4, 1.0)
    # on a wet base the patch replaces the film (0.4, not 0.4 × the wet scale); off it the base film
    wet_base = tire.wheel_scales(paper, True, V)
    assert surface.wheel_scales(paper, True, V, (25.0, 5.0, 35.0), patches) == (0.4, wet_base[1], wet_base[2])
    # a film patch of the wet condition's own film is the wet condition's scale
    same = (P.FrictionPatch(10.0, 20.0, film_m=paper.wet.film_thickness),)
    assert surface.wheel_scales(paper, False, V, (15.0, 15.0, 15.0), same) == pytest.approx(wet_base, rel=1e-15)
    # a film of 0 is dry (the wet law's h = 0)
    assert surface.wheel_scales(paper, False, V, (15.0,) * 3, (P.FrictionPatch(10.0, 20.0, film_m=0.0),)) \
        == (1.0, 1.0, 1.0)


def test_the_main_wheel_meets_a_patch_later(paper):
    # The train moves forward by s: the tug's front wheel (x = 0.5 + s) enters a patch at 5 m
    # when s = 4.5 m, the rear (−3.5 + s) at 8.5 m and the main wheel (−18 + s) at 23 m.
    patches = (P.FrictionPatch(5.0, 200.0, mu_scale=0.5),)
    entry = []
    for w, x0 in enumerate((0.5, -3.5, -18.0)):
        s = next(k * 0.01 for k in range(5000)
                 if surface.wheel_scales(paper, False, V, tuple(x + k * 0.01 for x in (0.5, -3.5, -18.0)),
                                         patches)[w] == 0.5)
        entry.append(s)
    assert entry == pytest.approx([4.5, 8.5, 23.0], abs=0.011)   # the 1 cm step of the scan


def test_run_patches_merges_the_parameters_and_the_condition(paper):
    dw = P.get_condition("dry-to-wet")
    got = surface.run_patches(paper, dw)
    x_lo, x_hi = paper.runway.x_extent()
    assert got == (P.FrictionPatch(P.DRY_TO_WET_X, x_hi, film_m=paper.wet.film_thickness),)
    # the wet stretch follows the wet group's film and the heightfield's end
    thin = P.set_dotted(paper, "wet.film_thickness", 5e-4)
    assert surface.run_patches(thin, dw, (x_lo, 200.0))[0] == P.FrictionPatch(P.DRY_TO_WET_X, 200.0, film_m=5e-4)
    # a parameter patch before it is kept, sorted by start
    p = P.set_dotted(paper, "runway.friction_patches", [{"start_x_m": 0, "end_x_m": 5, "mu_scale": 0.3}])
    assert [pt.start_x_m for pt in surface.run_patches(p, dw)] == [0.0, P.DRY_TO_WET_X]
    assert surface.run_patches(p, P.get_condition("standard")) == p.runway.friction_patches
    assert surface.run_patches(paper, P.get_condition("wet")) == ()


def test_run_patches_names_an_overlap_and_a_short_runway(paper):
    p = P.set_dotted(paper, "runway.friction_patches", [{"start_x_m": 20, "end_x_m": 30, "mu_scale": 0.3}])
    with pytest.raises(P.ParamError, match=r"^runway.friction_patches\[0\] \[20, 30\] m and condition "
                                           r"patch-wet's patch 0 \[3, 27\] m overlap$"):
        surface.run_patches(p, P.get_condition("patch-wet"))
    # a heightfield (a runway file) that ends before the condition's patch does
    with pytest.raises(P.ParamError, match=r"patch 0 \[3, 27\] m lies outside runway\.bin, which covers "
                                           r"x = \[-60, 25\] m"):
        surface.run_patches(paper, P.get_condition("patch-wet"), (-60.0, 25.0), "runway.bin")
    with pytest.raises(P.ParamError, match=r"wet from x = 14.5 m on, beyond the end"):
        surface.run_patches(paper, P.get_condition("dry-to-wet"), (-60.0, 10.0))


def test_patch_wet_film_constant_is_its_documented_scale(paper):
    # PATCH_WET_FILM's docstring: 0.60 (tug) and 0.61 (main) at 40 km/h, 0.72 / 0.73 at 1 mm
    w = dataclasses.replace(paper.wet, film_thickness=P.PATCH_WET_FILM)
    assert float(tire.surface_scale(V, paper.tug_tire, w)) == pytest.approx(0.60, abs=0.005)
    assert float(tire.surface_scale(V, paper.main_tire, w)) == pytest.approx(0.61, abs=0.005)
    assert tire.wheel_scales(paper, True, V) == pytest.approx((0.72, 0.72, 0.73), abs=0.005)
