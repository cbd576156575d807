"""Shared timing loop and scenario of the bench scripts (not a benchmark: no bench_ prefix)."""

import shutil
import time
from collections.abc import Callable
from pathlib import Path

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


def bench_arc(folder: Path, duration_s: float) -> tuple[Path, str]:
    """``bench_arc.yaml`` in ``folder``: paper_arc with another duration; (the file, paper_arc's
    name)."""
    from uvms_bringup.runner import resolve_scenario

    path, name, _ = resolve_scenario("paper_arc")
    shutil.copy(path, folder / path.name)  # `extends` resolves in the file's folder
    scenario_file = folder / "bench_arc.yaml"
    scenario_file.write_text(f"extends: {path.stem}\nname: bench_arc\nduration_s: {duration_s}\n")
    return scenario_file, name
