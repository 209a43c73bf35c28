"""The names of the MuJoCo model's elements that Python touches, listed once.

They are the element names of the MJCF files (``mjcf/``) and the column names of a
result (:mod:`aeotts_mj.core.result`). This module imports nothing (no MuJoCo), so the result
table and the analytic model can use the names without loading the MuJoCo engine;
:mod:`aeotts_mj.engines.model` resolves them to ids.
"""

from __future__ import annotations

__all__ = ["BODIES", "JOINTS", "TENDONS", "ACTUATORS", "SITES", "WHEELS"]

BODIES = ("tug", "tug_front_wheel", "tug_rear_wheel", "aircraft_frame", "aircraft", "nlg", "mlg", "main_wheel")
"""Bodies resolved by :func:`aeotts_mj.engines.model.build` (``AeottsModel.handles.body``)."""
JOINTS = ("tug_x", "tug_z", "tug_pitch", "tug_front_wheel_spin", "tug_rear_wheel_spin",
          "aircraft_x", "aircraft_z", "aircraft_pitch", "nlg_z", "mlg_z", "main_wheel_spin")
"""The model's joints, one degree of freedom each, in the order of the ``qpos_*`` result columns."""
TENDONS = ("nlg_strut", "mlg_strut")
"""The two strut tendons (the landing-gear shock absorbers)."""
ACTUATORS = ("tug_front_brake", "tug_rear_brake", "main_brake")
"""The three brake actuators."""
SITES = ("puhs_seat", "puhs_front_contact", "puhs_rear_contact", "puhs_base_contact",
         "nose_wheel_centre", "tug_front_wheel_centre", "tug_rear_wheel_centre", "main_wheel_centre",
         "tug_cg", "aircraft_cg")
"""Sites resolved by :func:`aeotts_mj.engines.model.build`. The MJCF files also carry ``tug_imu``
and ``aircraft_imu`` sites for viewers; the sensor model reads body states, not them."""
WHEELS = ("tug_front", "tug_rear", "main")
"""The three rolling wheels, in the order used by every per-wheel array."""
