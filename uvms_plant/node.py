"""ROS 2 shell of the plant: the true-model simulator, stepped in lockstep or in real time.

Lockstep (``mode: lockstep``, ARCHITECTURE.md 4, uvms_plant.lockstep), the same order as
uvms_bringup.closed_loop: step k (t_k = k dt, dt the scenario's control period) publishes
/clock = t_k, then ``odometry`` and ``joint_states`` stamped t_k (the measured state: the true one
plus the scenario's sensor noise; the joint effort is the torque applied over the last period),
then ``plant/thrusters`` stamped t_k-1 (the forces that acted over [t_k-1, t_k]) and the ground
truth ``plant/ee_pose`` and ``plant/disturbance`` stamped t_k (after the state, so that in a graph
of processes this work overlaps the planner's). It waits for ``controller/wrench`` and
``controller/joint_effort`` stamped exactly t_k (other stamps are counted as ignored commands and
dropped; the command queues keep every sample, uvms_ros.endpoints.flood_proof_qos, so a flood of
them delays a real command but never displaces it), then integrates to t_k+1 with τ held. No
stamped value depends on the wall clock, so a scenario gives the same messages every run.

Before the first command, step 0 (/clock, state, ground truth) is re-published every
``republish_period_s``: discovery takes time, and the planner and controller answer a repeated
stamp with their cached answer, so a recording may hold step 0 more than once (keep the first
message of each stamp). A step whose commands have not come after ``step_timeout_s`` of wall time
(``startup_timeout_s`` for the first) is missed: logged, ERROR on /diagnostics, counted in
``missed_steps``, and integrated with the failsafe, zero wrench and zero joint torque (the joints
are not actively held: they move under gravity, buoyancy and damping). After
``max_missed_steps`` the run stops ("aborted").

At t_N >= the run's duration the plant publishes the final state, waits for its commands (so the
controller's last answer is recorded), publishes ``plant/thrusters`` at t_N, stops stepping and
reports "finished" with the step count on /diagnostics (uvms_ros.diagnostics). With
``exit_on_finish`` main() then waits for the subscribers' acknowledgements and exits 0 (1 after an
abort). On END_SIGNAL (SIGUSR2, uvms_ros.process: the runner's graceful stop, uvms_bringup.runner)
the step whose state was published last becomes the final one (LockstepStepper.end_here): its
commands are awaited and actuated, ``plant/thrusters`` is published at its stamp, and the run
finishes the same way, "finished" after the steps actually run, ``run_steps`` on /diagnostics
then equal to ``steps`` (a bag missing none of them counts no incomplete step,
uvms_analysis.run_record). In real time the next control instant becomes the final one
(RealtimeStepper.end_here: the period under way integrated to its end, its state, thrust and
ground truth published) and the run finishes there as at the end of its duration. The signal
is checked every 50 ms of wall time, in both modes on the executor thread.

Real time (``mode: realtime``, uvms_plant.realtime): a thread of its own ticks every plant step
on absolute wall-clock deadlines (uvms_plant.pacing; ``realtime_priority`` > 0 asks for
SCHED_FIFO, uvms_ros.scheduling): every control period it first publishes the state and the
ground truth of t_k, then each tick publishes /clock and integrates one plant step with the
latest command pair (zero-order hold). A command pair stamped more than ``command_timeout_s``
before the plant's clock (the simulated time it publishes on /clock) is never applied: refused on
arrival, or replaced by the failsafe once it grew that old (or none yet), and /diagnostics
reports STALE; a pair stamped more than ``future_stamp_tolerance_s`` ahead is refused. Refusals
are counted by reason. /diagnostics also reports the tick period jitter (p99 of |period − plant
step| over the last 6000 ticks) and the overruns (ticks skipped because one ran past the next).
Start-up (``start_when_heard``, the default): the clock is held at 0 (every control period
/clock 0, the initial state and its ground truth; nothing integrated, no failsafe counted) until
the graph hears the plant (uvms_plant.realtime.graph_hears, checked every 50 ms on the executor
thread): both command subscriptions matched with a publisher, and /clock, odometry and
joint_states matched with every subscription the graph lists, those of the nodes publishing the
commands among them. A planner and controller on use_sim_time step on timers of this clock, so a
clock that ran before they heard it spent its first seconds on the failsafe (2.6 s at a load of 6
on 2 cores, issue 9); held, it starts when they can answer, and runs on the wall clock from then
on. After ``startup_timeout_s`` without the graph it starts anyway (a WARN names what it lacked;
0 waits forever); ``start_when_heard: false`` starts it at once. With ``start_on_signal`` (set by
uvms run) it also waits, without a timeout of its own, for START_SIGNAL (SIGUSR1,
uvms_ros.process): the graph's check sees the plant's writers matched, not the recorder's
readers (DDS matches the two ends separately; one run's recorder heard the plant 2.9 s into its
clock), so the runner sends it once the recorder reports it heard every plant topic and planner
and controller their inputs matched (uvms_bringup.runner), and fails the run if that does not
come. The wall time of the "finished" line counts from the clock's start.

A lighter step (campaigns, msg_defs.topics.OPTIONAL): ``ground_truth_every`` N > 1 publishes the
ground truth (``plant/ee_pose``, ``plant/disturbance``) at steps 0, N, 2N, ... only, 0 never (no
publishers); the default 1, every step, is the article's runs. The control loop never reads it.

In both modes a state that diverges (not finite, or beyond the ``max_*`` bounds:
uvms_plant.divergence) stops the run before it is published: one line "aborted: diverged: ...",
ERROR on /diagnostics, exit code 1.

One single-threaded executor runs every callback. In real time the stepping thread integrates
the simulator, publishes the state and reads the latest command; it hands the end of the run
(or its own failure: the run then aborts, exit 1) and the changes of the command condition to
the executor thread through guard conditions, so /diagnostics and the node's state are written
by one thread. Nothing blocks in a callback, so lockstep cannot deadlock.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future

from msg_defs.convert import (
    MessageError,
    clock_msg,
    ee_pose_to_msg,
    nanoseconds_to_stamp,
    state_to_messages,
    tau_from_messages,
    thrusters_to_msg,
    wrench_to_msg,
)
from msg_defs.topics import (
    CLOCK,
    DIAGNOSTICS,
    GROUND_TRUTH,
    JOINT_EFFORT_COMMAND,
    JOINT_STATES,
    ODOMETRY,
    THRUSTERS,
    WRENCH_COMMAND,
    published_at,
)
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import optional_publisher, publisher, subscription
from uvms_ros.matching import StampMatcher, stamp_key
from uvms_ros.parameters import declare_node_parameters, load_scenario_parameter
from uvms_ros.process import END_SIGNAL, START_SIGNAL, on_request
from uvms_ros.scheduling import apply_scheduling
from uvms_ros.spin import run_node

from .divergence import DivergenceLimits
from .lockstep import (
    Aborted,
    Action,
    Finished,
    LockstepStepper,
    Missed,
    PublishStep,
    Republish,
    Started,
)
from .pacing import Pacer
from .parameters import NODE_NAME, PARAMETERS
from .realtime import Endpoint, RealtimeStepper, graph_hears
from .simulator import PlantSimulator

ABORTED_EXIT_CODE = 1
_NS = 1_000_000_000
_WATCH_PERIOD_S = 0.05  # wall-time period of the lockstep timeout check [s]
# Wall time to wait for the subscribers' acknowledgements before exiting [s]: a reader that lost
# samples (a starved recorder's shared-memory queue overflowed) gets them again only after the
# writer's next heartbeat (every 100 ms with config/dds/host_only.xml, 3 s by Fast DDS's default:
# 2 s was too short), and what it has not got when the plant leaves is lost. The wait ends as
# soon as every reader acknowledged.
_FLUSH_TIMEOUT_S = 20.0
_FLUSH_SLICE_S = 0.1
# Real time: how long a thread may hold the GIL before the stepping thread gets it back [s]
# (CPython's default of 5 ms is half a plant step).
_SWITCH_INTERVAL_S = 5e-4
_HELD = "clock held at 0 until the graph hears the plant"


class PlantNode(Node):
    """Publishes the simulated UVMS state and integrates it with the controller's commands."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)  # kwargs: context, parameter_overrides (tests)
        self._params = declare_node_parameters(self, NODE_NAME, PARAMETERS)
        p = self._params
        scenario = load_scenario_parameter(p["scenario"])
        self._sim = PlantSimulator.from_scenario(scenario)
        description = scenario.description
        self._joint_names = description.arm_joints
        self._thruster_names = tuple(thruster.name for thruster in description.thrusters)
        self._dt = scenario.control_period_s
        self._dt_ns = round(self._dt * _NS)
        duration = p["duration_s"] or scenario.duration_s
        steps_total = round(duration / self._dt)
        limits = DivergenceLimits(
            p["max_position_offset_m"],
            p["max_linear_speed_m_s"],
            p["max_angular_speed_rad_s"],
            p["max_joint_rate_rad_s"],
        )
        self._lockstep = p["mode"] == "lockstep"
        self.exit_on_finish: bool = p["exit_on_finish"]
        self.done: Future = Future()
        """Completed with the exit code (0 finished, 1 aborted) when the run is over."""

        self._finished = False
        self._state_msgs: tuple[Any, ...] = ()  # clock, odometry, joint_states last published
        self._truth_msgs: tuple[Any, ...] = ()  # ee_pose, disturbance last published
        self._run_start = time.monotonic()  # real time: wall time of the start
        self._rejected = 0
        self._last_rejection = ""

        self._clock_pub = publisher(self, CLOCK)
        self._odometry_pub = publisher(self, ODOMETRY)
        self._joints_pub = publisher(self, JOINT_STATES)
        self._truth_every: int = p["ground_truth_every"]
        self._truth_pubs = tuple(
            pub
            for pub in (optional_publisher(self, t, self._truth_every) for t in GROUND_TRUTH)
            if pub is not None
        )
        self._thrusters_pub = publisher(self, THRUSTERS)
        self._diagnostics_pub = publisher(self, DIAGNOSTICS)
        self._command_subs = (
            subscription(self, WRENCH_COMMAND, self._on_wrench, flood_proof=True),
            subscription(self, JOINT_EFFORT_COMMAND, self._on_joint_effort, flood_proof=True),
        )
        self._health = diag.Health(
            self.get_name(), self._diagnostics_pub.publish, self._stamp, self._values
        )
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["diagnostics_period_s"], self._health.report_period, clock=steady)

        self._end_requested = on_request(END_SIGNAL)  # before step 0: the runner may send it
        if self._lockstep:
            self._stepper = LockstepStepper(self._sim, self._dt, steps_total, p, limits)
            self._run(self._stepper.start())
            self.create_timer(_WATCH_PERIOD_S, self._watch_lockstep, clock=steady)
            self._health.set_condition(diag.Level.OK, "waiting for the first commands")
            self.get_logger().info(
                f"lockstep: {steps_total} steps of {self._dt} s of '{scenario.name}', "
                "waiting for the first commands"
            )
        else:
            held = p["start_when_heard"]
            self._realtime = RealtimeStepper(
                self._sim, self._dt, steps_total, p, limits, held=held
            )
            self._matcher = StampMatcher(2)
            # The plant steps in its own thread on absolute deadlines (uvms_plant.pacing): an
            # executor timer fires late whenever a callback runs, and every delay shifts it.
            self._pacer = Pacer(scenario.plant_step_s, self._tick_realtime)
            self._health.set_condition(diag.Level.STALE, "no commands yet: failsafe")
            # Before the first step-0 message: the runner sends START_SIGNAL once it is heard.
            self._start_signal = on_request(START_SIGNAL) if p["start_on_signal"] else None
            self._heard_s: float | None = None  # when the graph heard the plant [s of wall time]
            self._thruster_readers = 0  # reported at once while held (the runner waits on it)
            if held:
                self._health.set_condition(diag.Level.OK, _HELD)
                self._hold_timer = self.create_timer(
                    _WATCH_PERIOD_S, self._watch_start, clock=steady
                )
            # The stepping thread hands every report to the executor thread through these.
            self._pacing_error: str | None = None
            self._ended_signal = self.create_guard_condition(self._end_realtime)
            self._stale_signal = self.create_guard_condition(self._report_stale)
            self.create_timer(_WATCH_PERIOD_S, self._watch_end, clock=steady)
            sys.setswitchinterval(_SWITCH_INTERVAL_S)
            self._stop_pacing = threading.Event()
            self._pacing = threading.Thread(
                target=self._run_pacer, name="uvms_plant_realtime", daemon=True
            )
            self._pacing.start()
            self.get_logger().info(
                f"realtime: {duration} s of '{scenario.name}' at a plant step of "
                f"{scenario.plant_step_s} s"
            )

    @property
    def _k(self) -> int:
        """The control step of the state published last."""
        return self._stepper.k if self._lockstep else self._realtime.k

    # --- publishing ------------------------------------------------------------------------------

    def _publish_state(self, t_ns: int, tau_q_applied: np.ndarray) -> Any:
        """/clock and the measured state at t_ns (simulated); returns the stamp."""
        stamp = nanoseconds_to_stamp(t_ns)
        clock = clock_msg(stamp)
        self._clock_pub.publish(clock)
        odometry, joints = state_to_messages(
            self._sim.measure(), self._joint_names, stamp, effort=tau_q_applied
        )
        self._odometry_pub.publish(odometry)
        self._joints_pub.publish(joints)
        self._state_msgs = (clock, odometry, joints)
        return stamp

    def _publish_ground_truth(self, stamp: Any, k: int) -> None:
        """plant/ee_pose and plant/disturbance of the true state at step k, if it is one of the
        ``ground_truth_every`` (after the state: in a graph of processes this work overlaps the
        planner's)."""
        if not published_at(k, self._truth_every):
            self._truth_msgs = ()
            return
        true = self._sim.state
        p_ee, R_ee = self._sim.kinematics.ee_pose(true.q_pin)
        ee_pose = ee_pose_to_msg(p_ee, R_ee, stamp)
        disturbance = wrench_to_msg(self._sim.disturbance_wrench(), stamp)
        self._truth_msgs = (ee_pose, disturbance)
        for pub, msg in zip(self._truth_pubs, self._truth_msgs, strict=True):
            pub.publish(msg)

    def _publish_thrust(self, thrust: np.ndarray, t_ns: int) -> None:
        stamp = nanoseconds_to_stamp(t_ns)
        self._thrusters_pub.publish(thrusters_to_msg(thrust, self._thruster_names, stamp))

    # --- commands --------------------------------------------------------------------------------

    def _on_wrench(self, msg: Any) -> None:
        self._on_command(0, msg)

    def _on_joint_effort(self, msg: Any) -> None:
        self._on_command(1, msg)

    def _on_command(self, slot: int, msg: Any) -> None:
        if self._finished:
            return
        key = stamp_key(msg.header.stamp)
        if self._lockstep:
            pair = self._stepper.offer(slot, key, msg)
        else:
            pair = self._matcher.add(slot, key, msg)
        if pair is None:
            return
        try:
            tau = tau_from_messages(pair[0], pair[1], self._joint_names)
        except MessageError as error:
            self._reject(str(error))
            return
        if self._lockstep:
            self._run(self._stepper.command(tau))
        elif not self._realtime.offer(tau, key):
            self._reject(self._realtime.commands.last_refusal)

    # --- lockstep --------------------------------------------------------------------------------

    def _watch_lockstep(self) -> None:
        """Wall-clock watch: re-publish the initial state, turn a missing answer into a fault;
        END_SIGNAL ends the run at the current step."""
        if self._end_requested.is_set() and not self._stepper.over:
            self._end_requested.clear()
            self._stepper.end_here()
            self.get_logger().info(
                f"end requested ({END_SIGNAL.name}): the run ends at step {self._stepper.k}"
            )
        self._run(self._stepper.watch())

    def _run(self, actions: list[Action]) -> None:
        """Carry out the lockstep stepper's actions, in order."""
        for action in actions:
            if isinstance(action, PublishStep):
                t_ns = action.k * self._dt_ns
                stamp = self._publish_state(t_ns, self._stepper.tau_q_applied)
                if action.thrust is not None:
                    self._publish_thrust(action.thrust, t_ns - self._dt_ns)
                self._publish_ground_truth(stamp, action.k)
            elif isinstance(action, Republish):
                pubs = (self._clock_pub, self._odometry_pub, self._joints_pub, *self._truth_pubs)
                msgs = self._state_msgs + self._truth_msgs
                for pub, msg in zip(pubs[: len(msgs)], msgs, strict=True):
                    pub.publish(msg)
            elif isinstance(action, Started):
                self.get_logger().info(f"first commands after {action.waited_s:.2f} s")
                self._health.set_condition(diag.Level.OK, "running")
            elif isinstance(action, Missed):
                self.get_logger().error(
                    f"missed step {action.k}: {action.reason}; failsafe (zero wrench, zero joint "
                    "torque)",
                    throttle_duration_sec=5.0,
                )
                self._health.event(diag.Level.ERROR, f"{action.reason}: failsafe")
            elif isinstance(action, Finished):
                self._publish_thrust(action.thrust, action.k * self._dt_ns)
                self._finish()
            elif isinstance(action, Aborted):
                self._abort(action.message)

    # --- real time -------------------------------------------------------------------------------

    def _run_pacer(self) -> None:
        """The real-time stepping thread: the pacer's loop, at a real-time priority if asked."""
        for refusal in apply_scheduling(self._params["realtime_priority"], ()):
            self.get_logger().warning(refusal)
        try:
            self._pacer.run(self._stop_pacing)
        except Exception as error:  # a publish refused, a failing integration: end the run
            self._pacing_error = f"real-time stepping failed at t = {self._k * self._dt:.3f} s: "
            self._pacing_error += f"{type(error).__name__}: {error}"
            self._ended_signal.trigger()

    def _end_realtime(self) -> None:
        """Executor thread: the stepping thread ended the run (finished, or failed)."""
        if self._pacing_error is not None:
            self._abort(self._pacing_error)
        else:
            self._finish()

    def _report_stale(self) -> None:
        """Executor thread: report the stepping thread's change of the command condition."""
        if self._realtime.stale:
            age = self._realtime.stale_age_s
            reason = "no commands yet" if age is None else f"commands {age:.2f} s old"
            self._health.set_condition(diag.Level.STALE, f"{reason}: failsafe")
            self.get_logger().warning(f"{reason}: failsafe (zero wrench, zero joint torque)")
        else:
            self._health.set_condition(diag.Level.OK, "running")

    def _watch_end(self) -> None:
        """Executor thread: END_SIGNAL ends the run at the next control instant."""
        if self._end_requested.is_set() and not self._finished:
            self._end_requested.clear()
            self._realtime.end_here()
            self.get_logger().info(
                f"end requested ({END_SIGNAL.name}) at t = {self._realtime.now_ns / _NS:.3f} s: "
                "the run ends at its next control instant"
            )

    def _graph_lacks(self) -> str | None:
        """What the graph lacks before the clock may start (uvms_plant.realtime.graph_hears)."""
        answering = {
            _full_name(info)
            for topic in (WRENCH_COMMAND, JOINT_EFFORT_COMMAND)
            for info in self.get_publishers_info_by_topic(topic.name)
        }
        state = [
            Endpoint(
                topic.name,
                pub.get_subscription_count(),
                [_full_name(info) for info in self.get_subscriptions_info_by_topic(topic.name)],
            )
            for topic, pub in (
                (CLOCK, self._clock_pub),
                (ODOMETRY, self._odometry_pub),
                (JOINT_STATES, self._joints_pub),
            )
        ]
        matched = [sub.get_publisher_count() for sub in self._command_subs]
        return graph_hears(matched, answering, state)

    def _watch_start(self) -> None:
        """Executor thread, while the clock is held: start it once the graph hears the plant,
        or after ``startup_timeout_s`` without (a warning names what it lacked); with
        ``start_on_signal``, not before START_SIGNAL either (no timeout for that)."""
        readers = self._thrusters_pub.get_subscription_count()
        if readers != self._thruster_readers:  # at once, not at the next periodic report
            self._thruster_readers = readers
            self._health.report()
        lacking = self._graph_lacks()
        waited = time.monotonic() - self._run_start
        timeout = self._params["startup_timeout_s"]
        if lacking is not None and not 0 < timeout < waited:
            return
        start = self._start_signal
        if start is not None and not start.is_set():
            if self._heard_s is None:
                self._heard_s = waited
                heard = "the graph hears the plant" if lacking is None else "start-up timeout"
                self.get_logger().info(
                    f"{heard} after {waited:.2f} s: the clock waits for {START_SIGNAL.name} "
                    "(the runner's, once the recorder hears the plant)"
                )
            return
        self._hold_timer.cancel()
        self._realtime.release()
        self._run_start = time.monotonic()
        started = "clock started" if start is None else f"clock started on {START_SIGNAL.name}"
        if lacking is None:
            heard_s = waited if self._heard_s is None else self._heard_s
            after = "" if start is None else f" after {waited:.2f} s"
            heard = f"the graph heard the plant in {heard_s:.2f} s"
            self.get_logger().info(f"{started}{after}: {heard}")
        else:
            message = f"{started} after {waited:.2f} s without the graph: {lacking}"
            self.get_logger().warning(message)
            self._health.event(diag.Level.WARN, message)
        self._report_stale()

    def _tick_realtime(self) -> bool:
        """One plant tick (pacer thread, uvms_plant.realtime): at a control instant publish the
        state of t_k, then integrate one plant step. Returns False at the end of the run (or at
        a divergence), after asking the executor to end it (a guard condition)."""
        rt = self._realtime
        instant = rt.instant()
        if instant.held:
            if instant.control:
                self._publish_ground_truth(self._publish_state(0, rt.tau_q_applied), 0)
            return True
        if not instant.control:
            self._clock_pub.publish(clock_msg(nanoseconds_to_stamp(instant.t_ns)))
        else:
            stamp = self._publish_state(instant.t_ns, rt.tau_q_applied)
            self._thrusters_pub.publish(thrusters_to_msg(rt.thrust, self._thruster_names, stamp))
            self._publish_ground_truth(stamp, round(instant.t_ns / self._dt_ns))
            if instant.last:
                self._ended_signal.trigger()
                return False
        step = rt.integrate()
        if step.stale_changed:
            self._stale_signal.trigger()
        if step.diverged is not None:
            t = rt.now_ns / _NS
            self._pacing_error = f"{diag.ABORTED}: {step.diverged} at t = {t:.3f} s"
            self._ended_signal.trigger()
            return False
        return True

    # --- end of the run --------------------------------------------------------------------------

    def _finish(self) -> None:
        if self._finished:
            return
        self._finished = True
        self._health.set_condition(diag.Level.OK, diag.FINISHED, report=True)
        run_start = self._stepper.run_start if self._lockstep else self._run_start
        wall = time.monotonic() - run_start
        t = self._k * self._dt
        since = "first commands" if self._lockstep else "start"
        self.get_logger().info(
            f"finished: {self._k} steps to t = {t:.3f} s in {wall:.2f} s of wall time from the "
            f"{since} (real-time factor {t / max(wall, 1e-9):.2f}), "
            f"{self._missed} missed steps, {self._rejected} rejected messages"
        )
        self.done.set_result(0)

    def _abort(self, message: str) -> None:
        self._finished = True
        self._health.set_condition(diag.Level.ERROR, message, report=True)
        self.get_logger().error(message)
        self.done.set_result(ABORTED_EXIT_CODE)

    def destroy_node(self) -> None:
        """Stop the real-time stepping thread (if any) before the publishers go."""
        if not self._lockstep:
            self._stop_pacing.set()
            self._pacing.join(timeout=1.0)
        super().destroy_node()

    def flush(self) -> None:
        """Wait (_FLUSH_TIMEOUT_S of wall time at most) until the subscribers acknowledged every
        message; in slices of _FLUSH_SLICE_S, so that SIGINT (the context shut down) ends it."""
        deadline = time.monotonic() + _FLUSH_TIMEOUT_S
        for pub in self.publishers:
            while self.context.ok() and time.monotonic() < deadline:
                if pub.wait_for_all_acked(Duration(seconds=_FLUSH_SLICE_S)):
                    break
            else:
                return

    # --- diagnostics -----------------------------------------------------------------------------

    @property
    def _missed(self) -> int:
        return self._stepper.missed if self._lockstep else 0

    def _reject(self, reason: str) -> None:
        self._rejected += 1
        self._last_rejection = reason
        self._health.event(diag.Level.WARN, f"rejected: {reason}")

    def _stamp(self) -> Any:
        return nanoseconds_to_stamp(self._k * self._dt_ns)

    def _values(self) -> dict[str, object]:
        values: dict[str, object] = {
            diag.MODE: self._params["mode"],
            diag.SIM_TIME: self._k * self._dt,
            diag.STEPS: self._k,
            diag.MISSED_STEPS: self._missed,
            diag.REJECTED: self._rejected,
            diag.THRUSTER_READERS: self._thrusters_pub.get_subscription_count(),
        }
        if self._lockstep:
            values["ignored_commands"] = self._stepper.ignored
            values["run_steps"] = self._stepper.steps_total
        else:
            rt = self._realtime
            values["run_steps"] = rt.steps_total
            values[diag.FAILSAFE] = rt.stale
            values[diag.FAILSAFE_COUNT] = rt.failsafe_ticks
            for reason, count in rt.commands.refused.items():
                values[f"commands_refused_{reason.replace(' ', '_')}"] = count
            jitter = self._pacer.jitter_s()
            if jitter is not None:
                values[diag.STEP_JITTER_P99] = jitter
            values[diag.STEP_OVERRUNS] = self._pacer.overruns
        if self._last_rejection:
            values[diag.LAST_REJECTION] = self._last_rejection
        return values


def _full_name(info: Any) -> str:
    """The fully qualified node name of a graph endpoint (rclpy TopicEndpointInfo)."""
    return f"{info.node_namespace.rstrip('/')}/{info.node_name}"


def main(args: list[str] | None = None) -> None:
    """Run the plant node until SIGINT/SIGTERM, or until the run is over (exit_on_finish)."""
    run_node(PlantNode, NODE_NAME, PARAMETERS, args, summary=__doc__.split("\n\n")[0])
