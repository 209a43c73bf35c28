"""The paper's Figures 8-10 as PNG (matplotlib, headless Agg backend)."""

from __future__ import annotations

from pathlib import Path

from aeotts_mj.core.params import PAPER_CONDITIONS

__all__ = [
    "METHOD_STYLE", "USER_COLORS", "USER_STYLE", "DPI", "fig8", "fig9", "fig10",
]

METHOD_STYLE = {"avg-pi": ("average distribution, PI", "tab:blue"),
                "avg-fuzzy": ("average distribution, fuzzy PID", "tab:orange"),
                "opt-fuzzy": ("optimized distribution, fuzzy PID", "tab:green"),
                "none": ("tug not braking", "0.6")}
"""Legend label and line colour of each of the paper's methods (and ``none``)."""
USER_COLORS = ("tab:purple", "tab:red", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
"""Line colours of the user controllers in Figures 9 and 10 (``aeotts reproduce --controller``),
in the order of their names: none of the paper's methods' colours."""
USER_STYLE = "--"
"""Line style of the user controllers (dashed, to tell them from the paper's three)."""
DPI = 130
"""Resolution of the PNG files [dots per inch]."""


def _pyplot():
    """matplotlib's pyplot on the headless Agg backend, imported on first use (0.8 s: the
    study imports this module whether or not it draws)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _t(case):
    c = case.columns
    return c["time_s"] - case.metrics["onset_s"]


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=DPI)
    _pyplot().close(fig)
    tmp.replace(path)


def fig8(results, path: Path, condition: str = "standard", method: str = "opt-fuzzy") -> None:
    """Figure 8: tug wheel slips, NLG force, speed and distance, estimated vs true.

    Parameters
    ----------
    results : dict
        The study's cases by ``(condition, controller)`` (:class:`~aeotts_mj.apps.study.CaseResult`).
    path : Path
        The PNG file, written atomically.
    condition : str
        The condition of the case drawn.
    method : str
        The controller of the case drawn (a key of :data:`METHOD_STYLE`).
    """
    r = results[(condition, method)]
    c, t = r.columns, _t(r)
    fig, ax = _pyplot().subplots(2, 2, figsize=(11, 7))
    a = ax[0, 0]
    a.plot(t, c["tug_front_slip"], label="front wheel", color="tab:blue")
    a.plot(t, c["tug_rear_slip"], label="rear wheel", color="tab:red")
    a.plot(t, c["tug_front_slip_target"], "--", color="tab:blue", lw=0.8, label="front target")
    a.plot(t, c["tug_rear_slip_target"], "--", color="tab:red", lw=0.8, label="rear target")
    a.set(title="(a) tug slip ratio", xlabel="time after brake onset [s]", ylabel="slip ratio [-]")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(t, c["ft_N"] / 1e4, label="true", color="k")
    a.plot(t, c["ft_est_N"] / 1e4, "--", label="estimated (UKF)", color="tab:orange")
    a.set(title="(b) towing force on the NLG", xlabel="time after brake onset [s]", ylabel="Ft [1e4 N]")
    a.legend(fontsize=8)
    a = ax[1, 0]
    a.plot(t, c["aircraft_speed_mps"] * 3.6, label="aircraft, true", color="k")
    a.plot(t, c["aircraft_speed_est_mps"] * 3.6, "--", label="aircraft, estimated", color="tab:orange")
    a.plot(t, c["tug_speed_mps"] * 3.6, label="tug, true", color="tab:blue", lw=0.8)
    a.set(title="(c) speed", xlabel="time after brake onset [s]", ylabel="speed [km/h]")
    a.legend(fontsize=8)
    a = ax[1, 1]
    x0 = c["aircraft_x_m"][t >= 0][0]
    a.plot(t, c["aircraft_x_m"] - x0, label="true", color="k")
    a.plot(t, c["aircraft_x_est_m"] - x0, "--", label="estimated", color="tab:orange")
    a.set(title="(d) aircraft displacement", xlabel="time after brake onset [s]", ylabel="distance [m]")
    a.legend(fontsize=8)
    for a in ax.flat:
        a.set_xlim(left=-0.2)
        a.grid(alpha=0.3)
    fig.suptitle(f"Follow-up braking, {condition} condition, {METHOD_STYLE[method][0]}")
    _save(fig, path)


def _per_condition(results, path: Path, column: str, ylabel: str, title: str, relative: bool, scale: float):
    missing = [(c, k) for c in PAPER_CONDITIONS for k in ("avg-pi", "avg-fuzzy", "opt-fuzzy") if (c, k) not in results]
    if missing:
        raise KeyError(f"figure {path.name}: no result for {missing}")
    users = sorted({k for _, k in results if k not in METHOD_STYLE})
    fig, ax = _pyplot().subplots(1, 3, figsize=(14, 4.2), sharey=not relative)
    for a, cond, letter in zip(ax, PAPER_CONDITIONS, "abc"):
        for k in ("avg-pi", "avg-fuzzy", "opt-fuzzy") + tuple(users):
            r = results.get((cond, k))
            if r is None or column not in r.columns or not len(r.columns[column]):
                continue     # a user's controller whose case could not start
            t, y = _t(r), r.columns[column]
            if relative:
                y = y - y[t >= 0][0]
            if k in METHOD_STYLE:
                label, color = METHOD_STYLE[k]
                a.plot(t, y / scale, label=label, color=color)
            else:
                failed = " (failed)" if r.metrics.get("partial") else ""
                a.plot(t, y / scale, USER_STYLE, label=f"{k}{failed}",
                       color=USER_COLORS[users.index(k) % len(USER_COLORS)])
        a.set(title=f"({letter}) {cond}", xlabel="time after brake onset [s]", ylabel=ylabel)
        a.set_xlim(left=-0.2)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle(title)
    _save(fig, path)


def fig9(results, path: Path) -> None:
    """Figure 9: NLG towing force of the three methods (and of any other controller in
    ``results``, a user's, dashed), one panel per condition.

    Parameters
    ----------
    results : dict
        The study's cases by ``(condition, controller)``; every condition's three methods
        must be there (else :class:`KeyError`).
    path : Path
        The PNG file, written atomically.
    """
    _per_condition(results, path, "ft_N", "Ft [1e4 N]", "Towing force on the NLG", False, 1e4)


def fig10(results, path: Path) -> None:
    """Figure 10: braking distance of the three methods (and of any other controller in
    ``results``, a user's, dashed), one panel per condition.

    Parameters
    ----------
    results : dict
        The study's cases by ``(condition, controller)``; every condition's three methods
        must be there (else :class:`KeyError`).
    path : Path
        The PNG file, written atomically.
    """
    _per_condition(results, path, "aircraft_x_m", "distance [m]", "Aircraft braking distance", True, 1.0)
