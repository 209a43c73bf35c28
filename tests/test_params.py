"""Parameter sets: the paper preset is Tables 1-2; validation names the bad field."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest

from aeotts_mj.core import params as P
from aeotts_mj.core.presets import load_params, preset

# Table 1 and Table 2 of Qi et al. 2025, typed here independently of params.py.
TABLE_1 = {
    "tug.mass": 1.3e4, "tug.pitch_inertia": 5.4e4, "aircraft.mass": 6.0e4, "aircraft.pitch_inertia": 4.7e6,
    "gear.nlg_unsprung_mass": 400, "gear.mlg_unsprung_mass": 2000,
    "tug.front_tire_stiffness": 4e6, "tug.front_tire_damping": 1200, "tug.rear_tire_stiffness": 5e6,
    "tug.rear_tire_damping": 1200, "puhs.contact_stiffness": 2e6, "puhs.contact_damping": 900,
    "gear.main_tire_stiffness": 1e7, "gear.main_tire_damping": 4000, "gear.nlg_stiffness": 2e5,
    "gear.nlg_damping": 1e4, "gear.mlg_stiffness": 1e6, "gear.mlg_damping": 4e4,
    "tug.cg_height": 0.5, "aircraft.nose_lift_height": 0.1, "aircraft.cg_height": 10,
    "tug.cg_to_front_axle": 0.5, "tug.cg_to_rear_axle": 3.5, "tug.cg_to_nose_wheel": 2,
    "tug.nose_wheel_to_rear_axle": 1.5, "aircraft.cg_to_nose_wheel": 15, "aircraft.cg_to_main_wheel": 1,
    "tug.wheel_radius": 0.39, "tug.wheel_inertia": 7.8, "gear.main_wheel_radius": 0.56,
    "gear.main_wheel_inertia": 9.2,
}
TABLE_2 = {"sigma0": 138, "sigma2": 0.001, "mu_c": 0.456, "mu_s": 1.4, "v_s": 5, "psi": 0.5}


def _get(p, dotted):
    group, name = dotted.split(".")
    return getattr(getattr(p, group), name)


@pytest.mark.parametrize("name,value", sorted(TABLE_1.items()))
def test_paper_preset_is_table_1(paper, name, value):
    assert _get(paper, name) == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("name,value", sorted(TABLE_2.items()))
def test_paper_tug_tire_is_table_2(paper, name, value):
    assert getattr(paper.tug_tire, name) == pytest.approx(value, rel=1e-12)


def test_every_field_is_documented(paper):
    for row in P.describe(paper):
        assert row["unit"], row["name"]
        assert len(row["source"]) > 3, row["name"]


@pytest.mark.parametrize("value", [-1.0, 0.0, math.nan, math.inf])
def test_bad_mass_is_named(paper, value):
    with pytest.raises(P.ParamError, match=r"^tug\.mass "):
        P.set_dotted(paper, "tug.mass", value)


def test_angle_out_of_range(paper):
    with pytest.raises(P.ParamError, match=r"puhs\.front_angle"):
        P.set_dotted(paper, "puhs.front_angle", 95.0)


def test_rough_under_is_a_choice(paper):
    assert P.set_dotted(paper, "runway.rough_under", "tug").runway.rough_under == "tug"
    with pytest.raises(P.ParamError, match=r"^runway\.rough_under must be one of both, tug, aircraft, got 'nose'"):
        P.set_dotted(paper, "runway.rough_under", "nose")


def test_geometry_must_be_consistent(paper):
    with pytest.raises(P.ParamError, match=r"nose_wheel_to_rear_axle"):
        P.set_dotted(paper, "tug.cg_to_nose_wheel", 2.5)


def test_unknown_names(paper):
    with pytest.raises(P.ParamError, match=r"unknown parameter group 'tugg'"):
        P.apply_overrides(paper, {"tugg": {"mass": 1.0}})
    with pytest.raises(P.ParamError, match=r"unknown parameter tug\.mas\b"):
        P.apply_overrides(paper, {"tug": {"mas": 1.0}})
    with pytest.raises(P.ParamError, match=r"unknown preset"):
        preset("boeing")
    with pytest.raises(P.ParamError, match=r"unknown condition"):
        P.get_condition("icy")


def test_toml_loading(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[tug]\nmass = 14000\n[sim]\ncontrol_substeps = 5\n")
    p = load_params(f)
    assert p.tug.mass == 14000.0 and isinstance(p.tug.mass, float)
    assert p.sim.control_substeps == 5
    f.write_text("[tug\nmass = 1")
    with pytest.raises(P.ParamError, match=r"malformed TOML"):
        load_params(f)
    with pytest.raises(P.ParamError, match=r"not found"):
        load_params(tmp_path / "missing.toml")
    f.write_text("[sim]\ncontrol_substeps = 2.5\n")
    with pytest.raises(P.ParamError, match=r"sim\.control_substeps must be an integer"):
        load_params(f)


def test_longitudinal_masses(paper):
    m1, m2 = P.longitudinal_masses(paper)
    assert m1 == 13000.0 and m2 == 60000.0 + 400.0 + 2000.0


def test_rates_are_consistent(paper):
    with pytest.raises(P.ParamError, match=r"estimator\.rate must be at least 100"):
        P.set_dotted(paper, "estimator.rate", 50.0)
    with pytest.raises(P.ParamError, match=r"must divide the control rate"):
        P.apply_overrides(paper, {"sim": {"timestep": 0.02}})
    assert P.set_dotted(paper, "estimator.rate", 50.0 * 2).estimator.rate == 100.0


# The controllers' tuning constants as they were module constants of control.py (before they
# became ControlParams fields), typed here once as the reference.
CONTROL_CONSTANTS = {
    "ft_correction_gain": 0.0, "adhesion_margin": 0.95, "slip_speed_floor": 1.5,
    "slip_control_min_speed": 3.0, "slip_filter_tau": 0.02, "ft_integral_gain": 3.0,
    "ft_integral_limit": 3.0e4, "ft_rate_gain": 0.15, "ft_rate_filter": 0.02, "fuzzy_kd_td": 0.125,
    "fuzzy_load_schedule": True, "fuzzy_load_scale_max": 2.0, "fuzzy_e_max": 0.05, "fuzzy_ec_max": 2.0,
    "fuzzy_qp": 0.15, "fuzzy_qi": 0.15, "fuzzy_qd": 0.15, "friction_probe_share": 0.0,
    "friction_probe_min_speed": 6.0, "friction_probe_load_window": 0.4,
}


@pytest.mark.parametrize("preset_name", P.PRESETS)
def test_control_preset_equals_the_former_constants(preset_name):
    c = preset(preset_name).control
    assert {f: getattr(c, f) for f in CONTROL_CONSTANTS} == CONTROL_CONSTANTS     # exact, not approx
    assert type(c.fuzzy_load_schedule) is bool
    # the one field that is not a tuning constant: the switch of the whole Ft feedback,
    # off only in the paper-model preset (the paper's methods as published)
    assert {f.name for f in dataclasses.fields(c)} == set(CONTROL_CONSTANTS) | {"ft_correction"}
    assert c.ft_correction is (preset_name != "paper-model")


@pytest.mark.parametrize("name,value,match", [
    ("adhesion_margin", 0.0, r"in \(0, 1\]"),
    ("adhesion_margin", 1.05, r"in \(0, 1\]"),
    ("slip_speed_floor", 0.0, "positive"),
    ("slip_control_min_speed", -3.0, "positive"),
    ("slip_speed_floor", 3.0, "must be below control.slip_control_min_speed"),
    ("slip_filter_tau", -0.01, "non-negative"),
    ("ft_integral_gain", -1.0, "non-negative"),
    ("ft_integral_limit", 0.0, "positive"),
    ("ft_rate_gain", math.nan, "finite"),
    ("ft_rate_filter", 0.0, "positive"),
    ("ft_correction_gain", -0.5, "non-negative"),
    ("fuzzy_kd_td", -0.125, "non-negative"),
    ("fuzzy_load_schedule", 1, "true or false"),
    ("fuzzy_load_scale_max", 0.5, "at least 1"),
    ("fuzzy_e_max", 0.0, "positive"),
    ("fuzzy_ec_max", math.inf, "finite"),
    ("fuzzy_qp", 0.5, "at most 3/8"),
    ("fuzzy_qi", -0.1, "non-negative"),
    ("fuzzy_qd", 0.4, "at most 3/8"),
])
def test_bad_control_field_is_named(tmp_path, paper, name, value, match):
    with pytest.raises(P.ParamError, match=rf"^control\.{name} .*{match}") as exc:
        P.set_dotted(paper, f"control.{name}", value)
    assert "\n" not in str(exc.value)
    # the same through a TOML file, as the CLI loads it
    if isinstance(value, bool) or not math.isfinite(value):
        return
    f = tmp_path / "bad.toml"
    f.write_text(f"[control]\n{name} = {value!r}\n")
    with pytest.raises(P.ParamError, match=rf"^control\.{name} "):
        load_params(f)


def test_control_limits_accepted(paper):
    p = P.apply_overrides(paper, {"control": {"adhesion_margin": 1, "fuzzy_qp": 0.375, "fuzzy_load_scale_max": 1,
                                              "slip_filter_tau": 0, "fuzzy_load_schedule": False}})
    assert p.control.adhesion_margin == 1.0 and isinstance(p.control.adhesion_margin, float)
    assert p.control.fuzzy_qp == P.FUZZY_Q_MAX and p.control.fuzzy_load_schedule is False


def test_fuzzy_q_bound_is_the_surface_span():
    from aeotts_mj.control import fuzzy
    span = max(abs(v) for v in fuzzy.SET_CENTROIDS.values())      # the outputs span ±8/3
    assert span * P.FUZZY_Q_MAX == pytest.approx(1.0, rel=1e-15)


# ------------------------------------------------------------- plausible ranges (issue 16)
def _numeric_fields():
    paper = P.Params()
    for group in dataclasses.fields(paper):
        for f in dataclasses.fields(getattr(paper, group.name)):
            check = f.metadata["check"]
            if check not in ("bool", "patches") and not check.startswith("choice:"):
                yield group.name, f


@pytest.mark.parametrize("group,f", list(_numeric_fields()), ids=lambda x: getattr(x, "name", x))
def test_every_numeric_field_has_bounds_holding_every_preset(group, f):
    """Every numeric field names a finite plausible range, and every shipped preset lies
    inside it (the bounds must never refuse a set the project itself runs)."""
    lo, hi = f.metadata["bounds"]
    assert math.isfinite(lo) and math.isfinite(hi) and lo < hi
    assert hi < 1e300  # a bound of 'anything' would let 1e308 through to the model
    for name in P.PRESETS:
        v = getattr(getattr(preset(name), group), f.name)
        assert lo <= v <= hi, (name, f"{group}.{f.name}", v)


@pytest.mark.parametrize("name", ["tug.mass", "gear.nlg_stiffness", "brakes.tug_pressure_max",
                                  "runway.start_x", "sim.brake_onset"])
def test_huge_finite_values_are_refused_at_load(paper, name):
    """1e308 is finite, so the old 'finite and positive' rule let it through to overflow in
    the model; the bound refuses it in one line naming the field and its range."""
    with pytest.raises(P.ParamError, match="^" + re.escape(name) + r" = 1e\+308 .*plausible range") as e:
        P.set_dotted(paper, name, 1e308)
    assert "\n" not in str(e.value)


def test_bounds_are_inclusive_and_named_by_unit(paper):
    # the unit table's upper bound itself is accepted; just above it is not
    assert P.set_dotted(paper, "tug.mass", 1.0e6).tug.mass == 1.0e6
    with pytest.raises(P.ParamError, match=r"tug\.mass = 1\.1e\+06 kg .*\[0, 1e\+06\] kg"):
        P.set_dotted(paper, "tug.mass", 1.1e6)


# ---------------------------------------------------------------- --set (issue 16)
def test_set_items_are_toml_values():
    assert P.parse_set(["tug.mass=1.5e4", "control.ft_correction=false", "runway.rough_under=tug",
                        'runway.rough_under="aircraft"', "sim.control_substeps = 5"]) == {
        "tug": {"mass": 1.5e4}, "control": {"ft_correction": False},
        "runway": {"rough_under": "aircraft"}, "sim": {"control_substeps": 5}}


@pytest.mark.parametrize("item,match", [
    ("tug.mass", r"expected group\.field=value"),
    ("mass=3", r"expected group\.field=value"),
    ("tug.mass=", r"expected group\.field=value"),
    ("tugg.mass=3", r"unknown parameter group 'tugg'"),
    ("tug.weight=3", r"unknown parameter tug\.weight"),
    ("tug.mass=heavy", r"tug\.mass must be a number"),
    ("control.ft_correction=1", r"control\.ft_correction must be true or false"),
    ("sim.control_substeps=2.5", r"sim\.control_substeps must be an integer"),
    ("tug.mass=1e308", r"plausible range"),
])
def test_bad_set_items_are_one_line(item, match):
    with pytest.raises(P.ParamError, match=match) as e:
        load_params(None, "paper", sets=[item])
    assert "\n" not in str(e.value)


def test_set_applies_after_the_file(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[tug]\nmass = 1.4e4\npitch_inertia = 6e4\n")
    p = load_params(f, "paper", sets=["tug.mass=1.5e4"])
    assert (p.tug.mass, p.tug.pitch_inertia) == (1.5e4, 6e4)


def test_runway_class_in_a_file_says_where_the_class_comes_from(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[runway]\nclass = "D"\n')
    with pytest.raises(P.ParamError, match=r"runway\.class is not a parameter.*--runway"):
        load_params(f)


def test_digest_is_of_the_resolved_set(paper):
    """Two routes to the same values (a --set of the default value) give the same digest;
    one changed field, or another preset, or another sensing model, changes it."""
    d0 = P.digest(preset("paper"))
    assert P.digest(paper) != d0            # the fixture is the preset under the oracle
    assert len(d0) == 64
    assert P.digest(load_params(None, "paper", sets=["tug.mass=1.3e4"])) == d0
    assert P.digest(load_params(None, "paper", sets=["tug.mass=1.31e4"])) != d0
    assert P.digest(preset("paper-model")) != d0


# ------------------------------------------------------------ friction patches
PATCHES_TOML = """
[[runway.friction_patches]]
start_x_m = 10
end_x_m = 20.5
film_m = 3e-3

[[runway.friction_patches]]
start_x_m = 20.5
end_x_m = 30
mu_scale = 0.5
"""


def test_friction_patches_from_a_toml_array_of_tables_and_from_set(tmp_path, paper):
    # The two TOML forms give the same patches (an integer x is a float), in the order given.
    f = tmp_path / "p.toml"
    f.write_text(PATCHES_TOML)
    a = P.apply_overrides(paper, P.read_toml(f, "parameter file"), origin=str(f))
    b = P.apply_overrides(paper, P.parse_set([
        "runway.friction_patches=[{start_x_m = 10, end_x_m = 20.5, film_m = 3e-3}, "
        "{start_x_m = 20.5, end_x_m = 30, mu_scale = 0.5}]"]), origin="--set")
    want = (P.FrictionPatch(10.0, 20.5, film_m=3e-3), P.FrictionPatch(20.5, 30.0, mu_scale=0.5))
    assert a.runway.friction_patches == b.runway.friction_patches == want
    # as_dict writes them back as the tables read (no None keys): applying it again is the same set
    tables = P.as_dict(a)["runway"]["friction_patches"]
    assert tables == [{"start_x_m": 10.0, "end_x_m": 20.5, "film_m": 3e-3},
                      {"start_x_m": 20.5, "end_x_m": 30.0, "mu_scale": 0.5}]
    assert P.apply_overrides(paper, {"runway": {"friction_patches": tables}}) == a
    assert {r["name"]: r["value"] for r in P.describe(a)}["runway.friction_patches"] == tables


def test_digest_changes_with_the_patches_and_not_without(paper):
    # An empty patch list is the set without the field (as_dict leaves it out: a set keeps
    # the digest it had before patches existed); any patch changes it, and so does moving
    # one by a centimetre.
    assert P.digest(P.set_dotted(paper, "runway.friction_patches", [])) == P.digest(paper)
    one = P.set_dotted(paper, "runway.friction_patches", [{"start_x_m": 10, "end_x_m": 20, "mu_scale": 0.5}])
    moved = P.set_dotted(paper, "runway.friction_patches", [{"start_x_m": 10.01, "end_x_m": 20, "mu_scale": 0.5}])
    assert len({P.digest(paper), P.digest(one), P.digest(moved)}) == 3


@pytest.mark.parametrize("patches,match", [
    ([{"start_x_m": 20, "end_x_m": 10, "mu_scale": 0.5}], r"friction_patches\[0\]: end_x_m \(10 m\) must be above"),
    ([{"start_x_m": 10, "end_x_m": 10, "mu_scale": 0.5}], r"must be above start_x_m"),
    ([{"start_x_m": 300, "end_x_m": 400, "mu_scale": 0.5}], r"\[300, 400\] m lies outside the runway .* \[-60, 340\] m"),
    ([{"start_x_m": -70, "end_x_m": 0, "mu_scale": 0.5}], r"lies outside the runway"),
    ([{"start_x_m": 10, "end_x_m": 20, "mu_scale": -0.1}], r"\[0\]\.mu_scale must be non-negative"),
    ([{"start_x_m": 10, "end_x_m": 20, "mu_scale": math.nan}], r"\[0\]\.mu_scale must be finite"),
    ([{"start_x_m": 10, "end_x_m": 20, "mu_scale": math.inf}], r"\[0\]\.mu_scale must be finite"),
    ([{"start_x_m": 10, "end_x_m": 20, "film_m": -1e-3}], r"\[0\]\.film_m must be non-negative"),
    ([{"start_x_m": 10, "end_x_m": 20, "film_m": math.nan}], r"\[0\]\.film_m must be finite"),
    ([{"start_x_m": 10, "end_x_m": 20, "film_m": 3.0}], r"film_m = 3 m is outside its plausible range"),
    ([{"start_x_m": 10, "end_x_m": 20}], r"exactly one of film_m .* got neither"),
    ([{"start_x_m": 10, "end_x_m": 20, "film_m": 1e-3, "mu_scale": 0.5}], r"exactly one of film_m .* got both"),
    ([{"start_x_m": 10, "end_x_m": 20, "mu_scale": 0.5}, {"start_x_m": 0, "end_x_m": 5, "mu_scale": 1},
      {"start_x_m": 19, "end_x_m": 25, "film_m": 1e-3}],
     r"friction_patches\[0\] \[10, 20\] m and runway.friction_patches\[2\] \[19, 25\] m overlap"),
    ([{"start_x_m": 10, "end_x_m": 20, "mu": 0.5}], r"unknown key 'mu'"),
    ([{"end_x_m": 20, "mu_scale": 0.5}], r"needs start_x_m"),
    (3, r"must be a list of tables"),
    ([1.0], r"\[0\] must be a table"),
])
def test_bad_friction_patches_are_one_line(paper, patches, match):
    with pytest.raises(P.ParamError, match=match) as e:
        P.set_dotted(paper, "runway.friction_patches", patches)
    assert "\n" not in str(e.value)


def test_patch_extent_follows_the_runway_parameters(paper):
    # The extent is the heightfield's (start_x .. start_x + length): a patch that fits a
    # longer runway is refused when the runway is shortened under it.
    p = P.set_dotted(paper, "runway.friction_patches", [{"start_x_m": 300, "end_x_m": 340, "mu_scale": 0.5}])
    with pytest.raises(P.ParamError, match="lies outside the runway"):
        P.set_dotted(p, "runway.length", 350.0)
    assert P.set_dotted(p, "runway.length", 400.0).runway.x_extent() == (-60.0, 340.0)


def test_conditions_keep_the_paper_three_apart():
    # The study iterates over the paper's three (§4); --condition takes all five.
    assert P.PAPER_CONDITIONS == ("standard", "wet", "class-c")
    assert set(P.CONDITIONS) == set(P.PAPER_CONDITIONS) | {"patch-wet", "dry-to-wet"}
    for name in P.PAPER_CONDITIONS:
        c = P.get_condition(name)
        assert c.patches == () and c.wet_from_x is None
    pw, dw = P.get_condition("patch-wet"), P.get_condition("dry-to-wet")
    assert not pw.wet and not dw.wet and pw.runway_class == dw.runway_class == "A"
    assert pw.patches == (P.FrictionPatch(P.PATCH_WET_START_X, P.PATCH_WET_END_X, film_m=P.PATCH_WET_FILM),)
    assert dw.wet_from_x == P.DRY_TO_WET_X
    assert pw.has_water and dw.has_water and P.get_condition("wet").has_water
    assert not P.get_condition("standard").has_water
