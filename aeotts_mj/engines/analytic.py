r"""The independent analytic model of the AEOTTS: the paper's equations as an ODE (scipy).

This module is the cross-check of the MuJoCo model. It shares with it only the
*inputs* (parameter set, runway profile, the anti-skid's target-slip law, the tug's
hydraulic actuator law, the sensors' noise model and the controller objects) and none
of the multibody dynamics: the equations of motion below are written out by hand in
numpy/``math`` and integrated by :func:`scipy.integrate.solve_ivp` with an implicit
method. The MuJoCo side (``model.py``, ``plant.py``) is never imported for the physics.

State (:data:`STATE`, 25 numbers)
---------------------------------
The 11 DOF of the paper (§2.1), positions then velocities, then the three bristle
deflections of the tyres (tug front, tug rear, main)::

    y = [x1, z1, θ1, x2, z2, θ2, z3, z4, φ3, φ4, φ5,        positions  (0..10)
         ẋ1, ż1, θ̇1, ẋ2, ż2, θ̇2, ż3, ż4, ω3, ω4, ω5,        velocities (11..21)
         ζ1, ζ2, ζ3]                                        bristles   (22..24)

x1, x2 are the longitudinal displacements of the tug CG and of the aircraft from
their start; z1, z2, θ1, θ2 the vertical displacements and pitches (positive = front
down) of the tug and the fuselage from the nominal geometry; z3, z4 the vertical
displacements of the NLG and MLG unsprung masses (absolute, riding on the aircraft's
longitudinal coordinate: paper §2.1 neglects the effect of pitch on longitudinal
displacements); φ3..φ5 the *absolute* wheel rotation angles, ω = φ̇. The nominal
geometry (t = 0) is the static equilibrium on a flat runway; its preloads are found by
:meth:`AnalyticModel.solve_statics` from these equations themselves (not copied from
``model.statics``), so the static check of the two models is a real one.

World positions: tug CG (x1, h + z1); fuselage CG (x2 − l2 − l4, h2 + z2); nose wheel
centre (x_fus + l4, h_n + z3) with h_n = h1 + r_nose (``AircraftParams``: h1 is the
height of the PUHS baseplate, docs/model.md §9); main wheel centre (x_fus − l5, R2 + z4).
The tug is a rigid body, its points rotate exactly with θ1 (the paper's z1 − l1·θ1 is
the first-order form); the tug wheel centres sit at (l1, R1 − h) and (−lr, R1 − h)
from its CG, the PUHS seat at (−l2, h_n − h).

Forces
------
*Tyre, vertical* (paper Eqs. 9-14 with the road under each wheel; docs/model.md §2: one
runway profile q(x), each wheel at its own x). With d the height of the wheel centre
above the road q(x_c) and r0 the free radius (from the statics)::

    F_n = max(0, k·(r0 − d) − c·(ż_c − q'(x_c)·ẋ_c))   if r0 > d, else 0

*Tyre, longitudinal* (paper §2.3, average-lumped LuGre of docs/model.md §10), per wheel of
rolling radius R and absolute spin ω, centre speed v = ẋ_c::

    v_r = ω·R − v,   g = s·(μc + (μs − μc)·exp(−|v_r/vs|^ψ)),   β = σ0·|v_r|/g + κ·|ω·R|
    ζ̇   = v_r − β·ζ,   F_x = F_n·(σ0·ζ + σ1·ζ̇ + σ2·v_r)        (F_x along +x, < 0 braking)

The force acts at the contact point, R below the wheel centre (and horizontal).

*PUHS* (paper Eqs. 15-22; docs/model.md §4). r = (x, z): the nose wheel centre relative to
the seat in the tug frame (rotated by θ1), ṙ its rate in that frame. Contact normals
n1 = (−cos α1, sin α1) (front baffle), n2 = (cos α2, sin α2) (rear baffle),
n3 = (0, 1) (baseplate), from the contact towards the wheel centre::

    Δl_i = δ_i − n_i·r,   F_i = max(0, k3·Δl_i − c3·n_i·ṙ)  if Δl_i > 0 else 0
    Ft = Σ F_i·n_ix (towing force, > 0 when the tug pulls),  F_GF = Σ F_i·n_iz

δ1 = δ2 = P/(k3·cos α) from the clamp preload P, δ3 from the statics. This is the
paper's Δl1 = x·cos α1 + z·sin α1, Δl2 = −x·cos α2 + z·sin α2, Δl3 = z with its z
measured downwards. (Ft, F_GF) act on the nose wheel centre, rotated to the world;
their reaction acts on the tug at the same point.

*Struts* (Eqs. 11-14; the MLG sign derived once). Pitch positive turns the front down:
the fuselage point above the NLG moves by −l4·θ2, the one above the MLG by +l5·θ2.
Strut compressions and forces (positive pushing the fuselage up)::

    δ3 = z3 − (z2 − l4·θ2),  S3 = S3_0 + k1r·δ3 + c1r·δ̇3      (NLG)
    δ4 = z4 − (z2 + l5·θ2),  S4 = S4_0 + k2r·δ4 + c2r·δ̇4      (MLG)

i.e. the paper's (z2 − z4 + l5·θ2) of Eqs. 12-13 is the right one, its Eq. 14's
(z2 − z4 − l5·θ2) is the misprint. The same S4 enters the fuselage and the MLG mass.

*Brakes*. Tug wheels: a friction brake of capacity T_cap between wheel and tug body,
regularised as τ_b = −T_cap·sat(W/W_ε), W = ω − θ̇1 (:data:`STICK_RATE`; the MuJoCo
side solves the stick exactly). Main wheel: the aircraft's anti-skid as a slip servo
on the same target slip λ_ref (``brakes.AntiSkid``): the torque that makes the wheel
track ω* = (1 − λ_ref)·ẋ2/R2 with the rate :data:`SERVO_RATE` and feed-forward,
clipped to [−T_max, 0] (MuJoCo's plant puts the wheel on ω* every 1 ms step); or a
friction brake with a prescribed capacity.

Equations of motion (consistent variant, the default)
-----------------------------------------------------
With the tyre forces (F_xi, F_ni) at the contact points P_i, the PUHS force
f = R(θ1)·(Ft, F_GF) at the nose wheel centre N, and moments about +y
M(P, F) = (P_z − C_z)·F_x − (P_x − C_x)·F_z about the body's CG C::

    m1·ẍ1  = F_x1 + F_x2 − f_x                                  (Eq. 1, signed forces)
    m1·z̈1  = F_n1 + F_n2 − f_z − m1·g                           (Eq. 9)
    J1'·θ̈1 = Σ_i M(W_i, F_i) − M(N, f) − τ_b1 − τ_b2          (Eq. 10 + load transfer)
    J3·ω̇3  = −R1·F_x1 + τ_b1,   J3·ω̇4 = −R1·F_x2 + τ_b2        (Eqs. 3-4)
    mA·ẍ2  = f_x + F_x3                                          (Eq. 2)
    m2·z̈2  = S3 + S4 − m2·g                                      (Eq. 11)
    J2·θ̈2  = −l4·S3 + l5·S4 + (N_z − h2 − z2)·f_x + (P3_z − h2 − z2)·F_x3   (Eq. 12)
    m3·z̈3  = −S3 + f_z − m3·g                                    (Eq. 13)
    m4·z̈4  = −S4 + F_n3 − m4·g                                   (Eq. 14)
    J4·ω̇5  = −R2·F_x3 + τ_b3                                     (Eq. 5)

W_i the tug wheel centres (with absolute spin coordinates the wheel carries the
moment −R·F_x of the force at its contact, and J1' = J1 − 2·J3: J1 is the tug's pitch
inertia with its wheels, as MuJoCo's builder composes it); mA = m2 + m3 + m4
(``params.longitudinal_masses``). The longitudinal forces on the aircraft pitch the
fuselage about its own CG at their heights (docs/model.md §4: load transfer from the
dynamics): this is where the axle loads of Eqs. 6-8 come from here; the tyre loads
F_n are the tyre springs, nothing else.

Numerics
--------
The inputs are held over each 10 ms control period (zero-order hold, as on the MuJoCo
side), so the ODE is integrated period by period by ``solve_ivp`` (default LSODA,
:data:`DEFAULT_METHOD`; Radau and BDF start each period with the previous period's
Jacobian, :class:`JacobianCache`). The stiff parts are the wheel spins under the tyres'
damping-like terms (R²·F_n·(σ1 + σ2)/J ≈ 1e3-1e4 1/s, docs/model.md §10), the anti-skid servo
(:data:`SERVO_RATE`) and a locked friction brake (:data:`STICK_RATE`); the bristle
equations are integrated with the rest (no splitting). A 3.2 s stop costs about 1 s of
wall time (MuJoCo: 0.1-0.3 s).

Paper-literal variant (``paper_literal=True``)
----------------------------------------------
The paper's printed structure, signs restored (docs/model.md §9), to show what its
inconsistencies do:

* the tyre loads used by the friction model and the wheel spin are Eqs. 6-8, with the
  printed static split (lr/(l1+lr) of the nose load to the tug front axle), the
  printed heights (h1 with the tug mass, h with the aircraft mass) and the paper's m2::

      FN1 = lr/(l1+lr)·(m1·g + l5/(l4+l5)·m2·g) + Fd1 − [m1·ẍ1·h1·L + m2·ẍ2·(h2·l3 + h·L)]/(W·L)
      FN2 = l1/(l1+lr)·(m1·g + l5/(l4+l5)·m2·g) + Fd2 + [m1·ẍ1·h1·L − m2·ẍ2·(h2·(l1+l2) − h·L)]/(W·L)
      FN3 = l4/(l4+l5)·m2·g + Fd3 + m2·ẍ2·h2/L,       L = l4 + l5,  W = l1 + lr

  (signs: a deceleration loads the front; the transfer terms sum to the nose-gear
  transfer −m2·ẍ2·h2/L, so the vertical balance holds), Fd_i = tyre spring force −
  its static value; ẍ1, ẍ2 and FN1..3 are solved together (they are linear in each
  other through F_i = μ_i·FN_i);
* the vertical model has no pitch moments from longitudinal forces (Eqs. 9-14 have
  none; no brake reaction either);
* the MLG strut force on the MLG mass uses Eq. 14's printed (z2 − z4 − l5·θ2).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np
from scipy.integrate import solve_ivp

from aeotts_mj.laws import lugre
from aeotts_mj.laws.lugre import bristle_beta, friction, stribeck_g
from aeotts_mj.control.estimator import make_estimator
from aeotts_mj.core.errors import SimulationFailed
from aeotts_mj.core.names import WHEELS
from aeotts_mj.core.params import G, ParamError, Params, longitudinal_masses
from aeotts_mj.laws import terrain
from aeotts_mj.laws.statics import rigid_start

__all__ = ["STATE", "NQ", "N_STATE", "I", "VERTICAL", "DEFAULT_METHOD", "DEFAULT_RTOL", "Inputs", "StaticSolution",
           "AnalyticModel", "natural_frequencies", "null_estimator_factory", "default_estimator_factory",
           "JacobianCache", "SolverStats", "AnalyticPhysics"]

# ----------------------------------------------------------------- state layout
STATE = ("x1", "z1", "th1", "x2", "z2", "th2", "z3", "z4", "phi3", "phi4", "phi5",
         "vx1", "vz1", "w1", "vx2", "vz2", "w2", "vz3", "vz4", "om3", "om4", "om5",
         "zeta1", "zeta2", "zeta3")
"""Names of the 25 state components, in order (module docstring)."""
NQ = 11
"""Number of coordinates: the state is (q, q̇, ζ), 11 + 11 + 3 components."""
N_STATE = len(STATE)
"""Length of the state vector (25)."""
I = {n: i for i, n in enumerate(STATE)}
"""The index of each :data:`STATE` name in the state vector."""
VERTICAL = ("z1", "th1", "z2", "th2", "z3", "z4")
"""The six vertical coordinates of the linearised vertical model (paper Eqs. 9-14)."""

STICK_RATE = 1.0e-2
"""W_ε [rad/s] of the regularised friction brake τ_b = −T_cap·sat(W/W_ε): a locked wheel
creeps at most R·W_ε = 4 mm/s (tug wheel); MuJoCo's plant solves the stick exactly."""

SERVO_RATE = 1.0e4
"""Tracking rate [1/s] of the continuous-time anti-skid servo (with feed-forward of ω̇*).
MuJoCo's plant puts the wheel on its target spin within one physics step, also when the
target slip steps at a control-period boundary; a first-order servo lags each such step
by 1/rate, which lowers the mean slip by Δλ/(rate·period). At 1e3 1/s that cost 0.06 % of
the braking distance against MuJoCo's dt → 0 limit; at 1e4 1/s it is below 0.01 %
(measured), at 15 % more solver work."""

DEFAULT_METHOD = "LSODA"
"""``solve_ivp`` method. Measured on a 3.2 s standard stop (2 cores): LSODA 1.0 s,
BDF 1.1 s, Radau 1.7 s (Radau with ``jac_sparsity`` 2.7 s: scipy then factorises the
25 × 25 system with its sparse LU); all three stop within 1e-6 of each other."""
DEFAULT_RTOL = 1e-6
"""Relative tolerance: the stop moves by 1e-7 from rtol 1e-5 to 1e-8 (measured)."""


START_COORDS = ("x2", "z1", "th1", "z2", "th2", "z3", "z4")
"""The coordinates :meth:`AnalyticModel.equilibrium` solves for (x1 and the wheel angles held)."""
START_FD_STEP = 1e-7
"""Largest finite-difference step [m or rad] of the start equilibrium's Newton Jacobian:
the equations are piecewise linear in these coordinates (springs, plus the tug's exact
rotation), any step well inside the smallest static deflection of a compression-only
spring (0.2 mm at the baffles) gives the slope; the step used is the smaller of this and
:data:`START_FD_FRACTION` of that deflection."""
START_FD_FRACTION = 1e-2
"""The finite-difference step's largest share of the smallest static tyre or PUHS deflection."""
START_TOL = 1e-10
"""Newton stops when the largest update is below this [m or rad] (5e-4 N on a 5e6 N/m tyre),
or below 1e-3 of the finite-difference step if that is smaller."""
START_MAX_ITER = 20
"""Newton iterations before giving up (3-4 are needed)."""
START_RATE_SHIFT = 1e-3
"""Train displacement [m] of the central difference for the start's vertical velocities:
inside one 0.05 m runway cell, where the road under each wheel is linear."""


def _default_atol() -> np.ndarray:
    """Absolute tolerances per state: 1e-7 m / 1e-7 rad positions (1e-3 rad wheel angles,
    which nothing depends on), 1e-6 m/s velocities (1e-4 rad/s wheel spins), 1e-9 m bristles
    (ζ is at most g/σ0 ≈ 1e-2 m)."""
    a = np.full(N_STATE, 1e-7)
    a[I["phi3"]:I["phi5"] + 1] = 1e-3
    a[NQ:2 * NQ] = 1e-6
    a[I["om3"]:I["om5"] + 1] = 1e-4
    a[22:25] = 1e-9
    return a


# ------------------------------------------------------------------- inputs
@dataclass
class Inputs:
    """Inputs held over one control period (zero-order hold), per wheel (tug front, tug rear, main).

    Attributes
    ----------
    caps : list of float
        Friction-brake torque capacities [N·m] (≥ 0).
    scales : list of float
        Surface friction scales [-] (1 dry).
    servo_slip : float
        Target slip of the main wheel's anti-skid servo [-], or < 0 for a friction brake
        of capacity ``caps[2]``.
    servo_cap : float
        Largest braking torque of the servo [N·m].
    """

    caps: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    scales: list = field(default_factory=lambda: [1.0, 1.0, 1.0])
    servo_slip: float = -1.0
    servo_cap: float = 0.0


@dataclass(frozen=True)
class StaticSolution:
    """Static equilibrium of the analytic equations on a flat runway [N] and the lengths it sets [m].

    It has every field of ``statics.Statics``, so that the estimator (which takes the
    statics) runs in this loop on the analytic model's own numbers.

    Attributes
    ----------
    tug_front, tug_rear, main_gear : float
        Static tyre loads of the tug's front and rear axles and the main gear [N].
    puhs : float
        The nose wheel's load on the PUHS, F_GF [N].
    nlg_strut, mlg_strut : float
        Static forces of the nose and main struts [N].
    baseplate, baffle_front, baffle_rear : float
        PUHS contact normal forces [N].
    nose_wheel_centre_height : float
        Height of the nose wheel centre above the runway [m].
    tug_front_free_radius, tug_rear_free_radius, main_free_radius : float
        Unloaded radius of each tyre [m].
    residual : float
        The largest |acceleration| left at the nominal geometry [m/s² or rad/s²].
    """

    tug_front: float
    tug_rear: float
    main_gear: float
    puhs: float
    nlg_strut: float
    mlg_strut: float
    baseplate: float
    baffle_front: float
    baffle_rear: float
    nose_wheel_centre_height: float
    tug_front_free_radius: float
    tug_rear_free_radius: float
    main_free_radius: float
    residual: float

    def as_dict(self) -> dict[str, float]:
        """The fields as a dict of plain floats (for ``Result.meta``)."""
        return {k: float(v) for k, v in dataclasses.asdict(self).items()}


# -------------------------------------------------------------------- model
class AnalyticModel:
    """The ODE of the module docstring for one parameter set and one runway profile.

    Parameters
    ----------
    params : Params
        A validated parameter set.
    profile : object, optional
        The runway: ``x0`` [m], ``dx`` [m], ``heights`` [m] (a ``terrain.Profile``);
        None: flat (heights 0) over ``params.runway``'s grid.
    paper_literal : bool, optional
        Run the paper-literal variant (module docstring).
    """

    def __init__(self, params: Params, profile=None, *, paper_literal: bool = False):
        self.params = params
        self.paper_literal = bool(paper_literal)
        t, a, g, pu = params.tug, params.aircraft, params.gear, params.puhs
        self.m1, self.mA = longitudinal_masses(params)
        self.J1 = t.pitch_inertia
        self.J1b = t.pitch_inertia - 2.0 * t.wheel_inertia
        self.h = t.cg_height
        self.l1, self.lr, self.l2, self.l3 = t.cg_to_front_axle, t.cg_to_rear_axle, t.cg_to_nose_wheel, \
            t.nose_wheel_to_rear_axle
        self.R1, self.J3 = t.wheel_radius, t.wheel_inertia
        self.k1, self.c1, self.k2, self.c2 = (t.front_tire_stiffness, t.front_tire_damping,
                                              t.rear_tire_stiffness, t.rear_tire_damping)
        self.m2, self.J2, self.h2 = a.mass, a.pitch_inertia, a.cg_height
        self.l4, self.l5 = a.cg_to_nose_wheel, a.cg_to_main_wheel
        self.hn = a.nose_lift_height + a.nose_wheel_radius     # nose wheel centre height at rest
        self.h1 = a.nose_lift_height
        self.m3, self.m4 = g.nlg_unsprung_mass, g.mlg_unsprung_mass
        self.k1r, self.c1r, self.k2r, self.c2r = g.nlg_stiffness, g.nlg_damping, g.mlg_stiffness, g.mlg_damping
        self.k4, self.c4 = g.main_tire_stiffness, g.main_tire_damping
        self.R2, self.J4 = g.main_wheel_radius, g.main_wheel_inertia
        self.k3, self.c3 = pu.contact_stiffness, pu.contact_damping
        a1, a2 = math.radians(pu.front_angle), math.radians(pu.rear_angle)
        self.normals = ((-math.cos(a1), math.sin(a1)), (math.cos(a2), math.sin(a2)), (0.0, 1.0))
        self.baffle_forces = (pu.clamp_preload / math.cos(a1), pu.clamp_preload / math.cos(a2))
        # body-frame offsets from the tug CG
        zw = self.R1 - self.h
        self.tug_wheels = ((self.l1, zw), (-self.lr, zw))
        self.seat = (-self.l2, self.hn - self.h)
        # world x of the aircraft's fuselage CG at x2 = 0
        self.x_fus0 = -self.l2 - self.l4
        # tyre friction constants per wheel: (s0, s1, s2, mu_c, dmu, 1/vs, psi, kappa)
        self.tire_c = tuple(lugre.constants(tp) for tp in (params.tug_tire, params.tug_tire, params.main_tire))
        self.v_eps = params.tug_tire.v_eps
        # road
        if profile is None:
            profile = terrain.flat_profile(params.runway)
        x0, dx, heights = float(profile.x0), float(profile.dx), np.asarray(profile.heights, dtype=float)
        self.road_x0, self.road_inv_dx = x0, 1.0 / dx
        self.road_h = [float(v) for v in heights]
        self.road_s = [float(v) for v in np.diff(heights) / dx] + [0.0]
        self.road_n = len(self.road_h)
        # RunwayParams.rough_under: the vehicle whose wheels do not read the profile rolls on z = 0
        under = params.runway.rough_under
        self.rough_tug, self.rough_main = under in ("both", "tug"), under in ("both", "aircraft")
        self.off_runway = False
        self.inputs = Inputs()
        # preloads, then the statics from these very equations
        self._set_preloads(np.zeros(6))
        self.statics = self.solve_statics()

    # ------------------------------------------------------------ preloads
    def _set_preloads(self, P) -> None:
        """P = [F_front, F_rear, F_main, S3_0, S4_0, N3]: static tyre loads, strut forces and
        baseplate force [N]; they set the free radii, strut references and precompressions."""
        Ff, Fr, Fm, S3, S4, N3 = (float(v) for v in P)
        self.P = (Ff, Fr, Fm, S3, S4, N3)
        self.r0 = (self.R1 + Ff / self.k1, self.R1 + Fr / self.k2, self.R2 + Fm / self.k4)
        self.S0 = (S3, S4)
        self.delta0 = (self.baffle_forces[0] / self.k3, self.baffle_forces[1] / self.k3, N3 / self.k3)
        self.F_static = (Ff, Fr, Fm)

    def initial_state(self, v0: float | None = None) -> np.ndarray:
        """The static equilibrium on the runway under each wheel, rolling at ``v0`` [m/s]
        with free-rolling wheels and relaxed bristles.

        On the level runway this is the nominal geometry (y = 0 but the speeds). On a
        profile each wheel stands on its own road height, so the coordinates
        :data:`START_COORDS` (the six vertical ones and x2, the clamp's horizontal balance;
        x1 held) are solved, at rest, for zero accelerations of these equations by Newton
        with a finite-difference Jacobian (:meth:`equilibrium`). The vertical velocities
        are the equilibrium's rate along the runway at ``v0``: a central difference of the
        equilibrium with the train shifted by ±:data:`START_RATE_SHIFT`. The MuJoCo plant
        starts from the same state, found from its own forces (``plant.Plant.start_on_road``).

        Parameters
        ----------
        v0 : float, optional
            Initial speed [m/s] (default ``params.sim.initial_speed``).

        Returns
        -------
        ndarray
            The state vector (:data:`STATE` order).
        """
        v0 = self.params.sim.initial_speed if v0 is None else float(v0)
        q = self.equilibrium(0.0)
        rate = (self.equilibrium(START_RATE_SHIFT) - self.equilibrium(-START_RATE_SHIFT)) / (2 * START_RATE_SHIFT)
        idx = [I[n] for n in START_COORDS]
        y = np.zeros(N_STATE)
        y[idx] = q
        y[[NQ + i for i in idx]] = rate * v0
        y[I["vx1"]] = v0
        y[I["vx2"]] = v0 + rate[0] * v0
        # free rolling: ω·R equals each wheel centre's speed (tug: with the pitch rate)
        th1, w1 = y[I["th1"]], y[I["w1"]]
        for (ox, oz), om in zip(self.tug_wheels, ("om3", "om4")):
            rz = -math.sin(th1) * ox + math.cos(th1) * oz
            y[I[om]] = (v0 + w1 * rz) / self.R1
        y[I["om5"]] = y[I["vx2"]] / self.R2
        return y

    def equilibrium(self, shift: float = 0.0) -> np.ndarray:
        """:data:`START_COORDS` [m, rad] at which these equations are at rest on the runway,
        with the tug's CG and the aircraft moved forward by ``shift`` [m] from their start.

        Newton on the accelerations of those coordinates (velocities zero, inputs as set),
        Jacobian by forward differences of :data:`START_FD_STEP`; raises
        :class:`~aeotts_mj.core.errors.SimulationFailed` if it does not converge in :data:`START_MAX_ITER` steps.

        Parameters
        ----------
        shift : float, optional
            Forward displacement of the train from its start [m].

        Returns
        -------
        ndarray
            The :data:`START_COORDS` at rest [m or rad].
        """
        idx = [I[n] for n in START_COORDS]
        acc = [NQ + i for i in idx]
        y = np.zeros(N_STATE)
        y[I["x1"]] = shift
        y[I["x2"]] = shift
        base = y[idx].copy()
        # Newton's start: every wheel lifted by its road height, the springs as at the
        # nominal geometry (small angles), so that no contact is unloaded on a steep profile
        qf = self.road_at(self.l1 + shift, self.rough_tug)[0]
        qr = self.road_at(-self.lr + shift, self.rough_tug)[0]
        qm = self.road_at(self.x_fus0 - self.l5 + shift, self.rough_main)[0]
        dx_seat, z1, th1, z2, th2, z3, zm = rigid_start(qf, qr, qm, self.l1, self.lr, self.l4, self.l5, self.seat)
        q = np.array([dx_seat, z1, th1, z2, th2, z3, zm])

        deflections = list(self.delta0) + [r0 - R for r0, R in zip(self.r0, (self.R1, self.R1, self.R2))]
        fd = min(START_FD_STEP, START_FD_FRACTION * min(deflections))
        tol = min(START_TOL, 1e-3 * fd)

        def f(qq):
            y[idx] = base + qq
            return self.rhs(0.0, y)[acc]

        for _ in range(START_MAX_ITER):
            r = f(q)
            J = np.empty((len(q), len(q)))
            for j in range(len(q)):
                qp = q.copy()
                qp[j] += fd
                J[:, j] = (f(qp) - r) / fd
            try:
                dq = np.linalg.solve(J, -r)
            except np.linalg.LinAlgError:
                raise SimulationFailed("analytic model: the static equilibrium on the runway is singular (a wheel or a PUHS "
                                    "contact unloaded at rest)", 0.0) from None
            q = q + dq
            if float(np.max(np.abs(dq))) < tol:
                return q
        raise SimulationFailed(f"analytic model: no static equilibrium on the runway after {START_MAX_ITER} Newton iterations", 0.0)

    def solve_statics(self) -> StaticSolution:
        """The preloads that make the nominal geometry an equilibrium of these equations.

        The vertical accelerations (z̈1, θ̈1, z̈2, θ̈2, z̈3, z̈4) at the nominal geometry, at
        rest on a flat runway, are affine in the six unknown preloads (:meth:`_set_preloads`);
        they are evaluated at P = 0 and at the six unit vectors and the linear system is
        solved. The baffles' preload is the parameter set's (horizontal P each, so ẍ = 0).
        """
        y0 = np.zeros(N_STATE)
        idx = [NQ + I[n] for n in VERTICAL]
        flat_h, flat_s = self.road_h, self.road_s
        self.road_h = [0.0] * self.road_n
        self.road_s = [0.0] * self.road_n
        literal = self.paper_literal
        self.paper_literal = False        # the statics of the printed equations are the same
        try:
            scale = 1e5
            self._set_preloads(np.zeros(6))
            b = self.rhs(0.0, y0)[idx]
            A = np.empty((6, 6))
            for j in range(6):
                e = np.zeros(6)
                e[j] = scale
                self._set_preloads(e)
                A[:, j] = (self.rhs(0.0, y0)[idx] - b) / scale
            P = np.linalg.solve(A, -b)
            self._set_preloads(P)
            d = self.rhs(0.0, y0)
            residual = float(np.max(np.abs(d[NQ:2 * NQ])))
            out = self.evaluate(0.0, y0)
        finally:
            self.road_h, self.road_s = flat_h, flat_s
            self.paper_literal = literal
        return StaticSolution(tug_front=out["F_n"][0], tug_rear=out["F_n"][1], main_gear=out["F_n"][2],
                              puhs=out["F_GF"], nlg_strut=float(P[3]), mlg_strut=float(P[4]),
                              baseplate=out["contact"][2], baffle_front=out["contact"][0],
                              baffle_rear=out["contact"][1], nose_wheel_centre_height=self.hn,
                              tug_front_free_radius=self.r0[0], tug_rear_free_radius=self.r0[1],
                              main_free_radius=self.r0[2], residual=residual)

    # ---------------------------------------------------------------- road
    def road_at(self, x: float, rough: bool = True) -> tuple[float, float]:
        """Runway height q [m] and slope q' [-] at world x (piecewise linear, as the heightfield);
        ``rough=False``: the level runway (0, 0), for a vehicle that ``RunwayParams.rough_under``
        takes off the profile.

        Parameters
        ----------
        x : float
            World x [m]; off the profile sets ``off_runway`` and clamps to its end.
        rough : bool, optional
            Read the profile (default) or the level runway.
        """
        u = (x - self.road_x0) * self.road_inv_dx
        i = int(math.floor(u))
        if i < 0 or i >= self.road_n - 1:
            self.off_runway = True
            i = 0 if i < 0 else self.road_n - 2
            u = float(i)
        if not rough:
            return 0.0, 0.0
        h0 = self.road_h[i]
        return h0 + (u - i) * (self.road_h[i + 1] - h0), self.road_s[i]

    def wheel_x(self, y) -> tuple[float, float, float]:
        """World x of the three wheel centres [m] at state ``y`` (tug front, tug rear, main):
        the tug's wheels turned with its pitch about its CG, the main wheel ``l5`` behind the
        fuselage's CG; the frame of :meth:`road_at` (the runway's).

        Parameters
        ----------
        y : array_like
            The state vector (:data:`STATE` order).
        """
        x1, th1, x2 = float(y[I["x1"]]), float(y[I["th1"]]), float(y[I["x2"]])
        cs, sn = math.cos(th1), math.sin(th1)
        (fx, fz), (rx, rz) = self.tug_wheels
        return x1 + cs * fx + sn * fz, x1 + cs * rx + sn * rz, x2 + self.x_fus0 - self.l5

    # ----------------------------------------------------------------- rhs
    def rhs(self, t: float, y) -> np.ndarray:
        """dy/dt (for ``solve_ivp``).

        Parameters
        ----------
        t : float
            Time [s] (the equations are autonomous; the inputs are held in ``inputs``).
        y : array_like
            State vector (:data:`STATE` order).
        """
        return self._eval(y, False)

    def evaluate(self, t: float, y) -> dict[str, Any]:
        """Every force and kinematic signal at state ``y`` (plain floats and tuples).

        Parameters
        ----------
        t : float
            Time [s] (unused: the equations are autonomous).
        y : array_like
            State vector (:data:`STATE` order).
        """
        return self._eval(y, True)

    def _eval(self, y, want: bool):
        (x1, z1, th1, x2, z2, th2, z3, z4, _p3, _p4, _p5,
         vx1, vz1, w1, vx2, vz2, w2, vz3, vz4, om3, om4, om5, zb1, zb2, zb3) = (float(v) for v in y)
        literal = self.paper_literal
        inp = self.inputs
        cs, sn = math.cos(th1), math.sin(th1)
        X1, Z1 = x1, self.h + z1
        fx1 = fz1 = M1 = 0.0       # generalized forces on the tug (x, z, pitch)
        M1_vert = 0.0              # the part of M1 from vertical forces only (paper-literal)
        Fn_l, vr_l, v_l, mu_l, dz_l, tau_l, W_l, om_l = [], [], [], [], [], [], [], []
        # ---- tug wheels
        for j, ((ox, oz), om, zb) in enumerate(zip(self.tug_wheels, (om3, om4), (zb1, zb2))):
            rx, rz = cs * ox + sn * oz, -sn * ox + cs * oz
            xc, zc = X1 + rx, Z1 + rz
            vcx, vcz = vx1 + w1 * rz, vz1 - w1 * rx
            q, dq = self.road_at(xc, self.rough_tug)
            k, c = (self.k1, self.c1) if j == 0 else (self.k2, self.c2)
            defl = self.r0[j] - (zc - q)
            if defl > 0.0:
                Fn = k * defl - c * (vcz - dq * vcx)
                if Fn < 0.0:
                    Fn = 0.0
            else:
                Fn = 0.0
            R = self.R1
            s0, s1, s2, mu_c, dmu, ivs, psi, kap = self.tire_c[j]
            vr = R * om - vcx
            g = stribeck_g(vr, inp.scales[j], mu_c, dmu, ivs, psi)
            mu, dz = friction(zb, vr, bristle_beta(vr, R * om, g, s0, kap), s0, s1, s2)
            W = om - w1
            cap = inp.caps[j]
            u = W / STICK_RATE
            tau = -cap * (u if -1.0 < u < 1.0 else (1.0 if u > 0 else -1.0)) if cap > 0.0 else 0.0
            Fn_l.append(Fn); vr_l.append(vr); v_l.append(vcx); mu_l.append(mu); dz_l.append(dz)
            tau_l.append(tau); W_l.append(W); om_l.append(om)
            fz1 += Fn
            M1_vert += -rx * Fn
        # ---- main wheel
        Xf, Zf = x2 + self.x_fus0, self.h2 + z2
        xm, zm = Xf - self.l5, self.R2 + z4
        q, dq = self.road_at(xm, self.rough_main)
        defl = self.r0[2] - (zm - q)
        if defl > 0.0:
            Fn3 = self.k4 * defl - self.c4 * (vz4 - dq * vx2)
            if Fn3 < 0.0:
                Fn3 = 0.0
        else:
            Fn3 = 0.0
        s0, s1, s2, mu_c, dmu, ivs, psi, kap = self.tire_c[2]
        vr3 = self.R2 * om5 - vx2
        g = stribeck_g(vr3, inp.scales[2], mu_c, dmu, ivs, psi)
        mu3, dz3 = friction(zb3, vr3, bristle_beta(vr3, self.R2 * om5, g, s0, kap), s0, s1, s2)
        # ---- PUHS
        sx, sz = self.seat
        rsx, rsz = cs * sx + sn * sz, -sn * sx + cs * sz
        Sx, Sz = X1 + rsx, Z1 + rsz
        vsx, vsz = vx1 + w1 * rsz, vz1 - w1 * rsx
        Nx, Nz = Xf + self.l4, self.hn + z3
        wx, wz = Nx - Sx, Nz - Sz
        wvx, wvz = vx2 - vsx, vz3 - vsz
        rx_, rz_ = cs * wx - sn * wz, sn * wx + cs * wz
        vrx_, vrz_ = cs * wvx - sn * wvz - w1 * rz_, sn * wvx + cs * wvz + w1 * rx_
        Ft = Fgf = 0.0
        contact = []
        k3, c3 = self.k3, self.c3
        for (nx, nz), d0 in zip(self.normals, self.delta0):
            dl = d0 - (nx * rx_ + nz * rz_)
            if dl > 0.0:
                f = k3 * dl - c3 * (nx * vrx_ + nz * vrz_)
                if f < 0.0:
                    f = 0.0
            else:
                f = 0.0
            contact.append(f)
            Ft += f * nx
            Fgf += f * nz
        fxw, fzw = cs * Ft + sn * Fgf, -sn * Ft + cs * Fgf
        # ---- struts (compression positive, force positive pushing the fuselage up)
        d3 = z3 - (z2 - self.l4 * th2)
        dd3 = vz3 - (vz2 - self.l4 * w2)
        d4 = z4 - (z2 + self.l5 * th2)
        dd4 = vz4 - (vz2 + self.l5 * w2)
        S3 = self.S0[0] + self.k1r * d3 + self.c1r * dd3
        S4 = self.S0[1] + self.k2r * d4 + self.c2r * dd4
        if literal:
            # Eq. 14 as printed: (z2 − z4 − l5·θ2) in the MLG mass's equation
            d4p = z4 - (z2 - self.l5 * th2)
            dd4p = vz4 - (vz2 - self.l5 * w2)
            S4_mlg = self.S0[1] + self.k2r * d4p + self.c2r * dd4p
        else:
            S4_mlg = S4
        # ---- normal loads used by friction, and the longitudinal accelerations
        if literal:
            FN = self._paper_loads(Fn_l[0], Fn_l[1], Fn3, mu_l[0], mu_l[1], mu3, fxw)
            FN1, FN2, FN3, ax1, ax2 = FN
        else:
            FN1, FN2, FN3 = Fn_l[0], Fn_l[1], Fn3
        Fx1, Fx2, Fx3 = FN1 * mu_l[0], FN2 * mu_l[1], FN3 * mu3
        if not literal:
            ax1 = (Fx1 + Fx2 - fxw) / self.m1
            ax2 = (fxw + Fx3) / self.mA
        # ---- main wheel brake (after ẍ2: the servo feeds its target's rate forward)
        if inp.servo_slip >= 0.0:
            lam = inp.servo_slip
            om_t = (1.0 - lam) * vx2 / self.R2
            dom_t = (1.0 - lam) * ax2 / self.R2
            tau3 = self.J4 * (dom_t - SERVO_RATE * (om5 - om_t)) + self.R2 * Fx3
            if tau3 > 0.0:
                tau3 = 0.0
            elif tau3 < -inp.servo_cap:
                tau3 = -inp.servo_cap
        else:
            cap = inp.caps[2]
            u = om5 / STICK_RATE
            tau3 = -cap * (u if -1.0 < u < 1.0 else (1.0 if u > 0 else -1.0)) if cap > 0.0 else 0.0
        # ---- tug pitch moment
        for j, (ox, oz) in enumerate(self.tug_wheels):
            rz = -sn * ox + cs * oz
            Fx = Fx1 if j == 0 else Fx2
            fx1 += Fx
            if not literal:
                M1 += rz * Fx - tau_l[j]       # force at the wheel centre (the wheel takes −R·F_x)
        rnx, rnz = Nx - X1, Nz - Z1
        M1_vert += rnx * fzw                    # −(N_x − X1)·(−f_z)
        M1 += M1_vert
        if not literal:
            M1 += rnz * (-fxw)
        # ---- accelerations
        dy = np.empty(N_STATE)
        dy[0:NQ] = y[NQ:2 * NQ]
        dy[I["vx1"]] = ax1
        dy[I["vz1"]] = (fz1 - fzw) / self.m1 - G
        dy[I["w1"]] = M1 / self.J1b
        dy[I["vx2"]] = ax2
        dy[I["vz2"]] = (S3 + S4) / self.m2 - G
        Mf = -self.l4 * S3 + self.l5 * S4
        if not literal:
            Mf += (Nz - Zf) * fxw + (zm - self.R2 - Zf) * Fx3
        dy[I["w2"]] = Mf / self.J2
        dy[I["vz3"]] = (-S3 + fzw) / self.m3 - G
        dy[I["vz4"]] = (-S4_mlg + Fn3) / self.m4 - G
        dy[I["om3"]] = (-self.R1 * Fx1 + tau_l[0]) / self.J3
        dy[I["om4"]] = (-self.R1 * Fx2 + tau_l[1]) / self.J3
        dy[I["om5"]] = (-self.R2 * Fx3 + tau3) / self.J4
        dy[22], dy[23], dy[24] = dz_l[0], dz_l[1], dz3
        if not want:
            return dy
        return {
            # Ft, F_GF reported as world components (the force of the paper's Eqs. 1-2, as
            # plant.Ft); the tug-frame components as Ft_axis, F_GF_axis
            "dy": dy, "Ft": fxw, "F_GF": fzw, "Ft_axis": Ft, "F_GF_axis": Fgf, "contact": tuple(contact),
            "F_n": (Fn_l[0], Fn_l[1], Fn3), "F_N": (FN1, FN2, FN3),
            "F_x": (Fx1, Fx2, Fx3), "v_r": (vr_l[0], vr_l[1], vr3), "v": (v_l[0], v_l[1], vx2),
            "omega": (om3, om4, om5), "tau_b": (tau_l[0], tau_l[1], tau3),
            "bristle": (zb1, zb2, zb3), "strut": (d3, d4), "strut_force": (S3, S4),
            "accel": (ax1, ax2),
        }

    def _paper_loads(self, Fs1, Fs2, Fs3, mu1, mu2, mu3, fxw):
        """Eqs. 6-8 (printed split, signs restored) solved with Eqs. 1-2: (FN1, FN2, FN3, ẍ1, ẍ2).

        FN_i = B_i + a_i·ẍ1 + b_i·ẍ2 and m1·ẍ1 = μ1·FN1 + μ2·FN2 − f_x,
        mA·ẍ2 = f_x + μ3·FN3 (μ_i the signed friction coefficients from the state): a 2×2
        linear system in ẍ1, ẍ2.
        """
        l1, lr, l2, l3, l4, l5 = self.l1, self.lr, self.l2, self.l3, self.l4, self.l5
        m1, m2, h, h1, h2 = self.m1, self.m2, self.h, self.h1, self.h2
        Wb, L = l1 + lr, l4 + l5
        st = m1 * G + l5 / L * m2 * G
        B1 = lr / Wb * st + (Fs1 - self.F_static[0])
        B2 = l1 / Wb * st + (Fs2 - self.F_static[1])
        B3 = l4 / L * m2 * G + (Fs3 - self.F_static[2])
        a1, b1 = -m1 * h1 / Wb, -m2 * (h2 * l3 + h * L) / (Wb * L)
        a2, b2 = m1 * h1 / Wb, -m2 * (h2 * (l1 + l2) - h * L) / (Wb * L)
        b3 = m2 * h2 / L
        # m1·ẍ1 − μ1(a1ẍ1 + b1ẍ2) − μ2(a2ẍ1 + b2ẍ2) = μ1B1 + μ2B2 − f_x
        # mA·ẍ2 − μ3·b3·ẍ2 = f_x + μ3·B3
        A11 = m1 - mu1 * a1 - mu2 * a2
        A12 = -mu1 * b1 - mu2 * b2
        A22 = self.mA - mu3 * b3
        ax2 = (fxw + mu3 * B3) / A22
        ax1 = (mu1 * B1 + mu2 * B2 - fxw - A12 * ax2) / A11
        FN1 = max(0.0, B1 + a1 * ax1 + b1 * ax2)
        FN2 = max(0.0, B2 + a2 * ax1 + b2 * ax2)
        FN3 = max(0.0, B3 + b3 * ax2)
        return FN1, FN2, FN3, ax1, ax2

    # --------------------------------------------------------- linear model
    def vertical_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M, C, K of the linearised vertical model (z1, θ1, z2, θ2, z3, z4), written out.

        All contacts engaged, small angles, the longitudinal coordinates held (paper
        Eqs. 9-14; the PUHS acts vertically as the spring k3·Σ n_iz² between the nose wheel
        and the seat at z1 + l2·θ1). With a_s the coordinate vector of each spring's
        deflection, K = Σ k_s·a_s·a_sᵀ, C likewise::

            tug front tyre  a = (1, −l1, 0, 0, 0, 0)      k1, c1
            tug rear tyre   a = (1,  lr, 0, 0, 0, 0)      k2, c2
            PUHS            a = (−1, −l2, 0, 0, 1, 0)     k3·(sin²α1 + sin²α2 + 1), c3·(...)
            NLG strut       a = (0, 0, −1, l4, 1, 0)      k1r, c1r
            MLG strut       a = (0, 0, −1, −l5, 0, 1)     k2r, c2r
            main tyre       a = (0, 0, 0, 0, 0, 1)        k4, c4

        M = diag(m1, J1, m2, J2, m3, m4). The paper-literal variant's Eq. 14 sign makes K
        unsymmetric (row z4 uses a = (0, 0, −1, +l5, 0, 1)).
        """
        sv = sum(nz * nz for _, nz in self.normals)
        springs = [
            ((1, -self.l1, 0, 0, 0, 0), self.k1, self.c1),
            ((1, self.lr, 0, 0, 0, 0), self.k2, self.c2),
            ((-1, -self.l2, 0, 0, 1, 0), self.k3 * sv, self.c3 * sv),
            ((0, 0, -1, self.l4, 1, 0), self.k1r, self.c1r),
            ((0, 0, -1, -self.l5, 0, 1), self.k2r, self.c2r),
            ((0, 0, 0, 0, 0, 1), self.k4, self.c4),
        ]
        K = np.zeros((6, 6))
        C = np.zeros((6, 6))
        for a, k, c in springs:
            a = np.asarray(a, dtype=float)
            K += k * np.outer(a, a)
            C += c * np.outer(a, a)
        if self.paper_literal:
            a_row = np.array([0, 0, -1, self.l5, 0, 1], dtype=float)   # Eq. 14's deflection
            K[5, :] = self.k4 * np.eye(6)[5] + self.k2r * a_row
            C[5, :] = self.c4 * np.eye(6)[5] + self.c2r * a_row
        M = np.diag([self.m1, self.J1, self.m2, self.J2, self.m3, self.m4])
        return M, C, K

    def numerical_vertical_matrices(self, y0=None, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """(K, C) of the full nonlinear right-hand side by central differences about ``y0``
        (default: at rest at the nominal geometry), restricted to the vertical coordinates:
        K_ij = −m_i·∂(q̈_i)/∂q_j, C_ij = −m_i·∂(q̈_i)/∂q̇_j.

        Parameters
        ----------
        y0 : array_like, optional
            State about which to differentiate (default: zeros, at rest at the nominal geometry).
        eps : float, optional
            Central-difference step [m, rad, m/s or rad/s].
        """
        y0 = np.zeros(N_STATE) if y0 is None else np.asarray(y0, dtype=float)
        M, _, _ = self.vertical_matrices()
        idx = [I[n] for n in VERTICAL]
        K = np.zeros((6, 6))
        C = np.zeros((6, 6))
        for j, col in enumerate(idx):
            for mat, off in ((K, 0), (C, NQ)):
                yp, ym = y0.copy(), y0.copy()
                yp[col + off] += eps
                ym[col + off] -= eps
                d = (self.rhs(0.0, yp) - self.rhs(0.0, ym)) / (2 * eps)
                mat[:, j] = -np.diag(M) * d[[NQ + i for i in idx]]
        return K, C

    def state_matrix(self, y0, eps_rel: float = 1e-6) -> np.ndarray:
        """∂f/∂y of the full right-hand side at ``y0`` (central differences).

        Parameters
        ----------
        y0 : array_like
            State vector (:data:`STATE` order).
        eps_rel : float, optional
            Step relative to max(1, |y0_j|) [-].
        """
        y0 = np.asarray(y0, dtype=float)
        A = np.zeros((N_STATE, N_STATE))
        for j in range(N_STATE):
            e = eps_rel * max(1.0, abs(y0[j]))
            yp, ym = y0.copy(), y0.copy()
            yp[j] += e
            ym[j] -= e
            A[:, j] = (self.rhs(0.0, yp) - self.rhs(0.0, ym)) / (2 * e)
        return A


def natural_frequencies(M: np.ndarray, K: np.ndarray, C: np.ndarray | None = None) -> dict[str, list[float]]:
    """Undamped natural frequencies [Hz] from det(K − ω²M) = 0 and, with C, the damped
    ones |Im s|/2π with damping ratios −Re s/|s| of the oscillatory roots of
    det(M·s² + C·s + K) = 0 (both ascending).

    Parameters
    ----------
    M, K : ndarray
        Mass [kg, kg·m²] and stiffness [N/m, N·m/rad] matrices.
    C : ndarray, optional
        Damping matrix [N·s/m, N·m·s/rad]; None: undamped frequencies only.

    Returns
    -------
    dict
        ``undamped_Hz``; with C also ``damped_Hz``, ``damping_ratio`` and ``eigenvalues``
        (real and imaginary parts [1/s]).
    """
    w2 = np.linalg.eigvals(np.linalg.solve(M, K))
    f_und = np.sort(np.sqrt(np.clip(w2.real, 0.0, None)) / (2 * math.pi))
    out: dict[str, list[float]] = {"undamped_Hz": [float(f) for f in f_und]}
    if C is not None:
        n = M.shape[0]
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        s = np.linalg.eigvals(A)
        osc = s[s.imag > 1e-9]
        order = np.argsort(osc.imag)
        osc = osc[order]
        out["damped_Hz"] = [float(v.imag / (2 * math.pi)) for v in osc]
        out["damping_ratio"] = [float(-v.real / abs(v)) for v in osc]
        out["eigenvalues"] = [[float(v.real), float(v.imag)] for v in s]
    return out


# ------------------------------------------------- the engine of the run loop
class _NullEstimator:
    """Stands in for the UKF when the controller does not need it (open-loop runs)."""

    def step(self, *args, **kwargs):
        return None


def null_estimator_factory(params, period, statics):
    """An estimator factory whose estimator returns None (no estimate).

    Parameters
    ----------
    params : Params
        Ignored.
    period : float
        Ignored (control period [s]).
    statics : object
        Ignored.
    """
    return _NullEstimator()


def default_estimator_factory():
    """``estimator.make_estimator`` for a continuous-time plant (no accelerometer window
    lag, ``sensors.accel_delay``)."""
    return lambda params, period, statics: make_estimator(params, period, statics, accel_delay=0.0)


def _as_torque_fn(spec) -> Callable[[float], tuple[float, float]] | None:
    """A prescribed tug brake torque: None, a constant pair (T_front, T_rear) [N·m] applied
    from brake onset, or a callable of the time since onset [s] returning the pair."""
    if spec is None:
        return None
    if callable(spec):
        return spec
    tf, tr = (float(v) for v in spec)
    if not (math.isfinite(tf) and math.isfinite(tr)) or tf < 0 or tr < 0:
        raise ParamError(f"prescribed tug brake torques must be finite and >= 0, got {spec!r}")
    return lambda s: (tf, tr) if s >= -1e-9 else (0.0, 0.0)


class JacobianCache:
    """∂f/∂y by forward differences, reused at the start of the next control period.

    ``solve_ivp`` restarts at every period (the inputs are held piecewise constant), and
    Radau and BDF evaluate a fresh Jacobian at each start: 22 right-hand sides and a
    restart overhead every 10 ms. The Jacobian of the end of the previous period is
    returned for that first request instead (:meth:`reuse`); every later request (the
    integrator's own, when Newton converges slowly) is computed afresh. The wheel
    angles φ3..φ5 enter nothing, so their columns are zero and not evaluated.

    Parameters
    ----------
    model : AnalyticModel
        The model whose :meth:`AnalyticModel.rhs` is differentiated.
    """

    def __init__(self, model: "AnalyticModel"):
        self.model = model
        self.J: np.ndarray | None = None
        self._reuse = False
        self.evaluations = 0
        self.cols = [j for j in range(N_STATE) if not (I["phi3"] <= j <= I["phi5"])]

    def reuse(self) -> None:
        """Let the next request return the last Jacobian (call before each period)."""
        self._reuse = self.J is not None

    def __call__(self, t: float, y) -> np.ndarray:
        if self._reuse:
            self._reuse = False
            return self.J
        f0 = self.model.rhs(t, y)
        J = np.zeros((N_STATE, N_STATE))
        for j in self.cols:
            h = 1.5e-8 * max(1.0, abs(y[j]))
            yp = np.array(y, dtype=float)
            yp[j] += h
            J[:, j] = (self.model.rhs(t, yp) - f0) / h
        self.evaluations += 1
        self.J = J
        return J


@dataclass
class SolverStats:
    """The ``solve_ivp`` statistics of a run, summed over its control periods.

    Attributes
    ----------
    nfev : int
        Right-hand side evaluations.
    njev : int
        Jacobian evaluations.
    nlu : int
        LU decompositions.
    periods : int
        Control periods integrated.
    integrate_s : float
        Wall time spent in ``solve_ivp`` [s].
    """

    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    periods: int = 0
    integrate_s: float = 0.0


class AnalyticPhysics:
    """The analytic model as a :class:`.physics.Physics`: the ODE integrated period by period.

    Each :meth:`advance` integrates :meth:`AnalyticModel.rhs` over one control period with
    ``solve_ivp`` (the inputs held), starting with the last period's final step size and,
    for Radau and BDF, its Jacobian (:class:`JacobianCache`). The readouts are
    :meth:`AnalyticModel.evaluate` at the period's end.

    Parameters
    ----------
    am : AnalyticModel
        The model (its inputs are set by :meth:`set_inputs`).
    method : str, optional
        ``solve_ivp`` method (implicit: Radau, BDF or LSODA; default :data:`DEFAULT_METHOD`).
    rtol : float, optional
        ``solve_ivp`` relative tolerance [-] (default :data:`DEFAULT_RTOL`).
    atol : float or array_like, optional
        ``solve_ivp`` absolute tolerance in each state's unit (default None: per state,
        1e-7 m or rad positions (1e-3 rad wheel angles), 1e-6 m/s or rad/s velocities
        (1e-4 rad/s wheel spins), 1e-9 m bristles).
    reuse_jacobian : bool
        Radau/BDF: start each period with the previous period's Jacobian.
    force_sample_lag : float
        Read the force signals (Ft, F_GF, PUHS contacts, tyre loads, forces, brake torques)
        from the state this long [s] before each period's end, as MuJoCo's callbacks see
        them (one ``sim.timestep`` before the sample); 0: everything at the sample time.
    """

    def __init__(self, am: AnalyticModel, *, method: str = DEFAULT_METHOD, rtol: float = DEFAULT_RTOL,
                 atol=None, reuse_jacobian: bool = True, force_sample_lag: float = 0.0):
        self.am = am
        sp = am.params.sim
        self.period = sp.timestep * sp.control_substeps
        self.method, self.rtol = method, rtol
        self.atol = _default_atol() if atol is None else atol
        self.force_sample_lag = force_sample_lag
        self.y = am.initial_state()
        self.stats = SolverStats()
        # A 25x25 dense LU is faster than scipy's sparse path (jac_sparsity), measured.
        self.jac = JacobianCache(am) if (method in ("Radau", "BDF") and reuse_jacobian) else None
        self.first_step = None
        self.t = 0.0
        self.k = 0                       # control periods integrated
        self.out: dict[str, Any] = {}

    @contextlib.contextmanager
    def stepping(self) -> Iterator[None]:
        """Nothing to install; on entry the signals of the initial state."""
        self.out = self.am.evaluate(self.t, self.y)
        yield

    def set_inputs(self, tug_caps, scales, main_slip: float, main_cap: float) -> None:
        """The :class:`Inputs` held over the next period (:meth:`.physics.Physics.set_inputs`).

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
        if main_slip >= 0.0:
            self.am.inputs = Inputs(caps=[tug_caps[0], tug_caps[1], 0.0], scales=list(scales),
                                    servo_slip=main_slip, servo_cap=main_cap)
        else:
            self.am.inputs = Inputs(caps=[tug_caps[0], tug_caps[1], main_cap], scales=list(scales))

    def advance(self) -> str:
        """One period of ``solve_ivp``; ``""`` or why it failed."""
        am, period = self.am, self.period
        k = self.k + 1
        t1 = k * period          # the period grid exactly (the MuJoCo side snaps its clock to it)
        t_int = time.perf_counter()
        opts = {}
        if self.jac is not None:
            self.jac.reuse()
            opts["jac"] = self.jac
        lag = self.force_sample_lag
        try:
            sol = solve_ivp(am.rhs, (self.t, t1), self.y, method=self.method, rtol=self.rtol, atol=self.atol,
                            first_step=self.first_step, dense_output=lag > 0.0, **opts)
        except Exception as exc:      # noqa: BLE001 - reported with the time
            return f"{type(exc).__name__}: {exc}"
        stats = self.stats
        stats.integrate_s += time.perf_counter() - t_int
        stats.nfev += sol.nfev
        stats.njev += sol.njev if self.jac is None else 0
        stats.nlu += sol.nlu
        stats.periods += 1
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            return f"solve_ivp: {sol.message}"
        if am.off_runway:
            return "a wheel left the runway profile (runway too short for this run)"
        if sol.t.size >= 2:
            self.first_step = float(min(max(sol.t[-1] - sol.t[-2], 1e-7), period))
        self.y = sol.y[:, -1].copy()
        self.t = t = t1
        self.k = k
        out = am.evaluate(t, self.y)
        if lag > 0.0:
            lagged = am.evaluate(t - lag, sol.sol(max(t - lag, sol.t[0])))
            for key in ("Ft", "F_GF", "contact", "F_n", "F_N", "F_x", "tau_b"):
                out[key] = lagged[key]
            out["v"] = lagged["v"]
        self.out = out
        return ""

    @property
    def time(self) -> float:
        """The end of the last period integrated [s] (on the period grid)."""
        return self.t

    def speeds(self) -> tuple[float, float]:
        """Tug and aircraft speeds ẋ1, ẋ2 [m/s]."""
        y = self.y
        return float(y[I["vx1"]]), float(y[I["vx2"]])

    def wheel_spins(self) -> tuple[float, float, float]:
        """Absolute wheel spins ω3, ω4, ω5 [rad/s]."""
        return self.out["omega"]

    def normal_loads(self) -> tuple[float, float, float]:
        """The tyre loads the friction model uses [N] (paper-literal: Eqs. 6-8)."""
        return tuple(self.out["F_N"])

    def wheel_x(self) -> tuple[float, float, float]:
        """World x of the three wheel centres [m] at the period's end (:meth:`AnalyticModel.wheel_x`)."""
        return self.am.wheel_x(self.y)

    def antiskid_load(self) -> float:
        """The main tyre's spring load [N]."""
        return self.out["F_n"][2]

    def clamp_force(self) -> float:
        """The towing force on the nose wheel [N] (the model's world-horizontal Ft)."""
        return float(self.out["Ft"])

    def record(self, columns: dict[str, np.ndarray], k: int) -> None:
        """Row ``k`` of the columns the analytic model has (same meaning as MuJoCo's).

        Parameters
        ----------
        columns : dict of str to ndarray
            The result's columns by name.
        k : int
            The row to write (0: the initial state).
        """
        am, c, t, y, out = self.am, columns, self.t, self.y, self.out
        c["time_s"][k] = t
        c["ft_N"][k] = out["Ft"]
        c["fgf_N"][k] = out["F_GF"]
        c["puhs_front_N"][k], c["puhs_rear_N"][k], c["puhs_base_N"][k] = out["contact"]
        c["tug_speed_mps"][k] = y[I["vx1"]]
        c["aircraft_speed_mps"][k] = y[I["vx2"]]
        c["tug_x_m"][k] = y[I["x1"]]
        c["aircraft_x_m"][k] = y[I["x2"]]
        c["tug_z_m"][k] = y[I["z1"]]
        c["tug_pitch_rad"][k] = y[I["th1"]]
        c["aircraft_z_m"][k] = y[I["z2"]]
        c["aircraft_pitch_rad"][k] = y[I["th2"]]
        c["nlg_strut_m"][k] = out["strut"][0]
        c["mlg_strut_m"][k] = out["strut"][1]
        # the MuJoCo joint coordinates (wheel hinges relative to their carrier)
        th1 = y[I["th1"]]
        for name, val in (("tug_x", y[I["x1"]]), ("tug_z", y[I["z1"]]), ("tug_pitch", th1),
                          ("tug_front_wheel_spin", y[I["phi3"]] - th1), ("tug_rear_wheel_spin", y[I["phi4"]] - th1),
                          ("aircraft_x", y[I["x2"]]), ("aircraft_z", y[I["z2"]]), ("aircraft_pitch", y[I["th2"]]),
                          ("nlg_z", y[I["z3"]]), ("mlg_z", y[I["z4"]]), ("main_wheel_spin", y[I["phi5"]])):
            key = f"qpos_{name}"
            if key in c:
                c[key][k] = val
        R = (am.R1, am.R1, am.R2)
        v_eps = am.params.tug_tire.v_eps
        for j, name in enumerate(WHEELS):
            v = out["v"][j]
            c[f"{name}_slip"][k] = (v - out["omega"][j] * R[j]) / v if v > v_eps else 0.0
            c[f"{name}_normal_load_N"][k] = out["F_N"][j]
            c[f"{name}_braking_force_N"][k] = -out["F_x"][j]
            c[f"{name}_brake_torque_Nm"][k] = -out["tau_b"][j]
            c[f"{name}_omega_radps"][k] = out["omega"][j]
            c[f"{name}_bristle_m"][k] = out["bristle"][j]

    def meta(self, periods: int) -> dict[str, Any]:
        """The variant, the solver and its statistics, and the model's statics.

        Parameters
        ----------
        periods : int
            Number of control periods the run completed (unused: the solver counts them).

        Returns
        -------
        dict
            ``model``, ``paper_literal``, ``method``, ``rtol``, ``control_period_s``,
            ``nfev``, ``njev``, ``nlu``, ``integrate_s`` and ``statics``.
        """
        am, stats = self.am, self.stats
        if self.jac is not None:
            stats.njev = self.jac.evaluations
        return {"model": "analytic", "paper_literal": bool(am.paper_literal), "method": self.method,
                "rtol": self.rtol, "control_period_s": self.period, "nfev": stats.nfev, "njev": stats.njev,
                "nlu": stats.nlu, "integrate_s": stats.integrate_s, "statics": am.statics.as_dict()}
