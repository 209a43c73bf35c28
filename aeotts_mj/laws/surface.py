r"""The runway's surface friction under each wheel: the condition's base surface and its patches.

A run's surface is the condition's base surface (dry: scale 1; wet: the water film of
:class:`~aeotts_mj.core.params.WetParams`, :func:`aeotts_mj.laws.tire.surface_scale`)
with stretches of runway whose friction differs (:class:`~aeotts_mj.core.params.FrictionPatch`):
the parameter set's ``runway.friction_patches`` and the condition's own patches
(``Condition.patches``, and ``Condition.wet_from_x``: wet from that x to the runway's
end). :func:`run_patches` merges and checks them once per run; :func:`wheel_scales`
gives the three wheels' scales per control period, for both engines.

The law, per wheel i (tug front, tug rear, aircraft main) with its contact point at world
x_i (the wheel centre projected down onto the runway: ``Physics.wheel_x``)::

    scale_i = mu_scale                                if a patch with mu_scale covers x_i
            = surface_scale(v, tyre_i, film = film_m) if a patch with film_m covers x_i
            = the condition's base scale              otherwise (1 dry, the wet film's scale wet)

A patch covers ``start_x_m <= x < end_x_m``. ``v`` is the speed the wet law is evaluated at:
the aircraft's speed for every wheel, as the base wet surface has always used (the tug and
the aircraft are coupled by the clamp; their speeds differ by the clamp's compliance, a few
cm/s, which moves the hydroplaning term (v/V_P)² by less than 1e-4). The scales are held
over the control period (the state at its start), like every input of the engines.

With no patch the scales are :func:`aeotts_mj.laws.tire.wheel_scales`' exactly (the same
function, the same floats).
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

from aeotts_mj.core.params import Condition, FrictionPatch, ParamError, Params, check_patches
from aeotts_mj.laws import tire

__all__ = ["run_patches", "patch_at", "wheel_scales"]


def run_patches(params: Params, condition: Condition, extent: tuple[float, float] | None = None,
                runway: str = "the runway") -> tuple[FrictionPatch, ...]:
    """The run's friction patches: ``params.runway.friction_patches`` and the condition's,
    sorted by ``start_x_m`` and checked against the runway and each other.

    Parameters
    ----------
    params : Params
        The parameter set (its patches, its runway extent, its wet film).
    condition : params.Condition
        The case's condition: its ``patches`` and its ``wet_from_x`` [m] (wet, with
        ``params.wet``'s film, from there to the runway's end).
    extent : (float, float), optional
        World x of the runway's first and last sample [m]: the heightfield the run uses
        (default ``params.runway.x_extent()``).
    runway : str
        How the runway is named in an error message.

    Returns
    -------
    tuple of FrictionPatch
        Sorted by ``start_x_m``; empty when neither the parameters nor the condition has one.

    Raises
    ------
    ParamError
        A patch outside the runway, or two patches (named by their source) that overlap.
    """
    x_lo, x_hi = params.runway.x_extent() if extent is None else (float(extent[0]), float(extent[1]))
    labelled = [(f"runway.friction_patches[{i}]", pt) for i, pt in enumerate(params.runway.friction_patches)]
    labelled += [(f"condition {condition.name}'s patch {i}", pt) for i, pt in enumerate(condition.patches)]
    if condition.wet_from_x is not None:
        if not condition.wet_from_x < x_hi:
            raise ParamError(f"condition {condition.name} is wet from x = {condition.wet_from_x:g} m on, beyond the "
                             f"end of {runway} (x = {x_hi:g} m)")
        labelled.append((f"condition {condition.name}'s wet stretch",
                         FrictionPatch(condition.wet_from_x, x_hi, film_m=params.wet.film_thickness)))
    if not labelled:
        return ()
    check_patches(tuple(pt for _, pt in labelled), x_lo, x_hi, runway, labels=tuple(lb for lb, _ in labelled))
    return tuple(sorted((pt for _, pt in labelled), key=lambda pt: pt.start_x_m))


def patch_at(patches: Sequence[FrictionPatch], x: float) -> FrictionPatch | None:
    """The patch covering world x [m] (``start_x_m <= x < end_x_m``), or None.

    Parameters
    ----------
    patches : sequence of FrictionPatch
        Non-overlapping patches (:func:`run_patches`).
    x : float
        World x of a wheel's contact point [m].
    """
    for pt in patches:
        if pt.start_x_m <= x < pt.end_x_m:
            return pt
    return None


def wheel_scales(params: Params, wet: bool, v: float, wheel_x: Sequence[float],
                 patches: Sequence[FrictionPatch] = ()) -> tuple[float, float, float]:
    """Surface friction scale of each wheel (tug front, tug rear, aircraft main) [-].

    Parameters
    ----------
    params : Params
        The parameter set (the tyres' inflation, the wet film).
    wet : bool
        The condition's base surface: the wet film of ``params.wet`` (True) or dry.
    v : float
        The speed the wet law is evaluated at [m/s] (the aircraft's, >= 0; module docstring).
    wheel_x : (float, float, float)
        World x of the three wheels' contact points [m] (``Physics.wheel_x``).
    patches : sequence of FrictionPatch
        The run's patches (:func:`run_patches`); empty: :func:`tire.wheel_scales` exactly.

    Returns
    -------
    (float, float, float)
        The scales, 1 on a dry runway.
    """
    base = tire.wheel_scales(params, wet, v)
    if not patches:
        return base
    tires = (params.tug_tire, params.tug_tire, params.main_tire)
    out = list(base)
    for i, x in enumerate(wheel_x):
        pt = patch_at(patches, x)
        if pt is None:
            continue
        if pt.mu_scale is not None:
            out[i] = float(pt.mu_scale)
        else:
            out[i] = float(tire.surface_scale(v, tires[i], dataclasses.replace(params.wet, film_thickness=pt.film_m)))
    return out[0], out[1], out[2]
