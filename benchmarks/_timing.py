"""Timing helpers shared by the benchmark scripts (medians of repeats, peak memory)."""

import time
import tracemalloc

import numpy as np


def median_time(fn, repeats):
    """Median wall time of ``repeats`` calls of ``fn`` and the last result.

    The machine may be shared, so a median of several runs is quoted, and every comparison
    is a ratio of timings taken in the same process, one after the other.
    """
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def peak_mib(fn):
    """Peak memory traced by tracemalloc (numpy reports its buffers to it) during ``fn()``."""
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


def fmt(x, spec=".2f"):
    """A number for a table, or ``n/a`` when the column was not measured."""
    return "n/a" if x is None else format(x, spec)
