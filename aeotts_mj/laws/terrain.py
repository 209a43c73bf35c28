r"""Runway roughness: synthesis, PSD check and the MuJoCo heightfield files.

Roughness model (paper §3.3, Eq. 38; docs/model.md §7)
--------------------------------------------------
The runway is a longitudinal profile :math:`q(x)` [m] at world position :math:`x` [m],
synthesised by harmonic superposition (Eq. 38 of Qi et al. 2025)::

    q(x) = Σ_{i=1..m} sqrt(2·Gq(n_mid,i)·Δn) · sin(2π·n_mid,i·x + θ_i),   θ_i ~ U[0, 2π)

    Δn      = (n_max − n_min) / m                  [cycle/m]
    n_mid,i = n_min + (i − 1/2)·Δn,  i = 1..m      [cycle/m]
    Gq(n)   = Gq(n0)·(n/n0)^(−w)                   [m³ = m²/(cycle/m)]

with the one-sided displacement power spectral density ``Gq`` of GB/T 7031-2005 (the
classes of ISO 8608), ``n0 = 0.1 cycle/m``, ``w = 2`` and the band 0.011–2.83 cycle/m
(all from :class:`~aeotts_mj.core.params.RunwayParams`). Each harmonic carries the variance
``Gq(n_mid,i)·Δn``, so the profile's variance is the midpoint-rule sum of the PSD and
its theoretical RMS is ``sqrt(∫_{n_min}^{n_max} Gq(n) dn)`` (:func:`band_rms`). The
phases come from ``numpy.random.default_rng(seed).uniform(0, 2π, m)``.

The RMS of one finite record is itself random: over 400 m the lowest harmonics
(wavelength up to 91 m) are neither many cycles long nor separated by more than one
frequency bin (``Δn·L = 0.57``), so the mean square of a record scatters from seed to
seed. :func:`mean_square_statistics` computes that scatter exactly: about 16 % in mean
square, 8 % in RMS, for the defaults (equal amplitudes, w = 0, would give 1 % in RMS);
0.19 % in RMS over 7.1 km = 10/Δn, where every pair of harmonics is resolved.

File format (MuJoCo's custom binary heightfield)
------------------------------------------------
``NAME.bin``: little-endian ``int32 nrow``, ``int32 ncol``, then ``nrow·ncol`` float32
heights in metres, row-major. Rows run along y, columns along x; column ``j`` lies at
world ``x = start_x + j·resolution``. Two identical rows are written (the profile does
not vary across the runway). ``NAME.json`` beside it is the sidecar (:data:`SIDECAR_KEYS`):
the generation inputs, the grid, ``z_min_m``/``z_max_m``/``rms_m`` of the stored data,
the theoretical ``rms_band_m`` and the ``sha256`` of the ``.bin`` bytes. Both are written
atomically (temporary file in the same directory, then :func:`os.replace`; the ``.bin``
first, the sidecar last, so a crash in between is caught by the checksum).

How MuJoCo 4.0.1 loads it (verified by compiling ``<hfield file=...>``)
----------------------------------------------------------------------
* ``model.hfield_data`` is the file's data normalised to [0, 1] over the whole grid:
  ``(h − min h)/(max h − min h)``; a constant file loads as all zeros. The surface is at
  ``z = geom_pos_z + size[2]·hfield_data`` ("size" = ``radius_x radius_y elevation_z
  base_z``). To put the stored metres back in the world set ``size[2] = z_max − z_min``
  and the geom's ``pos_z = z_min`` (:func:`hfield_placement`).
* Column ``j`` is at ``x = pos_x − size[0] + j·2·size[0]/(ncol − 1)``; row 0 is at
  ``y = pos_y − size[1]``, row ``nrow − 1`` at ``pos_y + size[1]`` (no flip).
  Between columns the surface (and ``mj_ray``) is linear in x, as :meth:`Profile.height_at`.
* A file whose size is not ``8 + 4·nrow·ncol`` is rejected ("unexpected file size");
  NaN heights are NOT rejected (they propagate into ``hfield_data``), hence
  :func:`read_hfield`'s own checks.
* The file is looked up relative to the MJCF's directory, or to ``<compiler meshdir>``
  or ``assetdir`` when set.
* MuJoCo caches asset files in-process (capacity 500 MB by default): recompiling after
  rewriting a file under the same path within about a second returns the OLD data.
  Write to a new name, pass the bytes in the ``assets`` dict, call
  ``mujoco.mj_clearCache(mujoco.mj_getCache())``, or set ``hfield_data`` directly.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy import signal

from aeotts_mj.core.errors import UserError
from aeotts_mj.core.params import RunwayParams
from aeotts_mj.core.resources import terrain_dir, write_atomic

__all__ = [
    "GENERATOR_VERSION", "FORMAT_VERSION", "GQ_CLASS_A_M3", "GQ_CLASS_RATIO", "GQ_CLASS_NAMES",
    "RoughnessClass", "GQ_N0_CLASSES", "SHIPPED_CLASSES", "SEED_MAX", "MAX_COLUMNS",
    "MAX_HARMONICS", "HFIELD_NROW", "HEADER_BYTES", "SAMPLE_BYTES", "HFIELD_HALF_WIDTH_M",
    "HFIELD_BASE_M", "SIDECAR_KEYS", "META_KEYS", "TerrainError", "classify", "psd", "band_rms", "harmonics", "amplitudes", "Profile",
    "synthesize", "mean_square_statistics", "sidecar", "write_hfield", "read_hfield", "regenerate",
    "psd_check", "flat_profile", "hfield_placement", "shipped_runway", "load_runway",
    "build_shipped", "cli_generate", "cli_check", "main",
]

# ------------------------------------------------------------------ constants
GENERATOR_VERSION = "aeotts_mj.terrain/1"
"""Version of the synthesis; bump it whenever the bytes written for given inputs change."""

FORMAT_VERSION = 1
"""Version of the ``.bin`` + ``.json`` pair described in the module docstring."""

GQ_CLASS_A_M3 = 16e-6
"""Geometric mean of Gq(n0) of class A [m³] (GB/T 7031-2005 Table 1; ISO 8608 Table 1)."""

GQ_CLASS_RATIO = 4.0
"""Ratio of Gq(n0) between consecutive classes (GB/T 7031-2005; ISO 8608): ×4 per class."""

GQ_CLASS_NAMES = "ABCDEFGH"
"""The eight roughness classes, smoothest first (GB/T 7031-2005; ISO 8608)."""


@dataclass(frozen=True)
class RoughnessClass:
    """One GB/T 7031 / ISO 8608 class: Gq(n0) geometric mean and bounds [m³].

    A class holds ``lower_m3 <= Gq(n0) < upper_m3``; the bounds are the geometric
    mean divided and multiplied by ``sqrt(GQ_CLASS_RATIO) = 2``.

    Parameters
    ----------
    name : str
        Class letter, ``A`` (smoothest) to ``H``.
    gq_n0_m3 : float
        Geometric mean of the class's Gq(n0) [m³].
    lower_m3, upper_m3 : float
        The class's bounds on Gq(n0) [m³] (0 below A, infinity above H).
    """

    name: str
    gq_n0_m3: float
    lower_m3: float
    upper_m3: float


def _build_classes() -> dict[str, RoughnessClass]:
    half = math.sqrt(GQ_CLASS_RATIO)
    out = {}
    for k, name in enumerate(GQ_CLASS_NAMES):
        mean = GQ_CLASS_A_M3 * GQ_CLASS_RATIO ** k
        lower = 0.0 if k == 0 else mean / half
        upper = math.inf if k == len(GQ_CLASS_NAMES) - 1 else mean * half
        out[name] = RoughnessClass(name, mean, lower, upper)
    return out


GQ_N0_CLASSES: dict[str, RoughnessClass] = _build_classes()
"""Classes A–H: A = 16e-6 m³ (< 32e-6), B = 64e-6 (32–128e-6), …, H = 262144e-6 (> 131072e-6)."""

SHIPPED_CLASSES = ("A", "C")
"""Classes shipped in ``terrain/``: the paper's new (A) and old (C) runways (§3.3)."""

SEED_MAX = 2 ** 32 - 1
"""Largest accepted seed: seeds are unsigned 32-bit so they survive JSON and any CLI."""

SYNTH_BLOCK_SAMPLES = 256
"""Samples per block of the block-wise sum (see :func:`synthesize`); chosen for speed.
Part of the generator: changing it changes the last bits, so bump GENERATOR_VERSION."""

SYNTH_BLOCKS_PER_BATCH = 64
"""Blocks evaluated per batch; bounds the working memory to a few MB per 1000 harmonics."""

MAX_COLUMNS = 10_000_000
"""Largest grid accepted (500 km at 0.05 m, an 80 MB ``.bin``); chosen to catch typos."""

MAX_HARMONICS = 100_000
"""Largest number of harmonics accepted; chosen to bound time and memory (50× the default)."""

GRID_REL_TOL = 1e-9
"""Relative slack when counting intervals ``length/resolution`` (absorbs float rounding of
e.g. 400/0.05 = 7999.999…); the grid covers ``floor(length/resolution)`` intervals."""

NYQUIST_FRACTION = 0.5
"""Largest resolution per shortest wavelength: a cycle needs two samples (Nyquist), the
rule params.validate also applies (resolution <= 0.5/n_max)."""

W_LOG_TOL = 1e-12
"""``|1 − w|`` below which :func:`band_rms` uses the logarithmic form of the integral."""

FILE_MODE = 0o644
"""Permissions of written files (``rw-r--r--``, whatever the umask)."""

HFIELD_NROW = 2
"""Rows written to the file: two identical rows, the least MuJoCo accepts for a surface."""

HEADER_BYTES = 8
"""Two int32 (nrow, ncol) in MuJoCo's custom heightfield format."""

SAMPLE_BYTES = 4
"""One float32 height in MuJoCo's custom heightfield format."""

HFIELD_HALF_WIDTH_M = 2.0
"""Default half-width (``size[1]``) of the runway heightfield [m], as mjcf/scene.xml."""

HFIELD_BASE_M = 0.5
"""Default depth of the heightfield's base box (``size[3]``) [m], as mjcf/scene.xml."""

HFIELD_FLAT_RANGE_M = 1e-6
"""``size[2]`` used for a flat profile [m]: MuJoCo needs a positive elevation and loads a
constant file as zeros, so any positive value gives the right heights."""

WELCH_SEGMENTS = 8
"""The record is cut into this many Welch segments (``nperseg = N // 8``, 50 % overlap,
15 averaged segments); chosen with :data:`FIT_EDGE_BINS` over 60 seeds: fitted log2 Gq(n0)
scatter 0.14 (a class is 2 wide), w scatter 0.04."""

WELCH_WINDOW = "hann"
"""Welch window; its main lobe is ±2 bins wide."""

FIT_EDGE_BINS = 4
"""The fit keeps this many Welch bins (twice the Hann main lobe half-width) away from each
band edge: above n_min (and zero frequency) and below n_max, where leakage biases the
estimate."""

FIT_BANDS_PER_OCTAVE = 3
"""The Welch estimate is averaged in 1/3-octave bands (as ISO 8608 does) so that each
decade weighs equally in the fit; for w = 2 a band average equals Gq at the band's
geometric centre exactly."""

FIT_MIN_BANDS = 4
"""Fewest non-empty bands accepted for a fit of two parameters."""

SIDECAR_KEYS = (
    "format_version", "generator_version", "class", "seed", "gq_n0_m3", "w", "n0",
    "n_min", "n_max", "n_harmonics", "length_m", "resolution_m", "start_x_m", "nrow",
    "ncol", "z_min_m", "z_max_m", "rms_m", "rms_band_m", "sha256",
)
"""Keys every sidecar must carry (extra keys are allowed)."""

LEGACY_SIDECAR_KEYS = {"x_start_m": "start_x_m"}
"""Older names of sidecar keys, read as the current ones (``terrain check`` once printed
``x_start_m`` for the sidecar's ``start_x_m``; both now say ``start_x_m``)."""

META_KEYS = (
    "class", "seed", "gq_n0_m3", "w", "n0", "n_min", "n_max", "n_harmonics", "length_m",
    "resolution_m", "start_x_m", "generator_version",
)
"""Keys of :attr:`Profile.meta` (the generation inputs)."""

_INT_KEYS = ("format_version", "seed", "n_harmonics", "nrow", "ncol")
_STR_KEYS = ("generator_version", "class", "sha256")


class TerrainError(UserError, ValueError):
    """A runway input or file is invalid; the one-line message names the problem (and file)."""


# ---------------------------------------------------------------- classes
def classify(gq_n0: float) -> str:
    """The GB/T 7031 / ISO 8608 class of a displacement PSD level.

    Parameters
    ----------
    gq_n0 : float
        Gq(n0), the one-sided displacement PSD at n0 = 0.1 cycle/m [m³].

    Returns
    -------
    str
        ``"A"`` … ``"H"``: the class with ``lower_m3 <= gq_n0 < upper_m3``.

    Raises
    ------
    TerrainError
        If ``gq_n0`` is not a finite positive number.
    """
    if isinstance(gq_n0, bool) or not isinstance(gq_n0, (int, float, np.integer, np.floating)):
        raise TerrainError(f"Gq(n0) must be a number, got {gq_n0!r}")
    g = float(gq_n0)
    if not math.isfinite(g) or g <= 0:
        raise TerrainError(f"Gq(n0) must be finite and positive, got {gq_n0}")
    for c in GQ_N0_CLASSES.values():
        if c.lower_m3 <= g < c.upper_m3:
            return c.name
    raise AssertionError("unreachable: the classes cover (0, inf)")  # pragma: no cover


def _class(runway_class: Any) -> RoughnessClass:
    if not isinstance(runway_class, str) or runway_class not in GQ_N0_CLASSES:
        raise TerrainError(f"unknown runway class {runway_class!r}; choose one of "
                           f"{', '.join(GQ_N0_CLASSES)}")
    return GQ_N0_CLASSES[runway_class]


# ---------------------------------------------------------------- the PSD
def psd(n: np.ndarray | float, gq_n0: float, n0: float, w: float) -> np.ndarray | float:
    """The displacement PSD ``Gq(n) = Gq(n0)·(n/n0)^(−w)`` [m³].

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycle/m], positive.
    gq_n0 : float
        Gq(n0) [m³].
    n0 : float
        Reference spatial frequency [cycle/m].
    w : float
        Waviness exponent [-].
    """
    return gq_n0 * (np.asarray(n, dtype=np.float64) / n0) ** (-w)


def band_rms(gq_n0: float, params: RunwayParams | None = None) -> float:
    """The theoretical RMS of the profile: ``sqrt(∫_{n_min}^{n_max} Gq(n) dn)`` [m].

    With ``Gq(n) = Gq(n0)·(n/n0)^(−w)``::

        ∫ Gq dn = Gq(n0)·n0^w·(n_max^(1−w) − n_min^(1−w))/(1 − w)    (w ≠ 1)
                = Gq(n0)·n0·ln(n_max/n_min)                           (w = 1)

    Parameters
    ----------
    gq_n0 : float
        Gq(n0) [m³].
    params : RunwayParams, optional
        Band (n_min, n_max [cycle/m]), n0 [cycle/m] and w [-]; the defaults if omitted.
    """
    p = params or RunwayParams()
    a, b, w = p.n_min, p.n_max, p.waviness
    if abs(1.0 - w) < W_LOG_TOL:
        integral = gq_n0 * p.n0 * math.log(b / a)
    else:
        integral = gq_n0 * p.n0 ** w * (b ** (1 - w) - a ** (1 - w)) / (1 - w)
    return math.sqrt(integral)


def harmonics(params: RunwayParams | None = None) -> tuple[np.ndarray, float]:
    """The centre frequencies ``n_mid,i = n_min + (i − 1/2)·Δn`` [cycle/m] and ``Δn``.

    ``Δn = (n_max − n_min)/m`` with ``m = params.n_harmonics`` equal intervals.

    Parameters
    ----------
    params : RunwayParams, optional
        Band (n_min, n_max [cycle/m]) and ``n_harmonics``; the defaults if omitted.
    """
    p = params or RunwayParams()
    dn = (p.n_max - p.n_min) / p.n_harmonics
    return p.n_min + (np.arange(p.n_harmonics) + 0.5) * dn, dn


def amplitudes(gq_n0: float, params: RunwayParams | None = None) -> np.ndarray:
    """Harmonic amplitudes ``A_i = sqrt(2·Gq(n_mid,i)·Δn)`` [m] of Eq. 38.

    Parameters
    ----------
    gq_n0 : float
        Gq(n0) [m³].
    params : RunwayParams, optional
        Band, n0 [cycle/m], w [-] and ``n_harmonics``; the defaults if omitted.
    """
    p = params or RunwayParams()
    n_mid, dn = harmonics(p)
    return np.sqrt(2.0 * psd(n_mid, gq_n0, p.n0, p.waviness) * dn)


# ---------------------------------------------------------------- validation
def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TerrainError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise TerrainError(f"{name} must be finite, got {value}")
    return v


def _positive(name: str, value: Any, unit: str) -> float:
    v = _number(name, value)
    if v <= 0:
        raise TerrainError(f"{name} must be positive, got {value} {unit}")
    return v


def _seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TerrainError(f"seed must be an integer in [0, {SEED_MAX}], got {seed!r}")
    s = int(seed)
    if not 0 <= s <= SEED_MAX:
        raise TerrainError(f"seed must lie in [0, {SEED_MAX}] (unsigned 32-bit), got {s}")
    return s


def _ncol(length: float, resolution: float) -> int:
    """Grid nodes for ``length`` at ``resolution``: ``floor(length/resolution) + 1``."""
    return int(math.floor(length / resolution * (1.0 + GRID_REL_TOL))) + 1


def _check_params(p: RunwayParams) -> None:
    if not isinstance(p, RunwayParams):
        raise TerrainError(f"params must be a RunwayParams, got {type(p).__name__}")
    _positive("runway.n0", p.n0, "cycle/m")
    _number("runway.waviness", p.waviness)
    n_min = _positive("runway.n_min", p.n_min, "cycle/m")
    n_max = _positive("runway.n_max", p.n_max, "cycle/m")
    if n_min >= n_max:
        raise TerrainError(f"runway.n_min ({n_min}) must be below runway.n_max ({n_max})")
    m = p.n_harmonics
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m <= MAX_HARMONICS:
        raise TerrainError(f"runway.n_harmonics must be an integer in [1, {MAX_HARMONICS}], got {m!r}")
    length = _positive("runway.length", p.length, "m")
    res = _positive("runway.resolution", p.resolution, "m")
    _number("runway.start_x", p.start_x)
    if res > NYQUIST_FRACTION / n_max:
        raise TerrainError(f"runway.resolution {res} m does not resolve n_max = {n_max} cycle/m: "
                           f"it must be at most 0.5/n_max = {NYQUIST_FRACTION / n_max:.6g} m")
    if length < res * (1.0 - GRID_REL_TOL):
        raise TerrainError(f"runway.length {length} m must be at least one resolution ({res} m)")
    if _ncol(length, res) > MAX_COLUMNS:
        raise TerrainError(f"runway.length/resolution gives {_ncol(length, res)} samples, more than "
                           f"the {MAX_COLUMNS} accepted")


# ---------------------------------------------------------------- the profile
@dataclass(frozen=True, eq=False)
class Profile:
    """A runway profile sampled on a uniform grid.

    Parameters
    ----------
    x0 : float
        World x of the first sample [m].
    dx : float
        Sample spacing [m], positive.
    heights : numpy.ndarray
        Heights ``q(x0 + j·dx)`` [m], float64, read-only, at least two.
    meta : dict
        Generation inputs (:data:`META_KEYS`): ``class``, ``seed``, ``gq_n0_m3`` [m³],
        ``w`` [-], ``n0``/``n_min``/``n_max`` [cycle/m], ``n_harmonics``, ``length_m``,
        ``resolution_m``, ``start_x_m`` [m], ``generator_version``.

    Between samples the profile is linear; outside ``[x0, x_end]`` it is held at the
    end values (slope 0). Two profiles are equal when grid, heights and meta are.
    """

    x0: float
    dx: float
    heights: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        h = np.array(self.heights, dtype=np.float64)  # a private copy
        if h.ndim != 1 or h.size < 2:
            raise TerrainError(f"a profile needs a 1-D array of at least 2 heights, got shape {h.shape}")
        if not np.all(np.isfinite(h)):
            raise TerrainError("profile heights must be finite")
        x0 = _number("profile x0", self.x0)
        dx = _positive("profile dx", self.dx, "m")
        h.flags.writeable = False
        object.__setattr__(self, "x0", x0)
        object.__setattr__(self, "dx", dx)
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "meta", dict(self.meta))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Profile):
            return NotImplemented
        return (self.x0 == other.x0 and self.dx == other.dx and self.meta == other.meta
                and np.array_equal(self.heights, other.heights))

    __hash__ = None  # type: ignore[assignment]  # mutable-looking contents: unhashable

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.heights.size)

    @property
    def x(self) -> np.ndarray:
        """World x of the samples, ``x0 + j·dx`` [m]."""
        return self.x0 + self.dx * np.arange(self.n)

    @property
    def x_end(self) -> float:
        """World x of the last sample, ``x0 + (n − 1)·dx`` [m]."""
        return self.x0 + self.dx * (self.n - 1)

    def height_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """Height [m] at world ``x`` [m], linear between samples, held beyond the ends.

        ``q(x) = h_j + (t − j)·(h_{j+1} − h_j)`` with ``t = (x − x0)/dx``,
        ``j = floor(t)``; vectorised; NaN in gives NaN out.

        Parameters
        ----------
        x : float or numpy.ndarray
            World x [m].
        """
        t = (np.asarray(x, dtype=np.float64) - self.x0) / self.dx
        out = np.interp(t, np.arange(self.n, dtype=np.float64), self.heights)
        return float(out) if np.ndim(out) == 0 else out

    def slope_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """Slope dq/dx [-] at world ``x`` [m]: ``(h_{j+1} − h_j)/dx`` on segment ``j``.

        At a sample the segment to the right is used (the last segment at ``x_end``);
        outside ``[x0, x_end]`` the slope is 0, consistent with :meth:`height_at`.

        Parameters
        ----------
        x : float or numpy.ndarray
            World x [m].
        """
        t = (np.asarray(x, dtype=np.float64) - self.x0) / self.dx
        seg = np.diff(self.heights) / self.dx
        inside = (t >= 0) & (t <= self.n - 1)
        j = np.clip(np.floor(np.where(inside, t, 0.0)), 0, self.n - 2).astype(np.intp)
        out = np.where(inside, seg[j], np.where(np.isnan(t), np.nan, 0.0))
        return float(out) if np.ndim(out) == 0 else out

    def rms(self) -> float:
        """Root mean square of the samples about zero, ``sqrt(mean(h_j²))`` [m]."""
        return float(np.sqrt(np.mean(self.heights ** 2)))


# ---------------------------------------------------------------- synthesis
def synthesize(runway_class: str, seed: int, params: RunwayParams | None = None) -> Profile:
    r"""A runway profile of ``runway_class`` by harmonic superposition (Eq. 38).

    ::

        q(x_j) = Σ_i A_i·sin(k_i·x_j + θ_i),   A_i = sqrt(2·Gq(n_mid,i)·Δn),   k_i = 2π·n_mid,i
        x_j    = start_x + j·resolution,       j = 0 .. floor(length/resolution)

    with ``Gq(n0)`` the class's geometric mean (:data:`GQ_N0_CLASSES`) and
    ``θ = default_rng(seed).uniform(0, 2π, m)``. The sum is evaluated in blocks of
    :data:`SYNTH_BLOCK_SAMPLES` samples starting at ``x_b``, using
    ``sin(k(x_b + δ) + θ) = sin(k·x_b + θ)·cos(k·δ) + cos(k·x_b + θ)·sin(k·δ)`` so that
    only ``(B + blocks)·m`` sines are needed; the result equals the direct sum to
    about 1e-15 m. The sum is quasi-periodic: ``q(x + 1/Δn)`` is ``q`` with every phase
    shifted by the same angle (1/Δn = 709 m for the defaults), so records much longer than
    1/Δn repeat their envelope; raise ``n_harmonics`` for those. Heights are rounded to
    float32, the precision of the file, so a profile and the file written from it hold
    the same numbers. Deterministic: the same inputs give the same bytes (on a given
    machine; another CPU's libm/BLAS may differ in the last float64 bit, which changes a
    float32 height only in the rare case that it sits on a rounding boundary).

    Parameters
    ----------
    runway_class : str
        ``"A"`` … ``"H"``.
    seed : int
        Phase seed, in [0, 2**32 − 1].
    params : RunwayParams, optional
        n0 [cycle/m], waviness w [-], band n_min/n_max [cycle/m], n_harmonics m,
        length [m], resolution [m], start_x [m]; the defaults if omitted
        (``params.seed`` is not used: ``seed`` is).

    Returns
    -------
    Profile

    Raises
    ------
    TerrainError
        Unknown class, seed out of range, or invalid/NaN parameters.
    """
    c = _class(runway_class)
    s = _seed(seed)
    p = params if params is not None else RunwayParams()
    _check_params(p)
    ncol = _ncol(float(p.length), float(p.resolution))
    n_mid, _ = harmonics(p)
    amp = amplitudes(c.gq_n0_m3, p)
    theta = np.random.default_rng(s).uniform(0.0, 2.0 * np.pi, p.n_harmonics)
    k = 2.0 * np.pi * n_mid
    x0, dx, B = float(p.start_x), float(p.resolution), SYNTH_BLOCK_SAMPLES
    kd = np.outer(dx * np.arange(B), k)                 # B × m
    cos_kd, sin_kd = np.cos(kd), np.sin(kd)
    nblocks = -(-ncol // B)
    q = np.empty(nblocks * B)
    for b0 in range(0, nblocks, SYNTH_BLOCKS_PER_BATCH):
        b1 = min(b0 + SYNTH_BLOCKS_PER_BATCH, nblocks)
        xb = x0 + dx * B * np.arange(b0, b1)             # block starts [m]
        phase = np.outer(k, xb) + theta[:, None]         # m × blocks
        u = amp[:, None] * np.sin(phase)
        v = amp[:, None] * np.cos(phase)
        q[b0 * B:b1 * B] = (cos_kd @ u + sin_kd @ v).T.reshape(-1)
    heights = q[:ncol].astype(np.float32).astype(np.float64)
    meta = {
        "class": c.name, "seed": s, "gq_n0_m3": c.gq_n0_m3, "w": float(p.waviness),
        "n0": float(p.n0), "n_min": float(p.n_min), "n_max": float(p.n_max),
        "n_harmonics": int(p.n_harmonics), "length_m": float(p.length),
        "resolution_m": dx, "start_x_m": x0, "generator_version": GENERATOR_VERSION,
    }
    return Profile(x0=x0, dx=dx, heights=heights, meta=meta)


def mean_square_statistics(params: RunwayParams | None = None) -> dict[str, float]:
    r"""Expectation and seed-to-seed scatter of a synthesised record's mean square.

    For ``q = Σ A_i sin(ω_i x + θ_i)`` with independent uniform phases, sampled at the
    ``N`` grid nodes, the mean square ``MS = (1/N)·Σ_j q(x_j)²`` has
    ``E[MS] = Σ a_i`` with ``a_i = A_i²/2 = Gq(n_mid,i)·Δn``, and, since the phase
    combinations ``2θ_i``, ``θ_i ± θ_j`` are mutually uncorrelated::

        Var[MS] = ½·Σ_i a_i²·|S(2ω_i)|² + 2·Σ_{i<j} a_i·a_j·(|S(ω_i − ω_j)|² + |S(ω_i + ω_j)|²)
        |S(Ω)|  = |sin(N·Ω·dx/2) / (N·sin(Ω·dx/2))|      (the grid's Dirichlet kernel)

    Both are independent of the class (they scale with Gq(n0)).

    Parameters
    ----------
    params : RunwayParams, optional
        Band, n0, w, ``n_harmonics``, length and resolution of the record; the defaults
        if omitted.

    Returns
    -------
    dict
        ``ms_sum_over_band``: ``Σ a_i / ∫Gq dn`` (the midpoint rule's bias, < 1 for a
        convex PSD); ``ms_rel_std``: ``sqrt(Var[MS])/E[MS]``; ``rms_rel_std``: the
        first-order RMS scatter ``ms_rel_std/2``.
    """
    p = params if params is not None else RunwayParams()
    _check_params(p)
    n_mid, dn = harmonics(p)
    a = psd(n_mid, 1.0, p.n0, p.waviness) * dn          # per unit Gq(n0)
    m, dx = a.size, float(p.resolution)
    N = _ncol(float(p.length), dx)

    def s2(omega: np.ndarray) -> np.ndarray:
        den = N * np.sin(omega * dx / 2)
        num = np.sin(N * omega * dx / 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(den == 0, 1.0, num / den)
        return r ** 2

    var = 0.5 * np.sum(a ** 2 * s2(4 * np.pi * n_mid))
    if m > 1:
        corr = signal.fftconvolve(a, a[::-1])[m:]            # Σ_i a_i a_{i+d}, d = 1..m−1
        var += 2 * np.sum(corr * s2(2 * np.pi * dn * np.arange(1, m)))
        conv = signal.fftconvolve(a, a)                      # index s = i + j (0-based)
        diag = np.zeros(2 * m - 1)
        diag[0::2] = a ** 2
        pairs = (conv - diag) / 2                            # Σ_{i<j, i+j=s} a_i a_j
        var += 2 * np.sum(pairs * s2(2 * np.pi * (2 * p.n_min + (np.arange(2 * m - 1) + 1) * dn)))
    ms = float(a.sum())
    ms_std = math.sqrt(max(float(var), 0.0)) / ms
    return {"ms_sum_over_band": ms / band_rms(1.0, p) ** 2, "ms_rel_std": ms_std,
            "rms_rel_std": ms_std / 2}


# ---------------------------------------------------------------- files
def _paths(path: str | os.PathLike) -> tuple[Path, Path]:
    p = Path(path)
    if p.suffix in (".bin", ".json"):
        p = p.with_suffix("")
    return p.with_name(p.name + ".bin"), p.with_name(p.name + ".json")


def _encode(profile: Profile) -> bytes:
    row = profile.heights.astype("<f4")
    header = np.array([HFIELD_NROW, profile.n], dtype="<i4").tobytes()
    return header + np.tile(row, (HFIELD_NROW, 1)).tobytes()


def sidecar(profile: Profile, bin_bytes: bytes | None = None) -> dict[str, Any]:
    """The sidecar dictionary of ``profile`` (see :data:`SIDECAR_KEYS`).

    ``z_min_m``, ``z_max_m`` and ``rms_m`` are those of the float32 data as stored [m];
    ``rms_band_m`` is :func:`band_rms` of the class [m]; ``sha256`` is of the ``.bin``.

    Parameters
    ----------
    profile : Profile
        A synthesised profile (its ``meta`` carries every :data:`META_KEYS`).
    bin_bytes : bytes, optional
        The ``.bin`` contents already encoded (for the digest); encoded from ``profile``
        if omitted.
    """
    missing = [k for k in META_KEYS if k not in profile.meta]
    if missing:
        raise TerrainError(f"profile meta lacks {', '.join(missing)}; "
                           "only synthesised profiles can be written")
    meta = profile.meta
    data = bin_bytes if bin_bytes is not None else _encode(profile)
    h32 = profile.heights.astype(np.float32).astype(np.float64)
    band = band_rms(meta["gq_n0_m3"], RunwayParams(n0=meta["n0"], waviness=meta["w"],
                                                   n_min=meta["n_min"], n_max=meta["n_max"]))
    return {"format_version": FORMAT_VERSION, "generator_version": meta["generator_version"],
           "class": meta["class"], "seed": meta["seed"], "gq_n0_m3": meta["gq_n0_m3"],
           "w": meta["w"], "n0": meta["n0"], "n_min": meta["n_min"], "n_max": meta["n_max"],
           "n_harmonics": meta["n_harmonics"], "length_m": meta["length_m"],
           "resolution_m": meta["resolution_m"], "start_x_m": meta["start_x_m"],
           "nrow": HFIELD_NROW, "ncol": profile.n, "x_end_m": profile.x_end,
           "z_min_m": float(h32.min()), "z_max_m": float(h32.max()),
           "rms_m": float(np.sqrt(np.mean(h32 ** 2))), "rms_band_m": band,
           "sha256": hashlib.sha256(data).hexdigest(),
           "layout": "little-endian int32 nrow, int32 ncol, then nrow*ncol float32 heights [m], "
                     "row-major; rows along y (identical), column j at x = start_x_m + j*resolution_m"}


def write_hfield(profile: Profile, path: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``profile`` as ``NAME.bin`` (MuJoCo heightfield) and ``NAME.json`` (sidecar).

    Parameters
    ----------
    profile : Profile
        A synthesised profile (its ``meta`` carries every :data:`META_KEYS`).
    path : str or PathLike
        ``NAME``, ``NAME.bin`` or ``NAME.json``; its directory must exist.

    Returns
    -------
    (Path, Path)
        The ``.bin`` and ``.json`` paths. Each is written atomically
        (:func:`resources.write_atomic`), the ``.bin`` first; if the sidecar cannot be
        written (a full disk) the new ``.bin`` is removed again, so that no ``.bin`` is left
        without its sidecar.
    """
    bin_path, json_path = _paths(path)
    if not bin_path.parent.is_dir():
        raise TerrainError(f"{bin_path}: directory {bin_path.parent} does not exist")
    data = _encode(profile)
    text = json.dumps(sidecar(profile, data), indent=2) + "\n"
    try:
        write_atomic(bin_path, data, mode=FILE_MODE, durable=True)
        try:
            write_atomic(json_path, text, mode=FILE_MODE, durable=True)
        except BaseException:
            # a pair or nothing: no .bin without its sidecar, nor an older sidecar that
            # describes another .bin
            bin_path.unlink(missing_ok=True)
            json_path.unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise TerrainError(f"{bin_path}: cannot write: {exc.strerror or exc}") from None
    return bin_path, json_path


def _read_sidecar(json_path: Path) -> dict[str, Any]:
    if not json_path.is_file():
        raise TerrainError(f"{json_path}: sidecar not found")
    try:
        doc = json.loads(json_path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TerrainError(f"{json_path}: malformed JSON sidecar: {str(exc).splitlines()[0]}") from None
    except OSError as exc:
        raise TerrainError(f"{json_path}: cannot read sidecar: {exc.strerror or exc}") from None
    if not isinstance(doc, dict):
        raise TerrainError(f"{json_path}: sidecar must be a JSON object, got {type(doc).__name__}")
    for old, new in LEGACY_SIDECAR_KEYS.items():  # a sidecar written under an older key name
        if new not in doc and old in doc:
            doc[new] = doc.pop(old)
    missing = [k for k in SIDECAR_KEYS if k not in doc]
    if missing:
        raise TerrainError(f"{json_path}: sidecar lacks key(s) {', '.join(missing)}")
    for k in SIDECAR_KEYS:
        v = doc[k]
        if k in _STR_KEYS:
            ok = isinstance(v, str)
        elif k in _INT_KEYS:
            ok = isinstance(v, int) and not isinstance(v, bool)
        else:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if not ok:
            raise TerrainError(f"{json_path}: sidecar key {k!r} has an invalid value {v!r}")
    if doc["format_version"] != FORMAT_VERSION:
        raise TerrainError(f"{json_path}: unsupported format_version {doc['format_version']} "
                           f"(this reader knows {FORMAT_VERSION})")
    if doc["class"] not in GQ_N0_CLASSES:
        raise TerrainError(f"{json_path}: unknown class {doc['class']!r}")
    if doc["nrow"] < 1 or doc["ncol"] < 2:
        raise TerrainError(f"{json_path}: sidecar grid {doc['nrow']}x{doc['ncol']} is too small")
    if doc["resolution_m"] <= 0 or doc["length_m"] <= 0:
        raise TerrainError(f"{json_path}: sidecar length_m and resolution_m must be positive")
    if _ncol(doc["length_m"], doc["resolution_m"]) != doc["ncol"]:
        raise TerrainError(f"{json_path}: ncol {doc['ncol']} does not match length_m/resolution_m "
                           f"({_ncol(doc['length_m'], doc['resolution_m'])} nodes)")
    return doc


def _meta_from_sidecar(doc: Mapping[str, Any]) -> dict[str, Any]:
    return {k: doc[k] for k in META_KEYS}


def read_hfield(path: str | os.PathLike) -> Profile:
    """Read a ``.bin`` + ``.json`` pair written by :func:`write_hfield`.

    Parameters
    ----------
    path : str or PathLike
        ``NAME``, ``NAME.bin`` or ``NAME.json``.

    Returns
    -------
    Profile
        Row 0 of the file (float32 widened to float64) on the sidecar's grid,
        ``x0 = start_x_m``, ``dx = resolution_m``, and the sidecar's generation inputs as meta.

    Raises
    ------
    TerrainError
        One line naming the file: missing ``.bin`` or sidecar; malformed JSON, missing or
        invalid keys; ``.bin`` size ≠ ``8 + 4·nrow·ncol``; header ≠ sidecar; sha256
        mismatch; NaN/inf data; rows that differ; z range ≠ sidecar.
    """
    bin_path, json_path = _paths(path)
    if not bin_path.is_file():
        raise TerrainError(f"{bin_path}: heightfield file not found")
    doc = _read_sidecar(json_path)
    try:
        data = bin_path.read_bytes()
    except OSError as exc:
        raise TerrainError(f"{bin_path}: cannot read: {exc.strerror or exc}") from None
    if len(data) < HEADER_BYTES:
        raise TerrainError(f"{bin_path}: truncated: {len(data)} bytes, shorter than the "
                           f"{HEADER_BYTES}-byte header")
    nrow, ncol = (int(v) for v in np.frombuffer(data, dtype="<i4", count=2))
    if nrow < 1 or ncol < 1:
        raise TerrainError(f"{bin_path}: invalid header nrow={nrow}, ncol={ncol}")
    expected = HEADER_BYTES + SAMPLE_BYTES * nrow * ncol
    if len(data) != expected:
        kind = "truncated" if len(data) < expected else "oversize"
        raise TerrainError(f"{bin_path}: {kind}: {len(data)} bytes, the header ({nrow}x{ncol}) "
                           f"needs {expected}")
    if (nrow, ncol) != (doc["nrow"], doc["ncol"]):
        raise TerrainError(f"{bin_path}: header {nrow}x{ncol} does not match the sidecar's "
                           f"{doc['nrow']}x{doc['ncol']}")
    digest = hashlib.sha256(data).hexdigest()
    if digest != doc["sha256"]:
        raise TerrainError(f"{bin_path}: sha256 {digest[:12]}… does not match the sidecar's "
                           f"{doc['sha256'][:12]}…")
    grid = np.frombuffer(data, dtype="<f4", offset=HEADER_BYTES).reshape(nrow, ncol)
    if not np.all(np.isfinite(grid)):
        bad = int(np.count_nonzero(~np.isfinite(grid)))
        raise TerrainError(f"{bin_path}: {bad} non-finite (NaN/inf) height(s)")
    if not np.all(grid == grid[0]):
        raise TerrainError(f"{bin_path}: rows differ; a runway file has identical rows")
    h = grid[0].astype(np.float64)
    if float(h.min()) != doc["z_min_m"] or float(h.max()) != doc["z_max_m"]:
        raise TerrainError(f"{bin_path}: height range [{h.min():.6g}, {h.max():.6g}] m does not match "
                           f"the sidecar's [{doc['z_min_m']:.6g}, {doc['z_max_m']:.6g}]")
    return Profile(x0=doc["start_x_m"], dx=doc["resolution_m"], heights=h,
                   meta=_meta_from_sidecar(doc))


def _params_from(doc: Mapping[str, Any]) -> RunwayParams:
    return RunwayParams(n0=doc["n0"], waviness=doc["w"], n_min=doc["n_min"], n_max=doc["n_max"],
                        n_harmonics=doc["n_harmonics"], length=doc["length_m"],
                        resolution=doc["resolution_m"], start_x=doc["start_x_m"], seed=doc["seed"])


def regenerate(json_path: str | os.PathLike) -> Profile:
    """Rebuild a profile from its sidecar alone; writing it gives byte-identical files.

    Parameters
    ----------
    json_path : str or PathLike
        The sidecar, ``NAME.json`` (or ``NAME``, ``NAME.bin``: the ``.json`` beside it).

    Raises
    ------
    TerrainError
        Sidecar missing or invalid, written by another generator version, or with a
        ``gq_n0_m3`` that is not its class's geometric mean.
    """
    _, jp = _paths(json_path)
    doc = _read_sidecar(jp)
    if doc["generator_version"] != GENERATOR_VERSION:
        raise TerrainError(f"{jp}: written by generator {doc['generator_version']!r}; this is "
                           f"{GENERATOR_VERSION!r} and would not reproduce it")
    if doc["gq_n0_m3"] != GQ_N0_CLASSES[doc["class"]].gq_n0_m3:
        raise TerrainError(f"{jp}: gq_n0_m3 {doc['gq_n0_m3']} is not class {doc['class']}'s "
                           f"{GQ_N0_CLASSES[doc['class']].gq_n0_m3}")
    try:
        return synthesize(doc["class"], doc["seed"], _params_from(doc))
    except TerrainError as exc:
        raise TerrainError(f"{jp}: {exc}") from None


# ---------------------------------------------------------------- PSD check
def psd_check(profile_or_path: Profile | str | os.PathLike) -> dict[str, Any]:
    r"""Estimate Gq(n0), w and the class of a profile from its Welch PSD.

    1. ``scipy.signal.welch`` of the heights with ``fs = 1/dx`` [sample/m], a Hann window,
       ``nperseg = N // WELCH_SEGMENTS``, 50 % overlap, constant detrend, density
       scaling: the one-sided displacement PSD ``Ĝ(n)`` [m³] (its integral over n is
       the variance).
    2. Keep ``n_min + 4/L_seg <= n <= n_max − 4/L_seg`` (``L_seg = nperseg·dx``; the
       band from the profile's meta, or the defaults), average ``Ĝ`` in 1/3-octave bands
       and fit by least squares ``log10 Ĝ_b = log10 Gq(n0) − w·log10(n_b/n0)`` at the
       bands' geometric centres ``n_b``.
    3. Classify the fitted Gq(n0) (:func:`classify`); also fit with ``w`` fixed at the
       meta's (ISO 8608 style) for reference.

    Parameters
    ----------
    profile_or_path : Profile or str or PathLike
        A profile, or a ``.bin`` file (read with :func:`read_hfield`).

    Returns
    -------
    dict
        ``gq_n0_m3`` [m³], ``w`` [-], ``class``, ``rms_m`` (of the samples) [m],
        ``gq_n0_fixed_w_m3``, ``class_fixed_w``, ``n0``, ``fit_n_min``/``fit_n_max``
        [cycle/m], ``n_bands``, ``segment_length_m``, ``fit_residual_log10`` (RMS of the
        fit's residuals in decades), ``meta_class`` (None without meta),
        ``rms_band_m`` (theoretical RMS of the meta class, None without meta).
    """
    prof = profile_or_path if isinstance(profile_or_path, Profile) else read_hfield(profile_or_path)
    d = RunwayParams()
    meta = prof.meta
    n0 = float(meta.get("n0", d.n0))
    w_ref = float(meta.get("w", d.waviness))
    n_min = float(meta.get("n_min", d.n_min))
    n_max = min(float(meta.get("n_max", d.n_max)), NYQUIST_FRACTION / prof.dx)
    nper = prof.n // WELCH_SEGMENTS
    if nper < 2 * FIT_EDGE_BINS:
        raise TerrainError(f"profile of {prof.n} samples is too short for a PSD fit")
    seg_len = nper * prof.dx
    f, g = signal.welch(prof.heights, fs=1.0 / prof.dx, window=WELCH_WINDOW, nperseg=nper,
                        noverlap=nper // 2, detrend="constant", scaling="density")
    lo, hi = n_min + FIT_EDGE_BINS / seg_len, n_max - FIT_EDGE_BINS / seg_len
    if not lo < hi:
        raise TerrainError(f"record of {prof.n * prof.dx:.4g} m resolves no part of the band "
                           f"{n_min}–{n_max} cycle/m")
    nb = max(1, round(FIT_BANDS_PER_OCTAVE * math.log2(hi / lo)))  # bands of about 1/3 octave
    edges = lo * (hi / lo) ** (np.arange(nb + 1) / nb)
    xs, ys = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (f >= a) & (f < b) if b < hi else (f >= a) & (f <= b)
        if np.any(sel):
            xs.append(math.log10(math.sqrt(a * b) / n0))
            ys.append(math.log10(max(float(np.mean(g[sel])), np.finfo(float).tiny)))
    if len(xs) < FIT_MIN_BANDS:
        raise TerrainError(f"only {len(xs)} frequency band(s) resolved; a fit needs {FIT_MIN_BANDS}")
    X, Y = np.array(xs), np.array(ys)
    A = np.column_stack([np.ones_like(X), -X])
    (c0, w_fit), *_ = np.linalg.lstsq(A, Y, rcond=None)
    resid = Y - A @ np.array([c0, w_fit])
    c0_fixed = float(np.mean(Y + w_ref * X))
    gq, gq_fixed = 10.0 ** float(c0), 10.0 ** c0_fixed
    meta_class = meta.get("class")
    band = None
    if meta_class in GQ_N0_CLASSES:
        band = band_rms(GQ_N0_CLASSES[meta_class].gq_n0_m3,
                        RunwayParams(n0=n0, waviness=w_ref, n_min=float(meta.get("n_min", d.n_min)),
                                     n_max=float(meta.get("n_max", d.n_max))))
    return {
        "gq_n0_m3": gq, "w": float(w_fit), "class": classify(gq), "rms_m": prof.rms(),
        "gq_n0_fixed_w_m3": gq_fixed, "class_fixed_w": classify(gq_fixed), "n0": n0,
        "fit_n_min": float(lo), "fit_n_max": float(hi), "n_bands": len(xs),
        "segment_length_m": float(seg_len), "fit_residual_log10": float(np.sqrt(np.mean(resid ** 2))),
        "meta_class": meta_class, "rms_band_m": band,
    }


def flat_profile(runway: RunwayParams) -> Profile:
    """The flat runway (heights 0) on the grid of ``runway``: ``x0 = start_x``, ``dx =
    resolution`` [m], ``round(length/resolution) + 1`` samples; meta class ``"flat"``.

    The ground of the static and linearisation checks (``crosscheck``) and the analytic
    model's default road.

    Parameters
    ----------
    runway : RunwayParams
        Its ``start_x``, ``length`` and ``resolution`` [m] set the grid.
    """
    n = int(round(runway.length / runway.resolution)) + 1
    return Profile(x0=runway.start_x, dx=runway.resolution, heights=np.zeros(n), meta={"class": "flat", "seed": 0})


# ---------------------------------------------------------------- MuJoCo placement
def hfield_placement(profile: Profile, half_width: float = HFIELD_HALF_WIDTH_M,
                     base: float = HFIELD_BASE_M) -> dict[str, Any]:
    """Heightfield ``size`` and geom ``pos`` that put the file's metres in the world.

    MuJoCo normalises the data to [0, 1] and draws ``z = pos_z + size[2]·data``;
    column ``j`` at ``x = pos_x − size[0] + j·2·size[0]/(ncol − 1)``. Hence::

        size = (rx, half_width, z_max − z_min, base),  rx = (ncol − 1)·dx/2
        pos  = (x0 + rx, 0, z_min)

    (``size[2] = HFIELD_FLAT_RANGE_M`` for a flat profile).

    Parameters
    ----------
    profile : Profile
        The runway profile.
    half_width : float
        ``size[1]`` [m]: rows at ``y = ±half_width``.
    base : float
        ``size[3]`` [m]: depth of the base box below ``z_min``.

    Returns
    -------
    dict
        ``size`` (4 floats, m), ``pos`` (3 floats, m), ``nrow``, ``ncol``.
    """
    h32 = profile.heights.astype(np.float32).astype(np.float64)
    zmin, zmax = float(h32.min()), float(h32.max())
    rx = (profile.n - 1) * profile.dx / 2
    rz = zmax - zmin if zmax > zmin else HFIELD_FLAT_RANGE_M
    return {"size": (rx, float(half_width), rz, float(base)), "pos": (profile.x0 + rx, 0.0, zmin),
            "nrow": HFIELD_NROW, "ncol": profile.n}


# ---------------------------------------------------------------- shipped runways
def _shipped_name(runway_class: str, seed: int) -> str:
    return f"runway_{runway_class}_seed{seed}"


def shipped_runway(runway_class: str) -> Path:
    """The shipped ``.bin`` of class ``"A"`` or ``"C"`` (seed ``RunwayParams().seed``).

    Parameters
    ----------
    runway_class : str
        ``"A"`` or ``"C"`` (:data:`SHIPPED_CLASSES`).

    Raises
    ------
    TerrainError
        Another class, or the file is missing from ``terrain/``.
    """
    _class(runway_class)
    if runway_class not in SHIPPED_CLASSES:
        raise TerrainError(f"no shipped runway of class {runway_class}; shipped: "
                           f"{', '.join(SHIPPED_CLASSES)} (synthesise others)")
    try:
        directory = terrain_dir()
    except FileNotFoundError as exc:
        raise TerrainError(str(exc)) from None
    path = directory / (_shipped_name(runway_class, RunwayParams().seed) + ".bin")
    if not path.is_file():
        raise TerrainError(f"{path}: shipped runway missing (python -m aeotts_mj.laws.terrain rebuilds it)")
    return path


def _matches(doc: Mapping[str, Any], runway_class: str, seed: int, p: RunwayParams) -> bool:
    return (doc["class"] == runway_class and doc["seed"] == seed
            and doc["generator_version"] == GENERATOR_VERSION
            and doc["n0"] == p.n0 and doc["w"] == p.waviness and doc["n_min"] == p.n_min
            and doc["n_max"] == p.n_max and doc["n_harmonics"] == p.n_harmonics
            and doc["length_m"] == p.length and doc["resolution_m"] == p.resolution
            and doc["start_x_m"] == p.start_x)


def load_runway(runway_class: str, seed: int, params: RunwayParams | None = None) -> Profile:
    """The runway for a run: the shipped file if it is exactly this runway, else synthesised.

    The shipped file is used when its sidecar's class, seed, generator version and every
    generation input (n0, w, n_min, n_max, n_harmonics, length, resolution, start_x)
    equal ``runway_class``, ``seed`` and ``params``; ``params.seed`` is not compared
    (``seed`` is the one used). Otherwise the profile is synthesised, so another seed
    gives another runway; both routes give identical profiles for the same inputs.

    Parameters
    ----------
    runway_class : str
        Roughness class, ``"A"`` … ``"H"``.
    seed : int
        Seed of the harmonics' phases, in [0, :data:`SEED_MAX`].
    params : RunwayParams, optional
        The other generation inputs; the defaults if omitted.

    Raises
    ------
    TerrainError
        Invalid inputs, or a shipped file that matches but is corrupt.
    """
    c = _class(runway_class).name
    s = _seed(seed)
    p = params if params is not None else RunwayParams()
    _check_params(p)
    if c in SHIPPED_CLASSES:
        try:
            path = shipped_runway(c)
        except TerrainError:
            path = None
        if path is not None and _matches(_read_sidecar(_paths(path)[1]), c, s, p):
            return read_hfield(path)
    return synthesize(c, s, p)


def build_shipped(directory: str | os.PathLike | None = None) -> list[tuple[Path, Path]]:
    """(Re)write the shipped runways: classes A and C, ``RunwayParams()`` defaults and seed.

    Parameters
    ----------
    directory : path, optional
        Where to write; ``resources.terrain_dir()`` if omitted.

    Returns
    -------
    list of (Path, Path)
        The ``.bin`` and ``.json`` written for each class.
    """
    d = Path(directory) if directory is not None else terrain_dir()
    p = RunwayParams()
    return [write_hfield(synthesize(c, p.seed, p), d / _shipped_name(c, p.seed)) for c in SHIPPED_CLASSES]


# ---------------------------------------------------------------- CLI back-ends
def cli_generate(runway_class: str, seed: int, length: float | None = None,
                 resolution: float | None = None, out: str | os.PathLike | None = None,
                 params: RunwayParams | None = None, force: bool = False) -> dict[str, Any]:
    """``aeotts terrain generate``: synthesise and write a runway; return its sidecar.

    Parameters
    ----------
    runway_class : str
        ``"A"`` … ``"H"``.
    seed : int
        In [0, 2**32 − 1].
    length, resolution : float, optional
        [m]; ``params``' values if None.
    out : path, optional
        ``NAME`` / ``NAME.bin``; default ``runway_{class}_seed{seed}`` in the current
        directory. Missing parent directories are created.
    params : RunwayParams, optional
        The other inputs (n0, w, band, harmonics, start_x); defaults if omitted.
    force : bool
        Replace an existing ``.bin`` or ``.json``; without it an existing one is a
        :class:`TerrainError` raised before anything is synthesised.

    Returns
    -------
    dict
        The sidecar plus ``bin_path`` and ``json_path`` (str).
    """
    p = params if params is not None else RunwayParams()
    changes = {}
    if length is not None:
        changes["length"] = _positive("length", length, "m")
    if resolution is not None:
        changes["resolution"] = _positive("resolution", resolution, "m")
    p = dataclasses.replace(p, **changes)
    target = Path(out) if out is not None else Path(_shipped_name(runway_class, _seed(seed)))
    bin_path, json_path = _paths(target)
    _class(runway_class)
    _check_params(p)
    if not force:
        for existing in (bin_path, json_path):
            if existing.exists():
                raise TerrainError(f"{existing} exists; pass --force to replace it")
    profile = synthesize(runway_class, seed, p)
    try:
        bin_path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TerrainError(f"{bin_path}: cannot create directory {bin_path.parent}: "
                           f"{exc.strerror or exc}") from None
    bp, jp = write_hfield(profile, target)
    doc = json.loads(jp.read_text(encoding="utf-8"))
    return doc | {"bin_path": str(bp), "json_path": str(jp)}


def cli_check(path: str | os.PathLike) -> dict[str, Any]:
    """``aeotts terrain check``: validate a file pair and fit its PSD.

    Parameters
    ----------
    path : str or PathLike
        ``NAME``, ``NAME.bin`` or ``NAME.json`` of the pair.

    Returns
    -------
    dict
        :func:`psd_check`'s keys plus ``bin_path``, ``json_path``, ``bytes``, ``nrow``,
        ``ncol``, ``start_x_m`` (the sidecar's name), ``x_end_m``, ``z_min_m``, ``z_max_m``, ``sha256``,
        ``sidecar_rms_m``, ``sidecar_rms_band_m`` and ``class_matches_sidecar``.
    """
    bin_path, json_path = _paths(path)
    profile = read_hfield(bin_path)
    doc = _read_sidecar(json_path)
    result = psd_check(profile)
    return result | {
        "bin_path": str(bin_path), "json_path": str(json_path), "bytes": bin_path.stat().st_size,
        "nrow": doc["nrow"], "ncol": doc["ncol"], "start_x_m": profile.x0, "x_end_m": profile.x_end,
        "z_min_m": doc["z_min_m"], "z_max_m": doc["z_max_m"], "sha256": doc["sha256"],
        "sidecar_rms_m": doc["rms_m"], "sidecar_rms_band_m": doc["rms_band_m"],
        "class_matches_sidecar": result["class"] == doc["class"],
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m aeotts_mj.laws.terrain [DIR]``: rebuild the shipped runways (in DIR).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``[DIR]``); ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        The exit status, 0.
    """
    args = sys.argv[1:] if argv is None else argv
    for bp, jp in build_shipped(args[0] if args else None):
        doc = json.loads(jp.read_text(encoding="utf-8"))
        print(f"{bp}  class {doc['class']}  rms {doc['rms_m'] * 1e3:.3f} mm "
              f"(band {doc['rms_band_m'] * 1e3:.3f} mm)  sha256 {doc['sha256']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
