"""Plant, planner and controller in lockstep on one executor (ARCHITECTURE.md 4).

Reads back what the nodes published: the EE follows the reference, one state per step, the
run ends with the plant's "finished" report, and two runs publish identical messages.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter

from msg_defs.convert import ee_pose_from_msg, tau_from_messages
from msg_defs.topics import OPTIONAL, last_published_step
from uvms_controller.node import ControllerNode
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.node import PlannerNode
from uvms_plant.node import PlantNode
from uvms_ros import diagnostics as diag
from uvms_ros.matching import stamp_key

RATE_HZ = 100.0
DT_NS = 10_000_000
RECORDED = (
    "plant/ee_pose",
    "planner/ee_reference",
    "controller/wrench",
    "controller/joint_effort",
    "odometry",
    "/clock",
)


def values(status: Any) -> dict[str, str]:
    return diag.status_values(status)


def run_lockstep(
    ros: Any, duration_s: float, every: int = 1, topics: tuple[str, ...] = RECORDED
) -> tuple[PlantNode, Any]:
    """Run the three nodes for ``duration_s`` of simulated time (the optional topics every
    ``every`` steps); return the plant and the listener of ``topics`` once the last step's
    messages have arrived."""
    listener = ros.listen(*topics)
    plant = ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("duration_s", value=duration_s),
                Parameter("exit_on_finish", value=False),
                Parameter("ground_truth_every", value=every),
            ],
        )
    )
    internals = Parameter("internals_every", value=every)
    ros.add(PlannerNode(context=ros.context, parameter_overrides=[internals]))
    ros.add(
        ControllerNode(
            context=ros.context,
            parameter_overrides=[Parameter("auto_arm", value=True), internals],
        )
    )
    ros.spin_until(plant.done.done, timeout=60.0, what="the end of the run")
    steps = round(duration_s * RATE_HZ)
    last: dict[str, int | None] = {}  # the stamp of each topic's last message (None: none)
    for name in (t for t in topics if t != "/clock"):  # a Clock has no header
        k = last_published_step(steps, every if name in OPTIONAL else 1)
        last[name] = None if k is None else k * DT_NS
    ros.spin_until(
        lambda: (
            all(stamp is None or stamp in listener.by_stamp(n) for n, stamp in last.items())
            and listener.has_status("uvms_plant", diag.run_finished)
        ),
        timeout=10.0,
        what="the last step's messages",
    )
    return plant, listener


@pytest.mark.slow
def test_three_nodes_track_the_ee_reference_for_two_seconds_of_paper_arc(ros: Any) -> None:
    plant, listener = run_lockstep(ros, duration_s=2.0)
    assert plant.done.result() == 0

    steps = round(2.0 * RATE_HZ)
    expected = [k * DT_NS for k in range(steps + 1)]
    ee_pose = listener.by_stamp("plant/ee_pose")
    ee_reference = listener.by_stamp("planner/ee_reference")
    assert sorted(ee_pose) == expected
    # One message per step; only step 0 may repeat (re-published until the first command).
    published = [stamp_key(m.header.stamp) for m in listener.messages["plant/ee_pose"]]
    assert [key for key in published if key > 0] == expected[1:]
    assert sorted(ee_reference) == expected
    assert sorted(listener.by_stamp("controller/wrench")) == expected

    errors = []
    for key in expected:
        p_ee, _ = ee_pose_from_msg(ee_pose[key])
        position = ee_reference[key].pose.pose.position
        errors.append(np.linalg.norm(p_ee - [position.x, position.y, position.z]))
    assert max(errors) < 0.02, f"EE error up to {max(errors):.4f} m"

    finished = listener.last_status("uvms_plant")
    assert diag.run_finished(finished)
    assert values(finished)[diag.STEPS] == str(steps)
    assert values(finished)[diag.MISSED_STEPS] == "0"
    clocks = [stamp_key(m.clock) for m in listener.messages["/clock"]]
    assert clocks[-1] == steps * DT_NS
    assert clocks == sorted(clocks)


@pytest.mark.slow
def test_lockstep_runs_publish_identical_messages(ros: Any) -> None:
    _, first = run_lockstep(ros, duration_s=0.3)
    ros.restart()
    _, second = run_lockstep(ros, duration_s=0.3)
    joints = load_scenario(scenario_path("paper_arc")).description.arm_joints
    for run in (first, second):
        assert len(run.by_stamp("controller/wrench")) == 31
    for key, msg in first.by_stamp("plant/ee_pose").items():
        assert second.by_stamp("plant/ee_pose")[key] == msg
    for key, wrench in first.by_stamp("controller/wrench").items():
        tau_first = tau_from_messages(
            wrench, first.by_stamp("controller/joint_effort")[key], joints
        )
        tau_second = tau_from_messages(
            second.by_stamp("controller/wrench")[key],
            second.by_stamp("controller/joint_effort")[key],
            joints,
        )
        assert np.array_equal(tau_first, tau_second)
    assert first.by_stamp("odometry") == second.by_stamp("odometry")


@pytest.mark.slow
def test_a_lighter_step_leaves_the_control_loop_as_it_is(ros: Any) -> None:
    """The optional topics every 4 steps or never (ground_truth_every, internals_every): the
    same state and commands as with every step; the optional topics at steps 0, 4, 8, ... only,
    equal to the full run's there; with 0 no node publishes them at all."""
    loop = ("odometry", "joint_states", "planner/ee_reference", "controller/wrench")
    optional = ("plant/ee_pose", "plant/disturbance", "planner/internals", "controller/internals")
    runs = {}
    for every in (1, 4, 0):
        plant, runs[every] = run_lockstep(ros, 0.3, every, (*loop, *optional))
        if every == 0:
            for name in optional:
                assert plant.count_publishers(name) == 0, name
        ros.restart()
    full = runs[1]
    for every, run in runs.items():
        for name in loop:
            assert run.by_stamp(name) == full.by_stamp(name), (every, name)
        for name in optional:
            expected = {
                k: m for k, m in full.by_stamp(name).items() if every and k % (4 * DT_NS) == 0
            }
            assert run.by_stamp(name) == (full.by_stamp(name) if every == 1 else expected)
    assert sorted(runs[4].by_stamp("controller/internals")) == [k * DT_NS for k in range(0, 31, 4)]


def test_plant_without_answers_counts_missed_steps_and_gives_the_run_up(ros: Any) -> None:
    listener = ros.listen("odometry")
    plant = ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("startup_timeout_s", value=0.3),
                Parameter("step_timeout_s", value=0.1),
                Parameter("max_missed_steps", value=3),
                Parameter("exit_on_finish", value=False),
            ],
        )
    )
    ros.spin_until(plant.done.done, timeout=10.0, what="the plant to give up")
    assert plant.done.result() == 1
    ros.spin_until(
        lambda: listener.has_status("uvms_plant", diag.run_aborted), 5.0, "the aborted report"
    )
    aborted = listener.last_status("uvms_plant")
    assert values(aborted)[diag.MISSED_STEPS] == "3"
    assert "3 missed steps" in aborted.message
    assert listener.has_status(
        "uvms_plant",
        lambda s: diag.status_level(s) == diag.Level.ERROR and "failsafe" in s.message,
    )
    # The failsafe steps were integrated: states of t = 0.01 s and 0.02 s were published.
    ros.spin_until(lambda: 2 * DT_NS in listener.by_stamp("odometry"), 5.0, "the third state")
