"""The sensing models (docs/sensing.md, issue 18 item 1): what the tug's computer receives.

* ``oracle`` gives the controller the true loads, surface and onset; ``onboard`` gives none
  of them (``Measurements.oracle`` None), the onset only once the tug knows it, and the
  main wheel's spin only through a data link, delayed by its latency.
* The onboard sensors' noise has the stated standard deviation and its own random stream
  (the accelerometer and wheel-speed noise of a seed do not change with the model).
* The onset detector's rule, and its bad input.
* The onboard estimator gives the load and friction estimates, the friction on its
  conservative prior while it is not excited.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj import Command, Controller
from aeotts_mj.control.onset import OnsetDetector
from aeotts_mj.control.estimator import UKFEstimator
from aeotts_mj.core.params import ParamError, apply_overrides
from aeotts_mj.core.presets import preset
from aeotts_mj.laws import tire
from aeotts_mj.laws.sensors import OnboardSensors
from aeotts_mj.loop.simulation import Simulation


def test_the_default_is_onboard_and_the_paper_model_oracle():
    """A real tug by default; the paper's model keeps the paper's assumption."""
    assert preset("paper").sensing.model == "onboard" and preset("b737-800").sensing.model == "onboard"
    assert preset("paper-model").sensing.model == "oracle"


def _onboard(**sensing):
    return apply_overrides(preset("paper"), {"sensing": {"model": "onboard", **sensing}})


class _Spy(Controller):
    """Records every Measurements and never brakes."""
    seen: list = []

    def step(self, m):
        _Spy.seen.append(m)
        return Command(0.0, 0.0)


@pytest.mark.parametrize("link", [False, True])
def test_onboard_measurements_hide_the_oracle(link):
    """Onboard: no oracle, the onset unknown (inf) until the tug knows it and never before
    the true onset; the main wheel's spin NaN without a link, finite with one."""
    p = _onboard(data_link=link)
    _Spy.seen = []
    Simulation(p, "standard", _Spy, 1).run(1.6)
    ms = _Spy.seen
    onset = p.sim.brake_onset
    assert all(m.oracle is None and m.sensing == "onboard" for m in ms)
    known = [m for m in ms if math.isfinite(m.t_onset)]
    assert known, "the onset was never known"
    assert all(m.t_onset >= onset - 1e-12 and m.t >= m.t_onset - 1e-12 for m in known)
    assert all(not math.isfinite(m.t_onset) for m in ms if m.t < onset)
    if link:
        # the tug knows the onset at the earlier of the link's report (after its latency, to
        # the control period) and its own detection
        assert known[0].t <= onset + p.sensing.link_latency + 1e-9
        assert known[0].t_onset <= onset + p.sensing.link_latency + 1e-9
        assert all(math.isfinite(m.omega_meas[2]) for m in ms)
    else:
        assert all(math.isnan(m.omega_meas[2]) for m in ms)


def test_oracle_measurements_carry_the_truth():
    p = preset("paper-model")                 # the paper's model keeps the paper's oracle
    _Spy.seen = []
    Simulation(p, "standard", _Spy, 1).run(0.3)
    assert all(m.oracle is not None and m.sensing == "oracle" and m.t_onset == p.sim.brake_onset
               for m in _Spy.seen)


def test_onboard_sensor_noise_and_link_latency():
    """Pressure noise σ_p within the sampling error of 20 000 draws (3/√(2n) relative on σ:
    0.015), torque = gain × sensed pressure exactly; the link delivers the reading of
    round(latency/T) periods ago."""
    sg = _onboard(data_link=True, link_latency=0.05, link_speed_noise_std=0.0).sensing
    gain = 4.0e-3
    s = OnboardSensors(sg, gain, 7, 0.01)
    p_true = 2.0e6
    reads = [s.brakes(p_true, 0.0) for _ in range(20000)]
    noise = np.array([r[0][0] - p_true for r in reads])
    assert abs(noise.std() / sg.brake_pressure_noise_std - 1.0) < 0.015
    assert abs(noise.mean()) < 4 * sg.brake_pressure_noise_std / math.sqrt(noise.size)
    assert all(r[1][0] == gain * r[0][0] for r in reads[:100])
    s = OnboardSensors(sg, gain, 7, 0.01)
    out = [s.main_wheel(float(k)) for k in range(20)]
    assert out[:5] == [0.0] * 5 and out[5:] == [float(k) for k in range(15)]


def test_the_link_leaves_the_other_sensors_noise_alone():
    """The data link draws from its own stream: the brake transducers' readings of a seed
    are the same, draw for draw, with the link on (read every period) as with it off."""
    sensors = [OnboardSensors(_onboard(data_link=link).sensing, 4.0e-3, 5, 0.01) for link in (False, True)]
    reads = [[], []]
    for k in range(50):
        for s, r in zip(sensors, reads):
            r.append(s.brakes(2.0e6, 1.0e6))
            s.main_wheel(70.0)
    assert reads[0] == reads[1]


class _F3Recorder(UKFEstimator):
    """The UKF, recording (t, F̂3) of every step."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.f3 = []

    def step(self, t, *args, **kwargs):
        e = super().step(t, *args, **kwargs)
        self.f3.append((t, e.F3))
        return e


def _braking_errors(link):
    """(F3 RMSE [N], towing-force RMSE [N]) of the onboard UKF over the first 0.5 s of
    braking (standard, opt-fuzzy, seed 1, stopped at 1.0 s), against the plant's forces."""
    p = _onboard(data_link=link)
    made = []

    def factory(params, period, statics):
        made.append(_F3Recorder(params, period, statics))
        return made[0]

    r = Simulation(p, "standard", "opt-fuzzy", 1, estimator_factory=factory).run(1.0)
    c = r.columns
    t, F3 = np.array(made[0].f3).T
    k = np.searchsorted(c["time_s"], t - 1e-9)
    # the estimate is the step mean: compare with the mean of the plant's force at both ends
    F3_true = 0.5 * (c["main_braking_force_N"][k] + c["main_braking_force_N"][k - 1])
    b = t >= p.sim.brake_onset
    return (float(np.sqrt(np.mean((F3 - F3_true)[b] ** 2))), r.metrics()["est_force_rmse_N"])


def test_the_data_link_makes_the_estimate_no_worse():
    """With the data link the onboard estimate of the aircraft's braking force F3 and of the
    towing force is no worse than without it, against the plant's true forces. Tolerance
    5 %: the two runs have the same noise (the link's own stream) and differ only by what
    the link brings, at most an earlier onset, which moves the trajectory but not the
    filter's accuracy. The tyre model on the link's 50 ms old wheel speed made both
    eight times worse on this case (F3 3.4 kN against 0.41, Ft 2.0 kN against 0.24;
    docs/sensing.md)."""
    (f3_off, ft_off), (f3_on, ft_on) = _braking_errors(False), _braking_errors(True)
    assert f3_on <= 1.05 * f3_off and ft_on <= 1.05 * ft_off, (f3_on, f3_off, ft_on, ft_off)


def test_the_sensing_model_leaves_the_seed_s_other_noise_alone():
    """The onboard sensors draw from their own stream: the accelerometer readings of a run
    before the brake onset (where both models' plants are the same) are identical."""
    oracle = apply_overrides(preset("paper"), {"sensing": {"model": "oracle"}})
    rs = [Simulation(p, "standard", "none", 3).run(0.4) for p in (oracle, _onboard())]
    a, b = (r.columns["tug_accel_meas_mps2"] for r in rs)
    assert np.array_equal(a, b)


def test_onset_detector_rule_and_bad_input():
    d = OnsetDetector(5e3, hold=2)
    assert d.step(0.1, None) == math.inf and d.step(0.2, 6e3) == math.inf   # one period is not enough
    assert d.step(0.3, 4e3) == math.inf                                   # the count restarts
    assert d.step(0.4, 6e3) == math.inf and d.step(0.5, 7e3) == 0.4        # two in a row: the first's time
    assert d.step(0.6, 0.0) == 0.4                                        # latched
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError):
            OnsetDetector(bad)
    with pytest.raises(ValueError):
        OnsetDetector(5e3, hold=0)
    with pytest.raises(ParamError):
        _onboard(onset_detect_force=-1.0)


@pytest.mark.slow
def test_onboard_estimates_loads_and_friction():
    """The estimate carries the load and friction estimates; the tug's load estimates are
    within 30 % of the plant's (the quasi-static model's error on class A is 15-21 kN RMS on
    loads of 40-200 kN, control/loads.py), and the friction scale sits on its conservative
    prior (the wet film's scale at the estimated speed, 0.72-0.75) while it is not excited."""
    p = _onboard()
    r = Simulation(p, "standard", "opt-fuzzy", 1).run(3.0)
    c = r.columns
    ok = np.isfinite(c["tug_front_load_est_N"])
    assert ok[1:].all()
    for w in ("tug_front", "tug_rear"):
        rel = np.abs(c[f"{w}_load_est_N"][ok] / c[f"{w}_normal_load_N"][ok] - 1.0)
        assert np.sqrt(np.mean(rel ** 2)) < 0.3, w
    prior = np.array([tire.surface_scale(max(v, 0.0), p.tug_tire, p.wet) for v in c["tug_speed_est_mps"]])
    # before its first excitation the estimate is the prior, carried as the prior rises by
    # about 4 % over the stop as the speed falls (the film's hydroplaning factor;
    # control/friction.py, (4)). The prior here is taken at the recorded speed estimate, the
    # estimator's at the speed it was given, up to a period apart: within 1e-3 (measured
    # 2.4e-4; lagging by τ = 1 s, as before the relaxation carried the prior, it was 3 %)
    excited = np.flatnonzero(c["friction_excited"] == 1.0)
    first = excited[0] if excited.size else len(c["time_s"])
    before = np.arange(len(ok)) < first
    assert before[ok].sum() > 50
    assert np.all(np.abs(c["tug_front_scale_est"][ok & before] / prior[ok & before] - 1.0) < 1e-3)


@pytest.mark.slow
def test_axle_deflection_sensors_bring_the_load_estimate_to_the_plant():
    """With the tyre-deflection sensors (σ_d = 0.5 mm, i.e. 2-2.5 kN through k1, k2) fused
    into the load model, the tug's load estimates come within 5 kN RMS of the plant's
    (measured 2.0 and 2.4 kN on a full standard stop, against 16 and 22 kN without them)."""
    r0 = Simulation(_onboard(), "standard", "opt-fuzzy", 1).run(3.0)
    r1 = Simulation(_onboard(axle_deflection=True), "standard", "opt-fuzzy", 1).run(3.0)
    for w in ("tug_front", "tug_rear"):
        e0, e1 = (r.columns[f"{w}_load_est_N"][1:] - r.columns[f"{w}_normal_load_N"][1:] for r in (r0, r1))
        rms0, rms1 = (float(np.sqrt(np.mean(e ** 2))) for e in (e0, e1))
        assert rms1 < 5e3 and rms1 < 0.3 * rms0, (w, rms0, rms1)


SLIP_BIAS_TOL = 1.0e-3
"""Largest mean error of the friction estimator's measured slip against the plant's mean slip
over the same step [-]: measured -3e-5 (std 1.0e-3 per step over ~250 steps, so the mean's
own noise is 6e-5); the slip formed with the speed at the step's start instead of its mean
was off by +3.3e-3 at 3 m/s², against slips of 0.005-0.02."""


@pytest.mark.slow
def test_friction_estimator_slip_is_unbiased_in_the_loop(monkeypatch):
    """The slip the friction estimator forms from the sensed wheel spin and the UKF's speed
    is the plant's mean slip of the step, without bias (SLIP_BIAS_TOL), on a braking stop
    with the deflection sensors (opt-fuzzy, standard, seed 1)."""
    from aeotts_mj.control import friction
    seen = []
    step = friction.FrictionEstimator.step

    def spy(self, *a, **k):
        e = step(self, *a, **k)
        seen.append((id(self), e.slip))
        return e
    monkeypatch.setattr(friction.FrictionEstimator, "step", spy)
    r = Simulation(_onboard(axle_deflection=True), "standard", "opt-fuzzy", 1).run(3.0)
    c = r.columns
    first = seen[0][0]
    lam = np.array([s for i, s in seen if i == first])       # the front wheel's, one per step
    n = min(len(lam), len(c["time_s"]) - 1)
    true = 0.5 * (c["tug_front_slip"][1:n + 1] + c["tug_front_slip"][:n])
    use = (c["time_s"][1:n + 1] > r.brake_onset_s + 0.2) & (c["tug_speed_mps"][1:n + 1] > 3.0) & np.isfinite(lam[:n])
    assert use.sum() > 100
    bias = float(np.mean(lam[:n][use] - true[use]))
    assert abs(bias) < SLIP_BIAS_TOL, bias


def test_clamp_load_cell_is_the_estimate_s_towing_force():
    """With the load cell the estimate's Ft is its reading: the plant's towing force plus
    white noise of σ = load_cell_noise_std (here 0, so equal to the plant's to rounding)."""
    r = Simulation(_onboard(clamp_load_cell=True, load_cell_noise_std=0.0), "standard", "none", 1).run(0.5)
    c = r.columns
    assert np.allclose(c["ft_est_N"][1:], c["ft_N"][1:], rtol=0.0, atol=1e-9 * np.abs(c["ft_N"]).max())
    s = OnboardSensors(_onboard(clamp_load_cell=True).sensing, 4e-3, 3, 0.01)
    reads = np.array([s.clamp_force(1e4) for _ in range(20000)]) - 1e4
    assert abs(reads.std() / 500.0 - 1.0) < 0.015        # 3/√(2n): the sampling error of σ


def test_friction_convergence_tool_counts_the_target():
    """tools/friction_convergence.py (the table of docs/sensing.md): a change counts as met
    at or under 0.3 s, None (never within 10 % before the stop) as never, per engine, share
    and condition; the slowest time ignores the nevers."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "tools" / "friction_convergence.py"
    spec = importlib.util.spec_from_file_location("friction_convergence", path)
    fc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fc)
    rows = [{"condition": "patch-wet", "seed": 1, "share": 0.0, "times": {"mujoco": [0.3], "analytic": [None]}},
            {"condition": "patch-wet", "seed": 2, "share": 0.0, "times": {"mujoco": [0.31], "analytic": [0.1]}},
            {"condition": "dry-to-wet", "seed": 1, "share": 0.0, "times": {"mujoco": [0.0, 2.0], "analytic": []}}]
    s = {(r["condition"], r["engine"]): r for r in fc.summarise(rows)}
    assert (s[("patch-wet", "mujoco")]["within_target"], s[("patch-wet", "mujoco")]["slowest_s"]) == (1, 0.31)
    assert (s[("patch-wet", "analytic")]["never"], s[("patch-wet", "analytic")]["slowest_s"]) == (1, 0.1)
    assert (s[("dry-to-wet", "mujoco")]["changes"], s[("dry-to-wet", "mujoco")]["within_target"]) == (2, 1)
    assert s[("dry-to-wet", "analytic")] == {"probe_share": 0.0, "condition": "dry-to-wet", "engine": "analytic",
                                              "changes": 0, "within_target": 0, "never": 0, "slowest_s": None}
    assert fc.main(["--share", "0"]) == 2
