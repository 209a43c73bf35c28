"""The study (aeotts reproduce): its outputs, and the paper's claims checked on the results.

The whole study runs once per test session, from the command line (``study_run`` in
tests/conftest.py: 72 short cases, 72 seed-spread cases, 30 cases of the class-C
attribution, 90 of the brake-lag requirement, 100 of the estimator-requirement grid and 302
of the section on the oracle).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aeotts_mj.apps import study
from aeotts_mj.core.presets import preset


@pytest.fixture(scope="module")
def summary(study_run):
    """The session's one study run (tests/conftest.py), as its results.json has it."""
    return dict(study_run.summary, _out=study_run.out)


def _claims(summary, variant):
    return {(c["condition"], c["claim"]): c for c in summary["variants"][variant]["claims"]}


def test_outputs_are_complete(summary):
    out = summary["_out"]
    for name in ("results.json", "results.csv", "report.md", "fig8_standard.png", "fig9_nlg_force.png",
                 "fig10_distance.png"):
        assert (out / name).stat().st_size > 0, name
    rec = sorted((out / "recordings" / study.HEADLINE).glob("*.rrd"))
    assert len(rec) == len(study.CASES)
    assert len(list((out / "cases").rglob("*.csv"))) == len(study.CASES) * len(study.VARIANTS)
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["cases"]) == len(study.CASES) * len(study.VARIANTS)
    assert not list(out.parent.glob("*.partial*"))   # the partial folder (the claim) was renamed away
    assert not (out / "CLAIM_PID").exists()           # and the claimant's PID file removed
    report = (out / "report.md").read_text()
    assert "Table 3" in report and "Table 4" in report and "b737-800" in report


def test_never_overwrites(summary, paper):
    with pytest.raises(study.StudyError, match="exists"):
        study.reproduce(paper, summary["_out"], progress=False)
    assert study.free_folder(summary["_out"]) != summary["_out"]


@pytest.mark.parametrize("condition", ["standard", "wet", "class-c"])
def test_opt_fuzzy_has_the_lowest_nlg_force(summary, condition):
    c = _claims(summary, study.HEADLINE)
    assert c[(condition, "opt-fuzzy has the lowest peak NLG force")]["holds"]
    assert c[(condition, "opt-fuzzy has the lowest RMS NLG force")]["holds"]


@pytest.mark.parametrize("condition", ["standard", "wet"])
def test_peak_reduction_as_published(summary, condition):
    """Issue 7: at least 50 % below the worse of the other two methods (paper: 53-69 %)."""
    c = _claims(summary, study.HEADLINE)[(condition, "peak reduced by at least 50 % against the worse other "
                                                     "method (paper: 53-69 %)")]
    assert c["holds"], c


@pytest.mark.parametrize("condition", ["standard", "wet"])
def test_peak_reduction_with_ft_feedback(summary, condition):
    c = _claims(summary, "paper-model+ft-feedback")[(condition, "peak reduced by at least 50 % against the worse "
                                                                "other method (paper: 53-69 %)")]
    assert c["holds"], c


# ------------------------------------------------------- over seeds 1-5
def _spread(summary, variant, condition):
    return summary["seed_spread"][variant][condition]


@pytest.mark.parametrize("variant", study.SPREAD_VARIANTS)
@pytest.mark.parametrize("condition", ["standard", "wet", "class-c"])
def test_opt_fuzzy_lowest_for_every_seed(summary, variant, condition):
    """Measured: the lowest peak on 5 of 5 seeds in every condition and both variants; the
    lowest RMS on 5 of 5 except as published on class C, 4 of 5 (seed 4: 1.5 against
    1.4 × 1e4 N, the rough runway's ringing)."""
    r = _spread(summary, variant, condition)
    assert all(r["opt_lowest_peak"]), r
    need = len(r["seeds"]) - (1 if (variant, condition) == ("paper-model", "class-c") else 0)
    assert sum(r["opt_lowest_rms"]) >= need, r


@pytest.mark.parametrize("variant, condition", [("paper-model", "standard"), ("paper-model", "wet"),
                                                ("paper-model+ft-feedback", "standard"),
                                                ("paper-model+ft-feedback", "wet")])
def test_median_reduction_at_least_half(summary, variant, condition):
    """Issue 7's 50 %, on the median of five runways and noise sequences. Measured medians:
    54, 60 % (as published, standard and wet), 70, 78 % (with the Ft feedback)."""
    assert _spread(summary, variant, condition)["reduction_median_pct"] >= 50.0


CLASS_C_MEDIAN_AT_50MS = (10.0, 40.0)
"""The band [%] the class-C median reduction (as published, 50 ms brake lag, seeds 1-5)
is asserted in: measured 22 % (24, 47, 16, 7, 22). Fifteen points either side of the
median of five spread seeds (7-47 %): it fails if the class-C result moves to the 50 %
claim or collapses, not on one seed's change."""


def test_class_c_median_reduction_at_the_chosen_brake_lag(summary):
    """The measured finding on class C (the owner's decision of 2026-12-17: test it as
    measured, keep the 50 ms lag): the median reduction as published is 22 %, far short of
    the paper's 53 %; with the Ft feedback 31 % (49, 31, 17, 38, 19)."""
    r = _spread(summary, "paper-model", "class-c")["reduction_median_pct"]
    lo, hi = CLASS_C_MEDIAN_AT_50MS
    assert lo <= r <= hi, r
    assert _spread(summary, "paper-model+ft-feedback", "class-c")["reduction_median_pct"] < 50.0


def test_class_c_reduction_is_still_positive(summary):
    """What does hold on class C for every seed: opt-fuzzy below the worse other method
    (measured at least 7 % as published and 17 % with the Ft feedback)."""
    for variant in study.SPREAD_VARIANTS:
        assert min(_spread(summary, variant, "class-c")["reduction_pct"]) > 0.0, variant


# ------------------------------------------------- class C: whose ride
def _attr(summary, who):
    return next(r for r in summary["class_c_attribution"]["rows"] if r["rough_under"] == who)


def test_attribution_both_is_the_seed_spread(summary):
    """Its row "both" is the seed spread's class-C headline: the same reductions exactly."""
    assert _attr(summary, "both")["reduction_pct"] == _spread(summary, study.HEADLINE, "class-c")["reduction_pct"]


def test_class_c_force_is_the_tugs_ride(summary):
    """opt-fuzzy's class-C peak, on the mean of seeds 1-5 (a median of five moves by a
    fifth with one seed): with the roughness under the tug only it stays at least 85 % of the
    one under both (measured 91 %: 63.8 against 70.3 kN); under the aircraft only, the tug on
    a level runway, it is at most 60 % of it (measured 29 %) and within 30 % of the standard
    condition's (class A under both; measured -11 %; single seeds there range 13-37 kN)."""
    both, tug, ac = (_attr(summary, w)["opt_peak_mean_N"] for w in ("both", "tug", "aircraft"))
    std = summary["class_c_attribution"]["standard_opt_peak_mean_N"]
    assert tug >= 0.85 * both, (tug, both)
    assert ac <= 0.6 * both, (ac, both)
    assert abs(ac / std - 1.0) <= 0.30, (ac, std)


def test_tug_on_a_level_runway_never_hops(summary):
    """The rear wheel's 30-67 % airborne on class C is the runway under the tug: on a level
    runway it stays on the ground through every braking stop (measured 0 % on all seeds)."""
    assert _attr(summary, "aircraft")["opt_tug_rear_airborne_pct"] == [0.0] * len(study.SPREAD_SEEDS)


def test_class_c_target_holds_with_the_tug_on_a_level_runway(summary):
    """Issue 7's 50 % on class C, as published, once the tug's ride is taken off the runway
    (median of seeds 1-5, measured 56 %): what misses it is the tug's ride."""
    assert _attr(summary, "aircraft")["reduction_median_pct"] >= 100.0 * study.PEAK_REDUCTION_TARGET


# ------------------------------------------------- what the 50 % takes of the brake
def _lag_rows(summary):
    return summary["brake_lag_requirement"]["rows"]


def test_brake_lag_chosen_row_is_the_seed_spread(summary, paper):
    """The row of the chosen lag is the seed spread's headline: the same reductions exactly."""
    row = next(r for r in _lag_rows(summary) if r["chosen"])
    assert row["tug_time_constant_s"] == paper.brakes.tug_time_constant
    for cond in ("standard", "wet", "class-c"):
        assert row["conditions"][cond]["reduction_pct"] == _spread(summary, study.HEADLINE, cond)["reduction_pct"]


def test_faster_brake_helps_the_dry_and_wet_stops_not_class_c(summary):
    """The measured finding of the brake-lag requirement (each lag with its own ZN gains,
    medians over seeds 1-5): a faster brake raises the standard and wet medians (54 → 67 →
    69 % and 60 → 68 → 70 % at 50, 30, 20 ms; asserted: each faster lag at least 5 points
    above the chosen one), while class C stays short of the 50 % at every lag (22, 30, 23
    %; asserted below 45 %, the target less the 5 points the seed medians move by): the
    claim that the 50 % holds with a lag of at most 30 ms, measured before the start at the
    runway's equilibrium, does not hold any more, and no lag of the table meets it in
    every condition."""
    rows = _lag_rows(summary)
    chosen = next(r for r in rows if r["chosen"])["conditions"]
    for r in rows:
        if not r["chosen"]:
            for cond in ("standard", "wet"):
                assert r["conditions"][cond]["reduction_median_pct"] >= chosen[cond]["reduction_median_pct"] + 5.0, \
                    (r["tug_time_constant_s"], cond)
    for r in rows:
        assert r["conditions"]["class-c"]["reduction_median_pct"] < 45.0, r["tug_time_constant_s"]
    assert summary["brake_lag_requirement"]["largest_lag_meeting_target_s"] is None


def test_brake_lag_table_in_the_report(summary):
    lines = (summary["_out"] / "report.md").read_text().splitlines()
    i = lines.index("## What issue 7's 50 % takes of the tug's brake")
    rows = [ln for ln in lines[i:i + 12] if ln.startswith("| ") and " ms" in ln.split("|")[1]]
    assert len(rows) == 1 + len(study.BRAKE_LAGS)


@pytest.mark.parametrize("condition", ["standard", "class-c"])
def test_estimator_target_every_seed(summary, condition):
    """The estimator target of 2.7 % by both measures (the decision of 2026-12-17) on each of
    the five seeds, for the headline (measured worst: standard 1.7 and 2.2 %, class C 1.2 and
    1.1 %)."""
    r = _spread(summary, study.HEADLINE, condition)
    for key in study.ESTIMATOR_MEASURES:
        assert max(r[key]) <= study.PAPER_EST_ERROR_PCT, (key, r[key])


def test_estimator_target_missed_wet_by_the_sensor_noise(summary, paper):
    """Where the target is missed, the cause, measured: in the wet condition one seed of the
    headline reads 3.6 % (seed 1, extrema of a few kN); with a third of the chosen sensor
    noise every seed meets it (the requirement grid: worst 1.2 %), so the chosen sensors'
    noise, not the estimator's model, is what misses it."""
    r = _spread(summary, study.HEADLINE, "wet")
    worst = max(max(r[k]) for k in study.ESTIMATOR_MEASURES)
    assert worst > study.PAPER_EST_ERROR_PCT
    assert _req(summary, study.HEADLINE, paper.estimator.rate, 0.3)["max_pct"] <= study.PAPER_EST_ERROR_PCT


# ------------------------------------------- what the estimator's 2.7 % takes
def _req(summary, variant, rate, scale):
    return next(r for r in summary["estimator_requirement"]["rows"]
                if (r["variant"], r["rate_hz"], r["noise_scale"]) == (variant, rate, scale))


def test_requirement_default_variant_is_the_default_preset(paper):
    """The grid's second variant stands for ``aeotts run``'s default: it must be that preset."""
    from aeotts_mj.core.params import apply_overrides
    v = {v.name: v for v in study.VARIANTS}[study.REQUIREMENT_VARIANTS[1]]
    assert apply_overrides(paper, v.overrides) == paper


def test_requirement_grid_at_the_chosen_sensors_is_the_seed_spread(summary, paper):
    """Its cell at the base rate and the chosen noise is the seed spread's configuration, so
    it must give the seed spread's numbers exactly (same inputs, same seeds)."""
    row = _req(summary, study.HEADLINE, paper.estimator.rate, 1.0)
    for key in study.ESTIMATOR_MEASURES:
        assert row[key] == _spread(summary, study.HEADLINE, study.REQUIREMENT_CONDITION)[key], key


@pytest.mark.parametrize("variant", study.REQUIREMENT_VARIANTS)
def test_requirement_grid_separates_noise_and_step(summary, paper, variant):
    """The estimator's error at the extrema (the worse of its two measures, wet) has a
    sensor-noise part and a step part: at either rate the noise-free worst seed is below the
    one at the chosen noise, and without noise the median seed at the doubled rate is below
    the base rate's (first order in the step, tests/test_estimator.py). Measured worst seeds
    (%), noise-free / chosen noise: paper-model 1.4 / 3.6 at 100 Hz, 0.6 / 1.9 at 200 Hz;
    consistent 0.7 / 4.4 and 0.5 / 5.7; noise-free medians 0.8 against 0.3 % (paper-model)
    and 0.4 against 0.2 % (consistent). Each comparison has a margin of at least 2 ×. The
    step part is compared on the median: each rate has its own ZN gains, so the runs differ
    in their trajectories too, and one seed's worst extremum moves with them."""
    r1, r2 = (paper.estimator.rate * f for f in study.REQUIREMENT_RATE_FACTORS)
    for rate in (r1, r2):
        assert _req(summary, variant, rate, 0.0)["max_pct"] < _req(summary, variant, rate, 1.0)["max_pct"], rate
    med = [float(np.median(_req(summary, variant, r, 0.0)["worst_of_measures_pct"])) for r in (r1, r2)]
    assert med[1] < med[0], med


def test_requirement_table_in_the_report(summary, paper):
    """One row per variant and rate, each with a cell per noise scale."""
    lines = (summary["_out"] / "report.md").read_text().splitlines()
    assert "## What the estimator's 2.7 % takes: estimator rate and sensor noise" in lines
    for v in study.REQUIREMENT_VARIANTS:
        for f in study.REQUIREMENT_RATE_FACTORS:
            row = [ln for ln in lines if ln.startswith(f"| {v} | {paper.estimator.rate * f:g} Hz | ")]
            assert len(row) == 1 and row[0].count("|") == len(study.REQUIREMENT_NOISE_SCALES) + 3, (v, f, row)


def test_braking_distances_within_ten_percent_and_wet_longer(summary):
    c = _claims(summary, study.HEADLINE)
    for cond in ("standard", "wet", "class-c"):
        assert c[(cond, "braking distances within 10 % of Table 4")]["holds"], cond
    assert c[("wet vs standard", "wet stops are longer than dry")]["holds"]


def test_every_method_far_below_none_with_feedback(summary):
    c = _claims(summary, "paper-model+ft-feedback")
    for cond in ("standard", "wet", "class-c"):
        assert c[(cond, "every method far below 'none' (peak at most half)")]["holds"], cond


def test_estimator_error_at_the_extrema(summary):
    """The estimator's worst error at the force extrema at most 2.7 % in the standard case,
    by both measures (the claims of the report). Measured 1.2 and 1.3 % at seed 1 with the
    low-noise accelerometer; 3.5 % with the consumer one (next test)."""
    for _, claim in study.ESTIMATOR_CLAIMS:
        c = _claims(summary, study.HEADLINE)[("standard", claim)]
        assert c["holds"], c


def _case(summary, variant, condition, controller):
    return next(c for c in summary["cases"] if c["variant"] == variant and c["condition"] == condition
                and c["controller"] == controller)


def test_the_accelerometer_sets_the_estimator_accuracy(summary):
    """The consumer accelerometer (290 µg/√Hz, 3.9 times the noise) makes the force estimate
    worse: measured 1.2 % against 3.5 % at the three largest extrema (seed 1)."""
    low = _case(summary, "paper-model", "standard", "opt-fuzzy")
    consumer = _case(summary, "paper-model+consumer-accelerometer", "standard", "opt-fuzzy")
    assert low["est_force_rmse_N"] < 0.75 * consumer["est_force_rmse_N"]
    assert low["est_peak_force_error_pct"] < consumer["est_peak_force_error_pct"]


def test_damped_tyres_variant_is_five_percent_of_critical():
    """The variant's damping constants are 2·ζ·√(k·m) with the paper-model's static loads:
    rounded to three figures, so within 0.5 %."""
    from aeotts_mj.engines import model
    from aeotts_mj.core import params as P
    p = preset("paper-model")
    st = model.statics(p)
    for group, field, k, load in (("tug", "front_tire_damping", p.tug.front_tire_stiffness, st.tug_front),
                                  ("tug", "rear_tire_damping", p.tug.rear_tire_stiffness, st.tug_rear),
                                  ("gear", "main_tire_damping", p.gear.main_tire_stiffness, st.main_gear)):
        c = study.DAMPED_TYRES[group][field]
        zeta = c / (2.0 * math.sqrt(k * load / P.G))
        assert zeta == pytest.approx(study.DAMPED_TYRES_ZETA, rel=5e-3), field


def test_damped_tyres_bring_class_c_to_half(summary):
    """Measured at seed 1: with 5 % damping the tug's rear wheel is airborne 11 % of the stop
    instead of 30 %, opt-fuzzy's class-C peak falls from 3.9 to 2.4 × 1e4 N, and the
    reduction rises from 24 % to 57 %: the tug's hops on its lightly damped tyres are what
    keeps class C short (asserted: at least the target, and 20 points above as published;
    the measured margin is 33)."""
    c = _claims(summary, "paper-model+damped-tyres")[("class-c", "peak reduced by at least 50 % against the "
                                                                  "worse other method (paper: 53-69 %)")]
    pub = _claims(summary, "paper-model")[("class-c", "peak reduced by at least 50 % against the worse other "
                                                      "method (paper: 53-69 %)")]
    assert c["holds"] and c["value_pct"] >= pub["value_pct"] + 20.0, (c, pub)
    peak = {v: summary["variants"][v]["table3"]["class-c"]["opt-fuzzy"]["peak_1e4N"]
            for v in ("paper-model", "paper-model+damped-tyres")}
    assert peak["paper-model+damped-tyres"] < peak["paper-model"]


def test_variants_keep_their_load_split():
    from aeotts_mj.core import presets
    for v in study.VARIANTS:
        split = presets.PAPER_LOAD_SPLIT if v.name.startswith("paper-model") else presets.TABLE1_LOAD_SPLIT
        for field, value in split["tug"].items():
            assert v.overrides["tug"][field] == value, (v.name, field)


# ------------------------------------------- issue 18: what the results owe to the oracle
def _od(summary):
    return summary["oracle_dependence"]


def _nan(x):
    """A results.json number (None where it was not finite) as a float."""
    return math.nan if x is None else float(x)


def _med(vals):
    ok = [_nan(x) for x in vals if x is not None and math.isfinite(_nan(x))]
    return float(np.median(ok)) if ok else math.nan


def test_oracle_tasks_do_not_run_a_case_twice(paper):
    """The section's own cases: the headline row (``oracle`` on the study's base, whose
    sensing is the paper's) leaves out the seed spread's methods and the tables' ``none``
    in the paper's three conditions; every other case runs once. Counted independently:
    (none + 3 methods) × 5 conditions × 5 seeds × 2 models, plus opt-fuzzy × 5 × 5 × 5
    attribution and sensor rows, less 3 methods × 3 conditions × 5 seeds and ``none`` × 3 conditions
    at the tables' seed."""
    from aeotts_mj.core.params import CONDITIONS, apply_overrides
    assert study.oracle_reused(paper) == "oracle"
    tasks = study.oracle_tasks(paper, seed=1)
    keys = [(t[1].name, t[2], t[3], t[4]) for t in tasks]
    assert len(set(keys)) == len(keys)
    n_seeds, n_cond = len(study.SPREAD_SEEDS), len(CONDITIONS)
    n_single = len(study.ORACLE_ATTRIBUTION) + len(study.ONBOARD_SENSORS)    # the opt-fuzzy-only rows (2 + 4)
    assert n_single == 6
    assert len(tasks) == 4 * n_cond * n_seeds * 2 + n_cond * n_seeds * n_single - 3 * 3 * n_seeds - 3
    oracle = f"{study.HEADLINE}+sensing-oracle"
    assert not [k for k in keys if k[0] == oracle and k[1] in study.PAPER_CONDITIONS
                and (k[2] in study.METHODS or k[3] == 1)]
    onboard = apply_overrides(paper, {"sensing": {"model": "onboard"}}, origin="test")
    assert study.oracle_reused(onboard) == "onboard"          # --sensing onboard: the spread is the onboard row
    assert len(study.oracle_tasks(onboard, seed=1)) == len(tasks)


def test_oracle_rows_need_no_tuning_of_their_own(paper):
    """The sensing rows change nothing of the Ziegler-Nichols experiment (they are not in
    ``tuning_sets``): their inputs digest is the headline's."""
    from aeotts_mj.control import tune
    from aeotts_mj.core.params import apply_overrides
    head = {v.name: v for v in study.VARIANTS}[study.HEADLINE]
    want = tune.inputs_digest(apply_overrides(paper, head.overrides, origin="test"))
    for v, _ in study.oracle_variants():
        assert tune.inputs_digest(apply_overrides(paper, v.overrides, origin="test")) == want, v.name


def test_oracle_section_structure(summary):
    from aeotts_mj.core.params import CONDITIONS
    od = _od(summary)
    assert od["conditions"] == list(CONDITIONS) and od["seeds"] == list(study.SPREAD_SEEDS)
    assert od["reused_from_seed_spread"] == "oracle"
    labels = [r["label"] for r in od["sensing_rows"]]
    for c in CONDITIONS:
        for k in study.ORACLE_CONTROLLERS:
            cells = od["rows"][c][k]["sensing"]
            assert set(cells) == (set(labels) if k == study.ATTRIBUTION_CONTROLLER else set(study.SENSING_MODELS))
            for label, cell in cells.items():
                assert cell["seeds"] == list(study.SPREAD_SEEDS) and cell["failed_seeds"] == [], (c, k, label)
                # the oracle has no load estimate, every onboard row has one: the rows really ran their model
                loads = [_nan(x) for x in cell["per_seed"]["load_est_rmse_tug_rear_N"]]
                assert all(math.isnan(x) for x in loads) == (label == "oracle"), (c, k, label)


def test_oracle_rows_are_the_seed_spreads(summary):
    """The oracle's cases in the paper's conditions are the seed spread's and the tables':
    the same reductions and estimator errors per seed exactly, the class-C attribution's
    peaks, and the tables' ``none`` at seed 1."""
    od = _od(summary)
    for cond in study.PAPER_CONDITIONS:
        sp = _spread(summary, study.HEADLINE, cond)
        assert od["claims"]["oracle"][cond]["reduction_pct"] == sp["reduction_pct"], cond
        opt = od["rows"][cond]["opt-fuzzy"]["sensing"]["oracle"]["per_seed"]
        assert opt["est_peak_force_error_pct"] == sp["est_peak_force_error_pct"], cond
        none = od["rows"][cond]["none"]["sensing"]["oracle"]["per_seed"]["peak_nlg_force_N"]
        assert none[study.SPREAD_SEEDS.index(1)] == pytest.approx(
            summary["tables"]["table3"][cond]["none"]["peak_1e4N"] * 1e4, rel=1e-12), cond
    both = next(r for r in summary["class_c_attribution"]["rows"] if r["rough_under"] == "both")
    assert od["rows"]["class-c"]["opt-fuzzy"]["sensing"]["oracle"]["per_seed"]["peak_nlg_force_N"] == both["opt_peak_N"]


def test_oracle_medians_ratios_and_verdicts_follow_from_the_seeds(summary):
    """Every median, ratio, share, verdict and recovered share recomputed from the per-seed
    numbers (tolerance 1e-12 relative: the same arithmetic in another order)."""
    od = _od(summary)
    assert od["target"]["peak_ratio_max"] == 1.5 and od["target"]["unbraked_share_max"] == pytest.approx(1 / 3)
    for c in od["conditions"]:
        for k in study.ORACLE_CONTROLLERS:
            row = od["rows"][c][k]
            for cell in row["sensing"].values():
                for key, vals in cell["per_seed"].items():
                    m = _med(vals)
                    assert _nan(cell["median"][key]) == pytest.approx(m, rel=1e-12, nan_ok=True), (c, k, key)
                e0, e1 = (cell["per_seed"][e] for e in study.ESTIMATOR_MEASURES)
                worse = [max(_nan(a), _nan(b)) for a, b in zip(e0, e1)]
                assert cell["est_within_target"] == all(w <= study.PAPER_EST_ERROR_PCT for w in worse)
            med = {s: row["sensing"][s]["median"] for s in study.SENSING_MODELS}
            assert row["peak_ratio_onboard_over_oracle"] == pytest.approx(
                med["onboard"]["peak_nlg_force_N"] / med["oracle"]["peak_nlg_force_N"], rel=1e-12)
            assert row["rms_ratio_onboard_over_oracle"] == pytest.approx(
                med["onboard"]["rms_nlg_force_N"] / med["oracle"]["rms_nlg_force_N"], rel=1e-12)
        t, a = od["targets"][c], od["attribution"][c]
        opt = od["rows"][c]["opt-fuzzy"]
        assert t["peak_ratio_onboard_over_oracle"] == opt["peak_ratio_onboard_over_oracle"]
        assert t["within_ratio"] == (t["peak_ratio_onboard_over_oracle"] <= 1.5)
        unbraked = od["rows"][c]["none"]["sensing"]["onboard"]["median"]["peak_nlg_force_N"]
        share = opt["sensing"]["onboard"]["median"]["peak_nlg_force_N"] / unbraked
        assert t["onboard_share_of_unbraked"] == pytest.approx(share, rel=1e-12)
        assert t["within_unbraked_share"] == (share <= 1.0 / 3.0)
        for s in study.SENSING_MODELS:
            assert t["est_within_target"][s] == opt["sensing"][s]["est_within_target"]
            red = od["claims"][s][c]
            assert red["reduction_holds"] == (_med(red["reduction_pct"]) >= 50.0)
            peaks = {k: od["rows"][c][k]["sensing"][s]["median"]["peak_nlg_force_N"] for k in study.METHODS}
            assert red["order_by_median_peak"] == sorted(peaks, key=peaks.get)
        p = a["peak_median_N"]
        for lb in study.ORACLE_ATTRIBUTION:
            assert p[lb] == opt["sensing"][lb]["median"]["peak_nlg_force_N"]
            if p["onboard"] > p["oracle"]:
                assert a["gap_recovered"][lb] == pytest.approx((p["onboard"] - p[lb]) / (p["onboard"] - p["oracle"]),
                                                               rel=1e-12)
            assert a["reaches_ratio_target"][lb] == (p[lb] / p["oracle"] <= 1.5)
        assert set(a["sensor_gap_recovered"]) == set(study.ONBOARD_SENSORS)
        for lb in study.ONBOARD_SENSORS:          # the real sensors' rows, recomputed the same way
            assert p[lb] == opt["sensing"][lb]["median"]["peak_nlg_force_N"]
            if p["onboard"] > p["oracle"]:
                assert a["sensor_gap_recovered"][lb] == pytest.approx(
                    (p["onboard"] - p[lb]) / (p["onboard"] - p["oracle"]), rel=1e-12)
            assert a["sensor_reaches_ratio_target"][lb] == (p[lb] / p["oracle"] <= 1.5)
    assert od["targets_met"] == all(t["within_ratio"] and t["within_unbraked_share"]
                                    and t["est_within_target"]["onboard"] for t in od["targets"].values())


def test_unbraked_tug_does_not_see_the_sensing_model(summary):
    """A tug that does not brake cannot feed its estimates back into the plant: ``none``'s
    NLG force is the same under both models on every seed (tolerance 1e-9 relative: the
    same plant arithmetic; only the estimator, which acts on nothing, differs)."""
    od = _od(summary)
    for c in od["conditions"]:
        cells = od["rows"][c]["none"]["sensing"]
        for key in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m"):
            assert cells["onboard"]["per_seed"][key] == pytest.approx(cells["oracle"]["per_seed"][key], rel=1e-9), \
                (c, key)


def test_oracle_section_in_the_report(summary):
    """The report's section carries the exact title, one row per condition and controller,
    and is the section rendered from results.json (no number of its own)."""
    report = (summary["_out"] / "report.md").read_text()
    lines = report.splitlines()
    i = lines.index("## What the paper's results owe to the oracle")
    od = _od(summary)
    section = study._oracle_markdown(od)
    assert lines[i:i + len(section)] == section
    rows = [ln for ln in section if ln.startswith("| ") and ln.split("|")[2].strip() in study.ORACLE_CONTROLLERS]
    assert len(rows) == len(od["conditions"]) * len(study.ORACLE_CONTROLLERS)
    held = sum(od["claims"]["onboard"][c]["reduction_holds"] for c in od["conditions"])
    assert f"in {held} onboard." in "\n".join(section)
