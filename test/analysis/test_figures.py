"""uvms_analysis/figures.py and compare.py on a short closed-loop run: files exist, not blank."""

import dataclasses

import matplotlib.image
import numpy as np
import pytest

from uvms_analysis.compare import comparison
from uvms_analysis.figures import plot_comparison, plot_run
from uvms_bringup.closed_loop import run_case
from uvms_bringup.demo import _gains
from uvms_model.scenario import load_scenario, scenario_path


@pytest.fixture(scope="module")
def result():
    scenario = load_scenario(scenario_path("paper_arc"))
    return run_case(dataclasses.replace(scenario, duration_s=2.0), "proposed_c1")


def _not_blank(path):
    image = matplotlib.image.imread(path)
    return image.std() > 0.01


def test_run_figures_exist_and_are_not_blank(result, tmp_path):
    files = plot_run(
        result.record,
        tmp_path,
        "proposed_c1",
        vehicle_p=result.series["p"],
        zeta_r=result.series["zeta_r"],
        gains=_gains(result),
        sliding=result.series["sliding"],
    )
    names = {f.name for f in files}
    assert {"ee_path_3d.png", "ee_error.png", "vehicle_attitude.png", "energy.png"} <= names
    assert {"fuzzy_gains.png", "sliding_variable.png", "joint_velocity_reference.png"} <= names
    assert all(_not_blank(f) for f in files)


def test_comparison_figure_and_table(result, tmp_path):
    (figure,) = plot_comparison({"a": result.record, "b": result.record}, tmp_path)
    assert _not_blank(figure)
    table, data = comparison({"proposed_c1": result.metrics, "pse_c1": result.metrics})
    assert table.count("\n") == 2 + 2 + 2  # header, rule, and per case ours + the article's
    assert "63.9" in table  # the article's pse pitch at 15 s
    rms = result.metrics["ee_position_error_rms_m"]
    assert f"{rms:.4f}" in table
    assert data["cases"]["pse_c1"]["ee_position_error_rms_m"] == rms
    assert np.isfinite(rms)
