"""Summary of many runs (Monte Carlo): mean, worst and percentiles of each metric, histograms.

"Worst" is the largest value for errors, angles, violations, energy and chattering, and the
smallest for margins and the real-time factor.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

SMALLER_IS_WORSE = ("joint_limit_margin_min_rad", "real_time_factor")
PERCENTILES = (50, 90, 95)
HISTOGRAMS = (
    "ee_position_error_rms_m",
    "ee_position_error_final_m",
    "vehicle_pitch_max_abs_deg",
    "energy_J",
)


def _numeric(runs: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    keys = [
        k for k, v in runs[0].items() if isinstance(v, int | float) and not isinstance(v, bool)
    ]
    columns = {}
    for key in keys:
        values = [run.get(key) for run in runs]
        if all(isinstance(v, int | float) for v in values):
            columns[key] = np.asarray(values, dtype=float)
    return columns


def summarize(runs: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """Per numeric metric: n, mean, std, worst, best and the percentiles of PERCENTILES."""
    if not runs:
        raise ValueError("no runs to summarize")
    out = {}
    for key, values in _numeric(runs).items():
        smaller_worse = key in SMALLER_IS_WORSE
        stats = {
            "n": float(values.size),
            "mean": float(values.mean()),
            "std": float(values.std()),
            "worst": float(values.min() if smaller_worse else values.max()),
            "best": float(values.max() if smaller_worse else values.min()),
        }
        stats.update({f"p{p}": float(np.percentile(values, p)) for p in PERCENTILES})
        out[key] = stats
    return out


def plot_histograms(runs: Sequence[Mapping[str, Any]], out_dir: Path, title: str) -> Path:
    """One PNG with a histogram per headline metric; returns its path."""
    columns = _numeric(runs)
    keys = [k for k in HISTOGRAMS if k in columns]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.5), squeeze=False)
    for ax, key in zip(axes[0], keys, strict=True):
        ax.hist(columns[key], bins=max(5, min(30, len(runs) // 2)), color="C0", alpha=0.8)
        ax.set_title(key, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{title}: {len(runs)} runs")
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "histograms.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
