"""The real-time plant's stepping thread: it ends the run through the executor, and a failure
inside a tick aborts the run (exit code 1, ERROR on /diagnostics) instead of hanging it. Its
start-up: the clock held at 0 until the graph hears the plant (or the start-up timeout), so that
a loop of planner and controller on that clock is controlled from its first control period."""

from __future__ import annotations

import os
import signal
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.topics import CLOCK, JOINT_STATES, ODOMETRY
from uvms_controller.node import ControllerNode
from uvms_planner.node import PlannerNode
from uvms_plant.node import ABORTED_EXIT_CODE, PlantNode
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher
from uvms_ros.matching import stamp_key
from uvms_ros.process import START_SIGNAL

REALTIME = [Parameter("mode", value="realtime"), Parameter("realtime_priority", value=0)]


def _plant(ros: Any, duration_s: float, *overrides: Parameter) -> PlantNode:
    """A real-time plant; unless overridden its clock starts at once (no graph to wait for)."""
    return ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                *REALTIME,
                Parameter("duration_s", value=duration_s),
                Parameter("start_when_heard", value=False),
                *overrides,
            ],
        )
    )


def test_a_realtime_run_nobody_hears_holds_its_clock_at_0_then_finishes_with_exit_code_0(
    ros: Any,
) -> None:
    """Held until the start-up timeout (no controller answers), then the clock runs to t_N and
    the run ends through the executor."""
    listener = ros.listen("odometry")
    plant = _plant(
        ros,
        0.3,
        Parameter("start_when_heard", value=True),
        Parameter("startup_timeout_s", value=0.5),
    )

    ros.spin_until(plant.done.done, 20.0, "the run to end")

    assert plant.done.result() == 0

    def reported(message: str) -> bool:
        status = listener.last_status("uvms_plant")
        return status is not None and status.message == message

    ros.spin_until(lambda: reported(diag.FINISHED), 5.0, "'finished' on /diagnostics")
    ros.spin_until(lambda: 300_000_000 in listener.by_stamp("odometry"), 5.0, "the last state")
    stamps = [stamp_key(msg.header.stamp) for msg in listener.messages["odometry"]]
    held = stamps[: stamps.index(next(t for t in stamps if t > 0))]
    assert len(held) >= 5 and set(held) == {0}  # step 0 every control period while held
    assert sorted(set(stamps))[-1] == 300_000_000  # t_0 .. t_N published, then the end
    assert not plant._pacing.is_alive()

    def warned(status: Any) -> bool:
        return "clock started after" in status.message and "no command publisher" in status.message

    assert listener.has_status("uvms_plant", warned)


def test_a_plant_started_on_signal_holds_its_clock_past_its_startup_timeout_until_the_signal(
    ros: Any,
) -> None:
    """start_on_signal (uvms run's, the recorder heard the plant): the start-up timeout without
    the graph does not start the clock, START_SIGNAL does (with the timeout's warning)."""
    listener = ros.listen("odometry")
    previous = signal.getsignal(START_SIGNAL)
    try:
        plant = _plant(
            ros,
            0.1,
            Parameter("start_when_heard", value=True),
            Parameter("start_on_signal", value=True),
            Parameter("startup_timeout_s", value=0.2),
        )
        # 50 held control periods of step 0: at least 0.5 s of wall time, past the timeout
        ros.spin_until(lambda: len(listener.messages["odometry"]) >= 50, 20.0, "50 states")
        assert plant._realtime.held
        assert {stamp_key(msg.header.stamp) for msg in listener.messages["odometry"]} == {0}
        os.kill(os.getpid(), START_SIGNAL)
        ros.spin_until(plant.done.done, 20.0, "the run to end")
    finally:
        signal.signal(START_SIGNAL, previous)
    assert plant.done.result() == 0
    ros.spin_until(lambda: 100_000_000 in listener.by_stamp("odometry"), 5.0, "the last state")

    def warned(status: Any) -> bool:
        message = status.message
        return f"clock started on {START_SIGNAL.name} after" in message and "no command" in message

    assert listener.has_status("uvms_plant", warned)


def test_a_realtime_planner_reports_its_inputs_matched_at_once(ros: Any) -> None:
    """input_publishers (the reader's side, which uvms run waits for before it releases the
    plant's clock): 0 while no state is published, reported as 1 as soon as it is, not at the
    next periodic report."""
    listener = ros.listen("odometry")
    overrides = [*REALTIME, Parameter("use_sim_time", value=True)]
    slow = Parameter("diagnostics_period_s", value=600.0)  # no periodic report within the test
    planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=[*overrides, slow]))

    def inputs_matched() -> str | None:
        status = listener.last_status("uvms_planner")
        values = {kv.key: kv.value for kv in status.values} if status is not None else {}
        return values.get(diag.INPUT_PUBLISHERS)

    ros.spin_until(lambda: planner._values()[diag.INPUT_PUBLISHERS] == 0, 5.0, "0 matched")
    source = ros.add(Node("test_state_source", context=ros.context))
    for topic in (CLOCK, ODOMETRY, JOINT_STATES):
        publisher(source, topic)
    ros.spin_until(lambda: inputs_matched() == "1", 20.0, "input_publishers 1")


def test_an_error_inside_a_tick_aborts_the_run_naming_it(ros: Any) -> None:
    listener = ros.listen("odometry")
    plant = _plant(ros, duration_s=5.0)

    def diverge(*_: Any) -> Any:
        raise FloatingPointError("state not finite")

    plant._sim.advance = diverge  # the next tick's integration fails
    ros.spin_until(plant.done.done, 10.0, "the run to abort")

    assert plant.done.result() == ABORTED_EXIT_CODE

    def aborted() -> bool:
        status = listener.last_status("uvms_plant")
        return status is not None and diag.status_level(status) == diag.Level.ERROR

    ros.spin_until(aborted, 5.0, "ERROR on /diagnostics")
    status = listener.last_status("uvms_plant")
    assert "real-time stepping failed" in status.message and "state not finite" in status.message
    assert not plant._pacing.is_alive()


def test_a_realtime_loop_on_the_plants_clock_is_controlled_from_its_first_periods(
    ros: Any,
) -> None:
    """Plant, planner and controller (use_sim_time): the clock starts once they hear each other,
    the first command acts within a few control periods, and no input was refused as ahead of a
    clock that had not started."""
    listener = ros.listen("plant/thrusters")
    on_sim_time = [*REALTIME, Parameter("use_sim_time", value=True)]
    ros.add(PlannerNode(context=ros.context, parameter_overrides=on_sim_time))
    controller = ros.add(
        ControllerNode(
            context=ros.context,
            parameter_overrides=[*on_sim_time, Parameter("auto_arm", value=True)],
        )
    )
    plant = _plant(
        ros,
        1.0,
        Parameter("start_when_heard", value=True),
        Parameter("startup_timeout_s", value=0.0),  # waits for the graph however long it takes
    )

    ros.spin_until(plant.done.done, 60.0, "the run to end")

    assert plant.done.result() == 0
    thrust = listener.by_stamp("plant/thrusters")
    acting = sorted(t for t, msg in thrust.items() if np.any(np.asarray(msg.effort) != 0.0))
    assert acting, "no command ever acted"
    assert acting[0] < 0.5e9  # the start-up took 2.6 s of the clock before (issue 9)
    assert controller._rejected == 0, controller._last_rejection
