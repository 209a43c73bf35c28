r"""The plant's per-step force laws compiled with numba: one call per physics step.

:func:`passive_arrays` is the body of ``plant.Plant.passive`` (tyres ×3 with the
stick-consistent brake or anti-skid servo, the bristle update, PUHS) over numpy arrays:
MuJoCo's ``qpos``/``qvel``/``qacc``/``xpos``/``qfrc_passive`` as views of ``MjData``
made once, and the plant's constants and per-wheel state as small float and int arrays
(the ``W_*``, ``S_*``, ``I_*``, ``P_*`` column indices below). It calls the LuGre
kernel of ``laws/lugre.py`` and ``laws/puhs.clamp_forces``, so the law itself is
written once; :func:`kernel` compiles those same functions with ``numba.njit``
(``cache=True``: a later process loads the machine code from ``__pycache__``).

The pure-Python ``plant.Plant.passive`` stays the reference implementation.
``tests/test_plant_jit.py`` compares the two on a full braking case (metrics within
1e-9 relative) and the compiled kernel with the Python one over a grid of inputs.

:func:`native` wraps the same kernel in a C function (``numba.cfunc``) that MuJoCo calls
as its passive callback with no Python frame: it finds the plant's :func:`table` through
``mjData.userdata`` (:data:`NUSERDATA`, the struct offset found at run time by
:func:`mjdata_offsets`) and commits the bristles itself (:func:`native_step`), so a control
period is one ``mj_step(m, d, nstep=N)``. Without it the compiled kernel runs from a
Python callback.

Selection (:func:`choice`): ``AEOTTS_KERNEL=python`` or ``compiled`` (default:
compiled). If numba is missing, fails to compile, or the compiled code disagrees with
the Python code on the self-check (a stale cache: numba checks only the timestamp of
this file, not of the kernel's), the Python path runs and one line on stderr says why.
"""

from __future__ import annotations

import ctypes
import math
import sys
import time
import types

import mujoco
import numpy as np

from aeotts_mj.core.compiled import KERNEL_ENV, KERNELS, kernel_choice
from aeotts_mj.core.lazy import LazyModule
from aeotts_mj.laws import lugre, puhs
from aeotts_mj.laws.lugre import bristle_beta, bristle_update, stribeck_g
from aeotts_mj.laws.puhs import clamp_forces

numba = LazyModule("numba")
numba_types = LazyModule("numba.core.types")
numba_extending = LazyModule("numba.extending")

__all__ = ["KERNEL_ENV", "KERNELS", "passive_arrays", "passive_table", "table", "commit_arrays", "kernel",
           "compiled_law", "compile_seconds", "choice"]


SELF_CHECK_REL = 1e-12
"""Largest relative difference (of the largest generalized force) between the compiled
and the Python :func:`passive_arrays` on the self-check's state. The same operations in
the same order give identical doubles (numba does not contract a·b + c into an FMA
without ``fastmath``); 1e-12 only allows for a libm that rounds exp or pow differently."""

# per-wheel float constants (rows: tug front, tug rear, main)
W_R, W_JDT, W_R0, W_K, W_C, W_S0, W_S1, W_D, W_MUC, W_DMU, W_IVS, W_PSI, W_KAP = range(13)
W_N = 13
# per-wheel int constants
I_BODY, I_CARRIER, I_DX, I_DZ, I_DP, I_HINGE, I_ROAD = range(7)
I_N = 7
# per-wheel state: inputs (cap, scale, servo), bristle and the signals of the last step
S_Z, S_ZN, S_FN, S_FX, S_VR, S_V, S_OM, S_TAU, S_CAP, S_SCALE, S_SERVO = range(11)
S_N = 11
# plant ints: tug x, z, pitch dofs and pitch qpos; aircraft likewise; bodies; NLG dof
P_TX, P_TZ, P_TP, P_TQP, P_AX, P_AZ, P_AP, P_AQP, P_BTUG, P_BAC, P_BNLG, P_DNLG = range(12)
P_IN = 12
# plant floats
F_DT, F_X0, F_INVDX, F_K3, F_C3, F_N1X, F_N1Z, F_N2X, F_N2Z, F_N3X, F_N3Z, F_D1, F_D2, F_D3, F_SX, F_SZ = range(16)
F_N = 16
# outputs: Ft, F_GF, the three contact forces, off-runway flag
O_FT, O_FGF, O_C1, O_C2, O_C3, O_OFF = range(6)
O_N = 6


def passive_arrays(qpos, qvel, qacc, xpos, qfrc, ctrl, act, wf, wi, st, roads, slopes, pi, pf, out, acc):
    """Add the tyre and PUHS generalized forces to ``qfrc`` and update ``st`` and ``out``.

    Same equations and order of operations as ``plant.Plant.passive`` (its docstring
    gives them). ``acc`` is a scratch array of length nv; ``roads``/``slopes`` hold the
    heightfield (row 0) and the level road (row 1) that each wheel's ``I_ROAD`` picks.
    The brake torques go to ``ctrl[act[n]]`` here too (what ``Plant.control`` does in the
    control callback, which MuJoCo calls after the passive forces and before actuation).
    Returns nothing; plain Python when called uncompiled (the self-check's reference).

    Parameters
    ----------
    qpos, qvel, qacc : ndarray
        ``MjData``'s positions [m or rad], velocities [m/s or rad/s] and last computed
        accelerations [m/s² or rad/s²] (the end-of-step speeds are predicted from them).
    xpos : ndarray, shape (nbody, 3)
        World positions of the bodies [m].
    qfrc : ndarray
        ``MjData.qfrc_passive`` [N or N·m]; the plant's forces are added to it.
    ctrl : ndarray
        ``MjData.ctrl``; the brake torques [N·m] are written to ``ctrl[act]``.
    act : ndarray of int64, shape (3,)
        The brake actuators of the three wheels.
    wf : ndarray, shape (3, W_N)
        Per-wheel float constants (``W_*`` columns: radius [m], J/dt [kg·m²/s], free radius
        [m], tyre stiffness [N/m] and damping [N·s/m], LuGre and Stribeck parameters).
    wi : ndarray of int64, shape (3, I_N)
        Per-wheel indices (``I_*`` columns: body, carrier flag, dofs, road row).
    st : ndarray, shape (3, S_N)
        Per-wheel state (``S_*`` columns: bristles [m], signals of the last step, the held
        inputs); updated in place.
    roads, slopes : ndarray, shape (2, nroad)
        Road height [m] and slope [-] per heightfield column: the heightfield (row 0) and
        the level road (row 1).
    pi : ndarray of int64, shape (P_IN,)
        The plant's indices (``P_*``: the tug's and aircraft's dofs and bodies, the NLG dof).
    pf : ndarray, shape (F_N,)
        The plant's floats (``F_*``: time step [s], heightfield origin [m] and inverse
        spacing [1/m], PUHS stiffness [N/m] and damping [N·s/m], contact normals,
        precompressions [m], seat [m]).
    out : ndarray, shape (O_N,)
        Outputs (``O_*``: Ft [N], F_GF [N], the three PUHS contact forces [N], the
        off-runway flag); written here.
    acc : ndarray
        Scratch of length nv, overwritten.
    """
    dt = pf[F_DT]
    x0r = pf[F_X0]
    inv_dx = pf[F_INVDX]
    n_last = roads.shape[1] - 1
    for j in range(acc.shape[0]):
        acc[j] = 0.0
    tx, tz, tp, tqp = pi[P_TX], pi[P_TZ], pi[P_TP], pi[P_TQP]
    ax, ap = pi[P_AX], pi[P_AP]
    b_tug, b_ac = pi[P_BTUG], pi[P_BAC]
    ox = xpos[b_tug, 0]
    oz = xpos[b_tug, 2]
    afz = xpos[b_ac, 2]
    w1 = qvel[tp]
    for n in range(3):
        body, dxv, dzv, dpv, hinge = wi[n, I_BODY], wi[n, I_DX], wi[n, I_DZ], wi[n, I_DP], wi[n, I_HINGE]
        on_carrier = wi[n, I_CARRIER] != 0
        rsel = wi[n, I_ROAD]
        R, Jdt, r0, k, c = wf[n, W_R], wf[n, W_JDT], wf[n, W_R0], wf[n, W_K], wf[n, W_C]
        s0, s1, D = wf[n, W_S0], wf[n, W_S1], wf[n, W_D]
        muc, dmu, ivs, psi, kap = wf[n, W_MUC], wf[n, W_DMU], wf[n, W_IVS], wf[n, W_PSI], wf[n, W_KAP]
        px = xpos[body, 0]
        pz = xpos[body, 2]
        if on_carrier:
            pitch_rate = 0.0
            vx = qvel[dxv]
            vz = qvel[dzv]
            ax_c = qacc[dxv]
        else:
            pitch_rate = w1
            vx = qvel[dxv] + w1 * (pz - oz)
            vz = qvel[dzv] - w1 * (px - ox)
            ax_c = qacc[dxv] + qacc[dpv] * (pz - oz)
        vx_end = vx + ax_c * dt
        u = (px - x0r) * inv_dx
        i = int(u)
        if i < 0 or i >= n_last:
            out[O_OFF] = 1.0
            i = 0 if i < 0 else n_last - 1
            u = float(i)
        h0 = roads[rsel, i]
        q = h0 + (u - i) * (roads[rsel, i + 1] - h0)
        dq = slopes[rsel, i]
        defl = r0 - (pz - q)
        if defl > 0.0:
            Fn = k * defl - c * (vz - dq * vx)
            if Fn < 0.0:
                Fn = 0.0
        else:
            Fn = 0.0
        W = qvel[hinge]
        v_r = R * (W + pitch_rate) - vx
        scale = st[n, S_SCALE]
        g = stribeck_g(v_r, scale, muc, dmu, ivs, psi)
        beta = bristle_beta(v_r, R * (W + pitch_rate), g, s0, kap)
        z = st[n, S_Z]
        A = (s0 - s1 * beta) * z
        c0 = A + D * (R * pitch_rate - vx_end)
        cap = st[n, S_CAP]
        servo = st[n, S_SERVO]
        if servo < 0.0:
            W_star, lo = 0.0, -cap
        else:
            W_star, lo = (1.0 - servo) * vx_end / R - pitch_rate, -cap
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
        g2 = stribeck_g(v_r_new, scale, muc, dmu, ivs, psi)
        st[n, S_ZN] = bristle_update(z, v_r_new, bristle_beta(v_r_new, R * omega, g2, s0, kap), dt)
        st[n, S_FN] = Fn
        st[n, S_FX] = Fx
        st[n, S_VR] = v_r_new
        st[n, S_TAU] = tau_b
        st[n, S_V] = vx
        st[n, S_OM] = W + pitch_rate
        ctrl[act[n]] = tau_b
        acc[hinge] -= R * Fx
        if on_carrier:
            acc[ax] += Fx
            acc[ap] += (pz - R - afz) * Fx
            acc[dzv] += Fn
        else:
            acc[tx] += Fx
            acc[tz] += Fn
            acc[tp] += (pz - R - oz) * Fx - (px - ox) * Fn
    # PUHS: nose wheel centre relative to the seat, in the tug frame
    th1 = qpos[tqp]
    c1 = math.cos(th1)
    s1_ = math.sin(th1)
    sx, sz = pf[F_SX], pf[F_SZ]
    psx, psz = ox + c1 * sx + s1_ * sz, oz - s1_ * sx + c1 * sz
    vsx = qvel[tx] + w1 * (psz - oz)
    vsz = qvel[tz] - w1 * (psx - ox)
    b_nlg, d_nlg = pi[P_BNLG], pi[P_DNLG]
    nx_ = xpos[b_nlg, 0]
    nz_ = xpos[b_nlg, 2]
    vnx = qvel[ax]
    vnz = qvel[d_nlg]
    rwx, rwz = nx_ - psx, nz_ - psz
    vwx, vwz = vnx - vsx, vnz - vsz
    rx, rz = c1 * rwx - s1_ * rwz, s1_ * rwx + c1 * rwz
    vx_, vz_ = c1 * vwx - s1_ * vwz - w1 * rz, s1_ * vwx + c1 * vwz + w1 * rx
    normals = ((pf[F_N1X], pf[F_N1Z]), (pf[F_N2X], pf[F_N2Z]), (pf[F_N3X], pf[F_N3Z]))
    ft, fgf, forces = clamp_forces(rx, rz, vx_, vz_, normals, (pf[F_D1], pf[F_D2], pf[F_D3]), pf[F_K3], pf[F_C3])
    fx, fz = c1 * ft + s1_ * fgf, -s1_ * ft + c1 * fgf
    out[O_FT] = fx
    out[O_FGF] = fz
    out[O_C1] = forces[0]
    out[O_C2] = forces[1]
    out[O_C3] = forces[2]
    acc[ax] += fx
    acc[ap] += (nz_ - afz) * fx
    acc[d_nlg] += fz
    acc[tx] -= fx
    acc[tz] -= fz
    acc[tp] -= (nz_ - oz) * fx - (nx_ - ox) * fz
    for j in range(acc.shape[0]):
        qfrc[j] = qfrc[j] + acc[j]


def passive_table(tab):
    """:func:`passive_arrays` on the arrays whose addresses and sizes ``tab`` lists
    (:func:`table`): one int64 array to unbox per call instead of sixteen (numba's
    dispatch costs about 0.4 µs per array argument; compiled only).

    Parameters
    ----------
    tab : ndarray of int64, shape (T_N,)
        The address table from :func:`table`.
    """
    nv, nb, nr = tab[T_NV], tab[T_NBODY], tab[T_NROAD]
    f8, i8 = np.float64, np.int64
    passive_arrays(numba.carray(_ptr(tab[T_QPOS]), (tab[T_NQ],), f8), numba.carray(_ptr(tab[T_QVEL]), (nv,), f8),
                   numba.carray(_ptr(tab[T_QACC]), (nv,), f8), numba.carray(_ptr(tab[T_XPOS]), (nb, 3), f8),
                   numba.carray(_ptr(tab[T_QFRC]), (nv,), f8), numba.carray(_ptr(tab[T_CTRL]), (tab[T_NU],), f8),
                   numba.carray(_ptr(tab[T_ACT]), (3,), i8), numba.carray(_ptr(tab[T_WF]), (3, W_N), f8),
                   numba.carray(_ptr(tab[T_WI]), (3, I_N), i8), numba.carray(_ptr(tab[T_ST]), (3, S_N), f8),
                   numba.carray(_ptr(tab[T_ROADS]), (2, nr), f8), numba.carray(_ptr(tab[T_SLOPES]), (2, nr), f8),
                   numba.carray(_ptr(tab[T_PI]), (P_IN,), i8), numba.carray(_ptr(tab[T_PF]), (F_N,), f8),
                   numba.carray(_ptr(tab[T_OUT]), (O_N,), f8), numba.carray(_ptr(tab[T_ACC]), (nv,), f8))


(T_QPOS, T_NQ, T_QVEL, T_NV, T_QACC, T_XPOS, T_NBODY, T_QFRC, T_CTRL, T_NU, T_ACT, T_WF, T_WI, T_ST, T_ROADS,
 T_NROAD, T_SLOPES, T_PI, T_PF, T_OUT, T_ACC, T_TIME, T_CLOCK) = range(23)
T_N = 23
# the native callback's clock: the MuJoCo time of its last call (NaN: none yet) and its calls
C_STAMP, C_CALLS = range(2)
C_N = 2


def table(qpos, qvel, qacc, xpos, qfrc, ctrl, act, wf, wi, st, roads, slopes, pi, pf, out, acc,
          time_addr: int = 0, clock: np.ndarray | None = None) -> np.ndarray:
    """The address table of :func:`passive_table` for these arrays (C-contiguous float64
    or int64, kept alive by the caller as long as the table is used); for
    :func:`native_step` also the address of ``mjData.time`` and a float64 ``clock``.

    Parameters
    ----------
    qpos, qvel, qacc, xpos, qfrc, ctrl, act, wf, wi, st, roads, slopes, pi, pf, out, acc : ndarray
        The arrays of :func:`passive_arrays`, in its order.
    time_addr : int, optional
        Address of ``mjData.time`` (0: absent).
    clock : ndarray, optional
        A float64 array of length :data:`C_N` (the native callback's step clock).

    Returns
    -------
    ndarray of int64, shape (T_N,)
        Their addresses and sizes (``T_*`` entries).

    Raises
    ------
    ValueError
        An array that is not C-contiguous float64 or int64.
    """
    arrays = (qpos, qvel, qacc, xpos, qfrc, ctrl, act, wf, wi, st, roads, slopes, pi, pf, out, acc)
    for a in arrays + (() if clock is None else (clock,)):
        if not (a.flags.c_contiguous and a.dtype in (np.float64, np.int64)):
            raise ValueError("passive_table needs C-contiguous float64/int64 arrays")
    tab = np.zeros(T_N, dtype=np.int64)
    addr = lambda a: a.ctypes.data                       # noqa: E731
    tab[[T_QPOS, T_QVEL, T_QACC, T_XPOS, T_QFRC, T_CTRL, T_ACT, T_WF, T_WI, T_ST, T_ROADS, T_SLOPES, T_PI, T_PF,
         T_OUT, T_ACC]] = [addr(a) for a in arrays]
    tab[T_NQ], tab[T_NV], tab[T_NBODY], tab[T_NU], tab[T_NROAD] = len(qpos), len(qvel), len(xpos), len(ctrl), roads.shape[1]
    if clock is not None:
        if len(clock) != C_N or clock.dtype != np.float64 or not time_addr:
            raise ValueError("native_step needs the address of mjData.time and a float64 clock of length C_N")
        tab[T_TIME], tab[T_CLOCK] = time_addr, addr(clock)
    return tab


def native_step(tab):
    """One call of the native passive callback on the arrays of ``tab`` (compiled only).

    The bristle commit of :meth:`plant.Plant.commit` happens here, when the callback
    first sees a new ``mjData.time``: MuJoCo calls the passive callback once per
    ``mj_step`` (Euler: one ``mj_forward``) and again, at the same time, in a readout's
    ``mj_forward``, so "a new time" is exactly "a step was taken since the last call",
    and ``mj_step(m, d, nstep=N)`` needs no Python between its steps. The first call
    (stamp NaN) commits nothing, as no step preceded it. Then :func:`passive_table`.

    Parameters
    ----------
    tab : int64 array
        The plant's :func:`table`, with ``T_TIME`` and ``T_CLOCK``.
    """
    clock = numba.carray(_ptr(tab[T_CLOCK]), (C_N,), np.float64)
    t = numba.carray(_ptr(tab[T_TIME]), (1,), np.float64)[0]
    stamp = clock[C_STAMP]
    if t != stamp and stamp == stamp:
        commit_arrays(numba.carray(_ptr(tab[T_ST]), (3, S_N), np.float64))
    clock[C_STAMP] = t
    clock[C_CALLS] += 1.0
    passive_table(tab)


def settle(tab):
    """After ``mj_step(m, d, nstep=N)``: commit the bristles of the last step (its
    callback ran before it) unless a call at the current time already did; returns the
    sum of ``qpos`` and ``qvel`` (not finite if any entry is not: the divergence check's
    probe, without two numpy calls; compiled only).

    Parameters
    ----------
    tab : int64 array
        The plant's :func:`table`, with ``T_TIME`` and ``T_CLOCK``.
    """
    clock = numba.carray(_ptr(tab[T_CLOCK]), (C_N,), np.float64)
    t = numba.carray(_ptr(tab[T_TIME]), (1,), np.float64)[0]
    stamp = clock[C_STAMP]
    if t != stamp and stamp == stamp:
        commit_arrays(numba.carray(_ptr(tab[T_ST]), (3, S_N), np.float64))
        clock[C_STAMP] = t
    total = 0.0
    for x in numba.carray(_ptr(tab[T_QPOS]), (tab[T_NQ],), np.float64):
        total += x
    for x in numba.carray(_ptr(tab[T_QVEL]), (tab[T_NV],), np.float64):
        total += x
    return total


def commit_arrays(st):
    """Advance every wheel's bristle to the end of the step just taken (``S_Z`` ← ``S_ZN``).

    Parameters
    ----------
    st : ndarray, shape (n_wheels, S_N)
        The per-wheel state of :func:`passive_arrays`; updated in place.
    """
    for n in range(st.shape[0]):
        st[n, S_Z] = st[n, S_ZN]


# ------------------------------------------------------------------ compilation
_STATE: dict = {}


def _compile(fn, env):
    """``numba.njit(cache=True)`` of a copy of ``fn`` whose globals name ``env``'s
    compiled functions (the Python ``fn`` keeps calling the Python kernel)."""
    g = dict(fn.__globals__)
    g.update(env)
    f = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    f.__qualname__, f.__module__, f.__doc__ = fn.__qualname__, fn.__module__, fn.__doc__
    return numba.njit(cache=True)(f)


def _self_check_inputs(seed: int = 7):
    """A synthetic plant state (random positions, speeds, bristles, inputs) for the self-check."""
    rng = np.random.default_rng(seed)
    nv, nb, nr = 12, 6, 40
    qpos = rng.normal(0.0, 0.01, nv)
    qvel = rng.normal(5.0, 2.0, nv)
    qacc = rng.normal(0.0, 3.0, nv)
    xpos = rng.normal(0.0, 0.2, (nb, 3))
    xpos[:, 0] = rng.uniform(1.0, 3.0, nb)
    xpos[:, 2] = rng.uniform(0.3, 0.5, nb)
    wf = np.empty((3, W_N))
    wf[:] = (0.4, 5e3, 0.45, 1e6, 1e4, 300.0, 1.0, 1.01, 0.5, 0.3, 1.0 / 6.0, 0.5, 3.0)
    wf[:, W_PSI] = (0.5, 0.7, 1.0)
    wi = np.array([[1, 0, 0, 1, 2, 5, 0], [2, 0, 0, 1, 2, 6, 0], [3, 1, 3, 8, -1, 7, 1]], dtype=np.int64)
    st = np.zeros((3, S_N))
    st[:, S_Z] = (-1e-3, 2e-4, -5e-4)
    st[:, S_CAP] = (300.0, 1e4, 2e3)
    st[:, S_SCALE] = (1.0, 0.7, 0.0)
    st[:, S_SERVO] = (-1.0, -1.0, 0.12)
    roads = np.vstack([rng.normal(0.0, 0.005, nr), np.zeros(nr)])
    slopes = np.vstack([np.r_[np.diff(roads[0]) / 0.1, 0.0], np.zeros(nr)])
    pi = np.array([0, 1, 2, 2, 3, 4, 9, 9, 0, 4, 5, 10], dtype=np.int64)
    pf = np.array([1e-3, 0.0, 10.0, 2e6, 2e4, -0.8, 0.6, 0.8, 0.6, 0.0, 1.0, 2e-3, 2e-3, 1e-3, 1.5, 0.1])
    return (qpos, qvel, qacc, xpos, np.zeros(nv), np.zeros(3), np.arange(3), wf, wi, st, roads, slopes, pi, pf,
            np.zeros(O_N), np.zeros(nv))


def _self_check(fn) -> None:
    """Run the compiled ``passive_table`` and the Python :func:`passive_arrays` on one
    synthetic state; raise if they differ by more than :data:`SELF_CHECK_REL`."""
    a = _self_check_inputs()
    b = _self_check_inputs()
    passive_arrays(*a)
    fn(table(*b))
    for x, y in ((a[4], b[4]), (a[5], b[5]), (a[9], b[9]), (a[14], b[14])):
        scale = max(float(np.max(np.abs(x))), 1e-300)
        if not float(np.max(np.abs(x - y))) <= SELF_CHECK_REL * scale:
            raise RuntimeError("the compiled force laws disagree with the Python ones (a stale numba cache?)")


def _pointer_intrinsic():
    """A numba intrinsic that turns an int64 address into a ``void*`` (for ``numba.carray``)."""
    nt = numba_types

    @numba_extending.intrinsic
    def _ptr(typingctx, addr):
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(nt.voidptr))
        return nt.voidptr(nt.int64), codegen
    return _ptr


def kernel():
    """The compiled ``(passive_table, commit_arrays, passive_arrays)``, compiled or loaded from the cache
    on the first call (its cost is :func:`compile_seconds`); None if numba is missing or
    the compilation or the self-check failed (one line on stderr said so)."""
    if "kernel" not in _STATE:
        t0 = time.perf_counter()
        try:
            env = {name: numba.njit(cache=True)(f) for name, f in (
                ("stribeck_g", lugre.stribeck_g), ("bristle_beta", lugre.bristle_beta),
                ("bristle_update", lugre.bristle_update), ("clamp_forces", puhs.clamp_forces))}
            env["passive_arrays"] = _compile(passive_arrays, env)
            env["_ptr"] = _pointer_intrinsic()
            env["numba"] = numba._load()
            fns = (_compile(passive_table, env), _compile(commit_arrays, env), env["passive_arrays"])
            env["passive_table"], env["commit_arrays"] = fns[0], fns[1]
            env["native_step"], env["settle"] = _compile(native_step, env), _compile(settle, env)
            _self_check(fns[0])
            fns[1](np.zeros((3, S_N)))
        except Exception as exc:          # ImportError, numba's errors, the self-check
            reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
            print(f"aeotts: compiled force laws unavailable ({reason}); running the pure-Python kernel",
                  file=sys.stderr)
            fns = None
        _STATE["kernel"] = fns
        _STATE["law"] = env if fns is not None else None
        _STATE["compile_s"] = time.perf_counter() - t0
    return _STATE["kernel"]


# ------------------------------------------------------------- native callback
NUSERDATA = 2
"""``mjData.userdata`` slots the native callback reads (the model's ``nuserdata``,
set by ``model.build``): :data:`U_TABLE`, the address of the plant's :func:`table`,
and :data:`U_CHECK`, that address xor :data:`USERDATA_CHECK`."""
U_TABLE, U_CHECK = range(NUSERDATA)
USERDATA_CHECK = 0x5AE0_775F_1A7E_C0DE
"""An arbitrary 63-bit pattern. The callback is global to the process, so it may see an
``mjData`` that is not the plant's (one made by ``mujoco.MjData`` after a reset, or of
another model): it applies forces only if ``userdata[U_CHECK]`` is
``userdata[U_TABLE] ^ USERDATA_CHECK`` and the table address is not 0, and otherwise
returns without touching anything (``mj_resetData`` zeroes ``userdata``)."""
_PROBE_MJCF = ("<mujoco><size nuserdata='%d'/><worldbody><body><joint name='j' type='slide'/><geom size='.1'/>"
               "</body></worldbody><actuator><general joint='j' dyntype='integrator'/></actuator></mujoco>")
"""The model on which :func:`mjdata_offsets` finds the fields: one activation (na = 1),
so that no zero-length array shares ``userdata``'s address (``act_dot`` precedes it)."""
_PROBE_TIME = 1234.5678125
"""A time [s] no other field of a fresh ``mjData`` holds (found by its bit pattern)."""
_SCAN_CHUNK = 256
"""Bytes of ``mjData`` read at once while looking for a field: the struct's header of
sizes and statistics is followed by about 200 pointers (1.6 kB), so a chunk that starts
before a pointer field ends inside the struct."""
_SCAN_LIMIT = 1 << 24
"""Largest byte offset searched (mjData's header is 160 kB with MuJoCo 4.0.1)."""


def _find_word(base: int, value: int) -> int:
    """Byte offset of the first 8-byte word equal to ``value`` from address ``base``."""
    off = 0
    while off < _SCAN_LIMIT:
        words = np.ctypeslib.as_array((ctypes.c_int64 * (_SCAN_CHUNK // 8)).from_address(base + off))
        hit = np.flatnonzero(words == value)
        if hit.size:
            return off + 8 * int(hit[0])
        off += _SCAN_CHUNK
    raise RuntimeError("field not found in mjData")


def mjdata_offsets() -> tuple[int, int]:
    """Byte offsets of ``mjData.userdata`` (the pointer) and ``mjData.time`` in this
    MuJoCo's ``mjData`` struct, found at run time on a probe model and verified on a
    second ``mjData`` (same offsets, and the words read back as that data's userdata
    address and time). Raises RuntimeError if not found or not consistent."""
    if "offsets" not in _STATE:
        m = mujoco.MjModel.from_xml_string(_PROBE_MJCF % NUSERDATA)
        found = []
        for k in range(2):
            d = mujoco.MjData(m)
            d.time = _PROBE_TIME * (k + 1)
            t_bits = int(np.float64(d.time).view(np.int64))
            found.append((_find_word(d._address, d.userdata.ctypes.data), _find_word(d._address, t_bits), d))
        (u0, t0, _), (u1, t1, d) = found
        if (u0, t0) != (u1, t1) or ctypes.c_double.from_address(d._address + t1).value != d.time:
            raise RuntimeError("mjData's userdata and time fields are not where the probe found them")
        _STATE["offsets"] = (u0, t0)
    return _STATE["offsets"]


def data_bound(d, offsets: tuple[int, int]) -> bool:
    """True if ``d`` has :data:`NUSERDATA` userdata slots and its userdata pointer and
    time are at ``offsets``.

    Parameters
    ----------
    d : mujoco.MjData
        The data a plant binds to.
    offsets : (int, int)
        Byte offsets of ``userdata`` and ``time`` (:func:`mjdata_offsets`).
    """
    u, t = offsets
    return (d.userdata.shape == (NUSERDATA,)
            and ctypes.c_int64.from_address(d._address + u).value == d.userdata.ctypes.data
            and ctypes.c_double.from_address(d._address + t).value == d.time)


def _address_intrinsic():
    """A numba intrinsic that turns a ``void*`` into its int64 address."""
    nt = numba_types

    @numba_extending.intrinsic
    def _addr(typingctx, ptr):
        def codegen(context, builder, signature, args):
            return builder.ptrtoint(args[0], context.get_value_type(nt.int64))
        return nt.int64(nt.voidptr), codegen
    return _addr


def _native_passive(userdata_offset: int):
    """The mjcb_passive callback for a MuJoCo whose ``mjData.userdata`` pointer is at
    byte ``userdata_offset``; compiled with ``numba.cfunc`` by :func:`native` (the
    offset is a closure variable, which numba's cache key includes: another MuJoCo's
    layout compiles anew instead of loading a stale callback)."""
    def native_passive(m, d):
        """``void(const mjModel*, mjData*)``: the plant's table from ``d->userdata``
        (:data:`NUSERDATA`), then :func:`native_step`."""
        slot = numba.carray(_ptr(_addr(d) + userdata_offset), (1,), np.int64)[0]
        if slot == 0:
            return
        u = numba.carray(_ptr(slot), (NUSERDATA,), np.int64)
        tab = u[U_TABLE]
        if tab == 0 or u[U_CHECK] != (tab ^ USERDATA_CHECK):
            return
        native_step(numba.carray(_ptr(tab), (T_N,), np.int64))
    return native_passive


def native():
    """The native callback: a dict with ``callback`` (the ctypes function pointer that
    ``mujoco.set_mjcb_passive`` takes), ``settle`` (compiled :func:`settle`) and
    ``offsets`` (:func:`mjdata_offsets`); None if unavailable (no compiled kernel, or
    the struct offsets or the compilation failed: one line on stderr said so).

    Compiled or loaded from numba's cache (``cache=True``) on the first call; its cost
    is added to :func:`compile_seconds`.
    """
    if "native" not in _STATE:
        law = compiled_law()
        t0 = time.perf_counter()
        nat = None
        if law is not None:
            try:
                offsets = mjdata_offsets()
                proto = _native_passive(offsets[0])
                g = dict(proto.__globals__)
                g.update(law, _addr=_address_intrinsic())
                fn = types.FunctionType(proto.__code__, g, proto.__name__, None, proto.__closure__)
                fn.__qualname__, fn.__module__, fn.__doc__ = proto.__qualname__, proto.__module__, proto.__doc__
                nt = numba_types
                cf = numba.cfunc(nt.void(nt.voidptr, nt.voidptr), cache=True)(fn)
                nat = {"callback": cf.ctypes, "cfunc": cf, "settle": law["settle"], "offsets": offsets}
            except Exception as exc:          # numba's errors, the offsets
                reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
                print(f"aeotts: native passive callback unavailable ({reason}); the compiled kernel runs "
                      "from a Python callback", file=sys.stderr)
        _STATE["native"] = nat
        _STATE["compile_s"] = _STATE.get("compile_s", 0.0) + time.perf_counter() - t0
    return _STATE["native"]


def compiled_law() -> dict | None:
    """The compiled kernel functions by name (``stribeck_g``, ``bristle_beta``,
    ``bristle_update``, ``clamp_forces``, ``passive_arrays``), None if unavailable."""
    kernel()
    return _STATE["law"]


def compile_seconds() -> float | None:
    """Wall time [s] of the first :func:`kernel` call in this process (the numba import,
    the compilation or cache load, and the self-check), None before it."""
    return _STATE.get("compile_s")


def choice(kernel_name: str | None = None) -> str:
    """The implementation to run: ``kernel_name``, else ``$AEOTTS_KERNEL``, else
    ``compiled``; ``compiled`` becomes ``python`` when :func:`kernel` is unavailable.

    Parameters
    ----------
    kernel_name : {'python', 'compiled'}, optional
        The requested implementation (default None: ``$AEOTTS_KERNEL``, else ``compiled``).

    Returns
    -------
    str
        ``python`` or ``compiled``.

    Raises
    ------
    UserError
        An unknown name.
    """
    name = kernel_choice(kernel_name)
    if name == "compiled" and kernel() is None:
        return "python"
    return name
