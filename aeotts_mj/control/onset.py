"""The pilot's brake onset as a tug without a data link detects it.

Under the ``onboard`` sensing model (docs/sensing.md) the tug is not told when the pilot
brakes. It sees the aircraft's braking force through its own estimator: the aircraft's
main tyre force F̂3 (the UKF's, from the clamp accelerometer's ẍ2 and the estimated
towing force, ``Estimate.F3``) rises from its rolling value when the brakes bite. The
detector declares the onset at the first control period of ``hold`` consecutive periods
with

    F̂3 > F_detect

``F_detect`` must lie above the estimate's noise in free rolling (m2·σ_a plus the towing
force's error, about 1 kN for the default sensors) and well below the braking forces
(tens of kN within 0.1 s of the onset): ``ControlParams.onset_detect_force``. The detection
lags the true onset by the time the force takes to reach it, which is part of what the
onboard tug costs against the oracle's known onset.
"""

from __future__ import annotations

import math

__all__ = ["OnsetDetector"]


class OnsetDetector:
    """Declares the aircraft's brake onset from the estimated main-tyre braking force.

    Parameters
    ----------
    threshold_N : float
        F_detect [N], > 0.
    hold : int
        Consecutive control periods above the threshold, >= 1.

    Attributes
    ----------
    t_onset : float
        The detected onset [s] (the time of the first of the ``hold`` periods), ``inf``
        before the detection.
    """

    def __init__(self, threshold_N: float, hold: int = 2):
        if not (math.isfinite(threshold_N) and threshold_N > 0):
            raise ValueError(f"onset detection threshold must be a positive force [N], got {threshold_N!r}")
        if int(hold) != hold or hold < 1:
            raise ValueError(f"onset detection hold must be an integer >= 1, got {hold!r}")
        self.threshold = float(threshold_N)
        self.hold = int(hold)
        self.t_onset = math.inf
        self._count = 0
        self._t_first = math.inf

    def step(self, t: float, F3_est: float | None) -> float:
        """Take one period's estimate and return the onset as known now [s] (``inf`` before).

        Parameters
        ----------
        t : float
            Time of the estimate [s].
        F3_est : float or None
            The estimated main-tyre braking force, > 0 backwards [N] (None: no estimate yet).
        """
        if self.t_onset < math.inf:
            return self.t_onset
        if F3_est is not None and F3_est > self.threshold:
            if self._count == 0:
                self._t_first = t
            self._count += 1
            if self._count >= self.hold:
                self.t_onset = self._t_first
        else:
            self._count = 0
        return self.t_onset
