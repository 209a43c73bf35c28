"""Sensors: the noise levels the estimator is told are the ones the readings have."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeotts_mj.core import params as P
from aeotts_mj.laws import sensors
from aeotts_mj.core.presets import preset


def test_accel_noise_std_is_the_period_mean_of_white_noise():
    """σ = n/√(2T), checked against an independent discretisation: white noise of one-sided
    density n sampled at 1 MHz (variance n²·f_s/2 per sample) and averaged over T."""
    sp = preset("paper").sensors
    n, T, fs = sp.accel_noise_density, 0.01, 1.0e6
    rng = np.random.default_rng(0)
    samples = rng.normal(0.0, n * math.sqrt(fs / 2.0), (400, int(T * fs)))
    measured = float(np.std(samples.mean(axis=1)))
    # 400 means: the std of a sample standard deviation is σ/√(2·400) = 3.5 %; 12 % is > 3σ
    assert measured == pytest.approx(sensors.accel_noise_std(sp, T), rel=0.12)
    # the documented datasheet value: 75 µg/√Hz over 10 ms is 5.2e-3 m/s²
    assert sensors.accel_noise_std(sp, T) == pytest.approx(75e-6 * P.G / math.sqrt(0.02), rel=1e-12)


def test_readings_carry_the_stated_noise():
    sp = preset("paper").sensors
    s = sensors.Sensors(sp, seed=3, period=0.01)
    a = np.array([s.measure(1.0, -2.0, (10.0, 20.0, 30.0)) for _ in range(4000)], dtype=object)
    acc = np.array([[r[0], r[1]] for r in a], dtype=float)
    om = np.array([r[2] for r in a], dtype=float)
    # 4000 samples: a sample std scatters by 1/√8000 = 1.1 % and a mean by σ/√4000 = 1.6 % of σ;
    # 5 % is three to four of those, while a noise level off by the factor √2 of a wrong formula fails
    assert np.std(acc, axis=0) == pytest.approx([s.sa, s.sa], rel=0.05)
    assert np.abs(acc.mean(axis=0) - [1.0, -2.0]).max() < 0.05 * s.sa
    assert np.std(om, axis=0) == pytest.approx([sp.wheel_speed_noise_std] * 3, rel=0.05)


def test_same_seed_same_noise_other_seed_other_noise():
    sp = preset("paper").sensors

    def draw(seed):
        s = sensors.Sensors(sp, seed=seed, period=0.01)
        return [s.measure(0.0, 0.0, (0.0, 0.0, 0.0)) for _ in range(5)]

    assert draw(7) == draw(7)
    assert draw(7) != draw(8)


def test_zero_noise_reads_the_truth():
    sp = P.apply_overrides(preset("paper"), {"sensors": {"accel_noise_density": 0.0,
                                                             "wheel_speed_noise_std": 0.0}}).sensors
    s = sensors.Sensors(sp, seed=1, period=0.01)
    assert s.measure(0.5, -0.25, (1.0, 2.0, 3.0)) == (0.5, -0.25, (1.0, 2.0, 3.0))
