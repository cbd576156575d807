"""The real-time c1 gains of config/params/vehicle/controller.yaml: they reach the controller over
the defaults, and their bandwidth leaves the delayed loop its phase margin (the file says why)."""

import math

import numpy as np
import pytest

from uvms_controller.factory import controller_from_params
from uvms_model.paths import config_dir, overlaid_parameters, ros_parameters
from uvms_model.scenario import load_scenario, scenario_path

VEHICLE = config_dir() / "params" / "vehicle" / "controller.yaml"
DESIGN_DELAY_S = 0.035  # 50 Hz odometry delayed 20 ms: 20 + 10 (held) + 5 (zero-order hold) ms


@pytest.fixture(scope="module")
def params():
    return overlaid_parameters("uvms_controller", VEHICLE)


def test_the_file_overrides_only_the_gains_it_names(params):
    defaults = ros_parameters("uvms_controller")
    named = ros_parameters("uvms_controller", VEHICLE)["c1"]
    assert set(named) < set(defaults["c1"])
    for key, value in defaults["c1"].items():
        assert params["c1"][key] == named.get(key, value)
    assert params["c2"] == defaults["c2"]
    assert params["wrench_limit"] == defaults["wrench_limit"]


def test_the_controller_takes_them():
    scenario = load_scenario(scenario_path("paper_arc"))
    controller = controller_from_params(
        scenario, "c1", overlaid_parameters("uvms_controller", VEHICLE)
    )
    gains = controller.gains
    np.testing.assert_array_equal(gains.k_s, 10.0)
    np.testing.assert_array_equal(gains.phi, 0.5)


def test_the_bandwidth_leaves_45_degrees_of_phase_margin_at_the_design_delay(params):
    """ds/dt = -K s(t - d): phase margin pi/2 - K d at the crossover K."""
    c1 = params["c1"]
    bandwidth = np.asarray(c1["k_s"]) + np.asarray(c1["gamma"]) / np.asarray(c1["phi"])
    assert np.all(bandwidth * DESIGN_DELAY_S <= math.pi / 4)
    # the outer PI loop at least 5 times slower than the inner one, and damped
    natural = np.sqrt(np.asarray(c1["k_i"]))
    assert np.all(5 * natural <= bandwidth)
    assert np.all(np.asarray(c1["k_p"]) / (2 * natural) >= 0.6)


def test_a_nested_override_replaces_only_its_keys(tmp_path):
    overlay = tmp_path / "c.yaml"
    overlay.write_text(
        "uvms_controller:\n  ros__parameters:\n    mode: realtime\n"
        "    c1:\n      k_s: [1, 1, 1, 1, 1, 1]\n"
    )
    merged = overlaid_parameters("uvms_controller", overlay)
    defaults = ros_parameters("uvms_controller")
    assert merged["mode"] == "realtime"
    assert merged["c1"]["k_s"] == [1, 1, 1, 1, 1, 1]
    assert merged["c1"]["gamma"] == defaults["c1"]["gamma"]
