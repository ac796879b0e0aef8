"""Streaming latency statistics (pure): constant time per sample and per report, no history.

The realtime plant measures one measurement-to-surface latency per step. Keeping them all
would make every 1 Hz report slower as the run grows (a percentile over n samples is O(n)) and
would stall the loop it measures; a histogram of fixed bins costs the same at any length.

Samples are counted in bins of ``resolution`` s from 0 to ``span`` s, plus one overflow bin;
the exact maximum is kept beside them. A percentile is the centre of the bin that holds the
nearest-rank order statistic, so it lies within ``resolution / 2`` of the exact value (for
samples below ``span``); in the overflow bin it is the maximum.
"""

from __future__ import annotations

import math

import numpy as np


class LatencyHistogram:
    """Latencies in seconds (>= 0): ``add`` one, read ``count``, ``max`` and ``percentile``."""

    def __init__(self, resolution: float = 1e-6, span: float = 0.05) -> None:
        if not (resolution > 0.0 and span >= resolution and math.isfinite(span)):
            raise ValueError(f"need 0 < resolution <= span < inf, got {resolution}, {span}")
        self.resolution = resolution
        self._last = round(span / resolution)
        self._bins = np.zeros(self._last + 1, dtype=np.int64)
        self.count = 0
        self.max = math.nan

    def add(self, seconds: float) -> None:
        """Count one latency (s); NaN and negative values raise ValueError."""
        if not seconds >= 0.0:
            raise ValueError(f"a latency is a time >= 0 s, got {seconds}")
        index = int(seconds / self.resolution)
        self._bins[index if index < self._last else self._last] += 1
        self.count += 1
        if not seconds <= self.max:
            self.max = seconds

    def __len__(self) -> int:
        return self.count

    def percentile(self, p: float) -> float:
        """The ``p``-th percentile (0 < p <= 100), s; NaN when empty."""
        if not 0.0 < p <= 100.0:
            raise ValueError(f"percentile must be in (0, 100], got {p}")
        if self.count == 0:
            return math.nan
        rank = math.ceil(p / 100.0 * self.count)
        index = int(np.searchsorted(np.cumsum(self._bins), rank))
        if index >= self._last:
            return self.max
        return min((index + 0.5) * self.resolution, self.max)
