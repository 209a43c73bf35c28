"""The package's exception hierarchy: one base, a user's mistake or a failed run.

Every exception the package raises on purpose derives from :class:`AeottsError`, through
one of two kinds that the command line maps to its exit codes (docs/cli.md):

* :class:`UserError`: bad input (an unknown name, an invalid value, a missing or corrupt
  file, an output that exists): one line on standard error, exit 2;
* :class:`SimulationError`: a run that started failed (the integration diverged, a wheel
  left the runway): exit 3 where the command keeps the partial output.

The concrete classes (``params.ParamError``, :class:`SimulationFailed`, ...) keep their
names and, as a second base, the standard exception they always had (``ValueError`` or
``RuntimeError``), so that ``except ValueError`` in user code still catches them. This
module imports nothing of the package: every layer may import it.
"""

from __future__ import annotations

__all__ = ["AeottsError", "UserError", "SimulationError", "SimulationFailed"]


class AeottsError(Exception):
    """The base of every exception aeotts-mj raises on purpose."""


class UserError(AeottsError):
    """A mistake of the user's (bad input, an existing output): one line, exit 2."""


class SimulationError(AeottsError):
    """A simulation failed after it started: exit 3, the partial output marked partial."""


class SimulationFailed(SimulationError, RuntimeError):
    """A braking run failed, in either engine (it diverged, left the runway, or its
    controller raised or returned an invalid command).

    Parameters
    ----------
    message : str
        What failed.
    time_s : float
        The simulated time reached [s].
    result : result.Result, optional
        The partial result (``partial`` true, ``failure`` the message): the rows up to the
        last complete control period.
    """

    def __init__(self, message: str, time_s: float, result=None):
        super().__init__(f"simulation failed at t = {time_s:.4f} s: {message}")
        self.time_s = time_s
        self.result = result
