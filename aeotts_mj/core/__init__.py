"""Layer 1, core: what every other layer stands on, with no physics and no MuJoCo.

Parameters (:mod:`.params`, frozen dataclasses with unit, source and bounds), the named
presets and parameter files (:mod:`.presets`), the exception hierarchy (:mod:`.errors`),
the MJCF names Python touches (:mod:`.names`), a run's table of columns and its metrics
(:mod:`.result`) with the NLG load assessment they include (:mod:`.assessment`), and
where the shipped data files are plus the one atomic file writer (:mod:`.resources`).

Imports only the standard library, numpy, scipy and rainflow.
"""
