"""Offline replay: the planner and controller cores re-run on a bag's recorded state stream.

``uvms replay BAG --offline`` builds the planner and the controller exactly as their nodes do
(planner_from_parameters and controller_from_parameters of uvms_planner/parameters.py and
uvms_controller/parameters.py) from the scenario and the parameters stored in the bag
(uvms_bringup/recorder.py), the parameters missing there taking their defaults (config/params).
It then steps them in the graph's order (ARCHITECTURE.md 4), stamp by stamp t_k [ns], the
lockstep stamp every message of a step carries:

* planner: every stamp with both ``odometry`` and ``joint_states`` (msg_defs.convert, as the node
  reads them); its time is t_k - t_0 [s] from the first such stamp, which also resets its
  integrated reference, as in uvms_planner/node.py;
* controller: every stamp with the state and the three recorded planner references (where the
  bag lacks some of them, e.g. bags/, the re-run planner's references instead, with a warning),
  the inputs it
  had in the graph (so a planner difference does not leak into the controller's); without the
  references of a stamp it did not step there in the graph, and it does not step here either.

Each output is turned into its messages and read back with msg_defs.convert, on both sides, and
compared with the recorded message of the same stamp: ``planner/vehicle_reference`` as
[p_r [m]; quat_r; ν_r [m/s, rad/s]], ``planner/joint_reference`` as [q_r [rad]; q̇_r [rad/s]],
``planner/ee_reference`` as [p_d [m]; R_d (row-major, 9); ẋ_d], ``controller/wrench`` as τ_v
[N, N m] and ``controller/joint_effort`` as τ_q [N m]. Per output: the steps compared, the largest
absolute difference over every component and step (and its stamp) and the RMS over them (units
mixed within an output, as listed). A bag the graph recorded with the code and parameters at hand
differs by float round-off at most: DEFAULT_TOLERANCE.

No ROS graph: this runs without a context. Errors (a missing or foreign bag, no stored scenario,
stored parameters the cores refuse, a message against the contract) are BagError, one line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np

from msg_defs import convert
from msg_defs.topics import (
    EE_REFERENCE,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    VEHICLE_REFERENCE,
    WRENCH_COMMAND,
)
from uvms_controller.parameters import NODE_NAME as CONTROLLER_NODE
from uvms_controller.parameters import PARAMETERS as CONTROLLER_PARAMETERS
from uvms_controller.parameters import controller_from_parameters
from uvms_planner.parameters import NODE_NAME as PLANNER_NODE
from uvms_planner.parameters import PARAMETERS as PLANNER_PARAMETERS
from uvms_planner.parameters import planner_from_parameters
from uvms_ros.parameters import flatten, parameter_defaults

from .bag import (
    BagError,
    case_of_parameters,
    parameters_of_bag,
    read_messages,
    scenario_of_bag,
)
from .salvage import readable_bag

DEFAULT_TOLERANCE: Final = 1e-9
"""Largest absolute difference still counted as "the same" (float round-off, in SI units)."""

PLANNER_OUTPUTS: Final = (VEHICLE_REFERENCE.name, JOINT_REFERENCE.name, EE_REFERENCE.name)
CONTROLLER_OUTPUTS: Final = (WRENCH_COMMAND.name, JOINT_EFFORT_COMMAND.name)
OUTPUTS: Final = (*PLANNER_OUTPUTS, *CONTROLLER_OUTPUTS)

_NS: Final = 1_000_000_000
_TOPICS: Final = (ODOMETRY.name, JOINT_STATES.name, *OUTPUTS)


@dataclass(frozen=True)
class OutputDifference:
    """How one output of the re-run cores differs from the recorded one.

    steps: stamps compared; max_abs: largest |offline - recorded| over every component and step;
    rms: root mean square over them; worst_stamp_ns: the stamp of max_abs (None without steps);
    recorded_only: stamps recorded but not answered offline (the core refused the input).
    """

    output: str
    steps: int
    max_abs: float
    rms: float
    worst_stamp_ns: int | None
    recorded_only: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "steps": self.steps,
            "max_abs": self.max_abs if self.steps else None,
            "rms": self.rms if self.steps else None,
            "worst_stamp_s": None if self.worst_stamp_ns is None else self.worst_stamp_ns / _NS,
            "recorded_only": self.recorded_only,
        }


@dataclass
class OfflineReport:
    """The comparison of one bag: per output, and what the cores were built from."""

    bag: Path
    scenario: str
    case: str | None
    tolerance: float
    planner_steps: int
    controller_steps: int
    outputs: dict[str, OutputDifference]
    warnings: list[str] = field(default_factory=list)

    def within_tolerance(self) -> bool:
        """At least one output compared, and no compared one differs by more than tolerance."""
        compared = [d for d in self.outputs.values() if d.steps]
        return bool(compared) and all(d.max_abs <= self.tolerance for d in compared)

    def as_dict(self) -> dict[str, Any]:
        return {
            "bag": str(self.bag),
            "scenario": self.scenario,
            "case": self.case,
            "tolerance": self.tolerance,
            "within_tolerance": self.within_tolerance(),
            "planner_steps": self.planner_steps,
            "controller_steps": self.controller_steps,
            "outputs": {name: d.as_dict() for name, d in self.outputs.items()},
            "warnings": list(self.warnings),
        }

    def table(self) -> str:
        """A plain-text table, one line per output, and a verdict line."""
        lines = [
            f"{self.bag}: scenario {self.scenario}, case {self.case or 'unknown'}; planner "
            f"re-run on {self.planner_steps} states, controller on {self.controller_steps}",
            f"{'output':<28}{'steps':>7}{'max |diff|':>13}{'RMS':>12}{'worst t [s]':>13}",
        ]
        for name, d in self.outputs.items():
            if not d.steps:
                lines.append(f"{name:<28}{0:>7}{'-':>13}{'-':>12}{'-':>13}")
                continue
            exact = d.worst_stamp_ns is None or d.max_abs == 0
            worst = "-" if exact else f"{d.worst_stamp_ns / _NS:.3f}"
            lines.append(
                f"{name:<28}{d.steps:>7}{d.max_abs:>13.3e}{d.rms:>12.3e}{worst:>13}"
                + (f"  ({d.recorded_only} not answered)" if d.recorded_only else "")
            )
        if not any(d.steps for d in self.outputs.values()):
            lines.append(
                "nothing compared: the bag holds none of the outputs at the re-run stamps"
            )
        else:
            verdict = "all within" if self.within_tolerance() else "NOT all within"
            lines.append(f"{verdict} the tolerance {self.tolerance:g} (max |diff|, SI units)")
        lines += [f"warning: {warning}" for warning in self.warnings]
        return "\n".join(lines)


def node_values(
    node: str,
    stored: Mapping[str, Any] | None,
    names: Sequence[str],
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The flat parameter values a node had: its defaults, under the stored block, under
    ``overrides`` (dotted names); only the node's own parameter names are kept."""
    values = parameter_defaults(node)
    for source in (stored or {}, overrides or {}):
        values.update({k: v for k, v in flatten(source).items() if k in names})
    return values


def compare_offline(
    bag_path: str | Path,
    tolerance: float = DEFAULT_TOLERANCE,
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> OfflineReport:
    """Re-run the planner and controller cores on the bag's state stream; the comparison.

    overrides: ``{node: {dotted name: value}}`` over the stored parameters (what-if runs, e.g.
    ``{"uvms_controller": {"c1.k_s": [...]}}``). Raises BagError.
    """
    try:
        with readable_bag(bag_path) as (path, recovery):
            report = _compare(path, tolerance, overrides or {})
        report.bag = Path(bag_path)
        if recovery is not None:
            report.warnings.insert(
                0,
                f"truncated bag ({recovery.reason}): compared up to its last complete chunk "
                f"({recovery.messages} messages)",
            )
        return report
    except convert.MessageError as error:
        raise BagError(f"{bag_path}: a recorded message breaks the contract: {error}") from None


def _compare(
    path: Path, tolerance: float, overrides: Mapping[str, Mapping[str, Any]]
) -> OfflineReport:
    messages = read_messages(path, _TOPICS)
    custom = messages.custom_data
    scenario = scenario_of_bag(custom)
    if scenario is None:
        raise BagError(f"{path}: no scenario stored in the bag: the cores cannot be rebuilt")
    stored = parameters_of_bag(custom)
    warnings = [
        f"no {node} parameters stored in the bag: its defaults are used"
        for node in (PLANNER_NODE, CONTROLLER_NODE)
        if node not in stored
    ]
    planner_values = node_values(
        PLANNER_NODE,
        stored.get(PLANNER_NODE),
        list(PLANNER_PARAMETERS),
        overrides.get(PLANNER_NODE),
    )
    controller_values = node_values(
        CONTROLLER_NODE,
        stored.get(CONTROLLER_NODE),
        list(CONTROLLER_PARAMETERS),
        overrides.get(CONTROLLER_NODE),
    )
    try:
        planner = planner_from_parameters(scenario, planner_values)
    except (ValueError, KeyError, TypeError) as error:
        raise BagError(f"{path}: the stored planner parameters are refused: {error}") from None
    try:
        controller = controller_from_parameters(scenario, controller_values)
    except (ValueError, KeyError, TypeError) as error:
        raise BagError(f"{path}: the stored controller parameters are refused: {error}") from None

    by = {topic: messages.stamped(topic)[0] for topic in _TOPICS}
    missing = [t for t in (ODOMETRY.name, JOINT_STATES.name) if not by[t]]
    if missing:
        raise BagError(f"{path}: no {' and no '.join(missing)} messages: nothing to re-run")
    names = scenario.description.arm_joints
    stamps = sorted(set(by[ODOMETRY.name]) & set(by[JOINT_STATES.name]))
    if not stamps:
        raise BagError(f"{path}: odometry and joint_states share no stamp: nothing to re-run")
    rows: dict[str, list[tuple[int, np.ndarray]]] = {name: [] for name in OUTPUTS}
    unanswered = dict.fromkeys(OUTPUTS, 0)
    t0 = stamps[0]
    planner_steps = controller_steps = fed_offline = 0
    for k, key in enumerate(stamps):
        time_msg = convert.nanoseconds_to_stamp(key)
        state = convert.state_from_messages(
            by[ODOMETRY.name][key], by[JOINT_STATES.name][key], names
        )
        if k == 0:
            planner.start(state)  # as the node: the path starts (and is anchored) here
        recorded_reference = [by[topic].get(key) for topic in PLANNER_OUTPUTS]
        try:
            plan = planner.update((key - t0) / _NS, state)
            offline_reference = convert.reference_to_messages(plan.reference, names, time_msg)
        except (convert.MessageError, ArithmeticError, ValueError):
            offline_reference = None  # the node publishes nothing for it
        planner_steps += 1
        present = [
            t for t, m in zip(PLANNER_OUTPUTS, recorded_reference, strict=True) if m is not None
        ]
        if offline_reference is None:
            for topic in present:
                unanswered[topic] += 1
            if len(present) < len(PLANNER_OUTPUTS):
                continue  # no reference for the controller at this stamp
        else:
            # Each recorded reference against its re-run twin (the others fill the triple that
            # msg_defs reads together; only the recorded topics are compared).
            mixed = [
                o if m is None else m
                for m, o in zip(recorded_reference, offline_reference, strict=True)
            ]
            recorded, offline = (
                _reference_rows(mixed, names),
                _reference_rows(offline_reference, names),
            )
            for topic in present:
                rows[topic].append((key, offline[topic] - recorded[topic]))
        # The controller steps where it had state and references in the graph: on the recorded
        # references where the bag has all three, else on the re-run planner's.
        if len(present) == len(PLANNER_OUTPUTS):
            reference = convert.reference_from_messages(*recorded_reference, names)
        else:  # through the messages, as the node would have received them
            reference = convert.reference_from_messages(*mixed, names)
            fed_offline += 1
        output = controller.update(state, reference)  # never raises: the failsafe instead
        controller_steps += 1
        offline_tau = convert.tau_from_messages(
            *convert.tau_to_messages(output.tau, names, time_msg), names
        )
        recorded_commands = [by[topic].get(key) for topic in CONTROLLER_OUTPUTS]
        if None not in recorded_commands:
            difference = offline_tau - convert.tau_from_messages(*recorded_commands, names)
            rows[WRENCH_COMMAND.name].append((key, difference[:6]))
            rows[JOINT_EFFORT_COMMAND.name].append((key, difference[6:]))
    outputs = {name: _difference(name, rows[name], unanswered[name]) for name in OUTPUTS}
    if fed_offline:
        lacking = [t for t in PLANNER_OUTPUTS if not by[t]] or ["some planner references"]
        warnings.append(
            f"the bag lacks {', '.join(lacking)}: at {fed_offline} stamps the controller was "
            "fed the re-run planner's references (its differences then include the planner's)"
        )
    for name, difference in outputs.items():
        if difference.steps == 0:
            reason = "not in the bag" if not by[name] else "none at the re-run stamps"
            warnings.append(f"{name}: {reason}, not compared")
    return OfflineReport(
        bag=path,
        scenario=scenario.name,
        case=case_of_parameters(stored),
        tolerance=tolerance,
        planner_steps=planner_steps,
        controller_steps=controller_steps,
        outputs=outputs,
        warnings=warnings,
    )


def _reference_rows(messages: Sequence[Any], names: Sequence[str]) -> dict[str, np.ndarray]:
    """The compared vectors of the three planner messages (read back through msg_defs)."""
    r = convert.reference_from_messages(*messages, names)
    n = len(names)
    return {
        VEHICLE_REFERENCE.name: np.concatenate([r.p_r, r.quat_r, r.zeta_r[:6]]),
        JOINT_REFERENCE.name: np.concatenate([r.q_r, r.zeta_r[6 : 6 + n]]),
        EE_REFERENCE.name: np.concatenate([r.p_d, r.R_d.ravel(), r.v_d]),
    }


def _difference(
    name: str, rows: list[tuple[int, np.ndarray]], unanswered: int
) -> OutputDifference:
    if not rows:
        return OutputDifference(name, 0, math.nan, math.nan, None, unanswered)
    table = np.abs(np.array([row for _, row in rows]))
    worst = int(np.argmax(table.max(axis=1)))
    return OutputDifference(
        output=name,
        steps=len(rows),
        max_abs=float(table.max()),
        rms=float(np.sqrt(np.mean(table**2))),
        worst_stamp_ns=rows[worst][0],
        recorded_only=unanswered,
    )
