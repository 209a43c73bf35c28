"""Endurance: a 300 s constant-speed tow over a class C runway with the controller active."""

from __future__ import annotations

import resource

import numpy as np
import pytest

from aeotts_mj.core import params as P
from aeotts_mj.loop import simulation as sim

TOW_TIME = 300.0  # s (issue 8)


@pytest.mark.slow
def test_300_s_tow_on_class_c_is_stable(paper):
    p = P.apply_overrides(paper, {
        # 300 s at 40 km/h is 3.3 km: a runway long enough for the whole train
        "runway": {"length": 3500.0},
        # the pilot never brakes: a constant-speed tow
        "sim": {"brake_onset": 2 * TOW_TIME, "max_duration": TOW_TIME},
    })
    s = sim.Simulation(p, "class-c", "opt-fuzzy", seed=1)
    s.run(duration=1.0)  # warm: imports, caches and the first allocations are not growth
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    s = sim.Simulation(p, "class-c", "opt-fuzzy", seed=1)
    r = s.run(duration=TOW_TIME)
    c = r.columns
    assert not r.partial
    assert c["time_s"][-1] == pytest.approx(TOW_TIME, abs=0.02)
    # no drift of the nose wheel out of the clamp: tug and aircraft keep their spacing
    gap = c["qpos_aircraft_x"] - c["qpos_tug_x"]
    assert np.max(np.abs(gap - gap[0])) < 0.05  # m: 5 cm against a 0.34 m tyre in the clamp
    # the clamp holds the wheel: the PUHS carries the nose load on average
    assert np.mean(c["fgf_N"]) == pytest.approx(s.am.statics.puhs, rel=0.05)
    # no estimator divergence: speed estimate within 0.2 m/s of the truth all the way
    assert np.max(np.abs(c["aircraft_speed_est_mps"] - c["aircraft_speed_mps"])) < 0.2
    assert np.all(np.isfinite(c["ft_est_N"]))
    # bounded memory: the result's columns are preallocated (~100 columns × 30,000 rows ×
    # 8 bytes = 24 MB, held twice while the result is cut to length); anything beyond
    # that and a second model would be a leak that grows with the run
    n = len(r)
    columns_bytes = len(c) * n * 8
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert (rss1 - rss0) * 1024 < 2 * columns_bytes + 100e6  # ru_maxrss is in kB on Linux
