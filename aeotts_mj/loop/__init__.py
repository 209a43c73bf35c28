"""Layer 5, loop: one braking run, a control period of N physics substeps at a time.

:mod:`.simulation` senses, estimates, controls and actuates once per control period and
records one row of every signal, until the aircraft stops.

Imports the layers below (core, laws, control, engines).
"""
