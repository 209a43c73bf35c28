r"""State estimator of the towing train: an unscented Kalman filter (paper §3.1, docs/model.md §5).

The estimator sees what the tug can see: the two longitudinal accelerometers, the three
wheel-speed sensors, the tyre normal loads (the paper's inputs u), the torque capacity of
the tug's own hydraulic brakes and the surface friction scales. It never reads MuJoCo
data. Every call of :meth:`UKFEstimator.step` returns an :class:`Estimate`: the towing
force on the nose landing gear, the speeds and positions of both vehicles, the three tyre
braking forces and the filtered accelerations.

Conventions (docs/model.md §4)
-------------------------
x forward; speeds and positions are world-horizontal (x1, x2 are the MuJoCo joint
coordinates ``tug_x``, ``aircraft_x``, both 0 at the start). F1, F2, F3 are the braking
forces of the tug front, tug rear and aircraft main tyres, positive backwards; Ft is the
towing force on the NLG, positive when the tug pulls the aircraft forward::

    m1·ẍ1 = −H − F1 − F2,        m2·ẍ2 = +H − F3,        H = Ft + δ                 (1)

with (m1, m2) = :func:`params.longitudinal_masses`. **Ft** is the clamp force along the
tug's longitudinal axis: the force of the PUHS contact law (paper Eqs. 15–22, puhs.py)
and the force ``plant.Plant.Ft`` reports. **H** is its world-horizontal part, the force
that accelerates the two masses. They differ by the horizontal share of the clamp's
vertical force F_GF when the tug pitches, H = Ft·cos θ1 + F_GF·sin θ1 ≈ Ft + δ with
δ = θ1·F_GF (section "Pitch" below). The paper neglects pitch in Eqs. 1–2 (δ = 0); with
its h2 = 10 m the nose load reaches 300 kN while braking and the tug pitches by a few
milliradians, so δ is 0.5–2 kN on a class A runway (more than 10 % of the force extrema
under follow-up braking) and up to 7 kN on class C.

State, measurements, inputs (the paper's)
-----------------------------------------
::

    x = [Ft, ẋ1, ẋ2, x1, x2]                     [N, m/s, m/s, m, m]
    z = [ẍ1, ẍ2]                                 the accelerometers [m/s²]
    u = ω1, ω2, ω3, F_N1, F_N2, F_N3, T_b1, T_b2, scale;   x(0) = [0, v0, v0, 0, 0]

The accelerometers report the *mean* acceleration over the sensor period (sensors.py:
Δv/T); every force below is therefore a mean over the estimator step T, and so is the
measurement model.

Tyre forces
-----------
*Tug wheels, F1 and F2: the wheel equation with the known brake torque.* The paper's
wheel equations (Eqs. 3–5), J3·ω̇ = F·R1 − T_b, integrated over one step give the mean
tyre force exactly::

    F_i = (T_b,i + J3·(ω_i(k) − ω_i(k−1))/T)/R1                                      (2)

T_b,i is the torque capacity of the friction brake, which is the torque it applies while
the wheel turns against its pads (plant.py applies ±T_cap whenever the wheel slips). The
wheel-speed noise σ_ω enters as J3·√2·σ_ω/(T·R1) ≈ 57 N per wheel. The tyre model at the
estimated slip would need the tug speed to a fraction of a mm/s for that accuracy (slip
stiffness σ0/κ ≈ 20 per unit slip at F_N ≈ 130 kN is 0.23 N per µm/s), so (2) is used
while the wheel turns. A wheel with |ω|·R1 < ``EstimatorParams.lock_speed`` at either end of the step
may have locked during it, and a locked brake holds less than T_b: the force is then the
smaller of (2) and the sliding tyre, F̄_N·(g(ẋ1) + σ2·ẋ1) (the λ = 1 end of the LuGre
curve, at the mean load: a wheel that bounces off a class C runway has no force), and R
of ẍ1 is widened by half that force (a stuck brake holds anything below T_b: at the stop
ẍ1 then no longer pins the towing force, and the clamp model (4) carries it).

*Aircraft main wheel, F3: the dynamic lumped LuGre model with a bristle observer.* The
aircraft's brake torque is unknown to the tug, so F3 comes from the paper's LuGre tyre,
in its average-lumped form (tire.py, docs/model.md §10) run dynamically. The observer keeps
the mean bristle deflection z3 and advances it with the exact exponential update at the
slip velocity of the estimated aircraft speed, v_r = ω3·R2 − ẋ̂2 (ω3 the mean of the
readings at both ends of the step, ẋ̂2 the mean speed over it)::

    β   = σ0·|v_r|/g(v_r) + κ·|ω3·R2|,      z_ss = v_r/β
    z(t) = z_ss + (z0 − z_ss)·e^(−β·t)                                              (3)
    F̄3  = −N̄3·(σ0·z̄ + σ1·(z(T) − z0)/T + σ2·v_r),     z̄ = z_ss + (z0 − z_ss)·φ(β·T)

with φ(y) = (1 − e^(−y))/y: the exact step mean of the lumped force at frozen v_r. The
dynamic model follows the bristle lag of the true force in the brake ramp, where the
steady curve at the same slip is off by 5–10 kN. Its weakness is the wheel-speed noise: at
small slip ∂F3/∂v_r ≈ N3·σ0/(κ·v) ≈ 1.8e6 N per m/s turns σ_ω·R2 ≈ 11 mm/s into ≈ 20 kN,
sixty times the aircraft accelerometer's m2·σ_a = 0.32 kN. The filter is told so (R
below, from that slope every step), and the F3 it reports fuses (3) with the
accelerometer's value H̄ − m2·ẍ2 by their variances.

Process model
-------------
The paper's Eq. 29 sets Ft(k) to the rigid-coupling value (m1·F3 − m2·(F1 + F2))/(m1 + m2)
of the tyre forces of step k − 1. It has no memory and no clamp dynamics, while the clamp
rings at about 2 Hz around that value (docs/model.md §10; 3.5 kN rms, 10 kN peak in the
unbraked stop): Eq. 29 needs a process noise as large as the ringing and then cannot
filter. A **coupled** model is used instead. The PUHS is the spring-damper of Eqs. 15–22
between the two masses; with the nose-wheel centre at r = (rx, rz) from its seat in the
tug frame, Ft = −K·rx for the engaged contacts, and rx changes with the relative speed of
the nose wheel and the seat, which sits at the height ℓ relative to the tug's CG and so
moves with the tug's pitch rate too::

    dFt/dt = K·(ẋ1 − ẋ2 + ℓ·θ̇1) + C·(ẍ1 − ẍ2) + w_F                                  (4)
    K = k3·(cos²α1 + cos²α2)      all contacts engaged
    K = k3·cos²α2 / k3·cos²α1     front / rear baffle lifted
    C = c3·(cos²α1 + cos²α2),     ℓ = z_c + r_z

z_c the nose-wheel centre's height above the tug CG (−0.057 m), r_z the wheel centre's
vertical position in the clamp (negative when the nose load presses it down; ℓ ≈ −0.12 m
at 300 kN). The contact state and r_z follow from (Ft, F_GF) by the linear contact law
with all three contacts engaged: Δl_i = δ_i0 − n_i·r, (Ft, F_GF) = Σ k3·Δl_i·n_i, solved for r
(the baffles of the paper preset stay engaged up to Ft ≈ 100 kN because the nose load
presses the wheel into the clamp; a baffle whose Δl_i would be negative has lifted).
With the true speeds, (4) explains the plant's dFt/dt to 1.8 kN/s rms out of 80 kN/s on a
class A runway and to 6.5 kN/s on class C with θ̇1 estimated as below (1.2 and 4 kN/s with
the true θ̇1; 4.7 and 17 kN/s without the pitch-rate term).

The speeds are propagated with the accelerometers, which *are* the step means of ẍ1 and
ẍ2: the tug's forces are known to ~100 N, the aircraft's are not (a 20 kN error of F3 is
0.3 m/s²), and driving both speeds by measured accelerations makes the relative speed in
(4) as good as the sensors. With the inputs held over the step the propagation is exact::

    ẋ_i(k) = ẋ_i(k−1) + T·z_i,      x_i(k) = x_i(k−1) + T·ẋ_i(k−1) + ½·T²·z_i
    Ft(k)  = Ft(k−1) + K·((ẋ1 − ẋ2)(k−1) + ℓ·θ̇1)·T + ½·K·(z1 − z2)·T² + C·(z1 − z2)·T  (5)

(K and ℓ at Ft(k−1). The contact state of a step is that of the prior mean Ft(k−1), for
every sigma point: with Merwe's α = 0.1 the points lie 0.22 σ from the mean and carry
weights of 10 and −96, so a model that switched K between the points would move the
predicted mean by ten times the jump; measured, a single step then put P_FtFt at
(12 kN)² on a class C tow. In one state both models are affine and the filter exact.)

Measurement model
-----------------
::

    ẍ1 = (−H̄ − F1 − F2)/m1,        ẍ2 = (H̄ − F̄3(ẋ2 − c1·z2))/m2                        (6)
    H̄  = Ft − c1·(K·(ẋ1 − ẋ2 + ℓ·θ̇1) + C·Δz) + c2·K·Δz + δ̄,     Δz = z1 − z2
    c1 = τ + T/2,     c2 = ½·(τ² + τ·T + T²/3)

H̄ is the mean of H over the accelerometer's averaging window [t − T − τ, t − τ],
integrated back from the state at the end of the step t with (4) (c1, c2 the first and
half the second moment of the look-back over the window); τ = ``sensors.accel_delay`` is
the window's lag, half a physics step on MuJoCo's trajectory and 0 for a continuous-time
plant. Measured without sensor noise: with τ = 0 the estimate lags the true force by
0.5 ms (its error is −0.5 ms·dFt/dt, correlation 0.94) and the force RMSE is 11 N; with
τ = h/2 it is 4 N (Table 1 geometry, opt-fuzzy, standard). δ̄ is the mean of δ at both
ends. ẍ1 carries the towing force (m1·σ_a = 68 N of noise per sample, beside 80 N from
the wheel speeds in F1 + F2); ẍ2, through F̄3's slip dependence, carries the aircraft
speed where the tyre is on the steep part of its curve (free rolling, start of the brake
ramp), which bounds the speeds' drift over a long tow.

Pitch
-----
Quasi-static, from the loads (the paper's vertical model, docs/model.md §2: a rigid tug on its
two tyre springs k1, k2, the runway taken as flat between the axles)::

    θ1 ≈ ((F_N1 − F_N1,0)/k1 − (F_N2 − F_N2,0)/k2)/(l1 + lr),      F_GF ≈ F_N1 + F_N2 − m1·g
    δ = θ1·F_GF,       θ̇1 ≈ (θ1(k) − θ1(k−1))/T

(F_N,0 the static loads, θ1 > 0 front down.) It misses the runway's height difference
between the axles, which no sensor of this set observes: about 0.8 mrad rms on a class A
runway (≈ 160 N of δ at the paper's nose loads), 3 mrad on class C. The estimate of H
is not affected; the tug-frame Ft inherits that error.

Noise covariances
-----------------
R is the accelerometer variance plus the variance of the force inputs that the model
takes as known, each divided by its mass (σ_a = ``sensors.accel_noise_std`` over T,
σ_ω = ``SensorParams.wheel_speed_noise_std``)::

    R = diag(σ_a² + (σ_F12/m1)²,  σ_a² + (σ_F3/m2)²)
    σ_F12 = 2·J3·σ_ω/(T·R1)                      two wheels, each a difference of two readings
    σ_F3² = (|∂F̄3/∂v_r|·R2·σ_ω/√2)² + (f3_model_rel_std·F̄3)²     (slope by central difference)

Q is diagonal, q²·T for a white-noise intensity q::

    Q_Ft = q_F²·T       q_F = force_process_std_clamped while the contacts are engaged,
                        plus the covariance-matching excess below; q_F =
                        EstimatorParams.force_process_std with a baffle lifted (model (4)
                        then misses the vertical motion of the wheel in the clamp)
    Q_v  = (σ_a·T)² + q_v²·T      the accelerometer noise integrated by (5), plus
                        q_v = EstimatorParams.speed_process_std
    Q_x  = q_x²·T       q_x = EstimatorParams.position_process_std

*Adaptive Q_Ft.* The roughness of the runway is not known to the estimator, and (4)'s
residual is three times larger on class C (the pitch-rate estimate is worse). The
innovation of ẍ1 measures it: with m_ν and m_S exponential averages (time constant
``EstimatorParams.adapt_time``) of ν1² and of its predicted variance S11, the prior force variance was
short by (m_ν − m_S)·m1², which is added to Q_Ft when positive (covariance matching,
Mehra 1972), capped at the lifted-baffle value.

Outputs
-------
Ft, ẋ1, ẋ2, x1, x2 from the posterior state; F1, F2 from (2); H = Ft + δ; the reported F3
is the variance-weighted mean of the tyre model (3) at the posterior speed and of the
accelerometer's H̄ − m2·ẍ2 (variance (m2·σ_a)² + P_FtFt); a1 = (−H̄ − F1 − F2)/m1 and
a2 = (H̄ − F3)/m2 with the posterior H̄. With these sensors the accelerometer dominates
everywhere (at small slip the model's wheel-speed noise, on the flat top of the curve its
3 % structural error, are both several times its 0.32 kN), so F3 and a2 carry about the
accelerometer's resolution (0.3–0.5 kN, 5e-3 m/s²) and no lag.

Onboard
-------
Under ``sensing.model = onboard`` (docs/sensing.md) the loads come from
``control/loads.py`` and the tug tyres' friction from ``control/friction.py``, and the
tyre model (3) is not used (N̄3 = 0, R[1, 1] = :data:`UNMEASURED_ACCEL_VAR`): the reported
F3 is the accelerometer's H̄ − m2·ẍ2 and the towing force is pinned by the tug's own
equation. That holds with the data link too: its main-wheel speed is 50 ms old
(``sensing.link_latency``) and (3) would run on the estimated main-gear load. Measured
(MuJoCo, standard, opt-fuzzy, seed 1, onboard; errors over the braking phase), with the
link's ω3 in (3) as the oracle's would be:

* the stale ω3·R2 is 0.23 m/s rms off the present one (the wheel decelerates at ~3 m/s²
  and the anti-skid cycles its slip), against the slip velocities of 0.6 m/s it is meant
  to resolve; the filter moved ẋ̂2 by 0.13 m/s rms to fit it, and the towing force's RMSE
  was 9.6 kN (0.19 kN without the link), the peak NLG force 31.4 kN (17.1 kN);
* the estimated main-gear load is 84 kN rms off (on 390 kN: 21 %), with or without the
  link; with the true loads and the 50 ms link the force RMSE was 50 kN (the model's
  F3 then even more confident);
* with a zero-latency link (not a real one) and the true loads the force RMSE was still
  1.6 kN: (3) with its 3 % model error (``f3_model_rel_std``) is over-confident against
  the accelerometer's 0.3–0.5 kN, and its errors are slow, not white;
* with an honest variance (the load's 21 % and the remaining latency error in var_F3)
  and ω3 carried over the latency by the filter's own ẋ̂2 history (ω3·R2 + ẋ̂2(t) −
  ẋ̂2(t − L): the slip velocity as it was, 0.09 m/s rms off), the force RMSE was 182 N,
  ẋ̂2's 0.8 mm/s, the peak 16.9 kN: against 180 N, 0.4 mm/s and 16.6 kN without the
  model. A zero-latency link with the honest load variance bounds what any carry-over can
  reach: 184 N and 16.6 kN.

So the link's main-wheel speed cannot improve on the accelerometer's F3, and the
estimator does not use it; the link's brake onset is used (``loop/period.py``: the
earlier of the link's report and the tug's own detection).

Numerical safeguards
--------------------
After every step P is symmetrised and :data:`P_JITTER` is added to its diagonal. A
Cholesky failure (``numpy.linalg.LinAlgError`` from the sigma-point square root) or a
non-finite result restores the state from before the step, resets P to :data:`P_FLOOR`,
counts the event in :attr:`UKFEstimator.cholesky_resets` and redoes the step once (a
second failure skips the step's update, also counted).

Rate
----
``EstimatorParams.rate`` must be at least :data:`MIN_RATE` and divide the control rate
by an integer n: the filter then runs on every n-th call with the inputs of the n
control periods (mean accelerations and brake torques, wheel speeds and loads at both
ends); the calls in between return the last estimate with its speeds and positions moved
on by the accelerometers. Anything else raises :class:`params.ParamError`.

Cost (``aeotts bench`` measures it: ``components.estimator_step_us``)
--------------------------------------------------------------------
filterpy's UKF loops over the 11 sigma points in Python: it calls fx and hx once per
point and builds the sigma points row by row. Two implementations of the same filter are
here, selected by ``UKFEstimator(..., compiled=)`` (default: compiled unless
``AEOTTS_KERNEL=python``, :mod:`aeotts_mj.core.compiled`):

* **compiled** (:class:`CompiledUKF`): one numba call per step (:func:`_ukf_kernel`)
  does what the batched filterpy filter does, the noise R[1, 1] from the tyre model's
  slope and the symmetrisation of P included, in plain loops over the 11 points with no
  allocation in Python; the tyre model (3) is :func:`_tyre_mean`, ``_f3_many``'s loop
  body for one speed (bit for bit, tested). Built on first use with ``@njit(cache=True)``:
  about 3 s of compilation in the first process after an install or a change of this
  file, 0.4 s to load from numba's cache in later ones. Without numba (or if it fails to
  compile) one line on standard error, and the batched filter runs.
* **batched filterpy** (:func:`_filter_classes`), the reference: filterpy's filter with
  its per-point loops batched: (5) and the H̄ part of (6) are affine in the state within
  one contact state of the clamp, so all points go through one matrix product; only the
  tyre model (3) is evaluated per point, in one loop of plain floats.

Both are filterpy's stock filter to round-off (``tests/test_estimator.py`` runs them side
by side). The compiled sums run in another order than numpy's BLAS calls; the sigma-point
weights (10 and −96) amplify that round-off: replaying a 3 s opt-fuzzy run, the compiled
Ft is within 7e-8 N of the batched one (2e-11 of its range), the speeds within 3e-12 m/s;
in the closed loop of that run the recorded forces differ by at most 8e-7 N. Measured
with timeit on the state of a 3 s standard opt-fuzzy run (2-core AMD EPYC VM, loaded):
batched 170–175 µs a step, compiled 21–23 µs, most of it the Python of :meth:`step`
around the call (the kernel itself is 3–4 µs). Onboard, the load estimator and the two
wheels' friction estimators are compiled the same way, bit for bit (``control/loads.py``,
``control/friction.py``, "Compiled step"): timeit on one braking period's inputs, 48 µs a
period in Python, 11 µs compiled (loaded 2-core VM).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from aeotts_mj.control.friction import FrictionEstimator, wet_prior
from aeotts_mj.control.interface import Estimate, Estimator
from aeotts_mj.control.loads import LoadEstimator
from aeotts_mj.core import compiled as jit
from aeotts_mj.core.params import ESTIMATOR_MIN_RATE, G, ParamError, Params, longitudinal_masses
from aeotts_mj.laws.lugre import bristle_beta, bristle_update_mean, stribeck_g
from aeotts_mj.laws.sensors import accel_delay as accel_delay_of, accel_noise_std

__all__ = ["Estimate", "UKFEstimator", "make_estimator", "MIN_RATE", "CompiledUKF", "compiled_filter_available"]

# ------------------------------------------------------------------ constants
# The tuning of the filter (process noise, model error, covariance matching, lock
# detection) is in params.EstimatorParams; what follows is fixed by the method.

MIN_RATE = ESTIMATOR_MIN_RATE
"""Lowest estimator rate [Hz]: ``params.ESTIMATOR_MIN_RATE`` (100 Hz). ``params.validate``
checks the rate at load; the estimator checks again against the period it is given."""

P0_STD = (2.0e3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3)
"""Initial standard deviations of [Ft, ẋ1, ẋ2, x1, x2] [N, m/s, m/s, m, m]: the run starts
at the home keyframe, rolling at the known initial speed v0 (the paper's input u) from
x = 0; 2 kN covers the clamp's settling at the start."""

P_FLOOR = np.diag(np.square(P0_STD))
"""Covariance P is reset to after a Cholesky failure: the initial covariance, loose
enough for any state the filter can be in, tight enough to keep the sigma points inside
the models' domain (speeds ± 3 mm/s)."""

P_JITTER = np.diag(np.square((1.0, 1.0e-6, 1.0e-6, 1.0e-6, 1.0e-6)))
"""Added to P's diagonal after every step [N², (m/s)², (m/s)², m², m²]: 1 N and 1 µm/s,
far below the filter's own uncertainty (≥ 100 N, ≥ 1 mm/s), enough to keep P positive
definite in floating point."""

_SLOPE_DV = 1.0e-3
"""Speed step of the central difference ∂F̄3/∂v_r in R [m/s]."""


class UKFEstimator(Estimator):
    """UKF of x = [Ft, ẋ1, ẋ2, x1, x2] from the accelerometers (module docstring).

    Parameters
    ----------
    params : Params
    period : float
        Control period [s]: the interval between calls of :meth:`step`.
    statics : model.Statics
        Static loads of the parameter set (tyre loads, clamp precompressions).
    accel_delay : float, optional
        Lag of the accelerometers' averaging window [s] (:func:`make_estimator`).
    compiled : bool, optional
        True: the compiled filter (:class:`CompiledUKF`) if numba is there; False:
        filterpy's, batched (the reference); None (default): compiled unless
        ``AEOTTS_KERNEL=python`` (module docstring, "Cost").

    Raises
    ------
    ParamError
        If ``params.estimator.rate`` is below :data:`MIN_RATE` or does not divide the
        control rate 1/period by an integer.

    Attributes
    ----------
    ukf : CompiledUKF or filterpy.kalman.UnscentedKalmanFilter
        The filter (x, P, Q, R as in the module docstring).
    decimation : int
        Control periods per estimator step.
    T : float
        Estimator step [s].
    cholesky_resets : int
        Steps that needed the P reset (Cholesky failure or non-finite result).
    steps : int
        Estimator steps run.
    """

    def __init__(self, params: Params, period: float, statics, accel_delay: float | None = None,
                 compiled: bool | None = None):
        ep = params.estimator
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ParamError(f"estimator: the control period must be a positive number of seconds, got {period!r}")
        control_rate = 1.0 / period
        ratio = control_rate / ep.rate
        n = round(ratio)
        if ep.rate < MIN_RATE or n < 1 or abs(ratio - n) > 1e-9 * ratio:
            raise ParamError(f"estimator.rate must be at least {MIN_RATE:g} Hz and divide the control rate "
                             f"{control_rate:g} Hz by an integer, got {ep.rate:g} Hz")
        self.decimation = int(n)
        self.period = float(period)
        self.T = T = period * n
        # the accelerometer's averaging window ends accel_delay before the step's end (sensors.py)
        tau = accel_delay_of(params.sim.timestep) if accel_delay is None else float(accel_delay)
        if not (math.isfinite(tau) and 0.0 <= tau < T):
            raise ParamError(f"estimator: the accelerometer delay must be in [0, {T:g}) s, got {accel_delay!r}")
        self.accel_delay = tau
        self._c1 = tau + 0.5 * T                              # mean look-back of the window [s]
        self._c2 = 0.5 * (tau * tau + tau * T + T * T / 3.0)  # half its mean square [s²]
        self.params = params
        self.m1, self.m2 = longitudinal_masses(params)
        tug, gear = params.tug, params.gear
        self.J3, self.R1, self.R2 = tug.wheel_inertia, tug.wheel_radius, gear.main_wheel_radius
        # main tyre, lumped LuGre (3)
        mt = params.main_tire
        self._s0, self._s1, self._s2 = mt.sigma0, mt.sigma1, mt.sigma2
        self._muc, self._dmu, self._ivs, self._psi, self._kap = (
            mt.mu_c, mt.mu_s - mt.mu_c, 1.0 / mt.v_s, mt.psi, mt.kappa)
        tt = params.tug_tire
        self._tug_tire = (tt.mu_c, tt.mu_s - tt.mu_c, 1.0 / tt.v_s, tt.psi, tt.sigma2)
        # clamp (4): stiffness per contact state, damping, and the contact geometry
        pu = params.puhs
        a1, a2 = math.radians(pu.front_angle), math.radians(pu.rear_angle)
        c1, s1, c2, s2 = math.cos(a1), math.sin(a1), math.cos(a2), math.sin(a2)
        k3 = pu.contact_stiffness
        self.K_both = k3 * (c1 * c1 + c2 * c2)
        self.K_rear = k3 * c2 * c2          # front baffle lifted (the tug pulls hard)
        self.K_front = k3 * c1 * c1         # rear baffle lifted (the tug pushes hard)
        self._K_of = (self.K_both, self.K_rear, self.K_front)   # by contact state, _contact()
        self.mode = 0                                            # contact state of the current step
        self.C = pu.contact_damping * (c1 * c1 + c2 * c2)
        d10, d20, d30 = statics.baffle_front / k3, statics.baffle_rear / k3, statics.baseplate / k3
        # all contacts engaged: (Ft, F_GF)/k3 = A·(rx, rz) + b  (normals n1 = (−c1, s1),
        # n2 = (c2, s2), n3 = (0, 1); Δl_i = δ_i0 − n_i·r)
        A11, A12 = -(c1 * c1 + c2 * c2), c1 * s1 - c2 * s2
        A21, A22 = s1 * c1 - s2 * c2, -(s1 * s1 + s2 * s2 + 1.0)
        b1, b2 = -c1 * d10 + c2 * d20, s1 * d10 + s2 * d20 + d30
        det = A11 * A22 - A12 * A21
        i11, i12, i21, i22 = A22 / det, -A12 / det, -A21 / det, A11 / det
        rx0, rz0 = -(i11 * b1 + i12 * b2), -(i21 * b1 + i22 * b2)
        # r = (i·(Ft, F_GF))/k3 + r0;  Δl1 = d10 + c1·rx − s1·rz,  Δl2 = d20 − c2·rx − s2·rz
        self._dl1 = ((c1 * i11 - s1 * i21) / k3, (c1 * i12 - s1 * i22) / k3, d10 + c1 * rx0 - s1 * rz0)
        self._dl2 = ((-c2 * i11 - s2 * i21) / k3, (-c2 * i12 - s2 * i22) / k3, d20 - c2 * rx0 - s2 * rz0)
        self._rz = (i21 / k3, i22 / k3, rz0)
        self._zc = statics.nose_wheel_centre_height - tug.cg_height
        # pitch (quasi-static, from the loads)
        self._N10, self._N20 = statics.tug_front, statics.tug_rear
        self._k1, self._k2 = tug.front_tire_stiffness, tug.rear_tire_stiffness
        self._wheelbase = tug.cg_to_front_axle + tug.cg_to_rear_axle
        self._m1g = self.m1 * G
        # noise
        sp = params.sensors
        self.sa, self.sw = accel_noise_std(sp, T), sp.wheel_speed_noise_std   # z is the mean over T
        self._var_a1 = self.sa ** 2 + (2.0 * self.J3 * self.sw / (T * self.R1) / self.m1) ** 2
        # the onboard sensing model (docs/sensing.md, module docstring "Onboard"): the loads
        # and the surface are estimated; the main-tyre model (3) runs only under the oracle,
        # the data link's stale ω3 and the estimated main-gear load make it worse than the
        # accelerometer's F3 (measured, module docstring)
        sg = params.sensing
        self.onboard = sg.model == "onboard"
        self.main_known = not self.onboard
        if self.onboard:
            # the brake torques are sensed (torque gain × transducer reading): their noise enters F1 + F2
            sT = params.brakes.tug_torque_gain * sg.brake_pressure_noise_std
            self._var_a1 += 2.0 * (sT / (self.R1 * self.m1)) ** 2
            self._loads = LoadEstimator(params, params.load_estimator, T)
            prior = wet_prior(params.tug_tire, params.wet)
            self._fric = tuple(FrictionEstimator(params.tug_tire, self.R1, self.J3, T, self.sw,
                                                 params.friction_estimator, prior) for _ in range(2))
            s_prior = prior(params.sim.initial_speed)
            self._s_hat = (s_prior, s_prior)
            self._s_excited = False
        self._sd_vr = self.R2 * self.sw / math.sqrt(2.0)
        self.Q_F_clamped = ep.force_process_std_clamped ** 2 * T
        self.Q_F_lifted = ep.force_process_std ** 2 * T
        qv = ep.speed_process_std
        q_v = (self.sa * T) ** 2 + qv ** 2 * T
        q_x = ep.position_process_std ** 2 * T
        self.Q = np.diag([self.Q_F_clamped, q_v, q_v, q_x, q_x])
        self.R = np.diag([self._var_a1, self.sa ** 2])
        # filter: the compiled one (numba) or filterpy's, batched (``compiled``, module docstring "Cost")
        if compiled is None:
            compiled = jit.compiled_wanted()
        if compiled and _compiled_kernel() is not None:
            ukf = CompiledUKF(ep.alpha, ep.beta, ep.kappa, self)
        else:
            points_cls, ukf_cls = _filter_classes()
            points = points_cls(5, alpha=ep.alpha, beta=ep.beta, kappa=ep.kappa, sqrt_method=_chol_upper)
            ukf = ukf_cls(dim_x=5, dim_z=2, dt=T, hx=self.hx, fx=self.fx, points=points, sqrt_fn=_chol_upper)
            ukf.fx_batch, ukf.hx_batch, ukf.inv = self.fx_batch, self.hx_batch, _inv2
        # the affine form of (5) and (6) for a batch of sigma points in one contact state
        self._A = np.eye(5)
        self._b = np.zeros(5)
        self._h = np.zeros(3)
        v0 = params.sim.initial_speed
        ukf.x = np.array([0.0, v0, v0, 0.0, 0.0])
        ukf.P = P_FLOOR.copy()
        ukf.Q = self.Q
        ukf.R = self.R
        self.ukf = ukf
        self.cholesky_resets = 0
        self.steps = 0
        self._zvec = np.zeros(2)
        self._x_save = np.zeros(5)
        self._adapt_time = ep.adapt_time
        self._f3_rel = ep.f3_model_rel_std
        self._lock_speed = ep.lock_speed
        self._adapt_b = min(1.0, T / ep.adapt_time) if ep.adapt_time > 0.0 else 0.0
        self._m_nu = self._m_S = self._var_a1
        # the coefficients of the compiled kernel (_KERNEL_INPUTS); the constant ones set here,
        # λ + n as filterpy forms it (λ = α²·(n + κ) − n, then + n)
        self._kc = np.zeros(len(_KERNEL_INPUTS))
        self._kc[[0, 5, 6, 9, 10, 11, 12, 15, 16, 17, 18, 22, 23, 24, 25, 26, 27, 28, 29, 30]] = (
            (ep.alpha ** 2 * (5 + ep.kappa) - 5) + 5, self.m1, self.m2, self._s0, self._s1, self._s2, T,
            self._muc, self._dmu, self._ivs, self._psi, _SLOPE_DV, self._sd_vr, self._f3_rel,
            self.sa ** 2, *np.diag(P_JITTER).tolist())
        if not self.main_known:     # no main-wheel model: the aircraft accelerometer does not measure H
            self._kc[25] = UNMEASURED_ACCEL_VAR
        # inputs of the current step, read by fx and hx (plain floats)
        self.F12 = 0.0            # F1 + F2 [N]
        self.dbar = 0.0           # step mean of δ [N]
        self.z1 = self.z2 = 0.0   # measured mean accelerations [m/s²]
        self.pitch_rate = 0.0     # θ̇1 [rad/s]
        self.F_GF = statics.puhs  # clamp's vertical force [N]
        self.wR3 = v0             # mean ω3·R2 [m/s]
        self.N3 = statics.main_gear
        self.scale3 = 1.0
        self.zb = 0.0             # main tyre bristle deflection at the start of the step [m]
        # inputs at the end of the previous step
        self._om_prev = (v0 / self.R1, v0 / self.R1, v0 / self.R2)
        self._N_prev = (statics.tug_front, statics.tug_rear, statics.main_gear)
        self._theta_prev = 0.0
        self._delta_prev = 0.0
        # decimation
        self._acc = [0.0, 0.0, 0.0, 0.0]
        self._count = 0
        self.last = Estimate(t=0.0, Ft=0.0, v1=v0, v2=v0, x1=0.0, x2=0.0, F1=0.0, F2=0.0, F3=0.0,
                             a1=0.0, a2=0.0, H=0.0, Ft_axis=0.0)

    # ----------------------------------------------------------------- clamp
    def _contact(self, Ft: float) -> int:
        """Contact state at towing force Ft and the step's F_GF: 0 all engaged, 1 front
        baffle lifted, 2 rear baffle lifted (model (4))."""
        Fv = self.F_GF
        f, g, h = self._dl1
        if f * Ft + g * Fv + h <= 0.0:
            return 1
        f, g, h = self._dl2
        return 2 if f * Ft + g * Fv + h <= 0.0 else 0

    def _clamp(self, Ft: float) -> tuple[float, float]:
        """(K [N/m], ℓ·θ̇1 [m/s]) at towing force Ft and the step's F_GF, θ̇1, in the step's
        contact state (model (4))."""
        K = self._K_of[self.mode]
        a, b, c = self._rz
        return K, (self._zc + a * Ft + b * self.F_GF + c) * self.pitch_rate

    # ------------------------------------------------------------------ tyre
    def _f3(self, v2: float) -> tuple[float, float]:
        """(step-mean F3 [N], bristle deflection at the end of the step [m]) at mean aircraft speed v2, (3)."""
        ends: list[float] = []
        F = self._f3_many([v2], 0.0, ends)
        return F[0], ends[0]

    def _f3_many(self, v2s: list[float], shift: float, ends: list[float] | None = None) -> list[float]:
        """F̄3 of (3) at each mean aircraft speed v2 − shift [N], the loop's constants read
        once (it runs for every sigma point); with ``ends`` given, the bristle deflection
        z(T) at the end of the step [m] is appended to it for each speed."""
        wR, s0, s1, s2, T, z0 = self.wR3, self._s0, self._s1, self._s2, self.T, self.zb
        sc, muc, dmu, ivs, psi = self.scale3, self._muc, self._dmu, self._ivs, self._psi
        kap = self._kap
        m_N3 = -self.N3
        out = []
        for v2 in v2s:
            vr = wR - (v2 - shift)
            g = stribeck_g(vr, sc, muc, dmu, ivs, psi)
            zT, zbar = bristle_update_mean(z0, vr, bristle_beta(vr, wR, g, s0, kap), T)
            out.append(m_N3 * (s0 * zbar + s1 * (zT - z0) / T + s2 * vr))
            if ends is not None:
                ends.append(zT)
        return out

    def _locked_force(self, F_n: float, v: float, scale: float) -> float:
        """Braking force of a sliding (locked) tug tyre [N]: F_n·(g(v) + σ2·v), λ = 1."""
        muc, dmu, ivs, psi, s2 = self._tug_tire
        v = v if v > 0.0 else 0.0
        return F_n * (stribeck_g(v, scale, muc, dmu, ivs, psi) + s2 * v)

    def _tug_force(self, Tb: float, om: float, om_prev: float, F_n: float, v1: float,
                   scale: float) -> tuple[float, float]:
        """(mean braking force [N], its extra variance [N²]) of a tug tyre over the step.

        (2) while the wheel turns (variance in R already); while it may have locked, the
        smaller of (2) and the sliding tyre, with a standard deviation of half that force
        (the holding torque of a stuck brake is anywhere below T_b).
        """
        F = (Tb + self.J3 * (om - om_prev) / self.T) / self.R1
        if Tb > 0.0 and min(abs(om), abs(om_prev)) * self.R1 < self._lock_speed:
            Fs = self._locked_force(F_n, v1, scale)
            if Fs < F:
                F = Fs
            return F, 0.25 * F * F
        return F, 0.0

    # ---------------------------------------------------------------- models
    def fx(self, x, dt):
        """Process model (5): the state at the end of a step of length dt from x at its start.

        Parameters
        ----------
        x : (5,) ndarray
            State [Ft, ẋ1, ẋ2, x1, x2] at the start of the step [N, m/s, m/s, m, m].
        dt : float
            Step length [s].
        """
        Ft, v1, v2, x1, x2 = x.tolist()
        a1, a2 = self.z1, self.z2
        da = a1 - a2
        K, w = self._clamp(Ft)
        return (Ft + K * ((v1 - v2 + w) * dt + 0.5 * da * dt * dt) + self.C * da * dt,
                v1 + a1 * dt, v2 + a2 * dt,
                x1 + (v1 + 0.5 * a1 * dt) * dt, x2 + (v2 + 0.5 * a2 * dt) * dt)

    def _mean_H(self, Ft: float, v1: float, v2: float) -> float:
        """H̄ of (6): the mean of H over the accelerometer's window, from the state at the
        end of the step [N]."""
        da = self.z1 - self.z2
        K, w = self._clamp(Ft)
        return Ft - self._c1 * (K * (v1 - v2 + w) + self.C * da) + self._c2 * K * da + self.dbar

    def hx(self, x):
        """Measurement model (6): the window-mean accelerations (ẍ1, ẍ2) [m/s²].

        Parameters
        ----------
        x : (5,) ndarray
            State [Ft, ẋ1, ẋ2, x1, x2] at the end of the step [N, m/s, m/s, m, m].
        """
        Ft, v1, v2, _, _ = x.tolist()
        H = self._mean_H(Ft, v1, v2)
        F3, _ = self._f3(v2 - self._c1 * self.z2)
        return ((-H - self.F12) / self.m1, (H - F3) / self.m2)

    def fx_batch(self, sigmas: np.ndarray, dt: float) -> np.ndarray:
        """(5) for all sigma points at once: ``fx`` row by row, as one affine map.

        In the step's contact state (5) is affine in the state, x(k) = A·x(k−1) + b, with ℓ·θ̇1 =
        (ℓ0 + a·Ft)·θ̇1 (ℓ0 the part of ℓ that does not depend on Ft), for a step of length dt::

            A[0] = (1 + K·dt·a·θ̇1,  K·dt,  −K·dt,  0,  0),   A[3, 1] = A[4, 2] = dt,  else I
            b[0] = K·(ℓ0·θ̇1·dt + ½·Δz·dt²) + C·Δz·dt,   b[1:] = (z1·dt, z2·dt, ½·z1·dt², ½·z2·dt²)

        ``tests/test_estimator.py`` checks it against ``fx``.

        Parameters
        ----------
        sigmas : (m, 5) ndarray
            Sigma points, one state per row [N, m/s, m/s, m, m].
        dt : float
            Step length [s].
        """
        A, b = self._process_map(dt)
        return sigmas @ A.T + b

    def _process_map(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) of ``fx_batch`` for a step of length dt [s] (filled in place, returned)."""
        K, w0 = self._clamp(0.0)
        a1, a2 = self.z1, self.z2
        da = a1 - a2
        KT = K * dt
        A, b = self._A, self._b
        A[0, 0] = 1.0 + KT * self._rz[0] * self.pitch_rate
        A[0, 1] = KT
        A[0, 2] = -KT
        A[3, 1] = A[4, 2] = dt
        b[0] = K * (w0 * dt + 0.5 * da * dt * dt) + self.C * da * dt
        b[1] = a1 * dt
        b[2] = a2 * dt
        b[3] = 0.5 * a1 * dt * dt
        b[4] = 0.5 * a2 * dt * dt
        return A, b

    def hx_batch(self, sigmas: np.ndarray) -> np.ndarray:
        """(6) for all sigma points at once: ``hx`` row by row.

        In the step's contact state H̄ is affine in (Ft, ẋ1, ẋ2),
        H̄ = h_F·Ft + h_v·(ẋ1 − ẋ2) + h_0 with h_F = 1 − ½·T·K·a·θ̇1, h_v = −½·T·K; F̄3 is
        the tyre model (3) at each point's aircraft speed (``_f3_many``). Plain floats:
        for 11 points a Python loop is cheaper than a dozen small array operations.

        Parameters
        ----------
        sigmas : (m, 5) ndarray
            Sigma points, one state per row [N, m/s, m/s, m, m].
        """
        rows = sigmas.tolist()
        hF, hv, h0 = self._measurement_map()
        F3 = self._f3_many([r[2] for r in rows], self._c1 * self.z2)
        F12, m1, m2 = self.F12, self.m1, self.m2
        out = []
        for (Ft, v1, v2, _, _), f3 in zip(rows, F3):
            H = hF * Ft + hv * (v1 - v2) + h0
            out.append(((-H - F12) / m1, (H - f3) / m2))
        return np.array(out)

    def _measurement_map(self) -> tuple[float, float, float]:
        """(h_F [-], h_v [N·s/m], h_0 [N]) of ``hx_batch``: H̄ = h_F·Ft + h_v·(ẋ1 − ẋ2) + h_0."""
        K, w0 = self._clamp(0.0)
        da = self.z1 - self.z2
        c1 = self._c1
        hF = 1.0 - c1 * K * self._rz[0] * self.pitch_rate
        hv = -c1 * K
        h0 = -c1 * (K * w0 + self.C * da) + self._c2 * K * da + self.dbar
        return hF, hv, h0

    def _kernel_inputs(self) -> np.ndarray:
        """The step's coefficient vector of :func:`_ukf_kernel` (``_KERNEL_INPUTS`` order),
        filled in place: the process map, the measurement map and the tyre model (3)."""
        self._process_map(self.T)
        hF, hv, h0 = self._measurement_map()
        wR = self.wR3
        c = self._kc
        c[1:5] = (hF, hv, h0, self.F12)
        c[7:9] = (self._c1 * self.z2, wR)
        c[13:15] = (self.zb, self.scale3)
        c[19:22] = (self._kap * abs(wR), -self.N3, (self.T - self._c1) * self.z2)
        return c

    def step(self, t, accel, omega, normal_loads, tug_brake_torques, scales, braking, readings=None) -> Estimate:
        """One control period: take its measurements and, every ``decimation`` calls, run the UKF.

        Parameters
        ----------
        t : float
            Time at the end of the control period [s].
        accel : (float, float)
            Measured mean accelerations (ẍ1, ẍ2) over the period [m/s²].
        omega : (float, float, float)
            Measured spin rates of the tug front, tug rear and main wheels [rad/s].
        normal_loads : (float, float, float)
            Tyre normal loads F_N1, F_N2, F_N3 [N].
        tug_brake_torques : (float, float)
            Torque capacities of the tug's front and rear brakes over the period [N·m].
        scales : (float, float, float)
            Surface friction scale per wheel [-].
        braking : bool
            Whether the pilot's braking has begun. Not used: the aircraft's brake torque is
            unknown to the tug, and the tyre model covers free rolling and braking alike.
        readings : interface.OnboardReadings, optional
            The optional onboard sensors: the tug tyres' deflections (fused into the load
            estimate, ``control/loads.py``) and the clamp load cell (the estimate's Ft is
            then its reading).

        Returns
        -------
        Estimate
            The estimate at time t (on the calls between UKF steps: the last one).
        """
        # plain floats from here on (the sensors hand numpy scalars, whose arithmetic costs
        # several times a float's and would reach every field of the Estimate)
        accel = (float(accel[0]), float(accel[1]))
        omega = (float(omega[0]), float(omega[1]), float(omega[2]))
        acc = self._acc
        acc[0] += accel[0]
        acc[1] += accel[1]
        acc[2] += tug_brake_torques[0]
        acc[3] += tug_brake_torques[1]
        self._count += 1
        if self._count < self.decimation:
            # between UKF steps: the speeds and positions move on with the accelerometers
            e, P = self.last, self.period
            a1, a2 = accel
            self.last = replace(e, t=float(t), v1=e.v1 + a1 * P, v2=e.v2 + a2 * P,
                                   x1=e.x1 + (e.v1 + 0.5 * a1 * P) * P, x2=e.x2 + (e.v2 + 0.5 * a2 * P) * P)
            return self.last
        n = self._count
        z1, z2, Tb1, Tb2 = acc[0] / n, acc[1] / n, acc[2] / n, acc[3] / n
        acc[0] = acc[1] = acc[2] = acc[3] = 0.0
        self._count = 0
        T = self.T
        ukf = self.ukf
        om_prev, N_prev = self._om_prev, self._N_prev
        if normal_loads is None:        # onboard: the loads from the last estimate's accelerations and force
            e = self.last
            if readings is not None and readings.axle_deflection_m is not None:
                df, dr = readings.axle_deflection_m
                le = self._loads.step(e.a1, e.a2, e.Ft, deflection_front=df, deflection_rear=dr)
            else:
                le = self._loads.step(e.a1, e.a2, e.Ft)
            N1, N2, N3 = le.front, le.rear, le.main
            sN = (math.sqrt(le.front_var), math.sqrt(le.rear_var))
        else:
            N1, N2, N3 = normal_loads
            sN = (0.0, 0.0)             # the loads are given (the oracle's, or sensing.known_loads)
        given_scales = scales is not None
        if scales is None:              # onboard: the surface under the tug from its friction estimates
            s1, s2 = self._s_hat
            scales = (s1, s2, 0.5 * (s1 + s2))
        if not self.main_known:         # onboard: a free-rolling stand-in, unused (N3 = 0 below)
            omega = (omega[0], omega[1], ukf.x[2].item() / self.R2)
        # ---- inputs of this step
        v1_prior = ukf.x[1].item()
        F1, var1 = self._tug_force(Tb1, omega[0], om_prev[0], 0.5 * (N1 + N_prev[0]), v1_prior, scales[0])
        F2, var2 = self._tug_force(Tb2, omega[1], om_prev[1], 0.5 * (N2 + N_prev[1]), v1_prior, scales[1])
        if self.onboard:                # the friction of the tug's tyres, from this step's wheel equations
            # the tug's mean speed over the step, the time base of the mean spin ω̄ the slip is
            # formed with (v1_prior is the speed at the step's start: at 3 m/s² that is
            # 15 mm/s, a slip bias of +0.002 at 7 m/s against slips of 0.005-0.02)
            v1_mean = v1_prior + 0.5 * z1 * T
            fe1 = self._fric[0].step(max(Tb1, 0.0), omega[0], v1_mean, 0.5 * (N1 + N_prev[0]), sN[0])
            fe2 = self._fric[1].step(max(Tb2, 0.0), omega[1], v1_mean, 0.5 * (N2 + N_prev[1]), sN[1])
            self._s_hat = (fe1.scale, fe2.scale) if not given_scales else (scales[0], scales[1])
            self._s_excited = fe1.excited or fe2.excited
        theta = ((N1 - self._N10) / self._k1 - (N2 - self._N20) / self._k2) / self._wheelbase
        F_GF = N1 + N2 - self._m1g
        delta = theta * F_GF
        self.F12 = F1 + F2
        self.F_GF = F_GF
        self.pitch_rate = (theta - self._theta_prev) / T if self.steps else 0.0
        self.dbar = 0.5 * (delta + self._delta_prev)
        self.z1, self.z2 = z1, z2
        self.wR3 = 0.5 * (omega[2] + om_prev[2]) * self.R2
        self.N3 = 0.5 * (N3 + N_prev[2]) if self.main_known else 0.0
        self.scale3 = scales[2]
        # ---- noise of this step
        Q, R = self.Q, self.R
        # the contact state of this step: the prior mean's (module docstring, "Process model")
        self.mode = self._contact(ukf.x[0].item())
        if self.mode == 0:
            q = self.Q_F_clamped
            excess = (self._m_nu - self._m_S) * self.m1 * self.m1
            if excess > 0.0:
                q += excess
            Q[0, 0] = q if q < self.Q_F_lifted else self.Q_F_lifted
        else:
            Q[0, 0] = self.Q_F_lifted
        R[0, 0] = self._var_a1 + (var1 + var2) / (self.m1 * self.m1)
        compiled = type(ukf) is CompiledUKF
        if not compiled:        # the compiled kernel does this part itself (R[1, 1], var_F3)
            v2m = ukf.x[2].item() + (T - self._c1) * z2
            F3c, Fp, Fm = self._f3_many([v2m, v2m + _SLOPE_DV, v2m - _SLOPE_DV], 0.0)
            var_F3 = ((Fp - Fm) / (2.0 * _SLOPE_DV) * self._sd_vr) ** 2 + (self._f3_rel * F3c) ** 2
            R[1, 1] = self.sa ** 2 + var_F3 / (self.m2 * self.m2) if self.main_known else UNMEASURED_ACCEL_VAR
        # ---- the UKF step
        zv = self._zvec
        zv[0], zv[1] = z1, z2
        np.copyto(self._x_save, ukf.x)
        ok = self._filter(zv)
        if not ok:
            self.cholesky_resets += 1
            ukf.x = self._x_save.copy()
            ukf.P = P_FLOOR.copy()
            ok = self._filter(zv)
            if not ok:                  # skip this step's update
                self.cholesky_resets += 1
                ukf.x = self._x_save.copy()
                ukf.P = P_FLOOR.copy()
        if compiled:
            var_F3 = ukf.var_F3[0].item()
        P = ukf.P
        if not (compiled and ok):       # the compiled kernel symmetrises P on success
            P += P.T
            P *= 0.5
            P += P_JITTER
        if ok and self._adapt_time > 0.0:
            b = self._adapt_b
            self._m_nu += b * (ukf.y[0].item() ** 2 - self._m_nu)
            self._m_S += b * (ukf.S[0, 0].item() - self._m_S)
        self.steps += 1
        # ---- outputs and the observers' states
        Ft, v1, v2, x1, x2 = ukf.x.tolist()
        H_mean = self._mean_H(Ft, v1, v2)
        if compiled:
            F3_model, zb = _TYRE[0](self._kc, v2 - self._c1 * z2)
        else:
            F3_model, zb = self._f3(v2 - self._c1 * z2)
        self.zb = zb if math.isfinite(zb) else 0.0
        var_acc = (self.m2 * self.sa) ** 2 + P[0, 0].item()
        w = var_F3 / (var_F3 + var_acc)
        F3 = w * (H_mean - self.m2 * z2) + (1.0 - w) * F3_model if self.main_known else H_mean - self.m2 * z2
        self._om_prev = (omega[0], omega[1], omega[2])
        self._N_prev = (N1, N2, N3)
        self._theta_prev = theta
        self._delta_prev = delta
        # the project's Ft is the world-horizontal force of the paper's Eqs. 1-2 (plant.Ft):
        # the filter's tug-axis state plus the pitch term δ = θ1·F_GF
        if self.onboard:
            if readings is not None and readings.clamp_force_N is not None:
                # a load cell measures the towing force: the controller gets its reading
                # (the filter keeps its own state for the speeds and the loads)
                Ft_meas = readings.clamp_force_N
                self.last = est = Estimate(
                    t=float(t), Ft=Ft_meas, v1=v1, v2=v2, x1=x1, x2=x2, F1=F1, F2=F2, F3=F3,
                    a1=(-H_mean - self.F12) / self.m1, a2=(H_mean - F3) / self.m2, H=Ft_meas,
                    Ft_axis=Ft_meas - delta, N1=N1, N2=N2, s1=self._s_hat[0], s2=self._s_hat[1],
                    s_excited=self._s_excited)
                return est
            est = Estimate(t=float(t), Ft=Ft + delta, v1=v1, v2=v2, x1=x1, x2=x2, F1=F1, F2=F2, F3=F3,
                           a1=(-H_mean - self.F12) / self.m1, a2=(H_mean - F3) / self.m2, H=Ft + delta,
                           Ft_axis=Ft, N1=N1, N2=N2, s1=self._s_hat[0], s2=self._s_hat[1],
                           s_excited=self._s_excited)
        else:
            est = Estimate(t=float(t), Ft=Ft + delta, v1=v1, v2=v2, x1=x1, x2=x2, F1=F1, F2=F2, F3=F3,
                           a1=(-H_mean - self.F12) / self.m1, a2=(H_mean - F3) / self.m2, H=Ft + delta,
                           Ft_axis=Ft)
        self.last = est
        return est

    def _filter(self, z: np.ndarray) -> bool:
        """predict + update; False on a Cholesky failure or a non-finite result."""
        ukf = self.ukf
        if type(ukf) is CompiledUKF:
            return ukf.filter(z)
        try:
            ukf.predict()
            ukf.update(z)
        except np.linalg.LinAlgError:
            return False
        # a NaN or inf anywhere in x or P makes the sum non-finite
        return math.isfinite(ukf.x.sum().item() + ukf.P.sum().item())


_FILTER_CLASSES = None


def _filter_classes():
    """filterpy's sigma points and UKF, with the per-point Python loops batched.

    * ``BatchedMerweScaledSigmaPoints.sigma_points``: filterpy's x ± rows of
      √((λ + n)·P) as two array operations instead of a loop over the rows (the same
      floating-point operations, so the same numbers);
    * ``BatchedUKF.compute_process_sigmas`` and ``update``: filterpy's, with the process
      and measurement models applied to all sigma points in one call (``fx_batch``,
      ``hx_batch``), the cross variance in one matrix product,

          P_xz = Σ_i Wc_i·(χ_i − x)(𝒵_i − z)ᵀ = ((Wc ∘ (χ − x))ᵀ · (𝒵 − z),

      and the measurement vector copied instead of deep-copied. Everything else
      (weights, unscented transform, prior re-sampling, Kalman gain and covariance
      update) is filterpy's. ``tests/test_estimator.py`` runs both side by side.

    Built on first use, so that importing this module does not import filterpy.
    """
    global _FILTER_CLASSES
    if _FILTER_CLASSES is None:
        from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter, unscented_transform

        class BatchedMerweScaledSigmaPoints(MerweScaledSigmaPoints):
            def sigma_points(self, x, P):
                n = self.n
                lambda_ = self.alpha ** 2 * (n + self.kappa) - n
                U = self.sqrt((lambda_ + n) * P)
                sigmas = np.empty((2 * n + 1, n))
                sigmas[0] = x
                np.subtract(x, -U, out=sigmas[1:n + 1])
                np.subtract(x, U, out=sigmas[n + 1:])
                return sigmas

        class BatchedUKF(UnscentedKalmanFilter):
            fx_batch = None
            hx_batch = None

            def compute_process_sigmas(self, dt, fx=None, **fx_args):
                sigmas = self.points_fn.sigma_points(self.x, self.P)
                self.sigmas_f = self.fx_batch(sigmas, dt)

            def cross_variance(self, x, z, sigmas_f, sigmas_h):
                return (self.Wc[:, None] * (sigmas_f - x)).T @ (sigmas_h - z)

            def update(self, z, R=None, UT=None, hx=None, **hx_args):
                R = self.R if R is None else R
                self.sigmas_h = self.hx_batch(self.sigmas_f)
                zp, self.S = unscented_transform(self.sigmas_h, self.Wm, self.Wc, R, self.z_mean,
                                                 self.residual_z)
                self.SI = self.inv(self.S)
                Pxz = self.cross_variance(self.x, zp, self.sigmas_f, self.sigmas_h)
                self.K = Pxz @ self.SI
                self.y = self.residual_z(z, zp)
                self.x = self.state_add(self.x, self.K @ self.y)
                self.P = self.P - self.K @ (self.S @ self.K.T)
                self.z = np.array(z, dtype=float)
                self.x_post = self.x.copy()
                self.P_post = self.P.copy()
                self._log_likelihood = None
                self._likelihood = None
                self._mahalanobis = None

        _FILTER_CLASSES = (BatchedMerweScaledSigmaPoints, BatchedUKF)
    return _FILTER_CLASSES


def _inv2(S: np.ndarray) -> np.ndarray:
    """Inverse of the 2 × 2 innovation covariance in closed form (filterpy's ``inv``
    hook; ``numpy.linalg.inv`` costs 5 µs for it). Raises ``numpy.linalg.LinAlgError``
    if S is singular or not finite, as ``inv`` would."""
    a, b, c, d = S.ravel().tolist()
    det = a * d - b * c
    if not (det != 0.0 and math.isfinite(det)):
        raise np.linalg.LinAlgError("singular innovation covariance")
    return np.array(((d / det, -b / det), (-c / det, a / det)))


def _chol_upper(M: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor U with Uᵀ·U = M, the form filterpy's sigma points use.

    numpy's LAPACK call without scipy's argument checks (docs/stack.md: ~270 µs a step
    against 300–350 µs). Raises ``numpy.linalg.LinAlgError`` if M is not positive definite.
    """
    return np.linalg.cholesky(M).T


def make_estimator(params: Params, period: float, statics, accel_delay: float | None = None,
                   compiled: bool | None = None) -> UKFEstimator:
    """The estimator of a run (``sim.Simulation``'s default ``estimator_factory``).

    Parameters
    ----------
    params : Params
    period : float
        Control period [s].
    statics : model.Statics
    accel_delay : float, optional
        Lag of the accelerometers' averaging window behind the step [s]; default
        ``sensors.accel_delay`` (the MuJoCo simulation's); 0 for a continuous-time plant
        (the analytic model).
    compiled : bool, optional
        True: the compiled filter (:class:`CompiledUKF`) if numba is there; False:
        filterpy's, batched; None (default): compiled unless the environment variable
        ``AEOTTS_KERNEL`` is ``python``.
    """
    return UKFEstimator(params, period, statics, accel_delay, compiled)


# ------------------------------------------------------------ the compiled filter
_KERNEL_INPUTS = ("lam_n", "hF", "hv", "h0", "F12", "m1", "m2", "shift", "wR", "s0", "s1", "s2",
                  "T", "z0", "scale", "mu_c", "dmu", "inv_vs", "psi", "kappa_wR", "minus_N3",
                  "v2_shift_R", "slope_dv", "sd_vr", "f3_rel", "var_a2",
                  "jitter_F", "jitter_v1", "jitter_v2", "jitter_x1", "jitter_x2")
"""Order of the coefficient vector of :func:`_ukf_kernel`: λ + n of the sigma points, the
measurement map (``_measurement_map``), F1 + F2, the masses, the speed shift c1·z2 of (6),
the tyre model (3): ω3·R2, σ0, σ1, σ2, T, z0, scale, μ_c, μ_s − μ_c, 1/v_s, ψ, κ·|ω3·R2| and
−N̄3 (``_f3_many``'s names); for R[1, 1] the speed shift (T − c1)·z2 of the slope's speed,
``_SLOPE_DV``, R2·σ_ω/√2, ``f3_model_rel_std`` and σ_a²; the diagonal of :data:`P_JITTER`."""

UNMEASURED_ACCEL_VAR = 1.0e6
"""R of the aircraft accelerometer's row when the tug has no model of the main tyre force
(``onboard``, with or without the data link: module docstring "Onboard") [(m/s²)²]: σ = 1000 m/s² against innovations of about
0.1 m/s², so the row's Kalman gain is 1e-8 of an informed one and ẍ2 only drives the
aircraft speed's propagation (the clamp's force is then pinned by the tug's own
equation, z1 = (−H − F1 − F2)/m1, with F1, F2 from the sensed torques)."""

KERNEL_OK, KERNEL_CHOLESKY, KERNEL_SINGULAR, KERNEL_NONFINITE = 0, 1, 2, 3
"""Return codes of :func:`_ukf_kernel`: done; a sigma-point Cholesky failed; the
innovation covariance is singular; the result is not finite (x and P then unchanged)."""


def _tyre_mean(c, v2):  # pragma: no cover (runs compiled)
    """(F̄3 [N], z(T) [m]) of the tyre model (3) at the mean aircraft speed v2 [m/s], with the
    step's constants in the kernel's coefficient vector c: ``_f3_many``'s loop body, line by
    line, for one speed (compiled; ``tests/test_estimator.py`` compares the two)."""
    wR, s0, s1, s2, T, z0 = c[8], c[9], c[10], c[11], c[12], c[13]
    sc, muc, dmu, ivs, psi, kwr, m_N3 = c[14], c[15], c[16], c[17], c[18], c[19], c[20]
    vr = wR - v2
    avr = abs(vr)
    if psi == 0.5:
        e = math.exp(-math.sqrt(avr * ivs))
    else:
        e = math.exp(-((avr * ivs) ** psi))
    g = sc * (muc + dmu * e)
    if g < 1e-12:
        g = 1e-12
    beta = s0 * avr / g + kwr
    y = beta * T
    if y > 1e-9:
        zss = vr / beta
        zT = zss + (z0 - zss) * math.exp(-y)
        zbar = zss + (z0 - zss) * (-math.expm1(-y) / y)
    else:
        zT = z0 + vr * T
        zbar = z0 + 0.5 * vr * T
    return m_N3 * (s0 * zbar + s1 * (zT - z0) / T + s2 * vr), zT


def _sigma_points(lam_n, P, x, L, sig):  # pragma: no cover (runs compiled)
    """Merwe's sigma points of (x, P) into ``sig``: x, then x ± the columns of the lower
    Cholesky factor L of (λ + n)·P (filterpy's order), with ``L`` a zeroed work array.

    Parameters
    ----------
    lam_n : float
        λ + n of the sigma points [-].
    P : ndarray, shape (n, n)
        The covariance.
    x : ndarray, shape (n,)
        The mean.
    L : ndarray, shape (n, n)
        Work space for the factor, zero above the diagonal.
    sig : ndarray, shape (2n + 1, n)
        The sigma points, written.

    Returns
    -------
    int
        1 if (λ + n)·P is not positive definite (``KERNEL_CHOLESKY``), else 0.
    """
    n = x.shape[0]
    for j in range(n):
        s = lam_n * P[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return 1
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = lam_n * P[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    for j in range(n):
        sig[0, j] = x[j]
        for k in range(n):
            sig[1 + k, j] = x[j] + L[j, k]
            sig[1 + n + k, j] = x[j] - L[j, k]
    return 0


def _ukf_kernel(x, P, Q, R, z, Wm, Wc, A, b, c, y_out, S_out, var_out):  # pragma: no cover (runs compiled)
    """One UKF step, predict and update, of ``BatchedUKF`` in one compiled call.

    The same algorithm as filterpy's ``predict`` + ``update`` with this module's models:
    Merwe sigma points from the lower Cholesky factor of (λ + n)·P, the process map
    x ↦ A·x + b (``fx_batch``), the unscented transform plus Q, the prior re-sampled,
    the measurement model (6) with the tyre model (3) at every point (``hx_batch``, the
    arithmetic of ``_f3_many`` line by line), the unscented transform plus R, the closed
    2 × 2 inverse, the cross variance, gain and update. Plain loops over the 11 points:
    the sums run in another order than numpy's BLAS calls, so the result is filterpy's to
    round-off (``tests/test_estimator.py``). Before the filter it sets R[1, 1] from the
    tyre model's slope (``step``'s noise of this step; var_out[0] gets var_F3 [N²]); x and
    P are overwritten only on success, P then symmetrised with :data:`P_JITTER` added;
    y_out, S_out get the innovation and its covariance. Returns a ``KERNEL_*`` code.
    """
    n = 5
    m = 2 * n + 1
    lam_n = c[0]
    # ---- R[1, 1]: the accelerometer's and the tyre model's variance (step(), "noise")
    v2m = x[2] + c[21]
    dv = c[22]
    F3c = _tyre_mean(c, v2m)[0]
    Fp = _tyre_mean(c, v2m + dv)[0]
    Fm = _tyre_mean(c, v2m - dv)[0]
    var_F3 = ((Fp - Fm) / (2.0 * dv) * c[23]) ** 2 + (c[24] * F3c) ** 2
    var_out[0] = var_F3
    R[1, 1] = c[25] + var_F3 / (c[6] * c[6])
    L = np.zeros((n, n))
    sig = np.empty((m, n))
    sf = np.empty((m, n))
    xm = np.empty(n)
    Pp = np.empty((n, n))
    # ---- sigma points of (x, P)
    if _sigma_points(lam_n, P, x, L, sig):
        return 1
    # ---- process model and the prior
    for i in range(m):
        for r in range(n):
            acc = 0.0
            for j in range(n):
                acc += sig[i, j] * A[r, j]
            sf[i, r] = acc + b[r]
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += Wm[i] * sf[i, j]
        xm[j] = acc
    for r in range(n):
        for q in range(n):
            acc = 0.0
            for i in range(m):
                acc += Wc[i] * (sf[i, r] - xm[r]) * (sf[i, q] - xm[q])
            Pp[r, q] = acc + Q[r, q]
    # ---- the prior re-sampled (filterpy's predict does so)
    L[:, :] = 0.0
    if _sigma_points(lam_n, Pp, xm, L, sig):
        return 1
    # ---- measurement model (6) with the tyre model (3) at each point
    hF, hv, h0, F12, m1, m2, shift = c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    hz = np.empty((m, 2))
    for i in range(m):
        Ft, v1, v2 = sig[i, 0], sig[i, 1], sig[i, 2]
        H = hF * Ft + hv * (v1 - v2) + h0
        f3 = _tyre_mean(c, v2 - shift)[0]
        hz[i, 0] = (-H - F12) / m1
        hz[i, 1] = (H - f3) / m2
    zp0 = 0.0
    zp1 = 0.0
    for i in range(m):
        zp0 += Wm[i] * hz[i, 0]
        zp1 += Wm[i] * hz[i, 1]
    S00 = R[0, 0]
    S01 = R[0, 1]
    S10 = R[1, 0]
    S11 = R[1, 1]
    a00 = a01 = a11 = 0.0
    for i in range(m):
        d0 = hz[i, 0] - zp0
        d1 = hz[i, 1] - zp1
        a00 += Wc[i] * d0 * d0
        a01 += Wc[i] * d0 * d1
        a11 += Wc[i] * d1 * d1
    S00 += a00
    S01 += a01
    S10 += a01
    S11 += a11
    det = S00 * S11 - S01 * S10
    if not (det != 0.0 and math.isfinite(det)):
        return 2
    i00, i01, i10, i11 = S11 / det, -S01 / det, -S10 / det, S00 / det
    # ---- cross variance, gain, update
    y0 = z[0] - zp0
    y1 = z[1] - zp1
    K = np.empty((n, 2))
    xn = np.empty(n)
    for r in range(n):
        p0 = 0.0
        p1 = 0.0
        for i in range(m):
            w = Wc[i] * (sig[i, r] - xm[r])
            p0 += w * (hz[i, 0] - zp0)
            p1 += w * (hz[i, 1] - zp1)
        K[r, 0] = p0 * i00 + p1 * i10
        K[r, 1] = p0 * i01 + p1 * i11
        xn[r] = xm[r] + (K[r, 0] * y0 + K[r, 1] * y1)
    ok = True
    for r in range(n):
        ks0 = K[r, 0] * S00 + K[r, 1] * S10      # (K·S)[r]
        ks1 = K[r, 0] * S01 + K[r, 1] * S11
        for q in range(n):
            Pp[r, q] -= ks0 * K[q, 0] + ks1 * K[q, 1]
            if not math.isfinite(Pp[r, q]):
                ok = False
        if not math.isfinite(xn[r]):
            ok = False
    if not ok:
        return 3
    # commit, P symmetrised and P_JITTER added (as step() does on filterpy's path)
    for r in range(n):
        x[r] = xn[r]
        for q in range(n):
            P[r, q] = (Pp[r, q] + Pp[q, r]) * 0.5
        P[r, r] += c[26 + r]
    y_out[0] = y0
    y_out[1] = y1
    S_out[0, 0] = S00
    S_out[0, 1] = S01
    S_out[1, 0] = S10
    S_out[1, 1] = S11
    return 0


class CompiledUKF:
    """The UKF of :class:`UKFEstimator` as one compiled call a step (:func:`_ukf_kernel`).

    It holds what the estimator reads of filterpy's filter (x, P, Q, R, the innovation y
    and its covariance S, the weights Wm, Wc of filterpy's Merwe sigma points) and runs
    predict and update together in :meth:`filter`, with no per-step allocation in Python.

    Parameters
    ----------
    alpha, beta, kappa : float
        Merwe's sigma-point parameters (``EstimatorParams``).
    estimator : UKFEstimator
        The owner: its ``_kernel_inputs()`` gives the step's coefficients, its ``_A``, ``_b``
        the process map. The compiled kernel itself is looked up at each call (module
        state, not copied with the filter).
    """

    def __init__(self, alpha: float, beta: float, kappa: float, estimator):
        n = 5
        lambda_ = alpha ** 2 * (n + kappa) - n           # filterpy's _compute_weights
        cw = 0.5 / (n + lambda_)
        self.Wc = np.full(2 * n + 1, cw)
        self.Wm = np.full(2 * n + 1, cw)
        self.Wc[0] = lambda_ / (n + lambda_) + (1 - alpha ** 2 + beta)
        self.Wm[0] = lambda_ / (n + lambda_)
        self.x = np.zeros(n)
        self.P = np.eye(n)
        self.Q = np.eye(n)
        self.R = np.eye(2)
        self.y = np.zeros(2)
        self.S = np.zeros((2, 2))
        self.var_F3 = np.zeros(1)        # the tyre model's variance of the step [N²]
        self._est = estimator

    def filter(self, z: np.ndarray) -> bool:
        """predict + update with the measurement z.

        Parameters
        ----------
        z : (2,) ndarray
            The measured mean accelerations (ẍ1, ẍ2) of the step [m/s²].

        Returns
        -------
        bool
            True when done; False (x and P unchanged) on a Cholesky failure, a singular
            innovation covariance or a non-finite result.
        """
        est = self._est
        c = est._kernel_inputs()
        return _KERNEL[0](self.x, self.P, self.Q, self.R, z, self.Wm, self.Wc, est._A, est._b, c,
                          self.y, self.S, self.var_F3) == KERNEL_OK


_KERNEL = [None]          # the compiled kernel once built; False if it could not be
_TYRE = [None]            # _tyre_mean compiled, for the calls from Python


def _compiled_kernel():
    """:func:`_ukf_kernel` compiled (``core.compiled.compile_kernel``), or None, with one
    line on standard error, if numba is missing or the compilation fails (the estimator
    then runs filterpy's batched filter)."""
    if _KERNEL[0] is None:
        Pd = np.eye(5)
        c = np.ones(len(_KERNEL_INPUTS))
        fn = jit.compile_kernel("UKF", _ukf_kernel,
                                (np.zeros(5), Pd, Pd, np.eye(2), np.zeros(2), np.full(11, 0.1),
                                 np.full(11, 0.1), Pd, np.zeros(5), c, np.zeros(2), np.zeros((2, 2)),
                                 np.zeros(1)), jitable=(_tyre_mean, _sigma_points))
        tyre = jit.compile_kernel("UKF tyre model", _tyre_mean, (c, 0.5)) if fn is not None else None
        _KERNEL[0], _TYRE[0] = (fn, tyre) if tyre is not None else (False, None)
    return _KERNEL[0] or None


def compiled_filter_available() -> bool:
    """Whether the estimator can run the compiled filter (numba importable and the kernel
    compiled; the first call compiles it: about 3 s in a fresh install, 0.4 s from numba's
    cache later). ``AEOTTS_KERNEL=python`` still selects filterpy's path per estimator."""
    return _compiled_kernel() is not None
