"""Tests of aeotts_mj/control/tune.py: the Ziegler–Nichols experiment and the gains data file.

The experiment is a wheel on a drum in pure Python (about 10 ms a closed-loop run), so
a full experiment takes 0.1–0.3 s and every shipped entry is re-run and compared within
the experiment's stated reproducibility (``tune.ZN_REPRODUCIBILITY``), never byte for
byte: another CPU's last bits differ.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from aeotts_mj.apps import study
from aeotts_mj.control import tune
from aeotts_mj.core.params import ParamError
from aeotts_mj.core.presets import preset

PARAMS = preset()


@pytest.fixture(scope="module")
def reduced():
    return tune.run_ziegler_nichols(PARAMS, reduced=True)


@pytest.fixture(scope="module")
def shipped():
    return tomllib.loads(tune.GAINS_FILE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def full():
    return {name: tune.run_ziegler_nichols(preset(name)) for name in ("paper", "paper-model")}


def _with_sigma0(params, factor):
    return dataclasses.replace(params, tug_tire=dataclasses.replace(params.tug_tire, sigma0=params.tug_tire.sigma0 * factor))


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


PROBE = 1e-6
"""A small-signal reference step [-] for the time-domain checks: over the windows used the
slip stays within 1e-4 of the operating point, where the loop is linear."""


def _envelope_growth(ts, lam, k0, n=10):
    """Measured growth per period of the slip oscillation: the ratio of the largest
    |Δλ| over samples [k0+n, k0+2n) to that over [k0, k0+n), to the power 1/n."""
    d = np.abs(np.diff(lam))
    return (d[k0 + n:k0 + 2 * n].max() / d[k0:k0 + n].max()) ** (1.0 / n)


def test_linearised_loop_matches_the_time_domain_rig(full):
    """The matrices of ``loop_matrices`` against the nonlinear rig itself: with a
    small-signal step, the slip oscillation's measured growth per period equals the
    dominant eigenvalue's modulus, 0.5 % below Ku (decay) and 1 % above it (growth), to
    0.5 % (there the dominant eigenvalue is real and negative, a Nyquist mode whose
    envelope is sampled exactly, and the next one, at most 0.72 per period, is below 1e-7
    of it by the windows used)."""
    for name, res in full.items():
        p = preset(name)
        Ku = res["ultimate_gain"]
        A, B = tune.loop_matrices(p)
        period = p.sim.timestep * p.sim.control_substeps
        for f, k0 in ((0.995, 60), (1.01, 30)):
            rho, _ = tune.dominant_mode(A, B, f * Ku, period)
            measured = _envelope_growth(*tune.simulate_p_only(p, f * Ku, step=PROBE), k0)
            assert measured == pytest.approx(rho, rel=5e-3), (name, f)
            assert (measured < 1.0) == (f < 1.0), (name, f)


def test_dominant_mode_of_a_known_matrix():
    """An exact rotation-and-scaling by r at angle θ has ρ = r and T = 2π·Δt/θ; a real
    negative eigenvalue is the Nyquist period 2·Δt, a real positive one no oscillation."""
    r, th, dt = 0.9, 0.7, 0.01
    A = r * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    rho, T = tune.dominant_mode(A, np.zeros((2, 2)), 1.0, dt)
    assert rho == pytest.approx(r, rel=1e-12) and T == pytest.approx(2 * math.pi * dt / th, rel=1e-12)
    rho, T = tune.dominant_mode(np.diag([-1.2, 0.5]), np.zeros((2, 2)), 1.0, dt)
    assert rho == pytest.approx(1.2) and T == pytest.approx(2 * dt)
    rho, T = tune.dominant_mode(np.diag([0.3, 0.5]), np.diag([0.0, 1.0]), 0.6, dt)   # A + K·B
    assert rho == pytest.approx(1.1) and T == math.inf


def test_ultimate_gain_separates_decay_from_growth(full):
    for name, res in full.items():
        p = preset(name)
        Ku = res["ultimate_gain"]
        A, B = tune.loop_matrices(p)
        period = p.sim.timestep * p.sim.control_substeps
        assert tune.dominant_mode(A, B, Ku, period)[0] == pytest.approx(1.0, abs=1e-7)   # the root
        assert tune.dominant_mode(A, B, Ku, period)[1] == res["ultimate_period_s"]
        # far below Ku the step response dies out: the time series itself
        ts, lam = tune.simulate_p_only(p, 0.2 * Ku, step=PROBE)
        d = np.abs(np.diff(lam))
        assert d[-20:].max() < 1e-3 * d[:5].max(), name


def test_ku_is_reproducible_under_last_bit_perturbations(full):
    """Another CPU's last bits: inputs perturbed by 1e-12 and 1e-9 relative (σ0 of the tug
    tyre, which enters every step of the rig) move Ku and Tu by less than the stated
    ``ZN_REPRODUCIBILITY`` (1e-5). With the former bisection on a growth-ratio threshold the
    same perturbations moved Ku by -0.17 % and +0.26 % (issue 16)."""
    for name, base in full.items():
        for eps in (-1e-12, 1e-12, 1e-9):
            r = tune.run_ziegler_nichols(_with_sigma0(preset(name), 1.0 + eps))
            assert r["ultimate_gain"] == pytest.approx(base["ultimate_gain"], rel=tune.ZN_REPRODUCIBILITY), (name, eps)
            assert r["ultimate_period_s"] == pytest.approx(base["ultimate_period_s"], rel=tune.ZN_REPRODUCIBILITY)


def test_digest_ignores_last_bits_and_sees_real_changes():
    """The digest rounds derived floats to 12 digits: a 1-ulp change of the tug mass (which
    moves the rear wheel's static load in its last bits) keeps it; a change of a user's
    size (0.1 %) does not."""
    m = PARAMS.tug.mass
    ulp = dataclasses.replace(PARAMS, tug=dataclasses.replace(PARAMS.tug, mass=math.nextafter(m, math.inf)))
    assert tune.inputs_digest(ulp) == tune.inputs_digest(PARAMS)
    moved = dataclasses.replace(PARAMS, tug=dataclasses.replace(PARAMS.tug, mass=m * 1.001))
    assert tune.inputs_digest(moved) != tune.inputs_digest(PARAMS)


def test_every_shipped_entry_matches_a_fresh_run(shipped):
    """The data file is what this machine's experiment gives, within the stated
    reproducibility: every entry is run again (0.1-0.3 s each)."""
    entries = shipped["tuned"]
    for e in entries:
        g = e["gains"]
        assert g["tune_version"] == tune.TUNE_VERSION
        assert g["rel_tol"] == tune.ZN_REL_TOL                     # the file comes from the full run
        assert g["kp"] == pytest.approx(0.45 * g["ultimate_gain"], rel=1e-12)
        assert g["ki"] == pytest.approx(g["kp"] * 1.2 / g["ultimate_period_s"], rel=1e-12)
    by_digest = {e["experiment"]["inputs_digest"]: e for e in entries}
    for label, params in study.tuning_sets(PARAMS):
        e = by_digest[tune.inputs_digest(params)]
        fresh = tune.run_ziegler_nichols(params)
        assert fresh["ultimate_gain"] == pytest.approx(e["gains"]["ultimate_gain"], rel=tune.ZN_REPRODUCIBILITY), label
        assert fresh["ultimate_period_s"] == pytest.approx(e["gains"]["ultimate_period_s"], rel=tune.ZN_REPRODUCIBILITY)
        for key, val in fresh["experiment"].items():            # same experiment definition
            if isinstance(val, float):
                assert e["experiment"][key] == pytest.approx(val, rel=1e-12), (label, key)
            else:
                assert e["experiment"][key] == val, (label, key)


def test_the_study_never_tunes_on_the_machine():
    """Every parameter set the study runs (``study.tuning_sets``) has its gains shipped:
    ``gains_for`` serves them from the file, so the study's controllers are the same on
    every machine."""
    shipped = set(tune.gains_digests())
    for label, params in study.tuning_sets(PARAMS):
        assert tune.inputs_digest(params) in shipped, label
        assert tune.gains_provenance(tune.gains_for(params))["source"] == "data file"
    assert tune.gains_digests()[0] == tune.inputs_digest(PARAMS)   # the default preset first


def test_gains_toml_round_trip_and_loading(tmp_path, reduced):
    path = tmp_path / "gains.toml"
    path.write_text(tune.gains_toml([("a", reduced)]), encoding="utf-8")
    g = tune.load_gains(path)
    for key in ("ultimate_gain", "ultimate_period_s", "kp", "ki", "kp_pid", "ki_pid", "kd_pid"):
        assert g[key] == reduced[key]                          # repr() of a float round-trips exactly
    assert g["experiment"]["wheel"] == tune.ZN_WHEEL and g["label"] == "a"
    assert tune.load_gains(path, digest=reduced["experiment"]["inputs_digest"])["label"] == "a"
    with pytest.raises(ParamError, match="no entry"):
        tune.load_gains(path, digest="0" * 16)
    assert "date" not in tune.gains_toml([("a", reduced)]).lower()      # reproducible: no timestamps


def test_load_gains_errors(tmp_path, reduced):
    with pytest.raises(ParamError, match="not found"):
        tune.load_gains(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[gains]\nkp = 1.0\n", encoding="utf-8")
    with pytest.raises(ParamError, match="corrupt"):
        tune.load_gains(bad)
    neg = tmp_path / "neg.toml"
    neg.write_text(tune.gains_toml([("a", reduced)]).replace("\nkp = ", "\nkp = -"), encoding="utf-8")
    with pytest.raises(ParamError, match="kp"):
        tune.load_gains(neg)


def test_avg_pi_uses_the_file_gains():
    g = tune.load_gains()
    ctl = tune.make_tuned_controller("avg-pi", PARAMS, 0.01)
    assert ctl.loops[0].k0 == (g["kp"], g["ki"], 0.0)


def test_write_gains_file(tmp_path, shipped):
    """Writing the file again gives the shipped one within the stated reproducibility (not
    byte for byte: on another CPU the last digits differ)."""
    path = tmp_path / "g.toml"
    entries = tune.write_gains_file(study.tuning_sets(PARAMS), path)
    assert tune.load_gains(path)["ultimate_gain"] == entries[0][1]["ultimate_gain"]
    again = tomllib.loads(path.read_text(encoding="utf-8"))["tuned"]
    assert [e["label"] for e in again] == [e["label"] for e in shipped["tuned"]]
    for a, b in zip(again, shipped["tuned"]):
        assert a["experiment"]["inputs_digest"] == b["experiment"]["inputs_digest"]
        for key in ("ultimate_gain", "ultimate_period_s", "kp", "ki"):
            assert a["gains"][key] == pytest.approx(b["gains"][key], rel=tune.ZN_REPRODUCIBILITY), key


def test_gains_follow_the_parameter_set():
    """Another parameter set gets the gains of its own experiment (the paper tunes its PI on
    its own model): the default preset the file's, the paper's load split (rear wheel 21 kN
    at rest instead of 41 kN) its own, tuned at its own rear-wheel load; a change that the
    experiment does not see (sensor noise) keeps the digest, one that it does (brake lag)
    changes it."""
    from aeotts_mj.engines.model import statics
    from aeotts_mj.core.params import set_dotted
    assert tune.gains_for(PARAMS) == tune.load_gains()
    pm = preset("paper-model")
    g = tune.gains_for(pm)
    assert g["experiment"]["normal_load_N"] == statics(pm).tug_rear != tune.load_gains()["experiment"]["normal_load_N"]
    fresh = tune.run_ziegler_nichols(pm)
    assert (g["kp"], g["ki"], g["ultimate_period_s"]) == (fresh["kp"], fresh["ki"], fresh["ultimate_period_s"])
    assert tune.make_tuned_controller("avg-pi", pm, 0.01).loops[0].k0 == (g["kp"], g["ki"], 0.0)
    assert tune.inputs_digest(set_dotted(PARAMS, "sensors.wheel_speed_noise_std", 0.0)) == tune.inputs_digest(PARAMS)
    assert tune.inputs_digest(set_dotted(PARAMS, "brakes.tug_time_constant", 0.03)) != tune.inputs_digest(PARAMS)
