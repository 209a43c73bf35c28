"""What ``aeotts info`` reports: the model as compiled.

Degrees of freedom, masses, static loads (closed form, and as the compiled model
holds them at rest), and the vertical natural frequencies of the compiled model,
linearised about the static equilibrium by finite differences of the generalized
forces (MuJoCo's own plus the plant's tyre and PUHS forces):

    K = −∂(qfrc_passive − qfrc_bias)/∂q,   M = mj_fullM,   det(K − ω²·M) = 0

restricted to the six vertical coordinates (z1, θ1, z2, θ2, z3, z4).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from aeotts_mj.engines import callbacks, model as model_mod
from aeotts_mj.core import presets as presets_mod
from aeotts_mj.laws import terrain
from aeotts_mj.core.params import Params, longitudinal_masses
from aeotts_mj.engines.plant import Plant

__all__ = [
    "VERTICAL_JOINTS", "FD_STEP", "SETTLE_TIME", "simulated_static_loads", "vertical_modes",
    "summary",
]

VERTICAL_JOINTS = ("tug_z", "tug_pitch", "aircraft_z", "aircraft_pitch", "nlg_z", "mlg_z")
"""The six vertical coordinates (z1, θ1, z2, θ2, z3, z4) of the modal analysis."""
FD_STEP = 1e-6
"""Finite-difference step of the linearisation [m or rad]: small against the 0.36 mm
baseplate pre-compression, large against round-off of forces of order 1e5 N."""
SETTLE_TIME = 0.2
"""Simulated time at rest before the static loads are read [s]."""


def _rest_data(am: model_mod.AeottsModel) -> mujoco.MjData:
    d = am.home()
    d.qvel[:] = 0.0
    return d


def simulated_static_loads(am: model_mod.AeottsModel) -> dict[str, float]:
    """Loads [N] the compiled model carries after ``SETTLE_TIME`` at rest.

    Parameters
    ----------
    am : AeottsModel
        The compiled model (its home keyframe is the start).

    Returns
    -------
    dict of str to float
        ``tug_front``, ``tug_rear``, ``puhs`` and ``main_gear`` loads [N].
    """
    d = _rest_data(am)
    pl = Plant(am)
    with callbacks.installed("info.static_loads", pl.passive, pl.control):
        for _ in range(int(round(SETTLE_TIME / am.mj.opt.timestep))):
            mujoco.mj_step(am.mj, d)
            pl.commit()
    w = pl.wheels
    return {"tug_front": w[0].F_n, "tug_rear": w[1].F_n, "puhs": pl.F_GF, "main_gear": w[2].F_n}


def vertical_modes(am: model_mod.AeottsModel) -> tuple[np.ndarray, np.ndarray]:
    """Undamped vertical natural frequencies [Hz] (ascending) and mode shapes (columns).

    Parameters
    ----------
    am : AeottsModel
        The compiled model, linearised about its home keyframe.

    Returns
    -------
    tuple of numpy.ndarray
        The frequencies [Hz] and the mode shapes, one column per frequency, rows in the
        order of :data:`VERTICAL_JOINTS` [m or rad].
    """
    m = am.mj
    d = _rest_data(am)
    pl = Plant(am)
    dofs = [am.handles.dof[j] for j in VERTICAL_JOINTS]
    qadr = [am.handles.qpos[j] for j in VERTICAL_JOINTS]
    n = len(dofs)
    K = np.zeros((n, n))
    q0 = d.qpos.copy()
    with callbacks.installed("info.vertical_modes", pl.passive, pl.control):
        def force() -> np.ndarray:
            mujoco.mj_forward(m, d)
            return (d.qfrc_passive - d.qfrc_bias)[dofs].copy()
        for j, a in enumerate(qadr):
            d.qpos[:] = q0
            d.qpos[a] += FD_STEP
            fp = force()
            d.qpos[:] = q0
            d.qpos[a] -= FD_STEP
            fm = force()
            K[:, j] = -(fp - fm) / (2 * FD_STEP)
        d.qpos[:] = q0
        mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    M = full[np.ix_(dofs, dofs)]
    K = 0.5 * (K + K.T)
    w2, vec = np.linalg.eig(np.linalg.solve(M, K))
    order = np.argsort(w2.real)
    w2 = w2.real[order]
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi), vec.real[:, order]


def summary(params: Params, preset: str = "paper") -> dict:
    """The JSON object of ``aeotts info`` for ``params``.

    Parameters
    ----------
    params : Params
        The parameter set; the model is compiled on a flat runway.
    preset : str
        The name of the preset they were built from, reported as given (``b737-800`` also
        reports its sources).
    """
    am = model_mod.build(params, terrain.flat_profile(params.runway))
    m = am.mj
    st = am.statics
    sim_loads = simulated_static_loads(am)
    freqs, shapes = vertical_modes(am)
    dominant = [VERTICAL_JOINTS[int(np.argmax(np.abs(shapes[:, i]) * _scale(params)))] for i in range(len(freqs))]
    m_tug, m_ac = longitudinal_masses(params)
    closed = {"tug_front": st.tug_front, "tug_rear": st.tug_rear, "puhs": st.puhs, "main_gear": st.main_gear}
    return {
        "preset": preset,
        "degrees_of_freedom": int(m.nv),
        "joints": list(model_mod.JOINTS),
        "masses_kg": {"tug": m_tug, "aircraft_total": m_ac, "aircraft_sprung": params.aircraft.mass,
                      "nlg_unsprung": params.gear.nlg_unsprung_mass, "mlg_unsprung": params.gear.mlg_unsprung_mass,
                      "model_total": float(np.sum(m.body_mass))},
        "static_loads_N": closed,
        "static_loads_simulated_N": sim_loads,
        "static_load_error_pct": {k: 100.0 * (sim_loads[k] - v) / v for k, v in closed.items()},
        "puhs_contact_forces_N": {"front_baffle": st.baffle_front, "rear_baffle": st.baffle_rear,
                                  "baseplate": st.baseplate},
        "vertical_natural_frequencies_Hz": [float(f) for f in freqs],
        "vertical_mode_dominant_dof": dominant,
        "timestep_s": float(m.opt.timestep),
        "control_period_s": params.sim.timestep * params.sim.control_substeps,
        # where the preset's own values come from (the b737-800 preset; UNSOURCED marks ours)
        "sources": dict(presets_mod.SOURCES) if preset == "b737-800" else {},
    }


def _scale(params: Params) -> np.ndarray:
    """Weights that make pitch (rad) comparable with heave (m) in a mode shape: the
    lever arm of each pitch coordinate."""
    t, a = params.tug, params.aircraft
    return np.array([1.0, t.cg_to_rear_axle, 1.0, a.cg_to_nose_wheel, 1.0, 1.0])
