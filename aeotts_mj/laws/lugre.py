r"""The average-lumped LuGre tyre law as one scalar kernel: the single source of the law.

Every per-wheel evaluation of the Stribeck/bristle law in the package calls these
functions: the MuJoCo plant's passive callback (``engines/plant.py``), the wheel-on-drum
rig of the PI tuning (``control/tune.py``), the estimator's main-tyre force
(``control/estimator.py``) and the analytic model's right-hand side
(``engines/analytic.py``). ``laws/tire.py`` holds the vectorised forms of the same
equations (steady curves, peak, inverse) and its module docstring the derivation.

Plain Python floats and ``math`` only: the functions run in the physics callback, where
numpy scalars would cost several times more, and the same source compiles unchanged
with numba (``engines/plant_jit.py``), which keeps this module as the reference.

The law (paper §2.3, docs/model.md §10), with v_r = ω·R − v the slip velocity [m/s]::

    g(v_r) = max(scale·(μc + (μs − μc)·exp(−(|v_r|/vs)^ψ)), G_FLOOR)      [-]
    β      = σ0·|v_r|/g + κ·|ω·R|                                        [1/s]
    ż      = v_r − β·z                                                   [m/s]
    μ      = σ0·z + σ1·ż + σ2·v_r                                        [-]

and, at frozen v_r and ω·R over a step dt, the exact solution of the bristle equation
(:func:`bristle_update`)::

    z(t + dt) = z_ss + (z − z_ss)·exp(−β·dt),     z_ss = v_r/β

The per-wheel constants travel as one tuple (:func:`constants`):
``(σ0, σ1, σ2, μc, μs − μc, 1/vs, ψ, κ)``.
"""

from __future__ import annotations

import math

from aeotts_mj.core.params import TireParams

__all__ = ["G_FLOOR", "BRISTLE_LINEAR_BELOW", "constants", "stribeck_g", "bristle_beta",
           "bristle_update", "bristle_update_mean", "friction"]

G_FLOOR = 1e-12
"""Floor of the Stribeck level g(v_r) before it divides σ0·|v_r| in β [-].

On any surface with friction g ≥ scale·μc > 0 (≥ 0.4·scale with Table 2's tyres), so
the floor is inert; it guards only scale = 0 (a wet runway at or above the hydroplaning
speed, ``tire.surface_scale``), where β would be infinite. 1e-12 is far below any
physical friction level and far above the smallest normal double, so β stays finite
(σ0·|v_r|/1e-12) and the friction left, σ0·z ≤ g, is below 1e-12 of the load. The
floor is a max, not an offset: the plant used to add 1e-9 to g everywhere (a 1e-9
relative shift of the law on every surface), the tuning rig had none (a division by
zero at scale = 0), the estimator and the analytic model took max(g, 1e-12); this is
the one rule now."""

BRISTLE_LINEAR_BELOW = 1e-12
"""Below this value of β·dt [-] the bristle update takes its limit z + v_r·dt instead
of the exponential form (which would divide by β ≈ 0): the two differ by
O((β·dt)²) relative, below 1e-24. β·dt reaches it only at v_r ≈ ω·R ≈ 0 (β ≥ κ·|ω·R|,
0.15 1/s for the main tyre's κ = 2.95 1/m at the stop speed of 0.05 m/s, so β·dt ≥ 1.5e-4
in every run). One value for
every caller (the estimator used 1e-9 before; nothing it computes reaches either)."""


def constants(tire: TireParams) -> tuple[float, float, float, float, float, float, float, float]:
    """The kernel's per-tyre constants ``(σ0 [1/m], σ1 [s/m], σ2 [s/m], μc [-], μs − μc [-],
    1/vs [s/m], ψ [-], κ [1/m])`` of ``tire`` as plain floats.

    Parameters
    ----------
    tire : TireParams
        The tyre whose LuGre and Stribeck parameters are read.
    """
    return (float(tire.sigma0), float(tire.sigma1), float(tire.sigma2), float(tire.mu_c),
            float(tire.mu_s - tire.mu_c), 1.0 / tire.v_s, float(tire.psi), float(tire.kappa))


def stribeck_g(v_r: float, scale: float, mu_c: float, dmu: float, inv_vs: float, psi: float) -> float:
    r"""Stribeck friction level g(v_r) [-], floored.

    .. math:: g = \max\big(s\,(\mu_c + \Delta\mu\,e^{-(|v_r|/v_s)^{\psi}}),\ g_{floor}\big), \qquad g_{floor} = \mathtt{G\_FLOOR}

    Parameters
    ----------
    v_r : float
        Slip velocity ω·R − v [m/s] (g is even in it).
    scale : float
        Surface factor s [-] (1 dry).
    mu_c, dmu : float
        Coulomb level μc and μs − μc [-].
    inv_vs : float
        1/vs, the inverse Stribeck velocity [s/m].
    psi : float
        Stribeck exponent ψ [-]. Always the power, also at ψ = 0.5 (Table 2): ``math.sqrt``
        would differ from ``x ** 0.5`` by one rounding in about one case in a thousand, and
        the analytic model's adaptive solver turns such roundings into changes of 4e-5 of
        a wet run's RMS NLG force (measured), so every caller takes the same arithmetic.

    Returns
    -------
    float
        g ≥ :data:`G_FLOOR`.
    """
    x = abs(v_r) * inv_vs
    g = scale * (mu_c + dmu * math.exp(-(x ** psi)))
    return g if g > G_FLOOR else G_FLOOR


def bristle_beta(v_r: float, omega_R: float, g: float, sigma0: float, kappa: float) -> float:
    r"""Relaxation rate of the mean bristle deflection β [1/s].

    .. math:: \beta = \frac{\sigma_0\,|v_r|}{g} + \kappa\,|\omega R|

    Parameters
    ----------
    v_r, omega_R : float
        Slip velocity and ω·R [m/s].
    g : float
        Stribeck level from :func:`stribeck_g` [-] (> 0).
    sigma0 : float
        Bristle stiffness σ0 [1/m].
    kappa : float
        Transport coefficient κ [1/m].
    """
    return sigma0 * abs(v_r) / g + kappa * abs(omega_R)


def bristle_update(z: float, v_r: float, beta: float, dt: float) -> float:
    r"""Bristle deflection after a step dt at frozen v_r and β [m] (exact).

    .. math:: z_{ss} = v_r/\beta, \qquad z(t+dt) = z_{ss} + (z - z_{ss})\,e^{-\beta\,dt}

    and z + v_r·dt when β·dt ≤ :data:`BRISTLE_LINEAR_BELOW` (the limit β → 0). The new z lies between
    z and z_ss: stable at any dt.

    Parameters
    ----------
    z : float
        Deflection at the start of the step [m].
    v_r : float
        Slip velocity held over the step [m/s].
    beta : float
        β from :func:`bristle_beta` [1/s].
    dt : float
        Step [s].
    """
    x = beta * dt
    if x > BRISTLE_LINEAR_BELOW:
        zss = v_r / beta
        return zss + (z - zss) * math.exp(-x)
    return z + v_r * dt


def bristle_update_mean(z: float, v_r: float, beta: float, dt: float) -> tuple[float, float]:
    r"""(z(t + dt), the mean of z over the step) [m], exact at frozen v_r and β.

    .. math:: z(t+dt) = z_{ss} + (z - z_{ss})\,e^{-x}, \qquad
              \bar z = z_{ss} + (z - z_{ss})\,\frac{1 - e^{-x}}{x}, \qquad x = \beta\,dt

    and (z + v_r·dt, z + v_r·dt/2) when x ≤ :data:`BRISTLE_LINEAR_BELOW`.

    Parameters
    ----------
    z : float
        Deflection at the start of the step [m].
    v_r : float
        Slip velocity held over the step [m/s].
    beta : float
        β from :func:`bristle_beta` [1/s].
    dt : float
        Step [s].
    """
    x = beta * dt
    if x > BRISTLE_LINEAR_BELOW:
        zss = v_r / beta
        return zss + (z - zss) * math.exp(-x), zss + (z - zss) * (-math.expm1(-x) / x)
    return z + v_r * dt, z + 0.5 * v_r * dt


def friction(z: float, v_r: float, beta: float, sigma0: float, sigma1: float,
             sigma2: float) -> tuple[float, float]:
    r"""(μ, ż): the signed friction coefficient F_x/F_n [-] and the bristle rate [m/s].

    .. math:: \dot z = v_r - \beta z, \qquad \mu = \sigma_0 z + \sigma_1 \dot z + \sigma_2 v_r

    Parameters
    ----------
    z : float
        Mean bristle deflection [m].
    v_r : float
        Slip velocity [m/s].
    beta : float
        β from :func:`bristle_beta` [1/s].
    sigma0, sigma1, sigma2 : float
        Bristle stiffness [1/m], bristle damping [s/m], viscous coefficient [s/m].
    """
    zdot = v_r - beta * z
    return sigma0 * z + sigma1 * zdot + sigma2 * v_r, zdot
