"""Planner and controller in real time against the bridge double (separate processes, recorded).

The double publishes odometry at 50 Hz, 20 ms after sampling, and joint_states at 100 Hz sampled
3.7 ms apart from it, so no two inputs share a stamp. Each test reads the recorded bag back.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from uvms_analysis.bag import read_messages
from uvms_bringup.double_rig import RigSpec, delay_aware_c1_gains, run_against_double

CONTROL_PERIOD_S = 0.01  # paper_arc's 100 Hz
EE_POSE_RATE_HZ = 100.0  # the double's default
ODOMETRY_TIMEOUT_S = 0.1
DRIVERS = (
    "--odometry-rate-hz", "50", "--odometry-delay-s", "0.02",
    "--joint-states-rate-hz", "100", "--joint-states-offset-s", "0.0037",
    "--noise-position-m", "0.0005", "--noise-attitude-rad", "0.0005",
    "--noise-velocity-m-s", "0.002", "--noise-angular-velocity-rad-s", "0.002",
    "--noise-joint-position-rad", "0.0002", "--noise-joint-velocity-rad-s", "0.001",
    "--seed", "3", "--realtime-priority", "50",
)  # fmt: skip


def _run(tmp_path: Path, duration_s: float, *extra: str, **controller: object):
    return run_against_double(
        RigSpec(
            out=tmp_path / "run",
            duration_s=duration_s,
            double_options=(*DRIVERS, *extra),
            controller={"odometry_timeout_s": ODOMETRY_TIMEOUT_S, **controller},
        )
    )


def _series(by_topic, topic, value):
    pairs = sorted((stamp / 1e9, value(msg)) for stamp, msg in by_topic.get(topic, []))
    return np.array([t for t, _ in pairs]), np.array([v for _, v in pairs])


def _wrench(msg):
    w = msg.wrench
    return [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]


def test_the_loop_closes_with_separate_stamps_and_delayed_odometry(tmp_path):
    """The loop through the double, odometry 50 Hz and 20 ms late, on the delay-aware gains
    (delay compensation off, the default). Measured (12 s, the 2-core machine shared with other
    sessions' work, load 7-12): EE RMS 7.7, 8.0, 8.2, 8.2, 9.3, 10.5 mm, max |pitch| 2.6-5.3 deg;
    with two more CPU-bound processes 7.9, 8.0, 10.7 mm. Before the middleware's threads had the
    node's priority and a short failsafe spell resumed the controller, one run in six was lost
    at load 8-10 (48 mm, 58 deg) and two CPU hogs lost every run (405, 470 mm). On the default
    gains (K = 140 1/s) earlier runs gave 78 and 117 mm; the library loop with the double's model
    21 mm, 45 deg (12 s): at this delay they have no phase margin left."""
    duration = 12.0
    result = _run(tmp_path, duration, **delay_aware_c1_gains())
    metrics = result.metrics
    print(metrics, result.controller_status, result.double_output)
    # The bag holds the run from the double's start (the rig starts it once the recorder hears
    # it; before, bags held 895-1199 of the 1200 true EE poses) to its end.
    by_topic = read_messages(result.bag).by_topic
    started = int(re.search(r"started at (\d+) ns", result.double_output).group(1)) / 1e9
    for topic in ("odometry", "plant/ee_pose"):
        first = min(stamp for stamp, _ in by_topic[topic]) / 1e9
        assert 0.0 <= first - started <= 2 * CONTROL_PERIOD_S, (topic, first - started)
    published = int(re.search(r"plant/ee_pose (\d+)", result.double_output).group(1))
    print("EE poses recorded:", len(by_topic["plant/ee_pose"]), "of", published)
    assert len(by_topic["plant/ee_pose"]) == published == round(duration * EE_POSE_RATE_HZ)
    assert metrics["non_finite_commands"] == 0
    assert metrics["answered_rate"] >= 0.95
    assert metrics["pairs"] > 500
    assert metrics["ee_rms_m"] < 0.02
    assert metrics["max_abs_pitch_deg"] < 20.0


def test_failsafe_within_two_periods_of_the_state_stopping_and_recovery(tmp_path):
    gap_start, gap = 6.0, 1.5
    # on the delay-aware gains: on the defaults the loop through this delay is a limit cycle
    # with the wrench at its limits (the test above), and a lost loop is not what is tested here
    result = _run(
        tmp_path, 12.0, "--odometry-gap", str(gap_start), str(gap), **delay_aware_c1_gains()
    )
    by_topic = read_messages(result.bag).by_topic
    t_odom, _ = _series(by_topic, "odometry", lambda m: 0)
    steps = np.diff(t_odom)
    hole = int(np.argmax(steps))
    assert steps[hole] > gap - 0.1, "the double's odometry gap is not in the bag"
    last, back = t_odom[hole], t_odom[hole + 1]
    t_cmd, wrench = _series(by_topic, "controller/wrench", _wrench)
    zero = np.all(wrench == 0.0, axis=1)
    stale_at = last + ODOMETRY_TIMEOUT_S
    during = (t_cmd > stale_at + 2 * CONTROL_PERIOD_S) & (t_cmd < back)
    assert during.any() and zero[during].all(), "commands during the gap are not the failsafe"
    first_failsafe = t_cmd[(t_cmd > last) & zero][0]
    assert first_failsafe <= stale_at + 2 * CONTROL_PERIOD_S + 1e-3
    before = (t_cmd > last - 1.0) & (t_cmd < stale_at - CONTROL_PERIOD_S)
    assert not zero[before].any(), "failsafe before the odometry went stale"
    recovered = t_cmd[(t_cmd > back) & ~zero][0]
    assert recovered <= back + 0.1, "the failsafe did not end when the odometry returned"
    after = (t_cmd > back + 0.1) & (t_cmd < t_odom[-1])  # not past the double's end
    assert after.sum() > 100 and zero[after].mean() < 0.02, "no recovery after the gap"


def test_a_nan_state_is_rejected_and_nothing_non_finite_comes_back(tmp_path):
    # the delay-aware gains, as above (on the defaults a clean-clone suite saw the loop lost,
    # the wrench at its limits, and failsafe periods 0.5-2.5 s after the NaN)
    result = _run(tmp_path, 8.0, "--nan-odometry-at", "4.0", **delay_aware_c1_gains())
    by_topic = read_messages(result.bag).by_topic
    _, x = _series(by_topic, "odometry", lambda m: m.pose.pose.position.x)
    assert np.isnan(x).sum() == 1, "the double's NaN odometry is not in the bag"
    assert result.metrics["non_finite_commands"] == 0
    for topic in ("planner/vehicle_reference", "planner/ee_reference"):
        _, pose = _series(
            by_topic, topic, lambda m: [m.pose.pose.position.x, m.twist.twist.linear.x]
        )
        assert np.isfinite(pose).all(), topic
    assert int(result.controller_status.get("rejected_messages", "0")) >= 1
    t_cmd, wrench = _series(by_topic, "controller/wrench", _wrench)
    t_nan = next(s / 1e9 for s, m in by_topic["odometry"] if np.isnan(m.pose.pose.position.x))
    after = (t_cmd > t_nan + 0.5) & (t_cmd < t_nan + 2.5)
    assert after.sum() > 150 and np.any(wrench[after] != 0.0, axis=1).all(), "loop not kept"


ENU_NODES = {"frame_convention": "enu", "world_frame_id": "odom", "body_frame_id": "base_link"}


def test_the_loop_closes_with_the_double_speaking_rep_103_enu_flu(tmp_path):
    """The double in ENU/FLU (odom, base_link), planner and controller converting at the wire:
    the odometry and the wrench in the bag are REP-103, and the loop runs on them."""
    result = run_against_double(
        RigSpec(
            out=tmp_path / "run",
            duration_s=8.0,
            double_options=(*DRIVERS, "--frame-convention", "enu"),
            planner=ENU_NODES,
            controller={"odometry_timeout_s": ODOMETRY_TIMEOUT_S, **ENU_NODES},
        )
    )
    metrics = result.metrics
    print(metrics, result.controller_status, result.double_output)
    by_topic = read_messages(result.bag).by_topic
    odometry = [m for _, m in by_topic["odometry"]]
    # held until heard, the double's odometry is in the bag from its start (measured: all of
    # it, 5 runs; unheld, the recorder lost 1 to 150 of 249 messages, up to 3.0 s)
    published = int(result.double_output.split("published odometry ")[1].split(",")[0])
    assert published - len(odometry) <= 5, "the recorder did not hear the double from its start"
    assert {(m.header.frame_id, m.child_frame_id) for m in odometry} == {("odom", "base_link")}
    assert odometry[0].pose.pose.position.z > 0.0 or odometry[0].pose.pose.position.z < 0.0
    wrenches = [m for _, m in by_topic["controller/wrench"]]
    assert {m.header.frame_id for m in wrenches} == {"base_link"}
    assert int(result.controller_status.get("rejected_messages", "0")) == 0
    assert metrics["non_finite_commands"] == 0
    assert metrics["answered_rate"] >= 0.9
    t_odom, _ = _series(by_topic, "odometry", lambda m: 0)
    t_cmd, wrench = _series(by_topic, "controller/wrench", _wrench)
    controlled = np.any(wrench != 0.0, axis=1)
    first = t_cmd[controlled][0]
    # Measured 0.03-0.05 s, NED as ENU. Before the rig held the double until the graph heard
    # it, recorder, planner and controller each heard it 0-3.0 s late (DDS discovery, NED as
    # ENU): the delay measured here ranged from -0.4 to 3.0 s (bridge_double, "Start-up").
    assert first - t_odom[0] < 0.5, "no control within 0.5 s of the first odometry"
    late = (t_cmd > first) & (t_cmd < t_odom[-1])  # not the failsafe after the double's end
    assert late.sum() > 300 and controlled[late].mean() > 0.98
    # The same rig in NED, measured once beside it (load ~4 on 2 cores): EE RMS 0.37 m, max
    # |pitch| 56 deg (the untuned delayed loop of the xfail test above); ENU gave 0.35 m, 50 deg.
    # A sign error at the wire drives the vehicle away within seconds, far beyond this bound.
    assert metrics["ee_rms_m"] < 0.5, "the ENU loop does not track as the NED one does"


def _ee_references(by_topic):
    """(stamps [s], p_d (N, 3), R_d (N, 3, 3)) of planner/ee_reference, in stamp order."""
    from uvms_model.frames import rotation_from_quaternion

    messages = sorted(by_topic["planner/ee_reference"], key=lambda pair: pair[0])
    poses = [m.pose.pose for _, m in messages]
    return (
        np.array([stamp / 1e9 for stamp, _ in messages]),
        np.array([[p.position.x, p.position.y, p.position.z] for p in poses]),
        np.array(
            [
                rotation_from_quaternion(
                    [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
                )
                for p in poses
            ]
        ),
    )


START_YAW_DEG = 60.0
HARDWARE = ("--thruster-input", "pwm", "--joint-effort-array")  # the drivers' own forms
PROMPT = ("--odometry-rate-hz", "100", "--odometry-delay-s", "0.0")  # later options win
AWAY = ("--start-position-m", "1.5", "-2.0", "0.8", "--start-yaw-deg", str(START_YAW_DEG))


def test_pwm_in_enu_from_wherever_the_vehicle_is_tracks_as_the_ned_wrench_loop(tmp_path):
    """Issue 10's "done when": the double in ENU/FLU taking T200 PWM per thruster (and the arm's
    torques as the ros2_control Float64MultiArray), the vehicle started with its EE more than
    2 m from the path's start A and turned by 60°, the planner placing the article's path at the
    EE when it starts (trajectory_anchor: ee_at_arming); beside it the NED wrench interface from
    the same start. The anchored path is the arc moved and turned (to 1 mm), and the EE follows
    it about as well as the NED wrench loop does."""
    from uvms_model.scenario import load_scenario, scenario_path
    from uvms_planner.trajectory import AnchoredTrajectory, trajectory_from_config

    duration = 16.0
    anchored = {"trajectory_anchor": "ee_at_arming"}
    ned = run_against_double(
        RigSpec(
            out=tmp_path / "ned" / "run",
            duration_s=duration,
            double_options=(*DRIVERS, *PROMPT, *AWAY),
            planner=anchored,
            controller={"odometry_timeout_s": ODOMETRY_TIMEOUT_S},
        )
    )
    pwm = run_against_double(
        RigSpec(
            out=tmp_path / "pwm" / "run",
            duration_s=duration,
            double_options=(*DRIVERS, *PROMPT, "--frame-convention", "enu", *HARDWARE, *AWAY),
            planner={**ENU_NODES, **anchored},
            controller={
                "odometry_timeout_s": ODOMETRY_TIMEOUT_S,
                "thruster_output": "pwm",
                "joint_effort_array": True,
                **ENU_NODES,
            },
        )
    )
    print("NED wrench:", ned.metrics, "\nENU PWM anchored:", pwm.metrics, pwm.double_output)
    assert "commands refused" in pwm.double_output and " 0 commands refused" in pwm.double_output
    for result in (ned, pwm):
        assert result.metrics["non_finite_commands"] == 0
        assert result.metrics["answered_rate"] >= 0.9
    by_topic = read_messages(pwm.bag).by_topic

    # The path starts at the EE where the double holds it, far from A ...
    scenario = load_scenario(scenario_path("paper_arc"))
    point_a = np.array(scenario.trajectory["start_m"])
    t_ref, p_d, R_d = _ee_references(by_topic)
    t_true, p_true = _series(
        by_topic, "plant/ee_pose", lambda m: [getattr(m.pose.position, k) for k in "xyz"]
    )
    # the true EE when the path starts (the recorder may hear the double's first poses late:
    # the first one recorded was 3.8 cm away, once in a full suite)
    at_start = int(np.argmin(np.abs(t_true - t_ref[0])))
    assert abs(t_true[at_start] - t_ref[0]) < 0.25, "no true EE pose recorded at the path's start"
    np.testing.assert_allclose(p_d[0], p_true[at_start], atol=0.01)
    assert np.linalg.norm(p_d[0] - point_a) > 2.0
    # ... and is the arc moved there and turned by the vehicle's 60°, at the planner's times.
    arc = trajectory_from_config(dict(scenario.trajectory), R_d[0])
    expected = AnchoredTrajectory(arc, p_d[0], R_d[0], np.radians(START_YAW_DEG))
    along = expected.sample_many(t_ref - t_ref[0]).p
    assert np.max(np.linalg.norm(p_d - along, axis=1)) < 1e-3
    assert np.linalg.norm(p_d[-1] - p_d[0]) > 0.5, "the run is too short to show the path"

    # Tracking as the NED wrench interface tracks from the same start. Measured on this 2-core
    # machine under load 10-16 (16 s runs, EE RMS NED wrench / ENU PWM): 0.008 / 0.144,
    # 0.078 / 0.140 m; alone in a batch: NED wrench 0.043, 0.012; ENU wrench 0.035; NED PWM
    # 0.082, 0.123; ENU PWM 0.059, 0.023, 0.109 m; with the joint array, load ~10: 0.005 /
    # 0.009 m (EE max 0.016 / 0.046 m) (the real-time loop is near a limit cycle and
    # varies with the load, issue 9; per thruster the saturation is the allocation's, not the
    # double's per-axis box). Two thrusters swapped in the double (a wrong channel order):
    # 0.20 m RMS, 0.74 m max beside 0.005 m NED (and 0.43 / 1.43 m with 20 ms delayed odometry):
    # the bound catches it, by a small margin; a heavily loaded machine came close from below.
    assert pwm.metrics["ee_rms_m"] < 2.0 * ned.metrics["ee_rms_m"] + 0.15
    assert pwm.metrics["ee_max_m"] < 1.0


def test_a_double_nobody_hears_is_never_started_and_the_rig_says_what_is_missing(
    tmp_path, monkeypatch
):
    """The double's odometry remapped away from the graph: the rig does not send the start
    (the double publishes nothing) and fails in one line naming the topic and the deaf nodes."""
    import pytest

    from uvms_bringup import double_rig
    from uvms_bringup.runner import RunError

    monkeypatch.setattr(double_rig, "STARTUP_TIMEOUT_S", 10.0)
    with pytest.raises(RunError) as raised:
        _run(tmp_path, 2.0, "--ros-args", "-r", "odometry:=elsewhere")
    message = str(raised.value)
    assert "\n" not in message
    assert message.endswith(
        "hear the double: not matched /odometry; the planner and the controller report an "
        "input without a publisher"
    ), message
    log = (tmp_path / "run" / "logs" / "double.log").read_text()
    assert "started at None ns" in log and "published odometry 0, joint_states 0" in log, log
