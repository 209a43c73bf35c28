r"""Quasi-static estimation of the tug's axle loads and the nose load on its clamp (issue 18, item 2).

From the static loads (``laws/statics.py``), the load transfer implied by the estimated
decelerations a1 (tug), a2 (aircraft) and the clamp force Ft, and optionally a measured
tyre (or suspension) deflection of each tug axle, fused with the model value by their
variances. MuJoCo-free (control layer: core and laws only).

Geometry and signs (``engines/analytic.py``, ``laws/statics.py``)
---------------------------------------------------------------
x forward, z up, moments about +y (front down positive); a1, a2 < 0 when braking; Ft > 0
when the tug pulls the aircraft forward; F_GF > 0 the clamp carrying the nose wheel. The
clamp force (Ft, F_GF) acts on the nose wheel at its centre, h_n = h1 + r_n above the
runway (``AircraftParams.nose_lift_height`` + ``nose_wheel_radius``), l2 behind the tug CG,
and its reaction on the tug at the same point. The tug (mass m1 with its wheels, CG at
height h, l1 behind the front axle, lr ahead of the rear, l3 = lr − l2 from the seat to
the rear axle) and the aircraft (sprung m2 at h2, l4 behind the nose gear and l5 ahead of
the main gear; unsprung m3 at the nose wheel centre, m4 at the main axle, R2 high) are
rigid and in quasi-static balance with their d'Alembert forces −m·a at their CG heights.

*Aircraft*, moments about the main-gear contact, and the vertical balance::

    F_GF = m3·g + (l5·m2·g − a2·(h2·m2 + h_n·m3 + R2·m4) + h_n·Ft)/(l4 + l5)          (1)
    F_N3 = (m2 + m3 + m4)·g − F_GF

*Tug*, moments about the point on the runway below its CG (the tyre forces act there, on
the runway, and the longitudinal balance m1·a1 = −F1 − F2 − Ft removes them), and the
vertical balance::

    l1·F_N1 − lr·F_N2 = −h·m1·a1 − h_n·Ft − l2·F_GF
    F_N1 + F_N2      = m1·g + F_GF
    ⇒ F_N1 = (lr·m1·g + l3·F_GF − h·m1·a1 − h_n·Ft)/(l1 + lr),   F_N2 = m1·g + F_GF − F_N1  (2)

At a1 = a2 = Ft = 0 these are exactly ``statics(params)``'s tug_front, tug_rear, puhs and
main_gear. A deceleration loads the tug's front axle (−h·m1·a1) and the clamp (the
aircraft's −a2·h2·m2, the paper's large load transfer with its h2 = 10 m); a pull Ft
unloads the tug's front.

Left out, all small against the loads' tens of kN: the wheels' spin inertia in the tug's
pitch balance (2·J3·|a1|/R1 ≈ 120 N·m at 3 m/s², 30 N of load), the pitch angles (cos θ
≈ 1 − 1e-5), and the vertical and pitch accelerations: the bounce of the tug on its tyres
over the runway's roughness, which is the estimate's error (``LoadEstimatorParams``:
model_std_*, measured on MuJoCo stops).

The aircraft's pitch mode (the nose load is not quasi-static)
-------------------------------------------------------------
With the paper preset the aircraft's nose rests on a soft strut (k1r = 2e5 N/m) 16 m from
the main gear, under a CG 10 m high: the pitch mode about the main gear has
ω_n = L·√(k_n/J_m) = 3.2 rad/s (0.50 Hz) and ζ = c1r·L²/(2·√(k_n·L²·J_m)) = 0.085, with
k_n the strut in series with the clamp's two baffles and the tug's tyres, J_m = J2 +
m2·l5² and L = l4 + l5. A braking stop lasts 2.5–3 s, one or two periods of it: measured on
the MuJoCo standard stop, the quasi-static F_GF of (1) is 111 kN rms off the plant's
(the fuselage pitches by 0.125 rad, the strut travels 1.5 m). :class:`LoadEstimator`
therefore passes the transfer ΔF_GF,qs = F_GF,qs − F_GF,0 through that mode (a spring-damper
pitch about the main gear, its force k·L·θ + c·L·θ̇ at the nose)::

    ΔF_GF(s) = (ω_n² + 2ζω_n·s)/(s² + 2ζω_n·s + ω_n²) · ΔF_GF,qs(s)                   (4)

integrated with :data:`PITCH_SUBSTEPS` semi-implicit Euler steps per period, and puts the
result into (2). That brings the clamp's RMSE to 29 kN and the tug's axles' to 15 and 21
kN (from 43 and 70 kN) on that stop; what is left is the heave–pitch coupling of the
fuselage and the tug's own bounce, which this one-mode model does not have.

Variances and the deflection
----------------------------
The model's variance of each load is its unmodelled dynamic part σ_m² plus the input
variances propagated through the (linear) gradients of (1)–(2). A measured deflection δ of
a tug tyre gives F_d = k·δ (k the tyre's radial stiffness; its damping term c·δ̇ is under
100 N) with σ_d = k·σ_δ. The two are fused by their variances (the minimum-variance
unbiased combination of two independent estimates)::

    F̂ = (F_m/σ_m² + F_d/σ_d²)/(1/σ_m² + 1/σ_d²),      σ̂² = 1/(1/σ_m² + 1/σ_d²)         (3)

Compiled step
-------------
:meth:`LoadEstimator.step` runs as one numba call a period (:func:`_load_step`: the checks,
(1)–(4) and the fusion (3), the same operations in the same order as the Python code, which
share :func:`_quasi_static`, :func:`_pitch_advance` and :func:`fuse` with it, so bit for bit
the same loads; ``tests/test_loads.py``), built on first use by :mod:`aeotts_mj.core.compiled`
(``@njit(cache=True)``; ``AEOTTS_KERNEL=python`` or no numba: the Python code, the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aeotts_mj.core import compiled as jit
from aeotts_mj.core.params import G, LoadEstimatorParams, Params

__all__ = ["PITCH_SUBSTEPS", "LoadGeometry", "geometry", "pitch_mode", "LoadEstimate", "quasi_static_loads",
           "load_gradients", "fuse", "LoadEstimator", "compiled_loads_available"]

PITCH_SUBSTEPS = 10
"""Semi-implicit Euler steps of the pitch-mode filter (4) per control period: 1 ms at 100 Hz,
ω_n·h = 3e-3, far inside the method's stability limit (2) and accurate to ≈ (ω_n·h)²."""


@dataclass(frozen=True)
class LoadGeometry:
    """Masses [kg], lengths [m] and g [m/s²] of the quasi-static balance (module docstring).

    Attributes
    ----------
    m1, m2, m3, m4 : float
        Tug (with wheels), aircraft sprung, NLG unsprung and MLG unsprung masses [kg].
    h, h2, h_n, R2 : float
        Heights of the tug CG, the aircraft CG, the nose wheel centre and the main axle [m].
    l1, lr, l2, l3 : float
        Tug CG to front axle, to rear axle, to the clamp seat; seat to rear axle [m].
    l4, l5 : float
        Aircraft CG to nose and main gear [m].
    k1, k2 : float
        Tug front and rear tyre radial stiffness [N/m].
    g : float
        Gravitational acceleration [m/s²].
    """

    m1: float
    m2: float
    m3: float
    m4: float
    h: float
    h2: float
    h_n: float
    R2: float
    l1: float
    lr: float
    l2: float
    l3: float
    l4: float
    l5: float
    k1: float
    k2: float
    g: float = G


def geometry(p: Params) -> LoadGeometry:
    """The :class:`LoadGeometry` of a parameter set.

    Parameters
    ----------
    p : Params
        The parameter set.
    """
    t, a, gr = p.tug, p.aircraft, p.gear
    return LoadGeometry(m1=t.mass, m2=a.mass, m3=gr.nlg_unsprung_mass, m4=gr.mlg_unsprung_mass,
                        h=t.cg_height, h2=a.cg_height, h_n=a.nose_lift_height + a.nose_wheel_radius,
                        R2=gr.main_wheel_radius, l1=t.cg_to_front_axle, lr=t.cg_to_rear_axle,
                        l2=t.cg_to_nose_wheel, l3=t.nose_wheel_to_rear_axle, l4=a.cg_to_nose_wheel,
                        l5=a.cg_to_main_wheel, k1=t.front_tire_stiffness, k2=t.rear_tire_stiffness)


def pitch_mode(p: Params) -> tuple[float, float]:
    """(ω_n [rad/s], ζ [-]) of the aircraft's pitch about its main gear on the nose strut, (4).

    k_n = 1/(1/k1r + 1/(2·k3) + 1/(k1 + k2)) (strut, the clamp's two baffles, the tug's
    tyres in series), J_m = J2 + m2·l5², L = l4 + l5: ω_n = √(k_n·L²/J_m),
    ζ = c1r·L²/(2·√(k_n·L²·J_m)).

    Parameters
    ----------
    p : Params
        The parameter set.
    """
    g, a, t = p.gear, p.aircraft, p.tug
    kn = 1.0 / (1.0 / g.nlg_stiffness + 1.0 / (2.0 * p.puhs.contact_stiffness)
                + 1.0 / (t.front_tire_stiffness + t.rear_tire_stiffness))
    L = a.cg_to_nose_wheel + a.cg_to_main_wheel
    Jm = a.pitch_inertia + a.mass * a.cg_to_main_wheel ** 2
    k_th = kn * L * L
    return math.sqrt(k_th / Jm), g.nlg_damping * L * L / (2.0 * math.sqrt(k_th * Jm))


def quasi_static_loads(geo: LoadGeometry, a1: float, a2: float, Ft: float) -> tuple[float, float, float, float]:
    r"""The quasi-static loads (1)–(2) [N]: tug front F_N1, tug rear F_N2, clamp F_GF, main gear F_N3.

    .. math:: F_{GF} = m_3 g + \frac{l_5 m_2 g - a_2 (h_2 m_2 + h_n m_3 + R_2 m_4) + h_n F_t}{l_4 + l_5}

    .. math:: F_{N1} = \frac{l_r m_1 g + l_3 F_{GF} - h\,m_1 a_1 - h_n F_t}{l_1 + l_r},\quad
              F_{N2} = m_1 g + F_{GF} - F_{N1},\quad F_{N3} = (m_2 + m_3 + m_4) g - F_{GF}

    Parameters
    ----------
    geo : LoadGeometry
        Masses and lengths.
    a1, a2 : float
        Tug and aircraft accelerations, < 0 braking [m/s²].
    Ft : float
        Clamp (towing) force, > 0 when the tug pulls [N].
    """
    return _quasi_static(a1, a2, Ft, geo.m1, geo.m2, geo.m3, geo.m4, geo.h, geo.h2, geo.h_n, geo.R2, geo.l1,
                         geo.lr, geo.l3, geo.l4, geo.l5, geo.g)


def _quasi_static(a1, a2, Ft, m1, m2, m3, m4, h, h2, h_n, R2, l1, lr, l3, l4, l5, g):
    """:func:`quasi_static_loads` on plain floats (the geometry as arguments), written once
    for the Python code and the compiled step (``core.compiled``: registered jitable)."""
    L = l4 + l5
    fgf = m3 * g + (l5 * m2 * g - a2 * (h2 * m2 + h_n * m3 + R2 * m4) + h_n * Ft) / L
    W = l1 + lr
    front = (lr * m1 * g + l3 * fgf - h * m1 * a1 - h_n * Ft) / W
    rear = m1 * g + fgf - front
    main = (m2 + m3 + m4) * g - fgf
    return front, rear, fgf, main


def load_gradients(geo: LoadGeometry) -> tuple[tuple[float, float, float], ...]:
    """∂(F_N1, F_N2, F_GF)/∂(a1, a2, Ft) of (1)–(2): three rows of three [N·s²/m, N·s²/m, -].

    Parameters
    ----------
    geo : LoadGeometry
        Masses and lengths.
    """
    L, W = geo.l4 + geo.l5, geo.l1 + geo.lr
    dg_a2 = -(geo.h2 * geo.m2 + geo.h_n * geo.m3 + geo.R2 * geo.m4) / L
    dg_ft = geo.h_n / L
    f = (-geo.h * geo.m1 / W, geo.l3 * dg_a2 / W, (geo.l3 * dg_ft - geo.h_n) / W)
    c = (0.0, dg_a2, dg_ft)
    r = (-f[0], c[1] - f[1], c[2] - f[2])
    return f, r, c


def fuse(x_model: float, var_model: float, x_meas: float, var_meas: float) -> tuple[float, float]:
    """Minimum-variance combination of two independent estimates, (3) [their unit, its square].

    Parameters
    ----------
    x_model, x_meas : float
        The two estimates.
    var_model, var_meas : float
        Their variances, > 0 (a zero variance returns that estimate).
    """
    if var_meas <= 0.0:
        return x_meas, 0.0
    if var_model <= 0.0:
        return x_model, 0.0
    w = var_model / (var_model + var_meas)
    return x_model + w * (x_meas - x_model), var_model * var_meas / (var_model + var_meas)


@dataclass(frozen=True)
class LoadEstimate:
    """Estimated loads [N] and their variances [N²].

    Attributes
    ----------
    front, rear : float
        Tug front and rear axle loads F_N1, F_N2 [N].
    clamp : float
        Nose-wheel load on the clamp F_GF [N].
    main : float
        Aircraft main-gear load F_N3 [N] (from the vertical balance (1)).
    front_var, rear_var, clamp_var : float
        Variances of front, rear and clamp [N²].
    """

    front: float
    rear: float
    clamp: float
    main: float
    front_var: float
    rear_var: float
    clamp_var: float


class LoadEstimator:
    """The loads (1)–(4) of a parameter set, one call per control period.

    Parameters
    ----------
    p : Params
        The parameter set (geometry, masses, tyre stiffnesses).
    lp : LoadEstimatorParams
        The model and deflection standard deviations.
    period : float
        Control period [s], the step of the pitch-mode filter (4).
    dynamic : bool, optional
        Pass the clamp's load transfer through the aircraft's pitch mode (4) (default);
        False gives the quasi-static (1)–(2).

    Attributes
    ----------
    compiled : bool
        Whether :meth:`step` runs the compiled step (module docstring, "Compiled step"; the
        default where numba works).
    """

    def __init__(self, p: Params, lp: LoadEstimatorParams, period: float, dynamic: bool = True):
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"load estimator: period must be finite and > 0, got {period!r}")
        self.geo = geometry(p)
        self.lp = lp
        self.grad = load_gradients(self.geo)
        self.dynamic = bool(dynamic)
        self.wn, self.zeta = pitch_mode(p)
        self.h = period / PITCH_SUBSTEPS
        self.F0 = quasi_static_loads(self.geo, 0.0, 0.0, 0.0)[2]
        self._state = np.zeros(2)      # the mode's state: ΔF_GF of the spring, and its rate (x, xdot)
        # the compiled step (_load_step, module docstring "Compiled step"): its constants and output
        geo, g = self.geo, self.grad
        self._var_d = (lp.deflection_std * geo.k1) ** 2, (lp.deflection_std * geo.k2) ** 2
        self._c = np.array([geo.m1, geo.m2, geo.m3, geo.m4, geo.h, geo.h2, geo.h_n, geo.R2, geo.l1, geo.lr, geo.l2,
                            geo.l3, geo.l4, geo.l5, geo.k1, geo.k2, geo.g, *g[0], *g[1], *g[2], lp.model_std_front,
                            lp.model_std_rear, lp.model_std_clamp, *self._var_d, self.wn, self.zeta, self.h,
                            self.F0, 1.0 if self.dynamic else 0.0, PITCH_SUBSTEPS], dtype=float)
        self._out = np.zeros(7)
        self.compiled = jit.compiled_wanted() and _load_kernel() is not None

    @property
    def x(self) -> float:
        """The pitch mode's state: ΔF_GF of its spring [N] (held in the vector the compiled step updates)."""
        return float(self._state[0])

    @x.setter
    def x(self, value: float) -> None:
        self._state[0] = value

    @property
    def xdot(self) -> float:
        """The rate of :attr:`x` [N/s]."""
        return float(self._state[1])

    @xdot.setter
    def xdot(self, value: float) -> None:
        self._state[1] = value

    def _pitch(self, dF_qs: float) -> float:
        """Advance (4) over one period with ΔF_GF,qs held; ΔF_GF at its end [N]."""
        x, v, dF = _pitch_advance(self.x, self.xdot, dF_qs, self.wn, self.zeta, self.h, PITCH_SUBSTEPS)
        self.x, self.xdot = x, v
        return dF

    def step(self, a1: float, a2: float, Ft: float, var_inputs: tuple[float, float, float] = (0.0, 0.0, 0.0),
             deflection_front: float | None = None, deflection_rear: float | None = None) -> LoadEstimate:
        """The loads for estimated accelerations and clamp force, fused with deflections where given.

        Parameters
        ----------
        a1, a2 : float
            Estimated tug and aircraft accelerations [m/s²].
        Ft : float
            Estimated clamp force [N].
        var_inputs : tuple of three float, optional
            Variances of a1 [m²/s⁴], a2 [m²/s⁴], Ft [N²] (independent).
        deflection_front, deflection_rear : float, optional
            Measured radial deflection of the tug's front / rear tyres from their free
            radius [m]; None where not measured.

        Raises
        ------
        ValueError
            A non-finite input or a negative variance.
        """
        if self.compiled and len(var_inputs) == 3:
            va1, va2, vft = var_inputs
            out = self._out
            df, dr = deflection_front, deflection_rear
            if _KERNEL[0](float(a1), float(a2), float(Ft), float(va1), float(va2), float(vft),
                          df is not None, 0.0 if df is None else float(df),
                          dr is not None, 0.0 if dr is None else float(dr), self._c, self._state, out) == 0:
                f, r, c, m, vf, vr, vc = out.tolist()
                return LoadEstimate(front=f, rear=r, clamp=c, main=m, front_var=vf, rear_var=vr, clamp_var=vc)
        # the Python code: the reference (and a bad input's error)
        vals = (a1, a2, Ft) + tuple(var_inputs)
        if not all(math.isfinite(float(x)) for x in vals):
            raise ValueError(f"load estimator: inputs must be finite, got a1={a1!r}, a2={a2!r}, Ft={Ft!r}, "
                             f"var_inputs={var_inputs!r}")
        if any(float(x) < 0.0 for x in var_inputs):
            raise ValueError(f"load estimator: var_inputs must be >= 0, got {var_inputs!r}")
        front, rear, clamp, main = quasi_static_loads(self.geo, float(a1), float(a2), float(Ft))
        if self.dynamic:
            geo = self.geo
            clamp_dyn = self.F0 + self._pitch(clamp - self.F0)
            front += geo.l3 * (clamp_dyn - clamp) / (geo.l1 + geo.lr)
            rear = geo.m1 * geo.g + clamp_dyn - front
            main += clamp - clamp_dyn
            clamp = clamp_dyn
        lp = self.lp
        var = []
        for row, sm in zip(self.grad, (lp.model_std_front, lp.model_std_rear, lp.model_std_clamp)):
            var.append(sm * sm + sum(gi * gi * vi for gi, vi in zip(row, var_inputs)))
        var_d = self._var_d
        for i, (d, k) in enumerate(((deflection_front, self.geo.k1), (deflection_rear, self.geo.k2))):
            if d is None:
                continue
            if not math.isfinite(float(d)):
                raise ValueError(f"load estimator: a deflection must be finite, got {d!r}")
            x, var[i] = fuse((front, rear)[i], var[i], k * max(float(d), 0.0), var_d[i])
            if i == 0:
                front = x
            else:
                rear = x
        return LoadEstimate(front=front, rear=rear, clamp=clamp, main=main,
                            front_var=var[0], rear_var=var[1], clamp_var=var[2])


# ------------------------------------------------ the compiled step
def _pitch_advance(x, v, dF_qs, w, z, h, n):
    """(x, ẋ, ΔF_GF) after ``n`` semi-implicit Euler steps of (4) from (x, ẋ) with ΔF_GF,qs held:
    the arithmetic of :meth:`LoadEstimator._pitch`, written once (registered jitable)."""
    for _ in range(n):
        v += h * (w * w * (dF_qs - x) - 2.0 * z * w * v)
        x += h * v
    return x, v, x + 2.0 * z / w * v


def _load_step(a1, a2, Ft, va1, va2, vft, has_df, df, has_dr, dr, c, st, out):  # pragma: no cover (runs compiled)
    """One :meth:`LoadEstimator.step` in one compiled call, the same operations in the same
    order (``tests/test_loads.py`` compares them bit for bit). ``c`` the constants
    (``LoadEstimator._c``), ``st`` the pitch mode's (x, ẋ), updated in place, ``out`` the
    :class:`LoadEstimate` fields in order. Returns 0, or 1 for a non-finite or negative input
    with nothing done (the caller runs the Python code, which raises the error)."""
    if not (math.isfinite(a1) and math.isfinite(a2) and math.isfinite(Ft) and math.isfinite(va1)
            and math.isfinite(va2) and math.isfinite(vft)):
        return 1
    if va1 < 0.0 or va2 < 0.0 or vft < 0.0:
        return 1
    if (has_df and not math.isfinite(df)) or (has_dr and not math.isfinite(dr)):
        return 1
    m1, g, l1, lr, l3 = c[0], c[16], c[8], c[9], c[11]
    front, rear, clamp, main = _quasi_static(a1, a2, Ft, m1, c[1], c[2], c[3], c[4], c[5], c[6], c[7], l1, lr,
                                             l3, c[12], c[13], g)
    if c[35] != 0.0:                      # dynamic: the clamp's transfer through the pitch mode (4)
        F0 = c[34]
        x, v, dF = _pitch_advance(st[0], st[1], clamp - F0, c[31], c[32], c[33], int(c[36]))
        st[0], st[1] = x, v
        clamp_dyn = F0 + dF
        front += l3 * (clamp_dyn - clamp) / (l1 + lr)
        rear = m1 * g + clamp_dyn - front
        main += clamp - clamp_dyn
        clamp = clamp_dyn
    # the variances: σ_m² + Σ g_i²·var_i (Python's sum: from 0, left to right)
    var0 = c[26] * c[26] + (0.0 + c[17] * c[17] * va1 + c[18] * c[18] * va2 + c[19] * c[19] * vft)
    var1 = c[27] * c[27] + (0.0 + c[20] * c[20] * va1 + c[21] * c[21] * va2 + c[22] * c[22] * vft)
    var2 = c[28] * c[28] + (0.0 + c[23] * c[23] * va1 + c[24] * c[24] * va2 + c[25] * c[25] * vft)
    if has_df:
        front, var0 = fuse(front, var0, c[14] * (0.0 if 0.0 > df else df), c[29])
    if has_dr:
        rear, var1 = fuse(rear, var1, c[15] * (0.0 if 0.0 > dr else dr), c[30])
    out[0], out[1], out[2], out[3] = front, rear, clamp, main
    out[4], out[5], out[6] = var0, var1, var2
    return 0


_C_NAMES = ("m1", "m2", "m3", "m4", "h", "h2", "h_n", "R2", "l1", "lr", "l2", "l3", "l4", "l5", "k1", "k2", "g",
            "dfront_da1", "dfront_da2", "dfront_dFt", "drear_da1", "drear_da2", "drear_dFt", "dclamp_da1",
            "dclamp_da2", "dclamp_dFt", "model_std_front", "model_std_rear", "model_std_clamp",
            "var_deflection_front", "var_deflection_rear", "wn", "zeta", "h_pitch", "F0", "dynamic", "pitch_substeps")
"""Order of the compiled step's constant vector (``LoadEstimator._c``): the :class:`LoadGeometry`,
the rows of :func:`load_gradients`, the model's standard deviations [N], the deflection's
load variances [N²], the pitch mode (ω_n [rad/s], ζ, the substep [s], the static clamp load
F0 [N]), whether it is used, and :data:`PITCH_SUBSTEPS`."""

_KERNEL = [None]          # the compiled _load_step once built (None before, False if it cannot be)


def _load_kernel():
    """:func:`_load_step` compiled (``core.compiled.compile_kernel``), or None."""
    if _KERNEL[0] is None:
        c = np.ones(len(_C_NAMES))
        _KERNEL[0] = jit.compile_kernel(
            "load estimator", _load_step,
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0.0, False, 0.0, c, np.zeros(2), np.zeros(7)),
            jitable=(_quasi_static, _pitch_advance, fuse)) or False
    return _KERNEL[0] or None


def compiled_loads_available() -> bool:
    """Whether :class:`LoadEstimator` runs its compiled step: numba importable, :func:`_load_step`
    compiled (the first call compiles it) and ``AEOTTS_KERNEL`` not asking for Python."""
    return jit.compiled_wanted() and _load_kernel() is not None
