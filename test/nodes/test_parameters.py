"""Node parameters: declared from the YAML defaults with descriptors; bad values are refused.

At start-up a refused override raises ParameterError naming the parameter (main() prints it and
exits 2, see test_processes.py); at run time set_parameters returns the reason and changes
nothing; read-only parameters cannot change at run time.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from uvms_controller.factory import controller_from_params
from uvms_controller.gains import GainError
from uvms_controller.node import ControllerNode
from uvms_controller.parameters import CORE_PARAMETERS as CONTROLLER_CORE
from uvms_model.config_reader import (
    Rule,
    choice,
    in_range,
    integer,
    non_negative,
    positive,
    vector,
)
from uvms_model.paths import ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.node import PlannerNode
from uvms_planner.parameters import CORE_PARAMETERS as PLANNER_CORE
from uvms_planner.priority import PlannerConfig, PlannerConfigError
from uvms_plant.node import PlantNode
from uvms_ros.parameters import (
    ParameterError,
    check_value,
    flatten,
    nested,
    parameter_defaults,
)


def test_nested_yaml_maps_become_dotted_names_and_back() -> None:
    block = {"controller": "c1", "c1": {"k_p": [1.0, 2.0], "t": 0.05}}
    flat = flatten(block)
    assert flat == {"controller": "c1", "c1.k_p": [1.0, 2.0], "c1.t": 0.05}
    assert nested(flat) == block


def test_defaults_merge_the_node_block_over_the_wildcard_block(tmp_path: Any) -> None:
    path = tmp_path / "x.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    scenario: a\n    rate: 1.0\n"
        "uvms_x:\n  ros__parameters:\n    rate: 2.0\n    c1: {k: [1.0]}\n"
    )
    assert parameter_defaults("uvms_x", path) == {"scenario": "a", "rate": 2.0, "c1.k": [1.0]}


def test_planner_defaults_hold_the_shell_and_the_core_parameters() -> None:
    defaults = parameter_defaults("uvms_planner")
    assert defaults["scenario"] == "paper_arc"
    assert defaults["method"] == "proposed"


@pytest.mark.parametrize(
    ("rule", "default", "value", "reason"),
    [
        (non_negative("gain"), 1.0, -1.0, "expected a finite number >= 0, got -1.0"),
        (non_negative("gain"), 1.0, math.nan, "expected a finite number >= 0, got nan"),
        (positive("gain"), 1.0, 0.0, "expected a finite number > 0, got 0.0"),
        (vector(non_negative("gains")), [1.0, 1.0], [1.0], "expected 2 numbers"),
        (vector(non_negative("gains")), [1.0, 1.0], [1.0, math.inf], "2 finite numbers >= 0"),
        (in_range(0.0, 1.0, "gain"), 0.5, 1.5, "expected a finite number in [0, 1], got 1.5"),
        (choice(("a", "b"), "mode"), "a", "c", "expected one of a, b, got 'c'"),
        (integer("count", at_most=99), 5, 100, "expected an integer in [0, 99], got 100"),
    ],
)
def test_check_value_gives_the_rule_of_a_refusal(
    rule: Rule, default: Any, value: Any, reason: str
) -> None:
    assert reason in check_value(rule, default, value)
    assert check_value(rule, default, default) is None


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("k_jl", -1.0, "k_jl"),
        ("k_va", math.nan, "k_va"),
        ("k_p", [1.0, 1.0, 1.0, 1.0, 1.0], "expected 6 numbers"),
        ("method", "newton", "expected one of pse, wpse, proposed"),
        ("scenario", "no_such_scenario", "no_such_scenario.yaml"),
        ("fixed_gains", [1.0, 1.0, 2.0], "expected 3 finite numbers in [0, 1]"),
        ("max_joint_rate", 0.0, "expected a finite number > 0"),
    ],
)
def test_planner_refuses_an_invalid_override_at_start_up_naming_the_parameter(
    ros: Any, name: str, value: Any, reason: str
) -> None:
    with pytest.raises(ParameterError) as error:
        PlannerNode(context=ros.context, parameter_overrides=[Parameter(name, value=value)])
    assert error.value.name == name
    assert f"parameter '{name}'" in str(error.value)
    assert reason in str(error.value)
    assert "\n" not in str(error.value)


def test_controller_refuses_a_nan_gain_and_a_wrong_length_at_start_up(ros: Any) -> None:
    with pytest.raises(ParameterError, match=r"parameter 'c1\.k_s': expected 6 finite numbers"):
        ControllerNode(
            context=ros.context,
            parameter_overrides=[Parameter("c1.k_s", value=[40.0] * 5 + [math.nan])],
        )
    with pytest.raises(ParameterError, match=r"parameter 'effort_limit': expected 3 numbers"):
        ControllerNode(
            context=ros.context, parameter_overrides=[Parameter("effort_limit", value=[1.0])]
        )


def test_an_integer_override_of_a_float_parameter_is_read_as_a_float(ros: Any) -> None:
    plant = ros.add(
        PlantNode(context=ros.context, parameter_overrides=[Parameter("duration_s", value=1)])
    )
    parameter = plant.get_parameter("duration_s")
    assert parameter.type_ == Parameter.Type.DOUBLE
    assert parameter.value == 1.0


def test_every_parameter_has_a_descriptor_with_a_description(ros: Any) -> None:
    nodes = [ros.add(cls(context=ros.context)) for cls in (PlantNode, PlannerNode, ControllerNode)]
    for node in nodes:
        names = [n for n in node._params.values if n != "use_sim_time"]
        for descriptor in node.describe_parameters(names):
            assert descriptor.description, descriptor.name
    planner, controller = nodes[1], nodes[2]
    (k_jl,) = planner.describe_parameters(["k_jl"])
    assert k_jl.floating_point_range[0].from_value == 0.0
    assert "[1/s]" in k_jl.description
    (method,) = planner.describe_parameters(["method"])
    assert method.read_only and method.type == ParameterType.PARAMETER_STRING
    (k_s,) = controller.describe_parameters(["c1.k_s"])
    assert k_s.type == ParameterType.PARAMETER_DOUBLE_ARRAY


@pytest.mark.parametrize(
    ("node_class", "parameter", "reason"),
    [
        (PlannerNode, Parameter("k_jl", value=-1.0), "out of range"),
        (PlannerNode, Parameter("k_va", value=math.nan), "out of range"),
        (PlannerNode, Parameter("k_p", value=[2.0] * 5), "expected 6 numbers"),
        (ControllerNode, Parameter("c1.phi", value=[0.05] * 5 + [0.0]), "numbers > 0"),
        (ControllerNode, Parameter("input_timeout_s", value=0.0), "number > 0"),
        (PlantNode, Parameter("step_timeout_s", value=math.inf), "finite number > 0"),
    ],
)
def test_an_invalid_live_change_is_refused_with_its_reason_and_changes_nothing(
    ros: Any, node_class: type, parameter: Parameter, reason: str
) -> None:
    node = ros.add(node_class(context=ros.context))
    before = node.get_parameter(parameter.name).value
    (result,) = node.set_parameters([parameter])
    assert not result.successful
    assert reason in result.reason
    assert parameter.name in result.reason
    assert node.get_parameter(parameter.name).value == before
    assert node._params[parameter.name] == before


def test_an_atomic_change_with_one_bad_value_applies_none_of_them(ros: Any) -> None:
    planner = ros.add(PlannerNode(context=ros.context))
    result = planner.set_parameters_atomically(
        [Parameter("k_jl", value=2.0), Parameter("k_va", value=-3.0)]
    )
    assert not result.successful
    assert planner.get_parameter("k_jl").value == 1.0
    assert planner._pending is None


@pytest.mark.parametrize(
    ("node_class", "parameter"),
    [
        (PlannerNode, Parameter("method", value="pse")),
        (PlannerNode, Parameter("scenario", value="straight_line")),
        (ControllerNode, Parameter("controller", value="c2")),
        (ControllerNode, Parameter("mode", value="realtime")),
        (PlantNode, Parameter("mode", value="realtime")),
        (PlantNode, Parameter("duration_s", value=3.0)),
    ],
)
def test_a_read_only_parameter_cannot_change_at_run_time(
    ros: Any, node_class: type, parameter: Parameter
) -> None:
    node = ros.add(node_class(context=ros.context))
    before = node.get_parameter(parameter.name).value
    (result,) = node.set_parameters([parameter])
    assert not result.successful
    assert "read-only" in result.reason
    assert node.get_parameter(parameter.name).value == before


def test_a_valid_gain_change_builds_the_new_core_for_the_next_step(ros: Any) -> None:
    planner = ros.add(PlannerNode(context=ros.context))
    (result,) = planner.set_parameters([Parameter("k_jl", value=2.0)])
    assert result.successful, result.reason
    assert planner.get_parameter("k_jl").value == 2.0
    assert planner._pending is not None and planner._pending.config.k_jl == 2.0
    controller = ros.add(ControllerNode(context=ros.context))
    (result,) = controller.set_parameters([Parameter("c1.k_s", value=[30.0] * 6)])
    assert result.successful, result.reason
    assert list(controller._pending.gains.k_s) == [30.0] * 6


def test_a_live_change_of_the_hold_gains_reaches_the_failsafe(ros: Any) -> None:
    controller = ros.add(ControllerNode(context=ros.context))
    state = load_scenario(scenario_path("paper_arc")).initial_state
    controller._hold.hold(state)
    moved = dataclasses.replace(state, q=state.q + 0.01)
    before = controller._hold.tau(moved)
    (result,) = controller.set_parameters([Parameter("hold_kp", value=[200.0] * 3)])
    assert result.successful, result.reason
    after = controller._hold.tau(moved)
    # K_p from 100 to 200 N m/rad at 0.01 rad from the (kept) hold position: 1 N m more, back
    kp_before = ros_parameters("uvms_controller")["hold_kp"]
    np.testing.assert_allclose(after[6:] - before[6:], (200.0 - np.array(kp_before)) * -0.01)


def _core_reader(node_class: type) -> tuple[str, Any, Callable[[dict[str, Any]], object]]:
    """The node's name, its core parameter names and the YAML reader of their values."""
    if node_class is PlannerNode:
        return "uvms_planner", PLANNER_CORE, PlannerConfig.from_params
    scenario = load_scenario(scenario_path("paper_arc"))

    def read(values: dict[str, Any]) -> object:
        controller = "c2" if any(name.startswith("c2.") for name in values) else "c1"
        return controller_from_params(scenario, controller, nested(values))

    return "uvms_controller", CONTROLLER_CORE, read


@pytest.mark.parametrize("node_class", [PlannerNode, ControllerNode])
def test_every_core_parameter_descriptor_is_the_rule_the_yaml_reader_enforces(
    ros: Any, node_class: type
) -> None:
    """Values at and beyond each descriptor's bounds (element 0 of an array): the core's YAML
    reader accepts exactly what the ROS descriptor allows, so the two cannot drift apart."""
    node = ros.add(node_class(context=ros.context))
    node_name, names, read = _core_reader(node_class)
    defaults = parameter_defaults(node_name)
    for name in names:
        (descriptor,) = node.describe_parameters([name])
        block = name.split(".")[0] if "." in name else None

        def accepted(value: Any, name: str = name, block: str | None = block) -> bool:
            values = {n: defaults[n] for n in names if block is None or n.startswith(f"{block}.")}
            if block is not None:
                values.update({n: defaults[n] for n in names if "." not in n})
            default = defaults[name]
            values[name] = [value, *default[1:]] if isinstance(default, list) else value
            try:
                read(values)
            except (PlannerConfigError, GainError):
                return False
            return True

        default = defaults[name]
        assert accepted(default[0] if isinstance(default, list) else default), name
        constraints = descriptor.additional_constraints
        if constraints.startswith("one of: "):
            for word in constraints.removeprefix("one of: ").split(", "):
                assert accepted(word), (name, word)
            assert not accepted("no_such_word"), name
            continue
        if descriptor.type == ParameterType.PARAMETER_STRING:
            assert not accepted(""), name
            continue
        if descriptor.type == ParameterType.PARAMETER_BOOL:
            assert accepted(True) and accepted(False), name
            assert not accepted(1.0) and not accepted("true"), name
            continue
        assert not accepted(math.nan), name
        (bounds,) = descriptor.floating_point_range
        if math.isfinite(bounds.from_value):
            assert accepted(bounds.from_value) == ("> " not in constraints), name
            assert not accepted(bounds.from_value - 0.5), name
        else:
            assert accepted(-1e6), name
        if math.isfinite(bounds.to_value):
            assert accepted(bounds.to_value) == ("< " not in constraints), name
            assert not accepted(bounds.to_value + 0.5), name
        else:
            assert accepted(1e6), name
