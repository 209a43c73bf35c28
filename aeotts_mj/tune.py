r"""Ziegler–Nichols tuning of the tug's PI slip controller (paper §4.2, MODEL.md §6.5).

The paper tunes the PI gains of the slip loop "through the Ziegler–Nichols method".
This module runs that experiment, reproducibly, and writes its result to the data file
``aeotts_mj/data_pi_gains.toml`` that the ``avg-pi`` controller (and the base gains of
the fuzzy PID) load (:func:`aeotts_mj.control.load_gains`).

The experiment (ultimate-gain method)
-------------------------------------
A **wheel on a drum**: one tug wheel (R1, J3, the project's average-lumped LuGre tyre,
``TireParams`` of the tug) pressed on a drum with a constant normal load, its surface
running at a constant speed ``v`` (an infinitely heavy sled: the plant is then time
invariant, so an ultimate gain exists). The brake is the project's
:class:`aeotts_mj.brakes.HydraulicBrake` (first-order lag, rate limit, pressure limits,
torque gain); the wheel spin and brake are integrated with the same local implicit
solve as ``plant.Plant.passive`` (stick-consistent friction brake, LuGre damping term
implicit, bristle state updated exactly) at the physics step ``sim.timestep``; the
controller runs every ``sim.timestep · sim.control_substeps`` (10 ms) and sees the slip
at the end of each period, exactly as in :mod:`aeotts_mj.sim`, through the same
first-order measurement filter as the controllers (``ControlParams.slip_filter_tau``: the
filter is part of the loop being tuned). No sensor noise (the experiment is deterministic).

Operating point (:data:`ZN_WHEEL`, :data:`ZN_UTILISATION`): the **rear** tug wheel at
its static load F_N2 (``model.statics``), 40 km/h, dry, at the slip λ0 where the tyre
uses half of its peak adhesion (μ_b(λ0) = μ*/2, on the stable branch). The rear wheel
is the one with the lightest load, so its slip loop has the highest gain
(∂λ/∂p = G_T/(R1·F_N·∂μ_b/∂λ)): gains that are ZN-tuned on it keep the front wheel
(three times the load, a third of the loop gain) stable too; tuning on the front wheel
would put the rear loop beyond its ultimate gain.

Procedure. The P-only controller ``p_cmd = p0 + K·(λ_ref − λ)`` (p0 the pressure that
holds λ0 in steady state: the manual reset of a P controller, so that the loop starts in
equilibrium) runs from that equilibrium; at ``ZN_STEP_TIME`` the reference steps by
``ZN_STEP`` (small, so that the loop stays linear: the brake's rate limit and the
pressure bounds are not reached below the ultimate gain). The **growth ratio** of the
oscillation is the largest half-cycle amplitude (extremum to next extremum) in the
second half of the observation window over the first swing after the step: below 1 the
oscillation decays, at 1 or above it is sustained (:func:`oscillation`). The ultimate
gain Ku is found by a scan up in steps of ``ZN_SCAN_FACTOR`` to the first gain whose
oscillation is sustained (the first loss of stability: above it the nonlinear limit
cycles are not monotone in K, so a bisection over a wide bracket could land on the wrong
side of one), then by **bisection** on log K between it and the last decaying one, until
the bracket is narrower than ``ZN_REL_TOL``; the ultimate period Tu is the mean time
between successive peaks of the oscillation at the unstable end of the final bracket.
Then the classic ZN rules:

    PI:   Kp = 0.45·Ku,   Ti = Tu/1.2,   Ki = Kp/Ti
    PID:  Kp = 0.6·Ku,    Ti = Tu/2,     Td = Tu/8,   Ki = Kp/Ti,  Kd = Kp·Td

(the PID set is stored too; the fuzzy PID starts from the PI set with the PID rule's
Td = Tu/8, ``ControlParams.fuzzy_kd_td``, because the PID set itself oscillates on the rig).
Gains are in Pa per unit slip (Kp), Pa/s (Ki) and Pa·s (Kd), applied to e = λ_ref − λ.

``reduced=True`` stops the bisection at a coarser tolerance (``ZN_REL_TOL_REDUCED``):
the test compares it with the stored full result. The full run takes about 0.3 s, the
reduced one 0.2 s (a closed-loop rig run is ~10 ms of pure Python).

Regenerating the data file: :func:`write_gains_file` (``python -m aeotts_mj.tune --write``);
``aeotts tune`` prints the same result. The file is date-free, so an unchanged model
regenerates it byte for byte (tested).

Which gains a controller gets (:func:`aeotts_mj.control.gains_for`): the file records the
digest of everything its experiment depends on (:func:`experiment_inputs`: the rig with
the rear wheel's static load, the tug tyre, the tug brake, the slip filter, the
experiment's constants). A parameter set with the same digest (the default preset) uses
the file; any other (another load split, brake, tyre, time step or control rate) has
its own experiment run once per process, as the paper tunes its PI on its own model.

Result with the paper preset (``data_pi_gains.toml``): Ku = 8.25e8 Pa per unit slip,
Tu = 0.02 s (two control periods: the sampled loop first loses stability at the Nyquist
frequency, the brake's lag being the only slow element), Kp = 3.71e8 Pa, Ki = 2.23e10 Pa/s.
With the paper's own load split (preset ``paper-model``, rear wheel 21.5 kN instead of
41.4 kN): Ku = 5.73e8 Pa, Tu = 0.024 s, Kp = 2.58e8 Pa, Ki = 1.30e10 Pa/s.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import tire as tire_mod
from .brakes import HydraulicBrake
from .model import statics
from .params import Params

TUNE_VERSION = "1"
"""Version of this experiment's definition and code; stored with the gains. Bump it
whenever anything that changes the result changes (the rig, the criterion, the rules)."""

ZN_WHEEL = "tug_rear"
"""The wheel of the experiment (its static load from ``model.statics``); see the module
docstring for why the rear one."""

ZN_SPEED = 40.0 / 3.6
"""Drum surface speed [m/s]: the paper's initial speed (40 km/h)."""

ZN_SCALE = 1.0
"""Surface friction scale [-]: dry (the standard condition)."""

ZN_UTILISATION = 0.5
"""Operating point as a fraction of the peak adhesion [-]: μ_b(λ0) = 0.5·μ*, the middle
of the stable branch in force (λ0 ≈ 0.02 at 40 km/h)."""

ZN_STEP = 0.002
"""Step of the slip reference [-] that excites the oscillation. Small: at the ultimate
gain (~1e9 Pa) it moves the pressure by ~2 bar, inside the rate limit (1.5e8 Pa/s at
~100 rad/s allows ~15 bar of amplitude) and far from the pressure bounds."""

ZN_STEP_TIME = 0.1
"""Time of the reference step after the start [s]."""

ZN_OBSERVE = 1.5
"""Observation window after the step [s] (about 25 periods of the oscillation)."""

ZN_K_LO = 1.0e7
"""Start of the gain scan [Pa]: far below Ku (the loop decays)."""

ZN_K_HI = 1.0e11
"""Give up if no oscillation is sustained below this gain [Pa]."""

ZN_SCAN_FACTOR = 1.25
"""The scan for the first unstable gain steps K by this factor before the bisection."""

ZN_REL_TOL = 1e-3
"""Bisection stops when K_hi/K_lo − 1 is below this (full run, ``aeotts tune``)."""

ZN_REL_TOL_REDUCED = 2e-2
"""Tolerance of the reduced run (the test): a 2 % bracket."""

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

METHOD = "ziegler-nichols ultimate gain (P-only bisection on sustained oscillation), wheel on drum"
"""The ``method`` string stored with the result."""

GAINS_FILE = Path(__file__).resolve().parent / "data_pi_gains.toml"
"""The data file of the tuned gains (loaded by :func:`aeotts_mj.control.load_gains`)."""


@dataclass(frozen=True)
class Rig:
    """The wheel-on-drum plant of the experiment (all SI)."""

    R: float          # rolling radius [m]
    J: float          # wheel inertia [kg·m²]
    F_n: float        # normal load [N]
    v: float          # drum surface speed [m/s]
    scale: float      # surface friction scale [-]
    dt: float         # physics step [s]
    substeps: int     # physics steps per control period


def rig_from_params(params: Params) -> tuple[Rig, Any]:
    """The experiment's rig and tyre parameters from a parameter set."""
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
    :data:`TUNE_VERSION`."""
    rig, tp = rig_from_params(params)
    b = params.brakes
    return {"tune_version": TUNE_VERSION, "rig": dataclasses.asdict(rig), "tug_tire": dataclasses.asdict(tp),
            "brake": {f.name: getattr(b, f.name) for f in dataclasses.fields(b) if f.name.startswith("tug_")},
            "slip_filter_tau": params.control.slip_filter_tau,
            "constants": {k: v for k, v in sorted(globals().items()) if k.startswith("ZN_")}}


def inputs_digest(params: Params) -> str:
    """A short SHA-256 digest of :func:`experiment_inputs` (equal inputs, equal digest)."""
    text = json.dumps(experiment_inputs(params), sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def operating_point(rig: Rig, tp) -> tuple[float, float, float, float]:
    """(λ0, μ0, z0, p0): slip, braking μ, bristle state and holding pressure at the operating point.

    The holding pressure p0 = μ0·F_n·R/G_T is set by the caller's brake gain; here the
    brake torque τ0 = μ0·F_n·R [N·m] is returned in its place (the caller divides).
    """
    lam_pk, mu_pk = tire_mod.peak(rig.v, tp, rig.scale)
    lam0, _ = tire_mod.inverse_slip(ZN_UTILISATION * mu_pk * rig.F_n, rig.F_n, rig.v, tp, rig.scale)
    lam0 = float(lam0)
    v_r, wR = tire_mod.slip_kinematics(lam0, rig.v, tp)
    z0 = float(tire_mod.steady_z(float(v_r), float(wR), tp, rig.scale))
    mu0 = float(tire_mod.steady_mu_lumped(lam0, rig.v, tp, rig.scale))
    return lam0, mu0, z0, mu0 * rig.F_n * rig.R


def simulate_rig(params: Params, control, observe: float = ZN_OBSERVE,
                 step: float = ZN_STEP) -> tuple[list[float], list[float], list[float]]:
    """Run the wheel-on-drum rig in closed loop with ``control(ref, lam) -> p_cmd`` [Pa].

    The rig starts in equilibrium at the operating point (brake pressure p0, slip λ0);
    the controller is called once per control period with the reference (λ0, plus
    ``step`` from ``ZN_STEP_TIME`` on) and the slip at the end of the period. The plant
    equations are those of ``plant.Plant.passive`` for a wheel whose carrier does not
    pitch, on a surface moving at the constant speed ``rig.v``.

    Returns
    -------
    (t, lam, p) : lists
        Control instants [s] after the reference step, the slip there [-] and the brake
        pressure [Pa].
    """
    rig, tp = rig_from_params(params)
    bp = params.brakes
    lam0, _mu0, z0, tau0 = operating_point(rig, tp)
    p0 = tau0 / bp.tug_torque_gain
    period = rig.dt * rig.substeps
    brake = HydraulicBrake(bp, period)
    brake.p = p0
    s0, s1, s2 = tp.sigma0, tp.sigma1, tp.sigma2
    mu_c, dmu, inv_vs, psi, kappa = tp.mu_c, tp.mu_s - tp.mu_c, 1.0 / tp.v_s, tp.psi, tp.kappa
    R, J, Fn, v, sc, dt = rig.R, rig.J, rig.F_n, rig.v, rig.scale, rig.dt
    Jdt = J / dt
    D = s1 + s2
    W = v * (1.0 - lam0) / R
    z = z0
    cap = brake.torque
    n_periods = int(round((ZN_STEP_TIME + observe) / period))
    k_step = int(round(ZN_STEP_TIME / period))
    ts: list[float] = []
    lams: list[float] = []
    ps: list[float] = []
    for k in range(n_periods):
        for _ in range(rig.substeps):
            v_r = R * W - v
            g = sc * (mu_c + dmu * math.exp(-((abs(v_r) * inv_vs) ** psi)))
            beta = s0 * abs(v_r) / g + kappa * abs(R * W)
            c0 = (s0 - s1 * beta) * z - D * v
            tau_s = -Jdt * W + R * Fn * c0
            if -cap <= tau_s <= cap:
                W_new = 0.0
            else:
                tau_b = cap if tau_s > cap else -cap
                W_new = (Jdt * W - R * Fn * c0 + tau_b) / (Jdt + R * R * Fn * D)
            v_r = R * W_new - v
            g = sc * (mu_c + dmu * math.exp(-((abs(v_r) * inv_vs) ** psi)))
            b2 = s0 * abs(v_r) / g + kappa * abs(R * W_new)
            if b2 * dt > 1e-12:
                zss = v_r / b2
                z = zss + (z - zss) * math.exp(-b2 * dt)
            else:
                z = z + v_r * dt
            W = W_new
        lam = (v - R * W) / v
        ref = lam0 + (step if k + 1 >= k_step else 0.0)
        cap = brake.step(control(ref, lam))
        if k + 1 >= k_step:
            ts.append((k + 1 - k_step) * period)
            lams.append(lam)
            ps.append(brake.p)
    return ts, lams, ps


def simulate_p_only(params: Params, K: float, observe: float = ZN_OBSERVE) -> tuple[list[float], list[float]]:
    """Slip samples (one per control period) of the P-only loop ``p0 + K·(λ_ref − λ)`` at gain ``K`` [Pa].

    Returns ``(t, lam)``: the control instants [s] after the reference step and the slip
    there (:func:`simulate_rig`).
    """
    from .control import slip_filter_alpha
    rig, tp = rig_from_params(params)
    p0 = operating_point(rig, tp)[3] / params.brakes.tug_torque_gain
    alpha = slip_filter_alpha(rig.dt * rig.substeps, params.control.slip_filter_tau)
    state = [None]

    def control(ref: float, lam: float) -> float:
        # the controller sees the slip through the same measurement filter as control.py
        state[0] = lam if state[0] is None else state[0] + alpha * (lam - state[0])
        return p0 + K * (ref - state[0])

    ts, lams, _ = simulate_rig(params, control, observe)
    return ts, lams


def _extrema(x: list[float]) -> list[int]:
    """Indices of the strict local extrema of ``x`` (alternating peaks and troughs)."""
    out = []
    for i in range(1, len(x) - 1):
        if (x[i] - x[i - 1]) * (x[i + 1] - x[i]) < 0.0:
            out.append(i)
    return out


def oscillation(ts: list[float], lams: list[float]) -> tuple[float, float]:
    """(growth ratio, period [s]) of the slip oscillation after the reference step.

    Half-cycle amplitudes |λ(extremum k+1) − λ(extremum k)|; the growth ratio is the
    largest of them in the second half of the window over the first one (the step
    response's first swing): below 1 the oscillation decays, at or above 1 it is
    sustained or grows (into a limit cycle once the brake's rate limit or the pressure
    bounds are reached; its amplitude then stays above the first swing, so the test stays
    monotone in the gain even where the limit cycle is irregular). 0 if there is no
    oscillation (fewer than four extrema). The period is twice the mean spacing of the
    extrema (NaN without oscillation).
    """
    idx = _extrema(lams)
    if len(idx) < 4:
        return 0.0, math.nan
    amps = [abs(lams[b] - lams[a]) for a, b in zip(idx, idx[1:])]
    n = len(lams)
    late = [a for a, i in zip(amps, idx[1:]) if i >= n // 2]
    first = amps[0]
    ratio = (max(late) / first if late else 0.0) if first > 0.0 else 0.0
    period = 2.0 * (ts[idx[-1]] - ts[idx[0]]) / (len(idx) - 1)
    return ratio, period


def _unstable(params: Params, K: float) -> tuple[bool, float]:
    r, T = oscillation(*simulate_p_only(params, K))
    return r >= 1.0, T


def run_ziegler_nichols(params: Params, reduced: bool = False) -> dict[str, Any]:
    """Run the experiment; the ZN PI (and PID) gains with how they were obtained.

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
    """
    tol = ZN_REL_TOL_REDUCED if reduced else ZN_REL_TOL
    # scan up from a gain that decays to the first gain that does not: the first loss of
    # stability (above it the nonlinear limit cycles need not be monotone in K)
    lo = ZN_K_LO
    unstable, _ = _unstable(params, lo)
    if unstable:
        raise RuntimeError(f"the P-only loop is already unstable at the lowest gain {lo:g} Pa")
    hi, T_hi = lo, math.nan
    while True:
        hi = lo * ZN_SCAN_FACTOR
        if hi > ZN_K_HI:
            raise RuntimeError(f"no sustained oscillation up to {ZN_K_HI:g} Pa")
        unstable, T_hi = _unstable(params, hi)
        if unstable:
            break
        lo = hi
    it = 0
    while hi / lo - 1.0 > tol:
        mid = math.sqrt(lo * hi)
        unstable, T = _unstable(params, mid)
        if unstable:
            hi, T_hi = mid, T
        else:
            lo = mid
        it += 1
    Ku = math.sqrt(lo * hi)
    Tu = T_hi
    kp = ZN_PI_KP * Ku
    ki = kp / (ZN_PI_TI * Tu)
    kp_pid = ZN_PID_KP * Ku
    rig, tp = rig_from_params(params)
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
        "iterations": it,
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
            "reference_step": ZN_STEP,
            "observe_s": ZN_OBSERVE,
            "physics_step_s": rig.dt,
            "slip_filter_tau_s": float(params.control.slip_filter_tau),
            "control_period_s": rig.dt * rig.substeps,
            "criterion": "growth ratio = 1: largest half-cycle amplitude in the 2nd half of the window / first swing",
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


def gains_toml(result: dict[str, Any]) -> str:
    """The TOML text of a :func:`run_ziegler_nichols` result (date-free, reproducible)."""
    lines = [
        "# Ziegler-Nichols gains of the tug's slip controller.",
        "# Generated by `aeotts tune` (aeotts_mj.tune.run_ziegler_nichols); do not edit by hand:",
        "# regenerate with `aeotts tune` (or aeotts_mj.tune.write_gains_file) after any change",
        "# to the tyre, brake, wheel or time-step parameters. Units: Pa per unit slip (kp),",
        "# Pa/s (ki), Pa*s (kd), s (period).",
        "",
        "[gains]",
    ]
    for key in ("method", "tune_version", "ultimate_gain", "ultimate_period_s", "kp", "ki",
                "kp_pid", "ki_pid", "kd_pid", "iterations", "rel_tol"):
        lines.append(f"{key} = {_toml_value(result[key])}")
    lines += ["", "[experiment]"]
    for key, val in result["experiment"].items():
        lines.append(f"{key} = {_toml_value(val)}")
    return "\n".join(lines) + "\n"


def write_gains_file(params: Params, path: str | Path = GAINS_FILE) -> dict[str, Any]:
    """Run the full experiment and write its result to ``path``; return the result."""
    result = run_ziegler_nichols(params)
    p = Path(path)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(gains_toml(result), encoding="utf-8")
    tmp.replace(p)
    from . import control
    control._load_gains_cached.cache_clear()     # a process that loaded the old file sees the new one
    return result


if __name__ == "__main__":  # python -m aeotts_mj.tune [--write]
    import json
    import sys

    from .params import preset

    res = write_gains_file(preset()) if "--write" in sys.argv else run_ziegler_nichols(preset())
    print(json.dumps(res, indent=2))
