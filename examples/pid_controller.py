"""A user's follow-up braking controller, written only against ``aeotts_mj.control.interface``.

Run it with::

    aeotts run --controller examples/pid_controller.py:TowingForcePID --duration 3

The tug brakes with the force the aircraft's deceleration asks of it, the paper's
feed-forward F_ff = m1·F̂3/m2 (equal decelerations leave no towing force), plus a PID on
the estimated towing force F̂t that removes what the feed-forward misses:

    F = max(0, F_ff + k_p·F̂t + k_i·∫F̂t dt + k_d·dF̂t/dt)

split between the axles in proportion to their normal loads (the oracle's, when the run
gives them; else half each), and turned into the pressure that makes the brake's torque
hold that tyre force, p = F_i·R1/G_T (no slip loop: a wheel far from lock brakes with the
torque its brake applies, less the small spin-down torque of its inertia).
"""

from __future__ import annotations

import math

from aeotts_mj.control.interface import Command, Controller, Measurements, longitudinal_masses


class TowingForcePID(Controller):
    """Feed-forward m1·F̂3/m2 plus a PID on the estimated towing force, as holding pressures.

    Parameters
    ----------
    params : aeotts_mj.core.params.Params
        The run's parameters: masses, tug wheel radius R1 [m], brake gain G_T [N·m/Pa] and
        pressure limit [Pa].
    period_s : float
        Control period [s].
    """

    name = "towing-force-pid"

    K_P = 0.0
    """Proportional gain on F̂t [-]: 0, since lagged by the brakes (50 ms) it stiffens the
    clamp's 2 Hz mode instead of damping it."""
    K_I = 3.0
    """Integral gain [1/s]: removes a constant tug-force error in (m1 + m2)/(m2·k_i) ≈ 0.4 s."""
    K_D = 0.15
    """Rate gain [s]: the damper of the clamp mode (braking harder while the NLG is stretched)."""
    RATE_TAU = 0.02
    """Time constant of the filter on the rate of F̂t [s] (the estimate is noisy at 100 Hz)."""
    INTEGRAL_LIMIT = 3.0e4
    """Clamp of the integral term [N]: about a third of the largest demand (anti-windup)."""

    def __init__(self, params, period_s: float):
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"the control period must be positive, got {period_s!r} s")
        self.m1, self.m2 = longitudinal_masses(params)
        self.T = float(period_s)
        self.p_per_N = params.tug.wheel_radius / params.brakes.tug_torque_gain   # [Pa/N]
        self.p_max = float(params.brakes.tug_pressure_max)
        self.alpha = 1.0 - math.exp(-self.T / self.RATE_TAU)
        self.integral = 0.0     # ∫k_i·F̂t dt [N]
        self.rate = 0.0         # filtered dF̂t/dt [N/s]
        self.prev = None        # last F̂t [N]

    def step(self, m: Measurements) -> Command:
        """Pressures (front, rear) [Pa] for this period; 0 before the pilot brakes."""
        est = m.estimate
        if est is None or m.t < m.t_onset:
            self.integral, self.rate, self.prev = 0.0, 0.0, None
            return Command(0.0, 0.0)
        ft = est.Ft
        if self.prev is not None:
            self.rate += self.alpha * ((ft - self.prev) / self.T - self.rate)
        self.prev = ft
        self.integral = min(max(self.integral + self.K_I * ft * self.T, -self.INTEGRAL_LIMIT),
                            self.INTEGRAL_LIMIT)
        feed_forward = self.m1 * est.F3 / self.m2
        force = max(0.0, feed_forward + self.K_P * ft + self.integral + self.K_D * self.rate)
        if m.oracle is not None:
            n1, n2 = m.oracle.normal_loads_N[0], m.oracle.normal_loads_N[1]
            share = n1 / (n1 + n2) if n1 + n2 > 0.0 else 0.5
        else:
            share = 0.5
        f1, f2 = share * force, (1.0 - share) * force
        p1 = min(f1 * self.p_per_N, self.p_max)
        p2 = min(f2 * self.p_per_N, self.p_max)
        return Command(p1, p2, {"required_force_N": force, "feed_forward_N": feed_forward})
