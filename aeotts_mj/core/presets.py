r"""The named parameter sets: the paper's (``paper``, the defaults of :mod:`aeotts_mj.core.params`),
the paper's model as its equations have it (``paper_model``), a physically sourced Boeing
737-800 (``b737_800``); :func:`preset` looks one up by name and :func:`load_params`
resolves a run's set (preset, parameter file, ``--set`` items). The comparison of the
paper's aircraft with the real one is :mod:`aeotts_mj.apps.comparison`.

``paper_model()`` is the paper preset with the nose-gear load split of the paper's Eq. 6
(:data:`PAPER_LOAD_SPLIT`) and the follow-up braking methods as published (no feedback of
the estimated towing force): the model whose results stand beside the paper's Tables 3
and 4 (``aeotts reproduce``'s headline, ``aeotts run --preset paper-model``).

``b737_800()`` is the paper preset with the aircraft and gear values that public data
give for a real 737-800, each a module-level constant below with its source. The tug,
the PUHS, the tyre friction, the brakes, sensors, estimator, control and time stepping
stay the paper's (they describe the tug and our numerics, not the aircraft).

Sources
-------
[ACAP] Boeing, *737 Airplane Characteristics for Airport Planning*, D6-58325-7 Rev C,
       October 2025: the Next-Generation 737 document (737-600/-700/-800/-900, §2.1.3 the
       737-800's general characteristics, §2.2.6 its general dimensions, §2.3 ground
       clearances, §7 pavement data with §7.3 the ground loading). The preset used to cite
       D6-58325-6, which is the 737 Classic document (737-300/-400/-500). Checked here
       against public material that quotes Rev C (the document itself could not be read
       with our search tools): the wheelbase 51 ft 2 in (§2.2.6, 737-800W side view), the
       maximum design taxi weight 174,700 lb, MTOW 174,200 lb (79,016 kg), MZFW 138,300 lb
       (62,732 kg) and the overall length 39.47 m agree. Not checked (marked so below):
       the tyre sizes and pressures, the main-gear track and the §7 gear loads.
[CFR]  14 CFR 25.509(a)(3): F_TOW is computed for the design ramp weight (assessment.py).
[Ro]   J. Roskam, *Airplane Design* Part V, nondimensional radii of gyration of twin-jet
       transports, R_y ≈ 0.38 (pitch), used for J2 below.

What the planar half-model needs and what we chose
--------------------------------------------------
=============================  ===========  ==========================================
quantity                       value        origin
=============================  ===========  ==========================================
total aircraft mass            79,242 kg    [ACAP] §2.1.3 maximum design taxi (ramp)
                                            weight, 174,700 lb: a tow to the runway
                                            happens with fuel and payload aboard, and it
                                            is the W_T of [CFR]; the worst case for the NLG.
sprung mass m2                 76,842 kg    the total less the paper's unsprung masses
                                            m3 + m4 = 2,400 kg (kept: UNSOURCED)
wheelbase l4 + l5              15.60 m      [ACAP] §2.2.6, 51 ft 2 in, nose gear to main gear
CG ahead of main gear l5       1.000 m      6.72 % of the weight on the nose gear: the
                                            [ACAP] §7 ground-loading figure of 46.64 % of
                                            the weight per main-gear leg at 79,333 kg,
                                            1 − 2 × 0.4664 = 0.0672 (NOSE_LOAD_FRACTION)
CG height h2                   2.5 m        UNSOURCED: our component build-up, ±0.5 m
                                            (below; the ACAP's braked nose-gear load
                                            would give it, ``cg_height_from_braked_nose_load``)
pitch inertia J2               4.46e6 kg·m² [Ro] m·(R_y·L/2)², L = 39.47 m [ACAP] §2.2.6
nose tyre                      27x7.75R15   [ACAP] §2.1.3 (not checked); radius 0.343 m
                                            (already the paper preset's chosen value)
main tyre                      H44.5x16.5-21 [ACAP] §2.1.3, 205 psi (not checked); free
                                            radius 0.565 m, the paper's rolling radius
                                            0.56 m is kept; the patch length and κ follow
                                            the heavier load
=============================  ===========  ==========================================

CG height (UNSOURCED). Boeing does not publish the vertical CG. It can be back-solved
from the ACAP's §7 nose-gear load with braking at 10 ft/s² (3.048 m/s²) at the most
forward CG: V_NG,braked = V_NG,static + W·(a/g)·h/WB, so h = (V_NG,braked − V_NG,static)
·WB/(W·a/g) (:func:`cg_height_from_braked_nose_load`). Others have done this for the
737 MAX and found about 2.86 m; the 737-800's §7 figures were not at hand here, so the
preset keeps our build-up and marks it unsourced. The build-up, at the maximum taxi
weight: the fuselage shell, cabin and payload (about 55 % of the mass) sit around the
fuselage centroid, roughly 3.1 m above the ground (cabin floor ≈ 2.6 m, the height of
the forward entry door sill in the ACAP's ground-clearance figure, plus half a metre);
the wing box, the fuel in the wing tanks and the landing gear (about 35 %) at 1.5–1.9 m
(the low wing sits at the bottom of the fuselage, with 6° of dihedral); the engines
(about 10 %) at about 1.4 m (nacelle centreline, 0.5 m ground clearance plus the nacelle
radius). The weighted mean is 2.4–2.6 m; we take 2.5 m and call it uncertain by ±0.5 m.
The paper's 10 m is four times this, which is what makes its braking load transfer onto
the nose gear so large (``braking_load_transfer``). Measured effect of 2.86 m instead
of 2.5 m on the standard case at seed 1: see ``CG_HEIGHT`` (opt-fuzzy's peak NLG force 4.08
against 3.00 kN).

Main tyre patch: the paper preset's 0.44 m comes from 571.4 kN on four tyres at 1.41 MPa;
with this preset's 725 kN the same FAA equivalent-footprint rule (area = load/pressure,
area = 0.5227·L²) gives L = 0.496 m, and ``tire.fit_kappa`` at that length gives
κ = 2.600 1/m (1.29/L, as for the paper preset's 1.30/L); a test re-derives both.

The comparison
--------------
This module is data on top of :mod:`aeotts_mj.core.params` (it imports nothing else of the
package); :mod:`aeotts_mj.core.params` does not import it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

from aeotts_mj.core.params import PRESETS, G, ParamError, Params, apply_overrides, parse_set, read_toml, validate

__all__ = [
    "LB_KG", "FT_M", "IN_M", "MAX_TAXI_WEIGHT_LB", "MAX_TAXI_MASS", "MAX_TAKEOFF_WEIGHT_LB",
    "MAX_ZERO_FUEL_WEIGHT_LB", "WHEELBASE", "MAIN_GEAR_TRACK", "LENGTH", "MAIN_LEG_LOAD_FRACTION",
    "MAIN_LEG_LOAD_FRACTION_MASS", "NOSE_LOAD_FRACTION", "CG_HEIGHT", "CG_HEIGHT_ALTERNATIVE",
    "CG_HEIGHT_UNCERTAINTY", "ACAP_BRAKING_DECEL", "PITCH_GYRATION_RATIO", "NOSE_TIRE",
    "NOSE_TIRE_RADIUS", "MAIN_TIRE", "MAIN_TIRE_FREE_RADIUS", "MAIN_TIRE_PRESSURE",
    "FOOTPRINT_SHAPE", "B737_MAIN_TIRE_CONTACT_LENGTH", "B737_MAIN_TIRE_KAPPA", "PAPER_LOAD_SPLIT",
    "TABLE1_LOAD_SPLIT", "paper_model", "cg_height_from_braked_nose_load", "b737_800", "SOURCES",
    "preset", "load_params",
]

# ------------------------------------------------------------------ sources
LB_KG = 0.45359237
"""One avoirdupois pound [kg] (exact)."""
FT_M = 0.3048
"""One foot [m] (exact)."""
IN_M = 0.0254
"""One inch [m] (exact)."""

MAX_TAXI_WEIGHT_LB = 174_700.0
"""[ACAP] §2.1.3, 737-800 maximum design taxi weight (highest weight option) [lb]."""
MAX_TAXI_MASS = MAX_TAXI_WEIGHT_LB * LB_KG
"""= 79,242 kg: the total mass of the preset (sprung plus unsprung)."""
MAX_TAKEOFF_WEIGHT_LB = 174_200.0
"""[ACAP] §2.1.3, 737-800 maximum design takeoff weight [lb] (79,016 kg); for reference."""
MAX_ZERO_FUEL_WEIGHT_LB = 138_300.0
"""[ACAP] §2.1.3, 737-800 maximum design zero-fuel weight [lb] (62,732 kg); for reference:
the paper's 62.4 t total is close to it."""

WHEELBASE = (51 * 12 + 2) * IN_M
"""[ACAP] §2.2.6, 737-800 wheelbase, nose gear to main gear, 51 ft 2 in = 15.60 m."""
MAIN_GEAR_TRACK = (18 * 12 + 9) * IN_M
"""[ACAP] §2.2.6, 737 main gear track (strut centrelines), 18 ft 9 in = 5.72 m (not checked
against Rev C here). Not used by
the planar model (both main gears are one), recorded for completeness."""
LENGTH = (129 * 12 + 6) * IN_M
"""[ACAP] §2.2.6, 737-800 overall length, 129 ft 6 in = 39.47 m (for the radius of gyration)."""

MAIN_LEG_LOAD_FRACTION = 0.4664
"""[ACAP] §7 ground loading, 737-800: share of the weight on each main-gear leg [-], 46.64 %
at 79,333 kg (the published -800 figure we have; the table itself was not re-read here)."""
MAIN_LEG_LOAD_FRACTION_MASS = 79_333.0
"""[kg] The weight that figure is given at (174,900 lb); the share is a CG position, applied
here at the preset's 79,242 kg."""
NOSE_LOAD_FRACTION = 1.0 - 2.0 * MAIN_LEG_LOAD_FRACTION
"""Share of the aircraft's weight on the nose gear at rest [-]: 1 − 2 × 0.4664 = 0.0672 from
MAIN_LEG_LOAD_FRACTION (two main legs). It places the CG (l4 + l5)·(0.0672·M − m3)/m2 =
1.000 m ahead of the main gear (the unsprung nose mass m3 counted in the nose load). The
preset used 8 % before, a textbook value (Raymer ch. 11: 8–15 %) without a 737 source; measured
on the standard case at seed 1, 8 % gave opt-fuzzy a peak NLG force of 3.63 kN against 3.00 kN
with 6.72 % (tug not braking: 104.7 against 106.6 kN)."""
CG_HEIGHT = 2.5
"""Height of the aircraft CG above the ground [m]. UNSOURCED: our component build-up (module
doc), uncertain by ±0.5 m; no 737-800 braked nose-gear load was at hand to back-solve it
(``cg_height_from_braked_nose_load``). The paper's Table 1 gives 10 m. Its effect, measured on
the standard case at seed 1 (``presets.compare``'s runs) with CG_HEIGHT_ALTERNATIVE = 2.86 m
instead: opt-fuzzy's peak NLG force 4.08 kN against 3.00 kN (RMS 1.15 against 0.87 kN); with
the tug not braking, the peak 94.7 against 106.6 kN, the rise of the nose-gear load while
braking 152.0 against 136.2 kN and the largest pitch 3.6° against 3.2°; the braking distance
moves by 1 %."""
CG_HEIGHT_ALTERNATIVE = 2.86
"""[m] The CG height others back-solved for the 737 MAX from its ACAP's braked nose-gear load:
the case the preset's unsourced 2.5 m is compared with (CG_HEIGHT)."""
CG_HEIGHT_UNCERTAINTY = 0.5
"""[m] The build-up's spread (2.4–2.6 m) widened for the unknown mass split."""
ACAP_BRAKING_DECEL = 10.0 * 0.3048
"""[m/s²] The deceleration of the ACAP §7 nose-gear braking load: 10 ft/s² = 3.048 m/s²."""
PITCH_GYRATION_RATIO = 0.38
"""[Ro] nondimensional pitch radius of gyration R_y = 2·k_y/L of twin-jet transports."""

NOSE_TIRE = "27x7.75R15"
"""[ACAP] §2.1.3, 737-800 nose gear tyre size (two tyres); not checked against Rev C here."""
NOSE_TIRE_RADIUS = 27 * IN_M / 2
"""Outer radius of the 27 in nose tyre [m] = 0.343 m."""
MAIN_TIRE = "H44.5x16.5-21"
"""[ACAP] §2.1.3, 737-800 main gear tyre size (four tyres, 205 psi); not checked against Rev C here."""
MAIN_TIRE_FREE_RADIUS = 44.5 * IN_M / 2
"""Outer radius of the 44.5 in main tyre [m] = 0.565 m (the paper's rolling radius is 0.56 m)."""
MAIN_TIRE_PRESSURE = 205 * 6894.757293168
"""[ACAP] §2.1.3 main tyre inflation (not checked against Rev C here), 205 psi = 1.413 MPa (params.MAIN_TIRE_INFLATION, 1.41e6 Pa)."""
FOOTPRINT_SHAPE = 0.5227
"""FAA equivalent tyre footprint: area = 0.5227·L² (the rule used for the paper preset's
main-tyre patch in params.MAIN_TIRE_CONTACT_LENGTH)."""
B737_MAIN_TIRE_CONTACT_LENGTH = 0.496
"""Main tyre patch length of the ``b737-800`` preset at its static main-gear load [m] (725.1 kN
on four tyres at 1.41 MPa: 0.1286 m² each, L = sqrt(A/0.5227)); re-derived by a test. The
``paper`` preset's is ``params.MAIN_TIRE_CONTACT_LENGTH`` (0.44 m at 571.4 kN)."""
B737_MAIN_TIRE_KAPPA = 2.600
"""``tire.fit_kappa`` at L = 0.496 m [1/m] (1.29/L): the ``b737-800`` preset's main tyre;
re-derived by a test. The ``paper`` preset's is ``params.MAIN_TIRE_KAPPA`` (2.95 1/m at 0.44 m)."""


PAPER_LOAD_SPLIT = {"tug": {"cg_to_nose_wheel": 0.05, "nose_wheel_to_rear_axle": 3.45}}
"""The paper's Eq. 6 divides the nose-gear load between the tug axles as lr/(l1+lr) to the
front, which is right only if the PUHS seat sat at the tug CG (docs/model.md §4). Moving the
seat to 5 cm behind the CG (l2 + l3 = lr kept) gives that split (front 147 kN, rear
21 kN at rest against 127/41 kN with Table 1's l2 = 2 m). It leaves the tug's rear axle
lightly loaded, which is what makes the average distribution run out of adhesion in the
paper."""

_TUG = Params().tug
TABLE1_LOAD_SPLIT = {"tug": {"cg_to_nose_wheel": _TUG.cg_to_nose_wheel,
                             "nose_wheel_to_rear_axle": _TUG.nose_wheel_to_rear_axle}}
"""Table 1's l2, l3 (the paper preset's): the lever-rule split about the printed seat."""


def paper_model() -> Params:
    """The paper's model: the paper preset with Eq. 6's load split and the methods as
    published (``control.ft_correction = false``), validated."""
    return apply_overrides(preset("paper"), {**PAPER_LOAD_SPLIT, "control": {"ft_correction": False},
                                             "sensing": {"model": "oracle"}},
                           origin="preset paper-model")


def cg_height_from_braked_nose_load(weight: float, nose_static: float, nose_braked: float, wheelbase: float,
                                    decel: float = ACAP_BRAKING_DECEL) -> float:
    r"""CG height [m] back-solved from the ACAP's nose-gear loads without and with braking.

    Braking at ``decel`` [m/s²] moves W·(a/g)·h/WB onto the nose gear (rigid body, moments
    about the main-gear contact), so

    .. math:: h = (V_{NG,braked} - V_{NG,static}) \cdot WB / (W \cdot a/g)

    Parameters
    ----------
    weight : float
        Aircraft weight W the loads are given at [N] (or any force unit, as the loads).
    nose_static, nose_braked : float
        Nose-gear vertical load at rest and braking at ``decel`` [same unit as ``weight``].
    wheelbase : float
        Nose gear to main gear [m].
    decel : float, optional
        Deceleration of the braked case [m/s²] (default the ACAP's 10 ft/s²).
    """
    return (nose_braked - nose_static) * wheelbase / (weight * decel / G)


def b737_800() -> Params:
    """The physically sourced 737-800 preset (module doc): the paper's tug and numerics,
    a real 737-800's mass, wheelbase, CG position and height, validated."""
    base = preset("paper")
    gear = base.gear
    m_unsprung = gear.nlg_unsprung_mass + gear.mlg_unsprung_mass
    m2 = MAX_TAXI_MASS - m_unsprung
    # the nose gear carries NOSE_LOAD_FRACTION of the total weight: m2·l5/WB + m3 = f·M
    l5 = (NOSE_LOAD_FRACTION * MAX_TAXI_MASS - gear.nlg_unsprung_mass) * WHEELBASE / m2
    l4 = WHEELBASE - l5
    aircraft = dataclasses.replace(
        base.aircraft,
        mass=m2,
        pitch_inertia=MAX_TAXI_MASS * (PITCH_GYRATION_RATIO * LENGTH / 2) ** 2,
        cg_height=CG_HEIGHT,
        cg_to_nose_wheel=l4,
        cg_to_main_wheel=l5,
        nose_wheel_radius=NOSE_TIRE_RADIUS,
    )
    main_tire = dataclasses.replace(base.main_tire, contact_length=B737_MAIN_TIRE_CONTACT_LENGTH,
                                    kappa=B737_MAIN_TIRE_KAPPA)
    return validate(dataclasses.replace(base, aircraft=aircraft, main_tire=main_tire))


SOURCES: dict[str, str] = {
    "aircraft.mass": "MTW 174,700 lb [ACAP D6-58325-7 Rev C §2.1.3] = 79,242 kg total, less m3 + m4 = 2,400 kg "
                     "(paper's, unsourced)",
    "aircraft.pitch_inertia": "m·(R_y·L/2)², R_y = 0.38 [Roskam Part V], L = 129 ft 6 in [ACAP §2.2.6]",
    "aircraft.cg_height": "UNSOURCED: 2.5 m ± 0.5 m, our component build-up (no 737-800 braked nose-gear load "
                          "at hand to back-solve it)",
    "aircraft.cg_to_nose_wheel": "wheelbase 51 ft 2 in [ACAP §2.2.6] less cg_to_main_wheel",
    "aircraft.cg_to_main_wheel": "6.72 % of the weight on the nose gear: 46.64 % per main-gear leg at 79,333 kg "
                                 "[ACAP §7], 1 − 2 × 0.4664",
    "aircraft.nose_wheel_radius": "27x7.75R15 nose tyre [ACAP §2.1.3, not checked]: 27 in / 2",
    "main_tire.contact_length": "static main-gear load on 4 H44.5x16.5-21 at 205 psi [ACAP §2.1.3, not checked], "
                                "FAA footprint 0.5227·L²",
    "main_tire.kappa": "tire.fit_kappa at the patch length above",
}
"""Where each changed field comes from (for reports and ``aeotts info``)."""


# ---------------------------------------------------------------------- lookup
_BUILDERS: dict[str, Callable[[], Params]] = {"paper": Params, "paper-model": paper_model, "b737-800": b737_800}
"""The builder of each name of :data:`aeotts_mj.core.params.PRESETS` (``paper``: the defaults)."""
assert tuple(_BUILDERS) == PRESETS, "params.PRESETS and presets._BUILDERS name the same presets"


def preset(name: str = "paper") -> Params:
    """A named preset (:data:`aeotts_mj.core.params.PRESETS`), validated.

    Parameters
    ----------
    name : str
        ``paper``, ``paper-model`` or ``b737-800``.

    Raises
    ------
    ParamError
        If ``name`` is not a preset.
    """
    try:
        build = _BUILDERS[name]
    except KeyError:
        raise ParamError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}") from None
    return validate(build())


def load_params(path: str | Path | None = None, preset_name: str = "paper",
                sets: "list[str] | tuple[str, ...]" = ()) -> Params:
    """The preset with the overrides of the TOML file at ``path`` (if any) and then the
    ``--set group.field=value`` items ``sets`` (:func:`aeotts_mj.core.params.parse_set`), validated.

    Parameters
    ----------
    path : str or path, optional
        TOML parameter file (tables ``[group]``, keys the field names); None for none.
    preset_name : str
        The preset the overrides apply to (:func:`preset`).
    sets : list of str
        ``group.field=value`` items, applied after the file (they win).

    Raises
    ------
    ParamError
        One line naming the bad file, item or field.
    """
    params = preset(preset_name)
    if path is not None:
        params = apply_overrides(params, read_toml(path, "parameter file"), origin=str(path))
    if sets:
        params = apply_overrides(params, parse_set(sets), origin="--set")
    return params
