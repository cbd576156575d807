"""The plant's lockstep protocol (ARCHITECTURE.md 4): step k, wait for t_k's commands, step k+1.

Step k (t_k = k dt) is published, then the plant waits for ``controller/wrench`` and
``controller/joint_effort`` stamped exactly t_k; commands of any other stamp are counted
(``ignored``) and dropped before they reach the stamp matcher, so a flood of foreign stamps can
never complete a step or displace a real command there. With the pair the simulator integrates
to t_k+1 with τ held and step k+1 is published; at t_N >= the run's duration the pair is only
actuated (its thrust is the last ``plant/thrusters``) and the run is finished.
:meth:`LockstepStepper.end_here` (the runner's stop request) makes the step whose state was
published last the run's final one: its commands are still awaited and actuated, then the run is
finished as at t_N, with ``steps_total`` the steps actually run.

Before the first command, step 0 is re-published every ``republish_period_s`` (discovery takes
time). A step whose commands have not come after ``step_timeout_s`` of wall time
(``startup_timeout_s`` for the first; 0 waits forever) is missed: counted, and integrated with the
failsafe (zero wrench, zero joint torque); after ``max_missed_steps`` (0: never) the run is
aborted. A state that diverges (uvms_plant.divergence) aborts the run before it is published.

No ROS here: :class:`LockstepStepper` takes the simulator, the settings (read at each use, so a
live parameter change acts at once) and a wall clock; it returns actions, which the node shell
carries out in order (publish, log, report on /diagnostics).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from uvms_ros.diagnostics import ABORTED
from uvms_ros.matching import StampMatcher

from .divergence import DivergenceLimits
from .simulator import PlantSimulator

_NS = 1_000_000_000


@dataclass(frozen=True)
class PublishStep:
    """Publish step k: its state, then ``thrust`` of step k-1 (None for step 0), then its ground
    truth."""

    k: int
    thrust: np.ndarray | None


@dataclass(frozen=True)
class Republish:
    """Publish the messages of step 0 again (no command yet)."""


@dataclass(frozen=True)
class Started:
    """The first commands came, ``waited_s`` of wall time after step 0."""

    waited_s: float


@dataclass(frozen=True)
class Missed:
    """Step k's commands did not come (``reason``): the failsafe is applied (or the run aborts)."""

    k: int
    reason: str


@dataclass(frozen=True)
class Finished:
    """The run is over at step k; ``thrust`` is the last one, stamped t_k."""

    k: int
    thrust: np.ndarray


@dataclass(frozen=True)
class Aborted:
    """The run is given up: ``message`` starts with ``aborted:``."""

    message: str


class Settings(Protocol):
    """The node's parameters by name (uvms_ros.parameters.NodeParameters, or a dict)."""

    def __getitem__(self, name: str) -> Any: ...


Action = PublishStep | Republish | Started | Missed | Finished | Aborted


class LockstepStepper:
    """The lockstep state machine of the plant over a :class:`PlantSimulator`.

    ``settings`` holds ``step_timeout_s``, ``startup_timeout_s``, ``republish_period_s`` [s] and
    ``max_missed_steps``; ``clock`` is the wall clock [s] of the timeouts.
    """

    def __init__(
        self,
        sim: PlantSimulator,
        dt_s: float,
        steps_total: int,
        settings: Settings,
        limits: DivergenceLimits,
        *,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.sim = sim
        self.dt_s = dt_s
        self.dt_ns = round(dt_s * _NS)
        self.steps_total = steps_total
        self._settings = settings
        self._limits = limits
        self._clock = clock
        self._start_p = sim.state.p.copy()
        self._failsafe = np.zeros(6 + sim.description.n_joints)
        self._commands = StampMatcher(2)
        self.k = 0  # the step whose state was published last
        self.tau_q_applied = np.zeros(sim.description.n_joints)  # joint torque over the last step
        self.started = False  # the first commands came (or the first step was missed)
        self.over = False  # finished or aborted
        self.missed = 0
        self.ignored = 0  # commands of another stamp than t_k
        self.run_start = clock()  # wall time of the first commands (of the start, before them)
        self._waiting_since = self.run_start
        self._last_republish = self.run_start

    def start(self) -> list[Action]:
        """Step 0, to publish once at start-up."""
        self._waiting_since = self._last_republish = self._clock()
        return [PublishStep(0, None)]

    def offer(self, slot: int, key: int, item: Any) -> list[Any] | None:
        """A command (slot 0 the wrench, 1 the joint effort) stamped ``key`` [ns]: the pair of
        t_k once complete, else None. Other stamps are counted in ``ignored`` and dropped."""
        if self.over:
            return None
        if key != self.k * self.dt_ns:
            self.ignored += 1
            return None
        return self._commands.add(slot, key, item)

    def command(self, tau: np.ndarray) -> list[Action]:
        """Apply the command pair of t_k, τ (6 + n,): integrate to t_k+1, or finish."""
        actions: list[Action] = []
        if not self.started:
            self.started = True
            self.run_start = self._clock()
            actions.append(Started(self.run_start - self._waiting_since))
        return actions + self._complete(tau)

    def end_here(self) -> None:
        """Make step k (its state published, its commands awaited) the last: the run finishes
        once they come (or once the step is missed), as at the end of its duration."""
        if not self.over:
            self.steps_total = self.k

    def watch(self) -> list[Action]:
        """The wall-clock check (call it often): re-publish step 0, or miss a step."""
        if self.over:
            return []
        now = self._clock()
        waited = now - self._waiting_since
        s = self._settings
        if not self.started:
            actions: list[Action] = []
            if now - self._last_republish >= s["republish_period_s"]:
                self._last_republish = now
                actions.append(Republish())
            timeout = s["startup_timeout_s"]
            if timeout > 0 and waited > timeout:
                self.started, self.run_start = True, now
                actions += self._miss(f"no commands for the initial state within {timeout} s")
            return actions
        if waited > s["step_timeout_s"]:
            t = self.k * self.dt_s
            return self._miss(f"no commands for t = {t:.3f} s within {waited:.2f} s")
        return []

    def _miss(self, reason: str) -> list[Action]:
        self.missed += 1
        missed: list[Action] = [Missed(self.k, reason)]
        limit = self._settings["max_missed_steps"]
        if limit and self.missed >= limit:
            return missed + self._abort(f"{self.missed} missed steps (max_missed_steps {limit})")
        return missed + self._complete(self._failsafe)

    def _complete(self, tau: np.ndarray) -> list[Action]:
        self._commands.clear()
        if self.k >= self.steps_total:
            self.over = True
            return [Finished(self.k, self.sim.actuate(tau).thrust)]
        applied = self.sim.advance(tau, self.dt_s)
        diverged = self._limits.check(self.sim.state, self._start_p)
        if diverged is not None:
            return self._abort(f"{diverged} at t = {(self.k + 1) * self.dt_s:.3f} s")
        self.tau_q_applied = applied.tau[6:]
        self.k += 1
        self._waiting_since = self._clock()
        return [PublishStep(self.k, applied.thrust)]

    def _abort(self, reason: str) -> list[Action]:
        self.over = True
        return [Aborted(f"{ABORTED}: {reason}")]
