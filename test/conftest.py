"""Shared fixtures: the default description and seeded random UVMS states."""

import numpy as np
import pytest

from uvms_model.description import UvmsDescription, load_description
from uvms_model.state import UvmsState


@pytest.fixture(scope="session")
def description() -> UvmsDescription:
    return load_description()


@pytest.fixture(scope="session")
def random_state(description):
    """A factory: random_state(rng, speed=0.5) -> a UvmsState of the default description."""
    return lambda rng, speed=0.5: _random_state(rng, description, speed)


def _random_state(
    rng: np.random.Generator, description: UvmsDescription, speed: float
) -> UvmsState:
    """Attitude within ±57° of level, joints inside their limits, random velocities."""
    rpy = rng.uniform([-1.0, -1.0, -np.pi], [1.0, 1.0, np.pi])
    eta = np.concatenate([rng.uniform(-2.0, 2.0, 3), rpy])
    q = rng.uniform(description.q_min + 0.05, description.q_max - 0.05)
    n = description.n_joints
    return UvmsState.from_eta(
        eta, q, nu=speed * rng.standard_normal(6), q_dot=speed * rng.standard_normal(n)
    )
