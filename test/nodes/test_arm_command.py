"""`uvms arm`: the planner's and controller's ~/arm from a machine without ros2cli."""

from __future__ import annotations

import io
import threading
from typing import Any

import pytest

from uvms_bringup.arm import arm
from uvms_bringup.cli import main
from uvms_controller.node import ControllerNode


def _call_while_spinning(ros: Any, *args: Any) -> tuple[int, str]:
    """arm(*args) in a thread (its own context), the node spun here; its code and line."""
    out = io.StringIO()
    result: list[int] = []
    caller = threading.Thread(target=lambda: result.append(arm(*args, stream=out)))
    caller.start()
    ros.spin_until(lambda: not caller.is_alive(), 30.0, "uvms arm to return")
    return result[0], out.getvalue()


def test_uvms_arm_arms_and_disarms_the_controller_over_the_graph(ros, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros.domain_id))
    controller = ros.add(ControllerNode(context=ros.context))
    assert not controller._armed
    code, line = _call_while_spinning(ros, "controller", True, 20.0)
    assert (code, controller._armed) == (0, True), line
    assert line.strip() == "uvms arm: /uvms_controller/arm: armed"
    code, line = _call_while_spinning(ros, "controller", False, 20.0)
    assert (code, controller._armed) == (0, False), line


def test_uvms_arm_without_the_node_fails_in_one_line(ros, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros.domain_id))
    code, line = _call_while_spinning(ros, "planner", True, 0.5)
    assert code == 1
    assert line.strip().startswith("uvms arm: no /uvms_planner/arm service within 0.5 s")


@pytest.mark.parametrize("timeout", ["nan", "0", "-1"])
def test_uvms_arm_refuses_a_meaningless_timeout(timeout, capsys):
    assert main(["arm", "controller", "on", "--timeout", timeout]) == 2
    assert "--timeout must be finite and > 0" in capsys.readouterr().err
