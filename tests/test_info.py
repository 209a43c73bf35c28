"""Tests of aeotts_mj/apps/info.py: what ``aeotts info`` reports.

Its docstring promises the degrees of freedom, masses, static loads (closed form and as
the compiled model holds them at rest), and the vertical natural frequencies restricted
to the six vertical coordinates. The numbers are checked against what holds
independently of the code that computes them: the parameter set's masses, the vertical
equilibrium of the whole train and of the aircraft, the clamp's force triangle, issue 2's
0.5 % static-load target. The frequencies themselves are checked against an independent
linear model, and the simulated loads against the lever rule, by tests/test_model.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aeotts_mj.apps import info
from aeotts_mj.engines import model
from aeotts_mj.core import presets
from aeotts_mj.laws import terrain
from aeotts_mj.core.params import G, longitudinal_masses
from aeotts_mj.core.presets import preset
from aeotts_mj.core.result import jsonable

KEYS = {"preset", "degrees_of_freedom", "joints", "masses_kg", "static_loads_N", "static_loads_simulated_N",
        "static_load_error_pct", "puhs_contact_forces_N", "vertical_natural_frequencies_Hz",
        "vertical_mode_dominant_dof", "timestep_s", "control_period_s", "sources"}
LOADS = {"tug_front", "tug_rear", "puhs", "main_gear"}
# Closed-form statics are sums and products of a dozen doubles of order 1e5 N: 1e-12
# relative is round-off with a wide margin, and a lost mass (the smallest is the 60 kg
# main wheel, 1e-3 of the train) would show a million times above it.
ROUND_OFF_REL = 1e-12
STATIC_TARGET_PCT = 0.5        # issue 2: the compiled model at rest within 0.5 % of the closed form


@pytest.fixture(scope="module")
def summary(paper):
    return info.summary(paper)


def test_summary_has_what_the_docstring_promises(summary, paper):
    assert set(summary) == KEYS
    assert summary["joints"] == list(model.JOINTS)
    assert summary["degrees_of_freedom"] == len(model.JOINTS)     # one DOF per (hinge/slide) joint
    assert set(summary["static_loads_N"]) == set(summary["static_loads_simulated_N"]) == LOADS
    assert set(summary["static_load_error_pct"]) == LOADS
    assert summary["timestep_s"] == paper.sim.timestep
    assert summary["control_period_s"] == paper.sim.timestep * paper.sim.control_substeps
    # what `aeotts info --json` writes is valid JSON without NaN
    json.dumps(jsonable(summary), allow_nan=False)


def test_masses_are_the_parameter_set(summary, paper):
    m = summary["masses_kg"]
    m_tug, m_ac = longitudinal_masses(paper)
    assert m["tug"] == m_tug == paper.tug.mass                # the tug's wheels are inside m1
    assert m["aircraft_total"] == m_ac
    assert m_ac == paper.aircraft.mass + paper.gear.nlg_unsprung_mass + paper.gear.mlg_unsprung_mass
    assert m["aircraft_sprung"] == paper.aircraft.mass
    assert (m["nlg_unsprung"], m["mlg_unsprung"]) == (paper.gear.nlg_unsprung_mass, paper.gear.mlg_unsprung_mass)
    # the compiled model carries the same train; mjcf/aircraft.xml's longitudinal carrier
    # body has a 1 g placeholder inertia, so 0.01 kg (1e-7 of the train) separates the two
    # and any real mass counted twice or lost (≥ 60 kg) does not hide in it
    assert m["model_total"] == pytest.approx(m_tug + m_ac, abs=0.01)


def test_static_loads_balance_the_weights(summary, paper):
    m_tug, m_ac = longitudinal_masses(paper)
    s = summary["static_loads_N"]
    # the ground carries the whole train; the nose seat and the main gear carry the aircraft
    assert s["tug_front"] + s["tug_rear"] + s["main_gear"] == pytest.approx((m_tug + m_ac) * G, rel=ROUND_OFF_REL)
    assert s["puhs"] + s["main_gear"] == pytest.approx(m_ac * G, rel=ROUND_OFF_REL)
    assert s["tug_front"] + s["tug_rear"] == pytest.approx(m_tug * G + s["puhs"], rel=ROUND_OFF_REL)


def test_simulated_static_loads_and_their_error(summary):
    closed, sim, err = summary["static_loads_N"], summary["static_loads_simulated_N"], summary["static_load_error_pct"]
    for k in LOADS:
        assert err[k] == pytest.approx(100.0 * (sim[k] - closed[k]) / closed[k], rel=ROUND_OFF_REL, abs=1e-15), k
        assert abs(err[k]) < STATIC_TARGET_PCT, k


def test_puhs_contact_forces_form_the_clamp_triangle(summary, paper):
    """Each baffle pushes along its normal at α from the horizontal with the horizontal
    preload, N_i = P/cos α_i; the baseplate carries what the baffles' vertical parts leave
    of the nose-gear load."""
    pu = paper.puhs
    a1, a2 = math.radians(pu.front_angle), math.radians(pu.rear_angle)
    c = summary["puhs_contact_forces_N"]
    assert c["front_baffle"] == pytest.approx(pu.clamp_preload / math.cos(a1), rel=ROUND_OFF_REL)
    assert c["rear_baffle"] == pytest.approx(pu.clamp_preload / math.cos(a2), rel=ROUND_OFF_REL)
    vertical = c["front_baffle"] * math.sin(a1) + c["rear_baffle"] * math.sin(a2) + c["baseplate"]
    assert vertical == pytest.approx(summary["static_loads_N"]["puhs"], rel=ROUND_OFF_REL)
    # horizontal balance: the two preloads cancel
    assert c["front_baffle"] * math.cos(a1) == pytest.approx(c["rear_baffle"] * math.cos(a2), rel=ROUND_OFF_REL)
    assert c["baseplate"] > 0.0                      # the tyre rests on the plate: the clamp holds it


def test_vertical_modes_are_the_six_vertical_coordinates(summary):
    f = np.array(summary["vertical_natural_frequencies_Hz"])
    dom = summary["vertical_mode_dominant_dof"]
    assert f.size == len(dom) == len(info.VERTICAL_JOINTS) == 6
    assert np.all(np.isfinite(f)) and np.all(f > 0.0)     # a zero would be an unrestrained vertical DOF
    assert np.all(np.diff(f) > 0.0)                        # ascending, and no repeated mode
    assert set(dom) <= set(info.VERTICAL_JOINTS)
    assert set(info.VERTICAL_JOINTS) <= set(model.JOINTS)


def test_flat_profile_spans_the_runway_grid(paper):
    rp = paper.runway
    prof = terrain.flat_profile(paper.runway)
    assert prof.x0 == rp.start_x and prof.dx == rp.resolution
    assert np.all(prof.heights == 0.0)
    # the last node is the runway's far end (the grid divides the length to round-off)
    assert prof.x0 + (prof.heights.size - 1) * prof.dx == pytest.approx(rp.start_x + rp.length, abs=1e-9)


def test_summary_follows_the_parameter_set():
    """Another preset gives its own masses and still meets the static-load target."""
    b737 = preset("b737-800")
    s = info.summary(b737, preset="b737-800")
    assert s["preset"] == "b737-800"
    m_tug, m_ac = longitudinal_masses(b737)
    assert (s["masses_kg"]["tug"], s["masses_kg"]["aircraft_total"]) == (m_tug, m_ac)
    assert m_ac != longitudinal_masses(preset("paper"))[1]
    loads = s["static_loads_N"]
    assert loads["puhs"] + loads["main_gear"] == pytest.approx(m_ac * G, rel=ROUND_OFF_REL)
    assert all(abs(v) < STATIC_TARGET_PCT for v in s["static_load_error_pct"].values())
    # the 737-800's values name their source; the one we could not source says so
    assert set(s["sources"]) == set(presets.SOURCES)
    assert s["sources"]["aircraft.cg_height"].startswith("UNSOURCED")
    assert "D6-58325-7" in s["sources"]["aircraft.mass"]
    assert info.summary(preset("paper"))["sources"] == {}
