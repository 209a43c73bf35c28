"""The closed-form statics of a parameter set: the static loads of its geometry [N] and the
lengths they set [m] (:func:`statics`).

Pure arithmetic on :mod:`aeotts_mj.core.params` (no MuJoCo): the MuJoCo model builds its home
keyframe on these loads (:mod:`aeotts_mj.engines.model`, which re-exports them), the tuning
experiment takes its wheel load from them (:mod:`aeotts_mj.control.tune`), and the estimator and
the analytic model are given them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aeotts_mj.core.params import G, Params

__all__ = ["Statics", "statics", "rigid_start"]


@dataclass(frozen=True)
class Statics:
    """Closed-form static loads of the parameter set's geometry [N] and derived lengths [m].

    Aircraft: the sprung mass m2 rests on the two struts in the ratio of its CG
    distances; the unsprung masses add their own weight below the struts:

        W_nose = (m2·l5/(l4+l5) + m3)·g,   W_main = (m2·l4/(l4+l5) + m4)·g

    PUHS: the horizontal clamp preload P on each baffle gives normal forces
    N1 = P/cos α1, N2 = P/cos α2; the baseplate carries the rest of W_nose:
    N3 = W_nose − N1·sin α1 − N2·sin α2. All three contact normals pass through the
    nose wheel centre, so the PUHS load acts on the tug at the seat, l2 behind its CG.

    Tug (moments about the rear axle, l1 + lr apart):

        F_front = (m1·g·lr + W_nose·l3)/(l1 + lr),   F_rear = m1·g + W_nose − F_front

    Parameters
    ----------
    tug_front, tug_rear : float
        Static loads on the tug's front and rear axle F_front, F_rear [N].
    puhs : float
        Load the nose wheel puts on the PUHS, W_nose [N].
    main_gear : float
        Load on the main-gear tyres, W_main [N].
    nlg_strut, mlg_strut : float
        Sprung mass's loads on the nose and main struts (without the unsprung masses) [N].
    baffle_front, baffle_rear, baseplate : float
        Contact normal forces N1, N2, N3 of the PUHS [N].
    nose_wheel_centre_height : float
        Height of the nose wheel centre above the runway [m].
    tug_front_free_radius, tug_rear_free_radius, main_free_radius : float
        Unloaded radius of each tyre: the loaded radius plus its static deflection [m].
    """

    tug_front: float
    tug_rear: float
    puhs: float
    main_gear: float
    nlg_strut: float
    mlg_strut: float
    baffle_front: float
    baffle_rear: float
    baseplate: float
    nose_wheel_centre_height: float
    tug_front_free_radius: float
    tug_rear_free_radius: float
    main_free_radius: float

    def as_dict(self) -> dict[str, float]:
        """Every field as ``{name: float}`` [N or m, as the field]."""
        return {k: float(v) for k, v in self.__dict__.items()}


def statics(p: Params) -> Statics:
    """The closed-form statics of ``p`` (see :class:`Statics`).

    Parameters
    ----------
    p : Params
        The parameter set.
    """
    t, a, gr, pu = p.tug, p.aircraft, p.gear, p.puhs
    span = a.cg_to_nose_wheel + a.cg_to_main_wheel
    nlg_strut = a.mass * G * a.cg_to_main_wheel / span
    mlg_strut = a.mass * G * a.cg_to_nose_wheel / span
    w_nose = nlg_strut + gr.nlg_unsprung_mass * G
    w_main = mlg_strut + gr.mlg_unsprung_mass * G
    a1, a2 = math.radians(pu.front_angle), math.radians(pu.rear_angle)
    n1 = pu.clamp_preload / math.cos(a1)
    n2 = pu.clamp_preload / math.cos(a2)
    n3 = w_nose - n1 * math.sin(a1) - n2 * math.sin(a2)
    wheelbase = t.cg_to_front_axle + t.cg_to_rear_axle
    front = (t.mass * G * t.cg_to_rear_axle + w_nose * t.nose_wheel_to_rear_axle) / wheelbase
    rear = t.mass * G + w_nose - front
    return Statics(
        tug_front=front, tug_rear=rear, puhs=w_nose, main_gear=w_main,
        nlg_strut=nlg_strut, mlg_strut=mlg_strut,
        baffle_front=n1, baffle_rear=n2, baseplate=n3,
        nose_wheel_centre_height=a.nose_lift_height + a.nose_wheel_radius,
        tug_front_free_radius=t.wheel_radius + front / t.front_tire_stiffness,
        tug_rear_free_radius=t.wheel_radius + rear / t.rear_tire_stiffness,
        main_free_radius=gr.main_wheel_radius + w_main / gr.main_tire_stiffness,
    )


def rigid_start(q_front: float, q_rear: float, q_main: float, l_front: float, l_rear: float,
                l_nose: float, l_main: float, seat: tuple[float, float]) -> tuple[float, ...]:
    r"""A rigid-train first guess of the equilibrium on a runway: Newton's start for the
    MuJoCo plant (``plant.Plant.start_on_road``) and the analytic model
    (``analytic.AnalyticModel.equilibrium``), each of which then solves its own equations.

    Every wheel is lifted by its road height ``q_front``, ``q_rear``, ``q_main`` [m] with
    the springs as at the level-runway geometry (small angles), so that no contact is
    unloaded on a steep profile: the tug pitches by θ1 = (q_r − q_f)/(l_f + l_r) about its
    front axle (``l_front``, ``l_rear``: tug CG to the axles [m]), the nose wheel goes where
    the tilted seat is (``seat``: its (x, z) from the tug CG [m], rotated exactly: a stiff
    clamp's pre-compression can be nanometres), and the aircraft pitches by θ2 = (q_m −
    z3)/(l_n + l_m) (``l_nose``, ``l_main``: aircraft CG to the gears [m]).

    Parameters
    ----------
    q_front, q_rear, q_main : float
        Road heights under the tug's front and rear wheels and the main wheel [m].
    l_front, l_rear : float
        Tug CG to its front and rear axle [m].
    l_nose, l_main : float
        Aircraft CG to the nose and main gear [m].
    seat : tuple of (float, float)
        The PUHS seat's (x, z) from the tug CG [m].

    Returns
    -------
    tuple of float
        (dx_seat, z1, θ1, z2, θ2, z3, z_main): the seat's horizontal shift [m], the tug's
        height [m] and pitch [rad], the fuselage's height [m] and pitch [rad], the nose and
        main gear heights [m].
    """
    th1 = (q_rear - q_front) / (l_front + l_rear)
    z1 = q_front + l_front * th1
    sx, sz = seat
    c, s = math.cos(th1), math.sin(th1)
    dx_seat, dz_seat = (c - 1.0) * sx + s * sz, -s * sx + (c - 1.0) * sz
    z3 = z1 + dz_seat
    th2 = (q_main - z3) / (l_nose + l_main)
    return dx_seat, z1, th1, z3 + l_nose * th2, th2, z3, q_main
