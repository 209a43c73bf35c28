r"""Follow-up braking control of the tug (paper §3.2, docs/model.md §6).

A controller implements the public interface :class:`aeotts_mj.control.interface.Controller`: it
turns one period's :class:`~aeotts_mj.control.interface.Measurements` into a
:class:`~aeotts_mj.control.interface.Command`, the two brake pressure commands (front axle, rear
axle) [Pa] with the diagnostics ``slip_target_front``, ``slip_target_rear`` [-] and
``required_force_N`` [N]. It reads only the measurements (the estimator's states, the
measured wheel speeds and, as the paper's inputs u, the oracle's axle loads and surface
scales, ``Measurements.oracle``), never the MuJoCo data. :func:`make_controller` builds
one by name.

One control period (Figure 6 of the paper), per tug wheel i = 1 (front), 2 (rear)::

    required force   F_tol = m1·F̂3/m2 + ΔF(F̂t)                            required_force, FtCorrection
    distribution     (F1, F2) = average or optimized(F_tol, F_N1, F_N2, μ*)   distribute_*
    target slip      λ_i* = inverse LuGre(F_i, F_N,i, v̂1, scale_i)          target_slip
    measured slip    λ_i = (v̂1 − ω_i·R1)/max(v̂1, v_floor), low-pass filtered  measured_slip
    slip loop        p_i = PI or fuzzy PID(λ_i* − λ_i), anti-windup, 0 ≤ p_i ≤ p_max   WheelSlipLoop

Required force
--------------
Equal accelerations of tug and aircraft (x1 = x2, ẋ1 = ẋ2, ẍ1 = ẍ2) in

    m1·ẍ1 = −Ft − F1 − F2,     m2·ẍ2 = Ft − F3

give Ft = 0 when F1 + F2 = F_tol = m1·a_tol, a_tol = F3/m2 (paper §3.2), with
(m1, m2) = ``params.longitudinal_masses``, from the estimator's F̂3.

**Towing-force correction** (:class:`FtCorrection`; the same for every method, since it
belongs to the required force, not to the distribution or the slip loop). Anything that
makes the achieved tug force differ from F_tol (the brakes' 50 ms lag, the slip loops'
tracking error, a bias of the speed estimate, which the slip ratio amplifies 1/v times,
tyre-model error, an axle at its adhesion limit) leaves a residual Ft, and the clamp
rings on it at about 2 Hz with almost no damping of its own (docs/model.md §10: ζ < 1 %).
The correction feeds the estimated towing force back into the demand as a PID on F̂t::

    ΔF = k_p·F̂t + k_i·∫F̂t dt + k_d·dF̂t/dt

k_p = ``ControlParams.ft_correction_gain`` (0 in the preset: only the proportional term is
off), k_i = ``ControlParams.ft_integral_gain``, k_d = ``ControlParams.ft_rate_gain``; the
integral is clamped to ±``ControlParams.ft_integral_limit`` (anti-windup, about a third of
the largest demand) and the rate filtered with ``ControlParams.ft_rate_filter``. With a
rigid coupling, Ft = (m1·F3 − m2·F_tug)/(m1 + m2), so the integral removes a constant
tug-force error with the time constant (m1 + m2)/(m2·k_i) ≈ 0.4 s. The rate term is the
damper of the clamp mode: braking the tug harder while the NLG is being stretched adds a
relative damping k_d·K_x/m1 to the mode (K_x ≈ 2e6 N/m the clamp's longitudinal
stiffness), about 2ζω = 23 1/s at k_d = 0.15 s before the actuator's lag takes its share.
A proportional term alone, as in the brief's example, does not help here: lagged by the
brakes it stiffens the mode and takes damping away (measured with a truth-state
estimator, standard condition: k_p = 0.5 alone triples the peak force of every method).
``ControlParams.ft_correction = false`` (or ``FollowUpController(..., ft_correction=False)``)
switches the whole correction off: the paper's methods as published (preset ``paper-model``).

Distribution
------------
*average* (paper): F1 = F2 = F_tol/2.

*optimized*: the paper minimises the deviation Zs of the distribution from the ideal one
(each axle braking in proportion to its dynamic load, F_f = z·F_N1, F_r = z·F_N2, at the
braking intensity z = F_tol/(F_N1 + F_N2)) "with braking stability as the constraint".
The printed objective is garbled ("Z s = F 1 F f 2 F 2 F r 2 2 F r 2"); we read it as

    Zs = ((F1 − F_f)² + (F2 − F_r)²) / (2·F_r²)

a normalised squared distance from the ideal point (the denominator is a constant of the
step and does not move the minimiser). The problem solved every step is

    minimise   (F1 − F_f)² + (F2 − F_r)²
    subject to F1 + F2 = T,  T = min(F_tol, T_max)          (as much of F_tol as adhesion allows)
               0 ≤ F_i ≤ F_i,max = η·μ*_i·F_N,i              (adhesion of each axle, margin η)
               F1/F_N1 ≥ F2/F_N2                            (front locks no later than rear)

with μ*_i = ``tire.peak(v̂1, tire, scale_i)``, η = ``ControlParams.adhesion_margin`` and
T_max the largest total the constraints allow, T_max = F1,max + min(F2,max,
F1,max·F_N2/F_N1). On the line F1 + F2 = T the objective is a convex parabola in F1 with
its vertex at (F_f + T − F_r)/2 and the constraints are an interval of F1, so the exact
solution is the vertex clipped to that interval (:func:`distribute_optimized`; tested
against ``scipy.optimize``). What it adds to "proportional to the dynamic axle load": the
total is capped at what both axles can carry, an axle that cannot carry its ideal share
hands the rest to the other one (up to that axle's own limit), the margin η keeps both
tyres on the stable branch (where the slip loop has a finite gain: a target at λ*, where
the steady curve is flat, is a target on the edge of wheel lock; 5 % of force costs
little braking), and the locking order holds whenever the split has to leave the ideal
line. When the ideal point is feasible (the usual case on a uniform
surface, since μ*_1 = μ*_2 there) it is the solution: both wheels then run at the same
slip.

Friction probe (onboard sensing only, off by default)
----------------------------------------------------
Follow-up braking asks the tug's tyres for 20–45 % of their dry peak, below the bend of the
curve, where the surface scale is not observable (``control/friction.py``): the friction
estimate stays on its conservative prior. ``ControlParams.friction_probe_share`` = ρ > 0
makes the rear axle (the lighter one while the aircraft's load transfer is small, so a
given force is a larger μ) take at least ρ·F_tol, within its adhesion limit on the
estimated surface and the lowest rear-load estimate of the last W =
``friction_probe_load_window`` seconds::

    F2,max = η·μ*(v, ŝ2)·min(N̂2(t − W .. t)),
    F2' = max(F2, min(ρ·F_tol, F2,max)),    F1' = F_tol − F2'

The window covers one period of the tug's pitch, which swings the rear load faster than
the brake lag lets the torque follow: on the present load alone the probed wheel skidded
after the onset. Below ``friction_probe_min_speed`` the probe is off (the slip loop held
near the bend oscillates at low speed). The total, and so the towing force's demand, is
unchanged; the two target slips follow the new split. It breaks the optimized
distribution's locking order (front no later than rear) on purpose, inside the adhesion
margin η; it is not applied under the oracle (nothing to learn). Measured in docs/sensing.md (MuJoCo and the analytic model, with the tyre-deflection
sensors: without a load measurement μ = F/N is uncertain by the load estimate's 10–15 %,
more than any probe can resolve).

Target slip
-----------
``tire.inverse_slip`` on the stable branch of the steady lumped curve at the estimated
speed; a demand above the peak gives λ* (saturated).

Slip loops (:class:`WheelSlipLoop`)
-----------------------------------
The measured slip comes from the measured spin rate and the estimated tug speed with a
low-speed guard (``ControlParams.slip_speed_floor``), through a first-order low-pass
filter (``ControlParams.slip_filter_tau``: the wheel-speed noise of 0.02 rad/s is a slip
noise of 0.008/v, 1e-3 at 8 m/s, against targets of 0.005–0.03; measured with a
truth-state estimator, standard, rate term only: peak Ft of avg-pi 15.5 kN without the
filter, 8.7 kN with it; :mod:`aeotts_mj.control.tune` applies the same filter). Below
``ControlParams.slip_control_min_speed`` the slip is too noisy to control: the loop then
holds its integrator and the pressure command blends linearly, down to
``ControlParams.slip_speed_floor``, into the torque that holds the demanded force,
p = F_i·R1/G_T (a friction brake of capacity F_i·R1 cannot make the tyre brake harder
than F_i). Every method uses the same guard. Measured (truth-state estimator, no
towing-force correction, standard): with the hand-over at 1 m/s the last second of the
stop over-brakes by 20–40 kN (the slip noise 0.02·R1/v and the tug's pitch rate make the
measured slip meaningless), peaking at 44–54 kN; at 3 m/s the same runs peak at
16–24 kN. The last 3 m/s are the last ~0.5 m of the stop.

* PI (``avg-pi``): p = Kp·e + Ki·∫e, e = λ* − λ, the Ziegler–Nichols PI gains of the
  parameter set's own experiment (:func:`aeotts_mj.control.tune.gains_for`, stored in
  ``data_pi_gains.toml`` for the default preset), fixed.
* Fuzzy PID (``avg-fuzzy``, ``opt-fuzzy``): p = Kp·e + Ki·∫e + Kd·ė with
  Kp = (Kp0 + ΔKp·qp)·f, Ki = (Ki0 + ΔKi·qi)·f, Kd = (Kd0 + ΔKd·qd)·f, where
  (ΔKp, ΔKi, ΔKd) = ``fuzzy.get_surface()(Ke·e, Kec·ė)`` (the 49-rule system,
  pre-computed and interpolated: never skfuzzy's compute() in the loop). Base gains: the
  ZN PI gains Kp0, Ki0 of the same experiment and Kd0 = Kp0·Tu/8 (the ZN PID derivative
  time, ``ControlParams.fuzzy_kd_td``; the ZN PID set itself, Kp = 0.6·Ku, Ti = Tu/2,
  keeps oscillating on the tuning rig, tests/test_control.py, since its Ti = 10 ms equals
  the control period); scale factors Ke = 3/``ControlParams.fuzzy_e_max`` (a slip error
  of 5 % is 'big') and Kec = 3/``ControlParams.fuzzy_ec_max`` (2 1/s: 0.02 of slip in one
  period); q factors ``ControlParams.fuzzy_qp``, ``fuzzy_qi``, ``fuzzy_qd`` as fractions
  of the base gains (0.15: ΔK ∈ [−8/3, 8/3] moves a gain by at most ±40 %);
  f = clip(F_N,i/F_N,ZN, 1, ``ControlParams.fuzzy_load_scale_max``) the wheel's dynamic
  load over the load of the tuning experiment, which keeps the loop gain
  G_T/(R1·F_N·∂μ/∂λ) of the experiment on a heavier wheel
  (``ControlParams.fuzzy_load_schedule``; fixed gains tuned on the light rear wheel,
  41 kN, are 2–6 times too slow on the front wheel, 130–300 kN while braking, which is
  where the optimized distribution puts most of the force; measured: a clip of 4 instead
  of 2 passes more wheel-speed noise, peak 6.4 kN instead of 5.5 kN for avg-fuzzy,
  standard).

Anti-windup (both): conditional integration (the integrator does not move while the
unclipped output is beyond a limit in the direction the error pushes it) and an
integrator clamp to [0, p_max]; the output is clipped to [0, p_max].

What the three methods do here
------------------------------
With the printed geometry the nose-gear load goes 1.5/4 to the tug front axle and 2.5/4
to the rear (docs/model.md §10), and the aircraft's load transfer (h2 = 10 m) loads the rear
axle further while braking (40 → 100–230 kN). The average split then never asks the rear
axle for more than it can carry, and the three methods end within the scatter of one
another (seed 1 and seeds 2–5: ±10–30 %, the order changing from seed to seed); the
towing-force correction is what brings the NLG force from ≈ 100 kN (no tug braking) and
12–13 kN (the paper's F_tol alone) to 3–6 kN (standard, seed 1; ``aeotts reproduce``,
variants ``consistent-as-published`` and ``consistent``). With the paper's own Eq. 6 split
(preset ``paper-model``: the nose-gear load on the front axle, rear axle 21 kN) the
average split overloads the rear axle and the optimized one wins by 57–76 % in the
standard condition over five seeds (tests/test_control.py, tests/test_study.py).

Cost: in Python floats, one call of :meth:`FollowUpController.step` (two
``tire.inverse_slip``, one ``tire.peak`` for the optimized distribution, two fuzzy
surface look-ups) costs 18 µs (avg-pi) to 26 µs (opt-fuzzy) on the 2-core development
machine (:func:`measure_step_cost`), 30–50 µs inside a run on a loaded machine; the two
``tire.inverse_slip`` are two thirds of it. The distribution and the two target slips
therefore run as one numba call (:func:`_slip_targets`: ``adhesion_limits``,
``distribute_*`` and ``tire.inverse_slip`` on the peak table, the same operations in the
same order, so bit for bit the same numbers; ``tests/test_control.py``), built on first
use by :mod:`aeotts_mj.core.compiled` (``@njit(cache=True)``; ``AEOTTS_KERNEL=python``
or no numba: the Python code, which also takes the speeds and surfaces off the table).
Measured with timeit on the state of a 3 s standard run (loaded 2-core VM): opt-fuzzy
29.5 µs a step in Python, 11 µs compiled; the rest is the slip loops and two fuzzy
surface look-ups of about 1 µs each.
"""

from __future__ import annotations

import collections
import math
import time
from typing import Any

import numpy as np

from aeotts_mj.control import fuzzy
from aeotts_mj.core import compiled as jit
from aeotts_mj.laws import tire as tire_mod
from aeotts_mj.control.interface import Command, Controller, Estimate, Measurements, Oracle
from aeotts_mj.core.params import CONTROLLERS, ParamError, Params, longitudinal_masses
from aeotts_mj.core.presets import preset

__all__ = [
    "required_force", "FtCorrection", "distribute_average", "distribute_optimized",
    "adhesion_limits", "target_slip", "measured_slip", "slip_filter_alpha", "SlipPID",
    "WheelSlipLoop", "slip_loop", "FollowUpController", "compiled_targets_available", "METHODS",
    "NoBraking", "make_controller", "measure_step_cost",
]

# ----------------------------------------------------------------- constants
# The controllers' tuning constants are fields of ``params.ControlParams`` (``params.control``);
# their tuned gains come from :mod:`aeotts_mj.control.tune` (``tune.gains_for``), given by the caller.


# -------------------------------------------------------------- required force
def required_force(F3: float, m1: float, m2: float, correction: float = 0.0) -> float:
    r"""Total tug braking force demanded [N], positive backwards.

    .. math:: F_{tol} = \max\!\big(0,\ m_1 F_3/m_2 + \Delta F\big)

    Parameters
    ----------
    F3 : float
        Aircraft main-wheel braking force (estimated), positive backwards [N].
    m1, m2 : float
        Longitudinal masses of tug and aircraft [kg] (``params.longitudinal_masses``).
    correction : float
        The towing-force correction ΔF [N] (:class:`FtCorrection`; 0: the paper's
        F_tol = m1·F3/m2).
    """
    F = m1 * F3 / m2 + correction
    return F if F > 0.0 else 0.0


class FtCorrection:
    r"""The towing-force correction ΔF = k_p·F̂t + k_i·∫F̂t dt + k_d·dF̂t/dt [N].

    The rate is the difference quotient of F̂t through a first-order filter of time
    constant ``rate_filter``; the integral is clamped to ±``integral_limit`` and does not
    integrate further into a demand that is already clipped at zero (a tug cannot push).
    Call :meth:`step` once per control period. :meth:`from_params` takes the five
    constants from ``params.control``.

    Parameters
    ----------
    period : float
        Control period [s].
    k_p : float
        Proportional gain [-] (``ControlParams.ft_correction_gain``).
    k_i : float
        Integral gain [1/s] (``ControlParams.ft_integral_gain``).
    k_d : float
        Rate gain [s] (``ControlParams.ft_rate_gain``).
    rate_filter : float
        Time constant of the rate filter [s], > 0 (``ControlParams.ft_rate_filter``).
    integral_limit : float
        Clamp of the integral term [N] (``ControlParams.ft_integral_limit``).
    """

    __slots__ = ("T", "k_p", "k_i", "k_d", "alpha", "limit", "prev", "rate", "integral")

    def __init__(self, period: float, k_p: float, k_i: float, k_d: float, rate_filter: float,
                 integral_limit: float):
        self.T = period
        self.k_p, self.k_i, self.k_d = float(k_p), float(k_i), float(k_d)
        self.alpha = 1.0 - math.exp(-period / rate_filter)
        self.limit = float(integral_limit)
        self.reset()

    @classmethod
    def from_params(cls, period: float, cp) -> FtCorrection:
        """The correction with the constants of ``cp`` (a :class:`params.ControlParams`).

        Parameters
        ----------
        period : float
            Control period [s].
        cp : ControlParams
            Its ``ft_correction_gain``, ``ft_integral_gain``, ``ft_rate_gain``,
            ``ft_rate_filter`` and ``ft_integral_limit`` (``params.control``).
        """
        return cls(period, cp.ft_correction_gain, cp.ft_integral_gain, cp.ft_rate_gain,
                   cp.ft_rate_filter, cp.ft_integral_limit)

    def reset(self) -> None:
        """Forget the previous F̂t and zero the rate and the integral (before the brake onset)."""
        self.prev = None
        self.rate = 0.0
        self.integral = 0.0

    def step(self, Ft: float, base: float) -> float:
        """ΔF [N] for this period's F̂t [N], given the uncorrected demand ``base`` = m1·F̂3/m2 [N].

        Parameters
        ----------
        Ft : float
            Estimated towing force F̂t of this period [N] (the estimator's ``Ft``).
        base : float
            Uncorrected demand m1·F̂3/m2 [N]; the integral holds while base + ΔF is
            below zero and F̂t pushes it further down (the demand is clipped at zero).
        """
        if self.prev is None:
            self.prev = Ft
        self.rate += self.alpha * ((Ft - self.prev) / self.T - self.rate)
        self.prev = Ft
        P = self.k_p * Ft
        D = self.k_d * self.rate
        I_new = self.integral + self.k_i * Ft * self.T
        if base + P + D + I_new < 0.0 and Ft < 0.0:
            I_new = self.integral                # conditional integration at the zero clip
        lim = self.limit
        self.integral = -lim if I_new < -lim else (lim if I_new > lim else I_new)
        return P + self.integral + D


# ---------------------------------------------------------------- distribution
def distribute_average(F_tol: float) -> tuple[float, float]:
    """(F1, F2) = (F_tol/2, F_tol/2) [N]: the paper's average distribution.

    Parameters
    ----------
    F_tol : float
        Demanded total tug braking force [N].
    """
    h = 0.5 * F_tol
    return h, h


def distribute_optimized(F_tol: float, F_N1: float, F_N2: float, F1_max: float,
                         F2_max: float) -> tuple[float, float]:
    r"""The optimized distribution (F1, F2) [N]: exact solution of the 2-variable QP.

    .. math::
        \min_{F_1, F_2}\ (F_1 - zF_{N1})^2 + (F_2 - zF_{N2})^2, \quad z = F_{tol}/(F_{N1} + F_{N2})

        \text{s.t. } F_1 + F_2 = T = \min(F_{tol}, T_{max}),\ 0 \le F_i \le F_{i,max},\
        F_1 F_{N2} \ge F_2 F_{N1}

    with :math:`T_{max} = F_{1,max} + \min(F_{2,max}, F_{1,max} F_{N2}/F_{N1})`, the
    largest total the constraints allow. On F1 + F2 = T the objective is a parabola in F1
    with vertex (F_f + T − F_r)/2; the constraints bound F1 to
    [max(0, T − F2,max, T·F_N1/(F_N1 + F_N2)), min(F1,max, T)], never empty for T ≤ T_max.

    Parameters
    ----------
    F_tol : float
        Demanded total [N], ≥ 0.
    F_N1, F_N2 : float
        Dynamic axle loads, front and rear [N].
    F1_max, F2_max : float
        Adhesion limits of the axles [N] (η·μ*_i·F_N,i).
    """
    if not F_tol > 0.0:
        return 0.0, 0.0
    if F_N1 < 0.0:
        F_N1 = 0.0
    if F_N2 < 0.0:
        F_N2 = 0.0
    F1_max = F1_max if F1_max > 0.0 else 0.0
    F2_max = F2_max if F2_max > 0.0 else 0.0
    N = F_N1 + F_N2
    if N <= 0.0:
        return 0.0, 0.0
    if F_N1 <= 0.0:
        return 0.0, 0.0          # ordering: a rear force with an unloaded front axle would lock rear first
    t_max = F1_max + min(F2_max, F1_max * F_N2 / F_N1)
    T = F_tol if F_tol < t_max else t_max
    z = F_tol / N
    Ff, Fr = z * F_N1, z * F_N2
    x = 0.5 * (Ff + T - Fr)
    lo = max(0.0, T - F2_max, T * F_N1 / N)
    hi = min(F1_max, T)
    if lo > hi:  # only by rounding at T = T_max: both ends agree to a few ulps
        lo = hi
    if x < lo:
        x = lo
    elif x > hi:
        x = hi
    return x, T - x


def adhesion_limits(v: float, F_N1: float, F_N2: float, scale1: float, scale2: float, tp,
                    margin: float) -> tuple[float, float, float, float]:
    """(F1_max, F2_max, λ*_1, λ*_2): η·μ*·F_N per axle [N] and the peak slips [-].

    Parameters
    ----------
    v : float
        Estimated tug speed [m/s].
    F_N1, F_N2 : float
        Dynamic axle loads, front and rear [N] (a negative load counts as 0).
    scale1, scale2 : float
        Surface friction scales under the front and rear axle [-] (1 on a dry runway).
    tp : TireParams
        The tug tyre (``params.tug_tire``).
    margin : float
        Adhesion margin η [-] (``ControlParams.adhesion_margin``).
    """
    lam1, mu1 = tire_mod.peak(v, tp, scale1)
    if scale2 == scale1:
        lam2, mu2 = lam1, mu1
    else:
        lam2, mu2 = tire_mod.peak(v, tp, scale2)
    return margin * mu1 * max(F_N1, 0.0), margin * mu2 * max(F_N2, 0.0), lam1, lam2


# ------------------------------------------------------------------ slip
def target_slip(F: float, F_n: float, v: float, tp, scale: float = 1.0) -> tuple[float, bool]:
    """(λ target, saturated): the stable-branch slip giving braking force ``F`` [N] (``tire.inverse_slip``).

    Parameters
    ----------
    F : float
        Demanded braking force of the wheel [N].
    F_n : float
        Normal load of the wheel [N].
    v : float
        Estimated tug speed [m/s].
    tp : TireParams
        The tug tyre (``params.tug_tire``).
    scale : float, optional
        Surface friction scale [-] (1 on a dry runway).
    """
    lam, sat = tire_mod.inverse_slip(F, F_n, v, tp, scale)
    return float(lam), bool(sat)


def measured_slip(v: float, omega: float, R: float, v_floor: float) -> float:
    r"""Braking slip from the estimated speed and the measured spin rate [-].

    .. math:: \lambda = (v - \omega R)/\max(v, v_{floor})

    Parameters
    ----------
    v : float
        Estimated tug speed [m/s].
    omega : float
        Measured wheel spin rate [rad/s].
    R : float
        Wheel radius [m].
    v_floor : float
        Low-speed guard of the denominator [m/s] (``ControlParams.slip_speed_floor``).
    """
    return (v - omega * R) / (v if v > v_floor else v_floor)


def slip_filter_alpha(period: float, tau: float) -> float:
    """Gain of the exact discretisation of the slip filter over one period, 1 − exp(−T/τ) (1 if τ ≤ 0).

    Parameters
    ----------
    period : float
        Control period T [s].
    tau : float
        Time constant τ of the filter [s] (``ControlParams.slip_filter_tau``; ≤ 0: no filter).
    """
    return 1.0 if tau <= 0.0 else 1.0 - math.exp(-period / tau)


# ------------------------------------------------------------------ loops
class SlipPID:
    """Discrete PID on the slip error with conditional-integration anti-windup.

    ``u = Kp·e + I + Kd·ė``, ``I ← I + Ki·e·T`` unless the unclipped ``u`` is above
    ``u_max`` with e > 0 or below 0 with e < 0; I is clamped to [0, u_max]; the output
    is clipped to [0, u_max]. ė is the backward difference of e over one period.
    Gains are passed per call so that the fuzzy PID can adapt them.

    Parameters
    ----------
    period : float
        Control period T [s].
    u_max : float
        Upper output limit [Pa] (the tug's ``brakes.tug_pressure_max``).
    """

    __slots__ = ("T", "u_max", "I", "e_prev", "started")

    def __init__(self, period: float, u_max: float):
        self.T = period
        self.u_max = u_max
        self.reset()

    def reset(self) -> None:
        """Zero the integrator and the previous error; the next :meth:`rate` is 0."""
        self.I = 0.0
        self.e_prev = 0.0
        self.started = False

    def rate(self, e: float) -> float:
        """ė [1/s] of this period's error (0 on the first call after a reset).

        Parameters
        ----------
        e : float
            This period's slip error λ* − λ [-].
        """
        return (e - self.e_prev) / self.T if self.started else 0.0

    def step(self, e: float, ec: float, kp: float, ki: float, kd: float, integrate: bool = True) -> float:
        """One period: output [Pa] for error ``e``, its rate ``ec`` [1/s] and the gains.

        Parameters
        ----------
        e : float
            Slip error λ* − λ [-].
        ec : float
            Its rate ė [1/s] (:meth:`rate`).
        kp : float
            Proportional gain [Pa] (pressure per unit slip error).
        ki : float
            Integral gain [Pa/s].
        kd : float
            Derivative gain [Pa·s].
        integrate : bool, optional
            False holds the integrator this period (the low-speed hand-over).
        """
        u_max = self.u_max
        I_new = self.I + ki * e * self.T if integrate else self.I
        u = kp * e + I_new + kd * ec
        if (u > u_max and e > 0.0) or (u < 0.0 and e < 0.0):
            I_new = self.I                       # conditional integration
            u = kp * e + I_new + kd * ec
        if I_new < 0.0:
            I_new = 0.0
        elif I_new > u_max:
            I_new = u_max
        self.I = I_new
        self.e_prev = e
        self.started = True
        if u < 0.0:
            return 0.0
        return u if u < u_max else u_max


class WheelSlipLoop:
    """One wheel's slip controller: measurement filter, then PI or fuzzy PID with anti-windup.

    Parameters
    ----------
    period : float
        Control period [s].
    p_max : float
        Upper output limit [Pa].
    k0 : (float, float, float)
        Base gains Kp0 [Pa], Ki0 [Pa/s], Kd0 [Pa·s].
    filter_tau : float
        Time constant of the measurement filter [s] (``ControlParams.slip_filter_tau``;
        0: no filter).
    surface : callable, optional
        Fuzzy surface ``(e_n, ec_n) -> (ΔKp, ΔKi, ΔKd)``; None: a fixed-gain PI(D).
    q : (float, float, float)
        Fuzzy output factors qp, qi, qd (gain units).
    Ke, Kec : float
        Fuzzy input scale factors [1/-], [s].
    load_ref : float
        Load of the tuning experiment [N] for the load schedule (0: no schedule).
    load_max : float
        Upper clip of the load factor (``ControlParams.fuzzy_load_scale_max``; the default
        1 leaves the gains unscaled).
    """

    __slots__ = ("pid", "k0", "surface", "q", "Ke", "Kec", "load_ref", "load_max", "alpha", "lam_f")

    def __init__(self, period: float, p_max: float, k0, *, filter_tau: float, surface=None,
                 q=(0.0, 0.0, 0.0), Ke: float = 0.0, Kec: float = 0.0, load_ref: float = 0.0,
                 load_max: float = 1.0):
        self.pid = SlipPID(period, p_max)
        self.k0 = tuple(float(k) for k in k0)
        self.surface = surface
        self.q = tuple(float(x) for x in q)
        self.Ke, self.Kec = float(Ke), float(Kec)
        self.load_ref, self.load_max = float(load_ref), float(load_max)
        self.alpha = slip_filter_alpha(period, filter_tau)
        self.lam_f = None

    def reset(self) -> None:
        """Reset the PID and restart the measurement filter at the next raw slip."""
        self.pid.reset()
        self.lam_f = None

    def filter(self, lam_raw: float) -> float:
        """Advance the measurement filter with this period's raw slip; the filtered slip [-].

        Parameters
        ----------
        lam_raw : float
            This period's raw measured slip [-] (:func:`measured_slip`); the first
            call after a reset starts the filter there.
        """
        lf = self.lam_f
        lf = lam_raw if lf is None else lf + self.alpha * (lam_raw - lf)
        self.lam_f = lf
        return lf

    def step(self, lam_ref: float, lam_raw: float, F_n: float, integrate: bool = True) -> float:
        """Pressure command [Pa] for the target ``lam_ref`` and the raw measured slip ``lam_raw``.

        Parameters
        ----------
        lam_ref : float
            Target slip λ* [-] (:func:`target_slip`).
        lam_raw : float
            Raw measured slip [-], filtered here (:meth:`filter`).
        F_n : float
            The wheel's normal load [N], for the load schedule of the fuzzy PID.
        integrate : bool, optional
            False holds the integrator (the low-speed hand-over).
        """
        e = lam_ref - self.filter(lam_raw)
        pid = self.pid
        ec = pid.rate(e)
        kp, ki, kd = self.k0
        if self.surface is not None:
            dkp, dki, dkd = self.surface(self.Ke * e, self.Kec * ec)
            qp, qi, qd = self.q
            kp += dkp * qp
            ki += dki * qi
            kd += dkd * qd
            if self.load_ref > 0.0:
                f = F_n / self.load_ref
                f = 1.0 if f < 1.0 else (self.load_max if f > self.load_max else f)
                kp *= f
                ki *= f
                kd *= f
        return pid.step(e, ec, kp, ki, kd, integrate)


def slip_loop(kind: str, params: Params, period: float, gains: dict, surface=None) -> WheelSlipLoop:
    """The slip loop of a method: ``kind`` is ``"pi"`` (ZN PI, fixed) or ``"fuzzy"`` (fuzzy PID).

    Its constants come from ``params.control`` (:class:`params.ControlParams`).

    Parameters
    ----------
    kind : str
        ``"pi"`` or ``"fuzzy"``.
    params : Params
        The parameter set (``params.control`` and ``brakes.tug_pressure_max``).
    period : float
        Control period [s].
    gains : dict
        Tuned gains (``tune.gains_for(params)``): ``kp`` [Pa], ``ki`` [Pa/s],
        ``ultimate_period_s`` [s] and, for the load schedule, ``experiment.normal_load_N`` [N].
    surface : callable, optional
        Fuzzy surface ``(e_n, ec_n) -> (ΔKp, ΔKi, ΔKd)`` (default ``fuzzy.get_surface()``);
        not used by ``"pi"``.
    """
    p_max = float(params.brakes.tug_pressure_max)
    c = params.control
    tau = float(c.slip_filter_tau)
    kp, ki = float(gains["kp"]), float(gains["ki"])
    if kind == "pi":
        return WheelSlipLoop(period, p_max, (kp, ki, 0.0), filter_tau=tau)
    if kind != "fuzzy":
        raise ValueError(f"slip loop kind must be 'pi' or 'fuzzy', got {kind!r}")
    if surface is None:
        surface = fuzzy.get_surface()
    kd = kp * c.fuzzy_kd_td * float(gains["ultimate_period_s"])
    load_ref = float(gains.get("experiment", {}).get("normal_load_N", 0.0)) if c.fuzzy_load_schedule else 0.0
    return WheelSlipLoop(period, p_max, (kp, ki, kd), filter_tau=tau, surface=surface,
                         q=(c.fuzzy_qp * kp, c.fuzzy_qi * ki, c.fuzzy_qd * kd),
                         Ke=3.0 / c.fuzzy_e_max, Kec=3.0 / c.fuzzy_ec_max, load_ref=load_ref,
                         load_max=c.fuzzy_load_scale_max)


class FollowUpController(Controller):
    """Required force → distribution → target slips → slip loops → brake pressures.

    Parameters
    ----------
    name : str
        ``avg-pi``, ``avg-fuzzy`` or ``opt-fuzzy``.
    params : Params
        The parameter set (masses, tug tyre and brakes, ``params.control``).
    period : float
        Control period [s].
    gains : dict
        Tuned gains (``tune.load_gains``' form; ``tune.gains_for(params)``: the ZN
        experiment of ``params``, which ``tune.make_tuned_controller`` passes).
    surface : callable, optional
        Fuzzy surface ``(e_n, ec_n) -> (ΔKp, ΔKi, ΔKd)`` (default ``fuzzy.get_surface()``).
    ft_correction : bool, optional
        False switches the whole towing-force correction off (F_tol = m1·F̂3/m2, the
        paper's); True applies it with the constants of ``params.control``; None (default)
        takes ``params.control.ft_correction``.
    distribution, loop : str, optional
        Override the method's distribution (``"average"``, ``"optimized"``) or slip loop
        (``"pi"``, ``"fuzzy"``), for studies of the two ingredients separately.
    """

    def __init__(self, name: str, params: Params, period: float, gains: dict | None = None,
                 surface=None, ft_correction: bool | None = None, distribution: str | None = None,
                 loop: str | None = None):
        if name not in METHODS:
            raise ParamError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
        self.name = name
        dist, kind = METHODS[name]
        dist = distribution or dist
        kind = loop or kind
        if dist not in ("average", "optimized"):
            raise ValueError(f"distribution must be 'average' or 'optimized', got {dist!r}")
        self.optimized = dist == "optimized"
        if gains is None:
            raise TypeError(f"controller {name!r} needs its tuned gains: pass tune.gains_for(params)")
        g = gains
        self.gains = g
        self.loops = (slip_loop(kind, params, period, g, surface), slip_loop(kind, params, period, g, surface))
        self.params = params
        self.period = period
        m1, m2 = longitudinal_masses(params)
        self.m1, self.m2 = float(m1), float(m2)
        c = params.control
        if ft_correction is None:
            ft_correction = bool(c.ft_correction)
        self.correction = FtCorrection.from_params(period, c) if ft_correction else None
        self.margin = float(c.adhesion_margin)
        self.probe_share = float(c.friction_probe_share)
        self.probe_min_speed = float(c.friction_probe_min_speed)
        self._n2_hist: collections.deque = collections.deque(
            maxlen=int(round(float(c.friction_probe_load_window) / period)) + 1)
        self._t_last = -math.inf
        self.tp = params.tug_tire
        self.R = float(params.tug.wheel_radius)
        self.p_per_N = self.R / float(params.brakes.tug_torque_gain)   # holding pressure per N of tyre force
        self.v_lo, self.v_hi = float(c.slip_speed_floor), float(c.slip_control_min_speed)
        self.p_max = float(params.brakes.tug_pressure_max)
        self.detail: dict[str, Any] = {}
        # the compiled distribution and target slips (_slip_targets), on the tyre's peak table
        self._k, self._lam_table = _curve_constants(self.tp)
        self._out = np.zeros(6)
        self.compiled = jit.compiled_wanted() and _targets_kernel(self._k, self._lam_table) is not None

    def reset(self) -> None:
        """Clear the slip loops' and the correction's states (done before the brake onset)."""
        for lp in self.loops:
            lp.reset()
        if self.correction is not None:
            self.correction.reset()

    def step(self, m: Measurements) -> Command:
        """The brake pressure commands (front, rear) [Pa] and diagnostics for one control period.

        Parameters
        ----------
        m : Measurements
            This period's measurements; the paper's method needs the axle loads and the
            surface scales (its inputs u): ``m.oracle``'s, or, under the ``onboard``
            sensing model, the estimate's ``N1``, ``N2``, ``s1``, ``s2``.

        Returns
        -------
        Command
            Pressures in [0, ``params.brakes.tug_pressure_max``] Pa; diagnostics
            ``slip_target_front``, ``slip_target_rear`` [-] and ``required_force_N`` [N].

        Raises
        ------
        ValueError
            If neither ``m.oracle`` nor the estimate gives the loads and the surface while braking.
        """
        est = m.estimate
        N2_est = getattr(est, "N2", None)
        if self.probe_share > 0.0 and N2_est is not None:     # the probe's load history, onset or not
            if m.t < self._t_last:                            # a new run on this instance
                self._n2_hist.clear()
            self._t_last = m.t
            self._n2_hist.append(float(N2_est))
        if est is None or m.t < m.t_onset - 1e-12:
            self.reset()
            self.detail = {"forces": (0.0, 0.0), "saturated": (False, False)}
            return Command(0.0, 0.0, {"slip_target_front": 0.0, "slip_target_rear": 0.0, "required_force_N": 0.0})
        oracle = m.oracle
        if oracle is not None:          # the paper's inputs u: the true loads and surface
            F_N1, F_N2, _ = oracle.normal_loads_N
            s1, s2, _ = oracle.friction_scales
        elif est.N1 is not None and est.s1 is not None:   # onboard: the estimator's
            F_N1, F_N2, s1, s2 = est.N1, est.N2, est.s1, est.s2
        else:
            raise ValueError(f"{self.name} needs the axle loads and the surface: the oracle's (sensing model "
                             f"'oracle') or the estimator's (Estimate.N1, N2, s1, s2)")
        base = self.m1 * est.F3 / self.m2
        corr = self.correction.step(est.Ft, base) if self.correction is not None else 0.0
        F_tol = required_force(est.F3, self.m1, self.m2, corr)
        v = est.v1
        v = v if v > 0.0 else 0.0
        tp = self.tp
        out = self._out
        if self.compiled and _TARGETS[0](float(F_tol), float(F_N1), float(F_N2), float(v), float(s1), float(s2),
                                         self.margin, self.optimized, self._k, self._lam_table, out) == 0:
            F1, F2, lam1, sat1, lam2, sat2 = out.tolist()
        else:                           # the reference (and the speeds and surfaces off the table)
            if self.optimized:
                F1_max, F2_max, _, _ = adhesion_limits(v, F_N1, F_N2, s1, s2, tp, self.margin)
                F1, F2 = distribute_optimized(F_tol, F_N1, F_N2, F1_max, F2_max)
            else:
                F1, F2 = distribute_average(F_tol)
            lam1, sat1 = tire_mod.inverse_slip(F1, F_N1, v, tp, s1)
            lam2, sat2 = tire_mod.inverse_slip(F2, F_N2, v, tp, s2)
        if self.probe_share > 0.0 and oracle is None and v >= self.probe_min_speed:   # the friction probe (module docstring)
            F1, F2, lam1, sat1, lam2, sat2 = self._probe(F_tol, F1, F2, lam1, sat1, lam2, sat2, F_N1, F_N2,
                                                         v, s1, s2)
        # weight of the slip loop: 1 above v_hi, 0 below v_lo (then the holding torque alone)
        v_lo = self.v_lo
        if v >= self.v_hi:
            w = 1.0
        elif v <= v_lo:
            w = 0.0
        else:
            w = (v - v_lo) / (self.v_hi - v_lo)
        om = m.omega_meas
        R = self.R
        vref = v if v > v_lo else v_lo
        lp1, lp2 = self.loops
        # plain floats (the sensors hand numpy scalars, several times slower in arithmetic)
        p1 = lp1.step(lam1, (v - float(om[0]) * R) / vref, F_N1, w >= 1.0)
        p2 = lp2.step(lam2, (v - float(om[1]) * R) / vref, F_N2, w >= 1.0)
        if w < 1.0:
            k = self.p_per_N
            p1 = w * p1 + (1.0 - w) * F1 * k
            p2 = w * p2 + (1.0 - w) * F2 * k
            # the holding pressure of a large demand may exceed the hydraulic limit: the
            # command is clipped to it here, as the actuator clips it (brakes.HydraulicBrake)
            p_max = self.p_max
            p1 = p1 if p1 < p_max else p_max
            p2 = p2 if p2 < p_max else p_max
        self.detail = {"forces": (F1, F2), "saturated": (bool(sat1), bool(sat2)),
                       "slip_meas": (lp1.lam_f, lp2.lam_f), "correction": corr}
        return Command(p1, p2, {"slip_target_front": float(lam1), "slip_target_rear": float(lam2),
                                "required_force_N": F_tol})

    def _probe(self, F_tol, F1, F2, lam1, sat1, lam2, sat2, F_N1, F_N2, v, s1, s2):
        """The friction probe: the rear axle takes at least ``probe_share``·F_tol, within its limit.

        F2' = max(F2, min(share·F_tol, F2,max)), F1' = F_tol − F2' (the total is unchanged),
        F2,max on the lowest rear-load estimate of the load window (module docstring);
        the target slips are recomputed for the new split. Returns the distribution's six
        outputs (F1, F2, λ1*, saturated1, λ2*, saturated2), unchanged if F2 is already larger.
        """
        tp = self.tp
        N2_low = min(self._n2_hist, default=F_N2)     # the history holds this period's F_N2 too
        _, F2_max, _, _ = adhesion_limits(v, F_N1, N2_low, s1, s2, tp, self.margin)
        F2p = min(self.probe_share * F_tol, F2_max)
        if not F2p > F2:
            return F1, F2, lam1, sat1, lam2, sat2
        F1, F2 = F_tol - F2p, F2p
        lam1, sat1 = tire_mod.inverse_slip(F1, F_N1, v, tp, s1)
        lam2, sat2 = tire_mod.inverse_slip(F2, F_N2, v, tp, s2)
        return F1, F2, lam1, sat1, lam2, sat2


# ------------------------------------------------ compiled distribution and slips
_K_NAMES = ("sigma0", "sigma2", "mu_c", "dmu", "v_s", "psi", "kappa", "v_eps", "g_floor",
            "v_hi", "lv_lo", "dlv", "s_lo", "s_hi", "ds", "ns", "nv", "inverse_tol", "inverse_maxit")
"""Order of the constant vector of :func:`_slip_targets`: the lumped steady curve of
``tire._Curve`` (σ0, σ2, μ_c, μ_s − μ_c, v_s, ψ, κ, v_ε, ``tire.G_FLOOR``), the peak
table's grid (``tire._PeakTable``: v_max, log v_ε, Δlog v, scale range and step, the node
counts) and the inverse's ``tire.INVERSE_TOL``, ``tire.INVERSE_MAXIT``."""


def _curve_constants(tp) -> tuple[np.ndarray, np.ndarray]:
    """(constant vector in ``_K_NAMES`` order, λ*(log v, scale) table) of the tug tyre's
    lumped curve and peak table (``tire._table``, built on first use)."""
    tab = tire_mod._table(tp, "lumped")
    cv = tab.curve
    k = np.array([cv.s0, cv.s2, cv.mu_c, cv.dmu, cv.vs, cv.psi, cv.kappa, cv.v_eps, tire_mod.G_FLOOR,
                  tab.v_hi, tab.lv_lo, tab.dlv, tab.s_lo, tab.s_hi, tab.ds, tab.ns, tire_mod.PEAK_TABLE_NV,
                  tire_mod.INVERSE_TOL, tire_mod.INVERSE_MAXIT], dtype=float)
    return k, np.ascontiguousarray(tab.lam, dtype=float)


def _curve_mu(lam, v, scale, k):  # pragma: no cover (runs compiled)
    """μ_b(λ, v, scale) of the lumped steady curve: ``tire._Curve.mu``, line by line."""
    v_eps, s0 = k[7], k[0]
    v_ref = v if v > v_eps else v_eps
    v_r = -lam * v_ref
    wR = v - lam * v_ref
    avr = abs(v_r)
    g = scale * (k[2] + k[3] * math.exp(-abs(v_r / k[4]) ** k[5]))
    gf = g if g > k[8] else k[8]
    beta = s0 * avr / gf + k[6] * abs(wR)
    z = v_r / beta if beta > 0.0 else 0.0
    return -(s0 * z + k[1] * v_r)


def _peak(v, s, k, table):  # pragma: no cover (runs compiled)
    """(λ*, μ*, on the table) at (v, s): ``tire._PeakTable.peak_scalar`` on the table only."""
    if v < k[7]:
        v = k[7]
    if not (v <= k[9] and k[12] <= s <= k[13]):
        return 0.0, 0.0, False
    nv, ns = int(k[16]), int(k[15])
    x = (math.log(v) - k[10]) / k[11]
    i = int(x)
    if i >= nv - 1:
        i = nv - 2
    fx = x - i
    y = (s - k[12]) / k[14]
    j = int(y)
    if j >= ns - 1:
        j = ns - 2
    fy = y - j
    a = table[i, j] + fy * (table[i, j + 1] - table[i, j])
    b = table[i + 1, j] + fy * (table[i + 1, j + 1] - table[i + 1, j])
    lam = a + fx * (b - a)
    return lam, _curve_mu(lam, v, s, k), True


def _inverse(F, F_n, v, s, k, table):  # pragma: no cover (runs compiled)
    """(λ, saturated, on the table): ``tire._inverse_scalar`` (Illinois on [0, λ*]), line by line."""
    if not F > 0.0:
        return 0.0, False, True
    v = v if v > k[7] else k[7]
    lam_pk, mu_pk, ok = _peak(v, s, k, table)
    if not ok:
        return 0.0, False, False
    if not F_n > 0.0:
        return lam_pk, True, True
    target = F / F_n
    if target > mu_pk:
        return lam_pk, True, True
    tol = k[17]
    a, fa = 0.0, -target
    b, fb = lam_pk, mu_pk - target
    if fb <= tol:
        return lam_pk, False, True
    side = 0
    c = b
    for _ in range(int(k[18])):
        c = (a * fb - b * fa) / (fb - fa)
        fc = _curve_mu(c, v, s, k) - target
        if abs(fc) <= tol:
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
        if b - a <= tol:
            c = 0.5 * (a + b)
            break
    return c, False, True


def _slip_targets(F_tol, F_N1, F_N2, v, s1, s2, margin, optimized, k, table, out):  # pragma: no cover
    """The distribution and both target slips of :meth:`FollowUpController.step` in one
    compiled call: ``adhesion_limits`` + ``distribute_optimized`` (or ``distribute_average``)
    + two ``tire.inverse_slip``, with the same arithmetic (``tests/test_control.py``
    compares them). out = (F1, F2, λ1, saturated1, λ2, saturated2). Returns 0, or 1 if a
    speed or surface is off the peak table (the caller then runs the Python code, which
    maximises the curve directly there)."""
    if optimized:
        lam1, mu1, ok1 = _peak(v, s1, k, table)
        if s2 == s1:
            mu2, ok2 = mu1, ok1
        else:
            lam2, mu2, ok2 = _peak(v, s2, k, table)
        if not (ok1 and ok2):
            return 1
        F1, F2 = distribute_optimized(F_tol, F_N1, F_N2, margin * mu1 * max(F_N1, 0.0),
                                      margin * mu2 * max(F_N2, 0.0))
    else:
        F1, F2 = distribute_average(F_tol)
    l1, t1, ok1 = _inverse(F1, F_N1, v, s1, k, table)
    l2, t2, ok2 = _inverse(F2, F_N2, v, s2, k, table)
    if not (ok1 and ok2):
        return 1
    out[0] = F1
    out[1] = F2
    out[2] = l1
    out[3] = 1.0 if t1 else 0.0
    out[4] = l2
    out[5] = 1.0 if t2 else 0.0
    return 0


_TARGETS = [None]         # the compiled _slip_targets once built (None before, or if it cannot be)


def _targets_kernel(k: np.ndarray, table: np.ndarray):
    """:func:`_slip_targets` compiled (``core.compiled.compile_kernel``; the first call
    compiles it on a problem of the curve ``k``, ``table``), or None."""
    if _TARGETS[0] is None:
        _TARGETS[0] = jit.compile_kernel(
            "controller slip targets", _slip_targets,
            (1.0e4, 1.0e5, 1.0e5, 8.0, 1.0, 1.0, 0.95, True, k, table, np.zeros(6)),
            jitable=(_curve_mu, _peak, _inverse, distribute_optimized, distribute_average)) or False
    return _TARGETS[0] or None


def compiled_targets_available(params: Params | None = None) -> bool:
    """Whether the controllers run the compiled distribution and target slips.

    True when numba is importable, :func:`_slip_targets` compiles (the first call compiles
    it: about 1.5 s in a fresh install, 0.1 s from numba's cache later) and
    ``AEOTTS_KERNEL`` does not ask for Python.

    Parameters
    ----------
    params : Params, optional
        Its tug tyre is the curve the first compilation runs on (default: the default
        preset's).
    """
    tp = (params or preset()).tug_tire
    return jit.compiled_wanted() and _targets_kernel(*_curve_constants(tp)) is not None


METHODS: dict[str, tuple[str, str]] = {
    "avg-pi": ("average", "pi"),
    "avg-fuzzy": ("average", "fuzzy"),
    "opt-fuzzy": ("optimized", "fuzzy"),
}
"""The paper's three methods: name -> (distribution, slip loop)."""


class NoBraking(Controller):
    """``none``: the tug does not brake (the baseline that shows the problem).

    Parameters
    ----------
    params : Params, optional
        Not used.
    period_s : float, optional
        Not used [s].
    """

    name = "none"

    def __init__(self, params: Params | None = None, period_s: float | None = None):
        pass

    def step(self, m: Measurements) -> Command:
        """0 Pa on both axles, zero diagnostics.

        Parameters
        ----------
        m : Measurements
            Not used.

        Returns
        -------
        Command
        """
        return Command(0.0, 0.0, {"slip_target_front": 0.0, "slip_target_rear": 0.0, "required_force_N": 0.0})


def make_controller(name: str, params: Params, period: float, gains: dict | None = None):
    """The controller called ``name`` (one of ``params.CONTROLLERS``); ``gains`` as for
    :class:`FollowUpController`, needed by every controller but ``none`` (the caller gets
    them from ``tune.gains_for``; ``tune.make_tuned_controller`` does so by default).

    Parameters
    ----------
    name : str
        ``none`` or one of :data:`METHODS` (``avg-pi``, ``avg-fuzzy``, ``opt-fuzzy``);
        another name raises ``ParamError``.
    params : Params
        The parameter set.
    period : float
        Control period [s].
    gains : dict, optional
        Tuned gains (``tune.gains_for(params)``); not used by ``none``.
    """
    if name == "none":
        return NoBraking(params, period)
    if name not in CONTROLLERS or name not in METHODS:
        raise ParamError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    return FollowUpController(name, params, period, gains=gains)


def measure_step_cost(name: str = "opt-fuzzy", params: Params | None = None, calls: int = 20000,
                      gains: dict | None = None) -> float:
    """Mean wall time of one :meth:`FollowUpController.step` [s] on a representative input
    (``gains``: the controller's tuned gains, ``tune.gains_for(params)``).

    The input is a braking state at 8 m/s with the standard static loads and a demand of
    about half the adhesion, varied slightly per call so that nothing is cached.

    Parameters
    ----------
    name : str, optional
        Controller name (:func:`make_controller`).
    params : Params, optional
        The parameter set (default: the default preset).
    calls : int, optional
        Number of timed calls.
    gains : dict, optional
        Tuned gains of the controller (``tune.gains_for(params)``), needed by every
        controller but ``none``.
    """
    params = preset() if params is None else params
    ctl = make_controller(name, params, params.sim.timestep * params.sim.control_substeps, gains)
    R = params.tug.wheel_radius
    inputs = []
    for j in range(64):
        v = 8.0 + 0.01 * j
        est = Estimate(t=1.0, Ft=500.0 * (j % 7 - 3), v1=v, v2=v, x1=0.0, x2=0.0, F1=3e4, F2=2e4,
                       F3=3.0e5 + 1e3 * j, a1=-5.0, a2=-5.0, H=500.0 * (j % 7 - 3))
        inputs.append(Measurements(t=1.0, t_onset=0.5, estimate=est,
                                   omega_meas=(v * 0.99 / R, v * 0.985 / R, v / 0.56),
                                   brake_pressure_Pa=(1.0e6, 1.0e6), brake_torque_Nm=(2.0e3, 2.0e3), speed_meas=v,
                                   oracle=Oracle((1.9e5 + 100.0 * j, 1.2e5, 4.0e5), (1.0, 1.0, 1.0))))
    step = ctl.step
    t0 = time.perf_counter()
    for i in range(calls):
        step(inputs[i & 63])
    return (time.perf_counter() - t0) / calls
