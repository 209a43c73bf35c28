"""Layer 2, laws: the pure physical laws, functions of numbers with no simulator state.

The tyre's LuGre/Stribeck law and its inverse (:mod:`.tire`), the PUHS clamp contact
(:mod:`.puhs`), the hydraulic brakes and the aircraft's anti-skid (:mod:`.brakes`), the
runway's ISO 8608 profiles and heightfield files (:mod:`.terrain`), the sensors' noise
and delay (:mod:`.sensors`) and the towing train's statics (:mod:`.statics`).

Imports only :mod:`aeotts_mj.core`.
"""
