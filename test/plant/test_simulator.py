"""uvms_plant/simulator.py: actuator limits, payload attachment, disturbance wrench, sensors."""

import dataclasses

import numpy as np
import pytest

from uvms_model.disturbances import PayloadSpec
from uvms_model.scenario import load_scenario, scenario_path
from uvms_plant.simulator import PlantSimulator


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(scenario_path("paper_arc"))


def test_thrusters_saturate_and_the_applied_wrench_is_what_they_make(scenario):
    plant = PlantSimulator.from_scenario(scenario)
    applied = plant.actuate(np.r_[1000.0, 0, 0, 0, 0, 0, 100.0, 0, 0])
    u_min, u_max = scenario.description.thruster_limits
    assert np.all(applied.thrust <= u_max + 1e-9) and np.all(applied.thrust >= u_min - 1e-9)
    assert applied.thruster_saturated.any()
    np.testing.assert_allclose(
        applied.tau[:6], scenario.description.thruster_matrix @ applied.thrust
    )
    assert applied.tau[6] == scenario.description.effort_limit[0]
    small = plant.actuate(np.r_[5.0, -3.0, 2.0, 0.1, 0.2, -0.1, 1.0, 0, 0])
    np.testing.assert_allclose(small.tau, [5.0, -3.0, 2.0, 0.1, 0.2, -0.1, 1.0, 0, 0], atol=1e-9)


def test_payload_is_carried_from_its_attach_time(scenario):
    late = dataclasses.replace(scenario, payload=PayloadSpec(1.0, 0.0004, attach_time_s=0.05))
    plant = PlantSimulator.from_scenario(late)
    assert not plant.payload_attached
    before = plant.disturbance_wrench()
    plant.advance(np.zeros(9), 0.05)
    assert plant.t == pytest.approx(0.05)
    assert plant.payload_attached
    after = plant.disturbance_wrench()
    assert after[2] - before[2] > 5.0  # the payload pulls the vehicle down (NED z)


def test_current_alone_pushes_a_vehicle_at_rest_along_the_current(scenario):
    quiet = dataclasses.replace(scenario, payload=PayloadSpec(0.0, 0.0))
    wrench = PlantSimulator.from_scenario(quiet).disturbance_wrench()
    assert wrench[0] > 1.0  # the 0.2 m/s current flows north; the vehicle heads north
    np.testing.assert_allclose(wrench[1], 0.0, atol=1e-6)


def test_sensor_noise_changes_the_measurement_not_the_truth(scenario):
    noisy = dataclasses.replace(scenario, sensor_noise={"position_m": 0.01, "seed": 3})
    plant = PlantSimulator.from_scenario(noisy)
    measured, true = plant.measure(), plant.state
    assert 0 < np.linalg.norm(measured.p - true.p) < 0.1
    np.testing.assert_array_equal(true.p, scenario.initial_state.p)
