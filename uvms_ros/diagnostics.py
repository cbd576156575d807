"""The health report of the UVMS nodes on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray).

Every node publishes one DiagnosticStatus about once a second and at once when its level rises:
``name`` = the node's name (``uvms_plant``, ``uvms_planner``, ``uvms_controller``), ``hardware_id``
= HARDWARE_ID, ``level`` = OK / WARN / ERROR / STALE, ``message`` = the reason in one line, and
``values`` = key values as strings, under the keys below (each node reports those that apply).

The plant reports the end of a lockstep run with level OK, message FINISHED and the ``steps``
value (control periods integrated); it keeps reporting that until it exits. A run the plant gave
up on (too many missed steps) is reported with level ERROR and message ABORTED. The runner waits
for either: :func:`run_finished` and :func:`run_aborted` read them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from enum import IntEnum
from typing import Final

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue


class Level(IntEnum):
    """DiagnosticStatus levels, ordered by severity."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


HARDWARE_ID: Final = "uvms"

FINISHED: Final = "finished"
"""The plant's message once the scenario's end is reached (lockstep and real time)."""
ABORTED: Final = "aborted"
"""The start of the plant's message when it stopped a lockstep run (too many missed steps)."""

# Keys of DiagnosticStatus.values.
MODE: Final = "mode"  # lockstep | realtime
SIM_TIME: Final = "t"  # time of the last step handled [s]
STEPS: Final = "steps"  # plant: control periods integrated; planner, controller: steps answered
MISSED_STEPS: Final = "missed_steps"  # plant: steps advanced with the failsafe after a timeout
REJECTED: Final = "rejected_messages"  # input messages refused (NaN, Inf, wrong size or frame)
LAST_REJECTION: Final = "last_rejection"  # the reason of the last refusal
INVALID_OUTPUTS: Final = "invalid_outputs"  # core results not publishable (failsafe instead)
FAILSAFE: Final = "failsafe"  # "true" while the failsafe command is out
FAILSAFE_COUNT: Final = "failsafe_periods"  # periods on the failsafe since start-up
STEP_JITTER_P99: Final = "step_jitter_p99_s"  # real time: p99 |tick period - plant step| [s]
STEP_OVERRUNS: Final = "step_overruns"  # real time: plant ticks skipped after a late one
INPUT_AGE: Final = "input_age_s"  # wall time since the last input [s]
# lockstep, planner and controller: input messages refused on arrival, their stamp too far ahead
# of the clock or of the last answer (also counted in REJECTED)
REFUSED_AHEAD: Final = "refused_ahead_stamps"
# lockstep: inputs older than the last answer, dropped (the controller counts each message on
# arrival; the planner checks a state's validity first and counts the states)
DROPPED_OLD: Final = "dropped_old_stamps"
# lockstep: stamps dropped by the join (uvms_ros.matching) before all their messages came
INCOMPLETE_STAMPS: Final = "incomplete_stamps"
# controller: the fewest readers matched by any of its command publishers (the writer's side of
# the match; the runner waits for the recorder there before the first step)
COMMAND_READERS: Final = "command_readers"
# plant: the readers matched by its plant/thrusters publisher (the writer's side; its only topic
# that no message proves before the first step, so the runner waits for the recorder there too)
THRUSTER_READERS: Final = "thruster_readers"
# planner and controller: the fewest publishers matched by any of their input subscriptions
# (/clock, the state, the controller's references; the reader's side, uvms_ros.endpoints.
# fewest_publishers): the runner waits for 1 before it starts a real-time plant's clock
INPUT_PUBLISHERS: Final = "input_publishers"


def diagnostic_array(
    stamp: Time,
    name: str,
    level: Level,
    message: str,
    values: Mapping[str, object],
) -> DiagnosticArray:
    """One node's report: a DiagnosticArray holding one status (values turned into strings)."""
    status = DiagnosticStatus(
        level=bytes([int(level)]),
        name=name,
        message=message,
        hardware_id=HARDWARE_ID,
        values=[KeyValue(key=key, value=_text(value)) for key, value in values.items()],
    )
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array


class Health:
    """One node's health: a lasting condition plus the worst event of the current period.

    ``publish`` sends a DiagnosticArray, ``stamp()`` gives its header stamp, ``values()`` the
    key values of the moment. The condition (running, waiting, stale, finished) is what the node
    is in; an event (a rejected message, a missed step) is reported with the next periodic report
    instead of the condition when it is worse, and at once when it is worse than anything
    reported in the period so far. A change of condition level is reported at once.
    """

    def __init__(
        self,
        name: str,
        publish: Callable[[DiagnosticArray], None],
        stamp: Callable[[], Time],
        values: Callable[[], Mapping[str, object]],
    ):
        self._name, self._publish, self._stamp, self._values = name, publish, stamp, values
        self.level, self.message = Level.OK, "starting"
        self._event: tuple[Level, str] | None = None

    def set_condition(self, level: Level, message: str, *, report: bool = False) -> None:
        """Set the lasting condition; reported at once on a change of level, or if ``report``."""
        changed = level != self.level
        self.level, self.message = level, message
        if changed or report:
            self.report()

    def event(self, level: Level, message: str) -> None:
        """Record an event of the period; reported at once when it is the worst so far."""
        if self._event is None or level > self._event[0]:
            self._event = (level, message)
            if level > self.level:
                self.report()

    def report(self) -> None:
        """Publish the status now."""
        level, message = self.level, self.message
        if self._event is not None and self._event[0] > level:
            level, message = self._event
        self._publish(diagnostic_array(self._stamp(), self._name, level, message, self._values()))

    def report_period(self) -> None:
        """The periodic report (a timer callback): publish, then forget the period's events."""
        self.report()
        self._event = None


def status_level(status: DiagnosticStatus) -> Level:
    """The Level of a status (its ``level`` is a one-byte bytes object in rclpy)."""
    raw = status.level
    return Level(raw[0] if isinstance(raw, bytes | bytearray) else int(raw))


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    """The key values of a status as a dict."""
    return {item.key: item.value for item in status.values}


def run_finished(status: DiagnosticStatus) -> bool:
    """True for the plant's status at the end of a run."""
    return status.message == FINISHED and status_level(status) == Level.OK


def run_aborted(status: DiagnosticStatus) -> bool:
    """True for the plant's status after it gave a lockstep run up."""
    return status.message.startswith(ABORTED) and status_level(status) == Level.ERROR


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
