"""A bag recorded by the node graph -> the run's time series (RunRecord) and its metrics.

One sample per control period k, keyed by the exact stamp t_k [ns] that the lockstep protocol
puts on every message of a step (ARCHITECTURE.md 4):

* state: ``odometry`` + ``joint_states`` -> quat, ζ = [ν; q̇], q (as measured: with sensor
  noise, the graph's only state on the wire);
* EE pose: ``plant/ee_pose`` (ground truth) where the bag has it; otherwise (a real vehicle
  bridge has no ``plant/*`` topics, a lighter step publishes it every N steps or never:
  msg_defs.topics.OPTIONAL) forward kinematics of the recorded state with uvms_model.kinematics,
  on the description of the scenario stored in the bag (its tool rotation included, MATH.md
  7.2); the same pose without sensor noise, and a warning when the scenario's noise reaches it;
* desired EE pose: ``planner/ee_reference``; τ: ``controller/wrench`` and
  ``controller/joint_effort``;
* thruster forces u (K, m) [N] from ``plant/thrusters`` (the electrical energy), and their
  saturation: a thruster whose force sits at its limit; both None when a step lacks
  ``plant/thrusters``.

The EE pose is the true one and the vehicle and arm state the measured one, as in the library
loop (uvms_analysis.metrics says why); time axes start at the run's first step.

A step enters the record when its state, EE reference and both commands are all in the bag; the
steps left out are counted in the extras (``incomplete_steps``, per topic in ``missing``; in
lockstep also the steps the plant reported on /diagnostics whose state the bag lacks entirely: a
recorder that lost the tail of every topic). Where a
topic holds two different messages with one stamp, the first recorded is used and the other
counted (``conflicts``). A recorded message that breaks the contract is left out and counted
(uvms_analysis.contract). A bag lacking one of the topics every step needs (STEP_TOPICS, named in
the message) is refused with a BagError.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from msg_defs import convert
from msg_defs.topics import (
    DIAGNOSTICS,
    EE_POSE,
    EE_REFERENCE,
    JOINT_EFFORT_COMMAND,
    JOINT_STATES,
    ODOMETRY,
    THRUSTERS,
    WRENCH_COMMAND,
)
from uvms_model.description import UvmsDescription, load_description
from uvms_model.disturbances import SensorNoise
from uvms_model.kinematics import Kinematics

from .bag import (
    GIT_REVISION_KEY,
    SCENARIO_NAME_KEY,
    BagError,
    BagMessages,
    case_of_parameters,
    parameters_of_bag,
    read_messages,
    recorded_namespace,
    scenario_of_bag,
)
from .contract import check_messages, contract_warnings, extra_publishers, node_rejections
from .metrics import RunRecord, compute_metrics

# Keys a plant may report its missed (timed-out) lockstep steps under, in its /diagnostics values.
MISSED_STEP_KEYS: Final = ("missed_steps", "missed steps", "timeouts", "timed_out_steps")
# The key the plant reports the steps of the whole run under (uvms_plant.node).
RUN_STEPS_KEY: Final = "run_steps"
# Relative tolerance for "a thruster sits at its limit" (the plant clips exactly: u = u_max).
SATURATION_TOLERANCE: Final = 1e-9

STEP_TOPICS: Final = (
    ODOMETRY.name,
    JOINT_STATES.name,
    EE_REFERENCE.name,
    WRENCH_COMMAND.name,
    JOINT_EFFORT_COMMAND.name,
)
"""The topics every step of the analysis needs: a bag without one of them is refused."""


# --- the run -------------------------------------------------------------------------------------


def _diagnostics(messages: BagMessages) -> list[dict[str, Any]]:
    """Every status of /diagnostics in bag order: stamp_ns, name, level, message, values."""
    statuses = []
    for stamp, array in messages.by_topic.get(DIAGNOSTICS.name, []):
        for status in array.status:
            statuses.append(
                {
                    "stamp_ns": stamp,
                    "name": status.name,
                    "level": int(status.level),
                    "message": status.message,
                    "values": {kv.key: kv.value for kv in status.values},
                }
            )
    return statuses


def _reported_missed_steps(statuses: list[dict[str, Any]]) -> int | None:
    """The last count of missed steps a plant reported on /diagnostics, None if none did."""
    return _reported_count(statuses, MISSED_STEP_KEYS)


def _reported_count(statuses: list[dict[str, Any]], keys: tuple[str, ...]) -> int | None:
    """The last count a plant reported under one of ``keys`` on /diagnostics, None if none."""
    reported = None
    for status in statuses:
        if "plant" not in status["name"]:
            continue
        for key in keys:
            value = status["values"].get(key)
            if value is not None:
                with contextlib.suppress(ValueError):
                    reported = int(float(value))
    return reported


def read_run(
    bag_path: str | Path, description: UvmsDescription | None = None
) -> tuple[RunRecord, dict[str, Any]]:
    """(RunRecord, extras) of a bag recorded by the graph (or a real vehicle with its bridge).

    description: the run's UVMS with its tool rotation (Scenario.description); None takes the one
    of the scenario stored in the bag, else the default description (then the EE pose recomputed
    from the state lacks the scenario's tool rotation: extras['warnings'] says so).

    Raises BagError (a missing or unreadable bag, a message against the contract).

    extras: scenario (Scenario or None), scenario_name, case (from the stored parameters),
    parameters, git_revision, custom_data, dt [s], stamps_ns (K,), topic_counts, missing (per
    topic: state stamps without it), incomplete_steps, conflicts, ee_pose_source
    (``plant/ee_pose``, ``kinematics`` or both), ee_pose_from_kinematics (steps), diagnostics
    (every status), reported_missed_steps, run_steps (the steps of the whole run as the plant
    reported them, None if it did not), description, contract (uvms_analysis.contract: rejected
    messages {topic: {reason: n}}, extra publishers {topic: n}, node rejections {node: ...}; the
    rejected messages are left out of the record), warnings.
    """
    try:
        return _read_run(bag_path, description)
    except convert.MessageError as error:
        raise BagError(f"{bag_path}: a recorded message breaks the contract: {error}") from None


def _read_run(
    bag_path: str | Path, description: UvmsDescription | None
) -> tuple[RunRecord, dict[str, Any]]:
    messages = read_messages(bag_path)
    absent = [topic for topic in STEP_TOPICS if not messages.by_topic.get(topic)]
    if absent:
        raise BagError(
            f"{messages.path}: no {', '.join(absent)} in the bag (topics in the recorder's "
            f"namespace {recorded_namespace(messages.custom_data)}): every step needs "
            f"{', '.join(STEP_TOPICS)}"
        )
    custom = messages.custom_data
    warnings: list[str] = []
    scenario = scenario_of_bag(custom)
    if description is None:
        if scenario is not None:
            description = scenario.description
        else:
            description = load_description()
            warnings.append("no scenario in the bag: default description, no tool rotation")
    joint_names = description.arm_joints
    thruster_names = [thruster.name for thruster in description.thrusters]
    statuses = _diagnostics(messages)
    contract = {
        "messages": check_messages(messages, joint_names, thruster_names),
        "publishers": extra_publishers(messages, statuses),
        "nodes": node_rejections(statuses),
    }

    stamped = {}
    conflicts = {}
    for topic in (*STEP_TOPICS, EE_POSE.name, THRUSTERS.name):
        stamped[topic], conflicts[topic] = messages.stamped(topic)
    state_stamps = sorted(set(stamped[ODOMETRY.name]) & set(stamped[JOINT_STATES.name]))
    missing = {
        topic: sum(1 for stamp in state_stamps if stamp not in stamped[topic])
        for topic in (*STEP_TOPICS, EE_POSE.name, THRUSTERS.name)
    }
    steps = [s for s in state_stamps if all(s in stamped[topic] for topic in STEP_TOPICS)]
    if not steps:
        raise BagError(
            f"{messages.path}: no step has its state, EE reference and commands all recorded "
            f"(missing per topic: {missing})"
        )

    states = [
        convert.state_from_messages(
            stamped[ODOMETRY.name][s], stamped[JOINT_STATES.name][s], joint_names
        )
        for s in steps
    ]
    references = [_ee_reference(stamped[EE_REFERENCE.name][s]) for s in steps]
    tau = np.array(
        [
            convert.tau_from_messages(
                stamped[WRENCH_COMMAND.name][s], stamped[JOINT_EFFORT_COMMAND.name][s], joint_names
            )
            for s in steps
        ]
    )
    recorded_poses = stamped[EE_POSE.name]
    from_kinematics = sum(1 for s in steps if s not in recorded_poses)
    kinematics = Kinematics(description) if from_kinematics else None
    noise = scenario.noise_model() if scenario is not None else None
    if from_kinematics and noise is not None and _noisy_pose(noise):
        warnings.append(
            f"no {EE_POSE.name} at {from_kinematics} of {len(steps)} steps (a lighter step: the "
            "plant's ground_truth_every): their EE pose is that of the measured state, which "
            "carries the scenario's sensor noise, not the true one"
        )
    poses = []
    for s, state in zip(steps, states, strict=True):
        if s in recorded_poses:
            poses.append(convert.ee_pose_from_msg(recorded_poses[s]))
        else:
            assert kinematics is not None
            poses.append(kinematics.ee_pose(state.q_pin))
    thrust = _thrust(thruster_names, stamped[THRUSTERS.name], steps)
    saturated = None if thrust is None else _thruster_saturation(description, thrust)

    stamps = np.array(steps, dtype=np.int64)
    record = RunRecord(
        t=stamps / 1e9,
        p_ee=np.array([p for p, _ in poses]),
        R_ee=np.array([R for _, R in poses]),
        p_d=np.array([p for p, _ in references]),
        R_d=np.array([R for _, R in references]),
        quat=np.array([s.quat for s in states]),
        zeta=np.array([s.zeta for s in states]),
        q=np.array([s.q for s in states]),
        tau=tau,
        thruster_saturated=saturated,
        thrust=thrust,
    )
    if scenario is not None:
        dt = scenario.control_period_s
    else:
        dt = float(np.median(np.diff(record.t))) if len(steps) > 1 else 0.0
    parameters = parameters_of_bag(custom)
    run_steps = _reported_count(statuses, (RUN_STEPS_KEY,))
    incomplete = len(state_stamps) - len(steps)
    if run_steps and parameters.get("uvms_plant", {}).get("mode", "lockstep") == "lockstep":
        # The states at t_0 .. t_K of the K steps the plant reported: a step whose state
        # (odometry or joint_states) is not in the bag at all is incomplete too.
        incomplete += max(0, run_steps + 1 - len(state_stamps))
    extras: dict[str, Any] = {
        "scenario": scenario,
        "scenario_name": scenario.name if scenario is not None else custom.get(SCENARIO_NAME_KEY),
        "case": case_of_parameters(parameters),
        "parameters": parameters,
        "git_revision": custom.get(GIT_REVISION_KEY),
        "custom_data": custom,
        "dt": dt,
        "stamps_ns": stamps,
        "topic_counts": {topic: len(items) for topic, items in messages.by_topic.items()},
        "missing": {topic: count for topic, count in missing.items() if count},
        "incomplete_steps": incomplete,
        "conflicts": {topic: count for topic, count in conflicts.items() if count},
        "ee_pose_source": _ee_pose_source(from_kinematics, len(steps)),
        "ee_pose_from_kinematics": from_kinematics,
        "diagnostics": statuses,
        "reported_missed_steps": _reported_missed_steps(statuses),
        "run_steps": run_steps,
        "description": description,
        "contract": contract,
        "warnings": warnings,
    }
    return record, extras


def _ee_reference(msg: Any) -> tuple[np.ndarray, np.ndarray]:
    """(p_d (3,), R_d (3, 3)) of a ``planner/ee_reference`` Odometry (its pose, in map_ned)."""
    return convert.ee_pose_from_msg(_PoseStamped(msg.header, msg.pose.pose))


@dataclass(frozen=True)
class _PoseStamped:
    """A PoseStamped view of an Odometry's pose (both are in map_ned)."""

    header: Any
    pose: Any


def _noisy_pose(noise: SensorNoise) -> bool:
    """Whether the sensor noise reaches the EE pose computed from the measured state."""
    return max(noise.position_m, noise.attitude_rad, noise.joint_position_rad) > 0.0


def _ee_pose_source(from_kinematics: int, steps: int) -> str:
    if from_kinematics == 0:
        return EE_POSE.name
    if from_kinematics == steps:
        return "kinematics"
    return f"{EE_POSE.name}, kinematics for {from_kinematics} of {steps} steps"


def _thrust(names: list[str], by_stamp: Mapping[int, Any], steps: list[int]) -> np.ndarray | None:
    """(K, m) thruster forces [N] of plant/thrusters; None when a step lacks them."""
    if not by_stamp or not all(s in by_stamp for s in steps):
        return None
    return np.array([convert.thrusters_from_msg(by_stamp[s], names) for s in steps])


def _thruster_saturation(description: UvmsDescription, u: np.ndarray) -> np.ndarray:
    """(K,) bool: any thruster of the forces u (K, m) [N] at its limit in step k."""
    u_min, u_max = description.thruster_limits
    at_min = u <= u_min + SATURATION_TOLERANCE * np.abs(u_min)
    at_max = u >= u_max - SATURATION_TOLERANCE * np.abs(u_max)
    return np.any(at_min | at_max, axis=1)


def metrics_from_bag(
    bag_path: str | Path, description: UvmsDescription | None = None
) -> dict[str, Any]:
    """The metrics of ARCHITECTURE.md 6 that a bag determines (no wall-clock figures).

    compute_metrics of :func:`read_run`'s record with the description's joint limits, plus
    ``case`` (from the stored parameters), ``scenario`` (its name), ``missed_steps`` (what the
    plant reported on /diagnostics, else the steps of the bag without a complete answer),
    ``incomplete_steps``, ``ee_pose_source`` and ``git_revision``.
    """
    return metrics_of_run(*read_run(bag_path, description))


def metrics_of_run(record: RunRecord, extras: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`metrics_from_bag` of what :func:`read_run` returned (the bag is not read again)."""
    used = extras["description"]
    metrics: dict[str, Any] = {
        "case": extras["case"],
        "scenario": extras["scenario_name"],
        **compute_metrics(record, used.q_min, used.q_max, extras["dt"]),
    }
    reported = extras["reported_missed_steps"]
    metrics["missed_steps"] = reported if reported is not None else extras["incomplete_steps"]
    metrics["incomplete_steps"] = extras["incomplete_steps"]
    metrics["ee_pose_source"] = extras["ee_pose_source"]
    metrics["git_revision"] = extras["git_revision"]
    return metrics


def report_of_run(
    record: RunRecord, extras: Mapping[str, Any]
) -> tuple[dict[str, Any], list[str]]:
    """What `uvms analyse` and `uvms run` write to metrics.json and warn about: the
    :func:`metrics_of_run` plus ``contract`` (what did not meet the topic contract,
    uvms_analysis.contract), and the warnings (read_run's, then one per contract problem)."""
    metrics = metrics_of_run(record, extras)
    metrics["contract"] = extras["contract"]
    return metrics, [*extras.get("warnings", []), *contract_warnings(metrics["contract"])]
