r"""NLG load assessment of one run: the towing force against 14 CFR 25.509 and an operator
limit, and its rainflow load spectrum (ASTM E1049-85).

Limit design tow load
---------------------
14 CFR 25.509 *Towing loads*, paragraph (a)(3) (the brief cited "(a)(1)(i)"; in the current
text (a)(1) is the 1.0 vertical load factor and (a)(2) the static struts and tyres, and the
weight bands are (a)(3)(i)-(iii)): "With W_T as the design ramp weight, the towing load,
F_TOW, is

(i)   0.3 W_T for W_T less than 30,000 pounds;
(ii)  (6 W_T + 450,000)/70 for W_T between 30,000 and 100,000 pounds; and
(iii) 0.15 W_T for W_T over 100,000 pounds."

(Some transcriptions print the divisor of (ii) as 7; the printed CFR has 70, and only 70 is
continuous with (i) and (iii): 9,000 lb at 30,000 lb and 15,000 lb at 100,000 lb.)
Paragraph (d) applies 1.0·F_TOW forward and aft at the auxiliary (nose) gear swivelled
forward or aft, so the longitudinal NLG load of a towbarless tow is compared with
F_TOW itself: ``nlg_limit_ratio = max|Ft| / F_TOW``.

Units. The regulation's W_T and F_TOW are in pounds (force). A weight W [N] is converted
with the exact international pound-force, 1 lbf = 0.45359237 kg × 9.80665 m/s² =
4.4482216152605 N: W_T = W / 4.4482216152605, and F_TOW [N] = F_TOW[lbf] × 4.4482216152605.
Bands (i) and (iii) are proportional and so independent of the unit; only the constant
450,000 lb of band (ii) needs it. The simulator's weights are m·g with g = 9.81 m/s²
(params.G); the caller passes the weight in newtons as it computes it.

W_T should be the design ramp weight; for a simulated run the assessment uses the weight of
the aircraft being towed (the caller's choice, documented where it is wired), which is
conservative when the aircraft is lighter than its design ramp weight (a smaller F_TOW).

Load spectrum
-------------
Rainflow counting per ASTM E1049-85 §5.4.4 with the ``rainflow`` package (PyPI
``rainflow``, an implementation of the standard's three-point algorithm that counts the
residue as half cycles): ``load_spectrum(ft)`` returns ``(range_N, mean_N, count)`` rows, count 0.5 for
a half cycle and 1.0 for a full cycle, identical (range, mean) pairs merged. Ranges below
``min_range_N`` (a gate against numerical ripple) can be dropped; ``bin_N`` rounds ranges
up and means to the nearest multiple of the bin for a compact table.
"""

from __future__ import annotations

import io
import math
from typing import Any, Iterable, Sequence

import numpy as np
import rainflow

from aeotts_mj.core.errors import UserError

__all__ = [
    "LBF_N", "BAND_LOW_LB", "BAND_HIGH_LB", "BANDS", "AssessmentError", "f_tow_lb", "f_tow_N",
    "assess", "load_spectrum", "spectrum_csv_text", "spectrum_columns",
]

LBF_N = 0.45359237 * 9.80665
"""One international pound-force [N] (exact: avoirdupois pound × standard gravity)."""

BAND_LOW_LB = 30_000.0
"""Upper end of band (i) of §25.509(a)(3) [lb]."""
BAND_HIGH_LB = 100_000.0
"""Upper end of band (ii) of §25.509(a)(3) [lb]."""

BANDS = {
    "i": "14 CFR 25.509(a)(3)(i): F_TOW = 0.3·W_T, W_T < 30,000 lb",
    "ii": "14 CFR 25.509(a)(3)(ii): F_TOW = (6·W_T + 450,000)/70, 30,000 <= W_T <= 100,000 lb",
    "iii": "14 CFR 25.509(a)(3)(iii): F_TOW = 0.15·W_T, W_T > 100,000 lb",
}


class AssessmentError(UserError, ValueError):
    """Invalid input to the assessment (a weight that is not a positive finite number)."""


# ----------------------------------------------------------------- F_TOW
def f_tow_lb(w_t_lb: float) -> tuple[float, str]:
    r"""Limit design tow load F_TOW [lbf] of §25.509(a)(3) for a design ramp weight W_T [lb].

    .. math::
        F_{TOW} = \begin{cases} 0.3\,W_T & W_T < 30\,000 \\
                  (6\,W_T + 450\,000)/70 & 30\,000 \le W_T \le 100\,000 \\
                  0.15\,W_T & W_T > 100\,000 \end{cases}

    The regulation says "between 30,000 and 100,000 pounds" for (ii); the bands meet
    continuously there, so the end points belong to (ii) without changing any value.

    Parameters
    ----------
    w_t_lb : float
        Design ramp weight W_T [lb]; positive and finite, else :class:`AssessmentError`.

    Returns
    -------
    tuple of (float, str)
        ``(F_TOW, band)``: the limit tow load [lbf] and the band ``"i"``, ``"ii"`` or ``"iii"``.
    """
    w = float(w_t_lb)
    if not math.isfinite(w) or w <= 0:
        raise AssessmentError(f"aircraft weight must be a positive finite number, got {w_t_lb!r}")
    if w < BAND_LOW_LB:
        return 0.3 * w, "i"
    if w <= BAND_HIGH_LB:
        return (6.0 * w + 450_000.0) / 70.0, "ii"
    return 0.15 * w, "iii"


def f_tow_N(weight_N: float) -> tuple[float, str]:
    """F_TOW [N] and its band for an aircraft weight [N] (through lbf, see the module doc).

    Parameters
    ----------
    weight_N : float
        Aircraft weight W_T [N]; positive and finite, else :class:`AssessmentError`.

    Returns
    -------
    tuple of (float, str)
        ``(F_TOW, band)``: the limit tow load [N] and the band ``"i"``, ``"ii"`` or ``"iii"``.
    """
    w = float(weight_N)
    if not math.isfinite(w) or w <= 0:
        raise AssessmentError(f"aircraft weight must be a positive finite number of newtons, got {weight_N!r}")
    f_lb, band = f_tow_lb(w / LBF_N)
    return f_lb * LBF_N, band


# ------------------------------------------------------------- assessment
def assess(t: Sequence[float] | np.ndarray, ft: Sequence[float] | np.ndarray, aircraft_weight_N: float,
           operator_limit_N: float | None = None) -> dict[str, Any]:
    """The NLG load assessment of the towing force ``ft`` [N] sampled at times ``t`` [s].

    Pass the same samples as the run's ``peak_nlg_force_N`` (brake onset to stop), so that
    ``nlg_limit_ratio == peak_nlg_force_N / f_tow_N`` exactly. Non-finite samples (a partial
    run) are ignored.

    Parameters
    ----------
    t : array_like
        Sample times [s].
    ft : array_like
        Towing force on the NLG [N], positive in tension (the tug pulls); the shape of ``t``.
    aircraft_weight_N : float
        The weight W_T the limit is computed for [N].
    operator_limit_N : float, optional
        An operator's (or tug maker's) limit on |Ft| [N]; 0 or None means none.

    Returns
    -------
    dict
        ``f_tow_N``, ``f_tow_lbf``, ``f_tow_band`` (the regulation's paragraph),
        ``aircraft_weight_N``, ``aircraft_weight_lb``, ``nlg_peak_abs_N`` (max |Ft|),
        ``nlg_peak_time_s``, ``nlg_peak_tension_N`` (max Ft, >= 0), ``nlg_peak_compression_N``
        (max −Ft, >= 0), ``nlg_limit_ratio`` (max|Ft| / F_TOW), ``within_f_tow``;
        with an operator limit also ``operator_limit_N``, ``operator_limit_ratio``,
        ``within_operator_limit``; and the spectrum's ``nlg_cycle_count`` (full-cycle
        equivalents) and ``nlg_max_cycle_range_N``.
    """
    f_tow, band = f_tow_N(aircraft_weight_N)
    t_arr = np.asarray(t, dtype=float)
    f_arr = np.asarray(ft, dtype=float)
    if t_arr.shape != f_arr.shape:
        raise AssessmentError(f"t and ft must have the same shape, got {t_arr.shape} and {f_arr.shape}")
    ok = np.isfinite(f_arr) & np.isfinite(t_arr)
    t_arr, f_arr = t_arr[ok], f_arr[ok]
    out: dict[str, Any] = {
        "aircraft_weight_N": float(aircraft_weight_N),
        "aircraft_weight_lb": float(aircraft_weight_N) / LBF_N,
        "f_tow_N": f_tow, "f_tow_lbf": f_tow / LBF_N, "f_tow_band": BANDS[band],
    }
    if f_arr.size:
        i = int(np.argmax(np.abs(f_arr)))
        peak = float(abs(f_arr[i]))
        out.update(nlg_peak_abs_N=peak, nlg_peak_time_s=float(t_arr[i]),
                   nlg_peak_tension_N=float(max(np.max(f_arr), 0.0)),
                   nlg_peak_compression_N=float(max(-np.min(f_arr), 0.0)),
                   nlg_limit_ratio=peak / f_tow, within_f_tow=bool(peak <= f_tow))
    else:
        peak = math.nan
        out.update(nlg_peak_abs_N=math.nan, nlg_peak_time_s=math.nan, nlg_peak_tension_N=math.nan,
                   nlg_peak_compression_N=math.nan, nlg_limit_ratio=math.nan, within_f_tow=False)
    if operator_limit_N:
        lim = float(operator_limit_N)
        if not math.isfinite(lim) or lim < 0:
            raise AssessmentError(f"operator limit must be a non-negative number of newtons, got {operator_limit_N!r}")
        out.update(operator_limit_N=lim, operator_limit_ratio=peak / lim,
                   within_operator_limit=bool(peak <= lim))
    spec = load_spectrum(f_arr)
    out["nlg_cycle_count"] = float(sum(c for _, _, c in spec))
    out["nlg_max_cycle_range_N"] = float(max((r for r, _, _ in spec), default=0.0))
    return out


# -------------------------------------------------------------- spectrum
def load_spectrum(ft: Sequence[float] | np.ndarray, min_range_N: float = 0.0,
                  bin_N: float | None = None) -> list[tuple[float, float, float]]:
    """Rainflow load spectrum (ASTM E1049-85) of the force history ``ft`` [N].

    Non-finite samples are dropped first.

    Parameters
    ----------
    ft : array_like
        Force history [N] (a history of fewer than two finite samples has no cycles).
    min_range_N : float
        Cycles of a smaller range [N] are left out (zero ranges always are).
    bin_N : float, optional
        Bin width [N]: each range is rounded up to a multiple of it (conservative) and each
        mean to the nearest multiple. None leaves the values as counted.

    Returns
    -------
    list of tuple
        ``[(range_N, mean_N, count), ...]`` sorted by decreasing range, then mean;
        ``count`` is 0.5 per half cycle and 1.0 per full cycle, summed over identical
        (range, mean) pairs.
    """
    x = np.asarray(ft, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return []
    if bin_N is not None and not (math.isfinite(bin_N) and bin_N > 0):
        raise AssessmentError(f"bin_N must be a positive number of newtons, got {bin_N!r}")
    acc: dict[tuple[float, float], float] = {}
    for rng, mean, count, _i0, _i1 in rainflow.extract_cycles(x):
        if rng < min_range_N or rng <= 0.0:
            continue
        if bin_N is not None:
            rng = math.ceil(rng / bin_N - 1e-9) * bin_N
            mean = round(mean / bin_N) * bin_N
        key = (float(rng), float(mean))
        acc[key] = acc.get(key, 0.0) + float(count)
    return sorted(((r, m, c) for (r, m), c in acc.items()), key=lambda row: (-row[0], row[1]))


def spectrum_csv_text(spectrum: Iterable[tuple[float, float, float]]) -> str:
    """The spectrum as CSV text with the header ``range_N,mean_N,count``.

    Parameters
    ----------
    spectrum : iterable of tuple
        ``(range_N, mean_N, count)`` rows, as :func:`load_spectrum` returns them.
    """
    buf = io.StringIO()
    buf.write("range_N,mean_N,count\n")
    for r, m, c in spectrum:
        buf.write(f"{float(r)!r},{float(m)!r},{float(c)!r}\n")
    return buf.getvalue()


def spectrum_columns(spectrum: Iterable[tuple[float, float, float]]) -> dict[str, np.ndarray]:
    """The spectrum as three arrays (for a recording or a columnar file).

    Parameters
    ----------
    spectrum : iterable of tuple
        ``(range_N, mean_N, count)`` rows, as :func:`load_spectrum` returns them.

    Returns
    -------
    dict of str to numpy.ndarray
        ``range_N`` [N], ``mean_N`` [N] and ``count`` [cycles], one entry per row.
    """
    rows = list(spectrum)
    return {"range_N": np.array([r for r, _, _ in rows], dtype=float),
            "mean_N": np.array([m for _, m, _ in rows], dtype=float),
            "count": np.array([c for _, _, c in rows], dtype=float)}
