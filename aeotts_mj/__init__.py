"""aeotts-mj: a MuJoCo simulator of an aircraft engine-off taxi towing system (AEOTTS).

A towbarless tug tows a Boeing 737-800 by its nose wheel at 40 km/h; when the pilot
brakes, the tug brakes with it ("follow-up braking") so that the towing force on the
nose landing gear stays near zero. See README.md for the layout.

The package is six layers, bottom up: :mod:`aeotts_mj.core` (parameters, errors,
results), :mod:`aeotts_mj.laws` (the force laws), :mod:`aeotts_mj.control` (what runs on
the tug: the public controller interface, the estimator, the controllers),
:mod:`aeotts_mj.engines` (MuJoCo and the analytic model), :mod:`aeotts_mj.loop` (one
braking run) and :mod:`aeotts_mj.apps` (study, sweep, cross-check, ...), with
:mod:`aeotts_mj.cli` on top. Each imports only the layers below it
(``tests/test_layers.py``).

The public controller and estimator interface (:mod:`aeotts_mj.control.interface`) is
re-exported here, so that a user's controller file needs one import::

    from aeotts_mj import Command, Controller, Measurements
"""

__version__ = "0.1.0"

from aeotts_mj.control.interface import (INTERFACE_VERSION, Command, Controller, Estimate,  # noqa: E402
                                         Estimator, Measurements, Oracle)

__all__ = ["__version__", "INTERFACE_VERSION", "Command", "Controller", "Estimate", "Estimator",
           "Measurements", "Oracle"]
