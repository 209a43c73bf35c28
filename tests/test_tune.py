"""Tests of aeotts_mj/tune.py: the Ziegler–Nichols experiment and the gains data file.

The experiment is a wheel on a drum in pure Python (about 10 ms a closed-loop run), so
the reduced run (a 2 % bracket) takes well under a second and is compared with the
shipped ``data_pi_gains.toml``.
"""

from __future__ import annotations

import math
import tomllib

import pytest

from aeotts_mj import control, tune
from aeotts_mj.params import ParamError, preset

PARAMS = preset()


@pytest.fixture(scope="module")
def reduced():
    return tune.run_ziegler_nichols(PARAMS, reduced=True)


@pytest.fixture(scope="module")
def shipped():
    return tomllib.loads(tune.GAINS_FILE.read_text(encoding="utf-8"))


def test_result_keys_and_zn_rules(reduced):
    for key in ("ultimate_gain", "ultimate_period_s", "kp", "ki", "method"):
        assert key in reduced
    Ku, Tu = reduced["ultimate_gain"], reduced["ultimate_period_s"]
    assert reduced["kp"] == pytest.approx(0.45 * Ku, rel=1e-15)                 # ZN PI, exact arithmetic
    assert reduced["ki"] == pytest.approx(reduced["kp"] / (Tu / 1.2), rel=1e-15)
    assert reduced["kp_pid"] == pytest.approx(0.6 * Ku, rel=1e-15)              # ZN PID
    assert reduced["ki_pid"] == pytest.approx(reduced["kp_pid"] / (Tu / 2), rel=1e-15)
    assert reduced["kd_pid"] == pytest.approx(reduced["kp_pid"] * Tu / 8, rel=1e-15)
    assert "ziegler-nichols" in reduced["method"]


def test_gains_file_matches_a_fresh_reduced_run(reduced, shipped):
    g, ex = shipped["gains"], shipped["experiment"]
    assert g["tune_version"] == tune.TUNE_VERSION == reduced["tune_version"]
    assert g["method"] == reduced["method"]
    # the reduced bisection stops at a 2 % bracket around the same Ku: within 2 % of the file
    assert reduced["ultimate_gain"] == pytest.approx(g["ultimate_gain"], rel=tune.ZN_REL_TOL_REDUCED)
    # Tu is the spacing of the oscillation's extrema at the unstable end of the bracket:
    # within one control period of the file's
    assert abs(reduced["ultimate_period_s"] - g["ultimate_period_s"]) <= ex["control_period_s"] + 1e-12
    for key, val in reduced["experiment"].items():            # same experiment definition
        if isinstance(val, float):
            assert ex[key] == pytest.approx(val, rel=1e-12), key
        else:
            assert ex[key] == val, key
    # the file is consistent with itself (the ZN rules)
    assert g["kp"] == pytest.approx(0.45 * g["ultimate_gain"], rel=1e-12)
    assert g["ki"] == pytest.approx(g["kp"] * 1.2 / g["ultimate_period_s"], rel=1e-12)
    assert g["rel_tol"] == tune.ZN_REL_TOL                     # the file comes from the full run


def test_ultimate_gain_separates_decay_from_sustained_oscillation(shipped):
    Ku = shipped["gains"]["ultimate_gain"]
    r_lo, _ = tune.oscillation(*tune.simulate_p_only(PARAMS, 0.95 * Ku))
    r_hi, T = tune.oscillation(*tune.simulate_p_only(PARAMS, 1.05 * Ku))
    assert r_lo < 1.0 <= r_hi                                  # ±5 %: well outside the 0.1 % bracket
    assert T == pytest.approx(shipped["gains"]["ultimate_period_s"], abs=0.01)
    r_far, _ = tune.oscillation(*tune.simulate_p_only(PARAMS, 0.2 * Ku))
    assert r_far < 0.01                                        # far below Ku the step response dies out


def test_oscillation_detector_on_synthetic_signals():
    ts = [0.01 * k for k in range(150)]
    decay = [math.exp(-2.0 * t) * math.cos(2 * math.pi * 5.0 * t) for t in ts]
    grow = [min(math.exp(1.0 * t), 2.0) * math.cos(2 * math.pi * 5.0 * t) for t in ts]   # limit cycle
    r_d, T_d = tune.oscillation(ts, decay)
    r_g, T_g = tune.oscillation(ts, grow)
    assert r_d < 1.0 <= r_g
    assert T_d == pytest.approx(0.2, abs=0.011) and T_g == pytest.approx(0.2, abs=0.011)   # one sample
    assert tune.oscillation(ts, [1.0 - math.exp(-t) for t in ts]) == (0.0, pytest.approx(math.nan, nan_ok=True))


def test_gains_toml_round_trip_and_loading(tmp_path, reduced):
    path = tmp_path / "gains.toml"
    path.write_text(tune.gains_toml(reduced), encoding="utf-8")
    g = control.load_gains(path)
    for key in ("ultimate_gain", "ultimate_period_s", "kp", "ki", "kp_pid", "ki_pid", "kd_pid"):
        assert g[key] == reduced[key]                          # repr() of a float round-trips exactly
    assert g["experiment"]["wheel"] == tune.ZN_WHEEL
    assert "date" not in tune.gains_toml(reduced).lower()      # reproducible: no timestamps


def test_load_gains_errors(tmp_path):
    with pytest.raises(ParamError, match="not found"):
        control.load_gains(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[gains]\nkp = 1.0\n", encoding="utf-8")
    with pytest.raises(ParamError, match="corrupt"):
        control.load_gains(bad)
    neg = tmp_path / "neg.toml"
    text = tune.gains_toml(tune.run_ziegler_nichols(PARAMS, reduced=True)).replace("\nkp = ", "\nkp = -")
    neg.write_text(text, encoding="utf-8")
    with pytest.raises(ParamError, match="kp"):
        control.load_gains(neg)


def test_avg_pi_uses_the_file_gains():
    g = control.load_gains()
    ctl = control.make_controller("avg-pi", PARAMS, 0.01)
    assert ctl.loops[0].k0 == (g["kp"], g["ki"], 0.0)


def test_write_gains_file(tmp_path):
    path = tmp_path / "g.toml"
    res = tune.write_gains_file(PARAMS, path)
    assert control.load_gains(path)["ultimate_gain"] == res["ultimate_gain"]
    assert path.read_text(encoding="utf-8") == tune.GAINS_FILE.read_text(encoding="utf-8")   # regenerates the shipped file


def test_gains_file_is_the_default_presets_experiment(shipped):
    """The shipped file records the digest of the experiment it ran: the default preset's."""
    assert shipped["experiment"]["inputs_digest"] == tune.inputs_digest(PARAMS)


def test_gains_follow_the_parameter_set():
    """Another parameter set gets the gains of its own experiment (the paper tunes its PI on
    its own model): the default preset the file's, the paper's load split (rear wheel 21 kN
    at rest instead of 41 kN) its own, tuned at its own rear-wheel load; a change that the
    experiment does not see (sensor noise) keeps the digest, one that it does (brake lag)
    changes it."""
    from aeotts_mj.model import statics
    from aeotts_mj.params import set_dotted
    assert control.gains_for(PARAMS) == control.load_gains()
    pm = preset("paper-model")
    g = control.gains_for(pm)
    assert g["experiment"]["normal_load_N"] == statics(pm).tug_rear != control.load_gains()["experiment"]["normal_load_N"]
    fresh = tune.run_ziegler_nichols(pm)
    assert (g["kp"], g["ki"], g["ultimate_period_s"]) == (fresh["kp"], fresh["ki"], fresh["ultimate_period_s"])
    assert control.make_controller("avg-pi", pm, 0.01).loops[0].k0 == (g["kp"], g["ki"], 0.0)
    assert tune.inputs_digest(set_dotted(PARAMS, "sensors.wheel_speed_noise_std", 0.0)) == tune.inputs_digest(PARAMS)
    assert tune.inputs_digest(set_dotted(PARAMS, "brakes.tug_time_constant", 0.03)) != tune.inputs_digest(PARAMS)
