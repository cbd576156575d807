"""The ROS parameters of the controller node: meaning, unit, rule (defaults:
config/params/controller.yaml; MATH.md 3 and 6.3 for the gains).

The core parameters are the gain schemas TASK_SMC_RULES (c1.*), JOINT_SMC_RULES (c2.*) and
LIMIT_RULES, the very rules controller_from_params reads, so a descriptor's range is the rule the
YAML reader enforces."""

from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from uvms_model.config_reader import (
    choice,
    flag,
    in_range,
    non_negative,
    positive,
    text,
    vector,
)
from uvms_model.scenario import Scenario
from uvms_ros.endpoints import INTERNALS_EVERY
from uvms_ros.parameters import nested
from uvms_ros.realtime import FRAME_PARAMETERS, MODES, REALTIME_PARAMETERS

from .factory import CONTROLLERS, LIMIT_RULES, controller_from_params
from .failsafe import JointHold
from .interface import Controller
from .joint_smc import JOINT_SMC_RULES
from .outputs import THRUSTER_OUTPUTS
from .task_smc import TASK_SMC_RULES

NODE_NAME: Final = "uvms_controller"

SHELL_PARAMETERS: Final = {
    "scenario": text(
        "scenario YAML file, or a scenario name in config/scenarios: the nominal model (with the "
        "scenario's model error) and the control rate",
        read_only=True,
    ),
    "mode": choice(
        MODES,
        "lockstep (the plant handles missing commands) or realtime (the input watchdog "
        "publishes the failsafe)",
        read_only=True,
    ),
    "auto_arm": flag(
        "armed from the start (the simulation runner sets it); false: disarmed, zero wrench and "
        "zero joint effort until armed through the ~/arm service (std_srvs/SetBool)",
        read_only=True,
    ),
    "thruster_output": choice(
        THRUSTER_OUTPUTS,
        "also publish controller/thrusters: none; force: the wrench allocated to the "
        "description's thrusters with saturation [N]; pwm: those forces as ESC PWM [us] through "
        "thrust_curve (neutral 1500 us while disarmed or in the failsafe)",
        read_only=True,
    ),
    "thrust_curve": text(
        "thruster_output pwm: thrust-vs-PWM table, a file in config/description/ or a path",
        read_only=True,
    ),
    "joint_effort_array": flag(
        "also publish τ_q as std_msgs/Float64MultiArray on controller/joint_effort_array, in "
        "joint order (ros2_control forward effort controllers)",
        read_only=True,
    ),
    "input_timeout_s": positive(
        "lockstep: wall time without a complete state + reference set of one stamp before the "
        "watchdog reports STALE",
        "s",
    ),
    **REALTIME_PARAMETERS,
    **FRAME_PARAMETERS,
    "internals_every": INTERNALS_EVERY,
    "reference_timeout_s": positive(
        "realtime: staleness limit of the planner's references (now - their stamp); older: "
        "failsafe",
        "s",
    ),
    "actuation_delay_s": in_range(
        0.0,
        1.0,
        "realtime: expected delay from a command's publication to its action (bridge, ESCs); "
        "the state is predicted to then (delay_compensation)",
        "s",
    ),
    "diagnostics_period_s": positive(
        "wall-time period of the /diagnostics report", "s", read_only=True
    ),
    "hold_kp": vector(
        non_negative(
            "realtime failsafe: joint position gain K_p (n,) holding the arm where it was "
            "when the inputs went stale (uvms_controller.failsafe)",
            "N m/rad",
        )
    ),
    "hold_kd": vector(
        non_negative("realtime failsafe: joint damping gain K_d (n,) of the hold", "N m s/rad")
    ),
    "restart_after_s": non_negative(
        "realtime: a failsafe spell longer than this restarts the controller (integrators and "
        "filters from rest) when the inputs are back; a shorter one (a late odometry on a "
        "loaded computer) resumes it as it was; 0: always restart",
        "s",
    ),
    "controller": choice(
        CONTROLLERS,
        "c1: task-space outer-loop SMC; c2: classic joint-space SMC",
        read_only=True,
    ),
}
"""Parameters of the ROS shell; ``controller`` picks the core."""

CORE_PARAMETERS: Final = {
    **{f"c1.{key}": rule for key, rule in TASK_SMC_RULES.items()},
    **{f"c2.{key}": rule for key, rule in JOINT_SMC_RULES.items()},
    **LIMIT_RULES,
}
"""The gains and limits controller_from_params reads (nested back into c1/c2 maps)."""

PARAMETERS: Final = {**SHELL_PARAMETERS, **CORE_PARAMETERS}


def controller_from_parameters(scenario: Scenario, values: Mapping[str, Any]) -> Controller:
    """The core controller of the node's parameter values (``controller`` picks c1 or c2)."""
    gains = nested({name: values[name] for name in CORE_PARAMETERS})
    return controller_from_params(scenario, values["controller"], gains)


def joint_hold_from_parameters(scenario: Scenario, values: Mapping[str, Any]) -> JointHold:
    """The watchdog's failsafe (zero wrench, joints held) on the scenario's nominal model."""
    return JointHold(
        scenario.nominal_description(),
        np.asarray(values["hold_kp"], dtype=float),
        np.asarray(values["hold_kd"], dtype=float),
        np.asarray(values["effort_limit"], dtype=float),
    )
