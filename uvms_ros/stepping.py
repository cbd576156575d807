"""The real-time stepping protocol of the planner and the controller (no ROS, no threads).

A node holds its inputs as LatestInput (uvms_ros.inputs) and asks :meth:`RealtimeLoop.tick` at
each trigger (its own timer at the control period, or the arrival of the input named by
``trigger``) what the step has to work with: the reasons an input is stale (then the node puts
out its failsafe), or the newest sample of each input and the period dt since the last step,
measured from the clock and clamped to [1/4, 4] control periods (one late timer callback or the
first step after a stale spell must not feed a differentiator a wild dt; None after a start or a
stale spell, meaning "restart here"). The loop keeps the statistics /diagnostics reports: each
input's age at the steps, the step period, and the refusals per input and reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .inputs import LatestInput, Sample, stale_inputs
from .stats import RollingStats

DT_CLAMP = (0.25, 4.0)
"""The measured period is clamped to these multiples of the control period."""


@dataclass(frozen=True)
class Tick:
    """One trigger: ``stale`` reasons (empty when every input is fresh), else the newest samples
    in input order and dt [s] (None: the first step after a start or a stale spell)."""

    now_ns: int
    stale: tuple[str, ...]
    samples: tuple[Sample[Any], ...] = ()
    dt_s: float | None = None


class RealtimeLoop:
    """The inputs of a real-time node, its trigger, the measured period and the statistics."""

    def __init__(self, inputs: Sequence[LatestInput], period_s: float, trigger: str):
        if not period_s > 0.0:
            raise ValueError(f"period_s must be positive, got {period_s}")
        names = [item.name for item in inputs]
        if trigger != "timer" and trigger not in names:
            raise ValueError(f"trigger {trigger!r}: expected 'timer' or one of {names}")
        self.inputs = tuple(inputs)
        self.period_s = period_s
        self.trigger = trigger
        self._last_ns: int | None = None
        self._ages = {item.name: RollingStats() for item in self.inputs}
        self._periods = RollingStats()

    def timer_due(self, now_ns: int) -> bool:
        """Whether the node's timer steps now: always with the timer trigger, else only to put
        the failsafe out when an input (the trigger one included) went stale."""
        return self.trigger == "timer" or bool(stale_inputs(self.inputs, now_ns))

    def triggered_by(self, name: str) -> bool:
        """Whether the arrival of input ``name`` starts a step."""
        return self.trigger == name

    def tick(self, now_ns: int) -> Tick:
        """What the step at ``now_ns`` has to work with (see the module docstring)."""
        stale = tuple(stale_inputs(self.inputs, now_ns))
        if stale:
            self._last_ns = None
            return Tick(now_ns, stale)
        samples = tuple(item.latest for item in self.inputs)
        for sample, stats in zip(samples, self._ages.values(), strict=True):
            stats.add((now_ns - sample.stamp_ns) * 1e-9)
        dt = None
        if self._last_ns is not None:
            measured = (now_ns - self._last_ns) * 1e-9
            self._periods.add(measured)
            low, high = DT_CLAMP
            dt = min(max(measured, low * self.period_s), high * self.period_s)
        self._last_ns = now_ns
        return Tick(now_ns, (), samples, dt)

    def reset(self) -> None:
        """Forget the inputs and the last step (a backward jump of the clock: a new run)."""
        for item in self.inputs:
            item.reset()
        self._last_ns = None

    def summary(self) -> dict[str, object]:
        """The /diagnostics values: ages and step period (p50/p99/max), refusals by reason."""
        values: dict[str, object] = {}
        for item in self.inputs:
            values.update(self._ages[item.name].summary(f"{item.name}_age"))
            for reason, count in item.refused.items():
                values[f"{item.name}_refused_{reason.replace(' ', '_')}"] = count
            if item.before_clock:
                values[f"{item.name}_before_clock"] = item.before_clock
        values.update(self._periods.summary("step_period"))
        return values
