"""Braking runs with the tug not braking (``none``): physics checks against independent laws.

The three ``none`` runs are made once per module (each takes well under a second).
"""

from __future__ import annotations

import numpy as np
import pytest

from aeotts_mj.core import params as P
from aeotts_mj.loop import simulation as sim
from aeotts_mj.laws import tire
from aeotts_mj.core.params import longitudinal_masses


@pytest.fixture(scope="module")
def none_runs(paper):
    return {c: sim.Simulation(paper, c, "none", seed=1).run() for c in ("standard", "wet", "class-c")}


def _window(r):
    w = r.window()
    return {k: v[w] for k, v in r.columns.items()}


def test_none_runs_stop(none_runs):
    for c, r in none_runs.items():
        m = r.metrics()
        assert r.stopped and not r.partial, c
        assert m["braking_distance_m"] > 10.0, c


def test_peak_nlg_force_matches_rigid_coupling(none_runs, paper):
    """Rigid coupling (docs/model.md §10): with a common deceleration a = ΣF/(m1 + m2),
    Ft = m1·a − (F1 + F2) = (m1·F3 − m2·(F1 + F2))/(m1 + m2), from the forces the run applied."""
    m1, m2 = longitudinal_masses(paper)
    for c, r in none_runs.items():
        w = _window(r)
        f12 = w["tug_front_braking_force_N"] + w["tug_rear_braking_force_N"]
        rigid = (m1 * w["main_braking_force_N"] - m2 * f12) / (m1 + m2)
        peak, peak_rigid = np.max(np.abs(w["ft_N"])), np.max(np.abs(rigid))
        # the clamp mode (~2 Hz, damping ratio < 1 %) rings on top of the quasi-static
        # value; the aircraft's braking force rises over 1 s (two periods), so the
        # dynamic overshoot stays within 15 % of the peak
        assert peak == pytest.approx(peak_rigid, rel=0.15), c
        # the mean force over the stop is not affected by the ringing: 3 %
        assert np.mean(w["ft_N"]) == pytest.approx(np.mean(rigid), rel=0.03), c


def test_stopping_distance_agrees_with_work_energy(none_runs, paper):
    """½·m1·v1² + ½·m2·v2² at brake onset = work of the tyre braking forces on the
    translating bodies + the work of Ft between them, over the stop:
        ΔKE = −∫[(F1 + F2)·v1 + F3·v2 + Ft·(v1 − v2)] dt."""
    m1, m2 = longitudinal_masses(paper)
    for c, r in none_runs.items():
        w = _window(r)
        t = w["time_s"]
        v1, v2 = w["tug_speed_mps"], w["aircraft_speed_mps"]
        power = ((w["tug_front_braking_force_N"] + w["tug_rear_braking_force_N"]) * v1
                 + w["main_braking_force_N"] * v2 + w["ft_N"] * (v1 - v2))
        work = np.trapezoid(power, t)
        dke = 0.5 * m1 * (v1[0] ** 2 - v1[-1] ** 2) + 0.5 * m2 * (v2[0] ** 2 - v2[-1] ** 2)
        # samples every 10 ms of forces that vary on the 2 Hz clamp mode and the bristle
        # dynamics: the trapezoid rule is good to well under 1 %
        assert work == pytest.approx(dke, rel=0.01), c


def test_wet_stops_longer_than_dry(none_runs):
    assert (none_runs["wet"].metrics()["braking_distance_m"]
            > 1.05 * none_runs["standard"].metrics()["braking_distance_m"])


def test_aircraft_reaches_peak_slip_within_one_second(none_runs, paper):
    """The anti-skid: the main wheel's slip reaches the slip of peak friction 1 s after
    onset and stays there until the last metre."""
    for c, r in none_runs.items():
        cl = r.columns
        t, onset = cl["time_s"], r.brake_onset_s
        after = (t >= onset + paper.brakes.aircraft_ramp_time + 0.02) & (cl["aircraft_speed_mps"] > 1.0)
        v = cl["aircraft_speed_mps"][after]
        scale = 1.0 if c != "wet" else np.array([tire.surface_scale(x, paper.main_tire, paper.wet) for x in v])
        lam_peak = np.array([tire.peak(x, paper.main_tire, s)[0] for x, s in zip(v, np.broadcast_to(scale, v.shape))])
        # the servo puts the wheel at the target each step; the target is held over a
        # 10 ms control period while the speed falls by up to 0.06 m/s: 1 % of slip
        assert np.max(np.abs(cl["main_slip"][after] - lam_peak)) < 0.01, c
        ramp = (t > onset + 0.05) & (t < onset + paper.brakes.aircraft_ramp_time - 0.05)
        assert np.all(cl["main_slip"][ramp] < np.interp(t[ramp], t[after], cl["main_slip"][after])[0] + 0.01)


def test_last_metre_of_every_stop_is_quiet(none_runs):
    for c, r in none_runs.items():
        cl = r.columns
        x2 = cl["aircraft_x_m"]
        last = x2 >= x2[-1] - 1.0
        for wname in ("tug_front", "tug_rear", "main"):
            assert np.all(np.isfinite(cl[f"{wname}_braking_force_N"][last])), c
            assert np.all(np.abs(cl[f"{wname}_slip"][last]) <= 1.0 + 1e-9), c
        # the aircraft decelerates to rest: no speed reversal beyond a few cm/s
        assert np.min(cl["aircraft_speed_mps"][last]) > -0.05, c


def test_determinism_and_seeds(paper, tmp_path):
    a = sim.Simulation(paper, "standard", "none", seed=3).run(duration=1.5)
    b = sim.Simulation(paper, "standard", "none", seed=3).run(duration=1.5)
    c = sim.Simulation(paper, "standard", "none", seed=4).run(duration=1.5)
    ma, mb = a.metrics(), b.metrics()
    for k in ma:
        if k not in ("wall_time_s", "realtime_factor"):
            assert ma[k] == mb[k], k
    pa, pb = a.write_csv(tmp_path / "a.csv"), b.write_csv(tmp_path / "b.csv")
    assert pa.read_bytes() == pb.read_bytes()
    assert not np.array_equal(a.columns["tug_accel_meas_mps2"], c.columns["tug_accel_meas_mps2"])
    assert not np.array_equal(a.columns["tug_z_m"], c.columns["tug_z_m"])  # another runway


def test_divergence_is_reported_with_a_partial_result(paper, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    absurd = P.set_dotted(paper, "puhs.contact_stiffness", 1e13)
    s = sim.Simulation(absurd, "standard", "none", seed=1)
    with pytest.raises(sim.SimulationFailed) as info:
        s.run(duration=2.0)
    exc = info.value
    assert 0.0 < exc.time_s < 2.0
    r = exc.result
    assert r is not None and r.partial and r.failure
    path = r.write_csv(tmp_path / "x.csv")
    assert path.name.endswith(".partial.csv")
    assert path.read_text().startswith("# PARTIAL RESULT")
    assert np.all(np.isfinite(r.columns["ft_N"]))


def test_bad_run_inputs(paper):
    with pytest.raises(P.ParamError, match="unknown condition"):
        sim.Simulation(paper, "icy", "none")
    with pytest.raises(P.ParamError, match="unknown controller"):
        sim.Simulation(paper, "standard", "magic")
    with pytest.raises(P.ParamError, match="seed"):
        sim.Simulation(paper, "standard", "none", seed=-1)
    s = sim.Simulation(paper, "standard", "none", seed=1)
    with pytest.raises(P.ParamError, match="duration"):
        s.run(duration=-1.0)
