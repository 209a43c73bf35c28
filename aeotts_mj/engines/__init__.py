"""Layer 4, engines: the two independent models of the towing train's dynamics.

The MuJoCo engine is the MJCF model (:mod:`.model`), its plant of custom tyre, PUHS and
brake forces (:mod:`.plant`) and the one owner of MuJoCo's global callbacks
(:mod:`.callbacks`), stepped a control period at a time by :mod:`.mujoco_physics`. The
analytic engine (:mod:`.analytic`) writes the paper's equations of motion itself and
integrates them with scipy; it never imports MuJoCo, which is what makes the cross-check
between the two independent. Both implement :class:`.physics.Physics`, what the
control-period loop (:mod:`aeotts_mj.loop.period`) needs of an engine.

Imports :mod:`aeotts_mj.core`, :mod:`aeotts_mj.laws` and :mod:`aeotts_mj.control`; the
two engines do not import each other.
"""
