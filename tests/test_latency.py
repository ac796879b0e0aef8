"""Streaming latency histogram (fsw_plant.latency) against exact order statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsw_plant.latency import LatencyHistogram


@pytest.mark.parametrize("seed", range(5))
def test_percentiles_within_half_a_bin(seed):
    rng = np.random.default_rng(seed)
    samples = rng.lognormal(np.log(150e-6), 0.6, size=int(rng.integers(1, 20_000)))
    histogram = LatencyHistogram(resolution=1e-6, span=0.05)
    for value in samples:
        histogram.add(float(value))
    assert histogram.count == len(histogram) == samples.size
    assert histogram.max == samples.max()
    for p in (1, 50, 90, 99, 99.9, 100):
        exact = float(np.percentile(samples, p, method="inverted_cdf"))
        assert abs(histogram.percentile(p) - exact) <= 0.5e-6 + 1e-15, p


def test_overflow_reports_the_maximum():
    histogram = LatencyHistogram(resolution=1e-6, span=1e-3)
    for value in (1e-4, 2e-4, 0.5, 3.0):
        histogram.add(value)
    assert histogram.percentile(50) == pytest.approx(2.005e-4)
    assert histogram.percentile(99) == 3.0 and histogram.max == 3.0


def test_empty_and_bad_input():
    histogram = LatencyHistogram()
    assert math.isnan(histogram.percentile(50)) and math.isnan(histogram.max)
    for bad in (-1e-6, math.nan):
        with pytest.raises(ValueError, match="latency"):
            histogram.add(bad)
    with pytest.raises(ValueError, match="percentile"):
        histogram.percentile(0)
    with pytest.raises(ValueError, match="resolution"):
        LatencyHistogram(resolution=0.0)
