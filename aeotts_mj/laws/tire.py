r"""Longitudinal tyre friction: LuGre with Stribeck curve, average-lumped and distributed.

Pure functions, vectorised over wheels (scalars or arrays, broadcast).
docs/model.md §4 and §10, docs/stack.md ('A braked wheel with the average-lumped LuGre tire') and
the paper's §2.3 are the sources; every equation used is written out below.

Conventions (the whole project uses them)
----------------------------------------
* ``v`` ≥ 0: wheel-centre speed, forward [m/s]; ``omega`` (ω): spin rate, positive
  rolling forward [rad/s]; ``omega_R`` = ω·R [m/s].
* Slip velocity ``v_r = ω·R − v`` [m/s] (negative when braking).
* Braking slip ratio ``λ = (v − ω·R) / max(v, v_eps)`` (0 free rolling, 1 locked).
  Below ``v_eps`` (``TireParams.v_eps``) the slip is measured against ``v_eps`` so that λ
  stays finite at standstill. Given λ and v the kinematics are therefore
  ``v_r = −λ·v_ref`` and ``ω·R = v − λ·v_ref`` with ``v_ref = max(v, v_eps)``.
* Distributed-model slip ``s = |v_r| / |ω·R| = λ/(1 − λ)`` (for v ≥ v_eps); s and λ are
  different numbers and are kept apart.
* Dynamic functions return the signed friction coefficient ``μ = F_x/F_n``, ``F_x`` the
  longitudinal force on the tyre along +x (negative when braking).
* Steady-state functions of the braking slip λ (``steady_mu_*``, :func:`peak`,
  :func:`inverse_slip`) return the **braking** coefficient ``μ_b = F/F_n = −F_x/F_n``,
  positive when braking, with ``F`` the braking force positive backwards (docs/model.md §4's
  F1, F2, F3). The two are the same number with opposite signs.
* Everything is per unit normal load; multiply by ``F_n`` [N] (≥ 0).

The model
---------
Stribeck curve (paper §2.3), scaled by the surface factor ``scale`` (1 dry, below 1 on a
wet runway, :func:`surface_scale`)::

    g(v_r) = scale·(μc + (μs − μc)·exp(−|v_r/vs|^ψ))

Average-lumped LuGre (docs/model.md §10; Canudas-de-Wit et al. 2003, Deur et al. 2004): one
mean bristle deflection z [m] with the transport term −κ·|ω·R|·z that the point LuGre
lacks (without it the model has no slip stiffness)::

    dz/dt = v_r − β·z,         β = σ0·|v_r|/g(v_r) + κ·|ω·R|      [1/s]
    μ     = σ0·z + σ1·dz/dt + σ2·v_r

At frozen v_r and ω·R the bristle equation is linear in z, so its exact solution over a
step dt is :func:`bristle_step` (stable at any dt). Its steady state
``z_ss = v_r/β`` gives, in terms of λ (v ≥ v_eps)::

    μ_b(λ) = σ0·λ / (σ0·λ/g + κ·(1 − λ)) + σ2·λ·v,     g = g(λ·v)

rising from 0 with slope σ0/κ + σ2·v and tending to g(v) + σ2·v at λ = 1.

Distributed steady state (paper §2.3, made self-consistent). The bristles enter the
patch undeflected at the leading edge, ζ = 0, and are transported backwards at |ω·R|;
in steady state ``|ω·R|·dz/dζ = v_r − σ0·|v_r|·z/g`` so
``z(ζ) = sign(v_r)·(g/σ0)·(1 − exp(−a·ζ))`` with ``a = σ0·s/g`` [1/m]. With
``ζ = ρ·(u + 1)``, ``u ∈ [−1, 1]`` (u = −1 leading edge), ``ρ = L/2`` the half patch
length, and the pressure ``f(u) = A·(F_n/ρ)·(1 − u^(2n))·(1 − B·u)`` normalised so that
``∫ f dζ = F_n``, i.e. ``A = (2n + 1)/(4n)``::

    μ_b = g·(1 − A·R(n)) + σ2·|v_r|
    R(n) = ∫₋₁¹ exp(−aρ(u + 1))·(1 − u^(2n))·(1 − B·u) du = R_0 − B·R_1 − R_2n + B·R_2n+1
    R_m  = ∫₋₁¹ u^m·exp(−aρ(u + 1)) du

The paper prints the second term as ``A·F_n²·g·R(n)``: that is a typo. A force linear
in F_n minus a term quadratic in F_n would make the friction coefficient depend on the
load and not vanish at zero slip; with the normalised pressure the term is
``A·F_n·g·R(n)`` with the dimensionless ``A = (2n + 1)/(4n)``, and then μ = 0 at λ = 0
exactly (R(n) = 4n/(2n + 1) when a = 0). B > 0 puts more pressure towards the leading
edge (as a rolling tyre does).

Small-slip stiffness (derivation). For small aρ, ``exp(−aρ(u+1)) ≈ 1 − aρ(u+1)`` and
``∫₋₁¹(u+1)(1−u^(2n))(1−Bu) du = 4n/(2n+1) − B·(2/3 − 2/(2n+3))``, so
``1 − A·R(n) ≈ aρ·(1 − B·c)`` with ``c = (2n+1)/(3(2n+3))``; with ``a = σ0·s/g`` and
s ≈ λ the g cancels::

    dμ_b/dλ |_(λ=0) = σ0·(L/2)·(1 − B·c) + σ2·v,     c = (2n + 1)/(3·(2n + 3))

the tyre's longitudinal slip stiffness per unit load (:func:`slip_stiffness`). The
lumped model's is σ0/κ + σ2·v; κ between 1/L and 2/L (docs/model.md §10) spans it.

Numerics of R_m. Re-deriving the paper's closed form (its minus signs are lost in the
text) gives, with b = aρ::

    R_m = Σ_{i=0}^{m} (m!/i!)·b^(i−m−1)·((−1)^i − exp(−2b))

It is exact but cancels catastrophically for small b (terms of size m!/b^(m+1) add up to
a number of order 1), and any arrangement with exp(+2b) overflows for large b. This module uses the closed form, in the exp(−2b) form, for
b ≥ ``PatchConstants.b_switch`` (chosen per (n, B) so that its rounding error is below
1e-14) and below it the power series of ``1 − A·R(n)`` in b (all coefficients exact
moments of the pressure shape, computed by Gauss–Legendre quadrature, which is exact
for these polynomials); :func:`contact_moment` gives R_m alone, with a positive-term
series for small b. Both are tested against quadrature, and the distributed steady
state against a direct integration of the bristles over the patch.

Wet runway
----------
:func:`surface_scale` is the factor by which a water film of thickness h lowers the
available friction (it multiplies g)::

    scale = (1 − r_max·(1 − exp(−h/h_ref))) · max(0, 1 − (v/V_P)²)     (h > 0; 1 when dry)

The film term is the low-speed loss of a thin film (WetParams.max_film_reduction,
WetParams.film_reference). The speed term is dynamic hydroplaning: the water wedge
carries the part (v/V_P)² of the load (its pressure grows as ½·ρ_w·v²), and friction
is carried only by the rest, vanishing at Horne's hydroplaning speed
``V_P = 9·sqrt(p/psi) kn = 0.05576·sqrt(p/Pa) m/s`` (:func:`hydroplaning_speed`; Horne's
formula is ½·ρ_w·C_L·V_P² = p with C_L ≈ 0.64). The shortening of the dry part of the
patch under the wedge (about (v/V_P)² of L: 3–5 % at 40 km/h for these tyres) is not
modelled, so a single ``scale`` carries the whole wet condition into every function.
Calibration of r_max: with a 1 s ramp to a deceleration proportional to the main tyre's
μ*(v, scale(v)), the paper's mean stops (Table 4: 16.13 m dry, 19.50 m wet from
40 km/h) need r_max ≈ 0.39 at h = h_ref = 1 mm, a wet/dry peak ratio of ≈ 0.76 at 40 km/h.

Peak and inverse
----------------
The peak λ* is the end of the stable branch: the first local maximum of μ_b(λ), up to
which μ_b rises from 0 (the global maximum except near hydroplaning, where the viscous
σ2 term can lift the locked wheel above it). :func:`peak` reads λ* from a table over
(log v, scale) built once per (tyre, model) by a direct maximisation
(:func:`peak_direct`, ``PEAK_TABLE_*`` constants) and evaluates μ* on the curve at that
λ*, so that μ* is exactly a point of the steady curve (within 1.5e-5 of the true
maximum). :func:`inverse_slip` solves μ_b(λ) = F/F_n on [0, λ*] by the Illinois
(modified regula falsi) method. Both have pure-Python scalar paths: about 1.5–2 µs for
:func:`peak`, 5–13 µs for :func:`inverse_slip`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from aeotts_mj.core.params import TireParams, WetParams
from aeotts_mj.laws import lugre

__all__ = [
    "stribeck", "slip_ratio", "slip_kinematics", "bristle_beta", "bristle_rate", "lumped_mu",
    "bristle_step", "steady_z", "steady_mu_lumped", "steady_mu_distributed", "steady_mu",
    "slip_stiffness", "contact_moment", "PatchConstants", "patch_constants", "patch_factor",
    "hydroplaning_speed", "film_factor", "surface_scale", "peak", "peak_direct", "inverse_slip",
    "fit_kappa", "wheel_scales",
]

Model = Literal["lumped", "distributed"]
MODELS = ("lumped", "distributed")

# ----------------------------------------------------------------- constants
G_FLOOR = lugre.G_FLOOR
"""Floor of g(v_r) inside divisions [-]: the kernel's (``lugre.G_FLOOR``, documented there)."""

KNOT = 1852.0 / 3600.0
"""One knot in m/s (exact by definition)."""

PSI = 6894.757293168361
"""One pound-force per square inch in Pa (exact by definition of lbf and inch)."""

HORNE_KN_PER_SQRT_PSI = 9.0
"""Horne's dynamic hydroplaning speed V_P = 9·sqrt(p[psi]) knots (Horne & Dreher, NASA
TN D-2056, 1963; also in FAA AC 91-79)."""

HYDROPLANING_EXPONENT = 2.0
"""Exponent of the speed term 1 − (v/V_P)^2: the fluid pressure of the water wedge, and so
the share of the load it carries, grows as the dynamic pressure ½·ρ_w·v² (the same
scaling that gives Horne's formula)."""

DISTRIBUTED_TOL = 1e-14
"""Largest rounding error accepted from the closed form of R(n) before switching to the
series (absolute, in 1 − A·R(n))."""

PEAK_TABLE_V_MAX = 30.0
"""Upper speed of the peak table [m/s] (108 km/h; the runs start at 40 km/h). Above it,
and for scales outside the table, :func:`peak` maximises directly (2–6 ms a call)."""

PEAK_TABLE_NV = 64
"""Nodes of the peak table in log(v), from v_eps to PEAK_TABLE_V_MAX (steps of ≈ 11 %)."""

PEAK_TABLE_SCALE = (0.05, 1.5, 30)
"""Scale axis of the peak table: first node, last node, number of nodes (steps of 0.05)."""

PEAK_LAMBDA_GRID = 401
"""Points of the coarse λ grid (λ = (j/400)², dense near 0) of the direct maximisation,
refined by golden-section search in the bracketing cell."""

PEAK_FLAT_TOL = 1e-12
"""A fall of μ_b between λ-grid samples smaller than this is taken as rounding, not as
the peak (the curve's rounding noise is ≈ 1e-16)."""

INVERSE_TOL = 1e-13
"""Convergence tolerance of :func:`inverse_slip`: |μ_b(λ) − F/F_n| or bracket width."""

INVERSE_MAXIT = 60
"""Iteration cap of :func:`inverse_slip` (it converges in about 6–12)."""

FIT_SPEED = 40.0 / 3.6
"""Speed of the κ fit, 40 km/h [m/s] (paper §4: the initial speed of every run)."""


def _ret(x):
    """A 0-d array as a numpy float64 scalar (a float subclass); arrays unchanged."""
    x = np.asarray(x)
    return x[()] if x.ndim == 0 else x


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {model!r}")


# ---------------------------------------------------------------- Stribeck
def stribeck(v_r, tire: TireParams, scale=1.0):
    r"""Stribeck friction level g(v_r) [-].

    .. math:: g(v_r) = \mathrm{scale}\,\big(\mu_c + (\mu_s - \mu_c)\,e^{-|v_r/v_s|^{\psi}}\big)

    Parameters
    ----------
    v_r : float or array_like
        Slip velocity ω·R − v [m/s]; g is even in it.
    tire : TireParams
        μc, μs, vs [m/s], ψ.
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).

    Returns
    -------
    float or ndarray
        g, between scale·μc and scale·μs.
    """
    v_r = np.asarray(v_r, dtype=float)
    return _ret(np.asarray(scale, dtype=float) * (
        tire.mu_c + (tire.mu_s - tire.mu_c) * np.exp(-np.abs(v_r / tire.v_s) ** tire.psi)))


# ---------------------------------------------------------------- kinematics
def slip_ratio(v, omega_R, tire: TireParams):
    r"""Braking slip ratio λ [-] of a wheel.

    .. math:: \lambda = \frac{v - \omega R}{\max(v, v_\varepsilon)}

    Parameters
    ----------
    v : float or array_like
        Wheel-centre speed [m/s], ≥ 0.
    omega_R : float or array_like
        ω·R [m/s].
    tire : TireParams
        ``v_eps`` [m/s], the low-speed regularisation.
    """
    v = np.asarray(v, dtype=float)
    return _ret((v - np.asarray(omega_R, dtype=float)) / np.maximum(v, tire.v_eps))


def slip_kinematics(lam, v, tire: TireParams):
    r"""Slip velocity and ω·R [m/s] of a wheel at braking slip λ and speed v.

    The exact inverse of :func:`slip_ratio`, with :math:`v_{ref} = \max(v, v_\varepsilon)`:

    .. math:: v_r = -\lambda\,v_{ref}, \qquad \omega R = v - \lambda\,v_{ref}

    Parameters
    ----------
    lam : float or array_like
        Braking slip ratio λ [-].
    v : float or array_like
        Wheel-centre speed [m/s], ≥ 0.
    tire : TireParams
        The tyre (``v_eps`` [m/s], the low-speed regularisation).

    Returns
    -------
    (v_r, omega_R) : tuple of float or ndarray
        Slip velocity ω·R − v and ω·R [m/s].
    """
    lam = np.asarray(lam, dtype=float)
    v = np.asarray(v, dtype=float)
    v_ref = np.maximum(v, tire.v_eps)
    return _ret(-lam * v_ref), _ret(v - lam * v_ref)


# ---------------------------------------------------------------- lumped LuGre
def bristle_beta(v_r, omega_R, tire: TireParams, scale=1.0):
    r"""Relaxation rate β of the mean bristle deflection [1/s].

    .. math:: \beta = \frac{\sigma_0 |v_r|}{\max(g(v_r), g_{floor})} + \kappa\,|\omega R|

    (``G_FLOOR`` keeps β finite at scale = 0.) β ≥ 0; β = 0 only at v_r = ω·R = 0.

    Parameters
    ----------
    v_r : float or array_like
        Slip velocity ω·R − v [m/s].
    omega_R : float or array_like
        ω·R [m/s] (only |ω·R| matters).
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).
    """
    v_r = np.asarray(v_r, dtype=float)
    g = np.maximum(np.asarray(stribeck(v_r, tire, scale)), G_FLOOR)
    return _ret(tire.sigma0 * np.abs(v_r) / g + tire.kappa * np.abs(np.asarray(omega_R, dtype=float)))


def bristle_rate(z, v_r, omega_R, tire: TireParams, scale=1.0):
    r"""Rate of the mean bristle deflection dz/dt [m/s] (average-lumped LuGre).

    .. math:: \dot z = v_r - \frac{\sigma_0 |v_r|}{g(v_r)}\,z - \kappa\,|\omega R|\,z = v_r - \beta z

    Parameters
    ----------
    z : float or array_like
        Mean bristle deflection [m].
    v_r : float or array_like
        Slip velocity ω·R − v [m/s].
    omega_R : float or array_like
        ω·R [m/s] (only |ω·R| matters).
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    """
    z = np.asarray(z, dtype=float)
    v_r = np.asarray(v_r, dtype=float)
    return _ret(v_r - np.asarray(bristle_beta(v_r, omega_R, tire, scale)) * z)


def lumped_mu(z, v_r, omega_R, tire: TireParams, scale=1.0):
    r"""Signed friction coefficient μ = F_x/F_n [-] of the dynamic lumped model.

    .. math:: \mu = \sigma_0 z + \sigma_1 \dot z + \sigma_2 v_r,
              \qquad \dot z = v_r - \beta z \ \text{(:func:`bristle_rate`)}

    Negative when braking. Symmetry: μ(−z, −v_r, ±ω·R) = −μ(z, v_r, ω·R) (g is even in
    v_r and only |ω·R| enters), i.e. the force is odd in the slip velocity at a given
    |ω·R|; it is *not* odd in λ at a given v (driving at slip −λ spins the wheel faster).

    Parameters
    ----------
    z : float or array_like
        Mean bristle deflection [m].
    v_r : float or array_like
        Slip velocity ω·R − v [m/s].
    omega_R : float or array_like
        ω·R [m/s] (only |ω·R| matters).
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).
    """
    z = np.asarray(z, dtype=float)
    v_r = np.asarray(v_r, dtype=float)
    zdot = np.asarray(bristle_rate(z, v_r, omega_R, tire, scale))
    return _ret(tire.sigma0 * z + tire.sigma1 * zdot + tire.sigma2 * v_r)


def bristle_step(z, v_r, omega_R, dt, tire: TireParams, scale=1.0):
    r"""Exact update of the mean bristle deflection over a step dt at frozen v_r, ω·R [m].

    The bristle equation ż = v_r − β·z is linear in z at frozen v_r and ω·R, so

    .. math:: z_{ss} = v_r/\beta, \qquad z(t+dt) = z_{ss} + (z - z_{ss})\,e^{-\beta\,dt}

    computed as :math:`z\,e^{-x} + v_r\,dt\,\varphi(x)`, :math:`x = \beta\,dt`,
    :math:`\varphi(x) = (1 - e^{-x})/x` (via ``expm1``, φ(0) = 1), which has the limit
    z + v_r·dt as β → 0 without a division by zero. Since e^{−x} ∈ (0, 1], the new z lies
    between z and z_ss: the update is stable at any dt, never overshoots, and keeps
    |σ0·z| ≤ max(|σ0·z|, g).

    Parameters
    ----------
    z : float or array_like
        Deflection at the start of the step [m].
    v_r, omega_R : float or array_like
        Slip velocity and ω·R, held over the step [m/s].
    dt : float or array_like
        Step [s], ≥ 0.
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    """
    z = np.asarray(z, dtype=float)
    v_r = np.asarray(v_r, dtype=float)
    dt = np.asarray(dt, dtype=float)
    if np.any(dt < 0):
        raise ValueError("dt must be non-negative")
    x = np.asarray(bristle_beta(v_r, omega_R, tire, scale)) * dt
    pos = x > 0
    xs = np.where(pos, x, 1.0)
    phi = np.where(pos, -np.expm1(-xs) / xs, 1.0)
    return _ret(z * np.exp(-x) + v_r * dt * phi)


def steady_z(v_r, omega_R, tire: TireParams, scale=1.0):
    r"""Steady bristle deflection z_ss = v_r/β [m] (0 where v_r = 0).

    Parameters
    ----------
    v_r : float or array_like
        Slip velocity ω·R − v [m/s].
    omega_R : float or array_like
        ω·R [m/s] (only |ω·R| matters).
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).
    """
    v_r = np.asarray(v_r, dtype=float)
    beta = np.asarray(bristle_beta(v_r, omega_R, tire, scale))
    pos = beta > 0
    return _ret(np.where(pos, v_r / np.where(pos, beta, 1.0), 0.0))


def steady_mu_lumped(lam, v, tire: TireParams, scale=1.0):
    r"""Steady braking coefficient μ_b = −F_x/F_n [-] of the lumped model at slip λ, speed v.

    With the kinematics of :func:`slip_kinematics` (v_r = −λ·v_ref, ω·R = v − λ·v_ref)
    and the steady deflection z_ss = v_r/β,

    .. math:: \mu_b = -(\sigma_0 z_{ss} + \sigma_2 v_r)
              = \frac{\sigma_0\lambda}{\sigma_0\lambda/g + \kappa(1-\lambda)} + \sigma_2\lambda v
              \quad (v \ge v_\varepsilon)

    0 at λ = 0, slope σ0/κ + σ2·v there, g(v) + σ2·v at λ = 1; bounded by
    scale·μs + σ2·λ·v_ref since σ0·|z_ss| ≤ g.

    Parameters
    ----------
    lam : float or array_like
        Braking slip ratio λ [-], in [0, 1] (the formula also holds outside).
    v : float or array_like
        Wheel-centre speed [m/s], ≥ 0.
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    """
    v_r, omega_R = slip_kinematics(lam, v, tire)
    z = np.asarray(steady_z(v_r, omega_R, tire, scale))
    return _ret(-(tire.sigma0 * z + tire.sigma2 * np.asarray(v_r)))


# ---------------------------------------------------------------- distributed
def _gauss_moment(poly_coeffs: np.ndarray) -> float:
    """∫₋₁¹ p(u) du for a polynomial given by numpy.polynomial coefficients (exact)."""
    integ = np.polynomial.polynomial.polyint(poly_coeffs)
    return float(np.polynomial.polynomial.polyval(1.0, integ) - np.polynomial.polynomial.polyval(-1.0, integ))


@dataclass(frozen=True)
class PatchConstants:
    r"""Constants of the distributed steady state for one pressure shape (n, B).

    Attributes
    ----------
    n : int
        Exponent of the pressure shape (1 − u^(2n)) [-] (``TireParams.pressure_n``).
    B : float
        Fore-aft asymmetry of the pressure shape (1 − B·u) [-] (``TireParams.pressure_B``).
    A : float
        Normalisation (2n+1)/(4n) of f(u) = A·(F_n/ρ)·(1 − u^(2n))·(1 − B·u).
    c : float
        Small-slip constant (2n+1)/(3(2n+3)): slope σ0·ρ·(1 − B·c).
    b_switch : float
        b = aρ at and above which the closed form is used.
    series : tuple of float
        q_1..q_K of ``1 − A·R(n) = Σ q_k b^k``, ``q_k = A·(−1)^(k+1)·I_k/k!``,
        ``I_k = ∫₋₁¹ (1 − u^(2n))(1 − B·u)(1 + u)^k du``.
    closed_p, closed_q : tuple of float
        ``R(n) = Σ_j b^−(j+1)·(P_j − Q_j·e^(−2b))``, j = 0..2n+1, from the closed form
        of R_0, R_1, R_2n, R_2n+1 with weights 1, −B, −1, B.
    """

    n: int
    B: float
    A: float
    c: float
    b_switch: float
    series: tuple
    closed_p: tuple
    closed_q: tuple


@functools.lru_cache(maxsize=64)
def _patch_constants(n: int, B: float) -> PatchConstants:
    if n < 1:
        raise ValueError("pressure_n must be a positive integer")
    A = (2 * n + 1) / (4 * n)
    c = (2 * n + 1) / (3 * (2 * n + 3))
    # closed form coefficients
    J = 2 * n + 2
    P = [0.0] * J
    Q = [0.0] * J
    for m, w in ((0, 1.0), (1, -B), (2 * n, -1.0), (2 * n + 1, B)):
        for j in range(m + 1):
            cmj = math.factorial(m) / math.factorial(m - j)
            P[j] += w * cmj * (-1.0) ** (m - j)
            Q[j] += w * cmj
    abs_coef = [abs(p) + abs(q) for p, q in zip(P, Q)]

    def closed_err(b):
        return 2.2e-16 * A * sum(a * b ** -(j + 1) for j, a in enumerate(abs_coef))

    lo, hi = 1e-3, 1e3
    for _ in range(200):              # bisection on the monotone error bound
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if closed_err(mid) > DISTRIBUTED_TOL else (lo, mid)
    b_switch = hi
    # series coefficients: I_k exactly (polynomial integration)
    base = np.polynomial.polynomial.polymul(
        np.r_[1.0, np.zeros(2 * n - 1), -1.0], [1.0, -B])          # (1 − u^2n)(1 − Bu)
    series = []
    k = 0
    poly = base
    while True:
        k += 1
        poly = np.polynomial.polynomial.polymul(poly, [1.0, 1.0])     # × (1 + u)
        I_k = _gauss_moment(poly)
        q_k = A * (-1.0) ** (k + 1) * I_k / math.factorial(k)
        series.append(q_k)
        # stop when the terms at b_switch are negligible against the first one
        if k > 4 and abs(q_k) * b_switch ** k < 1e-18 * abs(series[0]) * b_switch:
            break
        if k > 200:
            raise RuntimeError("series of the distributed model did not converge")
    return PatchConstants(n=n, B=B, A=A, c=c, b_switch=b_switch, series=tuple(series),
                          closed_p=tuple(P), closed_q=tuple(Q))


def patch_constants(tire: TireParams) -> PatchConstants:
    """The :class:`PatchConstants` of ``tire``'s pressure shape (cached).

    Parameters
    ----------
    tire : TireParams
        The tyre (``pressure_n`` n, ``pressure_B`` B).
    """
    return _patch_constants(int(tire.pressure_n), float(tire.pressure_B))


def patch_factor(b, tire: TireParams):
    r"""The normalised steady force of the distributed model, 1 − A·R(n) [-], at b = aρ.

    .. math:: 1 - A\,R(n) = A\int_{-1}^{1} (1-u^{2n})(1-Bu)\,\big(1 - e^{-b(u+1)}\big)\,du

    0 at b = 0, → 1 as b → ∞ (b = inf allowed). Series in b below
    ``PatchConstants.b_switch``, closed form above (module docstring).

    Parameters
    ----------
    b : float or array_like
        aρ = σ0·s·(L/2)/g [-], ≥ 0.
    tire : TireParams
        ``pressure_n`` n, ``pressure_B`` B.
    """
    pc = patch_constants(tire)
    b = np.asarray(b, dtype=float)
    out = np.empty(b.shape)
    small = b < pc.b_switch
    if np.any(small):
        bs = b[small]
        acc = np.zeros(bs.shape)
        for q in reversed(pc.series):
            acc = acc * bs + q
        out[small] = acc * bs
    big = ~small
    if np.any(big):
        bb = b[big]
        ib = 1.0 / bb
        E = np.exp(-2.0 * bb)
        acc = np.zeros(bb.shape)
        for p, q in zip(reversed(pc.closed_p), reversed(pc.closed_q)):
            acc = acc * ib + (p - q * E)
        out[big] = 1.0 - pc.A * acc * ib
    return _ret(out)


def contact_moment(m: int, b, method: Literal["auto", "closed", "series"] = "auto"):
    r"""The paper's R_m = ∫₋₁¹ u^m·exp(−b(u + 1)) du [-], b = aρ ≥ 0.

    ``closed``: the paper's closed form, re-derived with its signs,
    :math:`R_m = \sum_{i=0}^{m} \frac{m!}{i!}\,b^{\,i-m-1}\big((-1)^i - e^{-2b}\big)`
    (cancels catastrophically for small b). ``series``: the positive-term series
    :math:`R_m = (-1)^m e^{-b} \sum_{k \equiv m \,(2)} \frac{2\,b^k}{k!\,(m+k+1)}`
    (from :math:`e^{-bu} = \sum (-bu)^k/k!`; no cancellation, slow for large b).
    ``auto``: series for b < max(2, m), closed form above.

    Parameters
    ----------
    m : int
        Power of u in the integrand [-], ≥ 0.
    b : float or array_like
        aρ [-], ≥ 0.
    method : {'auto', 'closed', 'series'}, optional
        Which evaluation to use (above).
    """
    if m < 0:
        raise ValueError("m must be a non-negative integer")
    b = np.asarray(b, dtype=float)
    if method == "closed":
        with np.errstate(divide="ignore", invalid="ignore"):
            ib = 1.0 / b
            E = np.exp(-2.0 * b)
            acc = np.zeros(b.shape)
            for i in range(m + 1):           # Horner in 1/b over j = m − i
                j = m - i
                acc = acc * ib + math.factorial(m) / math.factorial(m - j) * ((-1.0) ** (m - j) - E)
            return _ret(acc * ib)
    if method == "series":
        bmax = float(np.max(b)) if b.size else 0.0
        K = int(bmax + 12.0 * math.sqrt(bmax) + 40)
        term = np.ones(b.shape)
        total = np.zeros(b.shape)
        for k in range(K + 1):
            if k > 0:
                term = term * b / k
            if (k - m) % 2 == 0:
                total = total + term * 2.0 / (m + k + 1)
        return _ret((-1.0) ** m * np.exp(-b) * total)
    if method != "auto":
        raise ValueError("method must be auto, closed or series")
    out = np.empty(b.shape)
    small = b < max(2.0, float(m))
    if np.any(small):
        out[small] = contact_moment(m, b[small], "series")
    if np.any(~small):
        out[~small] = contact_moment(m, b[~small], "closed")
    return _ret(out)


def steady_mu_distributed(lam, v, tire: TireParams, scale=1.0):
    r"""Steady braking coefficient μ_b [-] of the distributed LuGre model (paper §2.3).

    .. math:: \mu_b = \mathrm{sign}(\lambda)\,g(v_r)\,\big(1 - A\,R(n)\big) + \sigma_2 \lambda v_{ref},
              \qquad b = a\rho = \frac{\sigma_0\,s}{g(v_r)}\,\frac{L}{2},
              \quad s = \frac{|v_r|}{|\omega R|}

    with v_r, ω·R from :func:`slip_kinematics` (s = λ/(1 − λ) for v ≥ v_ε) and
    1 − A·R(n) from :func:`patch_factor` (module docstring for A, R(n) and the typo in
    the paper). 0 at λ = 0; → g(v) + σ2·v as λ → 1; small-slip slope
    σ0·(L/2)·(1 − B·c) + σ2·v (:func:`slip_stiffness`).

    Parameters
    ----------
    lam : float or array_like
        Braking slip ratio λ [-], in [0, 1].
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    """
    v_r, omega_R = slip_kinematics(lam, v, tire)
    v_r = np.asarray(v_r)
    avr = np.abs(v_r)
    awr = np.abs(np.asarray(omega_R))
    g = np.asarray(stribeck(v_r, tire, scale))
    gf = np.maximum(g, G_FLOOR)
    num = tire.sigma0 * 0.5 * tire.contact_length * avr
    den = gf * awr
    with np.errstate(over="ignore"):
        b = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
    b = np.where(avr > 0, b, 0.0)
    pf = np.asarray(patch_factor(b, tire))
    return _ret(-(np.sign(v_r) * g * pf + tire.sigma2 * v_r))


def steady_mu(lam, v, tire: TireParams, scale=1.0, model: Model = "lumped"):
    """:func:`steady_mu_lumped` or :func:`steady_mu_distributed`, by ``model``.

    Parameters
    ----------
    lam : float or array_like
        Braking slip ratio λ [-], in [0, 1].
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).
    model : {'lumped', 'distributed'}, optional
        Steady-state model: the average-lumped LuGre or the distributed patch.

    Returns
    -------
    float or ndarray
        Steady braking coefficient μ_b = −F_x/F_n [-].
    """
    _check_model(model)
    f = steady_mu_lumped if model == "lumped" else steady_mu_distributed
    return f(lam, v, tire, scale)


def slip_stiffness(v, tire: TireParams, model: Model = "lumped"):
    r"""Initial slope dμ_b/dλ at λ = 0 [-]: the longitudinal slip stiffness per unit load.

    .. math:: \text{lumped: } \frac{\sigma_0}{\kappa} + \sigma_2 v_{ref}, \qquad
              \text{distributed: } \sigma_0\,\frac{L}{2}\,(1 - B\,c) + \sigma_2 v_{ref},
              \quad c = \frac{2n+1}{3(2n+3)}

    (independent of the surface scale: g cancels at vanishing slip). For v ≥ v_ε.

    Parameters
    ----------
    v : float or array_like
        Wheel-centre speed [m/s]; below v_ε the slope at v_ε.
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    model : {'lumped', 'distributed'}, optional
        Steady-state model: the average-lumped LuGre or the distributed patch.
    """
    _check_model(model)
    v_ref = np.maximum(np.asarray(v, dtype=float), tire.v_eps)
    if model == "lumped":
        k0 = tire.sigma0 / tire.kappa
    else:
        pc = patch_constants(tire)
        k0 = tire.sigma0 * 0.5 * tire.contact_length * (1.0 - tire.pressure_B * pc.c)
    return _ret(k0 + tire.sigma2 * v_ref)


def fit_kappa(tire: TireParams, v: float = FIT_SPEED, lam_max: float = 0.3, scale: float = 1.0,
              n_points: int = 301) -> float:
    r"""The κ [1/m] for which the lumped steady curve best matches the distributed one.

    Least squares over λ uniform in [0, lam_max] at speed v:

    .. math:: \kappa^* = \arg\min_\kappa \sum_j \big(\mu_b^{lumped}(\lambda_j; \kappa)
              - \mu_b^{distr}(\lambda_j)\big)^2

    searched (bounded scalar minimisation) over [0.5/L, 4/L].

    Parameters
    ----------
    tire : TireParams
        The tyre; every parameter but ``kappa`` is kept.
    v : float, optional
        Speed of the fit [m/s] (``FIT_SPEED``, 40 km/h).
    lam_max : float, optional
        Largest braking slip of the fit [-].
    scale : float, optional
        Surface factor [-] (1 dry).
    n_points : int, optional
        Number of slips, uniform in [0, lam_max].
    """
    from scipy.optimize import minimize_scalar

    lam = np.linspace(0.0, lam_max, n_points)
    target = np.asarray(steady_mu_distributed(lam, v, tire, scale))
    L = tire.contact_length

    def cost(k):
        t = _replace_kappa(tire, k)
        return float(np.sum((np.asarray(steady_mu_lumped(lam, v, t, scale)) - target) ** 2))

    res = minimize_scalar(cost, bounds=(0.5 / L, 4.0 / L), method="bounded",
                          options={"xatol": 1e-7 / L})
    return float(res.x)


def _replace_kappa(tire: TireParams, kappa: float) -> TireParams:
    return dataclasses.replace(tire, kappa=float(kappa))


# ---------------------------------------------------------------- wet runway
def hydroplaning_speed(tire: TireParams) -> float:
    r"""Horne's dynamic hydroplaning speed V_P [m/s] of a tyre inflated to p.

    .. math:: V_P = 9\,\sqrt{p/\mathrm{psi}}\ \mathrm{kn}
              = 9 \cdot 0.51444 \cdot \sqrt{p / 6894.76\,\mathrm{Pa}}\ \mathrm{m/s}
              \approx 0.05576\,\sqrt{p/\mathrm{Pa}}\ \mathrm{m/s}

    p = ``tire.inflation_pressure`` [Pa]; 8 bar → 49.9 m/s, 1.41 MPa → 66.2 m/s.

    Parameters
    ----------
    tire : TireParams
        The tyre (``inflation_pressure`` [Pa]).
    """
    return HORNE_KN_PER_SQRT_PSI * KNOT * math.sqrt(tire.inflation_pressure / PSI)


def film_factor(wet: WetParams | None) -> float:
    r"""Low-speed friction factor of a water film [-] (1 when dry or h = 0).

    .. math:: f_h = 1 - r_{max}\,\big(1 - e^{-h/h_{ref}}\big)

    h = ``film_thickness``, h_ref = ``film_reference``, r_max = ``max_film_reduction``.

    Parameters
    ----------
    wet : WetParams or None
        The water film; None for a dry runway.
    """
    if wet is None or wet.film_thickness <= 0.0:
        return 1.0
    return 1.0 + wet.max_film_reduction * math.expm1(-wet.film_thickness / wet.film_reference)


def surface_scale(v, tire: TireParams, wet: WetParams | None):
    r"""Friction factor of the surface at speed v [-]: 1 dry, lower on a water film.

    .. math:: \mathrm{scale} = f_h \cdot \max\!\big(0,\ 1 - (|v|/V_P)^2\big)
              \quad (h > 0), \qquad \mathrm{scale} = 1 \quad (\text{dry or } h = 0)

    f_h from :func:`film_factor`, V_P from :func:`hydroplaning_speed` (module docstring
    for the model and its sources). The factor multiplies the Stribeck curve g, so the
    peak friction falls by somewhat less than the factor (the slip stiffness does not
    depend on it). The effective contact length is left unchanged (its loss, ≈ (v/V_P)²
    of L, is 3–5 % at 40 km/h). Zero at and above V_P: the tyre aquaplanes.

    Parameters
    ----------
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        ``inflation_pressure`` [Pa].
    wet : WetParams or None
        The water film; None for a dry runway.
    """
    if wet is None or wet.film_thickness <= 0.0:
        if isinstance(v, (float, int)):
            return 1.0
        return _ret(np.ones(np.shape(v)))
    fh = film_factor(wet)
    vp = hydroplaning_speed(tire)
    if isinstance(v, (float, int)):
        x = (abs(v) / vp) ** HYDROPLANING_EXPONENT
        return fh * max(0.0, 1.0 - x)
    x = (np.abs(np.asarray(v, dtype=float)) / vp) ** HYDROPLANING_EXPONENT
    return _ret(fh * np.maximum(0.0, 1.0 - x))


# ---------------------------------------------------------------- scalar curves
class _Curve:
    """Pure-Python steady braking curve μ_b(λ, v, scale) of one (tyre, model)."""

    def __init__(self, tire: TireParams, model: str):
        _check_model(model)
        self.model = model
        self.tire = tire
        self.s0 = float(tire.sigma0)
        self.s2 = float(tire.sigma2)
        self.mu_c = float(tire.mu_c)
        self.dmu = float(tire.mu_s - tire.mu_c)
        self.vs = float(tire.v_s)
        self.psi = float(tire.psi)
        self.kappa = float(tire.kappa)
        self.v_eps = float(tire.v_eps)
        self.s0rho = float(tire.sigma0 * 0.5 * tire.contact_length)
        if model == "distributed":
            pc = patch_constants(tire)
            self.A = pc.A
            self.b_switch = pc.b_switch
            self.series_rev = tuple(reversed(pc.series))
            self.closed_rev = tuple(zip(reversed(pc.closed_p), reversed(pc.closed_q)))

    def mu(self, lam: float, v: float, scale: float) -> float:
        """μ_b at λ ∈ [0, 1] (same arithmetic as the vectorised functions)."""
        v_ref = v if v > self.v_eps else self.v_eps
        v_r = -lam * v_ref
        wR = v - lam * v_ref
        avr = abs(v_r)
        g = scale * (self.mu_c + self.dmu * math.exp(-abs(v_r / self.vs) ** self.psi))
        gf = g if g > G_FLOOR else G_FLOOR
        if self.model == "lumped":
            beta = self.s0 * avr / gf + self.kappa * abs(wR)
            z = v_r / beta if beta > 0.0 else 0.0
            return -(self.s0 * z + self.s2 * v_r)
        if avr == 0.0:
            return -self.s2 * v_r
        den = gf * abs(wR)
        b = self.s0rho * avr / den if den > 0.0 else math.inf
        if b < self.b_switch:
            acc = 0.0
            for q in self.series_rev:
                acc = acc * b + q
            pf = acc * b
        else:
            ib = 1.0 / b
            E = math.exp(-2.0 * b)
            acc = 0.0
            for p, q in self.closed_rev:
                acc = acc * ib + (p - q * E)
            pf = 1.0 - self.A * acc * ib
        sgn = 1.0 if v_r > 0 else -1.0
        return -(sgn * g * pf + self.s2 * v_r)


# ---------------------------------------------------------------- peak
def peak_direct(v, tire: TireParams, scale=1.0, model: Model = "lumped"):
    r"""(λ*, μ*) of the steady curve by direct maximisation (slow; the reference of :func:`peak`).

    λ* is the end of the stable branch: the first local maximum of μ_b(λ) on [0, 1],
    the λ up to which μ_b increases from 0 (1 if it increases all the way, as it does
    at very low speed). It is the global maximum except near hydroplaning (scale ≲ 0.1
    at high speed), where the viscous term σ2·λ·v lifts the locked wheel's μ_b above the
    friction peak; the controllers need the stable branch, not that. μ* = μ_b(λ*, v).

    A grid λ_j = (j/400)² locates the first sample followed by a lower one (by more than
    ``PEAK_FLAT_TOL``), then 60 golden-section steps in its two neighbouring cells refine
    λ* (to ≈ 1e-12 where the top is not flat). Vectorised over v and scale (broadcast).

    Parameters
    ----------
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-] (1 dry, :func:`surface_scale` on a wet runway).
    model : {'lumped', 'distributed'}, optional
        Steady-state model: the average-lumped LuGre or the distributed patch.

    Returns
    -------
    (lam_peak, mu_peak) : tuple of float or ndarray
        λ* [-] and μ* = F/F_n at the peak [-].
    """
    _check_model(model)
    v, scale = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(scale, dtype=float))
    shape = v.shape
    vf, sf = v.ravel(), scale.ravel()
    grid = (np.arange(PEAK_LAMBDA_GRID) / (PEAK_LAMBDA_GRID - 1.0)) ** 2
    f = functools.partial(steady_mu, tire=tire, model=model)
    vals = np.asarray(f(grid[None, :], vf[:, None], scale=sf[:, None]))
    falling = np.diff(vals, axis=1) < -PEAK_FLAT_TOL       # sample k+1 below sample k
    j = np.where(falling.any(axis=1), np.argmax(falling, axis=1), PEAK_LAMBDA_GRID - 1)
    a = grid[np.maximum(j - 1, 0)]
    b = grid[np.minimum(j + 1, PEAK_LAMBDA_GRID - 1)]
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        c = b - gr * (b - a)
        d = a + gr * (b - a)
        left = np.asarray(f(c, vf, scale=sf)) >= np.asarray(f(d, vf, scale=sf))   # maximum in [a, d]
        a, b = np.where(left, a, c), np.where(left, d, b)
    lam = 0.5 * (a + b)
    mu = np.asarray(f(lam, vf, scale=sf))
    # the grid's best sample wins if the refinement somehow did worse (flat tops)
    gbest = vals[np.arange(len(vf)), j]
    better = gbest > mu
    lam = np.where(better, grid[j], lam)
    mu = np.where(better, gbest, mu)
    return _ret(lam.reshape(shape)), _ret(mu.reshape(shape))


class _PeakTable:
    """λ*(log v, scale) on a grid, bilinear; μ* evaluated on the curve."""

    def __init__(self, tire: TireParams, model: str):
        self.curve = _Curve(tire, model)
        self.tire = tire
        self.model = model
        self.v_lo = float(tire.v_eps)
        self.v_hi = PEAK_TABLE_V_MAX
        self.lv_lo = math.log(self.v_lo)
        self.dlv = (math.log(self.v_hi) - self.lv_lo) / (PEAK_TABLE_NV - 1)
        self.s_lo, self.s_hi, ns = PEAK_TABLE_SCALE
        self.ns = ns
        self.ds = (self.s_hi - self.s_lo) / (ns - 1)
        v_nodes = np.exp(self.lv_lo + self.dlv * np.arange(PEAK_TABLE_NV))
        v_nodes[-1] = self.v_hi
        s_nodes = self.s_lo + self.ds * np.arange(ns)
        lam, _ = peak_direct(v_nodes[:, None], tire, s_nodes[None, :], model)
        self.lam = np.asarray(lam)                     # (NV, NS)
        self.rows = [list(map(float, r)) for r in self.lam]

    def inside(self, v: float, s: float) -> bool:
        return v <= self.v_hi and self.s_lo <= s <= self.s_hi

    def lam_scalar(self, v: float, s: float) -> float:
        x = (math.log(v) - self.lv_lo) / self.dlv
        i = int(x)
        if i >= PEAK_TABLE_NV - 1:
            i = PEAK_TABLE_NV - 2
        fx = x - i
        y = (s - self.s_lo) / self.ds
        k = int(y)
        if k >= self.ns - 1:
            k = self.ns - 2
        fy = y - k
        r0, r1 = self.rows[i], self.rows[i + 1]
        a = r0[k] + fy * (r0[k + 1] - r0[k])
        b = r1[k] + fy * (r1[k + 1] - r1[k])
        return a + fx * (b - a)

    def peak_scalar(self, v: float, s: float) -> tuple[float, float]:
        if v < self.v_lo:
            v = self.v_lo
        if not self.inside(v, s):
            lam, mu = peak_direct(v, self.tire, s, self.model)
            return float(lam), float(mu)
        lam = self.lam_scalar(v, s)
        return lam, self.curve.mu(lam, v, s)

    def peak_array(self, v: np.ndarray, s: np.ndarray):
        v = np.maximum(v, self.v_lo)
        inside = (v <= self.v_hi) & (s >= self.s_lo) & (s <= self.s_hi)
        x = (np.log(v) - self.lv_lo) / self.dlv
        i = np.clip(np.floor(x).astype(int), 0, PEAK_TABLE_NV - 2)
        fx = x - i
        y = (s - self.s_lo) / self.ds
        k = np.clip(np.floor(y).astype(int), 0, self.ns - 2)
        fy = y - k
        T = self.lam
        a = T[i, k] + fy * (T[i, k + 1] - T[i, k])
        b = T[i + 1, k] + fy * (T[i + 1, k + 1] - T[i + 1, k])
        lam = a + fx * (b - a)
        if not np.all(inside):
            out = ~inside
            lam_d, _ = peak_direct(v[out], self.tire, s[out], self.model)
            lam[out] = lam_d
        mu = np.asarray(steady_mu(lam, v, self.tire, s, self.model))
        return lam, mu


_TABLES: dict = {}
_LAST: list = [None, None, None]          # (tire, model, table): identity fast path


def _table(tire: TireParams, model: str) -> _PeakTable:
    if tire is _LAST[0] and model == _LAST[1]:
        return _LAST[2]
    _check_model(model)
    key = (tire, model)
    tab = _TABLES.get(key)
    if tab is None:
        tab = _TABLES[key] = _PeakTable(tire, model)
    _LAST[:] = [tire, model, tab]
    return tab


def _is_scalar(x) -> bool:
    return isinstance(x, (float, int)) or (isinstance(x, np.generic) and np.ndim(x) == 0)


def peak(v, tire: TireParams, scale=1.0, model: Model = "lumped"):
    r"""Slip and friction of the peak of the steady braking curve, (λ*, μ*): the end of the stable branch.

    .. math:: \lambda^*(v, \mathrm{scale}) = \arg\max_{0 \le \lambda \le 1} \mu_b(\lambda, v),
              \qquad \mu^* = \mu_b(\lambda^*, v)

    λ* is read from a table built on first use for (tire, model) by :func:`peak_direct`
    on ``PEAK_TABLE_NV`` speeds, log-spaced from v_ε to ``PEAK_TABLE_V_MAX``, times the
    scales of ``PEAK_TABLE_SCALE``, and interpolated bilinearly in (log v, scale); μ* is
    then evaluated on the curve at that λ*, so that it is a point of the curve and within
    second order of the true maximum. Below v_ε the values at v_ε are returned (the curve
    is degenerate at standstill); outside the table the maximisation is done directly
    (2–6 ms). Scalar inputs take a pure-Python path of a few µs.

    Parameters
    ----------
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    model : {'lumped', 'distributed'}, optional
        Steady-state model: the average-lumped LuGre or the distributed patch.

    Returns
    -------
    (lam_peak, mu_peak) : tuple of float or ndarray
        λ* [-] and μ* = F/F_n at the peak [-].
    """
    tab = _table(tire, model)
    if _is_scalar(v) and _is_scalar(scale):
        return tab.peak_scalar(float(v), float(scale))
    v, scale = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(scale, dtype=float))
    lam, mu = tab.peak_array(v.ravel().copy(), scale.ravel().copy())
    return _ret(lam.reshape(v.shape)), _ret(mu.reshape(v.shape))


# ---------------------------------------------------------------- inverse
def _inverse_scalar(tab: _PeakTable, F: float, F_n: float, v: float, s: float) -> tuple[float, bool]:
    if not F > 0.0:
        return 0.0, False
    v = v if v > tab.v_lo else tab.v_lo
    lam_pk, mu_pk = tab.peak_scalar(v, s)
    if not F_n > 0.0:
        return lam_pk, True
    target = F / F_n
    if target > mu_pk:
        return lam_pk, True
    mu = tab.curve.mu
    a, fa = 0.0, -target
    b, fb = lam_pk, mu_pk - target
    if fb <= INVERSE_TOL:
        return lam_pk, False
    side = 0
    c = b
    for _ in range(INVERSE_MAXIT):
        c = (a * fb - b * fa) / (fb - fa)
        fc = mu(c, v, s) - target
        if abs(fc) <= INVERSE_TOL:
            break
        if fc > 0.0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
        if b - a <= INVERSE_TOL:
            c = 0.5 * (a + b)
            break
    return c, False


def inverse_slip(F_demand, F_n, v, tire: TireParams, scale=1.0, model: Model = "lumped"):
    r"""The braking slip that gives a demanded braking force, on the stable branch.

    Solves, for 0 ≤ λ ≤ λ*(v, scale) (:func:`peak`), where μ_b is increasing,

    .. math:: F_n\,\mu_b(\lambda, v) = F_{demand}

    by the Illinois method on the bracket [0, λ*] (|residual| ≤ ``INVERSE_TOL`` in μ,
    about 6–12 curve evaluations). F_demand ≤ 0 gives λ = 0; F_demand > μ*·F_n (or any
    positive demand on an unloaded tyre) gives λ = λ* and ``saturated = True``. Below
    v_ε the curve at v_ε is inverted (as :func:`peak`). Arrays are broadcast and solved
    element by element with the same scalar code.

    Parameters
    ----------
    F_demand : float or array_like
        Demanded braking force, positive backwards [N].
    F_n : float or array_like
        Normal load [N], ≥ 0.
    v : float or array_like
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (Stribeck and LuGre parameters).
    scale : float or array_like, optional
        Surface factor [-].
    model : {'lumped', 'distributed'}, optional
        Steady-state model: the average-lumped LuGre or the distributed patch.

    Returns
    -------
    (lam, saturated) : tuple
        λ [-] and whether the demand exceeded the peak force (bool or bool array).
    """
    tab = _table(tire, model)
    if _is_scalar(F_demand) and _is_scalar(F_n) and _is_scalar(v) and _is_scalar(scale):
        return _inverse_scalar(tab, float(F_demand), float(F_n), float(v), float(scale))
    arrs = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (F_demand, F_n, v, scale)))
    lam = np.empty(arrs[0].shape)
    sat = np.empty(arrs[0].shape, dtype=bool)
    for idx in np.ndindex(lam.shape):
        lam[idx], sat[idx] = _inverse_scalar(tab, *(float(a[idx]) for a in arrs))
    return _ret(lam), _ret(sat)


def wheel_scales(params, wet: bool, v: float) -> tuple[float, float, float]:
    """Surface friction scale of each wheel (tug front, tug rear, aircraft main) at speed
    ``v`` [m/s] for a parameter set ``params`` (1 on a dry runway; :func:`surface_scale` of
    each tyre with ``params.wet`` on a wet one).

    Parameters
    ----------
    params : Params
        The parameter set (``tug_tire``, ``main_tire``, ``wet``).
    wet : bool
        Whether the runway is wet.
    v : float
        Speed at which the hydroplaning term is evaluated [m/s].

    Returns
    -------
    (s_front, s_rear, s_main) : tuple of float
        The surface factors [-] of the tug's front and rear wheels and the aircraft main wheel.
    """
    if not wet:
        return (1.0, 1.0, 1.0)
    s_tug = float(surface_scale(v, params.tug_tire, params.wet))
    s_main = float(surface_scale(v, params.main_tire, params.wet))
    return (s_tug, s_tug, s_main)
