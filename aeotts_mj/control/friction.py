r"""Online estimation of the tyre–road friction of the tug's braked wheels (issue 18, item 3).

What the tug measures per braked wheel each control period T: the brake torque T_b
(sensed), the wheel spin ω (``laws/sensors.py``, noise σ_ω), the tug speed v (the UKF's
estimate) and a normal-load estimate N (``control/loads.py``). From these, the mean tyre
force over the period and the slip (the wheel equation of ``control/estimator.py``, (2),
J·ω̇ = F·R − T_b integrated over the period)::

    F      = (T_b + J·(ω(k) − ω(k−1))/T)/R                                   [N]
    y      = μ_meas = F/N,        λ = (v − ω̄·R)/v,   ω̄ = (ω(k) + ω(k−1))/2      [-]

The unknown is the surface scale s of the plant's tyre law (``laws/lugre.py``: it scales
the Stribeck level g; 1 dry, ``tire.surface_scale`` on a wet film). The peak friction and
its slip follow from it, ``tire.peak(v, tire, s)``.

What can and cannot be seen
---------------------------
The steady lumped LuGre curve (``tire.steady_mu_lumped``), with a = σ0·λ, b = κ·(1 − λ) and
g = s·g0(λ·v), g0 = μc + (μs − μc)·exp(−(λ·v/vs)^ψ), is::

    h(s) = μ_b(λ, v; s) = a/(a/g + b) + σ2·λ·v                                        (1)

Its slope at λ = 0 is σ0/κ + σ2·v **whatever s is** (g cancels at vanishing slip; the
tyre module's docstring): the low-slip part of the curve carries no information on the
surface. Gustafsson's slip-slope method (Gustafsson 1997, "Slip-based tire-road friction
estimation", Automatica 33(6)), which reads μ from the slope at low slip, therefore
cannot see the friction level under this tyre law. The sensitivity is::

    ∂h/∂s = μ1²/(s·g),     μ1 = a/(a/g + b)                                            (2)

(∂μ1/∂g = a²/(g·(a + b·g))² = (μ1/g)², times ∂g/∂s = g0 = g/s), i.e. it grows as
(μ1/g)²: 0.007 at λ = 0.005, 0.08 at λ = 0.02 and 0.70 at the peak (dry, 40 km/h). s is
observable only where the curve bends, at a sizeable fraction of the peak.

The method: a scalar extended Kalman filter on s
------------------------------------------------
(Kalman 1960; Jazwinski 1970 for the extended form; the scalar parameter-estimation use is
that of Ray 1997, "Nonlinear tire force estimation and road friction identification",
Automatica 33(10), with the LuGre curve in place of Ray's.) State x = s, random walk::

    predict:   x⁻ = x,          P⁻ = P + Q,        Q = q²·T
    update:    H = ∂h/∂s(x⁻),   S = H²·P⁻ + R,     K = P⁻·H/S
               x = x⁻ + K·(y − h(x⁻)),   P = (1 − K·H)·P⁻                            (3)

with q = ``FrictionEstimatorParams.scale_process_std`` sized for a step change to be
tracked within 0.3 s (the steady gain K² /(1 − K) = Q·H²/R is ≈ 0.12 per 10 ms period at
the design noise). R is the variance of y − h propagated from the sensors, to first order::

    R = (σ_F/N)² + (μ·σ_N/N)² + (∂h/∂λ·σ_λ)² + (ε_m·μ)²
    σ_F² = (2·J²·σ_ω²/T² + (ε_T·T_b)²)/R²     (two readings in the difference; ε_T the
                                              torque sensor's relative error)
    σ_λ² = (R·σ_ω)²/(2·v²) + (ω̄·R·σ_v/v²)²      (mean of two readings; speed estimate σ_v)

σ_N/N = ``load_rel_std`` (or the load estimator's own variance), ε_m = ``model_rel_std``
the steady curve's error against the plant's dynamic bristles. The update is iterated
(Gauss–Newton on the scalar posterior, :data:`IEKF_ITERATIONS`; the iterated EKF of
Jazwinski §8.3) because h is nonlinear in s away from the peak.

Excitation and the conservative prior
-------------------------------------
A period is **excited** when one measurement alone pins s to better than
``excitation_std`` (σ_s1 = √R/|∂h/∂s| ≤ threshold), the wheel turns (|ω|·R ≥
``lock_speed`` at both readings: a stuck brake holds less than T_b), the tug is faster than
``min_speed`` and 0 < λ < 1. Only excited periods update. In an unexcited period the
estimate relaxes to the **conservative prior** s0 — by default the wet film's scale at the
current speed (``tire.surface_scale`` with the parameter set's ``WetParams``: 0.72–0.75
against 1 dry for the 1 mm film) — as a first-order Gauss–Markov process of time constant
τ = ``prior_relax_time``, on the surface relative to the prior (which moves with the
speed) and one-sided::

    x ← x·s0(k)/s0(k−1)                                    (carried with the prior)
    φ = exp(−T/τ),    x = s0 + φ·(x − s0)  if x > s0,    P = φ²·P + (1 − φ²)·P0      (4)

(P0 = ``initial_std``²). Grip above the prior is forgotten: the surface can turn worse under
the wheels while the tyre is worked too gently to see it, so an unseen change to the
prior's film is tracked by forgetting alone (τ = 0.2 s takes the 39 % gap from dry to
within 10 % in 0.27 s; ``prior_relax_time``). Grip *below* the prior is evidence of a
surface worse than the assumed one (a deeper film): it is kept until a measurement moves
it, never raised by forgetting. So a controller that uses :attr:`FrictionEstimate.scale`
gets the prior until the wheel has been near its peak, the estimate while it is, and the
prior again a few τ after, unless the estimate had found the surface worse.

At the low slip of follow-up braking on a dry runway (λ ≈ 0.5–2.5 %, μ ≈ 0.1–0.3 of a
peak of 0.8) the estimate is not excited: it is then the prior, honestly. Measured in the
loop (MuJoCo opt-fuzzy stops, seeds 1-5, the estimator given the load estimator's own
standard deviation and the slip formed with the tug's mean speed of the step,
``control/estimator.py``): without a load sensor the load is uncertain by 13-22 kN
(10-15 %) and **no** period is excited, dry or wet: ŝ is the prior throughout (26 % below
the dry scale). With the tyre-deflection sensors (2.0-2.5 kN) 0-3 % of the samples are on
the standard and wet runways, 4-20 % on the patch conditions. A change to the prior's film
is then tracked by forgetting; a change to a surface below the prior (the 3 mm patch)
needs a load measurement *and* an excitation, the friction probe of
``control/controllers.py`` (``ControlParams.friction_probe_share``; measured in
docs/sensing.md), not a different filter.

Compiled step
-------------
:meth:`FrictionEstimator.step` runs as one numba call a period (:func:`_friction_step`: the
checks, the prior, (3) or (4) and the peak, the same operations in the same order as the
Python code, so bit for bit the same estimate; ``tests/test_friction.py``), built on first
use by :mod:`aeotts_mj.core.compiled` (``@njit(cache=True)``; ``AEOTTS_KERNEL=python`` or no
numba: the Python code, which stays the reference). The peak is the controller's compiled
table look-up (``controllers._peak``); the wet prior (:func:`wet_prior`) is evaluated in the
kernel, any other callable prior in Python. Pure Python floats (``math``) otherwise;
MuJoCo-free (control layer: core and laws only).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np

from aeotts_mj.control.controllers import _curve_constants, _curve_mu, _peak
from aeotts_mj.core import compiled as jit
from aeotts_mj.core.params import FrictionEstimatorParams, Params, TireParams, WetParams
from aeotts_mj.core.presets import preset
from aeotts_mj.laws import tire as tire_law

__all__ = ["SCALE_MIN", "SCALE_MAX", "IEKF_ITERATIONS", "steady_mu_sensitivity", "wheel_force",
           "ScalarEKF", "FrictionEstimate", "wet_prior", "FrictionEstimator", "PRIOR_CONSTANT", "PRIOR_WET",
           "PRIOR_GIVEN", "STEP_OK", "STEP_OFF_TABLE", "STEP_BAD_INPUT", "compiled_friction_available"]

SCALE_MIN = 0.05
"""Lowest surface scale the estimate may take [-]: the first node of the peak table
(``tire.PEAK_TABLE_SCALE``); below it ``tire.peak`` maximises directly (ms a call)."""

SCALE_MAX = 1.5
"""Highest surface scale the estimate may take [-]: the last node of the peak table, 1.5 ×
dry (a surface 50 % grippier than Table 2's tyre on a dry runway)."""

IEKF_ITERATIONS = 3
"""Gauss–Newton iterations of the measurement update (the iterated EKF): the first is
the plain EKF; two more bring the posterior to the nonlinear fixed point within 1e-4 of s
for steps up to 0.5 in one period (h is close to linear in s near the peak)."""


def steady_mu_sensitivity(lam: float, v: float, tire: TireParams, scale: float) -> tuple[float, float, float]:
    r"""The steady lumped braking curve and its derivatives in s and λ (closed form).

    With a = σ0·λ, b = κ·(1 − λ), v_ref = max(v, v_ε), x = λ·v_ref/vs,
    g0 = μc + (μs − μc)·e^(−x^ψ), g = s·g0, μ1 = a/(a/g + b):

    .. math:: h = \mu_1 + \sigma_2\lambda v_{ref}, \qquad
              \frac{\partial h}{\partial s} = \frac{\mu_1^2}{s\,g}, \qquad
              \frac{\partial h}{\partial \lambda} = \frac{\sigma_0 D - a D'}{D^2} + \sigma_2 v_{ref}

    with D = a/g + b, D' = σ0/g − a·g'/g² − κ and
    g' = ∂g/∂λ = −s·(μs − μc)·e^(−x^ψ)·ψ·x^(ψ−1)·v_ref/vs. At λ = 0,
    ∂h/∂λ = σ0/κ + σ2·v_ref (the slip stiffness, independent of s) and ∂h/∂s = 0.

    Parameters
    ----------
    lam : float
        Braking slip λ [-], in [0, 1).
    v : float
        Wheel-centre speed [m/s].
    tire : TireParams
        The tyre (σ0 [1/m], σ2 [s/m], μc, μs, vs [m/s], ψ, κ [1/m], v_ε [m/s]).
    scale : float
        Surface scale s [-], > 0.

    Returns
    -------
    (h, dh_ds, dh_dlam) : tuple of float
        μ_b [-], ∂μ_b/∂s [-] and ∂μ_b/∂λ [-].
    """
    return _sensitivity(lam, v, scale, tire.v_eps, tire.sigma0, tire.kappa, tire.sigma2, tire.mu_s, tire.mu_c,
                        tire.v_s, tire.psi)


def _sensitivity(lam, v, scale, v_eps, s0, k, s2, mu_s, mu_c, v_s, psi):
    """:func:`steady_mu_sensitivity` on plain floats (the tyre's constants as arguments), written
    once for the Python code and the compiled step (``core.compiled``: registered jitable)."""
    v_ref = v if v > v_eps else v_eps
    if lam <= 0.0:
        return s2 * lam * v_ref + (s0 / k) * lam, 0.0, s0 / k + s2 * v_ref
    dmu = mu_s - mu_c
    x = lam * v_ref / v_s
    e = math.exp(-(x ** psi))
    g = scale * (mu_c + dmu * e)
    a = s0 * lam
    b = k * (1.0 - lam)
    D = a / g + b
    mu1 = a / D
    dg = -scale * dmu * e * psi * x ** (psi - 1.0) * v_ref / v_s
    # d(a/D)/dλ = (a'·D − a·D')/D², a' = σ0, D' = σ0/g − a·g'/g² − κ
    dD = s0 / g - a * dg / (g * g) - k
    dmu1 = (s0 * D - a * dD) / (D * D)
    return mu1 + s2 * lam * v_ref, mu1 * mu1 / (scale * g), dmu1 + s2 * v_ref


def wheel_force(torque: float, omega_prev: float, omega: float, period: float, inertia: float,
                radius: float) -> float:
    r"""Mean tyre braking force over a period from the wheel equation [N].

    .. math:: F = \big(T_b + J\,(\omega(k) - \omega(k-1))/T\big)/R

    (J·ω̇ = F·R − T_b integrated over the period; ``control/estimator.py``, (2).)

    Parameters
    ----------
    torque : float
        Brake torque T_b applied over the period, ≥ 0 [N·m].
    omega_prev, omega : float
        Wheel spin at the start and the end of the period [rad/s].
    period : float
        The period T [s].
    inertia : float
        Wheel inertia J [kg·m²].
    radius : float
        Rolling radius R [m].
    """
    return (torque + inertia * (omega - omega_prev) / period) / radius


class ScalarEKF:
    r"""A scalar extended Kalman filter with a random-walk state (knows nothing of tyres).

    .. math:: x_k = x_{k-1} + w,\ w \sim N(0, Q); \qquad y_k = h(x_k) + v,\ v \sim N(0, R)

    :meth:`predict` adds Q to P; :meth:`update` is the iterated EKF update ((3) in the
    module docstring) with a callable h returning (h(x), ∂h/∂x); :meth:`relax` is the
    Gauss–Markov pull towards a prior ((4)).

    Parameters
    ----------
    x : float
        Initial state.
    P : float
        Initial variance, > 0.
    lo, hi : float
        Bounds the state is clipped to.
    """

    def __init__(self, x: float, P: float, lo: float = -math.inf, hi: float = math.inf):
        self.x = float(x)
        self.P = float(P)
        self.lo = float(lo)
        self.hi = float(hi)
        self.K = 0.0
        self.y = 0.0

    def predict(self, Q: float) -> None:
        """x⁻ = x, P⁻ = P + Q.

        Parameters
        ----------
        Q : float
            Process noise variance of the step, ≥ 0.
        """
        self.P += Q

    def update(self, z: float, hx: Callable[[float], tuple[float, float]], R: float,
               iterations: int = IEKF_ITERATIONS) -> None:
        r"""Iterated EKF measurement update.

        Gauss–Newton on :math:`(x - x^-)^2/P^- + (z - h(x))^2/R`: with H_i = ∂h/∂x at x_i,

        .. math:: x_{i+1} = x^- + K_i\,\big(z - h(x_i) - H_i\,(x^- - x_i)\big), \quad
                  K_i = P^- H_i/(H_i^2 P^- + R)

        and P = (1 − K·H)·P⁻ at the last iterate (one iteration is the plain EKF).

        Parameters
        ----------
        z : float
            The measurement.
        hx : callable
            x ↦ (h(x), ∂h/∂x).
        R : float
            Measurement noise variance, > 0.
        iterations : int, optional
            Gauss–Newton iterations (≥ 1).
        """
        x0, P0 = self.x, self.P
        xi = x0
        K = H = 0.0
        for _ in range(max(1, iterations)):
            h, H = hx(xi)
            K = P0 * H / (H * H * P0 + R)
            xi = min(max(x0 + K * (z - h - H * (x0 - xi)), self.lo), self.hi)
        self.y = z - hx(x0)[0]
        self.K = K
        self.x = xi
        self.P = (1.0 - K * H) * P0

    def relax(self, prior: float, P_prior: float, phi: float, one_sided: bool = False) -> None:
        """Gauss–Markov step towards ``prior``: x = prior + φ·(x − prior), P = φ²·P + (1 − φ²)·P_prior.

        Parameters
        ----------
        prior : float
            The prior mean.
        P_prior : float
            The prior (stationary) variance.
        phi : float
            exp(−T/τ), in [0, 1].
        one_sided : bool, optional
            Pull x only when it is above the prior (a prior that is an upper bound: what was
            learnt below it is kept, and only P grows). Default False.
        """
        if not one_sided or self.x > prior:
            self.x = prior + phi * (self.x - prior)
        self.P = phi * phi * self.P + (1.0 - phi * phi) * P_prior


@dataclass(frozen=True)
class FrictionEstimate:
    """One period's friction estimate of a wheel.

    Attributes
    ----------
    scale : float
        Estimated surface scale ŝ [-] (the prior when not excited for a while).
    scale_var : float
        Its variance P [-].
    excited : bool
        Whether this period's measurement updated the estimate.
    mu_peak : float
        Peak braking coefficient μ* at the current speed on ŝ [-] (``tire.peak``).
    slip_peak : float
        Slip of the peak λ* [-].
    prior : float
        The conservative prior s0 of the period [-].
    mu_meas : float
        The measured μ = F/N (NaN on the first period) [-].
    slip : float
        The measured slip λ (NaN on the first period) [-].
    meas_std_scale : float
        √R/|∂h/∂s|: the standard deviation of s one period's measurement gives (inf where
        ∂h/∂s = 0 or the measurement is not used) [-].
    """

    scale: float
    scale_var: float
    excited: bool
    mu_peak: float
    slip_peak: float
    prior: float
    mu_meas: float
    slip: float
    meas_std_scale: float


def wet_prior(tire: TireParams, wet: WetParams) -> Callable[[float], float]:
    """The default conservative prior: the wet film's surface scale at speed v.

    Parameters
    ----------
    tire : TireParams
        The tug's tyre (its inflation pressure sets the hydroplaning speed).
    wet : WetParams
        The film of the parameter set's wet condition.

    Returns
    -------
    callable
        v [m/s] ↦ ``tire.surface_scale(v, tire, wet)`` [-].
    """
    return _WetPrior(tire, wet)


class _WetPrior:
    """v ↦ ``tire.surface_scale(|v|, tire, wet)``, the callable of :func:`wet_prior`; a class
    so that :class:`FrictionEstimator` can hand its film to the compiled step."""

    __slots__ = ("tire", "wet")

    def __init__(self, tire: TireParams, wet: WetParams):
        self.tire = tire
        self.wet = wet

    def __call__(self, v: float) -> float:
        return float(tire_law.surface_scale(abs(float(v)), self.tire, self.wet))


def _check(name: str, x: float, nonnegative: bool = False) -> float:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"friction estimator: {name} must be finite, got {x!r}")
    if nonnegative and x < 0.0:
        raise ValueError(f"friction estimator: {name} must be >= 0, got {x!r}")
    return x


def _checked_inputs(torque, omega, v, load, load_std):
    """:meth:`FrictionEstimator.step`'s inputs as floats, checked (:func:`_check`): the
    torque, load and load_std (when given) non-negative, all finite."""
    torque = _check("torque", torque, nonnegative=True)
    omega = _check("omega", omega)
    v = _check("v", v)
    load = _check("load", load, nonnegative=True)
    if load_std is not None:
        load_std = _check("load_std", load_std, nonnegative=True)
    return torque, omega, v, load, load_std


class FrictionEstimator:
    r"""Surface-scale estimator of one braked tug wheel (module docstring: (1)–(4)).

    Call :meth:`step` once per control period with that period's readings.

    Parameters
    ----------
    tire : TireParams
        The wheel's tyre (the plant's law).
    radius : float
        Rolling radius R [m] (``TugParams.wheel_radius``).
    inertia : float
        Wheel inertia J [kg·m²] (``TugParams.wheel_inertia``).
    period : float
        Control period T [s].
    omega_std : float
        Wheel-speed sensor noise σ_ω [rad/s] (``SensorParams.wheel_speed_noise_std``).
    fp : FrictionEstimatorParams
        The estimator's constants.
    prior : float or callable
        The conservative prior s0 [-], or v [m/s] ↦ s0 (:func:`wet_prior`).

    Attributes
    ----------
    compiled : bool
        Whether :meth:`step` runs the compiled step (module docstring, "Compiled step"; the
        default where numba works). Its state is then a vector of its own, and ``ekf``,
        ``omega_prev``, ``s0_prev`` (the Python code's state) stay unset.
    """

    def __init__(self, tire: TireParams, radius: float, inertia: float, period: float, omega_std: float,
                 fp: FrictionEstimatorParams, prior: float | Callable[[float], float]):
        for name, val in (("radius", radius), ("inertia", inertia), ("period", period)):
            if not (math.isfinite(val) and val > 0.0):
                raise ValueError(f"friction estimator: {name} must be finite and > 0, got {val!r}")
        _check("omega_std", omega_std, nonnegative=True)
        self.tire = tire
        self.R = float(radius)
        self.J = float(inertia)
        self.T = float(period)
        self.sw = float(omega_std)
        self.fp = fp
        self.prior_fn = prior if callable(prior) else (lambda v, s=float(prior): s)
        self.Q = fp.scale_process_std ** 2 * self.T
        self.P0 = fp.initial_std ** 2
        self.phi = math.exp(-self.T / fp.prior_relax_time)
        self.ekf: ScalarEKF | None = None
        self.omega_prev: float | None = None
        self.s0_prev: float | None = None
        # the compiled step (_friction_step, module docstring "Compiled step"): the constants,
        # the kind of prior it can evaluate itself, its state and its output
        if isinstance(prior, _WetPrior) and prior.wet is not None and prior.wet.film_thickness > 0.0:
            kind, p1, p2 = PRIOR_WET, tire_law.film_factor(prior.wet), tire_law.hydroplaning_speed(prior.tire)
        elif isinstance(prior, _WetPrior):
            kind, p1, p2 = PRIOR_CONSTANT, 1.0, 0.0          # dry (surface_scale's 1.0)
        elif not callable(prior):
            kind, p1, p2 = PRIOR_CONSTANT, float(prior), 0.0
        else:
            kind, p1, p2 = PRIOR_GIVEN, 0.0, 0.0
        self._prior_kind = kind
        self._c = np.array([self.R, self.J, self.T, self.sw, self.Q, self.P0, self.phi, fp.min_speed,
                            fp.lock_speed, fp.load_rel_std, fp.torque_rel_std, fp.speed_std, fp.model_rel_std,
                            fp.excitation_std, kind, p1, p2, tire_law.HYDROPLANING_EXPONENT, SCALE_MIN, SCALE_MAX,
                            IEKF_ITERATIONS, 2.0, tire.v_eps, tire.sigma0, tire.kappa, tire.sigma2, tire.mu_s,
                            tire.mu_c, tire.v_s, tire.psi], dtype=float)
        self._k, self._table = _curve_constants(tire)
        self._state = np.zeros(len(_STATE_NAMES))
        self._out = np.zeros(len(_OUT_NAMES))
        self.compiled = jit.compiled_wanted() and _friction_kernel(self._k, self._table) is not None

    def _prior(self, v: float) -> float:
        return min(max(float(self.prior_fn(v)), SCALE_MIN), SCALE_MAX)

    def step(self, torque: float, omega: float, v: float, load: float,
             load_std: float | None = None) -> FrictionEstimate:
        """One period: measure μ and λ, update or relax ŝ, and give the peak on ŝ.

        Parameters
        ----------
        torque : float
            Sensed brake torque over the period, ≥ 0 [N·m].
        omega : float
            Wheel-speed reading at the end of the period [rad/s].
        v : float
            Tug speed estimate [m/s] (below ``min_speed``, negative included, no update).
        load : float
            Normal-load estimate N of the wheel, ≥ 0 [N].
        load_std : float, optional
            Its standard deviation [N]; default ``load_rel_std``·N.

        Returns
        -------
        FrictionEstimate

        Raises
        ------
        ValueError
            A non-finite input, or a negative torque, load or load_std.
        """
        if self.compiled:
            e = self._step_compiled(torque, omega, v, load, load_std)
            if e is not None:
                return e
        return self._step_python(torque, omega, v, load, load_std)

    def _step_compiled(self, torque, omega, v, load, load_std) -> FrictionEstimate | None:
        """:meth:`step` in one call of the compiled :func:`_friction_step`; None where the
        Python code must run instead (a bad input: it raises the error)."""
        if self._prior_kind == PRIOR_GIVEN:      # the caller's prior, taken after the checks as the reference does
            torque, omega, v, load, load_std = _checked_inputs(torque, omega, v, load, load_std)
            s_given = float(self.prior_fn(v))
        else:
            s_given = 0.0
        out = self._out
        code = _KERNEL[0](float(torque), float(omega), float(v), float(load), load_std is not None,
                          0.0 if load_std is None else float(load_std), s_given, self._c, self._state,
                          self._k, self._table, out)
        if code == STEP_BAD_INPUT:
            return None
        x, P, excited, mu_pk, lam_pk, s0, mu_meas, lam, sig_s = out.tolist()
        if code == STEP_OFF_TABLE:               # the peak off the table: maximised directly
            lam_pk, mu_pk = tire_law.peak(max(float(v), 0.0), self.tire, x)
        return FrictionEstimate(scale=x, scale_var=P, excited=excited != 0.0, mu_peak=float(mu_pk),
                                slip_peak=float(lam_pk), prior=s0, mu_meas=mu_meas, slip=lam, meas_std_scale=sig_s)

    def _step_python(self, torque, omega, v, load, load_std) -> FrictionEstimate:
        """:meth:`step` in Python floats: the reference of the compiled step."""
        torque, omega, v, load, load_std = _checked_inputs(torque, omega, v, load, load_std)
        fp, tire = self.fp, self.tire
        s0 = self._prior(v)
        if self.ekf is None:
            self.ekf = ScalarEKF(s0, self.P0, SCALE_MIN, SCALE_MAX)
        ekf = self.ekf
        mu_meas = lam = math.nan
        sig_s = math.inf
        excited = False
        wp, self.omega_prev = self.omega_prev, omega
        if wp is not None and load > 0.0:
            F = wheel_force(torque, wp, omega, self.T, self.J, self.R)
            mu_meas = F / load
            wbar = 0.5 * (wp + omega)
            usable = (v >= fp.min_speed and abs(wp) * self.R >= fp.lock_speed
                      and abs(omega) * self.R >= fp.lock_speed)
            if v > 0.0:
                lam = (v - wbar * self.R) / v
            if usable and 0.0 < lam < 1.0:
                ekf.predict(self.Q)
                h, H, H_lam = steady_mu_sensitivity(lam, v, tire, ekf.x)
                sN = fp.load_rel_std * load if load_std is None else load_std
                var_F = (2.0 * (self.J * self.sw / self.T) ** 2 + (fp.torque_rel_std * torque) ** 2) / self.R ** 2
                var_lam = (self.R * self.sw) ** 2 / (2.0 * v * v) + (wbar * self.R * fp.speed_std / (v * v)) ** 2
                mu_ref = max(abs(mu_meas), abs(h))
                R = (var_F / load ** 2 + (mu_ref * sN / load) ** 2 + H_lam ** 2 * var_lam
                     + (fp.model_rel_std * mu_ref) ** 2)
                sig_s = math.sqrt(R) / abs(H) if H != 0.0 else math.inf
                if sig_s <= fp.excitation_std:
                    excited = True
                    ekf.update(mu_meas, lambda s: steady_mu_sensitivity(lam, v, tire, s)[:2], R)
                else:
                    ekf.P -= self.Q           # undo the prediction: the relaxation below is the model
        if not excited:
            # (4): the surface relative to the prior is carried as the prior moves with the
            # speed, grip above it is forgotten, grip below it is kept
            if self.s0_prev is not None and self.s0_prev != s0:
                ekf.x = min(max(ekf.x * s0 / self.s0_prev, SCALE_MIN), SCALE_MAX)
            ekf.relax(s0, self.P0, self.phi, one_sided=True)
        self.s0_prev = s0
        lam_pk, mu_pk = tire_law.peak(max(v, 0.0), tire, ekf.x)
        return FrictionEstimate(scale=ekf.x, scale_var=ekf.P, excited=excited, mu_peak=float(mu_pk),
                                slip_peak=float(lam_pk), prior=s0, mu_meas=mu_meas, slip=lam,
                                meas_std_scale=sig_s)


# ------------------------------------------------ the compiled step
PRIOR_CONSTANT, PRIOR_WET, PRIOR_GIVEN = 0, 1, 2
"""Kinds of prior the compiled step knows: a constant; the wet film's
``tire.surface_scale`` (:func:`wet_prior`), evaluated in the kernel; any other callable,
evaluated in Python and passed in."""

STEP_OK, STEP_OFF_TABLE, STEP_BAD_INPUT = 0, 1, 2
"""Return codes of :func:`_friction_step`: done; done but the peak's speed is off the peak
table (above ``tire.PEAK_TABLE_V_MAX``: the caller maximises the curve directly, as
``tire.peak`` does); a non-finite or negative input, nothing done (the caller runs the Python
code, which raises the error)."""

_C_NAMES = ("R", "J", "T", "omega_std", "Q", "P0", "phi", "min_speed", "lock_speed", "load_rel_std",
            "torque_rel_std", "speed_std", "model_rel_std", "excitation_std", "prior_kind",
            "prior_value_or_film_factor", "hydroplaning_speed", "hydroplaning_exponent", "scale_min", "scale_max",
            "iekf_iterations", "two", "v_eps", "sigma0", "kappa", "sigma2", "mu_s", "mu_c", "v_s", "psi")
"""Order of the compiled step's constant vector (``FrictionEstimator._c``): the wheel (R [m],
J [kg·m²]), the period T [s], σ_ω [rad/s], Q, P0, φ of (3)–(4), the
:class:`FrictionEstimatorParams` it reads, the prior (:data:`PRIOR_CONSTANT` and its value,
or :data:`PRIOR_WET` and the film's ``tire.film_factor``, ``tire.hydroplaning_speed`` [m/s]
and ``tire.HYDROPLANING_EXPONENT``), the scale's bounds, :data:`IEKF_ITERATIONS`, the
exponent 2 of the squares (given at run time, :func:`_friction_step`) and the tyre's
constants of :func:`steady_mu_sensitivity`."""

_STATE_NAMES = ("x", "P", "K", "y", "omega_prev", "s0_prev", "started", "has_omega_prev", "has_s0_prev")
"""The compiled step's state vector: the :class:`ScalarEKF`'s x, P, K, y, the last wheel-speed
reading and the last prior, with flags for 'the filter exists' and 'there is a last reading / prior'."""

_OUT_NAMES = ("scale", "scale_var", "excited", "mu_peak", "slip_peak", "prior", "mu_meas", "slip",
              "meas_std_scale")
"""The compiled step's output vector: the :class:`FrictionEstimate` fields in order."""


def _clip(x, lo, hi):  # pragma: no cover (runs compiled)
    """min(max(x, lo), hi) with Python's min/max semantics (the first argument on ties)."""
    x = lo if lo > x else x
    return hi if hi < x else x


def _friction_step(torque, omega, v, load, has_load_std, load_std, s_given, c, st, k, table,
                   out):  # pragma: no cover (runs compiled)
    """One :meth:`FrictionEstimator.step` (``_step_python``) in one compiled call, the same
    operations in the same order (``tests/test_friction.py`` compares them bit for bit).

    ``c`` the constants (``FrictionEstimator._c``), ``st`` the state (:data:`_STATE_NAMES`,
    updated in place), ``k``, ``table`` the tyre's curve and peak table
    (``controllers._curve_constants``), ``out`` the estimate (:data:`_OUT_NAMES`). Squares
    are ``x ** c[21]`` (c[21] = 2.0 at run time): CPython's ``x ** 2`` calls the C library's
    pow, which differs from x·x in the last bit for about 1 argument in 1000, and a constant
    exponent would let LLVM fold it to x·x. Returns a ``STEP_*`` code.
    """
    if not (math.isfinite(torque) and math.isfinite(omega) and math.isfinite(v) and math.isfinite(load)):
        return 2
    if torque < 0.0 or load < 0.0:
        return 2
    if has_load_std and not (math.isfinite(load_std) and load_std >= 0.0):
        return 2
    R, J, T, sw, Q, P0, phi = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    two = c[21]
    lo, hi = c[18], c[19]
    kind = c[14]
    if kind == 0.0:
        s_raw = c[15]
    elif kind == 1.0:
        av = abs(v)
        xw = (abs(av) / c[16]) ** c[17]
        y1 = 1.0 - xw
        s_raw = c[15] * (y1 if y1 > 0.0 else 0.0)
    else:
        s_raw = s_given
    s0 = _clip(s_raw, lo, hi)
    if st[6] == 0.0:
        st[0], st[1], st[2], st[3] = s0, P0, 0.0, 0.0
        st[6] = 1.0
    x, P = st[0], st[1]
    mu_meas = math.nan
    lam = math.nan
    sig_s = math.inf
    excited = False
    has_wp = st[7] != 0.0
    wp = st[4]
    st[4] = omega
    st[7] = 1.0
    if has_wp and load > 0.0:
        F = wheel_force(torque, wp, omega, T, J, R)
        mu_meas = F / load
        wbar = 0.5 * (wp + omega)
        usable = v >= c[7] and abs(wp) * R >= c[8] and abs(omega) * R >= c[8]
        if v > 0.0:
            lam = (v - wbar * R) / v
        if usable and 0.0 < lam < 1.0:
            P += Q
            h, H, H_lam = _sensitivity(lam, v, x, c[22], c[23], c[24], c[25], c[26], c[27], c[28], c[29])
            sN = c[9] * load if not has_load_std else load_std
            var_F = (2.0 * (J * sw / T) ** two + (c[10] * torque) ** two) / R ** two
            var_lam = (R * sw) ** two / (2.0 * v * v) + (wbar * R * c[11] / (v * v)) ** two
            am, ah = abs(mu_meas), abs(h)
            mu_ref = ah if ah > am else am
            Rm = (var_F / load ** two + (mu_ref * sN / load) ** two + H_lam ** two * var_lam
                  + (c[12] * mu_ref) ** two)
            sig_s = math.sqrt(Rm) / abs(H) if H != 0.0 else math.inf
            if sig_s <= c[13]:
                excited = True
                # ScalarEKF.update, iterated (IEKF_ITERATIONS)
                x0, Pm = x, P
                xi = x0
                K = 0.0
                Hi = 0.0
                n_it = int(c[20])
                for _ in range(n_it if n_it > 1 else 1):
                    hi_, Hi, _dl = _sensitivity(lam, v, xi, c[22], c[23], c[24], c[25], c[26], c[27], c[28], c[29])
                    K = Pm * Hi / (Hi * Hi * Pm + Rm)
                    xi = _clip(x0 + K * (mu_meas - hi_ - Hi * (x0 - xi)), lo, hi)
                h0, _d1, _d2 = _sensitivity(lam, v, x0, c[22], c[23], c[24], c[25], c[26], c[27], c[28], c[29])
                st[3] = mu_meas - h0
                st[2] = K
                x = xi
                P = (1.0 - K * Hi) * Pm
            else:
                P -= Q
    if not excited:
        if st[8] != 0.0 and st[5] != s0:
            x = _clip(x * s0 / st[5], lo, hi)
        # ScalarEKF.relax(s0, P0, phi, one_sided=True)
        if x > s0:
            x = s0 + phi * (x - s0)
        P = phi * phi * P + (1.0 - phi * phi) * P0
    st[0], st[1] = x, P
    st[5] = s0
    st[8] = 1.0
    vp = 0.0 if 0.0 > v else v
    lam_pk, mu_pk, ok = _peak(vp, x, k, table)
    out[0], out[1], out[2], out[3], out[4] = x, P, 1.0 if excited else 0.0, mu_pk, lam_pk
    out[5], out[6], out[7], out[8] = s0, mu_meas, lam, sig_s
    return 0 if ok else 1


_KERNEL = [None]          # the compiled _friction_step once built (None before, False if it cannot be)


def _friction_kernel(k: np.ndarray, table: np.ndarray):
    """:func:`_friction_step` compiled (``core.compiled.compile_kernel``; the first call
    compiles it on a problem of the curve ``k``, ``table``), or None."""
    if _KERNEL[0] is None:
        c = np.ones(len(_C_NAMES))
        c[14], c[20], c[21] = PRIOR_CONSTANT, IEKF_ITERATIONS, 2.0
        kern = jit.compile_kernel(
            "friction estimator", _friction_step,
            (1.0e4, 30.0, 10.0, 1.0e5, False, 0.0, 0.0, c, np.zeros(len(_STATE_NAMES)), k, table,
             np.zeros(len(_OUT_NAMES))),
            jitable=(_clip, _sensitivity, wheel_force, _curve_mu, _peak))
        if kern is not None and not _peak_self_check(kern, k, table):
            print("aeotts: the compiled friction estimator disagrees with controllers._peak (a stale numba "
                  "cache?); running the pure-Python code", file=sys.stderr)
            kern = None
        _KERNEL[0] = kern or False
    return _KERNEL[0] or None


def _peak_self_check(kern, k: np.ndarray, table: np.ndarray) -> bool:
    """Whether the compiled step's peak is ``controllers._peak``'s, bit for bit, on a first
    period (v = 10 m/s, the prior 1): numba's cache checks only this file's timestamp, so a
    change to the curve kernels of ``controllers.py`` would otherwise run stale machine code."""
    c = np.ones(len(_C_NAMES))
    c[14], c[15], c[18], c[19], c[20], c[21] = PRIOR_CONSTANT, 1.0, SCALE_MIN, SCALE_MAX, IEKF_ITERATIONS, 2.0
    out = np.zeros(len(_OUT_NAMES))
    code = kern(0.0, 20.0, 10.0, 1.0e5, False, 0.0, 0.0, c, np.zeros(len(_STATE_NAMES)), k, table, out)
    lam, mu, ok = _peak(10.0, 1.0, k, table)
    return code == STEP_OK and ok and out[4] == lam and out[3] == mu


def compiled_friction_available(params: Params | None = None) -> bool:
    """Whether :class:`FrictionEstimator` runs its compiled step.

    True when numba is importable, :func:`_friction_step` compiles (the first call compiles
    it, a few seconds in a fresh install, well under one from numba's cache later) and
    ``AEOTTS_KERNEL`` does not ask for Python.

    Parameters
    ----------
    params : Params, optional
        Its tug tyre is the curve the first compilation runs on (default: the default preset's).
    """
    tp = (params or preset()).tug_tire
    return jit.compiled_wanted() and _friction_kernel(*_curve_constants(tp)) is not None
