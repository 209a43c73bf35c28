"""Layer 6, apps: the jobs a user runs, built from braking runs.

The paper's study (:mod:`.study`), parameter sweeps (:mod:`.sweep`), the MuJoCo/analytic
cross-check (:mod:`.crosscheck`), the benchmark (:mod:`.bench`), the model summary
(:mod:`.info`), Rerun recordings (:mod:`.record`, the one owner of every ``rr.`` call),
figures (:mod:`.figures`), the 737-800 comparison (:mod:`.comparison`) and the claims and
signals of multi-process batches (:mod:`.batch`).

Imports every layer below; :mod:`aeotts_mj.cli` is the only thing above it.
"""
