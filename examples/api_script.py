"""The Python API as a researcher uses it: build a case, run it, read the metrics, plot a signal.

::

    python examples/api_script.py --duration 3 --png nlg_force.png

Runs the paper's opt-fuzzy controller and the example controller of
examples/pid_controller.py on the standard case (dry, class A runway, seed 1), prints
their peak and RMS NLG force, and plots the NLG force of both against time.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from aeotts_mj.control.interface import load_controller
from aeotts_mj.core.presets import preset
from aeotts_mj.loop.simulation import Simulation

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="simulated time cap [s] (default: until stop)")
    ap.add_argument("--png", default="nlg_force.png", help="the plot (default: nlg_force.png)")
    args = ap.parse_args()

    params = preset("paper")                                   # the paper's parameter set
    user = load_controller(f"{HERE / 'pid_controller.py'}:TowingForcePID")
    results = {}
    for controller in ("opt-fuzzy", user):                     # a built-in name or a controller class
        sim = Simulation(params, condition="standard", controller=controller, seed=1)
        result = sim.run(args.duration)
        m = result.metrics()
        print(f"{result.controller:18s} peak NLG force {m['peak_nlg_force_N'] / 1e3:6.2f} kN, "
              f"RMS {m['rms_nlg_force_N'] / 1e3:6.2f} kN, stopped: {m['stopped']}")
        results[result.controller] = result

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, result in results.items():
        ax.plot(result.columns["time_s"], result.columns["ft_N"] / 1e3, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("NLG towing force Ft [kN]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
