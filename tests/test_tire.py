"""Tests of aeotts_mj/laws/tire.py: the LuGre tyre (lumped and distributed), wet film, peak, inverse.

Parameters come from the dataclasses of params.py (never re-typed); variants are made
with ``dataclasses.replace``. Every tolerance says why it has its size.
"""

from __future__ import annotations

import dataclasses
import math
import timeit

import numpy as np
import pytest
from hypothesis import given, settings, strategies as hst
from scipy.integrate import quad, solve_ivp

from aeotts_mj.laws import tire as T
from aeotts_mj.core.params import G, Params

P = Params()
TIRES = {"tug": P.tug_tire, "main": P.main_tire}
V40 = P.sim.initial_speed                    # 40 km/h, the paper's initial speed
HYP = settings(deadline=None, max_examples=150, derandomize=True, database=None)
RNG_SEED = 20251213


def _speeds(tire, n=9):
    """Speeds from v_eps to 30 m/s, log-spaced, plus 40 km/h."""
    return np.r_[np.geomspace(tire.v_eps, 30.0, n), V40]


# ================================================================ Stribeck and kinematics
@pytest.mark.parametrize("name", TIRES)
def test_stribeck_even_with_static_and_coulomb_limits(name):
    t = TIRES[name]
    v = np.linspace(0.0, 200.0, 2001)
    g = T.stribeck(v, t, 0.7)
    np.testing.assert_array_equal(g, T.stribeck(-v, t, 0.7))                 # even: |v_r| only, exact
    assert g[0] == pytest.approx(0.7 * t.mu_s, rel=1e-15)                     # exp(0) = 1: rounding only
    assert np.all(np.diff(g) < 0)                                            # strictly falling in |v_r|
    # far along the curve exp(-|v/vs|^ψ) is below 2e-3 at 200 m/s: g within that of μc
    assert g[-1] == pytest.approx(0.7 * t.mu_c, abs=0.7 * (t.mu_s - t.mu_c) * math.exp(-(200 / t.v_s) ** t.psi) * 1.01)


def test_slip_kinematics_invert_slip_ratio():
    t = P.tug_tire
    lam = np.linspace(0.0, 1.0, 11)[:, None]
    v = np.array([0.0, 0.5 * t.v_eps, t.v_eps, 1.0, V40])[None, :]
    v_r, wR = T.slip_kinematics(lam, v, t)
    # λ = (v − ωR)/max(v, v_eps) is recovered up to a few ulps of the subtraction
    np.testing.assert_allclose(T.slip_ratio(v, wR, t), np.broadcast_to(lam, v_r.shape), rtol=0, atol=1e-14)
    np.testing.assert_allclose(v_r, wR - v, rtol=0, atol=1e-14)             # v_r = ωR − v
    # distributed slip s = |v_r|/|ωR| = λ/(1 − λ) above v_eps (rounding only)
    lam_in = lam[1:-1, 0]
    np.testing.assert_allclose(np.abs(v_r[1:-1, -1]) / np.abs(wR[1:-1, -1]), lam_in / (1 - lam_in), rtol=1e-13)


# ================================================================ symmetry
def test_force_is_exactly_odd_in_slip_velocity_at_given_abs_omega_R():
    """μ(−z, −v_r, ±ωR) = −μ(z, v_r, ωR); likewise ż, the z update and z_ss.

    Exact equality (no tolerance): IEEE negation is exact, g and β depend on |v_r| and
    |ωR| only, and every other operation is sign-symmetric. (The force is *not* odd in λ
    at a given v: a driven wheel at slip −λ spins faster than a braked one at λ.)
    """
    rng = np.random.default_rng(RNG_SEED)
    t = P.tug_tire
    z = rng.normal(0, 5e-3, 500)
    v_r = rng.normal(0, 3.0, 500)
    wR = rng.uniform(-12, 12, 500)
    s = rng.uniform(0.0, 1.2, 500)
    for f in (T.lumped_mu, T.bristle_rate):
        a = f(z, v_r, wR, t, s)
        np.testing.assert_array_equal(f(-z, -v_r, wR, t, s), -a)
        np.testing.assert_array_equal(f(-z, -v_r, -wR, t, s), -a)
    a = T.bristle_step(z, v_r, wR, 2e-3, t, s)
    np.testing.assert_array_equal(T.bristle_step(-z, -v_r, -wR, 2e-3, t, s), -a)
    np.testing.assert_array_equal(T.steady_z(-v_r, wR, t, s), -T.steady_z(v_r, wR, t, s))


# ================================================================ steady states
@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_zero_force_at_zero_slip_and_g_when_locked(name, model):
    t = TIRES[name]
    v = _speeds(t)[:, None]
    s = np.array([0.05, 0.5, 1.0, 1.5])[None, :]
    assert np.all(T.steady_mu(0.0, v, t, s, model) == 0.0)                   # exactly: z_ss = 0/β = 0
    v_ref = np.maximum(v, t.v_eps)
    locked = T.stribeck(-v_ref, t, s) + t.sigma2 * v_ref
    # at λ = 1: ωR = 0, lumped β = σ0|v_r|/g and distributed b = ∞, so μ_b = g + σ2·v (rounding only)
    np.testing.assert_allclose(T.steady_mu(1.0, v, t, s, model), locked, rtol=1e-14)
    # approaching lock the distributed curve tends to g + σ2·v: 1 − A·R(n) ≈ 1 − A·P_1/b² with b ~ 1e8
    lam = 1 - 1e-8
    np.testing.assert_allclose(T.steady_mu(lam, v, t, s, model), T.stribeck(-lam * v_ref, t, s)
                               + t.sigma2 * lam * v_ref, rtol=1e-6)


@pytest.mark.parametrize("name", TIRES)
def test_lumped_steady_state_is_the_closed_form(name):
    """μ_b = σ0λ/(σ0λ/g + κ(1 − λ)) + σ2·λ·v for v ≥ v_eps (docs/model.md §10, written out)."""
    t = TIRES[name]
    lam = np.linspace(0.0, 1.0, 201)[:, None]
    v = np.geomspace(t.v_eps, 30.0, 7)[None, :]
    g = T.stribeck(lam * v, t, 0.8)
    expected = t.sigma0 * lam / (t.sigma0 * lam / g + t.kappa * (1 - lam)) + t.sigma2 * lam * v
    np.testing.assert_allclose(T.steady_mu_lumped(lam, v, t, 0.8), expected, rtol=1e-13)   # rounding


@pytest.mark.parametrize("shape", [None, (3, 0.6), (1, 0.0)])
def test_distributed_steady_state_matches_patch_integration(shape):
    """The closed/series form equals a direct integration of the bristles over the patch.

    Independent reference: the steady transport equation |ωR|·dz/dζ = v_r − σ0|v_r|z/g
    solved numerically along the patch (solve_ivp), weighted by the pressure shape
    (1 − u^2n)(1 − Bu) normalised numerically to F_n. Tolerance 1e-7 absolute: the ODE
    solver's rtol 1e-10 and quad's 1e-10, well above the formula's own rounding.
    """
    t = P.tug_tire if shape is None else dataclasses.replace(P.tug_tire, pressure_n=shape[0],
                                                             pressure_B=shape[1])
    n, B, L = t.pressure_n, t.pressure_B, t.contact_length
    rho = L / 2

    def shape_f(zeta):
        u = zeta / rho - 1
        return (1 - u ** (2 * n)) * (1 - B * u)

    norm = quad(shape_f, 0, L, epsabs=0, epsrel=1e-12)[0]
    for v in (1.0, V40):
        for lam in (0.002, 0.05, 0.2, 0.6, 0.95):
            v_r, wR = (float(x) for x in T.slip_kinematics(lam, v, t))
            g = float(T.stribeck(v_r, t))
            sol = solve_ivp(lambda zeta, z: [(v_r - t.sigma0 * abs(v_r) * z[0] / g) / abs(wR)], (0, L), [0.0],
                            rtol=1e-10, atol=1e-14, dense_output=True)
            force = quad(lambda zeta: shape_f(zeta) * t.sigma0 * sol.sol(zeta)[0], 0, L,
                         epsabs=1e-13, epsrel=1e-10, limit=200)[0] / norm
            expected = -(force + t.sigma2 * v_r)
            assert float(T.steady_mu_distributed(lam, v, t)) == pytest.approx(expected, abs=1e-7), (v, lam)


@pytest.mark.parametrize("shape", [None, (3, 0.6), (1, -0.4)])
def test_distributed_small_slip_slope_is_the_longitudinal_stiffness(shape):
    """dμ_b/dλ at 0 = σ0·(L/2)·(1 − B·c) + σ2·v, c = (2n+1)/(3(2n+3)) (derived in tire.py).

    Evaluated as μ_b(λ)/λ at λ = 1e-8: the next term of the expansion is O(λ) relative
    (about 15·λ), so the slope is exact to ~1e-7; tolerance 1e-6.
    """
    t = P.tug_tire if shape is None else dataclasses.replace(P.tug_tire, pressure_n=shape[0],
                                                             pressure_B=shape[1])
    n, B = t.pressure_n, t.pressure_B
    c = (2 * n + 1) / (3 * (2 * n + 3))
    for v in (1.0, V40, 25.0):
        expected = t.sigma0 * t.contact_length / 2 * (1 - B * c) + t.sigma2 * v
        lam = 1e-8
        assert float(T.steady_mu_distributed(lam, v, t)) / lam == pytest.approx(expected, rel=1e-6)
        assert float(T.slip_stiffness(v, t, "distributed")) == pytest.approx(expected, rel=1e-14)
        # and it does not depend on the surface scale (g cancels at vanishing slip)
        assert float(T.steady_mu_distributed(lam, v, t, 0.3)) / lam == pytest.approx(expected, rel=1e-6)


def test_lumped_small_slip_slope_is_sigma0_over_kappa():
    t = P.tug_tire
    lam = 1e-8                               # next term O(λ) relative: exact to ~1e-7; tolerance 1e-6
    for v in (1.0, V40):
        expected = t.sigma0 / t.kappa + t.sigma2 * v
        assert float(T.steady_mu_lumped(lam, v, t)) / lam == pytest.approx(expected, rel=1e-6)
        assert float(T.slip_stiffness(v, t, "lumped")) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_steady_friction_bounded_by_static_friction(name, model):
    """0 ≤ μ_b ≤ scale·μs + σ2·λ·v_ref: σ0|z_ss| ≤ g ≤ scale·μs (lumped), g·(1 − A·R) ≤ g."""
    t = TIRES[name]
    lam = np.linspace(0, 1, 401)[:, None, None]
    v = _speeds(t)[None, :, None]
    s = np.array([0.0, 0.05, 0.5, 1.0, 1.5])[None, None, :]
    mu = T.steady_mu(lam, v, t, s, model)
    bound = s * t.mu_s + t.sigma2 * lam * np.maximum(v, t.v_eps)
    assert np.all(mu >= 0.0)
    # 1e-15: rounding of values of order 1; G_FLOOR: what a tyre at scale = 0 keeps (tire.py)
    assert np.all(mu <= bound + T.G_FLOOR + 1e-15)


@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_steady_curve_increases_up_to_the_peak(name, model):
    t = TIRES[name]
    for v in _speeds(t):
        for s in (0.1, 0.5, 0.77, 1.0, 1.4):
            lam_pk, mu_pk = T.peak(float(v), t, s, model)
            lam = np.linspace(0.0, lam_pk, 400)
            mu = T.steady_mu(lam, v, t, s, model)
            # strictly increasing, except within rounding (1e-13) on the flat top next to λ*
            assert np.all(np.diff(mu) > -1e-13), (v, s)
            assert np.all(np.diff(mu)[: len(lam) // 2] > 0), (v, s)
            assert mu[-1] == pytest.approx(mu_pk, rel=1e-14)      # scalar vs numpy arithmetic: rounding


def test_stack_md_measurements_of_the_lumped_curve():
    """docs/stack.md measured the lumped curve at 40 km/h on an independent wheel-on-sled model:
    κ = 1.4/L: peak 0.80 at 0.25, slope ≈ 20, μ(1) = 0.68; 1/L: 0.83 at 0.20, slope 28;
    2/L: 0.77 at 0.32, slope 14. Tolerances are the rounding of the quoted figures.
    """
    t0 = P.tug_tire
    L = t0.contact_length
    for k_L, mu_pk, lam_pk, slope in ((1.4, 0.80, 0.25, 20), (1.0, 0.83, 0.20, 28), (2.0, 0.77, 0.32, 14)):
        t = dataclasses.replace(t0, kappa=k_L / L)
        lam, mu = T.peak(V40, t)
        assert mu == pytest.approx(mu_pk, abs=0.006)
        assert lam == pytest.approx(lam_pk, abs=0.006)
        assert float(T.slip_stiffness(V40, t)) == pytest.approx(slope, abs=0.6)
    assert float(T.steady_mu_lumped(1.0, V40, t0)) == pytest.approx(0.68, abs=0.006)


# ================================================================ R_m and the patch factor
_GL_X, _GL_W = np.polynomial.legendre.leggauss(240)


def _gauss(f, a, b):
    """∫_a^b f by 240-point Gauss–Legendre: exact to rounding for the entire integrands here
    (e^(−x) on at most 80 units, polynomials of degree < 480)."""
    x = 0.5 * (b - a) * _GL_X + 0.5 * (b + a)
    return 0.5 * (b - a) * float(np.sum(_GL_W * f(x)))


def _R_m_reference(m, b):
    """∫₋₁¹ u^m e^{−b(u+1)} du by quadrature, in x = b(u+1) for large b."""
    if b < 20:
        return _gauss(lambda u: u ** m * np.exp(-b * (u + 1)), -1.0, 1.0)
    top = min(2 * b, 80.0)
    return _gauss(lambda x: (x / b - 1) ** m * np.exp(-x), 0.0, top) / b


@pytest.mark.parametrize("m", [0, 1, 2, 4, 5, 7])
def test_closed_form_R_m_against_quadrature(m):
    """The re-derived closed form is exact where it is safe (b ≥ max(2, m)) and cancels below.

    1e-12 relative: the quadrature's rounding (~1e-15) plus the closed form's (m!/b^(m+1)·ε).
    """
    for b in (max(2.0, m), 5.0, 20.0, 200.0, 3000.0):
        ref = _R_m_reference(m, b)
        assert float(T.contact_moment(m, b, "closed")) == pytest.approx(ref, rel=1e-12)
    for b in (1e-4, 1e-2, 0.3, 1.0, 2.5, 8.0):
        ref = _R_m_reference(m, b)
        assert float(T.contact_moment(m, b, "series")) == pytest.approx(ref, rel=1e-12)
        assert float(T.contact_moment(m, b)) == pytest.approx(ref, rel=1e-12)
    if m >= 4:
        # the reason for the series: at b = 1e-3 the closed form has lost every digit
        ref = _R_m_reference(m, 1e-3)
        assert abs(float(T.contact_moment(m, 1e-3, "closed")) / ref - 1) > 1e-3


@pytest.mark.parametrize("shape", [None, (3, 0.6), (5, 0.3)])
def test_patch_factor_against_quadrature_on_both_sides_of_the_switch(shape):
    """1 − A·R(n) to 1e-12 absolute and 1e-10 relative (the switch keeps the closed form's
    rounding below 1e-14; the quadrature's is ~1e-15), for b from 1e-6 to 1e4, and
    continuous at b_switch."""
    t = P.tug_tire if shape is None else dataclasses.replace(P.tug_tire, pressure_n=shape[0],
                                                             pressure_B=shape[1])
    n, B = t.pressure_n, t.pressure_B
    pc = T.patch_constants(t)
    assert pc.A == pytest.approx((2 * n + 1) / (4 * n), rel=1e-15)

    def shape_f(u):
        return (1 - u ** (2 * n)) * (1 - B * u)

    def ref(b):
        if b < 20:
            return pc.A * _gauss(lambda u: shape_f(u) * -np.expm1(-b * (u + 1)), -1.0, 1.0)
        top = min(2 * b, 80.0)
        return 1 - pc.A * _gauss(lambda x: shape_f(x / b - 1) * np.exp(-x), 0.0, top) / b

    bs = [1e-6, 1e-3, 0.1, 0.5, pc.b_switch * (1 - 1e-9), pc.b_switch, 3.0, 10.0, 100.0, 1e4]
    got = np.asarray(T.patch_factor(np.array(bs), t))
    for b, val in zip(bs, got):
        assert val == pytest.approx(ref(b), abs=1e-12, rel=1e-10), b
    assert float(T.patch_factor(0.0, t)) == 0.0
    assert float(T.patch_factor(np.inf, t)) == 1.0


# ================================================================ lumped vs distributed
@pytest.mark.parametrize("name", TIRES)
def test_lumped_matches_distributed_with_the_fitted_kappa(name):
    """With κ fitted by least squares over λ ∈ [0, 0.3] at 40 km/h the two agree within
    12 % of the peak μ everywhere on [0, 0.3] and 6 % r.m.s., the peaks within 8 % in μ
    and 0.03 in λ. The tolerances are the structural mismatch, not numerics: a constant κ
    cannot give both the distributed slope (σ0·L/2·(1 − Bc), needing κ ≈ 2.1/L) and its
    sharper knee (measured: max 0.075–0.096, r.m.s. 0.045, peaks 6 % apart).
    """
    t0 = TIRES[name]
    L = t0.contact_length
    k = T.fit_kappa(t0)
    assert 1.0 / L <= k <= 2.0 / L                    # docs/model.md §10: between 1/L and 2/L
    t = dataclasses.replace(t0, kappa=k)
    lam = np.linspace(0, 0.3, 301)
    d = T.steady_mu_distributed(lam, V40, t)
    lam_d, mu_d = T.peak(V40, t, model="distributed")
    lam_l, mu_l = T.peak(V40, t, model="lumped")

    def err(tt):
        return T.steady_mu_lumped(lam, V40, tt) - d

    e = err(t)
    assert np.max(np.abs(e)) <= 0.12 * mu_d
    assert np.sqrt(np.mean(e ** 2)) <= 0.06 * mu_d
    assert mu_l == pytest.approx(mu_d, rel=0.08)
    assert lam_l == pytest.approx(lam_d, abs=0.03)
    # the fit is a minimum: κ = 1/L, 2/L and ±10 % are all worse
    for kk in (1.0 / L, 2.0 / L, 0.9 * k, 1.1 * k):
        assert np.sum(err(dataclasses.replace(t0, kappa=kk)) ** 2) > np.sum(e ** 2)


@pytest.mark.parametrize("name", TIRES)
def test_default_kappa_is_consistent_with_the_fit(name):
    """The κ in params.py stays within 10 % of the fitted one (10 % in κ moves the lumped
    peak μ by about 1.2 %, within the 6 % lumped/distributed mismatch itself)."""
    t = TIRES[name]
    assert t.kappa == pytest.approx(T.fit_kappa(t), rel=0.10)


# ================================================================ peak
@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_peak_table_matches_direct_maximisation(name, model):
    """Table λ* (bilinear in log v and scale) against direct maximisation at random points.

    μ* to 1e-4 relative: μ* is evaluated on the curve at the interpolated λ*, so its
    error is second order in the λ* error (measured ≤ 1.5e-5 over the table). λ*: 3e-3
    above 1 m/s (measured 1.3e-3), 3e-2 below (the top is flat there and λ* moves fast
    towards 1; measured 1.3e-2).
    """
    t = TIRES[name]
    rng = np.random.default_rng(RNG_SEED)
    lo, hi, _ = T.PEAK_TABLE_SCALE
    v = np.exp(rng.uniform(math.log(t.v_eps), math.log(T.PEAK_TABLE_V_MAX), 300))
    s = rng.uniform(lo, hi, 300)
    lt, mt = T.peak(v, t, s, model)
    ld, md = T.peak_direct(v, t, s, model)
    assert np.all(np.abs(mt - md) <= 1e-4 * md)
    assert np.all(mt <= md * (1 + 1e-12))                          # the direct one is the maximum
    fast = v >= 1.0
    assert np.all(np.abs(lt - ld)[fast] <= 3e-3)
    assert np.all(np.abs(lt - ld)[~fast] <= 3e-2)
    # outside the table: the direct maximisation itself
    lam_o, mu_o = T.peak(1.2 * T.PEAK_TABLE_V_MAX, t, 0.8, model)
    lam_r, mu_r = T.peak_direct(1.2 * T.PEAK_TABLE_V_MAX, t, 0.8, model)
    assert (lam_o, mu_o) == (float(lam_r), float(mu_r))


def test_peak_scalar_path_equals_array_path():
    t = P.tug_tire
    v = np.geomspace(t.v_eps, 30, 13)
    for model in T.MODELS:
        la, ma = T.peak(v, t, 0.8, model)
        for i, vi in enumerate(v):
            ls, ms = T.peak(float(vi), t, 0.8, model)
            assert ls == pytest.approx(la[i], rel=1e-13)          # same bilinear arithmetic
            assert ms == pytest.approx(ma[i], rel=1e-12)          # scalar vs numpy curve: rounding


@pytest.mark.parametrize("model", T.MODELS)
def test_peak_and_inverse_are_fast(model):
    """< 50 µs per call (brief's budget: every wheel, every control period)."""
    t = P.tug_tire
    T.peak(V40, t, 0.8, model)                         # build the table outside the timing
    F_n = P.tug.mass * G / 2
    n = 2000
    tp = min(timeit.repeat(lambda: T.peak(7.3, t, 0.8, model), number=n, repeat=3)) / n
    ti = min(timeit.repeat(lambda: T.inverse_slip(0.3 * F_n, F_n, 7.3, t, 0.8, model), number=n, repeat=3)) / n
    assert tp < 50e-6
    assert ti < 50e-6


# ================================================================ inverse
_tire_s = hst.sampled_from(sorted(TIRES))
_model_s = hst.sampled_from(T.MODELS)
_frac_s = hst.floats(0.0, 1.0)


def _speed(t, u):
    """Log-uniform speed in [v_eps, PEAK_TABLE_V_MAX] from u ∈ [0, 1]."""
    return math.exp(math.log(t.v_eps) + u * (math.log(T.PEAK_TABLE_V_MAX) - math.log(t.v_eps)))


@HYP
@given(name=_tire_s, model=_model_s, u=_frac_s, scale=hst.floats(0.1, 1.2), frac=hst.floats(0.0, 0.9),
       F_n=hst.floats(1e3, 1e6))
def test_inverse_of_forward_is_identity_on_the_stable_branch(name, model, u, scale, frac, F_n):
    """λ → F = F_n·μ_b(λ) → inverse_slip → λ, for λ ≤ 0.9·λ*.

    |Δλ| ≤ 1e-9: the solver stops at |Δμ| ≤ 1e-13 and the slope there is ≥ ~1e-2.
    """
    t = TIRES[name]
    v = _speed(t, u)
    lam_pk, _ = T.peak(v, t, scale, model)
    lam0 = frac * lam_pk
    F = F_n * float(T.steady_mu(lam0, v, t, scale, model))
    lam, sat = T.inverse_slip(F, F_n, v, t, scale, model)
    assert not sat
    assert lam == pytest.approx(lam0, abs=1e-9)


@HYP
@given(name=_tire_s, model=_model_s, u=_frac_s, scale=hst.floats(0.1, 1.2), frac=hst.floats(1e-6, 1.0),
       F_n=hst.floats(1e3, 1e6))
def test_forward_of_inverse_gives_the_demand(name, model, u, scale, frac, F_n):
    """Any demand up to the peak force is met (to 1e-12 of F_n: the solver's 1e-13 in μ)."""
    t = TIRES[name]
    v = _speed(t, u)
    lam_pk, mu_pk = T.peak(v, t, scale, model)
    F = frac * mu_pk * F_n
    lam, sat = T.inverse_slip(F, F_n, v, t, scale, model)
    assert not sat and 0.0 <= lam <= lam_pk
    assert F_n * float(T.steady_mu(lam, v, t, scale, model)) == pytest.approx(F, abs=1e-12 * F_n)


@HYP
@given(name=_tire_s, model=_model_s, u=_frac_s, scale=hst.floats(0.1, 1.2),
       delta=hst.floats(-0.5, 0.5).filter(lambda d: abs(d) > 1e-9), F_n=hst.floats(1e3, 1e6))
def test_saturation_flag_exactly_when_demand_exceeds_peak(name, model, u, scale, delta, F_n):
    t = TIRES[name]
    v = _speed(t, u)
    lam_pk, mu_pk = T.peak(v, t, scale, model)
    F = (1 + delta) * mu_pk * F_n
    lam, sat = T.inverse_slip(F, F_n, v, t, scale, model)
    assert sat == (delta > 0)
    if sat:
        assert lam == lam_pk
    else:
        assert lam <= lam_pk


def test_inverse_edge_cases_and_broadcasting():
    t = P.tug_tire
    F_n = P.tug.mass * G / 2
    assert T.inverse_slip(0.0, F_n, V40, t) == (0.0, False)
    assert T.inverse_slip(-5e3, F_n, V40, t) == (0.0, False)
    lam_pk, _ = T.peak(V40, t)
    assert T.inverse_slip(1e3, 0.0, V40, t) == (lam_pk, True)         # unloaded tyre: saturated
    F = np.array([0.0, 1e4, 5e4, 2e5])
    lam, sat = T.inverse_slip(F[:, None], F_n, np.array([2.0, V40])[None, :], t, 0.8)
    assert lam.shape == sat.shape == (4, 2)
    for i in range(4):
        for j, v in enumerate((2.0, V40)):
            assert (lam[i, j], sat[i, j]) == T.inverse_slip(float(F[i]), F_n, v, t, 0.8)


# ================================================================ dynamic model
def _rk4(z, v_r, wR, T_end, h, tire, scale):
    for _ in range(int(round(T_end / h))):
        k1 = T.bristle_rate(z, v_r, wR, tire, scale)
        k2 = T.bristle_rate(z + 0.5 * h * k1, v_r, wR, tire, scale)
        k3 = T.bristle_rate(z + 0.5 * h * k2, v_r, wR, tire, scale)
        k4 = T.bristle_rate(z + h * k3, v_r, wR, tire, scale)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


def test_bristle_step_is_the_exact_solution_at_frozen_slip():
    """Against RK4 at 2 µs over 4 ms (error ~ (β·h)^4·… < 1e-13 relative): 1e-10 relative."""
    t = P.tug_tire
    z0 = np.array([0.0, -2e-3, 4e-3, 1e-3, 0.0])
    v_r = np.array([-0.5, -V40, 0.3, -2.0, 0.0])
    wR = np.array([V40 - 0.5, 0.0, 5.0, 9.0, 0.0])
    z_ref = _rk4(z0.copy(), v_r, wR, 4e-3, 2e-6, t, 1.0)
    np.testing.assert_allclose(T.bristle_step(z0, v_r, wR, 4e-3, t), z_ref, rtol=1e-10, atol=1e-16)
    # β = 0 (standstill, no slip): z unchanged; tiny β: z + v_r·dt to first order
    assert float(T.bristle_step(3e-3, 0.0, 0.0, 1.0, t)) == 3e-3
    tiny = 1e-30
    assert float(T.bristle_step(0.0, 0.0, tiny, 1e-3, t)) == 0.0
    assert float(T.bristle_step(1e-3, 0.0, tiny, 1e-3, t)) == pytest.approx(1e-3, rel=1e-15)
    with pytest.raises(ValueError):
        T.bristle_step(0.0, -1.0, 10.0, -1e-3, t)


@pytest.mark.parametrize("case", ["light braking", "heavy braking", "locked"])
def test_exact_update_stable_at_2ms_for_frozen_light_and_locked_wheels(case):
    """At dt = 2 ms (β·dt up to 3.4 when locked at 40 km/h, where explicit Euler would
    overshoot at β·dt > 1 and diverge at β·dt > 2) every step shrinks the gap to z_ss by
    exactly e^(−β·dt), never overshoots, and |σ0·z_ss| ≤ g. Rounding allowance: 1e-15
    of the deflection scale g/σ0 per step.
    """
    t = P.tug_tire
    lam = {"light braking": 0.02, "heavy braking": 0.3, "locked": 1.0}[case]
    v = np.array([V40, 1.0, t.v_eps])[:, None]
    v_r, wR = T.slip_kinematics(lam, v, t)
    z_ss = T.steady_z(v_r, wR, t)
    z = z_ss * np.array([0.0, -1.0, 3.0])[None, :]
    shrink = np.exp(-T.bristle_beta(v_r, wR, t) * 2e-3)
    tol = 1e-15 * t.mu_s / t.sigma0
    for _ in range(500):
        z_new = T.bristle_step(z, v_r, wR, 2e-3, t)
        np.testing.assert_allclose(z_new - z_ss, (z - z_ss) * shrink, rtol=0, atol=tol)
        assert np.all((z_new - z_ss) * (z - z_ss) >= 0)                       # no overshoot
        z = z_new
    fast = np.broadcast_to(shrink ** 500 < 1e-12, z.shape)                 # converged cases
    np.testing.assert_allclose(z[fast], np.broadcast_to(z_ss, z.shape)[fast], rtol=1e-9)
    assert np.all(t.sigma0 * np.abs(z_ss) <= T.stribeck(v_r, t) * (1 + 1e-15))


@pytest.mark.parametrize("fraction", [0.5, 0.95, 1.5])
def test_light_wheel_with_exact_bristle_update_is_stable_at_2ms(fraction):
    """The tug wheel (J, R from params) under a constant brake torque at 40 km/h, loaded
    with the whole tug weight (the lightest wheel for its load), stepped at 2 ms:
    bristle by :func:`bristle_step`; wheel spin semi-implicit with the damping-like part
    (σ1 + σ2)·F_n·v_r of the force implicit, as in plant.py (treated explicitly the σ1 term
    alone would be unstable above 0.8 ms/σ1, docs/stack.md). Partial braking settles at the slip
    of :func:`inverse_slip` (to 1e-9: the fixed point is exact; the residual ringing is
    rounding); a torque above the peak locks the wheel with σ0·z → −g(v).
    """
    t = P.tug_tire
    J, R = P.tug.wheel_inertia, P.tug.wheel_radius
    F_n = P.tug.mass * G
    v = V40
    lam_pk, mu_pk = T.peak(v, t)
    T_b = fraction * mu_pk * F_n * R
    D = t.sigma1 + t.sigma2
    for dt in (2e-3, 1e-4):
        w, z = v / R, 0.0
        lam_hist = []
        for _ in range(int(round(3.0 / dt))):
            v_r = w * R - v
            A = (t.sigma0 - t.sigma1 * float(T.bristle_beta(v_r, w * R, t))) * z
            # J·(w' − w)/dt = −R·F_n·(A + D·(R·w' − v)) − T_b, wheel held at w' ≥ 0 (stick)
            w_new = max(0.0, (J * w / dt - R * F_n * (A - D * v) - T_b) / (J / dt + R * F_n * D * R))
            z = float(T.bristle_step(z, v_r, w * R, dt, t))
            w = w_new
            lam_hist.append((v - w * R) / v)
        lam_hist = np.array(lam_hist)
        assert np.all((lam_hist >= -0.05) & (lam_hist <= 1.0))        # bounded all the way
        if fraction < 1:
            lam_inv, sat = T.inverse_slip(T_b / R, F_n, v, t)
            assert not sat
            assert lam_hist[-1] == pytest.approx(lam_inv, abs=1e-9)
            assert np.ptp(lam_hist[-int(0.5 / dt):]) < 1e-9
        else:
            assert lam_hist[-1] == 1.0
            assert t.sigma0 * z == pytest.approx(-float(T.stribeck(-v, t)), rel=1e-9)


@pytest.mark.parametrize("name", TIRES)
def test_dynamic_model_settles_on_the_steady_curve(name):
    """bristle_step at 1 ms at fixed v and λ from z = 0 for 35 relaxation times 1/β of the
    slowest case: −μ(z) equals steady_mu_lumped to 1e-12 relative (e^−35 ≈ 6e-16; the
    σ1·ż term has vanished)."""
    t = TIRES[name]
    lam = np.linspace(0.0, 1.0, 41)[:, None]
    v = np.array([1.0, 5.0, V40])[None, :]
    v_r, wR = T.slip_kinematics(lam, v, t)
    z = np.zeros(np.broadcast(lam, v).shape)
    beta_min = float(np.min(T.bristle_beta(v_r, wR, t, 0.9)))
    for _ in range(int(math.ceil(35.0 / (beta_min * 1e-3)))):
        z = T.bristle_step(z, v_r, wR, 1e-3, t, 0.9)
    np.testing.assert_allclose(-T.lumped_mu(z, v_r, wR, t, 0.9), T.steady_mu_lumped(lam, v, t, 0.9),
                               rtol=1e-12, atol=1e-15)


# ================================================================ wet runway
def test_hydroplaning_speed_is_horne_formula():
    """V_P = 9·sqrt(p [psi]) kn, with psi and knot from their definitions (exact)."""
    psi = 0.45359237 * 9.80665 / 0.0254 ** 2
    knot = 1852.0 / 3600.0
    for t in TIRES.values():
        assert T.hydroplaning_speed(t) == pytest.approx(9 * math.sqrt(t.inflation_pressure / psi) * knot, rel=1e-14)


def test_dry_surface_scale_is_one():
    t = P.tug_tire
    assert T.surface_scale(V40, t, None) == 1.0
    assert T.surface_scale(V40, t, dataclasses.replace(P.wet, film_thickness=0.0)) == 1.0
    np.testing.assert_array_equal(T.surface_scale(np.array([0.0, V40, 100.0]), t, None), 1.0)


@pytest.mark.parametrize("name", TIRES)
def test_wet_scale_falls_with_film_thickness_and_speed_and_vanishes_at_V_P(name):
    t = TIRES[name]
    vp = T.hydroplaning_speed(t)
    h = np.geomspace(1e-5, 1e-2, 20)
    sc_h = [T.surface_scale(V40, t, dataclasses.replace(P.wet, film_thickness=float(x))) for x in h]
    assert np.all(np.diff(sc_h) < 0) and sc_h[0] < 1.0
    v = np.linspace(0.0, vp, 50, endpoint=False)
    sc_v = T.surface_scale(v, t, P.wet)
    assert np.all(np.diff(sc_v) < 0) and np.all(sc_v > 0)
    assert sc_v[0] == pytest.approx(T.film_factor(P.wet), rel=1e-15)
    np.testing.assert_array_equal(T.surface_scale(np.array([vp, 1.01 * vp, 3 * vp]), t, P.wet), 0.0)
    assert T.surface_scale(float(vp), t, P.wet) == 0.0                    # scalar path too
    assert T.surface_scale(V40, t, P.wet) == pytest.approx(float(T.surface_scale(np.array(V40), t, P.wet)), rel=1e-15)


@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_wet_peak_below_dry_and_falling_with_film_and_speed(name, model):
    """μ*_wet < μ*_dry; the ratio lies between the scale and 1 (the slip stiffness does not
    fall with g, so the peak falls by less than g); μ*_wet falls with the film thickness
    and with speed."""
    t = TIRES[name]
    _, mu_dry = T.peak(V40, t, 1.0, model)
    s = T.surface_scale(V40, t, P.wet)
    _, mu_wet = T.peak(V40, t, s, model)
    assert mu_wet < mu_dry
    assert s < mu_wet / mu_dry < 1.0
    mus = [T.peak(V40, t, T.surface_scale(V40, t, dataclasses.replace(P.wet, film_thickness=float(h))), model)[1]
           for h in np.geomspace(1e-5, 1e-2, 12)]
    assert np.all(np.diff(mus) < 0)
    v = np.linspace(0.5, 0.99 * T.hydroplaning_speed(t), 40)
    mu_v = T.peak(v, t, T.surface_scale(v, t, P.wet), model)[1]
    assert np.all(np.diff(mu_v) < 0)
    # the wet/dry ratio is not monotone below ~4 m/s (the curve's shape changes with v),
    # but the speed term takes over: lower at 0.9·V_P than at 40 km/h
    v9 = 0.9 * T.hydroplaning_speed(t)
    assert (T.peak(v9, t, T.surface_scale(v9, t, P.wet), model)[1] / T.peak(v9, t, 1.0, model)[1]
            < mu_wet / mu_dry)


@pytest.mark.parametrize("model", T.MODELS)
@pytest.mark.parametrize("name", TIRES)
def test_no_friction_at_and_above_the_hydroplaning_speed(name, model):
    """At v ≥ V_P the scale is 0 and only the viscous σ2·|v_r| term is left (the bristle
    part is below G_FLOOR = 1e-12); the dynamic model's bristle force vanishes too."""
    t = TIRES[name]
    vp = T.hydroplaning_speed(t)
    lam = np.linspace(0, 1, 101)
    for v in (vp, 1.3 * vp):
        s = T.surface_scale(v, t, P.wet)
        assert s == 0.0
        mu = T.steady_mu(lam, v, t, s, model)
        np.testing.assert_allclose(mu, t.sigma2 * lam * v, rtol=0, atol=1e-11)
        v_r, wR = T.slip_kinematics(lam, v, t)
        z = T.steady_z(v_r, wR, t, s)
        assert np.all(t.sigma0 * np.abs(z) <= 1e-11)
