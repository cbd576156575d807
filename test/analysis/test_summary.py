"""uvms_analysis/summary.py: statistics of many runs and their histograms."""

import matplotlib.image
import numpy as np
import pytest

from uvms_analysis.summary import plot_histograms, summarize


def _runs():
    rng = np.random.default_rng(0)
    return [
        {
            "case": "proposed_c1",
            "ee_position_error_rms_m": float(e),
            "joint_limit_margin_min_rad": float(m),
            "energy_J": float(j),
            "vehicle_pitch_at_30s_deg": None,
        }
        for e, m, j in zip(
            rng.uniform(0, 0.01, 40), rng.uniform(0.1, 1, 40), rng.uniform(5, 20, 40), strict=True
        )
    ]


def test_summary_reports_mean_worst_and_percentiles_per_metric():
    runs = _runs()
    summary = summarize(runs)
    errors = np.array([r["ee_position_error_rms_m"] for r in runs])
    margins = np.array([r["joint_limit_margin_min_rad"] for r in runs])
    assert summary["ee_position_error_rms_m"]["worst"] == errors.max()
    assert summary["joint_limit_margin_min_rad"]["worst"] == margins.min()  # smaller is worse
    assert summary["energy_J"]["p90"] == pytest.approx(
        np.percentile([r["energy_J"] for r in runs], 90)
    )
    assert summary["ee_position_error_rms_m"]["mean"] == pytest.approx(errors.mean())
    assert "case" not in summary and "vehicle_pitch_at_30s_deg" not in summary
    with pytest.raises(ValueError):
        summarize([])


def test_histograms_are_drawn(tmp_path):
    path = plot_histograms(_runs(), tmp_path, "proposed_c1")
    assert matplotlib.image.imread(path).std() > 0.01
