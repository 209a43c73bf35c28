"""The UKF state estimator (aeotts_mj/control/estimator.py).

A synthetic two-mass train with a known towing-force trajectory, the paper's accuracy on
simulated braking runs (tug not braking, and a tug braking with it), a 120 s tow without
a Cholesky failure, the recovery when one happens, the rate rule, determinism and the
cost of a step. The simulated runs take about a second each, the 120 s tow about ten.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aeotts_mj.control import estimator as E
from aeotts_mj.engines import model
from aeotts_mj.core import params as P
from aeotts_mj.loop import simulation as sim
from aeotts_mj.laws import tire
from aeotts_mj.control.interface import Command
from aeotts_mj.core.params import ParamError, longitudinal_masses
from aeotts_mj.core.result import force_extrema
from aeotts_mj.laws.sensors import accel_noise_std
from aeotts_mj.core.presets import preset

needs_numba = pytest.mark.skipif(not E.compiled_filter_available(), reason="numba is not installed")

PAPER_WORST_PCT = 2.7
"""The paper's worst estimator error at the force extrema (§4.1: 1.6, 1.2 and 2.7 %)."""


# ------------------------------------------------------------------ helpers
class RecordingEstimator:
    """The project's estimator, keeping every Estimate it returns."""

    def __init__(self, p, period, statics):
        self.inner = E.make_estimator(p, period, statics)
        self.estimates = []
        self.inputs = []

    def step(self, *args):
        self.inputs.append(args)
        est = self.inner.step(*args)
        self.estimates.append(est)
        return est


class FollowUpFeedForward:
    """A simple tug controller for the tests: brake force gain·m1·F̂3/m2, split by axle load.

    With gain 0.8 the tug brakes a little less than the aircraft asks for, so the towing
    force stays around 1e4 N (the regime of a follow-up braking controller) instead of the
    1e5 N of an unbraked tug.
    """

    def __init__(self, p, gain):
        self.m1, self.m2 = longitudinal_masses(p)
        self.gain = gain
        self.r_over_g = p.tug.wheel_radius / p.brakes.tug_torque_gain
        self.p_max = p.brakes.tug_pressure_max     # the actuator's clip, applied here (a command must be in range)

    def step(self, m):
        e = m.estimate
        if e is None or m.t < m.t_onset:
            return Command(0.0, 0.0)
        F = max(0.0, self.gain * self.m1 * e.F3 / self.m2)
        n1, n2 = m.oracle.normal_loads_N[0], m.oracle.normal_loads_N[1]
        f1 = F * n1 / (n1 + n2)
        return Command(min(f1 * self.r_over_g, self.p_max), min((F - f1) * self.r_over_g, self.p_max),
                       {"required_force_N": F})


def run_case(p, condition, seed=1, controller_factory=None, duration=None):
    holder = {}

    def factory(p_, period, statics):
        holder["est"] = RecordingEstimator(p_, period, statics)
        return holder["est"]

    s = sim.Simulation(p, condition, "none", seed=seed, estimator_factory=factory,
                       controller_factory=controller_factory)
    r = s.run(duration=duration)
    return r, holder["est"]


@pytest.fixture(scope="module")
def none_runs(paper):
    return {c: run_case(paper, c) for c in ("standard", "wet", "class-c")}


@pytest.fixture(scope="module")
def braked_run(paper):
    return run_case(paper, "standard",
                    controller_factory=lambda name, p, period: FollowUpFeedForward(p, 0.8))


# ------------------------------------------------------------- synthetic
def synthetic_train(p, statics, seed=7, duration=3.0, ft0=3.0e3):
    """A two-mass train coupled by the clamp's spring-damper, known exactly.

    The clamp starts deflected (Ft = ft0, so the estimator, which starts at Ft = 0, has to
    converge and then follow the 2 Hz ringing); the aircraft brakes from 0.5 s with a
    force ramping to 120 kN over 1 s; the tug's wheels roll without slip and without
    brakes (their tyres carry the wheels' spin-down force J3·ẍ1/R1² each); the main wheel
    turns at the slip of the steady lumped tyre curve for the aircraft's braking force.
    Integrated with semi-implicit Euler at 0.1 ms; sensed every 10 ms with the sensors'
    noise (accelerometers: the mean over the period, as sensors.py).
    """
    m1, m2 = longitudinal_masses(p)
    pu = p.puhs
    ca, cb = math.cos(math.radians(pu.front_angle)), math.cos(math.radians(pu.rear_angle))
    K = pu.contact_stiffness * (ca * ca + cb * cb)
    C = pu.contact_damping * (ca * ca + cb * cb)
    J3, R1, R2 = p.tug.wheel_inertia, p.tug.wheel_radius, p.gear.main_wheel_radius
    m1_eff = m1 + 2.0 * J3 / R1 ** 2
    rng = np.random.default_rng(seed)
    sa, sw = accel_noise_std(p.sensors, 0.01), p.sensors.wheel_speed_noise_std
    dt, period = 1.0e-4, 0.01
    sub = int(round(period / dt))
    v0 = p.sim.initial_speed
    v1 = v2 = v0
    x1 = x2 = 0.0
    q = ft0 / K                                     # clamp deflection x1 − x2 − rest [m]
    loads = (statics.tug_front, statics.tug_rear, statics.main_gear)
    rows = []
    t = 0.0
    for _ in range(int(round(duration / period))):
        v1s, v2s = v1, v2
        for _ in range(sub):
            F3 = 0.0 if t < 0.5 else 1.2e5 * min(1.0, (t - 0.5) / 1.0)
            Ft = K * q + C * (v1 - v2)
            a1 = -Ft / m1_eff
            a2 = (Ft - F3) / m2
            v1 += a1 * dt
            v2 += a2 * dt
            x1 += v1 * dt
            x2 += v2 * dt
            q += (v1 - v2) * dt
            t += dt
        Ft = K * q + C * (v1 - v2)
        lam, _ = tire.inverse_slip(F3, loads[2], v2, p.main_tire)
        om = (v1 / R1 + sw * rng.normal(), v1 / R1 + sw * rng.normal(),
              (1.0 - lam) * v2 / R2 + sw * rng.normal())
        acc = ((v1 - v1s) / period + sa * rng.normal(), (v2 - v2s) / period + sa * rng.normal())
        rows.append(dict(t=t, Ft=Ft, v1=v1, v2=v2, x1=x1, x2=x2, acc=acc, om=om, loads=loads))
    return rows


def test_synthetic_two_mass_estimate_converges_and_tracks(paper):
    statics = model.statics(paper)
    rows = synthetic_train(paper, statics)
    est = E.make_estimator(paper, 0.01, statics)
    out = [est.step(r["t"], r["acc"], r["om"], r["loads"], (0.0, 0.0), (1.0, 1.0, 1.0), r["t"] >= 0.5)
           for r in rows]
    t = np.array([r["t"] for r in rows])
    err = np.array([e.Ft - r["Ft"] for e, r in zip(out, rows)])
    verr = np.array([(e.v1 - r["v1"], e.v2 - r["v2"]) for e, r in zip(out, rows)])
    xerr = np.array([(e.x1 - r["x1"], e.x2 - r["x2"]) for e, r in zip(out, rows)])
    assert est.cholesky_resets == 0
    # starts 3 kN off; within 0.2 s it must be below 500 N (a fifth of the initial error,
    # twice the 260 N a single accelerometer sample resolves)
    assert np.max(np.abs(err[(t > 0.2) & (t < 0.3)])) < 500.0
    late = t > 0.3
    # tracking: the accelerometer alone gives m1·σ_a = 260 N per sample; the coupled model
    # must average it down (100-130 N measured), 200 N leaves margin for the noise draw
    assert np.sqrt(np.mean(err[late] ** 2)) < 200.0
    assert np.max(np.abs(err[late])) < 800.0        # three single-sample noise widths
    # the ringing is followed, not smoothed away: the estimate's swing around the
    # braking trend is within 10 % of the truth's (2 Hz, ±3 kN decaying)
    ring = (t > 0.3) & (t < 0.5)
    true_swing = np.ptp([r["Ft"] for r, m in zip(rows, ring) if m])
    est_swing = np.ptp([e.Ft for e, m in zip(out, ring) if m])
    assert est_swing == pytest.approx(true_swing, rel=0.10)
    # speeds: integrated accelerometers (0.2 mm/s per step of noise) held by the tyre's
    # slip: a few mm/s; distances over 3 s: a centimetre
    assert np.sqrt(np.mean(verr ** 2)) < 0.005
    assert np.max(np.abs(xerr)) < 0.02


# --------------------------------------------------------- simulated runs
def _extrema_errors(r):
    c, w = r.columns, r.window()
    ft, fe = c["ft_N"][w], c["ft_est_N"][w]
    idx = force_extrema(ft)
    return ft[idx], fe[idx] - ft[idx]


def test_standard_braking_meets_the_papers_accuracy(none_runs):
    r, _ = none_runs["standard"]
    m = r.metrics()
    assert r.stopped and not r.partial
    # the paper's worst error at the extrema of the towing force (§4.1); measured 0.9 %
    assert m["est_peak_force_error_pct"] <= PAPER_WORST_PCT
    # force RMSE over the stop: measured ~220 N (accelerometer noise m1·σ_a = 260 N per
    # sample, averaged by the clamp model, plus the tug's unobserved runway pitch); 400 N
    # catches a filter that stops averaging or a pitch correction of the wrong sign (~500 N)
    assert m["est_force_rmse_N"] < 400.0
    # speeds and distance 'essentially coinciding' (paper §4.1): measured ~2 mm/s, ~1 cm
    assert m["est_speed_rmse_mps"] < 0.01
    assert m["est_distance_error_m"] < 0.05


def test_wet_and_class_c_accuracy(none_runs):
    wet = none_runs["wet"][0].metrics()
    cc = none_runs["class-c"][0].metrics()
    # wet: the same sensors and pitch as standard, measured ~1 %
    assert wet["est_peak_force_error_pct"] <= PAPER_WORST_PCT
    assert wet["est_force_rmse_N"] < 400.0
    # class C: the project's Ft is the world-horizontal force H (plant.Ft, the force of the
    # paper's Eqs. 1-2), which the accelerometers observe; its tug-frame part differs by
    # F_GF·sin θ1 (3 mrad rms on class C, up to 7 kN), not observable with these sensors
    assert cc["est_force_rmse_N"] < 1500.0
    c, w = none_runs["class-c"][0].columns, none_runs["class-c"][0].window()
    est = none_runs["class-c"][1].estimates
    H_est = np.array([e.H for e in est])[w[1:]]
    H_true = c["ft_N"][1:][w[1:]]
    assert np.array_equal(H_est, np.array([e.Ft for e in est])[w[1:]])
    assert np.sqrt(np.mean((H_est - H_true) ** 2)) < 500.0  # measured 217 N
    for m in (wet, cc):
        assert m["est_speed_rmse_mps"] < 0.01
        assert m["est_distance_error_m"] < 0.05


def test_tyre_force_estimates(none_runs, braked_run):
    """F1, F2 by the wheel equation with the known brake torques; F3 fused."""
    for r, rec in (none_runs["standard"], braked_run):
        c, w = r.columns, r.window()[1:]
        est = rec.estimates
        for name, attr in (("tug_front", "F1"), ("tug_rear", "F2")):
            e = np.array([getattr(x, attr) for x in est]) - c[f"{name}_braking_force_N"][1:]
            # wheel-speed noise through (2): J3·√2·σ_ω/(T·R1) = 57 N; 150 N allows the
            # force's own change within a step
            assert np.sqrt(np.mean(e[w] ** 2)) < 150.0, name
        e3 = np.array([x.F3 for x in est]) - c["main_braking_force_N"][1:]
        # aircraft accelerometer m2·σ_a = 1.25 kN, against 20 kN from the tyre model at
        # small slip; measured ~2.7 kN against the end-of-period force that the force
        # rises past within a step (3 kN in the brake ramp)
        assert np.sqrt(np.mean(e3[w] ** 2)) < 5.0e3


def test_estimator_with_the_tug_braking(braked_run):
    """Follow-up braking keeps Ft near 1e4 N: small extrema are the hard case."""
    r, rec = braked_run
    m = r.metrics()
    assert 1.0e4 < m["peak_nlg_force_N"] < 5.0e4          # the regime this test is about
    # absolute accuracy is what carries over (measured RMSE ~200 N, worst error at an
    # extremum ~400 N); relative errors at the smallest extrema (4 kN) are then ~10 %
    assert m["est_force_rmse_N"] < 350.0
    ft, err = _extrema_errors(r)
    assert np.max(np.abs(err)) < 1000.0
    big = np.abs(ft) > 1.0e4
    assert np.all(np.abs(err[big]) / np.abs(ft[big]) < 0.05)
    assert m["est_speed_rmse_mps"] < 0.01
    assert rec.inner.cholesky_resets == 0


# --------------------------------------------------------- robustness
def test_120_s_tow_has_no_cholesky_failure_and_bounded_covariance(paper):
    """120 s of constant-speed towing on the class C runway (1.3 km, synthesised)."""
    p = P.apply_overrides(paper, {"runway": {"length": 1500.0},
                                  "sim": {"brake_onset": 1000.0, "max_duration": 130.0}})
    diag, eig_min = [], []

    def factory(p_, period, statics):
        est = E.make_estimator(p_, period, statics)
        inner = est.step

        def step(*a):
            out = inner(*a)
            diag.append(np.diag(est.ukf.P).copy())
            eig_min.append(np.linalg.eigvalsh(est.ukf.P)[0])
            return out

        est.step = step
        factory.est = est
        return est

    s = sim.Simulation(p, "class-c", "none", seed=1, estimator_factory=factory)
    r = s.run(duration=120.0)
    est = factory.est
    assert r.columns["time_s"][-1] == pytest.approx(120.0)
    assert est.cholesky_resets == 0
    D = np.array(diag)
    assert np.all(np.isfinite(D)) and min(eig_min) > 0.0
    # bounded: the force variance never above its start (2 kN)², the speeds' below
    # (3 mm/s)² (the main tyre's slip holds them), the positions' growth exactly the
    # dead reckoning's q_x²·t (they are observed by nothing)
    assert D[:, 0].max() <= E.P_FLOOR[0, 0] * 1.0001
    assert D[:, 1:3].max() < (3.0e-3) ** 2
    qx2 = paper.estimator.position_process_std ** 2
    assert D[-1, 3:].max() < 1.1 * (E.P_FLOOR[3, 3] + qx2 * 120.0) + 1e-6
    c = r.columns
    for name in ("tug", "aircraft"):
        verr = c[f"{name}_speed_est_mps"][1:] - c[f"{name}_speed_mps"][1:]
        # integrated accelerometers alone would drift by σ_a·T·√N = 2 cm/s (1σ) over
        # 12000 steps; the main tyre's slip holds the speeds: measured 2-3 mm/s rms
        assert np.sqrt(np.mean(verr ** 2)) < 0.005, name
        # the bumps of class C pitch the tug, which the clamp model (4) only partly
        # knows (pitch rate from the loads): transient errors up to ~2 cm/s of ẋ1
        assert np.max(np.abs(verr)) < 0.03, name


@pytest.mark.parametrize("compiled", [False, pytest.param(True, marks=needs_numba)])
def test_cholesky_failure_is_recovered_and_counted(paper, compiled):
    statics = model.statics(paper)
    rows = synthetic_train(paper, statics, duration=0.5)
    est = E.make_estimator(paper, 0.01, statics, compiled=compiled)
    args = lambda r: (r["t"], r["acc"], r["om"], r["loads"], (0.0, 0.0), (1.0, 1.0, 1.0), False)  # noqa: E731
    for r in rows[:20]:
        est.step(*args(r))
    assert est.cholesky_resets == 0
    bad = est.ukf.P.copy()
    bad[1, 1] = -1.0                                   # not positive definite
    est.ukf.P = bad
    e = est.step(*args(rows[20]))
    assert est.cholesky_resets == 1
    assert all(math.isfinite(v) for v in e)
    assert np.all(np.linalg.eigvalsh(est.ukf.P) > 0.0)
    assert abs(e.Ft - rows[20]["Ft"]) < 3.0e3          # back within the floor's 2 kN (1.5σ)
    for r in rows[21:]:
        e = est.step(*args(r))
    assert est.cholesky_resets == 1
    assert abs(e.Ft - rows[-1]["Ft"]) < 600.0          # converged again within 0.3 s


# ------------------------------------------------------------------ rate
@pytest.mark.parametrize("rate, substeps", [(50.0, 10), (150.0, 10), (200.0, 10), (75.0, 5)])
def test_invalid_rate_raises_param_error(paper, rate, substeps):
    """Below 100 Hz, above the control rate, or not an integer fraction of it."""
    # params.validate refuses these at load already; the estimator checks the period it is
    # actually given, so build the set past the validation
    p = dataclasses.replace(paper, estimator=dataclasses.replace(paper.estimator, rate=rate),
                            sim=dataclasses.replace(paper.sim, control_substeps=substeps))
    with pytest.raises(ParamError) as info:
        E.make_estimator(p, p.sim.timestep * substeps, model.statics(p))
    msg = str(info.value)
    assert "estimator.rate" in msg and "\n" not in msg
    with pytest.raises(ParamError):
        P.validate(p)


def test_estimator_rate_below_the_control_rate_runs_every_kth_call(paper):
    p = P.apply_overrides(paper, {"estimator": {"rate": 100.0}, "sim": {"control_substeps": 5}})
    r, rec = run_case(p, "standard", duration=1.5)
    est = rec.inner
    assert est.decimation == 2
    assert est.steps == len(rec.estimates) // 2
    m = r.metrics()
    # held estimates are moved on by the accelerometers between UKF steps
    assert m["est_speed_rmse_mps"] < 0.01
    assert m["est_force_rmse_N"] < 600.0


def test_noise_free_error_shrinks_with_the_estimator_step():
    """With both sensors noise-free, what is left of the force error is the estimator's
    model of the plant. Run at T = 10 and 2 ms (control and estimator together, tug not
    braking so that the trajectory is the same), it must shrink with T: an error of the
    models that does not vanish with the step (a wrong mass or tyre force in Eq. 1: a 1 %
    error of m1 makes it 610 N at 10 ms) would leave the ratio near 1. Terms that enter
    through the window over one step (the clamp's K·ℓ·θ̇1 in Eqs. 4-6) are of first order
    in T by construction and not caught here. Measured (paper-model, seed 1): 65 N and
    20 N, ratio 0.31 against 0.2 for an error of first order in T; the bound 0.5 sits
    between the two cases. The bound of 100 N at 10 ms is the measured 65 N with half
    again for margin, six times below the planted mass error. In a braked run this floor
    is 27 N at 10 ms (1.6 % by docs/cli.md's measure), 15 N at 5 ms and 7 N at 2 ms (README,
    Results)."""
    base = preset("paper-model")
    clean = {"accel_noise_density": 0.0, "wheel_speed_noise_std": 0.0}
    rmse = {}
    for substeps in (10, 2):
        p = P.apply_overrides(base, {
            "sensors": clean, "sim": {"control_substeps": substeps},
            "estimator": {"rate": 1.0 / (substeps * base.sim.timestep)}})
        r, _ = run_case(p, "standard")
        rmse[substeps] = r.metrics()["est_force_rmse_N"]
    assert rmse[10] < 100.0, rmse
    assert rmse[2] / rmse[10] < 0.5, rmse


# ------------------------------------------------------------ determinism
def test_same_seed_gives_identical_estimates(paper):
    cols = ("ft_est_N", "tug_speed_est_mps", "aircraft_speed_est_mps", "tug_x_est_m", "aircraft_x_est_m")
    a = sim.Simulation(paper, "standard", "none", seed=3).run(duration=1.5).columns
    b = sim.Simulation(paper, "standard", "none", seed=3).run(duration=1.5).columns
    c = sim.Simulation(paper, "standard", "none", seed=4).run(duration=1.5).columns
    for k in cols:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert not np.array_equal(a["ft_est_N"], c["ft_est_N"], equal_nan=True)


# ------------------------------------------------- the batched filter
def _stock_filter(est):
    """filterpy's own sigma points and UKF with the per-point models, in est's state."""
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
    ep = est.params.estimator
    pts = MerweScaledSigmaPoints(5, alpha=ep.alpha, beta=ep.beta, kappa=ep.kappa, sqrt_method=E._chol_upper)
    ukf = UnscentedKalmanFilter(5, 2, est.T, hx=est.hx, fx=est.fx, points=pts, sqrt_fn=E._chol_upper)
    ukf.x, ukf.P, ukf.Q, ukf.R = est.ukf.x.copy(), est.ukf.P.copy(), est.Q, est.R
    return ukf


@pytest.mark.parametrize("compiled", [False, pytest.param(True, marks=needs_numba)])
def test_batched_filter_equals_filterpy(none_runs, braked_run, paper, compiled):
    """Replaying a run's inputs, the estimator with the batched sigma points and models
    (filterpy's, batched, and the compiled kernel) gives what filterpy's stock UKF with the
    per-point fx, hx gives: the same arithmetic in another order, so round-off only.
    Measured: batched 1e-13 relative; compiled against batched 9e-8 N of Ft on the
    class C tow (forces up to 1e5 N; the sigma-point weights 10 and −96 amplify the
    round-off of the sums a hundredfold), 3e-12 m/s of the speeds: far inside
    rel 1e-9 / abs 1e-6 N, while a wrong term of a model is off by newtons."""
    statics = model.statics(paper)
    for _, rec in (none_runs["class-c"], braked_run):
        a = E.make_estimator(paper, 0.01, statics, compiled=compiled)
        b = E.make_estimator(paper, 0.01, statics, compiled=False)
        b.ukf = _stock_filter(b)
        assert isinstance(a.ukf, E.CompiledUKF) == compiled
        assert type(a.ukf).__dict__.get("update") is not type(b.ukf).update
        for args in rec.inputs:
            ea, eb = a.step(*args), b.step(*args)
            for f in ("Ft", "v1", "v2", "x1", "x2", "F3"):
                x, y = getattr(ea, f), getattr(eb, f)
                assert x == pytest.approx(y, rel=1e-9, abs=1e-6), (f, args[0])
        assert np.allclose(a.ukf.P, b.ukf.P, rtol=1e-8, atol=1e-12)


def test_batched_models_equal_the_per_point_models(braked_run, paper):
    """fx_batch, hx_batch and the tyre model over many speeds against fx, hx, _f3 per point,
    in each of the three contact states of the clamp."""
    _, rec = braked_run
    est = E.make_estimator(paper, 0.01, model.statics(paper))
    for args in rec.inputs[:150]:
        est.step(*args)
    rng = np.random.default_rng(2)
    x = est.ukf.x
    for mode in (0, 1, 2):
        est.mode = mode
        sig = x + rng.normal(size=(11, 5)) * np.array([300.0, 1e-3, 1e-3, 1e-3, 1e-3])
        fx = np.array([est.fx(r, est.T) for r in sig])
        hx = np.array([est.hx(r) for r in sig])
        # round-off of the same sums in another order, at forces of 1e4 N
        assert np.allclose(est.fx_batch(sig, est.T), fx, rtol=1e-13, atol=1e-9)
        assert np.allclose(est.hx_batch(sig), hx, rtol=1e-12, atol=1e-12)
        half = 0.5 * est.T                  # the affine map holds for any step length
        assert np.allclose(est.fx_batch(sig, half), np.array([est.fx(r, half) for r in sig]),
                           rtol=1e-13, atol=1e-9)


def test_tyre_observer_is_the_step_mean_of_the_lumped_lugre(braked_run, paper):
    """(3) against an independent numerical integration of the lumped bristle model at frozen
    slip velocity over one step, dz/dt = v_r − β·z, F = −N3·(σ0·z + σ1·ż + σ2·v_r), with g
    from Table 2's constants: the step mean of F and z(T), for speeds around the current
    one (free rolling to deep slip). LSODA at rtol 1e-11: 1e-7 relative is round-off of the
    quadrature, while a wrong sign or a missing term of (3) is off by percent."""
    from scipy.integrate import solve_ivp
    _, rec = braked_run
    est = E.make_estimator(paper, 0.01, model.statics(paper))
    for args in rec.inputs[:150]:
        est.step(*args)
    mt, T = paper.main_tire, est.T
    wR, z0, N3, sc = est.wR3, est.zb, est.N3, est.scale3
    v2s = (est.ukf.x[2] + np.array([-0.3, -0.01, 0.0, 0.01, 0.3, 2.0])).tolist()
    ends: list[float] = []
    F_many = est._f3_many(v2s, 0.0, ends)
    for v2, F, zT in zip(v2s, F_many, ends):
        vr = wR - v2
        g = sc * (mt.mu_c + (mt.mu_s - mt.mu_c) * math.exp(-(abs(vr) / mt.v_s) ** mt.psi))
        beta = mt.sigma0 * abs(vr) / g + mt.kappa * abs(wR)

        def rhs(t, y):
            zdot = vr - beta * y[0]
            return [zdot, -N3 * (mt.sigma0 * y[0] + mt.sigma1 * zdot + mt.sigma2 * vr)]

        sol = solve_ivp(rhs, (0.0, T), [z0, 0.0], method="LSODA", rtol=1e-11, atol=1e-14)
        assert F == pytest.approx(sol.y[1, -1] / T, rel=1e-7, abs=1e-6)
        assert zT == pytest.approx(sol.y[0, -1], rel=1e-7, abs=1e-15)
        assert est._f3(v2) == (F, zT)        # the single-speed call is the same loop


def test_one_contact_state_per_step(braked_run, paper):
    """Every sigma point of a step uses the prior mean's contact state: the process model is
    then affine, and a sigma-point set around a baffle's lift-off cannot blow up P."""
    _, rec = braked_run
    est = E.make_estimator(paper, 0.01, model.statics(paper))
    for args in rec.inputs[:150]:
        est.step(*args)
    Ft = est.ukf.x[0]
    lift = next(f for f in np.linspace(Ft, Ft + 5e5, 20001) if est._contact(f) != est._contact(Ft))
    sig = np.tile(est.ukf.x, (11, 1))
    sig[:, 0] = lift + np.linspace(-2e3, 2e3, 11)     # across the lift-off
    est.mode = est._contact(Ft)
    out = est.fx_batch(sig, est.T)
    # affine in Ft: equal steps in, equal steps out (to round-off at 1e5 N)
    d = np.diff(out[:, 0])
    assert np.allclose(d, d[0], rtol=1e-9)


def test_batched_sigma_points_equal_filterpy():
    from filterpy.kalman import MerweScaledSigmaPoints
    ours_cls, _ = E._filter_classes()
    rng = np.random.default_rng(0)
    L = rng.normal(size=(5, 5))
    P = L @ L.T + 5.0 * np.eye(5)
    x = rng.normal(size=5)
    a = ours_cls(5, alpha=0.1, beta=2.0, kappa=0.0, sqrt_method=E._chol_upper).sigma_points(x, P)
    b = MerweScaledSigmaPoints(5, alpha=0.1, beta=2.0, kappa=0.0, sqrt_method=E._chol_upper).sigma_points(x, P)
    assert np.array_equal(a, b)                 # the same operations: bit for bit


def test_closed_form_inverse():
    S = np.array([[4.0, 1.0], [1.0, 3.0]])
    assert np.allclose(E._inv2(S), np.linalg.inv(S), rtol=1e-15)
    with pytest.raises(np.linalg.LinAlgError):
        E._inv2(np.array([[1.0, 2.0], [2.0, 4.0]]))
    with pytest.raises(np.linalg.LinAlgError):
        E._inv2(np.array([[np.nan, 0.0], [0.0, 1.0]]))


def test_compiled_filter_falls_back_with_one_line_without_numba(paper, monkeypatch, capsys):
    """No numba (an import that fails): one line on stderr, and filterpy's batched filter runs."""
    from aeotts_mj.core import compiled
    from aeotts_mj.core.lazy import LazyModule
    monkeypatch.setattr(compiled, "numba", LazyModule("aeotts_no_such_module_numba"))
    monkeypatch.setattr(compiled, "_BUILT", {})
    monkeypatch.setattr(E, "_KERNEL", [None])
    monkeypatch.setattr(E, "_TYRE", [None])
    est = E.make_estimator(paper, 0.01, model.statics(paper), compiled=True)
    E.make_estimator(paper, 0.01, model.statics(paper), compiled=True)   # said once only
    assert not isinstance(est.ukf, E.CompiledUKF)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "compiled UKF is not available" in err


def test_kernel_switch_by_environment(paper, monkeypatch):
    from aeotts_mj.core.compiled import KERNEL_ENV
    monkeypatch.setenv(KERNEL_ENV, "python")
    assert not isinstance(E.make_estimator(paper, 0.01, model.statics(paper)).ukf, E.CompiledUKF)


@needs_numba
def test_compiled_tyre_model_equals_the_python_one(braked_run, paper):
    """The compiled kernel's tyre model (3) against ``_f3_many``, the reference (itself
    checked against a quadrature above), over free rolling to deep slip, with scale 0 (the
    floor of g) and a bristle deflection from a real run. The same IEEE operations in the
    same order; only exp, expm1 and pow come from two libm call sites, so 1e-14 relative
    (a few ulps) is the bound, where a changed term or floor is off by far more."""
    _, rec = braked_run
    est = E.make_estimator(paper, 0.01, model.statics(paper), compiled=True)
    for args in rec.inputs[:150]:
        est.step(*args)
    tyre = E._TYRE[0]
    for scale in (0.0, 0.3, 1.0):
        est.scale3 = scale
        c = est._kernel_inputs()
        v2s = (est.wR3 + np.array([-3.0, -0.3, -1e-3, -1e-9, 0.0, 1e-9, 1e-3, 0.3, 3.0])).tolist()
        ends: list[float] = []
        ref = est._f3_many(v2s, 0.0, ends)
        for v2, F, zT in zip(v2s, ref, ends):
            Fc, zc = tyre(c, v2)
            assert Fc == pytest.approx(F, rel=1e-14, abs=1e-9), (scale, v2)
            assert zc == pytest.approx(zT, rel=1e-14, abs=1e-18), (scale, v2)
