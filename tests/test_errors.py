"""The exception hierarchy (aeotts_mj.core.errors): every exception the package raises on purpose
is an AeottsError of exactly one kind, a user's mistake (exit 2) or a failed run (exit 3),
and keeps the standard base it always had, so ``except ValueError`` / ``except RuntimeError``
in user code still catches it. The expected kinds are the command contract of docs/cli.md,
written out here by hand, not read from the code."""

from __future__ import annotations

import importlib

import pytest

from aeotts_mj.core.errors import AeottsError, SimulationError, UserError

EXPECTED = {
    # module.class: (kind, standard base)
    "core.params.ParamError": (UserError, ValueError),
    "laws.terrain.TerrainError": (UserError, ValueError),
    "engines.model.ModelError": (UserError, RuntimeError),
    "engines.plant.NoEquilibrium": (UserError, RuntimeError),
    "apps.study.StudyError": (UserError, ValueError),
    "apps.sweep.SweepError": (UserError, ValueError),
    "apps.record.RecordingError": (UserError, ValueError),
    "apps.batch.ClaimError": (UserError, ValueError),
    "core.assessment.AssessmentError": (UserError, ValueError),
    "cli.UserError": (UserError, Exception),
    "core.errors.SimulationFailed": (SimulationError, RuntimeError),
    "engines.plant.OffRunway": (UserError, RuntimeError),         # off the runway at the start: bad input
    "engines.callbacks.CallbackConflict": (SimulationError, RuntimeError),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_exception_kind_and_standard_base(name):
    mod, cls = name.rsplit(".", 1)
    exc = getattr(importlib.import_module(f"aeotts_mj.{mod}"), cls)
    kind, std = EXPECTED[name]
    assert issubclass(exc, AeottsError) and issubclass(exc, kind) and issubclass(exc, std)
    other = SimulationError if kind is UserError else UserError
    assert not issubclass(exc, other)


def test_cli_tells_user_errors_by_their_base():
    from aeotts_mj import cli
    from aeotts_mj.core.params import ParamError
    from aeotts_mj.loop.simulation import SimulationFailed
    assert cli._is_user_error(ParamError("x")) and cli._is_user_error(FileNotFoundError("f"))
    assert not cli._is_user_error(SimulationFailed("diverged", 1.0))
    assert not cli._is_user_error(RuntimeError("a bug"))


def test_one_failure_exception_for_both_engines():
    # Both engines' runs fail with the one core.errors.SimulationFailed (exit 3 on the command
    # line): the MuJoCo run's module exports that very class, the analytic engine's former
    # AnalyticError is gone, and the message carries the simulated time to 0.1 ms.
    from aeotts_mj.core.errors import SimulationFailed
    from aeotts_mj.engines import analytic as engine
    from aeotts_mj.loop import simulation
    assert simulation.SimulationFailed is SimulationFailed
    assert not hasattr(engine, "AnalyticError")
    exc = SimulationFailed("diverged", 1.25, None)
    assert exc.time_s == 1.25 and exc.result is None
    assert str(exc) == "simulation failed at t = 1.2500 s: diverged"
