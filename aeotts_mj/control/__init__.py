"""Layer 3, control: what runs on the tug's computer, and its public interface.

The versioned interface a user's controller or estimator is written against
(:mod:`.interface`), the UKF that estimates the towing force (:mod:`.estimator`), the
paper's fuzzy system (:mod:`.fuzzy`), the paper's three controllers (:mod:`.controllers`)
and the Ziegler–Nichols tuning of the PI gains with the shipped gains file
(:mod:`.tune`).

Imports only :mod:`aeotts_mj.core` and :mod:`aeotts_mj.laws`.
"""
