"""Online friction estimation of the tug's tyres (control/friction.py, issue 18 item 3).

The references are independent of the estimator: the vectorised steady curve of
``laws/tire.py`` for h(s), central finite differences for its derivatives, the closed-form
least-squares posterior for the filter, and synthetic wheel data produced by the plant's
own dynamic kernel (``laws/lugre.py``: bristles at 1 ms, as the MuJoCo plant) with the
sensors' noise, whose true surface scale is known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj.control import friction as F
from aeotts_mj.core.params import FrictionEstimatorParams
from aeotts_mj.core.presets import preset
from aeotts_mj.laws import lugre
from aeotts_mj.laws import tire as T

P = preset()
TP = P.tug_tire
R1 = P.tug.wheel_radius
J3 = P.tug.wheel_inertia
PERIOD = P.sim.timestep * P.sim.control_substeps
SUB = P.sim.control_substeps
FP = FrictionEstimatorParams()
SIGMA_W = P.sensors.wheel_speed_noise_std
T_STEP = 0.8
"""Time of the surface change in the synthetic stops [s]."""


def synth(scale_of_t, lam_frac=0.9, lam_fixed=None, t_end=1.6, v0=40 / 3.6, decel=3.0, load=1.27e5,
          tau=0.05):
    """A braked wheel on the plant's dynamic LuGre kernel: prescribed speed (constant
    deceleration), slip tracking ``lam_frac`` of the current surface's peak slip (or
    ``lam_fixed``) with a first-order lag ``tau`` [s], exact bristles at the physics step;
    the brake torque is what the wheel equation needs for that motion (``lam_fixed`` may be
    a function of t returning a slip, or None for ``lam_frac`` of the peak). Rows of
    (t, v, ω, T_b, N, s_true) at the end of each control period."""
    s0, s1, s2, muc, dmu, ivs, psi, kap = lugre.constants(TP)
    h = PERIOD / SUB
    z = lam = t = 0.0
    omega_prev = v0 / R1
    rows = []
    for _ in range(int(round(t_end / PERIOD))):
        v_start = max(v0 - decel * t, 0.5)
        st = scale_of_t(t)
        fixed = lam_fixed(t) if callable(lam_fixed) else lam_fixed
        target = fixed if fixed is not None else lam_frac * T.peak(v_start, TP, st)[0]
        f_sum = 0.0
        for _ in range(SUB):
            v = max(v0 - decel * t, 0.5)
            lam += (target - lam) * -math.expm1(-h / tau)
            wR = v * (1.0 - lam)
            vr = wR - v
            g = lugre.stribeck_g(vr, st, muc, dmu, ivs, psi)
            beta = lugre.bristle_beta(vr, wR, g, s0, kap)
            z1, zbar = lugre.bristle_update_mean(z, vr, beta, h)
            f_sum += -(s0 * zbar + s1 * (z1 - z) / h + s2 * vr) * load
            z = z1
            t += h
        omega = wR / R1
        torque = (f_sum / SUB) * R1 - J3 * (omega - omega_prev) / PERIOD
        omega_prev = omega
        rows.append((t, v, omega, torque, load, st))
    return rows


def estimate(rows, prior=0.7, seed=1, load_bias=0.03, speed_bias=0.002):
    """Run the estimator on ``rows`` with the sensors' noise (σ_ω, the torque's 1 %), a
    biased load (+3 %, the order of the quasi-static load model's error) and a biased
    speed (+2 mm/s, the UKF's measured bias): (t, ŝ, excited, s_true) per period."""
    rng = np.random.default_rng(seed)
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, prior)
    out = []
    for t, v, om, tb, n, st in rows:
        e1, e2 = rng.normal(size=2)
        e = est.step(tb * (1.0 + FP.torque_rel_std * e2), om + SIGMA_W * e1, v + speed_bias,
                     n * (1.0 + load_bias))
        out.append((t, e.scale, float(e.excited), st, e.mu_peak, T.peak(v, TP, st)[1]))
    return np.array(out)


def wet_after_step(t):
    """Dry, then the wet film's scale at the synthetic stop's speed."""
    return 1.0 if t < T_STEP else float(T.surface_scale(40 / 3.6 - 3.0 * t, TP, P.wet))


# ------------------------------------------------------------------ (c) h and its derivatives
@pytest.mark.parametrize("v", [2.0, 5.0, 40 / 3.6])
@pytest.mark.parametrize("s", [0.3, 0.716, 1.0, 1.3])
def test_h_and_sensitivities_against_tire_curve_and_finite_differences(v, s):
    # h against the tyre module's vectorised curve (a separate implementation: z_ss = v_r/β):
    # equal to rounding, 1e-12; derivatives against central differences of that curve with
    # a step of 1e-6: truncation O(1e-12)·h''' and rounding 1e-16/1e-6 = 1e-10, so 1e-6
    # relative (plus 1e-9 absolute where the derivative is near 0 at the peak) is ample.
    lam_pk = T.peak(v, TP, s)[0]
    for lam in (1e-4, 0.005, 0.02, 0.5 * lam_pk, lam_pk, 1.5 * lam_pk, 0.9):
        h, dh_ds, dh_dl = F.steady_mu_sensitivity(lam, v, TP, s)
        assert h == pytest.approx(float(T.steady_mu_lumped(lam, v, TP, s)), rel=1e-12)
        e = 1e-6
        fd_s = (T.steady_mu_lumped(lam, v, TP, s + e) - T.steady_mu_lumped(lam, v, TP, s - e)) / (2 * e)
        fd_l = (T.steady_mu_lumped(lam + e, v, TP, s) - T.steady_mu_lumped(lam - e, v, TP, s)) / (2 * e)
        assert dh_ds == pytest.approx(float(fd_s), rel=1e-6, abs=1e-9)
        assert dh_dl == pytest.approx(float(fd_l), rel=1e-6, abs=1e-9)


def test_low_slip_slope_does_not_see_the_surface():
    # the key fact: the curve's slope at λ → 0 is σ0/κ + σ2·v (tire.slip_stiffness) on every
    # surface, and ∂h/∂s vanishes there; exact at λ = 0, so 1e-12.
    v = 40 / 3.6
    for s in (0.3, 0.716, 1.0):
        h, dh_ds, dh_dl = F.steady_mu_sensitivity(0.0, v, TP, s)
        assert (h, dh_ds) == (0.0, 0.0)
        assert dh_dl == pytest.approx(float(T.slip_stiffness(v, TP)), rel=1e-12)
    # and at a slip of 0.5 %, halving s changes μ by under 1 % (its elasticity there is
    # (s/μ)·∂μ/∂s < 0.1) while at the peak μ moves almost in proportion (elasticity > 0.8)
    for lam, lo, hi in ((0.005, 0.0, 0.1), (T.peak(v, TP, 1.0)[0], 0.8, 1.0)):
        h, dh_ds, _ = F.steady_mu_sensitivity(lam, v, TP, 1.0)
        assert lo <= dh_ds / h <= hi


def test_wheel_force_inverts_the_wheel_equation():
    # J·ω̇ = F·R − T_b with a constant force over the period: ω(k) = ω(k−1) + (F·R − T_b)·T/J
    Fx, tb, w0 = 4.0e4, 1.2e4, 28.0
    w1 = w0 + (Fx * R1 - tb) * PERIOD / J3
    assert F.wheel_force(tb, w0, w1, PERIOD, J3, R1) == pytest.approx(Fx, rel=1e-12)


def test_scalar_ekf_matches_least_squares_for_a_linear_measurement():
    # Q = 0 and h(x) = c·x: the Kalman posterior is the weighted least-squares solution
    # with the prior as one more observation (exact algebra, to rounding: 1e-12)
    rng = np.random.default_rng(3)
    x0, P0, c = 0.7, 0.09, 0.8
    z = c * 0.5 + 0.02 * rng.normal(size=40)
    R = rng.uniform(1e-4, 1e-3, size=40)
    f = F.ScalarEKF(x0, P0)
    for zi, ri in zip(z, R):
        f.predict(0.0)
        f.update(float(zi), lambda x: (c * x, c), float(ri))
    info = 1 / P0 + np.sum(c * c / R)
    x_ls = (x0 / P0 + np.sum(c * z / R)) / info
    assert f.x == pytest.approx(x_ls, rel=1e-12)
    assert f.P == pytest.approx(1 / info, rel=1e-12)


# ------------------------------------------------------------------ (a) convergence
@pytest.mark.parametrize("case", ["half", "wet"])
@pytest.mark.parametrize("seed", [1, 2])
def test_tracks_a_step_within_0p3_s(case, seed):
    # issue 18's target: within 10 % of the plant's scale (and peak μ) within 0.3 s of the
    # change, braking near the peak. The 3 % load bias and 2 mm/s speed bias fed in leave a
    # steady error of ≈ 3.5 %, so 10 % is the target itself, with room for the noise
    # (≈ 0.5 % rms here).
    sf = (lambda t: 1.0 if t < T_STEP else 0.5) if case == "half" else wet_after_step
    o = estimate(synth(sf), seed=seed)
    t, sh, ex, st = o[:, 0], o[:, 1], o[:, 2], o[:, 3]
    rel = np.abs(sh / st - 1.0)
    before = (t > 0.4) & (t < T_STEP)
    after = t >= T_STEP + 0.3
    assert np.all(ex[t > 0.2] == 1.0)                       # near the peak: always excited
    assert np.max(rel[before]) < 0.1
    assert np.max(rel[after]) < 0.1
    assert np.max(np.abs(o[after, 4] / o[after, 5] - 1.0)) < 0.1


def test_tracks_a_step_with_the_slip_held_on_the_dry_peak():
    # a controller that does not yet know of the change keeps the dry slip: the wheel is
    # then past the wet peak, still excited, and the estimate converges as fast (10 %, 0.3 s)
    lam = 0.9 * T.peak(10.0, TP, 1.0)[0]
    o = estimate(synth(lambda t: 1.0 if t < T_STEP else 0.5, lam_fixed=lam))
    t = o[:, 0]
    assert np.max(np.abs(o[t >= T_STEP + 0.3, 1] / o[t >= T_STEP + 0.3, 3] - 1.0)) < 0.1


# ------------------------------------------------------------------ (b) not excited
@pytest.mark.parametrize("lam", [0.005, 0.01, 0.02])
def test_low_slip_is_not_excited_and_holds_the_prior(lam):
    # the slip of follow-up braking on a dry runway (0.5-2.5 %): one period's measurement
    # gives s only to ≥ 0.15, above the 0.1 threshold, so no update is made and the
    # estimate is the prior exactly (the relaxation of a value onto itself: equality)
    o = estimate(synth(lambda t: 1.0, lam_fixed=lam, t_end=0.8), prior=0.7)
    assert np.all(o[:, 2] == 0.0)
    assert np.all(o[:, 1] == 0.7)


def test_unexcited_estimate_relaxes_to_the_prior():
    # after excitation at the dry peak, a period at low slip relaxes ŝ towards the prior by
    # exactly φ = exp(−T/τ) per period ((4)): after n periods (ŝ − s0)·φⁿ, to rounding
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, 0.7)
    rows = synth(lambda t: 1.0, t_end=0.5) + synth(lambda t: 1.0, lam_fixed=0.005, t_end=0.3)[1:]
    out = [est.step(tb, om, v, n) for _, v, om, tb, n, _ in rows]
    n_exc = 50
    assert out[n_exc - 1].excited and not any(e.excited for e in out[n_exc + 5:])
    k0 = next(i for i in range(n_exc, len(out)) if not out[i].excited)
    phi = math.exp(-PERIOD / FP.prior_relax_time)
    for k in range(k0, len(out)):
        expect = 0.7 + (out[k0 - 1].scale - 0.7) * phi ** (k - k0 + 1)
        assert out[k].scale == pytest.approx(expect, rel=1e-12)


def test_unexcited_estimate_below_the_prior_is_kept():
    # (4) is one-sided: grip learnt below the prior (a film deeper than the prior's) is
    # evidence, not forgotten: with a constant prior the estimate keeps its last excited
    # value exactly while P grows towards P0 = initial_std²
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, 0.7)
    rows = synth(lambda t: 0.5, t_end=0.5) + synth(lambda t: 0.5, lam_fixed=0.005, t_end=0.3)[1:]
    out = [est.step(tb, om, v, n) for _, v, om, tb, n, _ in rows]
    k0 = next(i for i in range(50, len(out)) if not out[i].excited)
    assert out[k0 - 1].scale < 0.6 and not any(e.excited for e in out[k0:])
    assert all(e.scale == out[k0 - 1].scale for e in out[k0:])      # constant prior: exact
    P_seq = [e.scale_var for e in out[k0 - 1:]]
    assert all(b > a for a, b in zip(P_seq, P_seq[1:])) and P_seq[-1] < FP.initial_std ** 2


def test_unexcited_estimate_is_carried_with_a_moving_prior():
    # the relaxation works on the surface relative to the prior: never excited, the estimate
    # is the prior of the period (rounding: 1e-12), however the prior moves with the speed;
    # above it, the excess ratio x/s0 − 1 decays by φ = exp(−T/τ) per period
    def prior(v):                                             # falls as the tug slows, as a film's does not
        return 0.6 + 0.01 * v

    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, prior)
    for _, v, om, tb, n, _ in synth(lambda t: 1.0, lam_fixed=0.005, t_end=0.6):
        e = est.step(tb, om, v, n)
        assert not e.excited and e.scale == pytest.approx(prior(v), rel=1e-12)
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, prior)
    rows = synth(lambda t: 1.0, t_end=0.5) + synth(lambda t: 1.0, lam_fixed=0.005, t_end=0.3)[1:]
    out = [est.step(tb, om, v, n) for _, v, om, tb, n, _ in rows]
    k0 = next(i for i in range(50, len(out)) if not out[i].excited)
    phi = math.exp(-PERIOD / FP.prior_relax_time)
    r0 = out[k0 - 1].scale / out[k0 - 1].prior - 1.0
    assert r0 > 0.1
    for k in range(k0, len(out)):
        assert out[k].scale / out[k].prior - 1.0 == pytest.approx(r0 * phi ** (k - k0 + 1), rel=1e-9)


def test_an_unseen_change_to_the_prior_s_film_is_tracked_within_0p3_s():
    # issue 18's target for the change no tyre can see: the wheel works at 90 % of the dry
    # peak slip until T_STEP, then at 0.5 % (its 50 ms lag passes the bend on the dry
    # surface for a few periods); 0.15 s later (three lags) the wet film arrives at that
    # slip, where no update is possible (the curve does not bend there). Forgetting alone
    # must bring the peak-μ estimate within 10 % of the plant's within 0.3 s of the change:
    # with prior_relax_time = 0.2 s the gap is 18 % at the change (part of the dry grip is
    # forgotten in the 0.15 s) and 0.18·e^(−0.3/0.2) = 4 % by then (measured 4.2 %); with
    # the former τ = 1 s it is still 19.6 % then, so the test tells them apart
    t_wet = T_STEP + 0.15

    def surface(t):
        return 1.0 if t < t_wet else float(T.surface_scale(40 / 3.6 - 3.0 * t, TP, P.wet))

    o = estimate(synth(surface, lam_fixed=lambda t: None if t < T_STEP else 0.005, t_end=T_STEP + 0.8),
                 prior=F.wet_prior(TP, P.wet))
    t, mu_est, mu_true = o[:, 0], o[:, 4], o[:, 5]
    assert o[t <= T_STEP, 2].sum() > 10                       # the dry peak was seen
    assert not o[t > t_wet - 1e-9, 2].any()                   # the wet film never is
    assert abs(mu_est[t <= T_STEP][-1] / mu_true[t <= T_STEP][-1] - 1.0) < 0.1
    just_after = (t >= t_wet) & (t < t_wet + 0.05)
    assert np.max(mu_est[just_after] / mu_true[just_after]) - 1.0 > 0.15    # a real change: 1.5 × the 10 %
    late = t >= t_wet + 0.3
    assert late.sum() > 20
    assert np.all(np.abs(mu_est[late] / mu_true[late] - 1.0) < 0.1)


def test_wet_prior_is_the_wet_film_scale():
    prior = F.wet_prior(TP, P.wet)
    for v in (0.0, 5.0, 40 / 3.6):
        assert prior(v) == float(T.surface_scale(v, TP, P.wet))
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, prior)
    e = est.step(0.0, 28.0, 40 / 3.6, 1.27e5)                # first period: no measurement yet
    assert e.scale == pytest.approx(float(T.surface_scale(40 / 3.6, TP, P.wet)), rel=1e-12)
    assert (e.slip_peak, e.mu_peak) == T.peak(40 / 3.6, TP, e.scale)


# ------------------------------------------------------------------ (d) bad inputs
@pytest.mark.parametrize("kw, name", [
    ({"torque": math.nan}, "torque"), ({"torque": -1.0}, "torque"), ({"omega": math.inf}, "omega"),
    ({"v": math.nan}, "v"), ({"load": -5.0}, "load"), ({"load": math.nan}, "load"),
    ({"load_std": -1.0}, "load_std")])
def test_bad_inputs_raise_a_clear_error(kw, name):
    est = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, 0.7)
    args = {"torque": 1e4, "omega": 28.0, "v": 11.0, "load": 1.2e5, **kw}
    with pytest.raises(ValueError, match=rf"friction estimator: {name} must"):
        est.step(**args)


@pytest.mark.parametrize("kw", [{"radius": 0.0}, {"period": math.nan}, {"inertia": -1.0}])
def test_bad_construction_raises(kw):
    args = {"tire": TP, "radius": R1, "inertia": J3, "period": PERIOD, "omega_std": SIGMA_W, "fp": FP,
            "prior": 0.7, **kw}
    with pytest.raises(ValueError, match="friction estimator: "):
        F.FrictionEstimator(**args)


# ------------------------------------------------------------------ (e) the compiled step
def _same(a: float, b: float) -> bool:
    """Bit for bit: equal, or both NaN."""
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.mark.skipif(not F.compiled_friction_available(P), reason="numba is not available")
@pytest.mark.parametrize("prior", ["wet", "dry", 0.9, 0.3, "callable"])
def test_compiled_step_equals_the_python_code(prior, monkeypatch):
    """The compiled step (friction._friction_step) against the Python code on 3000 random
    but physical periods: speeds 0-30.3 m/s (above the peak table's 30 m/s too), loads 0-250
    kN given or not with their std, torques 0-20 kN·m, slips from -5 % to 50 % around the
    surface's peak, locked wheels, the first period. Bit for bit, the same operations in the
    same order (the squares through pow as CPython's ``** 2``): tolerance 0, on every field
    and on the periods after (the state). Both excited and unexcited periods, estimates
    below and above the prior, and the table's edge must occur for the check to mean anything."""
    pr = {"wet": F.wet_prior(TP, P.wet), "dry": F.wet_prior(TP, None),
          "callable": lambda v: 0.8 - 0.01 * v}.get(prior, prior)
    comp = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, pr)
    monkeypatch.setenv("AEOTTS_KERNEL", "python")
    ref = F.FrictionEstimator(TP, R1, J3, PERIOD, SIGMA_W, FP, pr)
    assert comp.compiled and not ref.compiled
    rng = np.random.default_rng(7)
    seen = {"excited": 0, "quiet": 0, "below": 0, "above": 0, "off_table": 0}
    v = 12.0
    for i in range(3000):
        if i % 300 == 0:          # a new stop; the first starts above the peak table (its peak in ms a call)
            v = 30.3 if i == 0 else float(rng.uniform(0.0, 29.0))
        v = max(v - float(rng.uniform(0.0, 0.05)), -0.5)
        s_true = float(rng.choice([0.3, 0.7, 1.0, 1.3]))
        lam_pk = float(T.peak(min(max(v, 0.0), 29.0), TP, s_true)[0])
        lam = float(rng.choice([rng.uniform(-0.05, 0.5), rng.uniform(0.6, 1.1) * lam_pk]))
        omega = 0.0 if rng.random() < 0.03 else v * (1.0 - lam) / R1
        load = 0.0 if rng.random() < 0.02 else float(rng.uniform(2e4, 2.5e5))
        mu = F.steady_mu_sensitivity(min(max(lam, 0.0), 1.0), max(v, 0.0), TP, s_true)[0]   # inputs only
        torque = max(0.0, mu * load * R1 + float(rng.normal(0.0, 200.0)))
        load_std = None if rng.random() < 0.3 else float(rng.uniform(0.0, 0.05)) * load
        a = comp.step(torque, omega, v, load, load_std)
        b = ref.step(torque, omega, v, load, load_std)
        for f in ("scale", "scale_var", "excited", "mu_peak", "slip_peak", "prior", "mu_meas", "slip",
                  "meas_std_scale"):
            assert _same(getattr(a, f), getattr(b, f)), (i, f, getattr(a, f), getattr(b, f))
        seen["excited" if b.excited else "quiet"] += 1
        seen["below" if b.scale < b.prior else "above"] += b.scale != b.prior
        seen["off_table"] += v > T.PEAK_TABLE_V_MAX
    assert seen["off_table"] > 5 and all(n > 20 for f, n in seen.items() if f != "off_table"), seen


@pytest.mark.skipif(not F.compiled_friction_available(P), reason="numba is not available")
def test_the_self_check_catches_a_compiled_peak_that_is_not_the_controllers():
    """The compiled step's peak comes from controllers.py's curve kernels, which numba's cache
    does not watch: the self-check compares it with ``controllers._peak`` run in Python, bit
    for bit. It passes on the real kernel and fails on one whose μ* is off by one part in 1e15."""
    k, table = F._curve_constants(TP)
    kern = F._KERNEL[0]
    assert F._peak_self_check(kern, k, table)

    def off(*args):
        code = kern(*args)
        args[-1][3] *= 1.0 + 1e-15
        return code
    assert not F._peak_self_check(off, k, table)
