"""Real-time inputs: each one is its latest valid sample, with its own stamp and age.

In real time (ARCHITECTURE.md 4) the planner and controller pair nothing by stamp: odometry (a
DVL/EKF driver, 10-100 Hz) and joint states (the arm's driver, 50-500 Hz) come with stamps of their
own, at rates and delays of their own. A node holds each input as a :class:`LatestInput` and steps
on its own timer with whatever is newest. Times are integer nanoseconds of the node's clock (the
stamps' clock: ROS time, or sim time with use_sim_time).

A sample is refused, counted under its reason, and never adopted when
* its content breaks the contract (the shell's conversion failed: :meth:`LatestInput.reject`);
* its stamp is ahead of now by more than ``future_tolerance_ns`` (a clock that is wrong, or a
  forged message: adopting it would make every true sample look old);
* its stamp is older than the sample held (out of order: a late state is worth nothing);
* for a command (:meth:`LatestInput.offer_fresh`), its stamp is already older than its timeout.
Before its clock runs (a node on sim time that has heard no /clock past 0 reads 0) every stamp
looks ahead of it: that is the start-up, not a forged stamp, so while :func:`clock_started` is
false a node adopts no input and refuses none (:meth:`LatestInput.offer_when_running` counts
them in ``before_clock``) and steps not; the far-ahead refusal holds once the clock runs. An
input is *fresh* while now − stamp <= its ``timeout_ns``; the node's step needs every input
fresh, else it puts out the failsafe. No ROS here: the node shell feeds values and its clock.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")

STAMP_AHEAD = "stamp ahead of the clock"
OUT_OF_ORDER = "stamp older than the latest"
TOO_OLD = "stamp older than the timeout"


@dataclass(frozen=True)
class Sample(Generic[T]):
    """One accepted input: value, its stamp and when it was received [ns of the node's clock]."""

    value: T
    stamp_ns: int
    received_ns: int


class LatestInput(Generic[T]):
    """The newest valid sample of one input, with counts of what was refused and why."""

    def __init__(self, name: str, timeout_ns: int, future_tolerance_ns: int):
        if timeout_ns <= 0 or future_tolerance_ns < 0:
            raise ValueError(
                f"{name}: need timeout_ns > 0 and future_tolerance_ns >= 0, "
                f"got {timeout_ns}, {future_tolerance_ns}"
            )
        self.name = name
        self.timeout_ns = timeout_ns
        self.future_tolerance_ns = future_tolerance_ns
        self.latest: Sample[T] | None = None
        self.accepted = 0
        self.refused: Counter[str] = Counter()
        self.last_refusal = ""
        self.before_clock = 0  # samples that came before the node's clock ran (not refused)

    def offer(self, value: T, stamp_ns: int, now_ns: int) -> bool:
        """Adopt ``value`` stamped ``stamp_ns`` unless its stamp is ahead or out of order."""
        if stamp_ns > now_ns + self.future_tolerance_ns:
            ahead = (stamp_ns - now_ns) / 1e9
            self.reject(STAMP_AHEAD, f"{self.name}: stamp {ahead:.3f} s ahead of the clock")
            return False
        if self.latest is not None and stamp_ns < self.latest.stamp_ns:
            self.reject(OUT_OF_ORDER, f"{self.name}: stamp older than the latest")
            return False
        self.latest = Sample(value, stamp_ns, now_ns)
        self.accepted += 1
        return True

    def offer_fresh(self, value: T, stamp_ns: int, now_ns: int, too_old: str = TOO_OLD) -> bool:
        """:meth:`offer` for a command: also refused when it is already older than
        ``timeout_ns`` on arrival (it would be applied late, or replayed), counted under
        ``too_old`` (the node's name of its timeout, on /diagnostics)."""
        age = now_ns - stamp_ns
        if age > self.timeout_ns:
            limit = self.timeout_ns / 1e9
            self.reject(too_old, f"{self.name}: stamp {age / 1e9:.3f} s old (> {limit:g} s)")
            return False
        return self.offer(value, stamp_ns, now_ns)

    def offer_when_running(self, value: T, stamp_ns: int, now_ns: int) -> bool | None:
        """:meth:`offer` once the node's clock runs; before (:func:`clock_started` false) the
        sample is counted in ``before_clock``, neither adopted nor refused: None."""
        if not clock_started(now_ns):
            self.before_clock += 1
            return None
        return self.offer(value, stamp_ns, now_ns)

    def reject(self, reason: str, detail: str = "") -> None:
        """Count a refused sample under ``reason`` (the shell's own reasons: contract breaks)."""
        self.refused[reason] += 1
        self.last_refusal = detail or f"{self.name}: {reason}"

    def age_ns(self, now_ns: int) -> int | None:
        """now − stamp of the sample held [ns], None before the first."""
        return None if self.latest is None else now_ns - self.latest.stamp_ns

    def fresh(self, now_ns: int) -> bool:
        """A sample is held and its age is within the timeout."""
        age = self.age_ns(now_ns)
        return age is not None and age <= self.timeout_ns

    def reset(self) -> None:
        """Forget the sample held (a backward jump of the clock: a new run)."""
        self.latest = None

    @property
    def refused_total(self) -> int:
        """Every refused sample, whatever the reason."""
        return sum(self.refused.values())


def clock_started(now_ns: int) -> bool:
    """Whether the node's clock runs: on sim time it reads 0 until /clock passes 0 (a wall
    clock never reads 0)."""
    return now_ns > 0


def stale_inputs(inputs: Iterable[LatestInput], now_ns: int) -> list[str]:
    """Why each input is not fresh: ``"odometry 0.31 s old"``, ``"no joint_states"``."""
    reasons = []
    for item in inputs:
        age = item.age_ns(now_ns)
        if age is None:
            reasons.append(f"no {item.name}")
        elif age > item.timeout_ns:
            reasons.append(f"{item.name} {age / 1e9:.2f} s old")
    return reasons
