"""Brake actuation: the tug's hydraulic brakes and the aircraft pilot's anti-skid braking.

Both produce inputs that ``plant.Plant`` applies every physics step:

* :class:`HydraulicBrake` (one per tug axle): pressure command → rate-limited
  first-order lag → torque capacity ``T_cap = G_T·p`` of a friction brake, which the
  plant applies stick-consistently.

      τ_h·ṗ = p_cmd − p,   |ṗ| ≤ ṗ_max,   0 ≤ p_cmd ≤ p_max

  integrated exactly over one control period (the lag is linear; the rate limit then
  clips the step).

* :class:`AntiSkid` (aircraft main wheel): the pilot's command is modelled as an
  ideal slip servo. The braking force demand ramps linearly from 0 at brake onset to
  the peak adhesion of the main tyre on the current surface over
  ``aircraft_ramp_time`` (paper §4: "the aircraft achieves optimal braking force
  after 1 s"), converted to a target slip by the inverse tyre model, and then held at
  the slip of peak friction λ*(v); the plant applies, each physics step, the brake
  torque that puts the wheel at that slip, clipped to [0, T_max]. A real anti-skid
  loop modulates pressure around the same target; the paper gives none of its
  dynamics, so the ideal servo is the documented choice (docs/decisions.md, decision 14).
"""

from __future__ import annotations

import math

from aeotts_mj.laws import tire
from aeotts_mj.core.params import BrakeParams

__all__ = [
    "HydraulicBrake", "AntiSkid",
]


class HydraulicBrake:
    """One tug brake circuit. State: the brake pressure ``p`` [Pa].

    The pressure follows the command as a first-order lag of time constant
    ``bp.tug_time_constant``, rate-limited to ``bp.tug_pressure_rate_max``.

    Parameters
    ----------
    bp : BrakeParams
        The brake parameters.
    period : float
        Control period, the length of one :meth:`step` [s].
    """

    def __init__(self, bp: BrakeParams, period: float):
        self.bp = bp
        self.period = period
        self.decay = math.exp(-period / bp.tug_time_constant)
        self.p = 0.0

    def step(self, p_cmd: float) -> float:
        """Advance one control period under the command ``p_cmd`` [Pa]; return T_cap [N·m].

        Parameters
        ----------
        p_cmd : float
            Commanded brake pressure [Pa], clipped to [0, ``tug_pressure_max``];
            non-finite raises :class:`FloatingPointError`.
        """
        bp = self.bp
        if not math.isfinite(p_cmd):
            raise FloatingPointError("non-finite brake pressure command")
        p_cmd = min(max(p_cmd, 0.0), bp.tug_pressure_max)
        target = p_cmd + (self.p - p_cmd) * self.decay
        dp_max = bp.tug_pressure_rate_max * self.period
        self.p += min(max(target - self.p, -dp_max), dp_max)
        return self.torque

    @property
    def torque(self) -> float:
        """Torque capacity of the brake at the current pressure [N·m]."""
        return self.bp.tug_torque_gain * self.p


class AntiSkid:
    """The aircraft's braking command as a target slip of the main wheel.

    The pilot's demand ramps the braking force linearly to the peak available
    adhesion over ``aircraft_ramp_time``: F_ref = r(t)·μ*(v)·F_N3 with
    r(t) = min(1, t/T_ramp), and the target slip is the slip at which the main tyre's
    steady-state force equals F_ref (``tire.inverse_slip``, stable branch); after the
    ramp it is the slip of peak friction λ*(v).

    Parameters
    ----------
    bp : BrakeParams
        The brake parameters (``aircraft_ramp_time``).
    main_tire : TireParams
        The main-gear tyre.
    """

    def __init__(self, bp: BrakeParams, main_tire):
        self.bp = bp
        self.tire = main_tire

    def target_slip(self, t_since_onset: float, v: float, F_n: float, scale: float) -> float:
        """The target slip λ_ref [-] of the main wheel (0 before onset or without load).

        Parameters
        ----------
        t_since_onset : float
            Time since brake onset [s].
        v : float
            Aircraft speed [m/s].
        F_n : float
            Normal load of the main wheel [N].
        scale : float
            Surface friction scale of the wheel [-] (1 on a dry runway).
        """
        if t_since_onset < 0.0 or F_n <= 0.0:
            return 0.0
        ramp = min(1.0, t_since_onset / self.bp.aircraft_ramp_time)
        lam_peak, mu_peak = tire.peak(v, self.tire, scale)
        if ramp >= 1.0:
            return float(lam_peak)
        lam, _ = tire.inverse_slip(ramp * float(mu_peak) * F_n, F_n, v, self.tire, scale)
        return float(lam)
