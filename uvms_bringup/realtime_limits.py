"""Whether a real-time run kept control: the answered control periods and the failsafe time.

A real-time run (``uvms run --mode realtime``) fails, with a one-line reason and exit code 1,
when the vehicle was not under the controller's law for long enough. Both figures come from the
nodes' last reports on /diagnostics as the bag holds them (uvms_ros.diagnostics):

* answered fraction = the controller's law steps (``steps``) over the control periods of the run
  up to that report (its ``t`` / dt + 1, the plant's clock starting at 0; at least its steps
  plus its failsafe periods): the start-up, before the controller hears the plant, counts as not
  answered (the vehicle was on the plant's failsafe then);
* failsafe time [s] = the plant's failsafe ticks (no command, or one older than its
  ``command_timeout_s``) x the plant step, plus the controller's failsafe periods (an input
  stale: zero wrench, joints held) x the control period.

The start-up counts in both (the vehicle is uncontrolled then; seen: 2.6 s at load 6 on 2 cores,
the plant's clock running before the controller heard it), so the line names when the
controller first answered, which tells a slow start from a loss of control mid-run.

No ROS node here: :func:`realtime_report` reads the statuses, :func:`realtime_failure` decides.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

from uvms_bringup.processes import NODE_NAMES

DEFAULT_MIN_ANSWERED: Final = 0.95
DEFAULT_MAX_FAILSAFE_S: Final = 1.0


@dataclass(frozen=True)
class RealtimeLimits:
    """min_answered: the least fraction of control periods answered by the controller's law
    (0-1); max_failsafe_s: the most time on a failsafe, plant's and controller's together [s]."""

    min_answered: float = DEFAULT_MIN_ANSWERED
    max_failsafe_s: float = DEFAULT_MAX_FAILSAFE_S

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_answered <= 1.0:
            raise ValueError(f"min_answered {self.min_answered}: expected a fraction in [0, 1]")
        if not (math.isfinite(self.max_failsafe_s) and self.max_failsafe_s >= 0.0):
            raise ValueError(f"max_failsafe_s {self.max_failsafe_s}: expected a time >= 0 s")


@dataclass(frozen=True)
class RealtimeReport:
    """periods: control periods of the run up to the controller's last report; answered: those
    its law answered; plant_failsafe_s, controller_failsafe_s: time on each failsafe [s];
    first_answer_s: from the controller's first report with steps, its t − (steps − 1) dt (exact
    unless a failsafe spell came before that report)."""

    periods: int
    answered: int
    plant_failsafe_s: float
    controller_failsafe_s: float
    first_answer_s: float | None = None
    """When the controller's law first answered (the end of the start-up) [s], None: never."""

    @property
    def answered_fraction(self) -> float:
        return self.answered / self.periods if self.periods > 0 else 0.0

    @property
    def failsafe_s(self) -> float:
        return self.plant_failsafe_s + self.controller_failsafe_s


def realtime_report(
    statuses: Sequence[Mapping[str, Any]], control_period_s: float, plant_step_s: float
) -> RealtimeReport | None:
    """The report of a run's statuses (uvms_analysis.run_record.read_run's ``diagnostics``:
    dicts with ``name`` and ``values``); None when the controller or the plant never reported."""
    from uvms_ros import diagnostics as diag  # ROS messages: only once a bag is read

    controller = _last_values(statuses, NODE_NAMES["controller"])
    plant = _last_values(statuses, NODE_NAMES["plant"])
    if controller is None or plant is None:
        return None
    t = _number(controller, diag.SIM_TIME)
    answered = int(_number(controller, diag.STEPS))
    failsafe = _number(controller, diag.FAILSAFE_COUNT)
    periods = max(round(t / control_period_s) + 1, answered + int(failsafe))
    first = next(
        (
            _number(v, diag.SIM_TIME) - (_number(v, diag.STEPS) - 1) * control_period_s
            for v in (s["values"] for s in statuses if s["name"] == NODE_NAMES["controller"])
            if _number(v, diag.STEPS) >= 1
        ),
        None,
    )
    return RealtimeReport(
        periods=periods,
        answered=answered,
        plant_failsafe_s=_number(plant, diag.FAILSAFE_COUNT) * plant_step_s,
        controller_failsafe_s=failsafe * control_period_s,
        first_answer_s=first,
    )


def realtime_failure(report: RealtimeReport | None, limits: RealtimeLimits) -> str | None:
    """The one-line reason the run failed its limits, None if it met them."""
    if report is None:
        return "real time: no /diagnostics report of the controller and the plant in the bag"
    problems = []
    if report.answered_fraction < limits.min_answered:
        problems.append(
            f"{report.answered} of {report.periods} control periods answered "
            f"({report.answered_fraction:.1%} < {limits.min_answered:.1%})"
        )
    if report.failsafe_s > limits.max_failsafe_s:
        problems.append(
            f"{report.failsafe_s:.2f} s on the failsafe (plant {report.plant_failsafe_s:.2f} s, "
            f"controller {report.controller_failsafe_s:.2f} s; limit {limits.max_failsafe_s:g} s)"
        )
    if not problems:
        return None
    start = "never" if report.first_answer_s is None else f"at t = {report.first_answer_s:.2f} s"
    return f"real time: {'; '.join(problems)}; the controller's first answer {start}"


def _last_values(statuses: Sequence[Mapping[str, Any]], name: str) -> Mapping[str, str] | None:
    last = None
    for status in statuses:
        if status["name"] == name:
            last = status["values"]
    return last


def _number(values: Mapping[str, str], key: str) -> float:
    """A reported count or time; 0 when absent or unreadable (nothing counted)."""
    with contextlib.suppress(KeyError, TypeError, ValueError):
        value = float(values[key])
        if math.isfinite(value):
            return value
    return 0.0
