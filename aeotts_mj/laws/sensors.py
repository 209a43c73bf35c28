"""Sensors: longitudinal accelerometers on the tug and the aircraft, wheel-speed sensors.

Each reading is the true value plus zero-mean white Gaussian noise, from a generator
seeded by the run's seed (its own stream, so changing the estimator or the controller
does not change the noise). The accelerometers report the mean acceleration over the
control period T (Δv/T: an ideal integrate-and-dump anti-aliasing filter); a sensor of
white noise density n (``SensorParams.accel_noise_density``, one-sided, m/s²/√Hz) then
reads with the standard deviation (:func:`accel_noise_std`)::

    σ_a = n/√(2T)          (the variance of a T-mean of white noise of PSD n²/2 per Hz, two-sided)

The wheel-speed sensors report the absolute spin rate at the sampling instant, with
``SensorParams.wheel_speed_noise_std``.
"""

from __future__ import annotations

import math

import numpy as np

from collections import deque

from aeotts_mj.core.params import SensingParams, SensorParams

__all__ = [
    "SENSOR_STREAM", "ONBOARD_STREAM", "LINK_STREAM", "accel_delay", "accel_noise_std", "Sensors", "OnboardSensors",
]

SENSOR_STREAM = 1
"""Sub-stream of the run seed used for sensor noise (``np.random.default_rng([seed, 1])``)."""

ONBOARD_STREAM = 2
"""Sub-stream of the onboard sensing model's extra sensors (brake transducers, deflections,
load cell): its own stream, so that switching the sensing model leaves the accelerometer
and wheel-speed noise of a seed as it was."""

LINK_STREAM = 3
"""Sub-stream of the data link's noise: its own, so that switching the link on leaves the
noise of every other sensor of a seed as it was and a run with the link differs from one
without only by what the link brings (measured with the shared stream: the link's draws
moved the brake transducers' noise, and that alone changed the peak NLG force of the
standard opt-fuzzy stop, seed 1, from 17.05 to 16.64 kN with the link unused)."""


def accel_delay(timestep: float) -> float:
    """Lag of the accelerometer's averaging window on MuJoCo's trajectory [s]: h/2.

    The reading Δv/T over a period of N physics steps of length h is, with MuJoCo's
    semi-implicit Euler (v_{j+1} = v_j + h·a(t_j)), the mean of the accelerations at the
    *starts* of the N steps, t_0 … t_{N−1}: a left Riemann sum, centred h/2 before the
    middle of the period. Δv/T is exact on the simulated trajectory, so it is not changed
    (a trapezoidal end correction with the two end accelerations brings in the stiff
    tyre and clamp modes' step-to-step chatter: measured ten times the force error); the
    estimator's measurement model is told the lag instead (estimator.py, (6)). A digital
    accelerometer that averages its internal samples does the same with its own sample
    period. A continuous-time plant (analytic.py) has no lag.

    Parameters
    ----------
    timestep : float
        Physics step h [s].
    """
    return 0.5 * timestep


def accel_noise_std(sp: SensorParams, period: float) -> float:
    """Standard deviation of an accelerometer's mean over ``period`` [m/s²]: n/√(2T).

    Parameters
    ----------
    sp : SensorParams
        The sensor parameters (noise density n [m/s²/√Hz]).
    period : float
        Averaging period T [s] (the control period).
    """
    return sp.accel_noise_density / math.sqrt(2.0 * period)


class Sensors:
    """The tug's sensors for a run of control period ``period`` [s] and ``seed``.

    Parameters
    ----------
    sp : SensorParams
        The sensor parameters.
    seed : int
        The run's seed; the noise uses its sub-stream :data:`SENSOR_STREAM`.
    period : float
        Control period [s], the accelerometers' averaging time.
    """

    def __init__(self, sp: SensorParams, seed: int, period: float):
        self.sp = sp
        self.sa = accel_noise_std(sp, period)
        self.sw = sp.wheel_speed_noise_std
        self.rng = np.random.default_rng([seed, SENSOR_STREAM])

    def measure(self, a_tug: float, a_aircraft: float, omegas: tuple[float, float, float]):
        """Noisy (a1, a2) [m/s²] and the three wheel spin rates [rad/s] (tug front, rear, main).

        Parameters
        ----------
        a_tug, a_aircraft : float
            True mean accelerations of the tug and the aircraft over the period [m/s²].
        omegas : tuple of three float
            True wheel spin rates (tug front, tug rear, main) [rad/s].

        Returns
        -------
        tuple
            ``(a1, a2, (ω_front, ω_rear, ω_main))`` with noise added.
        """
        # one draw of five standard normals: the same numbers, in the same order, as two
        # draws of two and three (numpy's Generator consumes its stream element by element)
        z1, z2, z3, z4, z5 = self.rng.standard_normal(5).tolist()
        sa, sw = self.sa, self.sw
        return (a_tug + z1 * sa, a_aircraft + z2 * sa,
                (omegas[0] + z3 * sw, omegas[1] + z4 * sw, omegas[2] + z5 * sw))


class OnboardSensors:
    """The sensors the ``onboard`` sensing model adds (``SensingParams``; docs/sensing.md).

    * **Brake pressure transducers** on the tug's two brake circuits: the circuit's pressure
      (which lags the command by the hydraulics' own dynamics, ``brakes.HydraulicBrake``)
      plus white noise σ_p; the brake torque the tug knows is the torque gain times the
      sensed pressure (the brake's torque/pressure law, ``BrakeParams.tug_torque_gain``), so
      its noise is gain·σ_p.
    * **Data link** (optional, off by default): the aircraft's main-wheel spin rate, as it
      was ``round(link_latency / T)`` control periods ago, plus white noise (its own
      noise stream, :data:`LINK_STREAM`).

    Parameters
    ----------
    sp : SensingParams
        The sensing model's parameters.
    torque_gain : float
        The tug brakes' torque per pressure [N·m/Pa].
    seed : int
        The run's seed; the noise uses its sub-streams :data:`ONBOARD_STREAM` (the tug's
        sensors) and :data:`LINK_STREAM` (the link).
    period : float
        Control period T [s].
    """

    def __init__(self, sp: SensingParams, torque_gain: float, seed: int, period: float):
        self.sp = sp
        self.gain = float(torque_gain)
        self.rng = np.random.default_rng([seed, ONBOARD_STREAM])
        self.delay = int(round(sp.link_latency / period)) if sp.data_link else 0
        self._link_rng = np.random.default_rng([seed, LINK_STREAM])
        self._link: deque[float] = deque()

    def brakes(self, p_front: float, p_rear: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Sensed brake pressures [Pa] and the torques derived from them [N·m].

        Parameters
        ----------
        p_front, p_rear : float
            The circuits' true pressures [Pa].

        Returns
        -------
        tuple
            ``((p_front, p_rear), (T_front, T_rear))`` as sensed.
        """
        n = self.rng.normal(0.0, 1.0, 2) * self.sp.brake_pressure_noise_std
        pf, pr = float(p_front + n[0]), float(p_rear + n[1])
        return (pf, pr), (self.gain * pf, self.gain * pr)

    def deflections(self, loads: tuple[float, float], stiffness: tuple[float, float]) -> tuple[float, float] | None:
        """The tug tyres' radial deflections [m] as the axle sensors read them, None without them.

        The tyre is a linear radial spring (Table 1's k1, k2), so a deflection is its load
        over the stiffness; the reading adds white noise σ_d.

        Parameters
        ----------
        loads : (float, float)
            The front and rear tyres' true normal loads [N].
        stiffness : (float, float)
            Their radial stiffnesses [N/m].
        """
        if not self.sp.axle_deflection:
            return None
        n = self.rng.normal(0.0, 1.0, 2) * self.sp.deflection_noise_std
        return (float(loads[0] / stiffness[0] + n[0]), float(loads[1] / stiffness[1] + n[1]))

    def clamp_force(self, force: float) -> float | None:
        """The clamp load cell's reading of the towing force [N], None without one.

        Parameters
        ----------
        force : float
            The true towing force on the nose wheel [N].
        """
        if not self.sp.clamp_load_cell:
            return None
        return float(force + self.rng.normal() * self.sp.load_cell_noise_std)

    def main_wheel(self, omega_true: float) -> float:
        """The main wheel's spin rate [rad/s] as the data link delivers it, NaN without a link.

        Parameters
        ----------
        omega_true : float
            The main wheel's true spin rate now [rad/s].
        """
        if not self.sp.data_link:
            return math.nan
        buf = self._link
        buf.append(float(omega_true))
        # the link delivers the reading of `delay` periods ago (the first one until then)
        value = buf[0]
        if len(buf) > self.delay:
            buf.popleft()
        return value + float(self._link_rng.normal()) * self.sp.link_speed_noise_std

