r"""Ziegler–Nichols tuning of the tug's PI slip controller (paper §4.2, docs/model.md §6.5).

The paper tunes the PI gains of the slip loop "through the Ziegler–Nichols method".
This module runs that experiment, reproducibly, and writes its result to the data file
``aeotts_mj/control/data_pi_gains.toml`` that the ``avg-pi`` controller (and the base gains of
the fuzzy PID) load (:func:`aeotts_mj.control.tune.load_gains`).

The experiment (ultimate-gain method)
-------------------------------------
A **wheel on a drum**: one tug wheel (R1, J3, the project's average-lumped LuGre tyre,
``TireParams`` of the tug) pressed on a drum with a constant normal load, its surface
running at a constant speed ``v`` (an infinitely heavy sled: the plant is then time
invariant, so an ultimate gain exists). The brake is the project's
:class:`aeotts_mj.laws.brakes.HydraulicBrake` (first-order lag, rate limit, pressure limits,
torque gain); the wheel spin and brake are integrated with the same local implicit
solve as ``plant.Plant.passive`` (stick-consistent friction brake, LuGre damping term
implicit, bristle state updated exactly) at the physics step ``sim.timestep``; the
controller runs every ``sim.timestep · sim.control_substeps`` (10 ms) and sees the slip
at the end of each period, exactly as in :mod:`aeotts_mj.loop.simulation`, through the same
first-order measurement filter as the controllers (``ControlParams.slip_filter_tau``: the
filter is part of the loop being tuned). No sensor noise (the experiment is deterministic).

Operating point (:data:`ZN_WHEEL`, :data:`ZN_UTILISATION`): the **rear** tug wheel at
its static load F_N2 (``statics.statics``), 40 km/h, dry, at the slip λ0 where the tyre
uses half of its peak adhesion (μ_b(λ0) = μ*/2, on the stable branch). The rear wheel
is the one with the lightest load, so its slip loop has the highest gain
(∂λ/∂p = G_T/(R1·F_N·∂μ_b/∂λ)): gains that are ZN-tuned on it keep the front wheel
(three times the load, a third of the loop gain) stable too; tuning on the front wheel
would put the rear loop beyond its ultimate gain.

Procedure. The P-only controller ``p_cmd = p0 + K·(λ_ref − λ)`` (p0 the pressure that
holds λ0 in steady state: the manual reset of a P controller, so that the loop starts in
equilibrium). Its **ultimate gain** Ku is the gain at which the loop's dominant mode
stops decaying. It is measured on the rig linearised at the operating point: one control
period of the rig (:func:`rig_period`) differentiated by central differences gives the
loop's period map x' = (A + K·B)·x (:func:`loop_matrices`; state: wheel speed, bristle
state, brake pressure, filtered slip), and the **spectral radius** ρ(K) of A + K·B says
whether a small disturbance decays (ρ < 1) or grows (ρ > 1) from one period to the next
(:func:`dominant_mode`). Ku is the root of ρ(K) = 1: a scan up from ``ZN_K_LO`` in steps
of ``ZN_SCAN_FACTOR`` brackets the first loss of stability, and Brent's method on ln K
finds it to ``ZN_REL_TOL``; the ultimate period Tu is the period of the dominant
eigenvalue at Ku, 2π·T/|arg λ|. ρ is continuous in K and in every input, so the result
moves by last bits when another CPU's arithmetic does (``ZN_REPRODUCIBILITY``, tested by
perturbing the inputs): the former procedure, a bisection on "is the time-domain
oscillation sustained?", flipped on last bits and moved Ku by 0.3 % between CPUs. The
time-domain rig (:func:`simulate_rig`, :func:`simulate_p_only`) remains the check: with a
small reference step it decays just below Ku and grows just above it at the rate of the
dominant eigenvalue (``tests/test_tune.py``). Then the classic ZN rules:

    PI:   Kp = 0.45·Ku,   Ti = Tu/1.2,   Ki = Kp/Ti
    PID:  Kp = 0.6·Ku,    Ti = Tu/2,     Td = Tu/8,   Ki = Kp/Ti,  Kd = Kp·Td

(the PID set is stored too; the fuzzy PID starts from the PI set with the PID rule's
Td = Tu/8, ``ControlParams.fuzzy_kd_td``, because the PID set itself oscillates on the rig).
Gains are in Pa per unit slip (Kp), Pa/s (Ki) and Pa·s (Kd), applied to e = λ_ref − λ.

``reduced=True`` stops the root search at a coarser tolerance (``ZN_REL_TOL_REDUCED``).
A full experiment takes a few milliseconds after the first (the linearisation is six rig
periods; the root search is eigenvalues of a 4 × 4 matrix).

The data file (``data_pi_gains.toml``, written by :func:`write_gains_file`, ``aeotts
tune --write``) holds one entry per experiment: the default preset's first, then every
parameter set the study runs (``study.tuning_sets``: the paper's load split, the brake
lags, the 200 Hz rates of the estimator-requirement grid, the 737-800), each with the
digest of everything its experiment depends on (:func:`experiment_inputs`: the rig with
the rear wheel's static load, the tug tyre, the tug brake, the slip filter, the
experiment's constants; floats rounded to ``DIGEST_DIGITS``). Which gains a controller
gets (:func:`aeotts_mj.control.tune.gains_for`): the file's entry of its digest, so that the
study's controllers are the same on every machine; any other parameter set (a user's
brake, tyre, time step or load split) has its own experiment run once per process, as
the paper tunes its PI on its own model. The file is date-free; rewritten on another
machine its numbers agree within ``ZN_REPRODUCIBILITY`` (tested), not byte for byte.

Results (``data_pi_gains.toml``): default preset Ku = 8.152e8 Pa per unit slip, Tu =
0.02 s (two control periods: the sampled loop loses stability at the Nyquist frequency,
its dominant eigenvalue crossing −1), Kp = 3.668e8 Pa, Ki = 2.201e10 Pa/s; the paper's
load split (preset ``paper-model``, rear wheel 21.5 kN instead of 41.4 kN): Ku = 5.453e8
Pa, Tu = 0.02 s, Kp = 2.454e8 Pa, Ki = 1.472e10 Pa/s.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from aeotts_mj.control import controllers as control
from aeotts_mj.laws import tire as tire_mod
from aeotts_mj.laws.brakes import HydraulicBrake
from aeotts_mj.laws.lugre import bristle_beta, bristle_update, stribeck_g
from aeotts_mj.control.controllers import slip_filter_alpha
from aeotts_mj.core.params import ParamError, Params
from aeotts_mj.core.result import write_atomic
from aeotts_mj.laws.statics import statics

__all__ = [
    "TUNE_VERSION", "ZN_WHEEL", "ZN_SPEED", "ZN_SCALE", "ZN_UTILISATION", "ZN_STEP", "ZN_STEP_TIME",
    "ZN_OBSERVE", "ZN_FD_STEP", "ZN_K_LO", "ZN_K_HI", "ZN_SCAN_FACTOR", "ZN_REL_TOL",
    "ZN_REPRODUCIBILITY", "ZN_REL_TOL_REDUCED", "ZN_PI_KP", "ZN_PI_TI", "ZN_PID_KP", "ZN_PID_TI",
    "ZN_PID_TD", "METHOD", "GAINS_FILE", "Rig", "rig_from_params", "experiment_inputs",
    "DIGEST_DIGITS", "inputs_digest", "operating_point", "UntunableError", "rig_period",
    "simulate_rig", "simulate_p_only", "loop_matrices", "dominant_mode", "run_ziegler_nichols",
    "gains_toml", "tune_all", "write_gains_file", "load_gains", "gains_digests", "gains_for",
    "gains_provenance", "make_tuned_controller",
]

TUNE_VERSION = "2"
"""Version of this experiment's definition and code; stored with the gains. Bump it
whenever anything that changes the result changes (the rig, the criterion, the rules)."""

ZN_WHEEL = "tug_rear"
"""The wheel of the experiment (its static load from ``statics.statics``); see the module
docstring for why the rear one."""

ZN_SPEED = 40.0 / 3.6
"""Drum surface speed [m/s]: the paper's initial speed (40 km/h)."""

ZN_SCALE = 1.0
"""Surface friction scale [-]: dry (the standard condition)."""

ZN_UTILISATION = 0.5
"""Operating point as a fraction of the peak adhesion [-]: μ_b(λ0) = 0.5·μ*, the middle
of the stable branch in force (λ0 ≈ 0.02 at 40 km/h)."""

ZN_STEP = 0.002
"""Step of the slip reference [-] of the time-domain rig (:func:`simulate_rig`): the
check that the loop decays below Ku and grows above it, and ``tests/test_control.py``'s
step of the tuned PI loop. At ~1e9 Pa per unit slip it moves the pressure by ~2 bar,
inside the rate limit and far from the pressure bounds."""

ZN_STEP_TIME = 0.1
"""Time of the reference step after the start [s]."""

ZN_OBSERVE = 1.5
"""Observation window after the step [s] (75 periods of a Nyquist oscillation)."""

ZN_FD_STEP = 1.0e-6
"""Relative step of the central differences that linearise one control period of the rig
(:func:`loop_matrices`): the truncation error is of order 1e-12 of the Jacobian and the
rounding error 1e-10, both far below :data:`ZN_REPRODUCIBILITY`."""

ZN_K_LO = 1.0e7
"""Start of the gain scan [Pa]: far below Ku (the loop decays)."""

ZN_K_HI = 1.0e11
"""Give up if the loop stays stable below this gain [Pa]."""

ZN_SCAN_FACTOR = 1.25
"""The scan for the first unstable gain steps K by this factor before the root search."""

ZN_REL_TOL = 1e-9
"""Relative tolerance on Ku of the root search (full run, ``aeotts tune``): Brent's method
on ln ρ(ln K) stops within this of the crossing."""

ZN_REPRODUCIBILITY = 1e-5
"""The stated reproducibility of Ku and Tu [relative]: inputs equal to within a few ulps
(another CPU's last bits) give results within this: the root search's stop
(:data:`ZN_REL_TOL`) and the linearisation's rounding (:data:`ZN_FD_STEP`) are far
below it; ``tests/test_tune.py`` perturbs the inputs by 1e-12 and 1e-9 relative and
checks it."""

ZN_REL_TOL_REDUCED = 1e-3
"""Tolerance of the reduced run (for tests)."""

ZN_PI_KP = 0.45
"""Ziegler–Nichols PI: Kp = 0.45·Ku."""

ZN_PI_TI = 1.0 / 1.2
"""Ziegler–Nichols PI: Ti = Tu/1.2."""

ZN_PID_KP = 0.6
"""Ziegler–Nichols PID: Kp = 0.6·Ku."""

ZN_PID_TI = 0.5
"""Ziegler–Nichols PID: Ti = Tu/2."""

ZN_PID_TD = 0.125
"""Ziegler–Nichols PID: Td = Tu/8."""

METHOD = "ziegler-nichols ultimate gain (P-only loop linearised at the operating point: spectral radius = 1), wheel on drum"
"""The ``method`` string stored with the result."""

GAINS_FILE = Path(__file__).resolve().parent / "data_pi_gains.toml"
"""The data file of the tuned gains (read by :func:`load_gains`, written by :func:`write_gains_file`)."""


@dataclass(frozen=True)
class Rig:
    """The wheel-on-drum plant of the experiment (all SI).

    Parameters
    ----------
    R : float
        Rolling radius of the wheel [m].
    J : float
        Wheel inertia [kg·m²].
    F_n : float
        Normal load of the wheel on the drum [N].
    v : float
        Drum surface speed [m/s].
    scale : float
        Surface friction scale [-].
    dt : float
        Physics step [s].
    substeps : int
        Physics steps per control period.
    """

    R: float          # rolling radius [m]
    J: float          # wheel inertia [kg·m²]
    F_n: float        # normal load [N]
    v: float          # drum surface speed [m/s]
    scale: float      # surface friction scale [-]
    dt: float         # physics step [s]
    substeps: int     # physics steps per control period


def rig_from_params(params: Params) -> tuple[Rig, Any]:
    """The experiment's rig and tyre parameters from a parameter set.

    Parameters
    ----------
    params : Params
        The parameter set (tug wheel, tyre, static load of :data:`ZN_WHEEL`, time step).

    Returns
    -------
    tuple of (Rig, TireParams)
        The rig and the tug's tyre.
    """
    st = statics(params)
    F_n = st.tug_rear if ZN_WHEEL == "tug_rear" else st.tug_front
    t = params.tug
    rig = Rig(R=t.wheel_radius, J=t.wheel_inertia, F_n=F_n, v=ZN_SPEED, scale=ZN_SCALE,
              dt=params.sim.timestep, substeps=params.sim.control_substeps)
    return rig, params.tug_tire


def experiment_inputs(params: Params) -> dict[str, Any]:
    """Everything the experiment's result depends on, from ``params`` and this module:
    the rig (with the rear wheel's static load), the tug tyre, the tug brake's fields
    (``brakes.tug_*``), ``control.slip_filter_tau``, the ``ZN_*`` constants and
    :data:`TUNE_VERSION`.

    Parameters
    ----------
    params : Params
        The parameter set.
    """
    rig, tp = rig_from_params(params)
    b = params.brakes
    return {"tune_version": TUNE_VERSION, "rig": dataclasses.asdict(rig), "tug_tire": dataclasses.asdict(tp),
            "brake": {f.name: getattr(b, f.name) for f in dataclasses.fields(b) if f.name.startswith("tug_")},
            "slip_filter_tau": params.control.slip_filter_tau,
            "constants": {k: v for k, v in sorted(globals().items()) if k.startswith("ZN_")}}


DIGEST_DIGITS = 12
"""Significant digits of every float in :func:`inputs_digest`: derived inputs (the rear
wheel's static load from ``statics.statics``) may differ in their last bits between CPUs;
rounded to 12 digits they digest alike, while any parameter change a user makes (at most
a few digits) changes the digest."""


def _canonical(x: Any) -> Any:
    if isinstance(x, float):
        return float(f"{x:.{DIGEST_DIGITS}g}")
    if isinstance(x, dict):
        return {k: _canonical(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_canonical(v) for v in x]
    return x


def inputs_digest(params: Params) -> str:
    """A short SHA-256 digest of :func:`experiment_inputs`, its floats rounded to
    :data:`DIGEST_DIGITS` significant digits (equal inputs, equal digest on any machine).

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    str
        The first 16 hex digits of the SHA-256.
    """
    text = json.dumps(_canonical(experiment_inputs(params)), sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def operating_point(rig: Rig, tp) -> tuple[float, float, float, float]:
    """(λ0, μ0, z0, p0): slip, braking μ, bristle state and holding pressure at the operating point.

    The holding pressure p0 = μ0·F_n·R/G_T is set by the caller's brake gain; here the
    brake torque τ0 = μ0·F_n·R [N·m] is returned in its place (the caller divides).

    Parameters
    ----------
    rig : Rig
        The wheel on the drum.
    tp : TireParams
        The wheel's tyre.

    Returns
    -------
    tuple of four float
        (λ0 [-], μ0 [-], z0 [m], τ0 [N·m]).
    """
    lam_pk, mu_pk = tire_mod.peak(rig.v, tp, rig.scale)
    lam0, _ = tire_mod.inverse_slip(ZN_UTILISATION * mu_pk * rig.F_n, rig.F_n, rig.v, tp, rig.scale)
    lam0 = float(lam0)
    v_r, wR = tire_mod.slip_kinematics(lam0, rig.v, tp)
    z0 = float(tire_mod.steady_z(float(v_r), float(wR), tp, rig.scale))
    mu0 = float(tire_mod.steady_mu_lumped(lam0, rig.v, tp, rig.scale))
    return lam0, mu0, z0, mu0 * rig.F_n * rig.R


class UntunableError(ParamError):
    """The experiment finds no ultimate gain for a parameter set (a bad input: the brake, tyre
    or rig cannot make the P-only loop oscillate).

    Parameters
    ----------
    reason : str
        Why, completing the message "cannot tune the PI slip loop for these parameters: ...".
    """

    def __init__(self, reason: str):
        super().__init__(f"cannot tune the PI slip loop for these parameters: {reason}")


def rig_period(rig: Rig, tp, W: float, z: float, cap: float) -> tuple[float, float]:
    """One control period of the rig's wheel: ``rig.substeps`` physics steps at the brake
    torque capacity ``cap`` [N·m] from wheel speed ``W`` [rad/s] and bristle state ``z``
    [m]; returns the new ``(W, z)``.

    The equations are those of ``plant.Plant.passive`` for a wheel whose carrier does not
    pitch, on a surface moving at the constant speed ``rig.v``: the spin equation with the
    stick-consistent friction brake and the LuGre damping term solved implicitly, then the
    bristle state updated exactly at the new slip velocity.

    Parameters
    ----------
    rig : Rig
        The wheel on the drum.
    tp : TireParams
        The wheel's tyre (LuGre constants).
    W : float
        Wheel speed at the start of the period [rad/s].
    z : float
        Bristle state at the start of the period [m].
    cap : float
        Brake torque capacity, held over the period [N·m].
    """
    s0, s1, s2 = tp.sigma0, tp.sigma1, tp.sigma2
    mu_c, dmu, inv_vs, psi, kappa = tp.mu_c, tp.mu_s - tp.mu_c, 1.0 / tp.v_s, tp.psi, tp.kappa
    R, J, Fn, v, sc, dt = rig.R, rig.J, rig.F_n, rig.v, rig.scale, rig.dt
    Jdt = J / dt
    D = s1 + s2
    for _ in range(rig.substeps):
        v_r = R * W - v
        g = stribeck_g(v_r, sc, mu_c, dmu, inv_vs, psi)
        beta = bristle_beta(v_r, R * W, g, s0, kappa)
        c0 = (s0 - s1 * beta) * z - D * v
        tau_s = -Jdt * W + R * Fn * c0
        if -cap <= tau_s <= cap:
            W_new = 0.0
        else:
            tau_b = cap if tau_s > cap else -cap
            W_new = (Jdt * W - R * Fn * c0 + tau_b) / (Jdt + R * R * Fn * D)
        v_r = R * W_new - v
        g = stribeck_g(v_r, sc, mu_c, dmu, inv_vs, psi)
        z = bristle_update(z, v_r, bristle_beta(v_r, R * W_new, g, s0, kappa), dt)
        W = W_new
    return W, z


def simulate_rig(params: Params, control, observe: float = ZN_OBSERVE,
                 step: float = ZN_STEP) -> tuple[list[float], list[float], list[float]]:
    """Run the wheel-on-drum rig in closed loop with ``control(ref, lam) -> p_cmd`` [Pa].

    The rig starts in equilibrium at the operating point (brake pressure p0, slip λ0);
    the controller is called once per control period with the reference (λ0, plus
    ``step`` from ``ZN_STEP_TIME`` on) and the slip at the end of the period
    (:func:`rig_period`).

    Parameters
    ----------
    params : Params
        The parameter set of the rig (:func:`rig_from_params`) and the brake.
    control : callable
        ``control(ref, lam) -> p_cmd``: the controller, from the slip reference and the
        slip [-] to the brake pressure command [Pa].
    observe : float
        Observation window after the reference step [s].
    step : float
        Step of the slip reference [-].

    Returns
    -------
    (t, lam, p) : lists
        Control instants [s] after the reference step, the slip there [-] and the brake
        pressure [Pa].
    """
    rig, tp = rig_from_params(params)
    bp = params.brakes
    lam0, _mu0, z0, tau0 = operating_point(rig, tp)
    period = rig.dt * rig.substeps
    brake = HydraulicBrake(bp, period)
    brake.p = tau0 / bp.tug_torque_gain
    R, v = rig.R, rig.v
    W = v * (1.0 - lam0) / R
    z = z0
    cap = brake.torque
    n_periods = int(round((ZN_STEP_TIME + observe) / period))
    k_step = int(round(ZN_STEP_TIME / period))
    ts: list[float] = []
    lams: list[float] = []
    ps: list[float] = []
    for k in range(n_periods):
        W, z = rig_period(rig, tp, W, z, cap)
        lam = (v - R * W) / v
        ref = lam0 + (step if k + 1 >= k_step else 0.0)
        cap = brake.step(control(ref, lam))
        if k + 1 >= k_step:
            ts.append((k + 1 - k_step) * period)
            lams.append(lam)
            ps.append(brake.p)
    return ts, lams, ps


def simulate_p_only(params: Params, K: float, observe: float = ZN_OBSERVE,
                    step: float = ZN_STEP) -> tuple[list[float], list[float]]:
    """Slip samples (one per control period) of the P-only loop ``p0 + K·(λ_ref − λ)`` at gain ``K`` [Pa].

    The reference steps by ``step`` [-]. Returns ``(t, lam)``: the control instants [s]
    after the reference step and the slip there (:func:`simulate_rig`).

    Parameters
    ----------
    params : Params
        The parameter set of the rig and the brake.
    K : float
        Proportional gain [Pa per unit slip].
    observe : float
        Observation window after the reference step [s].
    step : float
        Step of the slip reference [-].
    """
    rig, tp = rig_from_params(params)
    p0 = operating_point(rig, tp)[3] / params.brakes.tug_torque_gain
    alpha = slip_filter_alpha(rig.dt * rig.substeps, params.control.slip_filter_tau)
    state = [None]

    def control(ref: float, lam: float) -> float:
        # the controller sees the slip through the same measurement filter as control.py
        state[0] = lam if state[0] is None else state[0] + alpha * (lam - state[0])
        return p0 + K * (ref - state[0])

    ts, lams, _ = simulate_rig(params, control, observe, step)
    return ts, lams


def loop_matrices(params: Params) -> tuple[np.ndarray, np.ndarray]:
    r"""(A, B): the P-only loop linearised at the operating point, one control period.

    State :math:`x = (δW, δz, δp, δλ_f)` (wheel speed [rad/s], bristle state [m], brake
    pressure [Pa], filtered slip [-]: deviations from the operating point). Over one
    period the wheel and bristle move under the held brake torque (:func:`rig_period`,
    differentiated by central differences of relative step :data:`ZN_FD_STEP`: the
    Jacobian :math:`P = ∂(W', z')/∂(W, z, p)`); the slip :math:`λ' = −R\,W'/v` goes
    through the measurement filter :math:`λ_f' = (1−α)λ_f + αλ'`; the brake follows its
    lag, :math:`p' = d\,p + (1−d)\,p_{cmd}` with :math:`d = e^{−T/τ_h}` (the rate limit
    and the pressure bounds are not reached by a small signal), under the P command
    :math:`p_{cmd} = −K\,λ_f'`. Then

    .. math:: x' = (A + K B)\,x.

    Parameters
    ----------
    params : Params
        The parameter set of the rig, the brake and the slip filter.
    """
    rig, tp = rig_from_params(params)
    bp = params.brakes
    lam0, _mu0, z0, tau0 = operating_point(rig, tp)
    G = bp.tug_torque_gain
    p0 = tau0 / G
    R, v = rig.R, rig.v
    W0 = v * (1.0 - lam0) / R
    x0 = np.array([W0, z0, p0])
    P = np.zeros((2, 3))
    for j in range(3):
        h = ZN_FD_STEP * abs(x0[j])
        up, dn = x0.copy(), x0.copy()
        up[j] += h
        dn[j] -= h
        fu = rig_period(rig, tp, up[0], up[1], G * up[2])
        fd = rig_period(rig, tp, dn[0], dn[1], G * dn[2])
        P[:, j] = (np.array(fu) - np.array(fd)) / (2.0 * h)
    period = rig.dt * rig.substeps
    alpha = slip_filter_alpha(period, params.control.slip_filter_tau)
    d = math.exp(-period / bp.tug_time_constant)
    A = np.zeros((4, 4))
    A[0, :3] = P[0]
    A[1, :3] = P[1]
    f_row = np.zeros(4)                     # λ_f' = α·(−R/v)·W' + (1 − α)·λ_f
    f_row[:3] = alpha * (-R / v) * P[0]
    f_row[3] = 1.0 - alpha
    A[3] = f_row
    A[2, 2] = d
    B = np.zeros((4, 4))
    B[2] = -(1.0 - d) * f_row               # p' = d·p + (1 − d)·(−K·λ_f')
    return A, B


def dominant_mode(A: np.ndarray, B: np.ndarray, K: float, period: float) -> tuple[float, float]:
    """(ρ, T): modulus [-] and period [s] of the dominant eigenvalue of ``A + K·B``.

    ρ < 1: the loop decays; ρ > 1: it grows. T = 2π·period/|arg λ| (``inf`` for a real
    positive eigenvalue: no oscillation). ρ is a continuous function of K and of the
    inputs (eigenvalue moduli are), so its crossing of 1 moves by last bits when the
    inputs do.

    Parameters
    ----------
    A, B : numpy.ndarray
        The loop's period map, :func:`loop_matrices`.
    K : float
        Proportional gain [Pa per unit slip].
    period : float
        Control period [s].
    """
    ev = np.linalg.eigvals(A + K * B)
    lam = ev[int(np.argmax(np.abs(ev)))]
    theta = abs(float(np.angle(lam)))
    return float(abs(lam)), (2.0 * math.pi * period / theta if theta > 0.0 else math.inf)


def run_ziegler_nichols(params: Params, reduced: bool = False) -> dict[str, Any]:
    """Run the experiment; the ZN PI (and PID) gains with how they were obtained.

    The ultimate gain Ku is the gain at which the P-only loop's dominant mode stops
    decaying: the root of ρ(K) = 1 (:func:`dominant_mode` of :func:`loop_matrices`),
    bracketed by a scan up from :data:`ZN_K_LO` in steps of :data:`ZN_SCAN_FACTOR` (the
    first loss of stability) and found by Brent's method on ln K to :data:`ZN_REL_TOL`.
    Tu is the dominant mode's period at Ku. ρ(K) is continuous in K and in the inputs, so
    the result is reproducible to :data:`ZN_REPRODUCIBILITY` across machines whose last
    bits differ; the time-domain rig (:func:`simulate_p_only`) decays just below Ku and
    grows just above it (``tests/test_tune.py``).

    Parameters
    ----------
    params : Params
        Tug, tyre, brake and time-step parameters and ``control.slip_filter_tau`` (the
        controller gains are not used).
    reduced : bool
        Stop at ``ZN_REL_TOL_REDUCED`` instead of ``ZN_REL_TOL`` (for tests).

    Returns
    -------
    dict
        ``ultimate_gain`` [Pa], ``ultimate_period_s``, ``kp`` [Pa], ``ki`` [Pa/s],
        ``method``, plus ``kp_pid``, ``ki_pid``, ``kd_pid``, ``iterations``,
        ``rel_tol``, ``tune_version`` and ``experiment`` (the rig's definition).

    Raises
    ------
    UntunableError
        If the loop is unstable at :data:`ZN_K_LO`, stays stable up to :data:`ZN_K_HI`,
        or loses stability without oscillating.
    """
    tol = ZN_REL_TOL_REDUCED if reduced else ZN_REL_TOL
    rig, tp = rig_from_params(params)
    period = rig.dt * rig.substeps
    A, B = loop_matrices(params)

    def rho(K: float) -> float:
        return dominant_mode(A, B, K, period)[0]

    lo = ZN_K_LO
    if rho(lo) >= 1.0:
        raise UntunableError(f"the P-only loop is already unstable at the lowest gain {lo:g} Pa")
    while True:
        hi = lo * ZN_SCAN_FACTOR
        if hi > ZN_K_HI:
            raise UntunableError(f"no sustained oscillation up to {ZN_K_HI:g} Pa")
        if rho(hi) >= 1.0:
            break
        lo = hi
    u, info = brentq(lambda u: math.log(rho(math.exp(u))), math.log(lo), math.log(hi), xtol=tol,
                     rtol=4 * np.finfo(float).eps, full_output=True)
    Ku = math.exp(u)
    _, Tu = dominant_mode(A, B, Ku, period)
    if not math.isfinite(Tu):
        raise UntunableError(f"the P-only loop loses stability at {Ku:.4g} Pa without oscillating")
    kp = ZN_PI_KP * Ku
    ki = kp / (ZN_PI_TI * Tu)
    kp_pid = ZN_PID_KP * Ku
    lam0, mu0, _, _ = operating_point(rig, tp)
    return {
        "method": METHOD,
        "ultimate_gain": Ku,
        "ultimate_period_s": Tu,
        "kp": kp,
        "ki": ki,
        "kp_pid": kp_pid,
        "ki_pid": kp_pid / (ZN_PID_TI * Tu),
        "kd_pid": kp_pid * ZN_PID_TD * Tu,
        "iterations": int(info.function_calls),
        "rel_tol": tol,
        "tune_version": TUNE_VERSION,
        "experiment": {
            "rig": "wheel on drum (constant surface speed), P-only slip loop with manual reset p0",
            "wheel": ZN_WHEEL,
            "normal_load_N": rig.F_n,
            "speed_mps": rig.v,
            "surface_scale": rig.scale,
            "operating_slip": lam0,
            "operating_mu": mu0,
            "utilisation": ZN_UTILISATION,
            "physics_step_s": rig.dt,
            "slip_filter_tau_s": float(params.control.slip_filter_tau),
            "control_period_s": period,
            "criterion": "spectral radius of the P-only loop linearised at the operating point = 1 "
                         "(one control period, Brent root search on ln K)",
            "inputs_digest": inputs_digest(params),
        },
    }


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    s = str(v).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{s}"'


def gains_toml(entries: list[tuple[str, dict[str, Any]]]) -> str:
    """The TOML text of the data file: one ``[[tuned]]`` table per ``(label, result)`` of
    :func:`run_ziegler_nichols`, in the given order (date-free, reproducible).

    Parameters
    ----------
    entries : list of (str, dict)
        ``(label, result)`` pairs, as :func:`tune_all` returns them.
    """
    lines = [
        "# Ziegler-Nichols gains of the tug's slip controller, one [[tuned]] entry per experiment.",
        "# Generated by `aeotts tune --write` (aeotts_mj.control.tune.write_gains_file); do not edit by hand:",
        "# regenerate after any change to the tyre, brake, wheel, time-step or load-split parameters",
        "# of the default preset or of a study variant. An entry serves every parameter set whose",
        "# experiment has its inputs_digest (aeotts_mj.control.tune.gains_for). Units: Pa per unit slip",
        "# (kp), Pa/s (ki), Pa*s (kd), s (period).",
    ]
    for label, result in entries:
        lines += ["", "[[tuned]]", f"label = {_toml_value(label)}", "", "[tuned.gains]"]
        for key in ("method", "tune_version", "ultimate_gain", "ultimate_period_s", "kp", "ki",
                    "kp_pid", "ki_pid", "kd_pid", "iterations", "rel_tol"):
            lines.append(f"{key} = {_toml_value(result[key])}")
        lines += ["", "[tuned.experiment]"]
        for key, val in result["experiment"].items():
            lines.append(f"{key} = {_toml_value(val)}")
    return "\n".join(lines) + "\n"


def tune_all(sets: list[tuple[str, Params]], reduced: bool = False) -> list[tuple[str, dict[str, Any]]]:
    """``(label, result)`` of the experiment of each ``(label, params)``, one per distinct
    :func:`inputs_digest` (the first label of a digest names it), in the given order.

    Parameters
    ----------
    sets : list of (str, Params)
        Labelled parameter sets.
    reduced : bool
        Stop each root search at ``ZN_REL_TOL_REDUCED`` (for tests).
    """
    out: list[tuple[str, dict[str, Any]]] = []
    seen: set[str] = set()
    for label, params in sets:
        key = inputs_digest(params)
        if key not in seen:
            seen.add(key)
            out.append((label, run_ziegler_nichols(params, reduced=reduced)))
    return out


def write_gains_file(sets: list[tuple[str, Params]], path: str | Path = GAINS_FILE) -> list[tuple[str, dict[str, Any]]]:
    """Run the full experiment of each ``(label, params)`` (:func:`tune_all`) and write the
    data file ``path`` atomically; return the entries. The first entry is the one
    :func:`aeotts_mj.control.tune.load_gains` returns by default: put the default preset first.

    Parameters
    ----------
    sets : list of (str, Params)
        Labelled parameter sets, the default preset first.
    path : str or path
        The data file (default: the one shipped with the package).
    """
    entries = tune_all(sets)
    write_atomic(Path(path), gains_toml(entries))
    _load_gains_cached.cache_clear()     # a process that loaded the old file sees the new one
    return entries


# ------------------------------------------------------ the gains a controller gets
def load_gains(path: str | Path = GAINS_FILE, digest: str | None = None) -> dict[str, Any]:
    """One tuned entry of the TOML data file: its ``[tuned.gains]`` with the
    ``experiment`` table and its ``label``.

    Parameters
    ----------
    path : path, optional
        The data file (default: the one shipped with the package).
    digest : str, optional
        The entry whose experiment has this ``inputs_digest``
        (:func:`inputs_digest`); default the file's first entry, the default
        preset's.

    Raises
    ------
    ParamError
        If the file is missing or corrupt, or has no entry of that digest.
    """
    table = _load_gains_cached(str(Path(path).resolve()))
    if digest is None:
        entry = next(iter(table.values()))
    elif digest in table:
        entry = table[digest]
    else:
        raise ParamError(f"gains file {path} has no entry for the experiment {digest}")
    out = dict(entry)
    out["experiment"] = dict(out["experiment"])
    return out


def gains_digests(path: str | Path = GAINS_FILE) -> tuple[str, ...]:
    """The ``inputs_digest`` of every entry of the data file, in file order.

    Parameters
    ----------
    path : str or path
        The data file (default: the one shipped with the package).
    """
    return tuple(_load_gains_cached(str(Path(path).resolve())))


_TUNED: dict[str, dict[str, Any]] = {}
"""Experiments run in this process, by :func:`inputs_digest`."""


def gains_for(params: Params) -> dict[str, Any]:
    """The Ziegler–Nichols gains of ``params``' own experiment (:func:`run_ziegler_nichols`).

    The data file's entry if one was tuned on exactly this experiment (its
    ``inputs_digest``: the default preset and every variant of the study), else the
    experiment run now (0.1 s, once per process and experiment): another load split,
    brake, tyre, time step or control rate gets its own gains.

    Parameters
    ----------
    params : Params
        The parameter set.

    Raises
    ------
    UntunableError
        (a ``ParamError``) If the experiment finds no ultimate gain for these parameters.
    """
    key = inputs_digest(params)
    if key in gains_digests():
        return load_gains(digest=key)
    if key not in _TUNED:
        _TUNED[key] = run_ziegler_nichols(params)     # UntunableError is a ParamError
    out = dict(_TUNED[key])
    out["experiment"] = dict(out["experiment"])
    return out


def gains_provenance(gains: dict[str, Any]) -> dict[str, Any]:
    """Where a controller's PI gains come from, for ``aeotts run --json``: ``source`` (the
    data file, or the parameter set's own experiment run in this process), the gains [Pa,
    Pa/s], the ultimate gain [Pa] and period [s], the wheel load of the experiment [N] and
    the digest of its inputs.

    Parameters
    ----------
    gains : dict
        Tuned gains (:func:`load_gains`' or :func:`gains_for`'s form).
    """
    ex = gains.get("experiment", {})
    on_file = ex.get("inputs_digest") in gains_digests()
    return {"source": "data file" if on_file else "own experiment", "kp_Pa": gains["kp"], "ki_Pa_per_s": gains["ki"],
            "ultimate_gain_Pa": gains["ultimate_gain"], "ultimate_period_s": gains["ultimate_period_s"],
            "tuning_load_N": ex.get("normal_load_N"), "inputs_digest": ex.get("inputs_digest")}


_GAIN_KEYS = ("method", "ultimate_gain", "ultimate_period_s", "kp", "ki", "kp_pid", "ki_pid", "kd_pid",
              "tune_version")


@functools.lru_cache(maxsize=4)
def _load_gains_cached(path: str) -> dict[str, dict[str, Any]]:
    """The data file's entries by ``inputs_digest``, in file order, each validated."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
        entries = doc["tuned"]
        if not isinstance(entries, list) or not entries:
            raise KeyError("tuned")
        table: dict[str, dict[str, Any]] = {}
        for e in entries:
            g = e["gains"]
            out = {k: g[k] for k in _GAIN_KEYS}
            out["label"] = str(e.get("label", ""))
            out["experiment"] = dict(e["experiment"])
            table[str(out["experiment"]["inputs_digest"])] = out
    except FileNotFoundError:
        raise ParamError(f"gains file not found: {p} (run 'aeotts tune --write')") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError) as exc:
        raise ParamError(f"corrupt gains file {p}: missing or bad {exc}") from None
    for out in table.values():
        for k in _GAIN_KEYS[1:-1]:
            v = out[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ParamError(f"corrupt gains file {p}: {k} must be a non-negative number, got {v!r}")
    return table


def make_tuned_controller(name: str, params: Params, period: float, gains: dict[str, Any] | None = None):
    """:func:`aeotts_mj.control.controllers.make_controller` with ``gains`` or, by default (None), the
    Ziegler–Nichols gains of ``params``' own experiment (:func:`gains_for`; ``none`` needs none).

    Parameters
    ----------
    name : str
        One of ``params.CONTROLLERS``.
    params : Params
        The parameter set.
    period : float
        Control period [s].
    gains : dict, optional
        Tuned gains (:func:`load_gains`' form).
    """
    if gains is None and name != "none":
        gains = gains_for(params)
    return control.make_controller(name, params, period, gains)
