"""The ROS parameters of the planner node and the planner built from their values (defaults:
config/params/planner.yaml; MATH.md 4-6 for the planner's own).

The core parameters are PLANNER_RULES, the schema PlannerConfig.from_params reads, so the node's
descriptors and the YAML reader keep one rule per parameter. The files the parameters name (the
fuzzy network) are read here, not in the core.
"""

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final

from uvms_model.config_reader import choice, flag, positive, text
from uvms_model.paths import config_dir
from uvms_model.scenario import Scenario
from uvms_ros.endpoints import INTERNALS_EVERY
from uvms_ros.realtime import FRAME_PARAMETERS, MODES, REALTIME_PARAMETERS

from .fuzzy import FuzzyNetwork
from .priority import PLANNER_RULES, PlannerConfig, TaskPriorityPlanner

NODE_NAME: Final = "uvms_planner"

SHELL_PARAMETERS: Final = {
    "scenario": text(
        "scenario YAML file, or a scenario name in config/scenarios: the UVMS description, the "
        "EE path and the control rate",
        read_only=True,
    ),
    "mode": choice(
        MODES,
        "lockstep (answer each state stamp of the plant) or realtime (latest inputs, own timer)",
        read_only=True,
    ),
    "auto_arm": flag(
        "armed from the start: the path starts at the first state (as in a simulation); false: "
        "no references until armed through the ~/arm service (std_srvs/SetBool), the path "
        "starting at the state after arming",
        read_only=True,
    ),
    "input_timeout_s": positive(
        "lockstep: wall time without a complete state (odometry + joint_states of one stamp) "
        "before /diagnostics reports STALE",
        "s",
    ),
    **REALTIME_PARAMETERS,
    **FRAME_PARAMETERS,
    "internals_every": INTERNALS_EVERY,
    "diagnostics_period_s": positive(
        "wall-time period of the /diagnostics report", "s", read_only=True
    ),
}
"""Parameters of the ROS shell (the ``/**`` block of planner.yaml), not passed to the core."""

CORE_PARAMETERS: Final = PLANNER_RULES
"""PlannerConfig's parameters (the ``uvms_planner`` block of planner.yaml)."""

PARAMETERS: Final = {**SHELL_PARAMETERS, **CORE_PARAMETERS}


def load_fuzzy_network(name: str) -> FuzzyNetwork:
    """The fuzzy network of the ``fuzzy_network`` parameter: a file relative to the config
    folder, or absolute."""
    path = Path(name)
    return FuzzyNetwork.from_file(path if path.is_absolute() else config_dir() / path)


def planner_from_parameters(scenario: Scenario, values: Mapping[str, Any]) -> TaskPriorityPlanner:
    """The core planner of the node's parameter values on the scenario, its fuzzy network read
    from its file. The shell's parameters are left out; any other key must be PlannerConfig's."""
    core = {name: value for name, value in values.items() if name not in SHELL_PARAMETERS}
    config = PlannerConfig.from_params(core)
    return TaskPriorityPlanner.from_scenario(
        scenario, config, load_fuzzy_network(config.fuzzy_network)
    )
