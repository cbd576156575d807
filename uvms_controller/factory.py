"""A controller from its parameters and a scenario (for the node and the library loop)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from uvms_model.paths import ros_parameters
from uvms_model.scenario import Scenario

from .interface import Controller
from .joint_smc import JointSmcGains, JointSpaceSmc
from .task_smc import TaskSmcGains, TaskSpaceSmc

CONTROLLERS = ("c1", "c2")


def controller_from_params(
    scenario: Scenario, controller: str, params: Mapping[str, Any] | None = None
) -> Controller:
    """c1 or c2 on the scenario's nominal model at its control period.

    ``params``: uvms_controller's ``ros__parameters`` (default: config/params/controller.yaml).
    """
    params = params if params is not None else ros_parameters("uvms_controller")
    nominal = scenario.nominal_description()
    nv = 6 + nominal.n_joints
    limit = np.concatenate([params["wrench_limit"], params["effort_limit"]])
    dt = scenario.control_period_s
    if controller == "c1":
        return TaskSpaceSmc(nominal, TaskSmcGains.from_config(params["c1"], nv), dt, limit)
    if controller == "c2":
        return JointSpaceSmc(nominal, JointSmcGains.from_config(params["c2"], nv), dt, limit)
    raise ValueError(
        f"unknown controller {controller!r}: expected one of {', '.join(CONTROLLERS)}"
    )
