"""The MuJoCo model: MjSpec built from a parameter set, named handles, closed-form statics.

``build(params, profile)`` loads ``mjcf/scene.xml`` (which includes ``tug.xml`` and
``aircraft.xml``), rewrites every physical number of it from ``params`` through
``mujoco.MjSpec``, puts the runway ``profile`` into the heightfield, adds the ``home``
keyframe (static equilibrium, rolling at the initial speed) and compiles.

The nominal geometry *is* the static equilibrium: the tyre free radii, the strut
spring references and the PUHS contact pre-compressions are chosen from the
closed-form statics (:func:`statics`) so that, at rest, every body sits where the
parameter set puts it (tug CG at height h, wheel centres at their rolling radii,
nose wheel centre at h1 + nose tyre radius, aircraft CG at h2).

Degrees of freedom (the paper's 11): tug x1, z1, θ1; aircraft x2 (a carrier that
moves the whole aircraft longitudinally), z2, θ2 (the fuselage); NLG z3 and MLG z4
(absolute vertical displacements of the unsprung masses, on the carrier); wheel spins
θ3, θ4 (relative to the tug) and θ5. The struts are fixed tendons on the paper's
linear strut deflections (see ``mjcf/aircraft.xml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from aeotts_mj.engines import callbacks, plant_jit
from aeotts_mj.laws import terrain
from aeotts_mj.core.errors import UserError
from aeotts_mj.core.names import ACTUATORS, BODIES, JOINTS, SITES, TENDONS, WHEELS  # noqa: F401  (model.JOINTS, ...)
from aeotts_mj.core.params import G, ParamError, Params
from aeotts_mj.core.resources import mjcf_dir
from aeotts_mj.laws.statics import Statics, statics  # noqa: F401  (model.statics, model.Statics)

__all__ = [
    "ModelError", "UNSPRUNG_GYRATION_RADIUS", "PuhsGeometry", "Handles", "AeottsModel", "build",
]


class ModelError(UserError, RuntimeError):
    """The MJCF files are missing or broken, or the model does not compile."""


UNSPRUNG_GYRATION_RADIUS = 0.05  # m
"""Radius of gyration [m] of the small rotational inertia given to bodies that have no
rotational DOF of their own (the NLG and MLG unsprung masses slide along their struts).
The paper treats them as point masses."""


@dataclass(frozen=True)
class PuhsGeometry:
    """The clamp as compiled: contact normals (tug frame, from contact point to seat).

    Parameters
    ----------
    seat : tuple of (float, float)
        (x, z) of the seat in the tug frame [m].
    normals : tuple of three (float, float)
        Unit contact normals (nx, nz) of the front baffle, rear baffle and baseplate.
    precompression : tuple of three float
        Compression Δl_i of each contact with the nose wheel at the seat [m].
    """

    seat: tuple[float, float]                 # (x, z) of the seat in the tug frame [m]
    normals: tuple[tuple[float, float], ...]  # unit (nx, nz) for front, rear, base
    precompression: tuple[float, float, float]  # Δl_i at the seat [m]

    @property
    def angles_deg(self) -> tuple[float, float]:
        (n1x, n1z), (n2x, n2z), _ = self.normals
        return (math.degrees(math.atan2(n1z, -n1x)), math.degrees(math.atan2(n2z, n2x)))


@dataclass
class Handles:
    """Ids and addresses of everything Python touches, resolved once by name.

    Parameters
    ----------
    body : dict of str to int
        Body ids by name.
    qpos : dict of str to int
        ``qpos`` addresses by joint name.
    dof : dict of str to int
        DOF (``qvel``) addresses by joint name.
    act : dict of str to int
        Actuator ids by name.
    site : dict of str to int
        Site ids by name.
    hfield : int
        Id of the runway heightfield.
    runway_geom : int
        Id of the geom that carries the heightfield.
    """

    body: dict[str, int]
    qpos: dict[str, int]
    dof: dict[str, int]
    act: dict[str, int]
    site: dict[str, int]
    hfield: int
    runway_geom: int


@dataclass
class AeottsModel:
    """A compiled model with its parameter set, runway, handles and statics.

    Parameters
    ----------
    params : Params
        The validated parameter set it was built for.
    mj : mujoco.MjModel
        The compiled MuJoCo model.
    handles : Handles
        Its ids and addresses.
    statics : Statics
        The closed-form static loads of ``params``, on which the home keyframe is built.
    puhs : PuhsGeometry
        The clamp as compiled.
    profile : terrain.Profile
        The runway (duck-typed: ``x0``, ``dx`` [m], ``heights`` [m]).
    """

    params: Params
    mj: mujoco.MjModel
    handles: Handles
    statics: Statics
    puhs: PuhsGeometry
    profile: object  # terrain.Profile (duck-typed: x0, dx, heights)

    def home(self) -> mujoco.MjData:
        """A fresh MjData at the ``home`` keyframe (static equilibrium, rolling)."""
        d = mujoco.MjData(self.mj)
        mujoco.mj_resetDataKeyframe(self.mj, d, 0)
        mujoco.mj_forward(self.mj, d)
        return d

    def road_arrays(self) -> tuple[float, float, list[float]]:
        """(x of column 0, 1/dx, heights) of the runway as MuJoCo holds it (world z, m)."""
        m, hid = self.mj, self.handles.hfield
        nrow, ncol = int(m.hfield_nrow[hid]), int(m.hfield_ncol[hid])
        adr = int(m.hfield_adr[hid])
        data = np.asarray(m.hfield_data[adr: adr + nrow * ncol]).reshape(nrow, ncol)[0]
        sx, _, sz, _ = m.hfield_size[hid]
        gx, _, gz = m.geom_pos[self.handles.runway_geom]
        heights = (gz + data.astype(np.float64) * sz)
        x0 = gx - sx
        dx = 2 * sx / (ncol - 1)
        return float(x0), float(1.0 / dx), heights.tolist()


def _find(items, name: str, kind: str):
    obj = items(name)
    if obj is None:
        raise ModelError(f"the MJCF has no {kind} named {name!r}")
    return obj


def _load_spec(path: Path) -> mujoco.MjSpec:
    if not path.is_file():
        raise ModelError(f"MJCF file not found: {path}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser message
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"cannot parse MJCF {path}: {msg}") from None


def build(params: Params, profile, scene: Path | None = None) -> AeottsModel:
    """Compile the scene for ``params`` on the runway ``profile``.

    Parameters
    ----------
    params : Params
        A validated parameter set.
    profile : terrain.Profile
        The runway: ``x0`` (world x of sample 0, m), ``dx`` (m), ``heights`` (m).
    scene : Path, optional
        The scene MJCF (default: the shipped ``mjcf/scene.xml``).
    """
    scene = Path(scene) if scene is not None else mjcf_dir() / "scene.xml"
    spec = _load_spec(scene)
    st = statics(params)
    t, a, gr, pu, sim = params.tug, params.aircraft, params.gear, params.puhs, params.sim
    spec.option.timestep = sim.timestep
    spec.option.gravity = [0.0, 0.0, -G]
    spec.nuserdata = plant_jit.NUSERDATA  # the native passive callback's slots (plant_jit.py)

    body = lambda n: _find(spec.body, n, "body")  # noqa: E731
    site = lambda n: _find(spec.site, n, "site")  # noqa: E731
    geom = lambda n: _find(spec.geom, n, "geom")  # noqa: E731

    # ---- tug: body at the CG height, wheels at the axles, composite = (m1, J1) at the CG.
    zw = t.wheel_radius - t.cg_height
    pf, pr = (t.cg_to_front_axle, zw), (-t.cg_to_rear_axle, zw)
    mb = t.mass - 2 * t.wheel_mass
    ipos = (-(t.wheel_mass * (pf[0] + pr[0])) / mb, -(t.wheel_mass * (pf[1] + pr[1])) / mb)
    jb = (t.pitch_inertia - mb * (ipos[0] ** 2 + ipos[1] ** 2)
          - sum(t.wheel_inertia + t.wheel_mass * (px * px + pz * pz) for px, pz in (pf, pr)))
    if jb <= 0:
        raise ParamError("tug.pitch_inertia is too small for the wheels' share of it (wheel_mass, wheel_inertia)")
    b = body("tug")
    b.pos = [0.0, 0.0, t.cg_height]
    b.mass, b.ipos, b.inertia = mb, [ipos[0], 0.0, ipos[1]], [jb, jb, jb]
    b.explicitinertial = True
    for name, (px, pz) in (("tug_front_wheel", pf), ("tug_rear_wheel", pr)):
        w = body(name)
        w.pos = [px, 0.0, pz]
        w.mass, w.ipos = t.wheel_mass, [0.0, 0.0, 0.0]
        w.inertia = [t.wheel_inertia / 2, t.wheel_inertia, t.wheel_inertia / 2]
        w.explicitinertial = True
    for gname in ("tug_front_tire", "tug_rear_tire"):
        geom(gname).size = [t.wheel_radius, 0.15, 0.0]

    # ---- PUHS: seat at the nose wheel centre, contacts on the nose tyre circle.
    zc = st.nose_wheel_centre_height - t.cg_height
    seat = (-t.cg_to_nose_wheel, zc)
    r = a.nose_wheel_radius
    a1, a2 = math.radians(pu.front_angle), math.radians(pu.rear_angle)
    contacts = {
        "front": (seat[0] + r * math.cos(a1), seat[1] - r * math.sin(a1)),
        "rear": (seat[0] - r * math.cos(a2), seat[1] - r * math.sin(a2)),
        "base": (seat[0], seat[1] - r),
    }
    site("puhs_seat").pos = [seat[0], 0.0, seat[1]]
    for key, (cx, cz) in contacts.items():
        site(f"puhs_{key}_contact").pos = [cx, 0.0, cz]
    plate = 0.03
    geom("puhs_front_baffle").pos = [contacts["front"][0] + plate * math.cos(a1), 0.0,
                                     contacts["front"][1] - plate * math.sin(a1)]
    geom("puhs_front_baffle").quat = _quat_y(a1)
    geom("puhs_rear_baffle").pos = [contacts["rear"][0] - plate * math.cos(a2), 0.0,
                                    contacts["rear"][1] - plate * math.sin(a2)]
    geom("puhs_rear_baffle").quat = _quat_y(-a2)
    geom("puhs_baseplate").pos = [seat[0], 0.0, seat[1] - r - 0.02]

    # ---- aircraft: carrier at ground level, fuselage at the CG, gears on the carrier.
    xac = -t.cg_to_nose_wheel - a.cg_to_nose_wheel
    body("aircraft_frame").pos = [xac, 0.0, 0.0]
    b = body("aircraft")
    b.pos = [0.0, 0.0, a.cg_height]
    b.mass, b.ipos, b.inertia = a.mass, [0.0, 0.0, 0.0], [a.pitch_inertia] * 3
    b.explicitinertial = True
    geom("fuselage").fromto = [a.cg_to_nose_wheel + 2.0, 0.0, 0.0, -a.cg_to_nose_wheel - 5.0, 0.0, 0.0]
    nlg_top = -min(2.0, a.cg_height - st.nose_wheel_centre_height - 0.5)  # visual only
    geom("nlg_strut_upper").fromto = [a.cg_to_nose_wheel, 0.0, nlg_top, a.cg_to_nose_wheel, 0.0,
                                      (st.nose_wheel_centre_height - a.cg_height) / 2]
    geom("mlg_strut_upper").fromto = [-a.cg_to_main_wheel, 0.0, nlg_top, -a.cg_to_main_wheel, 0.0,
                                      (gr.main_wheel_radius - a.cg_height) / 2]
    k = UNSPRUNG_GYRATION_RADIUS ** 2
    b = body("nlg")
    b.pos = [a.cg_to_nose_wheel, 0.0, st.nose_wheel_centre_height]
    b.mass, b.ipos = gr.nlg_unsprung_mass, [0.0, 0.0, 0.0]
    b.inertia = [gr.nlg_unsprung_mass * k] * 3
    b.explicitinertial = True
    tendon = lambda n: _find(spec.tendon, n, "tendon")  # noqa: E731
    tn = tendon("nlg_strut")
    tn.stiffness, tn.damping = [gr.nlg_stiffness, 0.0, 0.0], [gr.nlg_damping, 0.0, 0.0]
    tn.springlength = [-st.nlg_strut / gr.nlg_stiffness] * 2
    tm = tendon("mlg_strut")
    tm.stiffness, tm.damping = [gr.mlg_stiffness, 0.0, 0.0], [gr.mlg_damping, 0.0, 0.0]
    tm.springlength = [-st.mlg_strut / gr.mlg_stiffness] * 2
    site("nlg_attach").pos = [a.cg_to_nose_wheel, 0.0, 0.0]
    site("mlg_attach").pos = [-a.cg_to_main_wheel, 0.0, 0.0]
    geom("nlg_strut_lower").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, (a.cg_height - st.nose_wheel_centre_height) / 2]  # visual
    geom("nose_tire").size = [a.nose_wheel_radius, 0.1, 0.0]
    b = body("mlg")
    b.pos = [-a.cg_to_main_wheel, 0.0, gr.main_wheel_radius]
    mm = gr.mlg_unsprung_mass - gr.main_wheel_mass
    b.mass, b.ipos, b.inertia = mm, [0.0, 0.0, 0.0], [mm * k] * 3
    b.explicitinertial = True
    geom("mlg_strut_lower").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, (a.cg_height - gr.main_wheel_radius) / 2]
    w = body("main_wheel")
    w.mass, w.ipos = gr.main_wheel_mass, [0.0, 0.0, 0.0]
    w.inertia = [gr.main_wheel_inertia / 2, gr.main_wheel_inertia, gr.main_wheel_inertia / 2]
    w.explicitinertial = True
    geom("main_tire").size = [gr.main_wheel_radius, 0.2, 0.0]

    # ---- runway heightfield from the profile (2 identical rows along y).
    heights = np.asarray(profile.heights, dtype=np.float64)
    if heights.ndim != 1 or heights.size < 2 or not np.all(np.isfinite(heights)):
        raise ModelError("the runway profile must be a finite 1-D array of at least 2 heights")
    # the placement rule of a heightfield file (terrain.hfield_placement); a profile's heights
    # are float32 values (synthesised or read from a .bin), so its z_min is theirs exactly
    place = terrain.hfield_placement(profile)
    sx, _, zrange, _ = place["size"]
    zmin = place["pos"][2]
    hf = _find(spec.hfield, "runway", "hfield")
    hf.file = ""
    hf.nrow, hf.ncol = place["nrow"], place["ncol"]
    norm = ((heights - zmin) / zrange).astype(np.float32)
    hf.userdata = np.tile(norm, place["nrow"]).tolist()
    hf.size = list(place["size"])
    rg = geom("runway")
    rg.pos = list(place["pos"])

    # ---- home keyframe: nominal geometry (= static equilibrium), rolling at v0.
    v0 = sim.initial_speed
    key = spec.add_key()
    key.name = "home"

    owner = callbacks.current_owner()
    if owner is not None:
        # MuJoCo runs the process-global callbacks while it compiles (and they expect
        # another model): refuse clearly instead of failing inside the compiler
        raise callbacks.CallbackConflict(f"cannot compile a model while the MuJoCo callbacks of {owner!r} are "
                                         "installed; build models before or after that simulation runs")
    try:
        m = spec.compile()
    except Exception as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"the model does not compile: {msg}") from None

    h = Handles(
        body={n: _id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in BODIES},
        qpos={n: int(m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in JOINTS},
        dof={n: int(m.jnt_dofadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in JOINTS},
        act={n: _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ACTUATORS},
        site={n: _id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in SITES},
        hfield=_id(m, mujoco.mjtObj.mjOBJ_HFIELD, "runway"),
        runway_geom=_id(m, mujoco.mjtObj.mjOBJ_GEOM, "runway"),
    )
    # Strut tendons: the pitch coefficients are the lever arms l4 and −l5 (docs/model.md §4).
    for tname, coefs in (("nlg_strut", {"nlg_z": 1.0, "aircraft_z": -1.0, "aircraft_pitch": a.cg_to_nose_wheel}),
                         ("mlg_strut", {"mlg_z": 1.0, "aircraft_z": -1.0, "aircraft_pitch": -a.cg_to_main_wheel})):
        tid = _id(m, mujoco.mjtObj.mjOBJ_TENDON, tname)
        for w in range(int(m.tendon_adr[tid]), int(m.tendon_adr[tid] + m.tendon_num[tid])):
            jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.wrap_objid[w]))
            if jname not in coefs:
                raise ModelError(f"tendon {tname} wraps an unexpected joint {jname!r}")
            m.wrap_prm[w] = coefs[jname]
    qvel = np.zeros(m.nv)
    qvel[h.dof["tug_x"]] = v0
    qvel[h.dof["aircraft_x"]] = v0
    qvel[h.dof["tug_front_wheel_spin"]] = v0 / t.wheel_radius
    qvel[h.dof["tug_rear_wheel_spin"]] = v0 / t.wheel_radius
    qvel[h.dof["main_wheel_spin"]] = v0 / gr.main_wheel_radius
    m.key_qpos[0] = m.qpos0
    m.key_qvel[0] = qvel

    # PUHS geometry as compiled (the sites are the source of truth).
    sp = m.site_pos
    s = sp[h.site["puhs_seat"]]
    normals = []
    for key_ in ("front", "rear", "base"):
        c = sp[h.site[f"puhs_{key_}_contact"]]
        nx, nz = s[0] - c[0], s[2] - c[2]
        ln = math.hypot(nx, nz)
        normals.append((nx / ln, nz / ln))
    k3 = pu.contact_stiffness
    puhs = PuhsGeometry(seat=(float(s[0]), float(s[2])), normals=tuple(normals),
                        precompression=(st.baffle_front / k3, st.baffle_rear / k3, st.baseplate / k3))
    return AeottsModel(params=params, mj=m, handles=h, statics=st, puhs=puhs, profile=profile)


def _id(m: mujoco.MjModel, kind, name: str) -> int:
    i = mujoco.mj_name2id(m, kind, name)
    if i < 0:
        raise ModelError(f"the compiled model has no {kind.name[6:].lower()} named {name!r}")
    return int(i)


def _quat_y(angle: float) -> list[float]:
    """MuJoCo (w, x, y, z) quaternion of a rotation by ``angle`` rad about +y."""
    return [math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0]
