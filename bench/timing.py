"""Shared timing loop of the bench scripts (not a benchmark itself: no bench_ prefix)."""

import time
from collections.abc import Callable

import numpy as np


def times_us(fn: Callable[[], object], repeats: int, warmup: int = 20) -> np.ndarray:
    """Wall time of each of ``repeats`` calls of fn [µs], after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out * 1e6
