"""The study's numbers do not hinge on last bits: another CPU's arithmetic differs in the
last bits (docs/stack.md, "Floating point across machines"), and neither the PI gains nor
the headline case may move by more than their stated tolerances when the inputs do.

The headline case (the paper's model, standard, opt-fuzzy, seed 1) is run with the tug
tyre's σ0 scaled by (1 + 1e-12), once with the shipped gains (the study's path: the
digest rounds the perturbation away) and once with gains re-tuned on the perturbed
inputs (a machine that tunes for itself), and compared with the unperturbed run.
"""

from __future__ import annotations

import dataclasses

import pytest

from aeotts_mj.control import controllers as control, tune
from aeotts_mj.core.presets import preset
from aeotts_mj.loop.simulation import Simulation

EPS = 1e-12
"""The relative perturbation of the inputs: a few thousand ulps, more than any CPU's
last-bit difference in one operation."""

HEADLINE_REL_TOL = 1e-4
"""Tolerance on the headline case's peak and RMS NLG force and braking distance
[relative]. Measured: below 1e-5 with either set of gains; the README rounds these
numbers to 0.1 kN and 0.01 m (0.3-1 % of them), so a tenth of that rounding would still
leave every printed digit in place."""


def _metrics(params, gains=None):
    factory = None if gains is None else (lambda name, p, period: control.make_controller(name, p, period, gains))
    return Simulation(params, "standard", "opt-fuzzy", 1, controller_factory=factory).run().metrics()


@pytest.mark.slow
def test_headline_case_is_insensitive_to_last_bits():
    base = preset("paper-model")
    pert = dataclasses.replace(base, tug_tire=dataclasses.replace(base.tug_tire, sigma0=base.tug_tire.sigma0 * (1 + EPS)))
    assert tune.inputs_digest(pert) == tune.inputs_digest(base)      # the study's path: the shipped gains
    retuned = tune.run_ziegler_nichols(pert)
    shipped = tune.gains_for(base)
    assert retuned["kp"] == pytest.approx(shipped["kp"], rel=tune.ZN_REPRODUCIBILITY)
    assert retuned["ki"] == pytest.approx(shipped["ki"], rel=tune.ZN_REPRODUCIBILITY)
    ref = _metrics(base)
    for m in (_metrics(pert), _metrics(pert, retuned)):
        for key in ("peak_nlg_force_N", "rms_nlg_force_N", "braking_distance_m"):
            assert m[key] == pytest.approx(ref[key], rel=HEADLINE_REL_TOL), key
