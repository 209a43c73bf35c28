"""The MuJoCo engine as a :class:`.physics.Physics`: the MJCF model, its plant and its callbacks.

A control period is ``sim.control_substeps`` MuJoCo steps, each followed by
``plant.commit()`` (the tyres' bristle states), as the plant's ``stepper`` takes them
(the compiled plant's C callback: one ``mj_step(m, d, nstep=N)``, the commits inside
it, no Python between the steps); then the state is checked (MuJoCo's
bad-acceleration warning, a NaN, a wheel off the runway heightfield) and one
``mj_forward`` puts the plant's forces at the state reached, so that the recorded forces
and positions belong to the same instant (the callbacks are pure: this changes nothing
for the next step). The plant's force laws are :mod:`.plant`'s; the callbacks are
installed by :mod:`.callbacks` for the run (:meth:`MujocoPhysics.stepping`).
"""

from __future__ import annotations

import contextlib
import math
from typing import Any, Iterator

import mujoco
import numpy as np

from aeotts_mj.core.params import G, Params, longitudinal_masses
from aeotts_mj.engines import callbacks, model as model_mod
from aeotts_mj.engines.plant import Plant

__all__ = ["MujocoPhysics"]


class MujocoPhysics:
    """One compiled model's towing train, a control period at a time (:class:`.physics.Physics`).

    Parameters
    ----------
    params : Params
        The parameter set the model was built from.
    am : model.AeottsModel
        The compiled model.
    d : mujoco.MjData
        Its data, at the start state.
    plant : plant.Plant
        The model's plant (tyre, PUHS and brake forces).
    owner : object
        The simulation the callbacks belong to (named in a :class:`callbacks.CallbackConflict`).
    """

    def __init__(self, params: Params, am, d: mujoco.MjData, plant: Plant, owner: object):
        self.params = params
        self.am, self.m, self.d, self.plant = am, am.mj, d, plant
        self.owner = owner
        sp = params.sim
        self.N = sp.control_substeps
        self.period = sp.timestep * sp.control_substeps
        h = am.handles
        self._i_tx, self._i_ax = h.dof["tug_x"], h.dof["aircraft_x"]
        self._badqacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]   # a live view of the counter
        self._ten = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_TENDON, n) for n in model_mod.TENDONS]
        self._wheel_bodies = tuple(cfg["body"] for cfg in plant.wheel_cfg)
        # the recorder's column names, formatted once
        self._qpos_keys = [(f"qpos_{j}", h.qpos[j]) for j in model_mod.JOINTS]
        self._wheel_keys = [(cfg["R"],) + tuple(f"{name}_{s}" for s in (
            "slip", "normal_load_N", "braking_force_N", "brake_torque_Nm", "omega_radps", "bristle_m"))
            for name, cfg in zip(model_mod.WHEELS, plant.wheel_cfg)]

    @contextlib.contextmanager
    def stepping(self) -> Iterator[None]:
        """The plant's callbacks installed; on entry the plant's forces at the initial state."""
        passive, control, self._steps = self.plant.stepper(self.d)
        with callbacks.installed(self.owner, passive, control):
            mujoco.mj_forward(self.m, self.d)   # the plant's forces at the initial state, for row 0
            yield

    def set_inputs(self, tug_caps, scales, main_slip: float, main_cap: float) -> None:
        """Brake capacities [N·m], surface scales [-] and the main wheel's servo slip, held.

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
        self.plant.set_inputs((tug_caps[0], tug_caps[1], main_cap), scales, (-1.0, -1.0, main_slip))

    def advance(self) -> str:
        """``sim.control_substeps`` MuJoCo steps; ``""`` or why they failed."""
        m, d, pl = self.m, self.d, self.plant
        try:
            total = self._steps(m, d, self.N)   # the sum of qpos and qvel
        except Exception as exc:  # an exception inside a callback propagates out of mj_step
            return f"{type(exc).__name__}: {exc}"
        bad = self._badqacc.number
        # a NaN or inf anywhere in the state makes the sum non-finite
        if bad or not math.isfinite(total):
            return "MuJoCo reported bad accelerations (divergence)" if bad else "NaN in the state"
        if pl.off_runway:
            return "a wheel left the runway heightfield (runway too short for this run)"
        mujoco.mj_forward(m, d)
        return ""

    @property
    def time(self) -> float:
        """MuJoCo's clock [s] (a sum of steps)."""
        return self.d.time

    def speeds(self) -> tuple[float, float]:
        """Tug and aircraft speeds [m/s]."""
        qvel = self.d.qvel
        return float(qvel[self._i_tx]), float(qvel[self._i_ax])

    def wheel_spins(self) -> tuple[float, float, float]:
        """Absolute wheel spin rates after the last step [rad/s]."""
        return self.plant.wheels_omega()

    def normal_loads(self) -> tuple[float, float, float]:
        """Tyre normal loads [N] at the current state."""
        return tuple(w.F_n for w in self.plant.wheels)

    def wheel_x(self) -> tuple[float, float, float]:
        """World x of the three wheel bodies' centres [m] (``d.xpos``, after the last ``mj_forward``)."""
        xpos = self.d.xpos
        b = self._wheel_bodies
        return float(xpos[b[0], 0]), float(xpos[b[1], 0]), float(xpos[b[2], 0])

    def antiskid_load(self) -> float:
        """The main tyre's normal load [N]."""
        return self.plant.wheels[2].F_n

    def clamp_force(self) -> float:
        """The towing force on the nose wheel [N] (``plant.Ft``)."""
        return float(self.plant.Ft)

    def record(self, columns: dict[str, np.ndarray], k: int) -> None:
        """Row ``k`` of the engine's columns (:meth:`.physics.Physics.record`).

        Parameters
        ----------
        columns : dict of str to ndarray
            The result's columns by name.
        k : int
            The row to write (0: the initial state).
        """
        d, pl, h = self.d, self.plant, self.am.handles
        qpos, qvel = d.qpos, d.qvel
        c = columns
        c["time_s"][k] = d.time
        c["ft_N"][k] = pl.Ft
        c["fgf_N"][k] = pl.F_GF
        c["puhs_front_N"][k], c["puhs_rear_N"][k], c["puhs_base_N"][k] = pl.contact
        c["tug_speed_mps"][k] = qvel[h.dof["tug_x"]]
        c["aircraft_speed_mps"][k] = qvel[h.dof["aircraft_x"]]
        c["tug_x_m"][k] = qpos[h.qpos["tug_x"]]
        c["aircraft_x_m"][k] = qpos[h.qpos["aircraft_x"]]
        c["tug_z_m"][k] = qpos[h.qpos["tug_z"]]
        c["tug_pitch_rad"][k] = qpos[h.qpos["tug_pitch"]]
        c["aircraft_z_m"][k] = qpos[h.qpos["aircraft_z"]]
        c["aircraft_pitch_rad"][k] = qpos[h.qpos["aircraft_pitch"]]
        c["nlg_strut_m"][k] = d.ten_length[self._ten[0]]
        c["mlg_strut_m"][k] = d.ten_length[self._ten[1]]
        q = qpos.tolist()               # plain floats: one conversion, not one numpy scalar per column
        for key, i in self._qpos_keys:
            c[key][k] = q[i]
        v_eps = self.params.tug_tire.v_eps
        for (R, ks, kn, kf, kb, ko, kz), (v, om, F_n, F_x, tau_b, z) in zip(self._wheel_keys, pl.wheel_rows()):
            c[ks][k] = (v - om * R) / v if v > v_eps else 0.0
            c[kn][k] = F_n
            c[kf][k] = -F_x
            c[kb][k] = -tau_b
            c[ko][k] = om
            c[kz][k] = z

    def meta(self, periods: int) -> dict[str, Any]:
        """Time step, control period, the aircraft's weight, the NLG limit and the steps taken.

        Parameters
        ----------
        periods : int
            Number of control periods the run completed (``sim.control_substeps`` physics
            steps each).

        Returns
        -------
        dict
            ``timestep_s``, ``control_period_s``, ``aircraft_weight_N``,
            ``nlg_operator_limit_N``, ``physics_steps``.
        """
        sp = self.params.sim
        return {"timestep_s": sp.timestep, "control_period_s": self.period,
                "aircraft_weight_N": longitudinal_masses(self.params)[1] * G,
                "nlg_operator_limit_N": self.params.aircraft.nlg_operator_limit,
                "physics_steps": periods * self.N}
