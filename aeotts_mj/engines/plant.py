"""The custom force laws applied to the MuJoCo model every physics step.

MuJoCo integrates the multibody dynamics; this module supplies the forces that are
not MuJoCo's own (tyre-road and PUHS-nose-tyre), through the passive callback, and
the brake torques, through the control callback (see ``callbacks.py``):

* **Tyre, vertical**: a compression-only spring-damper between the wheel centre and
  the runway under it, ``F_n = max(0, k·(r0 − d) − c·ḋ)`` with ``d`` the height of the
  wheel centre above the road (read from the heightfield as MuJoCo holds it) and
  ``r0`` the free radius (model.statics). This is the paper's k1, c1 / k2, c2 / k4, c4
  in N/m and N·s/m, exactly (a MuJoCo contact would not give that, docs/stack.md). With
  ``RunwayParams.rough_under`` = ``tug`` or ``aircraft`` only that vehicle's wheels read
  the heightfield; the other's roll on the level runway z = 0 (a diagnostic).
* **Tyre, longitudinal**: the average-lumped LuGre model (``tire.py``). With the
  bristle deflection z frozen over a step, ``μ = (σ0 − σ1·β)·z + (σ1 + σ2)·v_r`` where
  ``β = σ0·|v_r|/g(v_r) + κ·|ω·R|``. The stiff part is the damping-like term
  ``(σ1+σ2)·F_n·v_r`` acting on a light wheel; it is treated implicitly by a local
  solve of the wheel's spin equation together with the brake (below), so the step is
  stable at any speed down to standstill. The longitudinal force acts at the rolling
  radius R below the wheel centre, so the wheel feels exactly ``J·ω̇ = −R·F_x + τ_b``.
* **Brake**: a friction brake of torque capacity ``T_cap`` (from the hydraulics or the
  aircraft's anti-skid) applied stick-consistently: the torque that would stop the
  wheel's rotation relative to its carrier within this step, clipped to ±T_cap
  (docs/stack.md: a naive −T·sign(ω) never locks and chatters). Local implicit solve, with
  W the wheel's spin rate relative to its carrier, P the carrier's pitch rate:

      J·(W' − W)/dt = −R·F_n·(A + D·(R·(W' + P) − v')) + τ_b,   A = (σ0 − σ1·β)·z,  D = σ1 + σ2

  with v' = v + a·dt the wheel centre's speed at the end of the step (a from the last
  computed accelerations), so that force, spin and speed belong to the same instant.

  Stuck if |τ_s| ≤ T_cap with τ_s the torque giving W' = 0; else τ_b = ±T_cap and
  W' follows from the linear equation. The force applied is F_x(W'). The aircraft's
  anti-skid (``brakes.AntiSkid``) uses the same solve with the target W' = W* that puts
  the wheel at its target slip, the torque clipped to [−T_max, 0].
* **PUHS**: ``puhs.clamp_forces`` on the nose wheel centre relative to its seat, as a
  pure force at the wheel centre, its reaction on the tug.

On the aircraft the gears ride on the longitudinal carrier (paper §2.1 neglects the
effect of pitch on the longitudinal displacements; ``mjcf/aircraft.xml``): the
longitudinal forces of the main tyre and of the PUHS are applied to the fuselage body
at their points of application, so they move the carrier and pitch the fuselage
(the load transfer of a rigid airframe); their vertical parts act on the unsprung
masses; the main tyre's spin torque −R·F_x acts on the main wheel.

The bristle states are advanced with the exact exponential update of the LuGre kernel
(``laws/lugre.py``) in :meth:`Plant.commit`, once per physics step, after ``mj_step``:
the callbacks themselves are pure functions of the MuJoCo state, so an extra
``mj_forward`` (for a readout) changes nothing.

:class:`Plant` is the pure-Python reference; ``Plant(am)`` gives a :class:`CompiledPlant`
(the same equations compiled with numba, ``plant_jit.py``) unless ``AEOTTS_KERNEL=python``
or numba is unavailable (then one line on stderr says so). A run installs and steps what
:meth:`Plant.stepper` gives: for the compiled plant, a C function MuJoCo calls with no
Python frame (``plant_jit.native``), which makes the commit itself when it first sees a
new ``mjData.time``, so that one ``mj_step(m, d, nstep=N)`` takes a control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from aeotts_mj.engines import callbacks, plant_jit
from aeotts_mj.laws import puhs as puhs_law
from aeotts_mj.laws.lugre import bristle_beta, bristle_update, stribeck_g
from aeotts_mj.engines.model import AeottsModel, ModelError
from aeotts_mj.core.names import WHEELS
from aeotts_mj.laws.statics import rigid_start

__all__ = ["OffRunway", "NoEquilibrium", "WheelState", "Plant", "CompiledPlant"]

class OffRunway(ModelError):
    """A wheel stands off the heightfield at the start: the runway does not cover the
    train (a bad input, exit 2; a wheel that leaves it during the run is a failed
    simulation instead, :class:`aeotts_mj.core.errors.SimulationFailed`)."""


class NoEquilibrium(ModelError):
    """The static equilibrium on the runway under the wheels was not found (a wheel or a
    PUHS contact unloaded at rest: the runway or the parameters are out of range)."""


EQUILIBRIUM_JOINTS = ("aircraft_x", "tug_z", "tug_pitch", "aircraft_z", "aircraft_pitch", "nlg_z", "mlg_z")
"""The coordinates :meth:`Plant.start_on_road` solves for: the six vertical ones and the
aircraft's longitudinal position relative to the tug (the clamp's horizontal balance);
the tug's x and the wheel spins are held."""
EQUILIBRIUM_FD_STEP = 1e-7
"""Largest finite-difference step of the equilibrium's Newton Jacobian [m or rad]: the
forces are piecewise linear in these coordinates (springs; the rigid rotations add
curvature of order angle², 1e-5 relative), so a step well inside the smallest static
deflection of a compression-only spring gives the exact slope. The step used is the
smaller of this and :data:`EQUILIBRIUM_FD_FRACTION` of that deflection (0.2 mm at the
baffles with Table 1's clamp: 1e-7 m)."""
EQUILIBRIUM_FD_FRACTION = 1e-2
"""The finite-difference step's largest share of the smallest static tyre or PUHS deflection."""
EQUILIBRIUM_TOL = 1e-10
"""Newton stops when the largest update is below this [m or rad] (1e-10 m of a 5e6 N/m
tyre spring is 5e-4 N), or below 1e-3 of the finite-difference step if that is smaller."""
EQUILIBRIUM_MAX_ITER = 40
"""Newton iterations before :class:`NoEquilibrium` (3-4 are needed with Table 1's values:
the forces are piecewise linear)."""
EQUILIBRIUM_BACKTRACK = 30
"""Halvings of a Newton step at most while it does not reduce the largest residual."""
EQUILIBRIUM_RATE_SHIFT = 1e-3
"""Train displacement [m] of the central difference that gives the equilibrium's rate of
change along the runway (the start's vertical velocities): well inside one 0.05 m
heightfield cell, where the road under each wheel is linear."""


@dataclass(slots=True)
class WheelState:
    """Per-wheel signals of the last physics step (plain floats for the hot path).

    Attributes
    ----------
    z : float
        Bristle deflection [m].
    z_next : float
        Bristle deflection after this step [m] (committed by :meth:`Plant.commit`).
    F_n : float
        Normal load [N].
    F_x : float
        Longitudinal force on the tyre along +x [N] (braking: < 0).
    v_r : float
        Slip velocity ω'·R − v' the force acts on (end of the step) [m/s].
    v : float
        Wheel-centre speed at the state the callback saw [m/s].
    omega : float
        Absolute spin rate at that state [rad/s].
    tau_b : float
        Brake torque applied [N·m].
    T_cap : float
        Brake torque capacity [N·m] (input, held over a control period).
    scale : float
        Surface friction scale [-] (input, the wet film), held over a control period.
    servo_slip : float
        Target slip of an anti-skid servo brake [-] (input); < 0: a friction brake.
    """

    z: float = 0.0          # bristle deflection [m]
    z_next: float = 0.0     # after this step (committed by Plant.commit)
    F_n: float = 0.0        # normal load [N]
    F_x: float = 0.0        # longitudinal force on the tyre, +x [N] (braking: < 0)
    v_r: float = 0.0        # slip velocity ω'·R − v' the force acts on (end of the step) [m/s]
    v: float = 0.0          # wheel centre speed at the state the callback saw [m/s]
    omega: float = 0.0      # absolute spin rate at that state [rad/s]
    tau_b: float = 0.0      # brake torque applied [N·m]
    T_cap: float = 0.0      # brake torque capacity [N·m] (input, held over a control period)
    scale: float = 1.0      # surface friction scale (input, wet film), held over a control period
    servo_slip: float = -1.0  # target slip of an anti-skid servo brake (input); < 0: friction brake


class Plant:
    """Force laws and their state for one compiled model (one simulation).

    ``Plant(am)`` returns a :class:`CompiledPlant` (the same laws compiled with numba,
    ``plant_jit.py``) unless ``kernel="python"``, ``$AEOTTS_KERNEL=python``, or the
    compiled code is unavailable (:func:`plant_jit.choice`); ``kernel`` names the one
    that runs. This class's :meth:`passive` is the pure-Python reference.

    Parameters
    ----------
    am : AeottsModel
        The compiled model (its MuJoCo model, handles, statics, runway and parameters).
    kernel : {'python', 'compiled'}, optional
        Which implementation to run (default: ``$AEOTTS_KERNEL``, else the compiled one
        where numba is available).
    """

    kernel = "python"
    native = False
    """True when MuJoCo calls this plant's passive forces as a C function (``CompiledPlant``
    bound to a run's data with ``plant_jit.native`` available), with no Python frame a step."""

    def __new__(cls, am: AeottsModel, kernel: str | None = None):
        if cls is Plant and plant_jit.choice(kernel) == "compiled":
            cls = CompiledPlant
        return super().__new__(cls)

    def __init__(self, am: AeottsModel, kernel: str | None = None):
        self.am = am
        p = am.params
        h = am.handles
        m = am.mj
        st = am.statics
        self.dt = float(m.opt.timestep)
        self.x0, self.inv_dx, self.road = am.road_arrays()
        self.n_road = len(self.road)
        self.road_slope = [(self.road[i + 1] - self.road[i]) * self.inv_dx for i in range(self.n_road - 1)]
        self.road_slope.append(self.road_slope[-1])
        # the road each wheel (WHEELS order) reads: the heightfield, or the level z = 0
        # for the vehicle that RunwayParams.rough_under takes off the profile
        rough, level = (self.road, self.road_slope), ([0.0] * self.n_road, [0.0] * self.n_road)
        under = p.runway.rough_under
        self.wheel_roads = [rough if under == "both" or (under == "tug") == (name != "main") else level
                            for name in WHEELS]
        self.off_runway = False
        t, g = p.tug, p.gear
        # Per wheel: body, hinge dof, carrier root body and its dofs (x, z, pitch), slide dof.
        self.wheel_cfg = []
        for name, tire, carrier, R, J, r0, k, c, hinge, slide in (
            ("tug_front", p.tug_tire, "tug", t.wheel_radius, t.wheel_inertia, st.tug_front_free_radius,
             t.front_tire_stiffness, t.front_tire_damping, "tug_front_wheel_spin", None),
            ("tug_rear", p.tug_tire, "tug", t.wheel_radius, t.wheel_inertia, st.tug_rear_free_radius,
             t.rear_tire_stiffness, t.rear_tire_damping, "tug_rear_wheel_spin", None),
            ("main", p.main_tire, "aircraft", g.main_wheel_radius, g.main_wheel_inertia, st.main_free_radius,
             g.main_tire_stiffness, g.main_tire_damping, "main_wheel_spin", "mlg_z"),
        ):
            self.wheel_cfg.append(dict(
                name=name, body=h.body[f"{name}_wheel" if name != "main" else "main_wheel"],
                root=h.body[carrier], dx=h.dof[f"{carrier}_x"],
                dz=h.dof[slide] if slide else h.dof[f"{carrier}_z"],
                dp=-1 if slide else h.dof[f"{carrier}_pitch"], hinge=h.dof[hinge],
                on_carrier=bool(slide),
                R=R, J=J, r0=r0, k=k, c=c,
                s0=tire.sigma0, s1=tire.sigma1, s2=tire.sigma2, mu_c=tire.mu_c, dmu=tire.mu_s - tire.mu_c,
                inv_vs=1.0 / tire.v_s, psi=tire.psi, kappa=tire.kappa,
            ))
        self.wheels = [WheelState() for _ in WHEELS]
        v0 = p.sim.initial_speed
        for w, cfg in zip(self.wheels, self.wheel_cfg):
            w.F_n = {"tug_front": st.tug_front, "tug_rear": st.tug_rear, "main": st.main_gear}[cfg["name"]]
            w.v, w.omega = v0, v0 / cfg["R"]
        self.act = [h.act["tug_front_brake"], h.act["tug_rear_brake"], h.act["main_brake"]]
        # PUHS
        pu = p.puhs
        self.k3, self.c3 = pu.contact_stiffness, pu.contact_damping
        self.normals = am.puhs.normals
        self.precomp = am.puhs.precompression
        self.seat = am.puhs.seat
        self.b_tug, self.b_ac, self.b_nlg = h.body["tug"], h.body["aircraft"], h.body["nlg"]
        self.d_tug = (h.dof["tug_x"], h.dof["tug_z"], h.dof["tug_pitch"], h.qpos["tug_pitch"])
        self.d_ac = (h.dof["aircraft_x"], h.dof["aircraft_z"], h.dof["aircraft_pitch"], h.qpos["aircraft_pitch"])
        self.d_nlg = h.dof["nlg_z"]
        self.Ft = 0.0
        self.F_GF = 0.0
        self.contact = (0.0, 0.0, 0.0)
        # The hot path's per-wheel constants as tuples (no dict lookups per step).
        # J/dt and D = σ1 + σ2 precomputed.
        self._fast = [(w, c["body"], c["on_carrier"], c["dx"], c["dz"], c["dp"], c["hinge"], c["R"], c["J"] / self.dt,
                       c["r0"], c["k"], c["c"], c["s0"], c["s1"], c["s1"] + c["s2"], c["mu_c"], c["dmu"], c["inv_vs"],
                       c["psi"], c["kappa"]) + wr
                      for w, c, wr in zip(self.wheels, self.wheel_cfg, self.wheel_roads)]
        self._nv = m.nv

    # ------------------------------------------------------------------ road
    def road_at(self, x: float, wheel: int | None = None) -> tuple[float, float]:
        """Height [m] and slope [-] of the runway at world x (piecewise linear): the
        heightfield's, or with ``wheel`` (an index into ``WHEELS``) the road that wheel reads.

        Parameters
        ----------
        x : float
            World x [m]; off the heightfield sets :attr:`off_runway` and clamps to its end.
        wheel : int, optional
            Index into ``WHEELS`` of the wheel whose road is read (default: the heightfield).
        """
        road, road_slope = (self.road, self.road_slope) if wheel is None else self.wheel_roads[wheel]
        u = (x - self.x0) * self.inv_dx
        i = int(u)
        if i < 0 or i >= self.n_road - 1:
            self.off_runway = True
            i = 0 if i < 0 else self.n_road - 2
            u = float(i)
        f = u - i
        h0 = road[i]
        return h0 + f * (road[i + 1] - h0), road_slope[i]

    # ------------------------------------------------------------- callbacks
    def passive(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """mjcb_passive: add tyre and PUHS forces to ``d.qfrc_passive``.

        The generalized forces are written directly from the planar kinematics of the
        model (world-aligned slides, pitch and spin hinges about +y): a force
        (F_x, F_z) at point p on a body adds F_x, F_z to the slides that move it and
        ``r_z·F_x − r_x·F_z`` (r = p − the hinge's anchor) to each hinge that turns it.
        ``tests/test_plant.py`` checks this against ``mujoco.mj_applyFT``.

        Parameters
        ----------
        m : mujoco.MjModel
            The compiled model (unused: the plant holds its own handles).
        d : mujoco.MjData
            The state MuJoCo is stepping.
        """
        qpos = d.qpos.tolist()
        qvel = d.qvel.tolist()
        qacc = d.qacc.tolist()   # the last computed accelerations: predict the end-of-step speeds
        xpos = d.xpos.tolist()   # one conversion for the five bodies read below
        dt = self.dt
        acc = [0.0] * self._nv
        tx, tz, tp, tqp = self.d_tug
        ax, az, ap, aqp = self.d_ac
        ox, _, oz = xpos[self.b_tug]
        afx, _, afz = xpos[self.b_ac]
        w1 = qvel[tp]
        x0r, inv_dx, n_last = self.x0, self.inv_dx, self.n_road - 1
        for w, body, on_carrier, dxv, dzv, dpv, hinge, R, Jdt, r0, k, c, s0, s1, D, muc, dmu, ivs, psi, kap, \
                road, slope in self._fast:
            px, _, pz = xpos[body]
            if on_carrier:
                # main wheel: on the aircraft's longitudinal carrier, vertical slide z4
                pitch_rate = 0.0
                vx = qvel[dxv]
                vz = qvel[dzv]
                ax_c = qacc[dxv]
            else:
                pitch_rate = w1
                vx = qvel[dxv] + w1 * (pz - oz)
                vz = qvel[dzv] - w1 * (px - ox)
                ax_c = qacc[dxv] + qacc[dpv] * (pz - oz)
            # the wheel centre's speed at the end of the step, when the spin W' is reached
            # (semi-implicit Euler: v' = v + a·dt, a predicted by the last acceleration);
            # the slip the tyre acts on is then the one the sensors see after the step
            vx_end = vx + ax_c * dt
            # vertical: spring-damper on the radial deflection (road inlined from road_at)
            u = (px - x0r) * inv_dx
            i = int(u)
            if i < 0 or i >= n_last:
                self.off_runway = True
                i = 0 if i < 0 else n_last - 1
                u = float(i)
            h0 = road[i]
            q = h0 + (u - i) * (road[i + 1] - h0)
            dq = slope[i]
            defl = r0 - (pz - q)
            if defl > 0.0:
                Fn = k * defl - c * (vz - dq * vx)
                if Fn < 0.0:
                    Fn = 0.0
            else:
                Fn = 0.0
            # longitudinal: LuGre with an implicit local solve of wheel spin + brake
            W = qvel[hinge]
            v_r = R * (W + pitch_rate) - vx
            scale = w.scale
            g = stribeck_g(v_r, scale, muc, dmu, ivs, psi)
            beta = bristle_beta(v_r, R * (W + pitch_rate), g, s0, kap)
            z = w.z
            A = (s0 - s1 * beta) * z
            c0 = A + D * (R * pitch_rate - vx_end)    # μ at W' = 0
            cap = w.T_cap
            if w.servo_slip < 0.0:
                # friction brake: the torque that stops the wheel this step, within ±T_cap
                W_star, lo = 0.0, -cap
            else:
                # anti-skid servo: the torque that puts the wheel at the target slip, within [−T_cap, 0]
                W_star, lo = (1.0 - w.servo_slip) * vx_end / R - pitch_rate, -cap
                cap = 0.0
            tau_s = Jdt * (W_star - W) + R * Fn * (c0 + D * R * W_star)
            if lo <= tau_s <= cap:
                tau_b = tau_s
                W_new = W_star
            else:
                tau_b = cap if tau_s > cap else lo
                W_new = (Jdt * W - R * Fn * c0 + tau_b) / (Jdt + R * R * Fn * D)
            omega = W_new + pitch_rate
            v_r_new = R * omega - vx_end
            Fx = Fn * (c0 + D * R * W_new)
            # bristle state after this step (exact exponential at frozen slip velocity)
            g2 = stribeck_g(v_r_new, scale, muc, dmu, ivs, psi)
            w.z_next = bristle_update(z, v_r_new, bristle_beta(v_r_new, R * omega, g2, s0, kap), dt)
            w.F_n, w.F_x, w.v_r, w.tau_b = Fn, Fx, v_r_new, tau_b
            w.v, w.omega = vx, W + pitch_rate       # the state now, as a sensor sees it
            # generalized forces: F_x at the rolling radius below the centre, F_n at the centre
            acc[hinge] -= R * Fx
            if on_carrier:
                acc[ax] += Fx                       # on the airframe at the contact point:
                acc[ap] += (pz - R - afz) * Fx      # longitudinal force and its pitch moment
                acc[dzv] += Fn                      # vertical force on the MLG unsprung mass
            else:
                acc[tx] += Fx
                acc[tz] += Fn
                acc[tp] += (pz - R - oz) * Fx - (px - ox) * Fn
        # PUHS: nose wheel centre relative to the seat, in the tug frame
        th1 = qpos[tqp]
        c1, s1_ = math.cos(th1), math.sin(th1)
        sx, sz = self.seat
        psx, psz = ox + c1 * sx + s1_ * sz, oz - s1_ * sx + c1 * sz   # seat, world
        vsx = qvel[tx] + w1 * (psz - oz)
        vsz = qvel[tz] - w1 * (psx - ox)
        nx_, _, nz_ = xpos[self.b_nlg]
        vnx = qvel[ax]              # the nose wheel rides on the aircraft's carrier (x2)
        vnz = qvel[self.d_nlg]      # and moves vertically with the NLG unsprung mass (z3)
        rwx, rwz = nx_ - psx, nz_ - psz
        vwx, vwz = vnx - vsx, vnz - vsz
        rx, rz = c1 * rwx - s1_ * rwz, s1_ * rwx + c1 * rwz
        vx_, vz_ = c1 * vwx - s1_ * vwz - w1 * rz, s1_ * vwx + c1 * vwz + w1 * rx
        ft, fgf, forces = puhs_law.clamp_forces(rx, rz, vx_, vz_, self.normals, self.precomp, self.k3, self.c3)
        fx, fz = c1 * ft + s1_ * fgf, -s1_ * ft + c1 * fgf
        # Ft and F_GF as the paper's Eqs. 1-2 use them: the world-horizontal and vertical
        # force of the clamp on the nose wheel (the tug-frame components differ by the tug's
        # pitch times the other component: up to ~1 kN with 300 kN of F_GF at 3 mrad)
        self.Ft, self.F_GF, self.contact = fx, fz, forces
        acc[ax] += fx                               # longitudinal: on the airframe at the wheel centre
        acc[ap] += (nz_ - afz) * fx
        acc[self.d_nlg] += fz                       # vertical: on the NLG unsprung mass
        acc[tx] -= fx                               # reaction on the tug at the same point
        acc[tz] -= fz
        acc[tp] -= (nz_ - oz) * fx - (nx_ - ox) * fz
        qfrc = d.qfrc_passive
        np.add(qfrc, acc, out=qfrc)   # acc is zero on the dofs the plant does not touch

    # --------------------------------------------------------- initial state
    def start_on_road(self, d: mujoco.MjData, v0: float | None = None) -> dict[str, float]:
        """Put ``d`` on the static equilibrium over the runway under each wheel, rolling at ``v0``.

        The nominal geometry of the ``home`` keyframe is the equilibrium on the level
        runway z = 0. On a profile each wheel stands on its own road height q(x_i), so the
        tug, the NLG, the fuselage and the MLG must sit where every spring (tyres, struts,
        PUHS contacts) carries its static force again. That state is found here from the
        plant's own forces: Newton on the generalized forces (MuJoCo's passive and bias
        forces plus this plant's tyre and PUHS forces, at rest) in
        :data:`EQUILIBRIUM_JOINTS`, with a finite-difference Jacobian. The vehicles are
        statically determinate (tug on two wheels, aircraft on the PUHS and the main
        gear), so the loads of that equilibrium are :func:`model.statics`'s on any road,
        up to the cosines of the pitch angles.

        The vertical velocities are the equilibrium's rate along the runway at ``v0`` (a
        central difference of the equilibrium of the train shifted by
        ±:data:`EQUILIBRIUM_RATE_SHIFT`), so that no spring deflects faster than on the
        quasi-static path: on class A, starting the tug at rest vertically while the road
        under the rear wheel rises at q'·v0 = 24 mm/s would add a 5 kN oscillation. The tug
        wheels spin at zero slip (the hinge rate is relative to the tug's pitch).

        Parameters
        ----------
        d : mujoco.MjData
            Data at the ``home`` keyframe (``AeottsModel.home``); changed in place.
        v0 : float, optional
            Rolling speed [m/s] (default ``params.sim.initial_speed``).

        Returns
        -------
        dict
            ``iterations`` (Newton, at the start position) and ``residual_N`` (largest
            generalized-force residual left [N or N·m]).
        """
        am, m = self.am, self.am.mj
        h = am.handles
        v0 = am.params.sim.initial_speed if v0 is None else float(v0)
        q_home = d.qpos.copy()
        qadr = [h.qpos[j] for j in EQUILIBRIUM_JOINTS]
        dofs = [h.dof[j] for j in EQUILIBRIUM_JOINTS]
        xs = (h.qpos["tug_x"], h.qpos["aircraft_x"])

        def residual(q: np.ndarray, shift: float) -> np.ndarray:
            d.qpos[:] = q_home
            d.qpos[qadr] = q
            d.qpos[xs[0]] += shift
            d.qpos[xs[1]] += shift
            d.qvel[:] = 0.0
            d.qacc[:] = 0.0   # the tyre law predicts end-of-step speeds from the last qacc
            mujoco.mj_forward(m, d)
            return (d.qfrc_passive - d.qfrc_bias)[dofs].copy()

        t, a = am.params.tug, am.params.aircraft

        def rigid_guess(shift: float) -> np.ndarray:
            # every wheel lifted by its road height with the springs as at home (small
            # angles): the Newton start, so that no contact is unloaded on a steep profile
            x_ac = -t.cg_to_nose_wheel - a.cg_to_nose_wheel - a.cg_to_main_wheel
            qf = self.road_at(t.cg_to_front_axle + shift, 0)[0]
            qr = self.road_at(-t.cg_to_rear_axle + shift, 1)[0]
            qm = self.road_at(x_ac + shift, 2)[0]
            dx_seat, z1, th1, z2, th2, z3, zm = rigid_start(qf, qr, qm, t.cg_to_front_axle, t.cg_to_rear_axle,
                                                            a.cg_to_nose_wheel, a.cg_to_main_wheel, self.seat)
            g = dict(zip(EQUILIBRIUM_JOINTS, q_home[qadr]))
            g.update(aircraft_x=g["aircraft_x"] + dx_seat, tug_z=z1, tug_pitch=th1,
                     aircraft_z=z2, aircraft_pitch=th2, nlg_z=z3, mlg_z=zm)
            return np.array([g[j] for j in EQUILIBRIUM_JOINTS])

        deflections = list(self.precomp) + [c["r0"] - c["R"] for c in self.wheel_cfg]
        fd = min(EQUILIBRIUM_FD_STEP, EQUILIBRIUM_FD_FRACTION * min(deflections))
        tol = min(EQUILIBRIUM_TOL, 1e-3 * fd)

        def solve(shift: float) -> tuple[np.ndarray, int, float]:
            q = rigid_guess(shift)
            n = len(q)
            f = residual(q, shift)
            for it in range(1, EQUILIBRIUM_MAX_ITER + 1):
                J = np.empty((n, n))
                for j in range(n):
                    qp = q.copy()
                    qp[j] += fd
                    J[:, j] = (residual(qp, shift) - f) / fd
                try:
                    dq = np.linalg.solve(J, -f)
                except np.linalg.LinAlgError:
                    raise NoEquilibrium("the static equilibrium on the runway is singular (a wheel or a PUHS "
                                        "contact unloaded at rest)") from None
                # backtracking: a full step across a contact's switch can overshoot (stiff clamps)
                step, f0 = 1.0, float(np.max(np.abs(f)))
                for _ in range(EQUILIBRIUM_BACKTRACK):
                    f_new = residual(q + step * dq, shift)
                    if float(np.max(np.abs(f_new))) < f0:
                        break
                    step *= 0.5
                q = q + step * dq
                f = f_new
                if float(np.max(np.abs(step * dq))) < tol:
                    return q, it, float(np.max(np.abs(f)))
            raise NoEquilibrium(f"no static equilibrium on the runway after {EQUILIBRIUM_MAX_ITER} Newton "
                                "iterations (a wheel or a PUHS contact unloaded at rest)")

        self.off_runway = False
        with callbacks.installed("plant.start_on_road", self.passive, self.control):
            qp, _, _ = solve(+EQUILIBRIUM_RATE_SHIFT)
            qm, _, _ = solve(-EQUILIBRIUM_RATE_SHIFT)
            q, iters, res = solve(0.0)
            rate = (qp - qm) / (2 * EQUILIBRIUM_RATE_SHIFT) * v0
            d.qpos[:] = q_home
            d.qpos[qadr] = q
            d.qvel[:] = 0.0
            d.qvel[h.dof["tug_x"]] = v0
            d.qvel[h.dof["aircraft_x"]] = v0
            d.qvel[dofs] = rate
            d.qvel[h.dof["aircraft_x"]] = v0 + rate[0]
            # tug wheels at zero slip: R·(W + θ̇1) equals the wheel centre's speed
            mujoco.mj_kinematics(m, d)
            w1 = float(d.qvel[h.dof["tug_pitch"]])
            oz = float(d.xpos[h.body["tug"]][2])
            R = am.params.tug.wheel_radius
            for name in ("tug_front", "tug_rear"):
                pz = float(d.xpos[h.body[f"{name}_wheel"]][2])
                d.qvel[h.dof[f"{name}_wheel_spin"]] = (v0 + w1 * (pz - oz)) / R - w1
            d.qvel[h.dof["main_wheel_spin"]] = d.qvel[h.dof["aircraft_x"]] / am.params.gear.main_wheel_radius
            d.qacc[:] = 0.0
            mujoco.mj_forward(m, d)
        if self.off_runway:
            raise OffRunway("a wheel stands off the runway heightfield at the start")
        return {"iterations": iters, "residual_N": res}

    def control(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """mjcb_control: the brake torques solved in the passive stage go to ``d.ctrl``.

        Parameters
        ----------
        m : mujoco.MjModel
            The compiled model (unused: the plant holds its own handles).
        d : mujoco.MjData
            The state MuJoCo is stepping.
        """
        ctrl = d.ctrl
        for w, a in zip(self.wheels, self.act):
            ctrl[a] = w.tau_b

    def wheel_rows(self) -> list[list[float]]:
        """Per wheel (tug front, tug rear, main) ``[v, omega, F_n, F_x, tau_b, z]`` as plain
        floats [m/s, rad/s, N, N, N·m, m]: what a recorder reads, in one call."""
        return [[w.v, w.omega, w.F_n, w.F_x, w.tau_b, w.z] for w in self.wheels]

    def wheels_omega(self) -> tuple[float, float, float]:
        """Absolute spin rates of the three wheels after the last step [rad/s]."""
        return tuple(w.omega for w in self.wheels)

    # ----------------------------------------------------------------- state
    def commit(self) -> None:
        """Advance the bristle states to the end of the step just taken."""
        for w in self.wheels:
            w.z = w.z_next

    def stepper(self, d: mujoco.MjData) -> tuple:
        """What a run on ``d`` installs and calls: ``(passive, control, step)``.

        ``passive`` and ``control`` go to :func:`callbacks.installed`; with them
        installed, ``step(m, d, n)`` takes ``n`` physics steps, each followed by the
        bristle commit (here: ``mj_step`` then :meth:`commit`, ``n`` times), and returns
        the sum of ``d.qpos`` and ``d.qvel`` [mixed units] after them: not finite if
        any entry is not (the caller's divergence check).

        Parameters
        ----------
        d : mujoco.MjData
            The run's data (the plant's own).
        """
        return self.passive, self.control, self._python_steps

    def _python_steps(self, m: mujoco.MjModel, d: mujoco.MjData, n: int) -> float:
        for _ in range(n):
            mujoco.mj_step(m, d)
            self.commit()
        return d.qpos.sum().item() + d.qvel.sum().item()

    def set_inputs(self, caps, scales, servo_slips=(-1.0, -1.0, -1.0)) -> None:
        """Inputs held over the next control period, per wheel (tug front, tug rear, main).

        Parameters
        ----------
        caps : (float, float, float)
            Brake torque capacities [N·m].
        scales : (float, float, float)
            Surface friction scales [-] (1 dry).
        servo_slips : (float, float, float), optional
            Target slip of a servo brake [-], or a negative number for a friction brake
            (default: friction brakes on every wheel).
        """
        for w, cap, s, lam in zip(self.wheels, caps, scales, servo_slips):
            w.T_cap = cap
            w.scale = s
            w.servo_slip = lam


class _ArrayWheel:
    """A :class:`WheelState` whose fields are one row of :class:`CompiledPlant`'s state
    array (read and written as plain floats)."""

    __slots__ = ("_st", "_n")

    def __init__(self, st: np.ndarray, n: int):
        self._st, self._n = st, n


def _wheel_field(col: int) -> property:
    def get(self) -> float:
        return float(self._st[self._n, col])

    def put(self, value: float) -> None:
        self._st[self._n, col] = value
    return property(get, put)


_STATE_COLUMNS = {"z": plant_jit.S_Z, "z_next": plant_jit.S_ZN, "F_n": plant_jit.S_FN, "F_x": plant_jit.S_FX,
                  "v_r": plant_jit.S_VR, "v": plant_jit.S_V, "omega": plant_jit.S_OM, "tau_b": plant_jit.S_TAU,
                  "T_cap": plant_jit.S_CAP, "scale": plant_jit.S_SCALE, "servo_slip": plant_jit.S_SERVO}
"""WheelState's fields and their columns in the compiled plant's state array."""

_ROW_COLUMNS = np.array([_STATE_COLUMNS[f] for f in ("v", "omega", "F_n", "F_x", "tau_b", "z")])
"""The state array's columns of :meth:`Plant.wheel_rows`, in its order."""
for _name, _col in _STATE_COLUMNS.items():
    setattr(_ArrayWheel, _name, _wheel_field(_col))


def _out_field(col: int) -> property:
    def get(self) -> float:
        return float(self._out[col])

    def put(self, value: float) -> None:
        self._out[col] = value
    return property(get, put)


class CompiledPlant(Plant):
    """:class:`Plant` with its passive callback, brake torques and bristle commit run by
    numba-compiled code (``plant_jit.passive_arrays``, the same equations as
    :meth:`Plant.passive`): one native call per physics step on views of ``MjData``
    made once (and, with :meth:`stepper`, the native C callback of ``plant_jit.native``).
    The brake torques are written to ``d.ctrl`` in the passive stage, so
    :attr:`control` is None (MuJoCo calls the passive forces before the control
    callback and the actuation, so the torques act exactly when they did).

    Parameters
    ----------
    am : AeottsModel
        The compiled model.
    kernel : str, optional
        Accepted for :class:`Plant`'s signature; this class always runs the compiled kernel.
    """

    kernel = "compiled"
    Ft = _out_field(plant_jit.O_FT)
    F_GF = _out_field(plant_jit.O_FGF)

    def __init__(self, am: AeottsModel, kernel: str | None = None):
        J = plant_jit
        self._out = np.zeros(J.O_N)
        super().__init__(am)
        self._fn_passive, self._fn_commit, _ = J.kernel()
        J.native()   # now: its probe compiles a model, which must not happen with callbacks installed
        st = np.zeros((len(self.wheels), J.S_N))
        for n, w in enumerate(self.wheels):
            for name, col in _STATE_COLUMNS.items():
                st[n, col] = getattr(w, name)
        self._st = st
        self.wheels = [_ArrayWheel(st, n) for n in range(len(st))]
        wf = np.zeros((len(st), J.W_N))
        wi = np.zeros((len(st), J.I_N), dtype=np.int64)
        for n, (c, wr) in enumerate(zip(self.wheel_cfg, self.wheel_roads)):
            wf[n, [J.W_R, J.W_JDT, J.W_R0, J.W_K, J.W_C, J.W_S0, J.W_S1, J.W_D, J.W_MUC, J.W_DMU, J.W_IVS, J.W_PSI,
                   J.W_KAP]] = (c["R"], c["J"] / self.dt, c["r0"], c["k"], c["c"], c["s0"], c["s1"], c["s1"] + c["s2"],
                                c["mu_c"], c["dmu"], c["inv_vs"], c["psi"], c["kappa"])
            wi[n, [J.I_BODY, J.I_CARRIER, J.I_DX, J.I_DZ, J.I_DP, J.I_HINGE, J.I_ROAD]] = (
                c["body"], c["on_carrier"], c["dx"], c["dz"], c["dp"], c["hinge"], 0 if wr[0] is self.road else 1)
        self._wf, self._wi = wf, wi
        self._roads = np.array([self.road, [0.0] * self.n_road])
        self._slopes = np.array([self.road_slope, [0.0] * self.n_road])
        self._pi = np.array(self.d_tug + self.d_ac + (self.b_tug, self.b_ac, self.b_nlg, self.d_nlg), dtype=np.int64)
        (n1, n2, n3), (p1, p2, p3) = self.normals, self.precomp
        self._pf = np.array((self.dt, self.x0, self.inv_dx, self.k3, self.c3, *n1, *n2, *n3, p1, p2, p3, *self.seat),
                            dtype=np.float64)
        self._act = np.array(self.act, dtype=np.int64)
        self._acc = np.zeros(self._nv)
        self._d = None
        self._views = None
        self._tab = None
        self._clock = None
        self._native = None
        self.passive = self._passive
        self.control = None

    # the outputs of the last passive call, kept in self._out
    @property
    def contact(self) -> tuple[float, float, float]:
        o = self._out
        return float(o[plant_jit.O_C1]), float(o[plant_jit.O_C2]), float(o[plant_jit.O_C3])

    @contact.setter
    def contact(self, value) -> None:
        self._out[[plant_jit.O_C1, plant_jit.O_C2, plant_jit.O_C3]] = value

    @property
    def off_runway(self) -> bool:
        return bool(self._out[plant_jit.O_OFF])

    @off_runway.setter
    def off_runway(self, value: bool) -> None:
        self._out[plant_jit.O_OFF] = 1.0 if value else 0.0

    def _bind(self, d: mujoco.MjData) -> None:
        """Views of ``d``'s arrays and the address table of the compiled call (once per
        MjData); with the native callback available and ``d`` laid out as it expects,
        the table's address goes to ``d.userdata`` (``plant_jit.NUSERDATA``)."""
        J = plant_jit
        self._unbind()
        views = (d.qpos, d.qvel, d.qacc, d.xpos, d.qfrc_passive, d.ctrl)
        nat = J.native()
        native_ok = nat is not None and J.data_bound(d, nat["offsets"])
        self._clock = np.array([math.nan, 0.0])
        self._tab = J.table(*views, self._act, self._wf, self._wi, self._st, self._roads, self._slopes,
                            self._pi, self._pf, self._out, self._acc,
                            time_addr=d._address + nat["offsets"][1] if native_ok else 0,
                            clock=self._clock if native_ok else None)
        self._views, self._d, self._native = views, d, nat if native_ok else None
        if native_ok:
            u = d.userdata.view(np.int64)
            addr = int(self._tab.ctypes.data)
            u[J.U_TABLE], u[J.U_CHECK] = addr, addr ^ J.USERDATA_CHECK

    def _unbind(self) -> None:
        """Take the table's address out of the bound data's userdata: the table dies with
        this plant or its next binding, and the callback must not follow a stale address."""
        if getattr(self, "_native", None) is not None:
            self._d.userdata[:] = 0.0
            self._native = None

    def __del__(self):
        self._unbind()

    def stepper(self, d: mujoco.MjData) -> tuple:
        """As :meth:`Plant.stepper`. With the native callback (``plant_jit.native``):
        ``(C function pointer, None, step)`` where ``step`` is one
        ``mujoco.mj_step(m, d, nstep=n)`` (the callback commits the bristles when it sees
        a new time, ``plant_jit.native_step``; the last step's commit follows the call),
        which raises RuntimeError if the callback did not run in every step: something
        reset ``d`` (``mj_resetData`` zeroes ``d.userdata``). MuJoCo's own reset after bad
        accelerations is left to the caller's divergence check (``MujocoPhysics.advance``
        reports it as the Python path does). Otherwise the compiled kernel from a Python
        callback and :meth:`Plant.stepper`'s loop.

        Parameters
        ----------
        d : mujoco.MjData
            The run's data (the plant's own).
        """
        if d is not self._d:
            self._bind(d)
        if self._native is None:
            return self.passive, None, self._python_steps
        return self._native["callback"], None, self._native_steps

    @property
    def native(self) -> bool:
        """As :attr:`Plant.native`."""
        return self._native is not None

    def _native_steps(self, m: mujoco.MjModel, d: mujoco.MjData, n: int) -> float:
        clock = self._clock
        calls = clock[plant_jit.C_CALLS]
        mujoco.mj_step(m, d, nstep=n)
        total = self._native["settle"](self._tab)
        if clock[plant_jit.C_CALLS] - calls < n and not d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            raise RuntimeError("the native passive callback did not run in every physics step "
                               "(mjData.userdata was reset)")
        return total

    def _passive(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """mjcb_passive, compiled: tyre and PUHS forces to ``d.qfrc_passive``, brake torques to ``d.ctrl``."""
        if d is not self._d:
            self._bind(d)
        self._fn_passive(self._tab)

    def wheel_rows(self) -> list[list[float]]:
        """As :meth:`Plant.wheel_rows`, read from the state array in one call."""
        return self._st[:, _ROW_COLUMNS].tolist()

    def wheels_omega(self) -> tuple[float, float, float]:
        """Absolute spin rates of the three wheels after the last step [rad/s]."""
        return tuple(self._st[:, plant_jit.S_OM].tolist())

    def commit(self) -> None:
        """Advance the bristle states to the end of the step just taken."""
        self._fn_commit(self._st)

    def set_inputs(self, caps, scales, servo_slips=(-1.0, -1.0, -1.0)) -> None:
        """As :meth:`Plant.set_inputs`.

        Parameters
        ----------
        caps : (float, float, float)
            Brake torque capacities [N·m].
        scales : (float, float, float)
            Surface friction scales [-] (1 dry).
        servo_slips : (float, float, float), optional
            Target slip of a servo brake [-], or a negative number for a friction brake.
        """
        st = self._st
        st[:, plant_jit.S_CAP] = caps
        st[:, plant_jit.S_SCALE] = scales
        st[:, plant_jit.S_SERVO] = servo_slips
