r"""The paper's aircraft against a physically sourced 737-800: closed-form statics and
braking load transfer of each preset, and the simulated comparison (``aeotts reproduce``
writes it to ``preset_comparison.md``).

The two parameter sets are :mod:`aeotts_mj.core.presets`' ``paper`` and ``b737-800``; this
module runs simulations, so it sits above the simulation loop (:mod:`aeotts_mj.loop.simulation`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from aeotts_mj.core import assessment
from aeotts_mj.engines import model
from aeotts_mj.core.params import G, Params, longitudinal_masses
from aeotts_mj.core.presets import b737_800, preset
from aeotts_mj.loop.period import run_keeping_partial
from aeotts_mj.loop.simulation import Simulation

__all__ = [
    "braking_load_transfer", "static_summary", "compare", "compare_markdown",
]


# ----------------------------------------------------------- closed forms
def braking_load_transfer(params: Params, decel: float) -> float:
    r"""Extra nose-gear load [N] of the aircraft decelerating at ``decel`` [m/s²], rigid body.

    .. math:: \Delta W_{nose} = m_2 \, a \, h_2 / (l_4 + l_5)

    (the pitching moment of the sprung mass's inertia force about the main-gear contact,
    carried by the nose gear at a lever of the wheelbase; the unsprung masses ride low
    and are left out, as is the towing force's own small moment).

    Parameters
    ----------
    params : Params
        The parameter set (aircraft mass m2, CG height h2, CG to the gears l4, l5).
    decel : float
        The aircraft's deceleration a [m/s²].
    """
    a = params.aircraft
    return a.mass * decel * a.cg_height / (a.cg_to_nose_wheel + a.cg_to_main_wheel)


def static_summary(params: Params) -> dict[str, float]:
    """Static loads [N] of the closed-form statics plus the weight and F_TOW of a preset.

    Parameters
    ----------
    params : Params
        The preset's parameter set.
    """
    s = model.statics(params)
    m_tug, m_ac = longitudinal_masses(params)
    w = m_ac * G
    f_tow, _ = assessment.f_tow_N(w)
    return {"aircraft_mass_kg": m_ac, "aircraft_weight_N": w, "f_tow_N": f_tow,
            "nose_gear_static_N": s.puhs, "main_gear_static_N": s.main_gear,
            "nose_load_fraction": s.puhs / (s.puhs + s.main_gear),
            "tug_front_static_N": s.tug_front, "tug_rear_static_N": s.tug_rear,
            "cg_height_m": params.aircraft.cg_height,
            "wheelbase_m": params.aircraft.cg_to_nose_wheel + params.aircraft.cg_to_main_wheel,
            "load_transfer_per_mps2_N": braking_load_transfer(params, 1.0),
            "load_transfer_per_g_fraction": params.aircraft.cg_height
            / (params.aircraft.cg_to_nose_wheel + params.aircraft.cg_to_main_wheel)}


# -------------------------------------------------------------- comparison
def _run(params: Params, controller: str, seed: int, duration: float | None) -> dict[str, Any]:
    try:
        res, failed = run_keeping_partial(lambda: Simulation(params, "standard", controller, seed).run(duration))
    except Exception as exc:  # a controller still under construction: report, do not stop
        return {"controller": controller, "error": f"{type(exc).__name__}: {exc}"}
    if res is None:
        return {"controller": controller, "error": str(failed)}
    m = res.metrics()
    c, w = res.columns, res.window()
    _, m_ac = longitudinal_masses(params)
    a = assessment.assess(c["time_s"][w], c["ft_N"][w], m_ac * G)
    fgf = c["fgf_N"]
    k0 = int(np.argmax(w))                       # the first sample at brake onset
    v2, t = c["aircraft_speed_mps"][w], c["time_s"][w]
    mean_decel = float((v2[0] - v2[-1]) / (t[-1] - t[0])) if t.size > 1 else math.nan
    out = {"controller": controller, "peak_nlg_force_N": m["peak_nlg_force_N"],
           "rms_nlg_force_N": m["rms_nlg_force_N"], "braking_distance_m": m["braking_distance_m"],
           "stop_time_s": m["stop_time_s"], "nlg_limit_ratio": a["nlg_limit_ratio"],
           "f_tow_N": a["f_tow_N"], "mean_decel_mps2": mean_decel,
           "nose_gear_load_onset_N": float(fgf[k0]),
           "nose_gear_load_max_N": float(np.nanmax(fgf[w])),
           "nose_gear_load_rise_N": float(np.nanmax(fgf[w]) - fgf[k0]),
           "nose_load_transfer_per_mps2_N": float(np.nanmean(fgf[w] - fgf[k0]) / mean_decel),
           "aircraft_pitch_max_deg": float(np.degrees(np.nanmax(np.abs(c["aircraft_pitch_rad"][w])))),
           "stopped": m["stopped"]}
    if res.partial:
        out["error"] = res.failure
    return out


def compare(paper: Params | None = None, b737: Params | None = None, controllers=("none", "opt-fuzzy"),
            seed: int = 1, duration: float | None = None) -> dict[str, Any]:
    """Run the standard case for both presets and return their static and braking loads.

    Returns ``{"paper": {...}, "b737-800": {...}, "ratios": {...}}`` where each preset has
    ``static`` (``static_summary``) and ``runs`` (one dict per controller: peak and RMS NLG
    force, braking distance, nlg_limit_ratio, mean deceleration, the nose-gear vertical load
    at onset and its rise while braking, the largest aircraft pitch). A controller that
    fails is reported with its ``error``; the others still run.

    Parameters
    ----------
    paper : Params, optional
        The paper's set (default: the ``paper`` preset).
    b737 : Params, optional
        The 737-800's set (default: the ``b737-800`` preset).
    controllers : sequence of str
        Controllers to run on each.
    seed : int
        Seed of the sensor noise.
    duration : float, optional
        Cap on simulated time [s] (default: ``sim.max_duration``).
    """
    paper = preset("paper") if paper is None else paper
    b737 = b737_800() if b737 is None else b737
    out: dict[str, Any] = {"seed": seed, "condition": "standard", "controllers": list(controllers)}
    for name, p in (("paper", paper), ("b737-800", b737)):
        out[name] = {"static": static_summary(p), "runs": {k: _run(p, k, seed, duration) for k in controllers}}
    sp, sb = out["paper"]["static"], out["b737-800"]["static"]
    ratios = {"load_transfer_per_g_fraction": sb["load_transfer_per_g_fraction"] / sp["load_transfer_per_g_fraction"],
              "load_transfer_per_mps2_N": sb["load_transfer_per_mps2_N"] / sp["load_transfer_per_mps2_N"],
              "nose_gear_static_N": sb["nose_gear_static_N"] / sp["nose_gear_static_N"],
              "f_tow_N": sb["f_tow_N"] / sp["f_tow_N"]}
    rp, rb = out["paper"]["runs"].get("none", {}), out["b737-800"]["runs"].get("none", {})
    if "nose_gear_load_rise_N" in rp and "nose_gear_load_rise_N" in rb and rp["nose_gear_load_rise_N"] > 0:
        ratios["nose_gear_load_rise_none"] = rb["nose_gear_load_rise_N"] / rp["nose_gear_load_rise_N"]
        # the simulated quasi-static transfer per unit weight and per m/s², as the closed form's ratio
        ratios["simulated_transfer_per_weight_none"] = (
            (rb["nose_load_transfer_per_mps2_N"] / sb["aircraft_weight_N"])
            / (rp["nose_load_transfer_per_mps2_N"] / sp["aircraft_weight_N"]))
    out["ratios"] = ratios
    return out


def _kn(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x / 1e3:.1f}"


def compare_markdown(cmp: dict[str, Any]) -> str:
    """The study report's section comparing the two presets (from :func:`compare`).

    Parameters
    ----------
    cmp : dict
        The output of :func:`compare`.

    Returns
    -------
    str
        Markdown text.
    """
    sp, sb, r = cmp["paper"]["static"], cmp["b737-800"]["static"], cmp["ratios"]
    L = ["## The paper preset against a physically sourced 737-800", "",
         "The `b737-800` preset keeps the paper's tug, clamp, tyre friction, brakes and control and "
         "replaces the aircraft by a real 737-800 (module `aeotts_mj.core.presets`, each value with its "
         "source): the maximum taxi mass of 79,242 kg (174,700 lb, the weight a tow to the runway "
         "carries and the design ramp weight of 14 CFR 25.509), the 15.60 m wheelbase, "
         f"{100 * sb['nose_load_fraction']:.2f} % of the weight on the nose gear (46.64 % per main-gear leg, "
         f"Boeing D6-58325-7 §7), and a CG height of {sb['cg_height_m']:.2f} m (unsourced, our build-up, "
         "± 0.5 m) instead of the paper's 10 m.", "",
         "| quantity | paper | b737-800 | ratio |", "|---|---|---|---|",
         f"| aircraft mass (kg) | {sp['aircraft_mass_kg']:,.0f} | {sb['aircraft_mass_kg']:,.0f} "
         f"| {sb['aircraft_mass_kg'] / sp['aircraft_mass_kg']:.2f} |",
         f"| CG height (m) | {sp['cg_height_m']:.1f} | {sb['cg_height_m']:.1f} "
         f"| {sb['cg_height_m'] / sp['cg_height_m']:.2f} |",
         f"| wheelbase (m) | {sp['wheelbase_m']:.2f} | {sb['wheelbase_m']:.2f} "
         f"| {sb['wheelbase_m'] / sp['wheelbase_m']:.2f} |",
         f"| static nose-gear load (kN) | {_kn(sp['nose_gear_static_N'])} | {_kn(sb['nose_gear_static_N'])} "
         f"| {r['nose_gear_static_N']:.2f} |",
         f"| static main-gear load (kN) | {_kn(sp['main_gear_static_N'])} | {_kn(sb['main_gear_static_N'])} "
         f"| {sb['main_gear_static_N'] / sp['main_gear_static_N']:.2f} |",
         f"| nose-load transfer per unit weight and g, h2/(l4+l5) | {sp['load_transfer_per_g_fraction']:.3f} "
         f"| {sb['load_transfer_per_g_fraction']:.3f} | {r['load_transfer_per_g_fraction']:.2f} |",
         f"| nose-load transfer per m/s² (kN) | {_kn(sp['load_transfer_per_mps2_N'])} "
         f"| {_kn(sb['load_transfer_per_mps2_N'])} | {r['load_transfer_per_mps2_N']:.2f} |",
         f"| F_TOW, 14 CFR 25.509 (kN) | {_kn(sp['f_tow_N'])} | {_kn(sb['f_tow_N'])} | {r['f_tow_N']:.2f} |"]
    for k in cmp["controllers"]:
        a, b = cmp["paper"]["runs"][k], cmp["b737-800"]["runs"][k]
        if "error" in a or "error" in b:
            L.append(f"| {k}: not compared | {a.get('error', 'ok')} | {b.get('error', 'ok')} | |")
            continue
        L += [f"| {k}: peak NLG force (kN) | {_kn(a['peak_nlg_force_N'])} | {_kn(b['peak_nlg_force_N'])} "
              f"| {b['peak_nlg_force_N'] / a['peak_nlg_force_N']:.2f} |",
              f"| {k}: RMS NLG force (kN) | {_kn(a['rms_nlg_force_N'])} | {_kn(b['rms_nlg_force_N'])} "
              f"| {b['rms_nlg_force_N'] / a['rms_nlg_force_N']:.2f} |",
              f"| {k}: peak / F_TOW | {a['nlg_limit_ratio']:.2f} | {b['nlg_limit_ratio']:.2f} "
              f"| {b['nlg_limit_ratio'] / a['nlg_limit_ratio']:.2f} |",
              f"| {k}: braking distance (m) | {a['braking_distance_m']:.2f} | {b['braking_distance_m']:.2f} "
              f"| {b['braking_distance_m'] / a['braking_distance_m']:.2f} |",
              f"| {k}: rise of the nose-gear load while braking (kN) | {_kn(a['nose_gear_load_rise_N'])} "
              f"| {_kn(b['nose_gear_load_rise_N'])} "
              f"| {b['nose_gear_load_rise_N'] / a['nose_gear_load_rise_N'] if a['nose_gear_load_rise_N'] > 0 else math.nan:.2f} |",
              f"| {k}: mean rise of the nose-gear load per m/s² of mean deceleration (kN; closed form "
              f"{_kn(sp['load_transfer_per_mps2_N'])} and {_kn(sb['load_transfer_per_mps2_N'])}) "
              f"| {_kn(a['nose_load_transfer_per_mps2_N'])} | {_kn(b['nose_load_transfer_per_mps2_N'])} "
              f"| {b['nose_load_transfer_per_mps2_N'] / a['nose_load_transfer_per_mps2_N']:.2f} |",
              f"| {k}: largest aircraft pitch (deg) | {a['aircraft_pitch_max_deg']:.2f} "
              f"| {b['aircraft_pitch_max_deg']:.2f} | |"]
    L += ["", _explanation(cmp), ""]
    return "\n".join(L)


def _explanation(cmp: dict[str, Any]) -> str:
    sp, sb, r = cmp["paper"]["static"], cmp["b737-800"]["static"], cmp["ratios"]
    text = (
        f"The main difference is the CG height. Braking at a deceleration a moves m2·a·h2/(l4+l5) "
        f"onto the nose gear: {sp['load_transfer_per_g_fraction']:.3f} of the aircraft's weight per g "
        f"with the paper's 10 m over 16 m, {sb['load_transfer_per_g_fraction']:.3f} with "
        f"{sb['cg_height_m']:.2f} m over {sb['wheelbase_m']:.1f} m, "
        f"{r['load_transfer_per_g_fraction']:.2f} times as much (about a quarter; "
        f"{r['load_transfer_per_mps2_N']:.2f} times in newtons, the 737-800 being {sb['aircraft_mass_kg'] / sp['aircraft_mass_kg']:.2f} "
        f"times heavier). With the paper's height the aircraft pitches nose-down by degrees and over "
        f"100 kN swings onto the nose gear and the tug, whose axle loads, and so its adhesion, ride on "
        f"the aircraft's pitch mode; with the real height the nose-gear load swings less than half as "
        f"much and the tug's braking capacity is steadier.")
    rn = r.get("nose_gear_load_rise_none")
    if rn is not None:
        a, b = cmp["paper"]["runs"]["none"], cmp["b737-800"]["runs"]["none"]
        text += (f" In the simulation with the tug not braking, the nose-gear load rises on average by "
                 f"{_kn(a['nose_load_transfer_per_mps2_N'])} kN (paper) and {_kn(b['nose_load_transfer_per_mps2_N'])} kN "
                 f"(b737-800) per m/s² of mean deceleration, against {_kn(sp['load_transfer_per_mps2_N'])} and "
                 f"{_kn(sb['load_transfer_per_mps2_N'])} kN in closed form; per unit weight the ratio is "
                 f"{r['simulated_transfer_per_weight_none']:.2f} (closed form {r['load_transfer_per_g_fraction']:.2f}: "
                 f"the closed form leaves out the unsprung masses and the towing force's own moment). Its peak, "
                 f"with the overshoot of the aircraft's pitch mode on the 1 s brake ramp, rises by "
                 f"{_kn(a['nose_gear_load_rise_N'])} kN against {_kn(b['nose_gear_load_rise_N'])} kN "
                 f"({rn:.2f} times), and the aircraft pitches by at most {a['aircraft_pitch_max_deg']:.1f}° against "
                 f"{b['aircraft_pitch_max_deg']:.1f}°.")
    text += (f" The heavier real aircraft ({sb['aircraft_mass_kg']:,.0f} kg against {sp['aircraft_mass_kg']:,.0f} kg) "
             f"raises the static nose-gear load by {100 * (r['nose_gear_static_N'] - 1):.0f} % and the towing force the "
             f"tug must cancel in proportion to its braking force, but also F_TOW ({r['f_tow_N']:.2f} times), so "
             f"the ratio to the regulation's limit moves less than the force itself. The CG height's "
             f"uncertainty of ±0.5 m changes the load transfer by ±20 %.")
    return text
