"""The three-point PUHS clamp on the nose tyre (paper §2.2, Eqs. 15-22; docs/model.md §4).

Each contact i (front baffle, rear baffle, baseplate) is a compression-only
spring-damper on the nose-tyre deformation along its contact normal n_i, a unit
vector in the tug frame from the contact point towards the wheel centre (the
direction in which the contact pushes the wheel). With r = (x, z) the nose wheel
centre relative to its seat in the tug frame (z up) and δ_i0 the deformation at the
seat (the clamp preload and the static load),

    Δl_i = δ_i0 − n_i·r,            dΔl_i/dt = −n_i·ṙ
    F_i  = max(0, k3·Δl_i + c3·dΔl_i/dt)   if Δl_i > 0, else 0

which is the paper's Δl1 = x·cos α1 + z·sin α1, Δl2 = −x·cos α2 + z·sin α2, Δl3 = z
with the paper's z measured downwards, n1 = (−cos α1, sin α1), n2 = (cos α2, sin α2),
n3 = (0, 1). All normals pass through the wheel centre, so the clamp exerts a pure
force on the wheel there:

    Ft   = Σ F_i·n_ix   (towing force on the NLG, > 0 when the tug pulls the aircraft)
    F_GF = Σ F_i·n_iz   (vertical force of the PUHS on the nose wheel)

The tangential friction of the contacts (the paper's Ff1..Ff3) is not modelled: the
clamped nose wheel does not rotate and the paper gives no friction coefficient.
"""

from __future__ import annotations

import math

__all__ = [
    "contact_force", "clamp_forces", "longitudinal_stiffness", "vertical_stiffness",
]


def contact_force(dl: float, dl_dot: float, k: float, c: float) -> float:
    """Compression-only spring-damper force [N] of one contact.

    ``F = max(0, k·Δl + c·dΔl/dt)`` while the contact is compressed (Δl > 0), else 0.

    Parameters
    ----------
    dl : float
        Compression Δl of the contact [m] (positive compressed).
    dl_dot : float
        Its rate of change [m/s].
    k : float
        Contact stiffness [N/m].
    c : float
        Contact damping [N·s/m].
    """
    if dl <= 0.0:
        return 0.0
    f = k * dl + c * dl_dot
    return f if f > 0.0 else 0.0


def clamp_forces(rx: float, rz: float, vx: float, vz: float, normals, precompression,
                 k: float, c: float) -> tuple[float, float, tuple[float, float, float]]:
    """Towing force Ft, vertical force F_GF and the three contact forces [N].

    Parameters
    ----------
    rx, rz : float
        Nose wheel centre relative to the seat, tug frame [m].
    vx, vz : float
        Its rate of change in the tug frame [m/s].
    normals : sequence of three (nx, nz)
        Unit contact normals (front baffle, rear baffle, baseplate), tug frame.
    precompression : sequence of three float
        Δl_i at the seat [m].
    k, c : float
        Contact stiffness [N/m] and damping [N·s/m] (the nose tyre's k3, c3).
    """
    (n1x, n1z), (n2x, n2z), (n3x, n3z) = normals
    d1, d2, d3 = precompression
    # contact_force, written out three times (this runs every physics step)
    dl = d1 - (n1x * rx + n1z * rz)
    f1 = k * dl - c * (n1x * vx + n1z * vz) if dl > 0.0 else 0.0
    f1 = f1 if f1 > 0.0 else 0.0
    dl = d2 - (n2x * rx + n2z * rz)
    f2 = k * dl - c * (n2x * vx + n2z * vz) if dl > 0.0 else 0.0
    f2 = f2 if f2 > 0.0 else 0.0
    dl = d3 - (n3x * rx + n3z * rz)
    f3 = k * dl - c * (n3x * vx + n3z * vz) if dl > 0.0 else 0.0
    f3 = f3 if f3 > 0.0 else 0.0
    return f1 * n1x + f2 * n2x + f3 * n3x, f1 * n1z + f2 * n2z + f3 * n3z, (f1, f2, f3)


def longitudinal_stiffness(k: float, front_angle_deg: float, rear_angle_deg: float) -> float:
    """dFt/dx with both baffles in contact: k3·(cos²α1 + cos²α2) [N/m].

    Parameters
    ----------
    k : float
        Contact stiffness k3 [N/m].
    front_angle_deg, rear_angle_deg : float
        Baffle angles α1, α2 [deg].
    """
    a1, a2 = math.radians(front_angle_deg), math.radians(rear_angle_deg)
    return k * (math.cos(a1) ** 2 + math.cos(a2) ** 2)


def vertical_stiffness(k: float, front_angle_deg: float, rear_angle_deg: float) -> float:
    """dF_GF/dz (downwards) with all three contacts engaged: k3·(sin²α1 + sin²α2 + 1) [N/m].

    Parameters
    ----------
    k : float
        Contact stiffness k3 [N/m].
    front_angle_deg, rear_angle_deg : float
        Baffle angles α1, α2 [deg].
    """
    a1, a2 = math.radians(front_angle_deg), math.radians(rear_angle_deg)
    return k * (math.sin(a1) ** 2 + math.sin(a2) ** 2 + 1.0)
