"""The one timing rule of the benchmarks: the median of repeated back-to-back runs."""

import statistics
import time


def per_call_s(function, calls: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time [s] of ``calls`` back-to-back calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)
