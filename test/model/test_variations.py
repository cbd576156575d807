"""uvms_model/variations.py: seeded Monte Carlo variations that load as scenarios of their own."""

import numpy as np

from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.variations import variation, write_variation


def test_variations_are_reproducible_and_differ_between_indices():
    base = load_scenario(scenario_path("paper_arc"))
    assert variation(base, 3, seed=7) == variation(base, 3, seed=7)
    assert variation(base, 3, seed=7) != variation(base, 4, seed=7)


def test_a_written_variation_loads_and_stays_within_its_ranges(tmp_path):
    base = load_scenario(scenario_path("straight_line"))  # itself extends paper_arc
    for k in range(5):
        scenario = load_scenario(write_variation(base, k, 11, tmp_path))
        assert scenario.trajectory == base.trajectory
        speed = np.linalg.norm(scenario.current["velocity_ned_m_s"])
        assert 0.0 <= speed <= 0.4 + 1e-12
        assert 0.0 <= scenario.payload.mass_kg <= 2.0
        assert scenario.model_error == {"random": 0.1, "seed": 11 + k}
        masses = [b.mass for b in scenario.nominal_description().rigid_bodies]
        np.testing.assert_allclose(
            np.abs(np.array(masses) / [b.mass for b in base.description.rigid_bodies] - 1), 0.1
        )
