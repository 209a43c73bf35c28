"""Every physical and numerical constant of the simulator, grouped by part.

Each field is a frozen-dataclass field whose ``metadata`` carries its unit, the
paper's symbol where it has one, its source or the reason for the chosen value,
and the validation rule applied once when a parameter set is loaded.

The preset ``paper`` is Table 1 and Table 2 of Qi et al., Symmetry 2025, 17, 2131,
completed with the constants the paper leaves out (marked ``source="chosen: ..."``
or ``"calibrated: ..."``). Overrides come from a TOML file whose tables are the
group names below (``[tug]``, ``[aircraft]``, ...) and whose keys are the field
names; :func:`validate` (through ``presets.load_params``, which applies them to a named
preset) raises :class:`ParamError` with a one-line message naming the first bad field.
The named presets themselves are :mod:`aeotts_mj.core.presets` (this module does not import it).

Conventions: SI units throughout; x forward, z up, pitch positive about +y (front
down), as in the paper and in MuJoCo.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from aeotts_mj.core.errors import UserError

__all__ = [
    "G", "ESTIMATOR_MIN_RATE", "FUZZY_Q_MAX", "ParamError", "UNIT_BOUNDS", "P", "TugParams",
    "AircraftParams", "GearParams", "PuhsParams", "TireParams", "MAIN_TIRE_CONTACT_LENGTH",
    "MAIN_TIRE_KAPPA", "MAIN_TIRE_INFLATION", "WetParams", "FrictionPatch", "PATCH_FILM_MAX",
    "PATCH_MU_SCALE_MAX", "friction_patches_from", "check_patches", "RunwayParams", "BrakeParams",
    "SensorParams", "SensingParams", "EstimatorParams", "FrictionEstimatorParams", "LoadEstimatorParams",
    "ControlParams", "SimParams", "Params", "Condition",
    "CONDITIONS", "PAPER_CONDITIONS", "PATCH_WET_START_X", "PATCH_WET_END_X", "PATCH_WET_FILM",
    "DRY_TO_WET_X", "CONTROLLERS", "PRESETS", "get_condition", "longitudinal_masses", "validate",
    "apply_overrides", "set_dotted", "read_toml", "parse_set", "merge_overrides", "digest",
    "describe", "as_dict",
]

G = 9.81
"""Gravitational acceleration used everywhere [m/s²] (docs/model.md §10 uses 9.81)."""


ESTIMATOR_MIN_RATE = 100.0
"""Lowest UKF rate accepted [Hz] (issue 4: at least 100 Hz)."""


FUZZY_Q_MAX = 3.0 / 8.0
"""Largest fuzzy q factor accepted [-]: the fuzzy surface's outputs span ±8/3
(``fuzzy.SET_CENTROIDS``), so K0·(1 + ΔK·q) stays ≥ 0 for q ≤ 3/8."""


class ParamError(UserError, ValueError):
    """A parameter set is invalid; the message names the field."""


UNIT_BOUNDS: dict[str, tuple[float, float]] = {
    "kg": (0.0, 1.0e6),               # an A380 weighs 5.75e5 kg
    "kg·m²": (0.0, 1.0e9),            # a 737's pitch inertia is ~5e6 kg·m², an A380's ~1e8
    "m": (0.0, 100.0),                # vehicle geometry, tyre patches, water films: a 737 is 40 m long
    "N/m": (0.0, 1.0e13),             # 1000 × a steel-on-steel contact (~1e10 N/m); the divergence tests use 1e13
    "N·s/m": (0.0, 1.0e9),
    "N": (0.0, 1.0e8),                # 10 × an A380's weight
    "N·m": (0.0, 1.0e8),
    "N·m/Pa": (0.0, 1.0),             # 1 N·m/Pa is 15 MN·m at 150 bar
    "Pa": (0.0, 1.0e9),               # 10 kbar, beyond any brake circuit or tyre
    "Pa/s": (0.0, 1.0e12),
    "deg": (0.0, 90.0),
    "1/m": (0.0, 1.0e5),
    "s/m": (0.0, 1.0e3),
    "m/s": (0.0, 100.0),              # 360 km/h, beyond any ground speed of a towed aircraft
    "1/s": (0.0, 1.0e5),
    "rad/s": (0.0, 1.0e3),
    "s": (0.0, 3600.0),               # the longest run (--duration at most 3600 s)
    "Hz": (0.0, 1.0e6),
    "cycle/m": (0.0, 1.0e3),
    "m/s²/√Hz": (0.0, 10.0),
    "N/√s": (0.0, 1.0e8),
    "m/s/√s": (0.0, 1.0e3),
    "m/√s": (0.0, 1.0e3),
}
"""Plausible range [lo, hi] of a numeric field by its unit, when the field gives no ``bounds``
of its own: generous (orders of magnitude beyond any aircraft, tug or runway) so that every
physically meaningful set passes, but finite, so that ``[tug] mass = 1e308`` is refused at load
instead of overflowing in the model. Dimensionless fields (unit ``-``) and fields whose range
differs from their unit's (a world coordinate, a runway length, the towing speed) carry
``bounds=(lo, hi)`` in their own metadata."""


def P(default: Any, unit: str, source: str, *, symbol: str = "", check: str = "positive",
      bounds: tuple[float, float] | None = None):
    """A documented parameter field.

    Parameters
    ----------
    default : object
        The field's default value (in ``unit``).
    unit : str
        SI unit of the value (``-`` for a dimensionless one), as :data:`UNIT_BOUNDS` spells it.
    source : str
        Where the value comes from: the paper's table, or ``chosen: ...`` /
        ``calibrated: ...`` with the reason.
    symbol : str
        The paper's symbol, if it has one.
    check : str
        Validation rule: ``positive`` (finite, > 0), ``nonnegative`` (finite, >= 0),
        ``finite``, ``angle`` (degrees, strictly between 0 and 90), ``fraction`` (0..1),
        ``fraction_positive`` (0 < v <= 1), ``int_positive``, ``int_nonnegative``,
        ``choice:a|b|c``, ``bool`` or ``patches`` (a tuple of :class:`FrictionPatch`, checked
        against the runway by :func:`validate`).
    bounds : tuple of (float, float), optional
        Plausible range (lo, hi) of a numeric field in its unit, checked at load
        (inclusive); default :data:`UNIT_BOUNDS` of its unit (a numeric field with neither
        is a programming error, :class:`TypeError`).

    Returns
    -------
    dataclasses.Field
        A field whose ``metadata`` holds ``unit``, ``source``, ``symbol``, ``check`` and
        ``bounds``.
    """
    numeric = check not in ("bool", "patches") and not check.startswith("choice:")
    if numeric and bounds is None:
        if unit not in UNIT_BOUNDS:
            raise TypeError(f"parameter of unit {unit!r} needs bounds=(lo, hi)")
        bounds = UNIT_BOUNDS[unit]
    return field(default=default, metadata={"unit": unit, "source": source, "symbol": symbol,
                                            "check": check, "bounds": bounds if numeric else None})


# --------------------------------------------------------------------------- tug
@dataclass(frozen=True)
class TugParams:
    """The towbarless tug (TLTV, an AM210 in the paper) as a half-vehicle."""

    mass: float = P(1.3e4, "kg", "Table 1", symbol="m1")
    pitch_inertia: float = P(5.4e4, "kg·m²", "Table 1 (about the tug CG)", symbol="J1")
    cg_height: float = P(0.5, "m", "Table 1, 'height from ground to TLTV CG'", symbol="h")
    cg_to_front_axle: float = P(0.5, "m", "Table 1", symbol="l1")
    cg_to_rear_axle: float = P(3.5, "m", "Table 1", symbol="lr")
    cg_to_nose_wheel: float = P(2.0, "m", "Table 1; the PUHS seat lies this far behind the tug CG",
                                symbol="l2")
    nose_wheel_to_rear_axle: float = P(1.5, "m", "Table 1; must equal lr - l2", symbol="l3")
    front_tire_stiffness: float = P(4e6, "N/m", "Table 1 (radial)", symbol="k1")
    front_tire_damping: float = P(1200.0, "N·s/m", "Table 1 (radial)", symbol="c1")
    rear_tire_stiffness: float = P(5e6, "N/m", "Table 1 (radial)", symbol="k2")
    rear_tire_damping: float = P(1200.0, "N·s/m", "Table 1 (radial)", symbol="c2")
    wheel_radius: float = P(0.39, "m", "Table 1, rolling radius; also the loaded radius at the static load",
                            symbol="R1")
    wheel_inertia: float = P(7.8, "kg·m²", "Table 1, per axle of the half model", symbol="J3")
    wheel_mass: float = P(100.0, "kg", "chosen: a disc of radius R1 with inertia J3 weighs 2·J3/R1² = 103 kg; "
                          "counted inside m1, not added to it")


# ---------------------------------------------------------------------- aircraft
@dataclass(frozen=True)
class AircraftParams:
    """The Boeing 737-800 sprung mass (fuselage) and its geometry."""

    mass: float = P(6.0e4, "kg", "Table 1; the sprung mass, m3 and m4 are carried in addition "
                    "(the reading that reproduces docs/model.md §10's static loads)", symbol="m2")
    pitch_inertia: float = P(4.7e6, "kg·m²", "Table 1 (about the aircraft CG)", symbol="J2")
    cg_height: float = P(10.0, "m", "Table 1 (far above a real 737-800's; kept in the paper preset, "
                         "docs/model.md §9)", symbol="h2")
    cg_to_nose_wheel: float = P(15.0, "m", "Table 1", symbol="l4")
    cg_to_main_wheel: float = P(1.0, "m", "Table 1", symbol="l5")
    nose_lift_height: float = P(0.1, "m", "Table 1's h1, read as the height of the PUHS baseplate "
                                "(the nose tyre's lowest point) above ground: 0.1 m cannot be a wheel-centre "
                                "height, docs/model.md §9", symbol="h1")
    nose_wheel_radius: float = P(0.343, "m", "chosen: 737-800 nose tyre 27x7.75R15, outer diameter 27 in")
    nlg_operator_limit: float = P(0.0, "N", "chosen: an operator's (or tug maker's) limit on the towing force "
                                  "|Ft| for the load assessment; 0 means none", check="nonnegative")


@dataclass(frozen=True)
class GearParams:
    """Landing-gear struts, unsprung masses and the main wheel."""

    nlg_unsprung_mass: float = P(400.0, "kg", "Table 1; includes the clamped nose wheel (m5), which has no "
                                 "degree of freedom of its own in the 11-DOF model", symbol="m3")
    mlg_unsprung_mass: float = P(2000.0, "kg", "Table 1; includes the main wheel", symbol="m4")
    nlg_stiffness: float = P(2e5, "N/m", "Table 1", symbol="k1r")
    nlg_damping: float = P(1e4, "N·s/m", "Table 1", symbol="c1r")
    mlg_stiffness: float = P(1e6, "N/m", "Table 1", symbol="k2r")
    mlg_damping: float = P(4e4, "N·s/m", "Table 1", symbol="c2r")
    main_tire_stiffness: float = P(1e7, "N/m", "Table 1 (radial)", symbol="k4")
    main_tire_damping: float = P(4000.0, "N·s/m", "Table 1 (radial)", symbol="c4")
    main_wheel_radius: float = P(0.56, "m", "Table 1, rolling radius = loaded radius at static load",
                                 symbol="R2")
    main_wheel_inertia: float = P(9.2, "kg·m²", "Table 1", symbol="J4")
    main_wheel_mass: float = P(60.0, "kg", "chosen: a disc of radius R2 with inertia J4 weighs 2·J4/R2² = 59 kg; "
                               "counted inside m4")


# -------------------------------------------------------------------------- PUHS
@dataclass(frozen=True)
class PuhsParams:
    """The three-point clamp (front baffle, rear baffle, baseplate) on the nose tyre."""

    contact_stiffness: float = P(2e6, "N/m", "Table 1, nose tyre radial stiffness, at each contact",
                                 symbol="k3")
    contact_damping: float = P(900.0, "N·s/m", "Table 1, nose tyre radial damping, at each contact",
                               symbol="c3")
    front_angle: float = P(45.0, "deg", "chosen: contact normal of the front baffle from the horizontal; 45° gives "
                           "the longitudinal stiffness k3·(cos²α1+cos²α2) = 2e6 N/m of docs/model.md §10",
                           symbol="α1", check="angle")
    rear_angle: float = P(45.0, "deg", "chosen: as α1 (a symmetric clamp)", symbol="α2", check="angle")
    clamp_preload: float = P(2.0e4, "N", "chosen: horizontal clamping force of each baffle at rest; about the "
                             "largest |Ft| of Table 3 (3.4e4 N) spread over both baffles keeps both in contact "
                             "under controlled braking")


# ------------------------------------------------------------------------- tires
@dataclass(frozen=True)
class TireParams:
    """LuGre tyre friction (paper §2.3, Table 2) with the average-lumped transport term.

    The lumped bristle equation is ``dz/dt = v_r - σ0·|v_r|·z/g(v_r) - κ·|ω·R|·z`` and the
    force ``F_x = F_n·(σ0·z + σ1·dz/dt + σ2·v_r)``; the distributed steady state uses the
    contact-pressure shape ``f(u) ∝ (1 - u^(2n))·(1 - B·u)`` on a patch of length L.
    """

    sigma0: float = P(138.0, "1/m", "Table 2, bristle stiffness (per unit normal load)", symbol="σ0")
    sigma1: float = P(0.5, "s/m", "chosen: not in the paper; 0.5 s/m quiets the bristle ringing at "
                      "standstill (docs/stack.md) while staying small against σ0", symbol="σ1")
    sigma2: float = P(0.001, "s/m", "Table 2, viscous term", symbol="σ2")
    mu_c: float = P(0.456, "-", "Table 2, Coulomb friction", symbol="μc", bounds=(0.0, 5.0))
    mu_s: float = P(1.4, "-", "Table 2, static friction", symbol="μs", bounds=(0.0, 5.0))
    v_s: float = P(5.0, "m/s", "Table 2, Stribeck velocity", symbol="vs")
    psi: float = P(0.5, "-", "paper §2.3, Stribeck exponent 'typically 0.5'", symbol="ψ", bounds=(0.0, 10.0))
    contact_length: float = P(0.2, "m", "chosen: tug tyre patch length at its axle load (docs/stack.md used 0.2 m)",
                              symbol="L")
    kappa: float = P(6.90, "1/m", "fitted: least-squares match of the lumped steady state to the distributed one "
                     "over λ ∈ [0, 0.3] at 40 km/h (tire.fit_kappa; 1.38/L, between 1/L and 2/L)", symbol="κ")
    pressure_n: int = P(2, "-", "chosen: exponent of the pressure shape (1 - u^(2n)); n = 2 is a flat-topped "
                        "parabola-like patch", symbol="n", check="int_positive", bounds=(1, 20))
    pressure_B: float = P(0.2, "-", "chosen: fore-aft asymmetry of the pressure shape (1 - B·u), |B| < 1",
                          symbol="B", check="fraction", bounds=(0.0, 1.0))
    inflation_pressure: float = P(8.0e5, "Pa", "chosen: tug tyre inflation (industrial pneumatic, ~8 bar); "
                                  "sets Horne's hydroplaning speed")
    v_eps: float = P(0.05, "m/s", "chosen: low-speed regularisation of the slip ratio; below this the slip is "
                     "computed against v_eps so that λ stays finite at standstill")


MAIN_TIRE_CONTACT_LENGTH = 0.44
"""737-800 main tyre H44.5x16.5-21 patch length [m]: 571.4 kN on four tyres at 1.41 MPa is a
0.101 m² footprint; the FAA/PCA equivalent footprint (area = 0.5227·L²) gives L = 0.44 m."""
MAIN_TIRE_KAPPA = 2.95
"""Lumped transport coefficient of the main tyre [1/m]: tire.fit_kappa at L = 0.44 m (1.30/L).
The ``paper`` preset's (and ``paper-model``'s); ``b737-800`` has its own heavier tyre patch,
``presets.B737_MAIN_TIRE_KAPPA`` (2.60 1/m at 0.496 m)."""
MAIN_TIRE_INFLATION = 1.41e6
"""737-800 main tyre inflation [Pa] (205 psi); sets Horne's hydroplaning speed (66 m/s)."""


def _main_tire_default() -> TireParams:
    """The aircraft main tyre: Table 2's friction constants (the paper gives none for the
    aircraft) on the main tyre's own patch, transport coefficient and inflation."""
    return TireParams(contact_length=MAIN_TIRE_CONTACT_LENGTH, kappa=MAIN_TIRE_KAPPA,
                      inflation_pressure=MAIN_TIRE_INFLATION)


@dataclass(frozen=True)
class WetParams:
    """Water film on the runway (the wet condition)."""

    film_thickness: float = P(1.0e-3, "m", "chosen: 1 mm, a wet (not flooded) runway; FAA AC 150/5320-12 "
                              "calls up to 3 mm 'wet'", check="nonnegative")
    film_reference: float = P(1.0e-3, "m", "chosen: film thickness at which the film term reaches 1 - 1/e of "
                              "its maximum reduction")
    max_film_reduction: float = P(0.39, "-", "calibrated: largest fraction of friction a thin film removes at "
                                  "low speed; 0.39 makes a 1 s ramp to the main tyre's peak friction stop in "
                                  "Table 4's mean wet distance (19.5 m against 16.1 m dry)", check="fraction",
                                  bounds=(0.0, 1.0))


# ------------------------------------------------------------ friction patches
PATCH_FILM_MAX = 0.1
"""Thickest water film a friction patch may carry [m]: 100 mm, far beyond the 3 mm that
FAA AC 150/5320-12 still calls 'wet' (above it is standing water, for which the wet law of
``laws/tire.py`` was not calibrated); a film above it is a typing error (mm for m)."""
PATCH_MU_SCALE_MAX = 2.0
"""Largest direct friction scale a patch may give [-]: twice the dry runway's grip. Scales
above 1 (a high-friction surface treatment) are allowed; 2 already doubles the peak μ of
Table 2's tyre (1.4 → 2.8), beyond any measured tyre on any runway surface."""


@dataclass(frozen=True)
class FrictionPatch:
    """A stretch of runway whose surface friction differs from the condition's base surface.

    Over ``start_x_m <= x < end_x_m`` (world x of a wheel's contact point, the runway's
    frame) the surface scale of a wheel is either the wet law's scale of a water film of
    ``film_m`` (``laws/tire.py`` ``surface_scale`` with the film replacing
    ``WetParams.film_thickness``, at the wheel's speed) or the direct scale ``mu_scale``:
    exactly one of the two is given (the other is None). Read from TOML as a table
    ``{start_x_m = .., end_x_m = .., film_m = ..}`` of ``runway.friction_patches``.
    """

    start_x_m: float = P(0.0, "m", "user: world x where the patch begins (inclusive)", check="finite",
                         bounds=(-1.0e4, 2.0e4))
    end_x_m: float = P(0.0, "m", "user: world x where the patch ends (exclusive); above start_x_m",
                       check="finite", bounds=(-1.0e4, 2.0e4))
    film_m: float | None = P(None, "m", "user: water film thickness on the patch (the wet law's film); "
                             "None when mu_scale is given", check="nonnegative", bounds=(0.0, PATCH_FILM_MAX))
    mu_scale: float | None = P(None, "-", "user: direct surface friction scale on the patch (1 dry); None "
                               "when film_m is given", check="nonnegative", bounds=(0.0, PATCH_MU_SCALE_MAX))


_PATCH_KEYS = tuple(f.name for f in dataclasses.fields(FrictionPatch))


def friction_patches_from(value: Any, where: str = "runway.friction_patches") -> tuple[FrictionPatch, ...]:
    """``runway.friction_patches`` as given in TOML (a list of tables, or patches) as a
    tuple of :class:`FrictionPatch`, each field checked; the runway extent and overlaps are
    :func:`validate`'s.

    Parameters
    ----------
    value : list of mapping or of FrictionPatch
        ``[{start_x_m = .., end_x_m = .., film_m = .. | mu_scale = ..}, ...]``.
    where : str
        The field's name, for the message.

    Raises
    ------
    ParamError
        One line naming the patch (by its index) and the problem.
    """
    if not isinstance(value, (list, tuple)):
        raise ParamError(f"{where} must be a list of tables {{start_x_m, end_x_m, film_m | mu_scale}}, "
                         f"got {value!r}")
    out = []
    for i, item in enumerate(value):
        here = f"{where}[{i}]"
        if isinstance(item, FrictionPatch):
            item = dataclasses.asdict(item)
        if not isinstance(item, Mapping):
            raise ParamError(f"{here} must be a table {{start_x_m, end_x_m, film_m | mu_scale}}, got {item!r}")
        unknown = [k for k in item if k not in _PATCH_KEYS]
        if unknown:
            raise ParamError(f"{here}: unknown key {unknown[0]!r}; keys are {', '.join(_PATCH_KEYS)}")
        for key in ("start_x_m", "end_x_m"):
            if key not in item:
                raise ParamError(f"{here} needs {key}")
        given = [k for k in ("film_m", "mu_scale") if item.get(k) is not None]
        if len(given) != 1:
            raise ParamError(f"{here} needs exactly one of film_m (a water film [m]) and mu_scale (a friction "
                             f"scale [-]), got {'both' if given else 'neither'}")
        kw = {}
        for f in dataclasses.fields(FrictionPatch):
            v = item.get(f.name)
            if v is None:
                kw[f.name] = None
                continue
            _check_value(f"{here}.{f.name}", v, f.metadata["check"], f.metadata["bounds"], f.metadata["unit"])
            kw[f.name] = float(v)
        out.append(FrictionPatch(**kw))
    return tuple(out)


def check_patches(patches: "tuple[FrictionPatch, ...]", x_lo: float, x_hi: float, runway: str,
                  where: str = "runway.friction_patches", labels: "tuple[str, ...] | None" = None) -> None:
    """Check that every patch lies on the runway ``[x_lo, x_hi]`` [m], ends after it starts,
    and that no two overlap.

    Parameters
    ----------
    patches : tuple of FrictionPatch
        The patches (fields already checked by :func:`friction_patches_from`).
    x_lo, x_hi : float
        World x extent of the runway [m] (its heightfield's first and last sample).
    runway : str
        How the runway is named in the message (``the runway``, a file).
    where : str
        The patches' name: patch i is ``where[i]`` in a message.
    labels : tuple of str, optional
        Each patch's own name in a message instead (patches from several sources).

    Raises
    ------
    ParamError
        One line naming the patch (or the two overlapping patches) and the problem.
    """
    names = labels if labels is not None else tuple(f"{where}[{i}]" for i in range(len(patches)))
    for here, pt in zip(names, patches):
        if not pt.end_x_m > pt.start_x_m:
            raise ParamError(f"{here}: end_x_m ({pt.end_x_m:g} m) must be above start_x_m ({pt.start_x_m:g} m)")
        if pt.start_x_m < x_lo or pt.end_x_m > x_hi:
            raise ParamError(f"{here} [{pt.start_x_m:g}, {pt.end_x_m:g}] m lies outside {runway}, which "
                             f"covers x = [{x_lo:g}, {x_hi:g}] m")
    order = sorted(range(len(patches)), key=lambda j: patches[j].start_x_m)
    for a, b in zip(order, order[1:]):
        if patches[b].start_x_m < patches[a].end_x_m:
            first, second = sorted((a, b))
            pf, ps = patches[first], patches[second]
            raise ParamError(f"{names[first]} [{pf.start_x_m:g}, {pf.end_x_m:g}] m and {names[second]} "
                             f"[{ps.start_x_m:g}, {ps.end_x_m:g}] m overlap")


# ----------------------------------------------------------------------- runway
@dataclass(frozen=True)
class RunwayParams:
    """Runway roughness synthesis (paper §3.3, GB/T 7031 / ISO 8608)."""

    n0: float = P(0.1, "cycle/m", "GB/T 7031 reference spatial frequency", symbol="n0")
    waviness: float = P(2.0, "-", "GB/T 7031 exponent", symbol="w", bounds=(0.0, 10.0))
    n_min: float = P(0.011, "cycle/m", "paper §3.3 band", symbol="n_l")
    n_max: float = P(2.83, "cycle/m", "paper §3.3 band", symbol="n_u")
    n_harmonics: int = P(2000, "-", "chosen: harmonics of the superposition (Δn = 1.4e-3 cycle/m)",
                         symbol="m", check="int_positive", bounds=(1, 1_000_000))
    length: float = P(400.0, "m", "chosen: run-up, full stop of the 19 m train and margin", bounds=(0.0, 1.0e4))
    resolution: float = P(0.05, "m", "chosen: 7 samples over the shortest wavelength 1/2.83 = 0.35 m")
    start_x: float = P(-60.0, "m", "chosen: world x of the first heightfield column (the train's rear "
                       "wheel starts near -18.5 m)", check="finite", bounds=(-1.0e4, 1.0e4))
    seed: int = P(1, "-", "chosen: seed of the shipped runways", check="int_nonnegative", bounds=(0, 2 ** 32 - 1))
    rough_under: str = P("both", "-", "chosen: whose wheels roll over the profile: 'both' vehicles (the "
                         "physical runway), or only the 'tug' or the 'aircraft' (main gear), the other's "
                         "wheels on the level runway z = 0 (the nominal surface of the home keyframe); a "
                         "diagnostic that attributes a rough-runway result to one vehicle's ride",
                         check="choice:both|tug|aircraft")
    friction_patches: tuple = P((), "-", "chosen: none (the condition's surface everywhere); stretches of "
                                "runway with their own water film or friction scale (FrictionPatch), "
                                "inside the runway [start_x, start_x + length] and not overlapping",
                                check="patches")

    def x_extent(self) -> tuple[float, float]:
        """World x of the runway's first and last heightfield sample [m]:
        ``(start_x, start_x + length)``."""
        return self.start_x, self.start_x + self.length


# ------------------------------------------------------------------------ brakes
@dataclass(frozen=True)
class BrakeParams:
    """The tug's hydraulic brakes and the aircraft's pilot command with anti-skid."""

    tug_time_constant: float = P(0.05, "s", "chosen: first-order lag of a hydraulic brake circuit (30-80 ms "
                                 "is typical of vehicle hydraulics)")
    tug_pressure_max: float = P(1.5e7, "Pa", "chosen: 150 bar brake circuit")
    tug_torque_gain: float = P(4.0e-3, "N·m/Pa", "chosen: 60 kN·m at 150 bar, above the largest adhesion torque "
                               "μ·F_N·R1 ≈ 1.0·127 kN·0.39 m = 50 kN·m")
    tug_pressure_rate_max: float = P(1.5e8, "Pa/s", "chosen: full pressure in 0.1 s")
    aircraft_ramp_time: float = P(1.0, "s", "paper §4: the aircraft reaches its optimal braking force after 1 s")
    aircraft_torque_max: float = P(6.0e5, "N·m", "chosen: never the limit of the ideal anti-skid: above the "
                                   "largest adhesion torque μ*·F_N3·R2 ≈ 1.4·7e5 N·0.56 m seen at low speed "
                                   "with the pitch-swung main-gear load")
    antiskid_gain: float = P(40.0, "1/s", "chosen: wheel-speed tracking bandwidth of the anti-skid loop")


# ----------------------------------------------------------------------- sensors
@dataclass(frozen=True)
class SensorParams:
    """Longitudinal accelerometers and wheel-speed sensors (seeded white noise)."""

    accel_noise_density: float = P(75e-6 * G, "m/s²/√Hz", "chosen: a low-noise automotive MEMS accelerometer, "
                                   "75 µg/√Hz (Analog Devices ADXL357B datasheet); the period mean over T has "
                                   "σ = density/√(2T), 5.2e-3 m/s² at 10 ms (sensors.accel_noise_std). A consumer "
                                   "part (ADXL345, 290 µg/√Hz, 0.020 m/s²) is the study variant "
                                   "'paper-model+consumer-accelerometer'", check="nonnegative")
    wheel_speed_noise_std: float = P(0.02, "rad/s", "chosen: toothed-wheel sensor, ~0.1 % of 28 rad/s",
                                     check="nonnegative")


# ----------------------------------------------------------------------- sensing
@dataclass(frozen=True)
class SensingParams:
    """What the tug's computer receives each control period: the sensing model (docs/sensing.md).

    ``oracle`` is the paper's assumption: the estimator and the controllers are also given
    every tyre's true normal load and the true surface friction scale (the paper's
    inputs u; its wet case is a known μ). ``onboard`` gives only what a towbarless tug of
    the TaxiBot class can measure on itself: its wheel speeds, the two accelerometers
    (the tug's, and the one on the clamp that holds the nose wheel), its brake pressures
    and the torques derived from them, with noise, and, where switched on, a data link
    from the aircraft. Loads and friction are then estimated (control/loads.py,
    control/friction.py).
    """

    model: str = P("onboard", "-", "chosen: 'onboard' (only what the tug measures: a real tug) or 'oracle' (the "
                   "paper's known loads, μ and onset: the preset 'paper-model' and the paper's tables)",
                   check="choice:oracle|onboard")
    brake_pressure_noise_std: float = P(3.75e4, "Pa", "chosen: a brake-line pressure transducer of 0.25 % of "
                                        "its 150 bar full scale (industrial thin-film transducers: 0.1-0.5 % FS); "
                                        "onboard only", check="nonnegative", bounds=(0.0, 1.0e7))
    axle_deflection: bool = P(False, "-", "chosen: displacement sensors on the tug's axles reading each tyre's "
                              "radial deflection (its load through the tyre stiffness, Table 1 k1, k2), fused with "
                              "the load model (control/loads.py); onboard only", check="bool")
    deflection_noise_std: float = P(5.0e-4, "m", "chosen: 0.5 mm, a tyre-deflection measurement on a rolling "
                                    "wheel (as load_estimator.deflection_std assumes)", check="nonnegative",
                                    bounds=(0.0, 0.1))
    clamp_load_cell: bool = P(False, "-", "chosen: a load cell in the clamp measuring the towing force on the nose "
                              "wheel (TaxiBot-class tugs sense the nose-wheel forces); the estimate's Ft is then "
                              "the reading; onboard only", check="bool")
    load_cell_noise_std: float = P(500.0, "N", "chosen: 0.25 % of a 200 kN cell's full scale", check="nonnegative",
                                   bounds=(0.0, 1.0e6))
    data_link: bool = P(False, "-", "chosen: a radio link that sends the aircraft's main-wheel speed and its "
                        "brake onset to the tug (off: a real tug has no access to the aircraft's brake data)",
                        check="bool")
    link_latency: float = P(0.05, "s", "chosen: 50 ms, a wireless telemetry link's end-to-end delay",
                            check="nonnegative", bounds=(0.0, 1.0))
    link_speed_noise_std: float = P(0.02, "rad/s", "chosen: the aircraft's own wheel-speed transducer, as the "
                                    "tug's", check="nonnegative")
    known_loads: bool = P(False, "-", "chosen: an attribution experiment, not a real tug: onboard, but the estimator "
                          "is given the plant's tyre normal loads (as under oracle), to measure what knowing them is "
                          "worth (the study's section on the oracle)", check="bool")
    known_friction: bool = P(False, "-", "chosen: an attribution experiment, not a real tug: onboard, but the "
                             "estimator is given the plant's surface friction scales", check="bool")
    onset_detect_force: float = P(5.0e3, "N", "chosen: the onboard tug (no data link) declares the pilot's brake "
                                  "onset when its estimated main-tyre braking force exceeds this: above the "
                                  "estimate's free-rolling noise (about 1 kN), far below the braking forces "
                                  "(tens of kN within 0.1 s of the onset) (control/onset.py)",
                                  check="positive", bounds=(1.0, 1.0e6))
    onset_detect_hold: int = P(2, "-", "chosen: consecutive control periods above onset_detect_force (2: one "
                               "noisy period does not trigger it)", check="int_positive", bounds=(1, 100))


# --------------------------------------------------------------------- estimator
@dataclass(frozen=True)
class EstimatorParams:
    """UKF of the train's longitudinal state (paper §3.1)."""

    rate: float = P(100.0, "Hz", "chosen: at least 100 Hz (issue 4); one UKF step per control period")
    force_process_std: float = P(2.0e4, "N/√s", "chosen: intensity of the Ft process noise while a baffle "
                                 "has lifted (the clamp spring model no longer holds)")
    force_process_std_clamped: float = P(250.0, "N/√s", "chosen: intensity of the Ft process noise while every "
                                         "clamp contact is engaged; the spring model leaves 1-2 kN/s of dFt/dt "
                                         "unexplained on class A, 10-20 N per 10 ms step (estimator.py)")
    speed_process_std: float = P(1.0e-3, "m/s/√s", "chosen: the speeds are integrated accelerometers whose noise "
                                 "is already in Q; this covers only the sampling of a period mean (0.05 made the "
                                 "speed RMSE 12 mm/s instead of 3 and the force RMSE 30 % worse)")
    f3_model_rel_std: float = P(0.03, "-", "chosen: relative model error of the aircraft tyre force beyond the "
                                "wheel-speed noise (slip and load changing within a step; 2-7 kN in the brake ramp)",
                                check="nonnegative", bounds=(0.0, 10.0))
    adapt_time: float = P(0.3, "s", "chosen: time constant of the covariance matching of the Ft process noise "
                          "(~30 innovations); 0 switches it off", check="nonnegative")
    lock_speed: float = P(0.15, "m/s", "chosen: |ω|·R below which a tug wheel may have locked in a step: above a "
                          "locked wheel's pitch rate plus sensor noise (0.38 rad/s at R1), below any rolling wheel")
    position_process_std: float = P(0.005, "m/√s", "chosen")
    alpha: float = P(0.1, "-", "Merwe sigma-point spread", check="positive", bounds=(0.0, 1.0))
    beta: float = P(2.0, "-", "Merwe: optimal for Gaussian priors", check="nonnegative", bounds=(0.0, 10.0))
    kappa: float = P(0.0, "-", "Merwe secondary scaling", check="finite", bounds=(-100.0, 100.0))


# ------------------------------------------------------- friction and load estimation
@dataclass(frozen=True)
class FrictionEstimatorParams:
    """Online estimation of the tug tyres' surface friction scale s (``control/friction.py``):
    a scalar extended Kalman filter on s per braked wheel (issue 18, item 3)."""

    scale_process_std: float = P(0.1, "1/√s", "chosen: random-walk intensity q of s; with the design "
                                 "measurement noise near the peak (√R/|∂h/∂s| ≈ 0.06 per 10 ms period) the "
                                 "steady Kalman gain is ≈ 0.12 per period, a time constant of ≈ 80 ms: a step "
                                 "1 → 0.5 is tracked to 10 % in ≈ 0.2 s (issue 18's target 0.3 s; "
                                 "tests/test_friction.py measures it)", bounds=(0.0, 100.0))
    initial_std: float = P(0.3, "-", "chosen: standard deviation of s about the prior at the start and "
                           "the stationary spread the estimate relaxes to when unexcited (dry 1 to wet "
                           "0.7 and below)", bounds=(0.0, 10.0))
    excitation_std: float = P(0.1, "-", "chosen: largest √R/|∂h/∂s| (the standard deviation of s that one "
                              "period's measurement alone gives) for which the update is made; 0.1 is the "
                              "10 % target on a dry surface. Met near the peak (≈ 0.03-0.06), missed at "
                              "the low slip of follow-up braking (λ ≤ 0.02: 0.15-2)", bounds=(0.0, 10.0))
    load_rel_std: float = P(0.05, "-", "chosen: relative standard deviation of the normal-load estimate "
                            "when the caller gives none (FrictionEstimator.step's load_std; the UKF passes the "
                            "load estimator's own, 10-15 % without a load sensor, about 1 % with the "
                            "deflection sensors: control/loads.py)", check="nonnegative", bounds=(0.0, 1.0))
    torque_rel_std: float = P(0.01, "-", "chosen: relative standard deviation of the sensed brake torque "
                              "(a 1 % pressure transducer times the pads' torque gain)",
                              check="nonnegative", bounds=(0.0, 1.0))
    speed_std: float = P(0.005, "m/s", "chosen: standard deviation of the tug speed estimate fed to the "
                         "slip (the UKF's tug speed is 2 mm/s off on a class A stop, measured)",
                         check="nonnegative")
    model_rel_std: float = P(0.02, "-", "chosen: relative structural error of the steady lumped curve "
                             "against the plant's dynamic bristles (their ≈ 5-30 ms lag while the slip "
                             "moves)", check="nonnegative", bounds=(0.0, 1.0))
    prior_relax_time: float = P(0.2, "s", "derived: time constant with which an unexcited estimate above the "
                                "conservative prior returns to it (what was learnt at the peak ages: the surface "
                                "can change under the wheels unseen, at the low slip of follow-up braking). "
                                "Issue 18's target, a change tracked to 10 % within 0.3 s, sets it for the change "
                                "no tyre can see, dry to the prior's film: the gap 1/s0 - 1 = 0.39 (s0 = 0.72, "
                                "the 1 mm film at 40 km/h) decays to 10 % in 0.3 s for tau <= 0.3/ln(3.9) = 0.22 s. "
                                "Grip learnt below the prior is not forgotten (control/friction.py, (4))")
    min_speed: float = P(1.5, "m/s", "chosen: below this tug speed no update is made (the slip's "
                         "denominator, and the wheel-speed noise in it, 0.5 % of slip at 1.5 m/s)")
    lock_speed: float = P(0.15, "m/s", "chosen: |ω|·R below which the wheel may have locked in the period "
                          "(as EstimatorParams.lock_speed): a stuck brake holds less than its torque, so the "
                          "wheel equation is not used")


@dataclass(frozen=True)
class LoadEstimatorParams:
    """Quasi-static estimation of the tug's axle loads and the nose load on the clamp
    (``control/loads.py``, issue 18, item 2)."""

    model_std_front: float = P(1.5e4, "N", "measured: RMSE of control/loads.py's tug front load (the pitch-mode "
                               "filter on, true a1, a2, Ft) against the MuJoCo plant's, standard and wet opt-fuzzy "
                               "stops, seed 1: 15.5 and 14.8 kN (the fuselage's heave-pitch coupling and the tug's "
                               "bounce, 2.4 kN rms about its 0.1 s mean, are not in the model)")
    model_std_rear: float = P(2.1e4, "N", "measured: as model_std_front, tug rear load: 21.3 and 19.3 kN "
                              "(its bounce alone is 7 kN rms)")
    model_std_clamp: float = P(2.9e4, "N", "measured: as model_std_front, the nose load on the clamp F_GF: "
                               "29.2 and 25.8 kN (111 and 75 kN without the pitch-mode filter)")
    deflection_std: float = P(5.0e-4, "m", "chosen: standard deviation of a measured tyre (or suspension) "
                              "deflection, a ride-height sensor's 0.5 mm; × k1 = 4e6 N/m is 2 kN")


# ----------------------------------------------------------------------- control
@dataclass(frozen=True)
class ControlParams:
    """Follow-up braking control (paper §3.2): the controllers' tuning constants.

    The PI gains are not parameters: they are the result of the parameter set's own
    Ziegler-Nichols experiment (``aeotts tune``; ``tune.gains_for``), stored with how they
    were obtained in ``aeotts_mj/control/data_pi_gains.toml`` for the default preset and run once per
    process for any other.
    The reasoning behind the fields below is set out at length in ``control.py``'s module
    docstring.
    """

    ft_correction: bool = P(True, "-", "chosen: our feedback of the estimated towing force on top of the paper's "
                            "required force m1·F3/m2 (control.FtCorrection, the fields below); false gives the "
                            "paper's methods as published (preset 'paper-model')", check="bool")
    ft_correction_gain: float = P(0.0, "-", "chosen: k_p, the proportional gain of the towing-force correction "
                                  "ΔF = k_p·F̂t + k_i·∫F̂t dt + k_d·dF̂t/dt (control.FtCorrection); 0 removes "
                                  "only the proportional term (the integral and rate terms, ft_integral_gain "
                                  "and ft_rate_gain, stay); ft_correction = false "
                                  "switches the whole correction off. Measured (truth-state estimator, "
                                  "standard): k_p = 0.5 alone triples the peak force of every method (lagged "
                                  "by the brakes it stiffens the clamp mode and takes damping away)",
                                  symbol="k_p", check="nonnegative", bounds=(0.0, 100.0))
    ft_integral_gain: float = P(3.0, "1/s", "chosen: k_i of the towing-force correction; with a rigid coupling "
                                "it removes a constant tug-force error with the time constant "
                                "(m1 + m2)/(m2·k_i) ≈ 0.4 s; 0 removes the integral term",
                                symbol="k_i", check="nonnegative")
    ft_integral_limit: float = P(3.0e4, "N", "chosen: clamp of the integral term of the towing-force "
                                 "correction (anti-windup); about a third of the largest demand")
    ft_rate_gain: float = P(0.15, "s", "chosen: k_d of the towing-force correction, the damper of the clamp's "
                            "~2 Hz mode: braking the tug harder while the NLG is stretched adds a relative "
                            "damping k_d·K_x/m1 (K_x ≈ 2e6 N/m), 2ζω ≈ 23 1/s at 0.15 s before the brakes' lag "
                            "takes its share; 0 removes the rate term", symbol="k_d", check="nonnegative")
    ft_rate_filter: float = P(0.02, "s", "chosen: time constant of the first-order filter on the difference "
                              "quotient of F̂t (the rate term of the towing-force correction)")
    adhesion_margin: float = P(0.95, "-", "chosen: fraction of the peak adhesion μ*·F_N an axle may be asked "
                               "for by the optimized distribution; keeps the target slip below λ*, where the "
                               "steady curve is flat and the slip loop's gain ∂λ/∂p grows without bound (a "
                               "target at λ* is on the edge of wheel lock); 5 % of force costs little braking",
                               symbol="η", check="fraction_positive", bounds=(0.0, 1.0))
    friction_probe_share: float = P(0.0, "-", "chosen: 0 (off). Under onboard sensing, the share of the required "
                                    "force the rear axle takes at least (within its adhesion limit on the estimated "
                                    "surface), so that its tyre works near the bend of its curve where the friction "
                                    "estimate is excited (control/controllers.py, 'Friction probe'). It breaks the "
                                    "optimized distribution's locking order (front no later than rear) on purpose; "
                                    "measured effect in docs/sensing.md", check="fraction", bounds=(0.0, 1.0))
    friction_probe_min_speed: float = P(6.0, "m/s", "chosen: below this tug speed the probe is off. Held near "
                                        "its bend, the rear wheel's slip loop oscillates at low speed (the measured "
                                        "slip's noise grows as 1/v and the loop hands over at "
                                        "slip_control_min_speed): with the limit at 3 m/s, 15 of 20 probed stops "
                                        "reached slips of 0.3-0.5 at 3.5-4.3 m/s; with 6 m/s none "
                                        "(docs/sensing.md). The estimate has little left to serve by then",
                                        bounds=(0.0, 100.0))
    friction_probe_load_window: float = P(0.4, "s", "chosen: the probe's adhesion limit is taken on the lowest "
                                          "rear-load estimate of this trailing window, the onset included. 0.4 s is "
                                          "one period of the tug's 2.7 Hz pitch (docs/decisions.md, decision 37), "
                                          "which swings the rear load between about 20 and 115 kN after the onset, "
                                          "faster than the 50 ms brake lag lets the torque follow: on the present "
                                          "load the probed wheel skidded (slip above 0.3 for 60-150 ms) on 11 of "
                                          "20 stops; 0 (the present load only) restores that",
                                          check="nonnegative", bounds=(0.0, 10.0))
    slip_speed_floor: float = P(1.5, "m/s", "chosen: the measured slip is (v̂ − ω·R1)/max(v̂, v_floor), finite "
                                "at standstill; below it the brake command is the holding torque of the "
                                "demanded force alone, p = F_i·R1/G_T", symbol="v_floor")
    slip_control_min_speed: float = P(3.0, "m/s", "chosen: below this estimated speed the slip loop holds its "
                                      "integrator and hands over linearly (to nothing at slip_speed_floor, "
                                      "which it must exceed) to the holding torque of the demanded force. "
                                      "Measured (truth-state estimator, no towing-force correction, standard): "
                                      "with the hand-over at 1 m/s the last second of the stop over-brakes by "
                                      "20-40 kN (slip noise 0.02·R1/v and the tug's pitch rate make the "
                                      "measured slip meaningless), peaks 44-54 kN; at 3 m/s 16-24 kN. The last "
                                      "3 m/s are the last ~0.5 m of the stop")
    slip_filter_tau: float = P(0.02, "s", "chosen: time constant of the first-order low-pass filter on the "
                               "measured slip (the wheel-speed noise of 0.02 rad/s is a slip noise of "
                               "0.008/v); part of the loop the Ziegler-Nichols experiment tunes (tune.py "
                               "applies it; a changed value gets its own experiment, tune.gains_for); "
                               "0 switches it off. Measured (truth-state estimator, "
                               "standard, rate term only): peak Ft of avg-pi 15.5 kN without it, 8.7 kN with it",
                               check="nonnegative")
    fuzzy_kd_td: float = P(0.125, "-", "Ziegler-Nichols PID rule Td = Tu/8 on the ZN PI gain: the fuzzy PID's "
                           "base Kd0 = Kp0·fuzzy_kd_td·Tu. The ZN PID set itself (Kp = 0.6·Ku, Ti = Tu/2) is "
                           "not the base: it keeps oscillating on the tuning rig (tests/test_control.py), its "
                           "Ti = 10 ms being the control period", check="nonnegative", bounds=(0.0, 10.0))
    fuzzy_load_schedule: bool = P(True, "-", "chosen: scale the fuzzy PID's gains by f = F_N,i/F_N,ZN (the "
                                  "wheel's dynamic load over the load of the Ziegler-Nichols experiment), "
                                  "clipped to [1, fuzzy_load_scale_max]. The plant gain "
                                  "∂λ/∂p = G_T/(R1·F_N·∂μ/∂λ) falls as 1/F_N: fixed gains tuned on the light rear "
                                  "wheel (41 kN) are 2-6 times too slow on the front wheel (130-300 kN while "
                                  "braking), where the optimized distribution puts most of the force",
                                  check="bool")
    fuzzy_load_scale_max: float = P(2.0, "-", "chosen: upper clip of the load factor f, at least 1; larger "
                                    "factors pass more wheel-speed noise into the pressure (measured: 4 gives "
                                    "a peak of 6.4 kN instead of 5.5 kN for avg-fuzzy, standard)", bounds=(0.0, 100.0))
    fuzzy_e_max: float = P(0.05, "-", "chosen: slip error mapped to the edge of the fuzzy universe "
                           "(Ke = 3/fuzzy_e_max): an error of 5 % slip is 'big' (the targets lie between "
                           "0.005 and 0.25)", bounds=(0.0, 1.0))
    fuzzy_ec_max: float = P(2.0, "1/s", "chosen: slip-error rate mapped to the edge of the fuzzy universe "
                            "(Kec = 3/fuzzy_ec_max): a slip change of 0.02 in one 10 ms period")
    fuzzy_qp: float = P(0.15, "-", "chosen: qp as a fraction of Kp0: ΔKp ∈ [−8/3, 8/3] moves Kp by at most "
                        "±40 %; at most 3/8 (Kp stays ≥ 0)", symbol="qp", check="nonnegative", bounds=(0.0, 1.0))
    fuzzy_qi: float = P(0.15, "-", "chosen: qi as a fraction of Ki0 (±40 %); at most 3/8",
                        symbol="qi", check="nonnegative", bounds=(0.0, 1.0))
    fuzzy_qd: float = P(0.15, "-", "chosen: qd as a fraction of Kd0 (±40 %); at most 3/8",
                        symbol="qd", check="nonnegative", bounds=(0.0, 1.0))


# --------------------------------------------------------------------------- sim
@dataclass(frozen=True)
class SimParams:
    """Time stepping and the braking scenario."""

    timestep: float = P(1.0e-3, "s", "chosen: physics step; the stiffest explicit mode (nose mass on the "
                        "PUHS, ~100 rad/s) and the wheel-bristle mode (~585 rad/s) are stable at 1 ms")
    control_substeps: int = P(10, "-", "chosen: physics steps per control period (100 Hz control)",
                              check="int_positive", bounds=(1, 10_000))
    initial_speed: float = P(40.0 / 3.6, "m/s", "paper §4: 40 km/h", bounds=(0.0, 30.0))
    brake_onset: float = P(0.5, "s", "chosen: steady towing before the pilot brakes")
    stop_speed: float = P(0.05, "m/s", "docs/cli.md: the run stops when the aircraft is slower than this")
    max_duration: float = P(15.0, "s", "chosen: default cap on simulated time")


@dataclass(frozen=True)
class Params:
    """One complete parameter set.

    Parameters
    ----------
    tug : TugParams
        The towbarless tug.
    aircraft : AircraftParams
        The towed aircraft's sprung body.
    gear : GearParams
        The nose and main landing gear.
    puhs : PuhsParams
        The pick-up and hold system clamping the nose wheel.
    tug_tire : TireParams
        The tug's tyres.
    main_tire : TireParams
        The aircraft's main-gear tyres.
    wet : WetParams
        The water film of the wet condition.
    runway : RunwayParams
        Runway roughness synthesis.
    brakes : BrakeParams
        The tug's hydraulic brakes and anti-skid.
    sensors : SensorParams
        Accelerometers and wheel-speed sensors.
    sensing : SensingParams
        The sensing model: what the tug's computer receives (docs/sensing.md).
    friction_estimator : FrictionEstimatorParams
        The onboard friction estimate of the tug's tyres (control/friction.py).
    load_estimator : LoadEstimatorParams
        The onboard estimate of the axle and clamp loads (control/loads.py).
    estimator : EstimatorParams
        The towing-force estimator (UKF).
    control : ControlParams
        The follow-up braking controllers.
    sim : SimParams
        Time stepping and the braking scenario.
    """

    tug: TugParams = field(default_factory=TugParams)
    aircraft: AircraftParams = field(default_factory=AircraftParams)
    gear: GearParams = field(default_factory=GearParams)
    puhs: PuhsParams = field(default_factory=PuhsParams)
    tug_tire: TireParams = field(default_factory=TireParams)
    main_tire: TireParams = field(default_factory=_main_tire_default)
    wet: WetParams = field(default_factory=WetParams)
    runway: RunwayParams = field(default_factory=RunwayParams)
    brakes: BrakeParams = field(default_factory=BrakeParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    sensing: SensingParams = field(default_factory=SensingParams)
    friction_estimator: FrictionEstimatorParams = field(default_factory=FrictionEstimatorParams)
    load_estimator: LoadEstimatorParams = field(default_factory=LoadEstimatorParams)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    control: ControlParams = field(default_factory=ControlParams)
    sim: SimParams = field(default_factory=SimParams)


# ------------------------------------------------------------------- conditions
PATCH_WET_START_X = 3.0
"""World x where the wet patch of the ``patch-wet`` condition begins [m]: where the aircraft's
main wheel is when the stop's high-deceleration phase begins. Measured (preset ``paper``,
standard, seed 1, MuJoCo): the deceleration of the aircraft rises to its peak at the very
end of the stop (the Stribeck curve's friction grows as the speed falls), 10.4 m/s² at
aircraft x = 22.19 m for opt-fuzzy and 7.8 m/s² at 23.47 m for none (``aircraft_x_m``,
the displacement from the start); it is above 60 % of that peak from aircraft x = 21.0 m
(opt-fuzzy) and 21.6 m (none) to the stop. The main wheel starts at world x = -18.0 m,
so it is at x = 3.0 m when that phase begins and enters the patch then."""
PATCH_WET_END_X = 27.0
"""World x where the ``patch-wet`` condition's wet patch ends [m]: beyond the tug's front
wheel at the stop (it starts at x = 0.5 m; 0.5 + 23.7 m for the longer none stop = 24.2 m),
with 2.8 m for the longer stop on the wet patch itself. The tug's wheels (0.5 m and -3.5 m
at the start) enter it before and just after the brake onset and are on it through the
high-deceleration phase; the main wheel, 18.5 m behind the front wheel, enters it about 2 s
later, at the start of that phase: the aircraft's wheel meets the water later than the tug
(measured with this patch, seed 1: the front wheel's scale drops at t = 0.24 s, the rear's at
0.60 s, the main wheel's at 2.41 s for opt-fuzzy and 2.28 s for none; the stops end at aircraft
x = 22.7 m and 24.7 m, the front wheel at x = 23.2 m and 25.2 m, inside the patch).
No short patch can be entered by both the tug's front wheel and the main wheel while
braking: over the ~17 m stop they cover the disjoint stretches x = 6..23 m and -13..4 m."""
PATCH_WET_FILM = 3.0e-3
"""Water film on the ``patch-wet`` condition's patch [m]: 3 mm, the thickest film FAA AC
150/5320-12 still calls 'wet' (a local puddle stands deeper than the uniform 1 mm of the
``wet`` condition, ``WetParams.film_thickness``); the wet law's scale at 40 km/h is 0.60 on
the tug's tyres and 0.61 on the main tyre, against 0.72 and 0.73 at 1 mm."""
DRY_TO_WET_X = 14.5
"""World x from which the ``dry-to-wet`` condition's runway is wet, to its end [m]: where the
tug's front wheel is at mid-stop (preset ``paper``, standard, opt-fuzzy, seed 1: braking
from aircraft x = 5.6 m to 22.2 m, mid-stop at 13.9 m; the front wheel is 0.5 m ahead of
the tug's CG). The rear wheel, 4 m behind, crosses it at tug x = 18.0 m, three quarters into
the stop; the main wheel, 18.5 m behind the front wheel, stays on the dry runway (the
complement of ``patch-wet``, where the main wheel is the one that meets the water late).
The film is ``WetParams.film_thickness``, the ``wet`` condition's."""


@dataclass(frozen=True)
class Condition:
    """A braking condition: the paper's three of §4, and two whose friction changes along the runway.

    Parameters
    ----------
    name : str
        ``standard``, ``wet``, ``class-c``, ``patch-wet`` or ``dry-to-wet``.
    wet : bool
        Whether the runway carries the water film of :class:`WetParams` (the base surface).
    runway_class : str
        Roughness class of the runway (ISO 8608 letter, ``A`` or ``C``).
    patches : tuple of FrictionPatch
        Stretches of runway with their own friction (added to ``runway.friction_patches``;
        ``laws/surface.py``).
    wet_from_x : float or None
        World x [m] from which the runway is wet (the :class:`WetParams` film) to its end;
        None for none.
    """

    name: str
    wet: bool
    runway_class: str
    patches: tuple = ()
    wet_from_x: float | None = None

    @property
    def has_water(self) -> bool:
        """Whether some of the runway carries a water film: the base surface, a patch's
        ``film_m`` or the wet stretch (the ``wet`` group's parameters matter)."""
        return (self.wet or self.wet_from_x is not None
                or any(pt.film_m is not None for pt in self.patches))


CONDITIONS: dict[str, Condition] = {
    "standard": Condition("standard", wet=False, runway_class="A"),
    "wet": Condition("wet", wet=True, runway_class="A"),
    "class-c": Condition("class-c", wet=False, runway_class="C"),
    "patch-wet": Condition("patch-wet", wet=False, runway_class="A",
                           patches=(FrictionPatch(PATCH_WET_START_X, PATCH_WET_END_X, film_m=PATCH_WET_FILM),)),
    "dry-to-wet": Condition("dry-to-wet", wet=False, runway_class="A", wet_from_x=DRY_TO_WET_X),
}
"""Every condition, for :func:`get_condition` and the command line's ``--condition``."""
PAPER_CONDITIONS = ("standard", "wet", "class-c")
"""The paper's three conditions (§4): the study's tables, Figures 9-10, the seed spread and
every study variant iterate over these, and only these."""
CONTROLLERS = ("none", "avg-pi", "avg-fuzzy", "opt-fuzzy")
PRESETS = ("paper", "paper-model", "b737-800")


def get_condition(name: str) -> Condition:
    """The condition called ``name``; :class:`ParamError` naming the choices otherwise.

    Parameters
    ----------
    name : str
        A key of :data:`CONDITIONS`.
    """
    try:
        return CONDITIONS[name]
    except KeyError:
        raise ParamError(f"unknown condition {name!r}; choose one of {', '.join(CONDITIONS)}") from None


def longitudinal_masses(p: "Params") -> tuple[float, float]:
    """(tug, aircraft) masses that move longitudinally [kg].

    The tug's m1 includes its wheels. The aircraft moves as m2 + m3 + m4: the sprung
    mass and both unsprung masses ride on the same longitudinal coordinate x2 (paper
    §2.1; docs/model.md §10 leaves open whether m2 includes m3, m4: it does not, here).
    Every model (MuJoCo, analytic, estimator, controller) uses these two numbers.

    Parameters
    ----------
    p : Params
        The parameter set.
    """
    return p.tug.mass, p.aircraft.mass + p.gear.nlg_unsprung_mass + p.gear.mlg_unsprung_mass


# ------------------------------------------------------------------ validation
def _check_value(where: str, value: Any, rule: str, bounds: tuple[float, float] | None = None,
                 unit: str = "") -> None:
    if rule == "patches":
        patches = friction_patches_from(value, where)
        if patches != value:
            raise ParamError(f"{where} must be a tuple of FrictionPatch (apply_overrides converts TOML tables)")
        return
    if rule == "bool":
        if not isinstance(value, bool):
            raise ParamError(f"{where} must be true or false, got {value!r}")
        return
    if rule.startswith("choice:"):
        options = rule.split(":", 1)[1].split("|")
        if value not in options:
            raise ParamError(f"{where} must be one of {', '.join(options)}, got {value!r}")
        return
    if rule.startswith("int"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamError(f"{where} must be an integer, got {value!r}")
        if rule == "int_positive" and value <= 0:
            raise ParamError(f"{where} must be a positive integer, got {value}")
        if rule == "int_nonnegative" and value < 0:
            raise ParamError(f"{where} must be a non-negative integer, got {value}")
        _check_bounds(where, value, bounds, unit)
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError(f"{where} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParamError(f"{where} must be finite, got {value}")
    if rule == "positive" and v <= 0:
        raise ParamError(f"{where} must be positive, got {value}")
    if rule == "nonnegative" and v < 0:
        raise ParamError(f"{where} must be non-negative, got {value}")
    if rule == "angle" and not 0 < v < 90:
        raise ParamError(f"{where} must be an angle strictly between 0 and 90 degrees, got {value}")
    if rule == "fraction" and not 0 <= v <= 1:
        raise ParamError(f"{where} must lie in [0, 1], got {value}")
    if rule == "fraction_positive" and not 0 < v <= 1:
        raise ParamError(f"{where} must lie in (0, 1], got {value}")
    _check_bounds(where, v, bounds, unit)


def _check_bounds(where: str, value: float, bounds: tuple[float, float] | None, unit: str) -> None:
    if bounds is None:
        return
    lo, hi = bounds
    if not lo <= value <= hi:
        u = "" if unit in ("", "-") else f" {unit}"
        raise ParamError(f"{where} = {value:g}{u} is outside its plausible range [{lo:g}, {hi:g}]{u}")


def validate(params: Params) -> Params:
    """Check every field and the cross-field consistency; return ``params`` unchanged.

    Parameters
    ----------
    params : Params
        The parameter set to check.

    Raises
    ------
    ParamError
        With a one-line message naming the first offending field.
    """
    for group in dataclasses.fields(params):
        obj = getattr(params, group.name)
        for f in dataclasses.fields(obj):
            _check_value(f"{group.name}.{f.name}", getattr(obj, f.name), f.metadata["check"],
                         f.metadata["bounds"], f.metadata["unit"])
    t, a, g, p = params.tug, params.aircraft, params.gear, params.puhs
    if abs(t.nose_wheel_to_rear_axle - (t.cg_to_rear_axle - t.cg_to_nose_wheel)) > 1e-9:
        raise ParamError(
            f"tug.nose_wheel_to_rear_axle (l3 = {t.nose_wheel_to_rear_axle}) must equal "
            f"tug.cg_to_rear_axle - tug.cg_to_nose_wheel (lr - l2 = {t.cg_to_rear_axle - t.cg_to_nose_wheel})")
    if not t.cg_to_nose_wheel < t.cg_to_rear_axle:
        raise ParamError("tug.cg_to_nose_wheel (l2) must be smaller than tug.cg_to_rear_axle (lr): "
                         "the PUHS seat lies between the tug axles")
    if 2 * t.wheel_mass >= t.mass:
        raise ParamError("tug.wheel_mass must be well below half of tug.mass (the wheels are inside m1)")
    if g.main_wheel_mass >= g.mlg_unsprung_mass:
        raise ParamError("gear.main_wheel_mass must be below gear.mlg_unsprung_mass (the wheel is inside m4)")
    if a.cg_height <= a.nose_lift_height + a.nose_wheel_radius:
        raise ParamError("aircraft.cg_height must lie above the nose wheel centre")
    for tire in ("tug_tire", "main_tire"):
        tp = getattr(params, tire)
        if tp.mu_s < tp.mu_c:
            raise ParamError(f"{tire}.mu_s must be at least {tire}.mu_c")
        if abs(tp.pressure_B) >= 1:
            raise ParamError(f"{tire}.pressure_B must satisfy |B| < 1")
    nose_load = (a.mass * a.cg_to_main_wheel / (a.cg_to_nose_wheel + a.cg_to_main_wheel)
                 + g.nlg_unsprung_mass) * G
    ta, tb = math.radians(p.front_angle), math.radians(p.rear_angle)
    baffle_vertical = p.clamp_preload * (math.tan(ta) + math.tan(tb))
    if baffle_vertical > nose_load:
        raise ParamError(f"puhs.clamp_preload is too large: the baffles alone would lift the nose wheel "
                         f"({baffle_vertical:.0f} N up against a static nose load of {nose_load:.0f} N)")
    s = params.sim
    control_rate = 1.0 / (s.timestep * s.control_substeps)
    if params.estimator.rate < ESTIMATOR_MIN_RATE:
        raise ParamError(f"estimator.rate must be at least {ESTIMATOR_MIN_RATE:g} Hz, got {params.estimator.rate:g}")
    ratio = control_rate / params.estimator.rate
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise ParamError(f"estimator.rate ({params.estimator.rate:g} Hz) must divide the control rate "
                         f"1/(sim.timestep·sim.control_substeps) = {control_rate:g} Hz by an integer")
    if s.stop_speed >= s.initial_speed:
        raise ParamError("sim.stop_speed must be below sim.initial_speed")
    check_patches(params.runway.friction_patches, *params.runway.x_extent(),
                  "the runway (runway.start_x to runway.start_x + runway.length)")
    if params.runway.n_min >= params.runway.n_max:
        raise ParamError("runway.n_min must be below runway.n_max")
    if params.runway.resolution > 0.5 / params.runway.n_max:
        raise ParamError("runway.resolution must resolve the shortest wavelength: at most 0.5/runway.n_max m")
    c = params.control
    if not c.slip_speed_floor < c.slip_control_min_speed:
        raise ParamError(f"control.slip_speed_floor ({c.slip_speed_floor:g} m/s) must be below "
                         f"control.slip_control_min_speed ({c.slip_control_min_speed:g} m/s): the slip loop "
                         f"hands over to the holding torque between the two")
    if c.fuzzy_load_scale_max < 1.0:
        raise ParamError(f"control.fuzzy_load_scale_max must be at least 1 (the load factor is clipped to "
                         f"[1, fuzzy_load_scale_max]), got {c.fuzzy_load_scale_max:g}")
    for q in ("fuzzy_qp", "fuzzy_qi", "fuzzy_qd"):
        # the fuzzy surface's outputs span ±8/3 (fuzzy.SET_CENTROIDS): a q above 3/8 would
        # drive the adapted gain K0·(1 − 8/3·q) negative
        if getattr(c, q) > FUZZY_Q_MAX:
            raise ParamError(f"control.{q} must be at most 3/8 = {FUZZY_Q_MAX:g} (the fuzzy output ±8/3 "
                             f"would make the gain negative), got {getattr(c, q):g}")
    return params


# ---------------------------------------------------------------------- loading
def apply_overrides(params: Params, overrides: Mapping[str, Any], origin: str = "overrides") -> Params:
    """``params`` with ``{group: {field: value}}`` applied and validated.

    Integers given for float fields are accepted; unknown groups or fields are errors.

    Parameters
    ----------
    params : Params
        The set the overrides apply to.
    overrides : mapping
        ``{group: {field: value}}``, the shape of a TOML override file.
    origin : str
        Where the overrides come from (a file name, ``--set``), named in the error message.

    Raises
    ------
    ParamError
        One line naming the origin and the first bad group, field or value.
    """
    groups = {f.name: f for f in dataclasses.fields(params)}
    changes: dict[str, Any] = {}
    for gname, table in overrides.items():
        if gname not in groups:
            raise ParamError(f"{origin}: unknown parameter group {gname!r}; groups are {', '.join(groups)}")
        if not isinstance(table, Mapping):
            raise ParamError(f"{origin}: [{gname}] must be a table of field = value")
        obj = getattr(params, gname)
        names = {f.name: f for f in dataclasses.fields(obj)}
        kw = {}
        for key, value in table.items():
            if gname == "runway" and key == "class":
                raise ParamError(f"{origin}: runway.class is not a parameter: the roughness class comes from "
                                 f"--condition (standard, wet: A; class-c: C) or from `--runway CLASS|FILE.bin` "
                                 f"of aeotts run/crosscheck")
            if key not in names:
                raise ParamError(f"{origin}: unknown parameter {gname}.{key}")
            default = getattr(obj, key)
            if names[key].metadata["check"] == "patches":
                value = friction_patches_from(value, f"{origin}: {gname}.{key}" if origin != f"{gname}.{key}"
                                              else origin)
            elif isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            kw[key] = value
        changes[gname] = dataclasses.replace(obj, **kw)
    return validate(dataclasses.replace(params, **changes))


def set_dotted(params: Params, name: str, value: Any) -> Params:
    """``params`` with one field, given by its dotted name ``group.field``, replaced.

    Parameters
    ----------
    params : Params
        The parameter set.
    name : str
        Dotted field name, e.g. ``tug.mass``.
    value : object
        The new value, in the field's unit (validated).
    """
    if "." not in name:
        raise ParamError(f"parameter name {name!r} must be group.field")
    group, key = name.split(".", 1)
    return apply_overrides(params, {group: {key: value}}, origin=name)


def read_toml(path: str | Path, what: str, error: type[Exception] = ParamError) -> dict[str, Any]:
    """The TOML document at ``path``.

    Parameters
    ----------
    path : str or path
        The TOML file.
    what : str
        What the file is (``parameter file``, ``sweep spec``), for the error message.
    error : type of Exception
        Raised with a one-line message naming ``what`` and the file if it is missing,
        unreadable or malformed.
    """
    p = Path(path)
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{what} not found: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read {what} {p}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"malformed TOML in {p}: {exc}") from None


def parse_set(items: "list[str] | tuple[str, ...]") -> dict[str, dict[str, Any]]:
    """``--set group.field=value`` options as ``{group: {field: value}}`` (the shape of a TOML
    override file), for :func:`apply_overrides` to validate exactly as it validates a file.

    ``value`` is read as a TOML value (``1e4``, ``true``, ``"both"``); a bare word that is not
    TOML (``both``) is taken as a string. Raises :class:`ParamError` (one line) for an item
    without ``=`` or without a ``group.field`` name; unknown names and wrong types are
    :func:`apply_overrides`' errors.

    Parameters
    ----------
    items : list of str
        ``group.field=value`` strings.
    """
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        group, dot, key = name.partition(".")
        if not sep or not dot or not group or not key or "." in key or not text:
            raise ParamError(f"--set {item!r}: expected group.field=value (e.g. tug.mass=1.3e4)")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out.setdefault(group, {})[key] = value
    return out


def merge_overrides(*docs: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``{group: {field: value}}`` documents merged in order (a later value wins).

    Parameters
    ----------
    *docs : mapping
        Override documents, earliest first.
    """
    out: dict[str, dict[str, Any]] = {}
    for doc in docs:
        for group, table in doc.items():
            if isinstance(table, Mapping) and isinstance(out.get(group, {}), dict):
                out.setdefault(group, {}).update(table)
            else:
                out[group] = table
    return out


def digest(params: Params) -> str:
    """SHA-256 (hex) of the full resolved parameter set (:func:`as_dict` as canonical JSON):
    equal sets, equal digests, whatever preset, file or ``--set`` produced them.

    Parameters
    ----------
    params : Params
        The resolved parameter set.
    """
    text = json.dumps(as_dict(params), sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def describe(params: Params) -> list[dict[str, Any]]:
    """One row per field: dotted name, value, unit, symbol, source (for docs and reports).

    Parameters
    ----------
    params : Params
        The parameter set.
    """
    rows = []
    for group in dataclasses.fields(params):
        obj = getattr(params, group.name)
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if f.metadata["check"] == "patches":
                value = [_patch_table(pt) for pt in value]
            rows.append({"name": f"{group.name}.{f.name}", "value": value,
                         "unit": f.metadata["unit"], "symbol": f.metadata["symbol"],
                         "source": f.metadata["source"]})
    return rows


def _patch_table(patch: FrictionPatch) -> dict[str, float]:
    """A patch as its TOML table (the one of film_m and mu_scale it has)."""
    return {k: v for k, v in dataclasses.asdict(patch).items() if v is not None}


def as_dict(params: Params) -> dict[str, dict[str, Any]]:
    """``{group: {field: value}}``, the shape of a TOML override file.

    ``runway.friction_patches`` is a list of tables (each with the one of ``film_m`` and
    ``mu_scale`` it has), and is left out when there is none (its default): a set without
    patches has the same dictionary, hence the same :func:`digest` and sweep fingerprint,
    as before the field existed.

    Parameters
    ----------
    params : Params
        The parameter set.
    """
    out = dataclasses.asdict(params)
    patches = params.runway.friction_patches
    if patches:
        out["runway"]["friction_patches"] = [_patch_table(pt) for pt in patches]
    else:
        del out["runway"]["friction_patches"]
    return out
