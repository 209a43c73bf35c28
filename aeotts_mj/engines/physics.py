"""What the control-period loop needs of an engine: held inputs, one period, named readouts.

Both engines implement :class:`Physics`: the MuJoCo model (:mod:`.mujoco_physics`) and
the analytic equations of motion (:class:`.analytic.AnalyticPhysics`). The loop
(:mod:`aeotts_mj.loop.period`) senses, estimates, controls and actuates through it, so it
is written once for both, in the spirit of dm_control's ``Physics`` (a simulation with
named readouts): the loop never sees a MuJoCo ``MjData`` or an ODE state vector.

Per control period the loop calls :meth:`Physics.set_inputs`, then
:meth:`Physics.advance`, then reads :attr:`Physics.time`, :meth:`Physics.speeds`,
:meth:`Physics.wheel_spins`, :meth:`Physics.normal_loads`, :meth:`Physics.wheel_x` and records the row with
:meth:`Physics.record`. Wheels are in :data:`aeotts_mj.core.names.WHEELS` order (tug front,
tug rear, main).

This module imports nothing of MuJoCo (the analytic engine implements it).
"""

from __future__ import annotations

from typing import Any, ContextManager, Protocol, Sequence

import numpy as np

__all__ = ["Physics"]


class Physics(Protocol):
    """One engine's towing train, stepped one control period at a time.

    Attributes
    ----------
    period : float
        The control period [s]: what :meth:`advance` integrates over.
    """

    period: float

    def stepping(self) -> ContextManager[None]:
        """The context in which the engine may step (MuJoCo: its callbacks installed).

        On entry the readouts are those of the initial state (row 0 of the result).
        """

    def set_inputs(self, tug_caps: Sequence[float], scales: Sequence[float], main_slip: float,
                   main_cap: float) -> None:
        """The inputs held over the next control period (zero-order hold).

        Parameters
        ----------
        tug_caps : (float, float)
            Torque capacities of the tug's front and rear friction brakes [N·m] (>= 0).
        scales : (float, float, float)
            Surface friction scales of the three wheels [-] (1 dry).
        main_slip : float
            Target slip of the main wheel's anti-skid servo [-], or a negative number for
            a friction brake of capacity ``main_cap``.
        main_cap : float
            The main wheel's largest braking torque (servo) or its friction-brake capacity [N·m].
        """

    def advance(self) -> str:
        """Integrate one control period with the inputs held.

        Returns
        -------
        str
            ``""``, or why the engine failed (divergence, a wheel off the runway): the
            readouts then describe the state it reached, and the loop stops.
        """

    @property
    def time(self) -> float:
        """The simulated time [s]."""

    def speeds(self) -> tuple[float, float]:
        """Longitudinal speeds of the tug and of the aircraft [m/s]."""

    def wheel_spins(self) -> Sequence[float]:
        """The three wheels' absolute spin rates [rad/s] (what the wheel-speed sensors measure)."""

    def normal_loads(self) -> tuple[float, float, float]:
        """The three tyres' normal loads [N] (the controllers' oracle and the estimator's input)."""

    def wheel_x(self) -> tuple[float, float, float]:
        """World x of the three wheel centres [m], the runway's frame (the heightfield's x):
        where each tyre's contact point lies along the runway (the centre projected down),
        for the friction patches (:mod:`aeotts_mj.laws.surface`)."""

    def antiskid_load(self) -> float:
        """The main tyre's normal load [N] on which the anti-skid sets its target slip."""

    def clamp_force(self) -> float:
        """The towing force on the nose wheel, world-horizontal, > 0 when the tug pulls [N]
        (the ``ft_N`` column; what a clamp load cell reads)."""

    def record(self, columns: dict[str, np.ndarray], k: int) -> None:
        """Write the engine's signals of the current state into row ``k`` of ``columns``.

        Every :data:`aeotts_mj.core.result.COLUMNS` entry the engine has, except what the
        loop owns: the measured accelerations and spins, the estimate, the tug brake
        pressures, the required force and the target slips.

        Parameters
        ----------
        columns : dict of str to ndarray
            The result's columns by name, each one row per control period plus row 0.
        k : int
            The row to write (0: the initial state).
        """

    def meta(self, periods: int) -> dict[str, Any]:
        """The engine's entries of ``Result.meta`` after ``periods`` control periods.

        Parameters
        ----------
        periods : int
            Number of control periods the run completed.

        Returns
        -------
        dict
            JSON-ready entries, keys with unit suffixes.
        """
