"""Layer 5, loop: one braking run, a control period of N physics substeps at a time.

:mod:`.period` senses, estimates, controls and actuates once per control period and
records one row of every signal, until the aircraft stops, for either engine
(``engines.physics.Physics``); :mod:`.simulation` (``Simulation``, the MuJoCo engine) and
:mod:`.analytic` (``simulate``, the analytic engine, MuJoCo-free) build a case and run it.

Imports the layers below (core, laws, control, engines).
"""
