#!/usr/bin/env python3
"""Issue 18's friction-convergence target, measured in both engines: one command.

The target: after a friction change during braking, the peak-μ estimate is within 10 % of
the plant's peak μ within 0.3 s, in MuJoCo and in the analytic model. This runs
``aeotts crosscheck`` (opt-fuzzy, the paper preset, onboard sensing with the tyre-deflection
sensors) on the two conditions whose friction changes under the wheels, ``patch-wet`` and
``dry-to-wet``, over seeds 1-5, without and with the friction probe
(``control.friction_probe_share``), and prints per configuration, condition and engine how
many changes were tracked within 0.3 s and the slowest time (``mu_convergence_time_s``;
``None``: never within 10 % before the stop)::

    python tools/friction_convergence.py                 # the table of docs/sensing.md
    python tools/friction_convergence.py --share 0.5 --json

About 40 crosschecks, 1-2 minutes on two cores. The numbers are those of docs/sensing.md,
section "Friction: what the tug can and cannot learn".
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor

from aeotts_mj.apps.crosscheck import crosscheck
from aeotts_mj.apps.study import CONVERGENCE_TARGET_S, convergence_counts
from aeotts_mj.core.params import apply_overrides
from aeotts_mj.core.presets import preset

CONDITIONS = ("patch-wet", "dry-to-wet")
"""The conditions whose friction changes during the stop."""
SEEDS = (1, 2, 3, 4, 5)
"""Issue 18's seeds."""
ENGINES = ("mujoco", "analytic")


def one(args: tuple[str, int, float]) -> dict:
    """Crosscheck one case; its onboard convergence times per engine."""
    condition, seed, share = args
    p = apply_overrides(preset("paper"), {"sensing": {"model": "onboard", "axle_deflection": True},
                                         "control": {"friction_probe_share": share}},
                        origin="tools/friction_convergence.py")
    out = crosscheck(condition, "opt-fuzzy", seed, p)
    conv = out["onboard"]["mu_convergence_time_s"]
    return {"condition": condition, "seed": seed, "share": share,
            "times": {e: [c["time_s"] for c in conv[e]] for e in ENGINES}}


def summarise(rows: list[dict]) -> list[dict]:
    """Per (share, condition, engine): the study's :func:`~aeotts_mj.apps.study.convergence_counts`
    (changes, within :data:`~aeotts_mj.apps.study.CONVERGENCE_TARGET_S`, never, slowest)."""
    out = []
    for share in sorted({r["share"] for r in rows}):
        for c in CONDITIONS:
            for e in ENGINES:
                t = [x for r in rows if r["share"] == share and r["condition"] == c for x in r["times"][e]]
                out.append({"probe_share": share, "condition": c, "engine": e, **convergence_counts(t)})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--share", type=float, default=0.7, help="probe share of the probed runs (default 0.7)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    a = ap.parse_args(argv)
    if not 0.0 < a.share <= 1.0:
        print(f"friction_convergence: --share must be in (0, 1], got {a.share}", file=sys.stderr)
        return 2
    tasks = [(c, s, sh) for sh in (0.0, a.share) for c in CONDITIONS for s in SEEDS]
    with ProcessPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        rows = list(pool.map(one, tasks))
    summary = summarise(rows)
    if a.json:
        print(json.dumps({"target_s": CONVERGENCE_TARGET_S, "summary": summary, "cases": rows}, indent=2))
        return 0
    print(f"| probe share | condition | engine | changes within {CONVERGENCE_TARGET_S:g} s | never | slowest [s] |")
    print("|---|---|---|---|---|---|")
    for r in summary:
        slow = "-" if r["slowest_s"] is None else f"{r['slowest_s']:.2f}"
        print(f"| {r['probe_share']:g} | {r['condition']} | {r['engine']} | {r['within_target']} of "
              f"{r['changes']} | {r['never']} | {slow} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
