"""Tests of aeotts_mj/laws/lugre.py, the scalar LuGre kernel, against independent forms.

The references are the vectorised numpy functions of ``laws/tire.py`` (written with
``|v_r/vs|^ψ``, ``np.maximum`` and the expm1 form of the bristle step, so the arithmetic
differs) and a quadrature of the bristle's exact solution. Parameters come from
params.py (Table 2's tyres), never re-typed.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from aeotts_mj.core.params import Params, apply_overrides
from aeotts_mj.laws import lugre as L
from aeotts_mj.laws import tire as T
from aeotts_mj.loop.simulation import Simulation

P = apply_overrides(Params(), {"sensing": {"model": "oracle"}})   # the paper's oracle loop (the numbers below are its)
TIRES = {"tug": P.tug_tire, "main": P.main_tire}
EPS = np.finfo(float).eps
V_R = (-12.0, -3.0, -0.4, -1e-3, -1e-9, 0.0, 1e-9, 1e-3, 0.4, 3.0)      # slip velocities [m/s]
W_R = (0.0, 1e-6, 0.5, 5.0, 11.1)                                       # ω·R [m/s]
SCALES = (0.0, 0.05, 0.7, 1.0)
Z = (-2e-3, -1e-4, 0.0, 3e-4)                                           # bristle deflections [m]
DT = 1e-3                                                               # the physics step [s]


def _grid():
    return itertools.product(V_R, W_R, SCALES)


@pytest.mark.parametrize("name", TIRES)
def test_stribeck_and_beta_match_the_vectorised_law(name):
    t = TIRES[name]
    s0, s1, s2, muc, dmu, ivs, psi, kap = L.constants(t)
    for v_r, wR, s in _grid():
        g = L.stribeck_g(v_r, s, muc, dmu, ivs, psi)
        g_ref = max(float(T.stribeck(v_r, t, s)), T.G_FLOOR)
        # |v_r|·(1/vs) against |v_r/vs| and sqrt against a power: a few roundings of the
        # exponent y ≤ 30 here, so exp(−y) differs by ≤ 30·4 eps relative; 1e-14 bounds it
        assert g == pytest.approx(g_ref, rel=1e-14, abs=0.0)
        beta = L.bristle_beta(v_r, wR, g, s0, kap)
        assert beta == pytest.approx(float(T.bristle_beta(v_r, wR, t, s)), rel=1e-14, abs=0.0)


@pytest.mark.parametrize("name", TIRES)
def test_friction_and_bristle_update_match_the_vectorised_law(name):
    t = TIRES[name]
    s0, s1, s2, muc, dmu, ivs, psi, kap = L.constants(t)
    for (v_r, wR, s), z in itertools.product(_grid(), Z):
        g = L.stribeck_g(v_r, s, muc, dmu, ivs, psi)
        beta = L.bristle_beta(v_r, wR, g, s0, kap)
        mu, zdot = L.friction(z, v_r, beta, s0, s1, s2)
        mu_ref = float(T.lumped_mu(z, v_r, wR, t, s))
        # σ0·z, σ1·ż and σ2·v_r each carry a relative rounding of a few eps (β differs by
        # ≤ 1e-14 relative, see above): the bound is on the sum of their magnitudes
        size = abs(s0 * z) + abs(s1 * zdot) + abs(s1 * beta * z) + abs(s2 * v_r)
        assert abs(mu - mu_ref) <= 1e-13 * size + 1e-300
        assert zdot == pytest.approx(float(T.bristle_rate(z, v_r, wR, t, s)), rel=1e-13, abs=1e-13 * abs(v_r))
        zn = L.bristle_update(z, v_r, beta, DT)
        zn_ref = float(T.bristle_step(z, v_r, wR, DT, t, s))
        # the z_ss form rounds z − z_ss and z_ss + (…): a few eps of |z| + |z_ss| (the
        # expm1 form of the reference has no such cancellation); the linear limit is exact
        zss = v_r / beta if beta > 0.0 else 0.0
        assert abs(zn - zn_ref) <= 8 * EPS * (abs(z) + abs(zss) + abs(v_r) * DT) + 1e-300


def test_bristle_mean_is_the_mean_of_the_exact_solution():
    t = P.main_tire
    s0, s1, s2, muc, dmu, ivs, psi, kap = L.constants(t)
    T_step = 0.01                                  # the estimator's 100 Hz step [s]
    for v_r, wR, z in itertools.product((-2.0, -0.05, 0.3), (0.5, 11.0), (-1e-3, 2e-4)):
        beta = L.bristle_beta(v_r, wR, L.stribeck_g(v_r, 1.0, muc, dmu, ivs, psi), s0, kap)
        zss = v_r / beta
        exact = lambda u: zss + (z - zss) * math.exp(-beta * u)      # noqa: E731 (solution of ż = v_r − βz)
        zT, zbar = L.bristle_update_mean(z, v_r, beta, T_step)
        assert zT == pytest.approx(exact(T_step), rel=1e-12)         # same closed form, other arithmetic
        mean, _ = quad(exact, 0.0, T_step, epsabs=0.0, epsrel=1e-13)
        # quad of a smooth exponential converges to ~1e-14; 1e-11 leaves room for the
        # cancellation of z_ss + (z − z_ss)·φ when z_ss ≫ z
        assert zbar == pytest.approx(mean / T_step, rel=1e-11, abs=1e-11 * abs(zss))


def test_floor_keeps_a_frictionless_tyre_finite():
    """scale = 0 (hydroplaning): g is the floor, β is finite, the relaxed bristle force is
    below the floor (σ0·|z_ss| ≤ g), and any real surface leaves the floor inert."""
    t = P.main_tire
    s0, s1, s2, muc, dmu, ivs, psi, kap = L.constants(t)
    g = L.stribeck_g(-2.0, 0.0, muc, dmu, ivs, psi)
    assert g == L.G_FLOOR
    beta = L.bristle_beta(-2.0, 9.0, g, s0, kap)
    assert math.isfinite(beta)
    zss = -2.0 / beta
    assert abs(s0 * zss) <= L.G_FLOOR
    # smallest surface factor of the peak table (0.05) times μc: orders above the floor
    assert L.stribeck_g(100.0, 0.05, muc, dmu, ivs, psi) > 1e9 * L.G_FLOOR


def test_bristle_update_linear_limit():
    """β·dt at or below the threshold: z + v_r·dt exactly (the limit β → 0 of the solution)."""
    assert L.bristle_update(1e-4, 0.0, 0.0, DT) == 1e-4
    assert L.bristle_update(1e-4, 1e-12, 1e-10, DT) == 1e-4 + 1e-12 * DT
    zT, zbar = L.bristle_update_mean(1e-4, 1e-12, 0.0, 0.01)
    assert (zT, zbar) == (1e-4 + 1e-12 * 0.01, 1e-4 + 0.5e-12 * 0.01)


# ================================================================ the unified floor
# The metrics of the standard opt-fuzzy case (MuJoCo, seed 1, full stop) on the commit
# before the floor was unified (main f8db943: the plant added 1e-9 to g, the analytic
# model and the estimator took max(g, 1e-12), the rig had no floor), printed by
# `aeotts run --json` at full precision.
BEFORE_UNIFIED_FLOOR = {"peak_nlg_force_N": 3669.2882722401323, "rms_nlg_force_N": 1281.2877185480506,
                        "braking_distance_m": 16.638226897824914, "stop_time_s": 2.3899999999997923}
FLOOR_CHANGE_REL = 1e-7
"""Largest relative change of those metrics the unified floor may cause. Dropping the
plant's +1e-9 on g ≈ 0.8 changes β and the force by ≈ 1.3e-9 relative; the closed loop
(estimator, fuzzy surface, slip loops) amplified it to 3.0e-9 on the peak, 5.9e-10 on the
RMS and 2.3e-10 on the distance here (wet: 1.3e-8 on the peak), so 1e-7 keeps a margin of
7 over the worst measured case while any change of the law itself (a different floor
rule on a real surface, a mistyped coefficient) moves them by 1e-4 or more."""


@pytest.mark.slow
def test_unified_floor_changes_the_standard_case_below_tolerance():
    r = Simulation(P, "standard", "opt-fuzzy", seed=1).run()
    m = r.metrics()
    for key in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m"):
        assert m[key] == pytest.approx(BEFORE_UNIFIED_FLOOR[key], rel=FLOOR_CHANGE_REL), key
    # the stop is detected on the control-period grid: unchanged exactly (a 1e-9 change
    # in speed cannot move it across a 10 ms period boundary here)
    assert m["stop_time_s"] == BEFORE_UNIFIED_FLOOR["stop_time_s"]
