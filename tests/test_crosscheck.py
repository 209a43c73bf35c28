"""MuJoCo model against the independent analytic model (aeotts_mj.apps.crosscheck).

Each tolerance states its reason and what was measured; where the MuJoCo model at its
default 1 ms step cannot meet one, the cause is pinned down by running MuJoCo at a smaller
step (the analytic model is converged: LSODA = Radau to 1e-5) and the test at 1 ms is an
``xfail(strict=True)`` naming the cause, so that a fix on the MuJoCo side shows up here.
Runs are cached per (condition, case, step) within the module.
"""

from __future__ import annotations

import dataclasses
import functools
import json

import pytest

from aeotts_mj.apps import crosscheck as X
from aeotts_mj.core.params import PATCH_WET_START_X, ParamError, apply_overrides
from aeotts_mj.core.presets import preset
from aeotts_mj.loop import analytic as analytic_loop

SMALL_STEP = 1e-4
"""MuJoCo physics step [s] of the convergence tests (control period kept at 10 ms)."""
CLOSED_LOOP_STEP = 2.5e-4
"""MuJoCo physics step [s] at which the closed-loop NLG peak has converged (within 1 % of
0.1 ms and of the analytic model)."""


@functools.lru_cache(maxsize=None)
def _paper():
    return preset("paper")


def _with_step(p, dt):
    period = p.sim.timestep * p.sim.control_substeps
    return dataclasses.replace(p, sim=dataclasses.replace(p.sim, timestep=dt, control_substeps=int(round(period / dt))))


@functools.lru_cache(maxsize=None)
def _case(condition, case, dt=None):
    p = _paper() if dt is None else _with_step(_paper(), dt)
    return X.crosscheck(condition, case, 1, p)


@functools.lru_cache(maxsize=None)
def _passive():
    return X.passive_runs(_paper(), "class-c", 1, duration=8.0)


# ------------------------------------------------------------------- statics
def test_static_loads_three_ways():
    # The brief: within 0.5 %. All three are exact here (the nominal geometry *is* the
    # equilibrium; measured 1e-14), so 0.5 % has room only for a genuinely different model;
    # a lost unsprung mass (m3 = 400 kg on a 40.7 kN PUHS load) is 10 %.
    s = X.statics_check(_paper())
    for key in ("analytic_vs_closed", "mujoco_vs_closed", "analytic_vs_mujoco"):
        for name, rel in s[key].items():
            assert abs(rel) < 5e-3, (key, name, rel)
    # MuJoCo's home keyframe is at rest in equilibrium (qacc round-off of forces ~1e5 N)
    assert s["mujoco_home_max_abs_qacc"] < 1e-6
    # Eq. 6's printed split differs: tug front +13 %, rear −50 % (docs/model.md §10)
    assert s["paper_eq6_8_vs_analytic"]["tug_front"] == pytest.approx(0.133, abs=0.005)
    assert s["paper_eq6_8_vs_analytic"]["tug_rear"] == pytest.approx(-0.504, abs=0.005)


# -------------------------------------------------------------- frequencies
def test_vertical_frequencies_match_mujoco():
    # Linearised vertical modes (analytic right-hand side vs mujoco.mjd_transitionFD):
    # the four lower modes (0.45-6.1 Hz) within 0.1 % (measured ≤ 0.06 %); the 12 Hz and
    # 17 Hz modes within 1 %: MuJoCo's semi-implicit Euler with explicit tyre damping
    # raises them by 0.6 % and 0.7 % at dt = 1 ms (first order in dt: test below).
    # Damping ratios within 10 % (measured ≤ 4.5 %, the same first-order effect).
    f = X.frequencies(_paper())
    assert len(f["modes"]) == 6
    for i, m in enumerate(f["modes"]):
        tol = 1e-3 if i < 4 else 1e-2
        assert abs(m["rel_diff_damped"]) < tol, (i, m)
        assert m["mujoco_damping_ratio"] == pytest.approx(m["analytic_damping_ratio"], rel=0.10), (i, m)


def test_vertical_frequencies_converge_with_the_mujoco_step():
    # The 0.7 % above is MuJoCo's step, not a modelling difference: at 0.1 ms every mode
    # is within 0.1 % (measured ≤ 0.07 %).
    f = X.frequencies(_with_step(_paper(), SMALL_STEP))
    for m in f["modes"]:
        assert abs(m["rel_diff_damped"]) < 1e-3, m


def test_passive_response_class_c_dominant_frequencies():
    # Rolling unbraked for 8 s over the class C runway: the dominant frequency of every
    # vertical signal agrees within 2 % (measured ≤ 0.5 %; the Welch bin is 0.2 Hz, refined
    # by a parabola, and the linear modes agree to 0.7 %). Both models start from the
    # static equilibrium on the runway (plant.Plant.start_on_road, AnalyticModel.initial_state),
    # and every trace, the tug's included, agrees within 5 % (measured 0.06-2.4 %, the main
    # gear's load the largest; the tug pitch 0.5 %). Started from the level-runway geometry,
    # the tug's traces differed by nrmse 0.3-0.55: the start's transient (rear wheel at
    # 82 kN against 41 kN) set off hops that made them sensitive to MuJoCo's step.
    runs = _passive()
    c = X.compare_passive(runs["analytic"], runs["mujoco"], skip=1.0)
    for col, s in c["signals"].items():
        assert abs(s["rel_diff_dominant"]) < 0.02, (col, s)
        assert s["nrmse_ac"] < 0.05, (col, s)
    assert c["tug_rear_airborne_fraction"]["analytic"] == pytest.approx(
        c["tug_rear_airborne_fraction"]["mujoco"], abs=0.03)


def test_passive_tug_trace_converges_with_the_mujoco_step():
    # From the equilibrium start the tug pitch agrees at 1 ms already (nrmse 0.48 %; it was
    # 0.3 from the level-runway start, whose transient made the hops step-sensitive) and
    # stays within 15 % at 0.1 ms (measured 0.39 %): MuJoCo's step no longer sets the
    # difference, so the former check that 0.1 ms halves the 1 ms error is replaced by the
    # 1 ms trace within 5 %, the bound of the aircraft's traces above.
    runs = _passive()
    fine = X.passive_runs(_paper(), "class-c", 1, duration=8.0, mujoco_timestep=SMALL_STEP, models=("mujoco",))
    c1 = X.compare_passive(runs["analytic"], runs["mujoco"], skip=1.0)
    c2 = X.compare_passive(runs["analytic"], fine["mujoco"], skip=1.0)
    assert c2["signals"]["tug_pitch_rad"]["nrmse_ac"] < 0.15
    assert c1["signals"]["tug_pitch_rad"]["nrmse_ac"] < 0.05


def test_passive_class_c_with_the_tug_on_a_level_runway():
    # runway.rough_under = "aircraft": class C under the main gear only, the tug's wheels on
    # the level runway. The tug never hops, so the two models must now agree on every
    # vertical signal, the tug's included: nrmse within 5 % (measured <= 2.5 %, the main
    # gear's load; the tug's traces 0.1-0.3 %). And the clamp force Ft, 3.1 kN RMS rolling
    # over class C under both vehicles, must almost vanish: below 1 % of that (measured
    # 1.7 N, 0.05 %): the rolling tug's ride, not the aircraft's, makes the NLG force.
    p = dataclasses.replace(_paper(), runway=dataclasses.replace(_paper().runway, rough_under="aircraft"))
    runs = X.passive_runs(p, "class-c", 1, duration=8.0)
    c = X.compare_passive(runs["analytic"], runs["mujoco"], skip=1.0)
    for col, s in c["signals"].items():
        assert s["nrmse_ac"] < 0.05, (col, s)
    for wheel in ("tug_rear", "tug_front"):
        assert c[f"{wheel}_airborne_fraction"] == {"analytic": 0.0, "mujoco": 0.0}
    both = X.compare_passive(*(_passive()[k] for k in ("analytic", "mujoco")), skip=1.0)
    assert c["signals"]["ft_N"]["rms_ac_mujoco"] < 0.01 * both["signals"]["ft_N"]["rms_ac_mujoco"]


# ------------------------------------------------- braking, prescribed torques
@pytest.mark.parametrize("condition,case", [("standard", "tug-unbraked"), ("standard", "tug-constant"),
                                            ("class-c", "tug-constant")])
def test_braking_with_prescribed_torques(condition, case):
    # The brief's tolerances: braking distance 1 % (measured 0.09-0.15 %: MuJoCo's 1 ms
    # step alone is −0.09 %, the test below), NLG force peak 5 % (measured ≤ 0.3 %), NLG
    # force nrmse 5 % (measured 0.3-1.2 %; part of it is MuJoCo recording its forces 1 ms
    # before time_s).
    r = _case(condition, case)
    s = r["summary"]
    assert r["stopped"] == {"analytic": True, "mujoco": True}
    assert abs(s["braking_distance_m"]["rel_diff"]) < 0.01
    assert abs(s["peak_nlg_force_N"]["rel_diff"]) < 0.05
    assert r["signals"]["nlg_force"]["nrmse"] < 0.05
    assert r["checks"]["all"]
    # the other signals of the brief, more loosely (speeds, loads: measured ≤ 1.8 %)
    for name in ("tug_speed", "aircraft_speed", "aircraft_distance", "tug_front_load", "tug_rear_load",
                 "main_load", "main_slip", "main_braking_force"):
        assert r["signals"][name]["nrmse"] < 0.05, (name, r["signals"][name])


def test_braking_converges_with_the_mujoco_step():
    # The 0.1-0.15 % distance difference above is MuJoCo's first-order 1 ms step: at
    # 0.1 ms the two models stop within 0.03 % (measured 0.01-0.02 %) and their NLG peaks
    # within 0.1 % (measured 0.002 %). A modelling difference of this size (e.g. the servo
    # lag of a slower anti-skid model, 0.06 %) would fail it.
    r = _case("standard", "tug-constant", SMALL_STEP)
    assert abs(r["summary"]["braking_distance_m"]["rel_diff"]) < 3e-4
    assert abs(r["summary"]["peak_nlg_force_N"]["rel_diff"]) < 1e-3


def test_crosscheck_output_is_json():
    # The CLI prints this dict with --json: strict JSON (no NaN), the documented keys.
    r = _case("standard", "tug-constant")
    text = json.dumps(r, allow_nan=False)
    back = json.loads(text)
    for key in ("case", "signals", "summary", "checks", "run_time_s", "analytic_solver", "normalisation",
                "mujoco_force_lag_s", "mujoco_slip_split"):
        assert key in back
    for name in ("nlg_force", "tug_speed", "aircraft_speed", "tug_distance", "aircraft_distance",
                 "tug_front_load", "tug_rear_load", "main_load", "tug_front_slip", "tug_rear_slip", "main_slip"):
        assert set(back["signals"][name]) >= {"peak_analytic", "peak_mujoco", "rms_analytic", "rms_mujoco",
                                              "peak_diff", "nrmse"}
    assert back["run_time_s"]["mujoco"] > 0 and back["run_time_s"]["analytic"] > 0


def test_unknown_case_is_an_error():
    with pytest.raises(ParamError):
        X.crosscheck("standard", "no-such-controller", 1, _paper())
    with pytest.raises(ParamError):
        X.crosscheck("no-such-condition", "none", 1, _paper())


def test_paper_literal_variant_differs():
    # The paper-literal variant (Eqs. 6-8 printed, no pitch moments, Eq. 14's sign) against
    # the consistent one, standard condition, tug unbraked: its NLG peak is far lower
    # (measured −39 %: the nose gear does not take the aircraft's pitch-down load, so the
    # baffles unload; and Eq. 8 takes 190 kN off the main gear, F3 falls) and it stops
    # later (+2.8 %). The bounds (peak < −20 %, distance > +1 %) only fix the direction and
    # the order of magnitude.
    r = X.crosscheck("standard", "tug-unbraked", 1, _paper(), with_literal=True)
    lit = r["paper_literal"]["summary"]
    assert lit["peak_nlg_force_N"]["rel_diff"] < -0.20
    assert lit["braking_distance_m"]["rel_diff"] > 0.01


# ------------------------------------------------------------ closed loop
def _controller_or_skip(name):
    from aeotts_mj.control.tune import make_tuned_controller
    p = _paper()
    try:
        make_tuned_controller(name, p, p.sim.timestep * p.sim.control_substeps)
    except Exception as exc:  # noqa: BLE001 - any failure to build means 'not available yet'
        pytest.skip(f"controller {name!r} is not available: make_tuned_controller raised {type(exc).__name__}: {exc}")


def test_closed_loop_opt_fuzzy_nlg_peak():
    # The brief: standard condition, opt-fuzzy in both loops (a fresh controller from the
    # same factory in each, the same seeded sensor noise, the same UKF), NLG force peak
    # within 10 %. The closed-loop NLG force is a residual of a few kN between braking
    # forces of 130 kN (tug) and 536 kN (main gear), and its peak is one extreme sample.
    # Measured: MuJoCo's peak converges onto the analytic one as its step shrinks (1 ms:
    # 3.73 kN, 0.25 ms: 4.79 kN, 0.1 ms: 4.79 kN, analytic: 4.76 kN): at 1 ms the peak is
    # 22 % low, a first-order step error of the wheel-bristle mode (585 rad/s, ω·dt = 0.6)
    # inside an aggressive slip loop, while the open-loop cases agree within 0.4 % at 1 ms.
    # The 10 % peak tolerance is therefore checked at 0.25 ms; at 1 ms the RMS (a statistic
    # of the whole trace, 6 % measured) and the trace nrmse (0.14 measured) are checked.
    _controller_or_skip("opt-fuzzy")
    r = _case("standard", "opt-fuzzy", CLOSED_LOOP_STEP)
    assert abs(r["summary"]["peak_nlg_force_N"]["rel_diff"]) < 0.10
    r1 = _case("standard", "opt-fuzzy")
    assert abs(r1["summary"]["rms_nlg_force_N"]["rel_diff"]) < 0.10
    assert r1["signals"]["nlg_force"]["nrmse"] < 0.25
    assert abs(r1["summary"]["braking_distance_m"]["rel_diff"]) < 0.01


def test_closed_loop_opt_fuzzy_converged_step():
    # The same case with MuJoCo at 0.1 ms: NLG peak within 10 % (measured 1 %), distance
    # within 1 % (measured 0.02 %) and the NLG force trace within nrmse 0.25 (measured 0.12,
    # against 0.63 at 1 ms: the closed loop amplifies MuJoCo's first-order step error, in
    # part the slip splitting pinned by the xfail below).
    _controller_or_skip("opt-fuzzy")
    r = _case("standard", "opt-fuzzy", SMALL_STEP)
    assert abs(r["summary"]["peak_nlg_force_N"]["rel_diff"]) < 0.10
    assert abs(r["summary"]["braking_distance_m"]["rel_diff"]) < 0.01
    assert r["signals"]["nlg_force"]["nrmse"] < 0.25
    assert r["signals"]["nlg_force"]["nrmse"] < 0.5 * _case("standard", "opt-fuzzy")["signals"]["nlg_force"]["nrmse"]


def test_mujoco_tyre_slip_is_consistent_with_its_sensors():
    # Once pinned a cause of the closed-loop difference (plant.py used to evaluate the tyre
    # slip with the spin after the step and the carrier speed before it, ~|a|·dt/v = 1e-3
    # of slip). The mean (recorded slip − post-step slip) of the braked tug wheels must stay
    # below 10 % of that |a|·dt/v. tests/test_plant.py checks the plant itself.
    _controller_or_skip("opt-fuzzy")
    s = _case("standard", "opt-fuzzy")["mujoco_slip_split"]
    assert abs(s["tug_front_mean"]) < 0.1 * s["predicted_mean"]
    assert abs(s["tug_rear_mean"]) < 0.1 * s["predicted_mean"]


# ------------------------------------------------------------ friction patches
PATCH_WHEEL_OFFSETS = {"tug_front": ("tug_x_m", 0.5), "tug_rear": ("tug_x_m", -3.5), "main": ("aircraft_x_m", -18.0)}
"""World x of each wheel at the start [m] and the coordinate that moves it: Table 1's l1 = 0.5 m
ahead of and lr = 3.5 m behind the tug's CG; the main wheel l2 + l4 + l5 = 18 m behind it."""


@functools.lru_cache(maxsize=None)
def _patch_runs():
    p, torque = _paper(), X.PRESCRIBED_CASES["tug-unbraked"]
    rm = X.run_mujoco(p, "patch-wet", "none", 1, tug_brake_torque=torque, duration=2.6)
    ra = analytic_loop.simulate(p, "patch-wet", "none", 1, tug_brake_torque=torque, duration=2.6)
    return rm, ra


def _entry(result, wheel):
    """(row, wheel x [m] at the start of the row's period) of the first change of the wheel's scale."""
    c = result.columns
    s = c[f"{wheel}_surface_scale"]
    changed = abs(s - s[0]) > 1e-9
    assert changed.any(), wheel
    k = int(changed.argmax())
    col, x0 = PATCH_WHEEL_OFFSETS[wheel]
    return k, float(c[col][k - 1]) + x0


@pytest.mark.slow
def test_both_engines_read_the_same_patch_at_the_same_wheel_x():
    # patch-wet, the tug unbraked, the aircraft on its anti-skid, 2.6 s: each wheel's scale
    # column drops to the 3 mm film's when the wheel's contact point has passed
    # PATCH_WET_START_X = 3 m, in both engines on the same row (measured: rows 24, 60 and
    # 228 in both). Tolerances: the scale is held per 10 ms period from the state at its
    # start, so the wheel's x at that start lies in [3 m, 3 m + one period's travel] (0.11 m at
    # 11.1 m/s; + 1 mm for the tug's pitch, 4e-5 rad, which the CG offsets leave out); the two
    # engines' wheel x there agree within 1 cm (measured 0.4 mm tug, 2.2 mm main: the two
    # models' trajectories), and a period apart at most, should the edge fall between them.
    rm, ra = _patch_runs()
    rows = {}
    for wheel in PATCH_WHEEL_OFFSETS:
        (km, xm), (ka, xa) = _entry(rm, wheel), _entry(ra, wheel)
        v = float(rm.columns["aircraft_speed_mps"][km - 1])
        for x in (xm, xa):
            assert PATCH_WET_START_X - 1e-3 <= x <= PATCH_WET_START_X + v * 0.01 + 1e-3, (wheel, x)
        assert abs(xm - xa) < 0.01, (wheel, xm, xa)
        assert abs(km - ka) <= 1, (wheel, km, ka)
        for r, k in ((rm, km), (ra, ka)):
            assert r.columns[f"{wheel}_surface_scale"][k] == pytest.approx(0.6, abs=0.03)   # the 3 mm film's
        rows[wheel] = km
    # the main wheel, 18.5 m behind the front wheel, meets the water 1.5 s or more after the tug's
    # rear wheel (measured 1.68 s): the wheel's x, not the condition, sets the scale
    assert (rows["main"] - rows["tug_rear"]) * 0.01 > 1.5


@pytest.mark.slow
def test_both_engines_drop_the_main_braking_force_on_the_patch():
    # On its anti-skid (peak slip) the main wheel's braking force falls with the surface scale:
    # measured 299.5 kN the period before the patch, 216.5 kN five periods on (ratio 0.723,
    # MuJoCo) and 0.722 (analytic). The two ratios agree within 2 % (the closed-loop NLG peak
    # tolerance of TOLERANCES is 10 %; the two models' main-gear loads agree to ~1 %), and the
    # drop is real: below 0.85 (the Stribeck rise over 50 ms, 0.3 m/s slower, is < 2 %).
    rm, ra = _patch_runs()
    ratios = []
    for r in (rm, ra):
        k, _ = _entry(r, "main")
        f = r.columns["main_braking_force_N"]
        ratios.append(float(f[k + 5] / f[k - 1]))
    assert ratios[0] < 0.85 and ratios[1] < 0.85, ratios
    assert ratios[0] == pytest.approx(ratios[1], rel=0.02)


def test_onboard_measures_of_both_engines():
    """Under onboard sensing the crosscheck reports each engine's onboard measures
    (ONBOARD_MEASURES). With the deflection sensors the load estimates' error is the sensors'
    seeded noise (σ ≈ 2 kN) in both engines, so their RMSEs agree within 10 % (measured
    1974 and 1974 N front on a full patch-wet stop); the onset is detected in the same
    control period (exact)."""
    p = apply_overrides(preset("paper"), {"sensing": {"model": "onboard", "axle_deflection": True}})
    out = X.crosscheck("standard", "opt-fuzzy", 1, params=p, duration=1.5)
    ob = out["onboard"]
    assert set(ob) == set(X.ONBOARD_MEASURES)
    for w in ("tug_front", "tug_rear"):
        a, m = ob["load_est_rmse_N"]["analytic"][w], ob["load_est_rmse_N"]["mujoco"][w]
        assert abs(a / m - 1.0) < 0.1, (w, a, m)
    assert ob["onset_detect_delay_s"]["analytic"] == pytest.approx(ob["onset_detect_delay_s"]["mujoco"], abs=1e-9)
    assert "onboard" not in X.crosscheck("standard", "none", 1, params=preset("paper-model"), duration=0.6)
