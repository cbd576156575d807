"""The plant's real-time tick (ARCHITECTURE.md 4): control instants, command staleness, failsafe.

The stepping thread (uvms_plant.pacing) calls the node's tick every plant step h. Tick i is at
t_i = i h on the plant's clock, the simulated time it publishes on /clock (in real time it follows
the wall clock, less the ticks skipped after overruns); the planner and controller run on that
clock (use_sim_time) and stamp their outputs with it. Every dt / h ticks is a control instant
t_k: the node publishes the state, the thrust and the ground truth of t_k first (so the state's
wall-clock instant stays on the deadline), and at t_N >= the run's duration the run ends there
(:meth:`RealtimeStepper.end_here`, the runner's stop request, makes the next control instant
that end: the run's time so far, within one control period, ``steps_total`` the steps run).
Then :meth:`RealtimeStepper.integrate` advances one plant step with the latest command pair
(zero-order hold: a command that arrives mid-step acts from the next plant step on), or with the
failsafe (zero wrench, zero joint torque) while the pair is missing or older than
``command_timeout_s`` (now − its stamp, on the plant's clock).

A command pair is refused, counted under its reason and never applied when its stamp is ahead of
now by more than ``future_stamp_tolerance_s``, older than the pair held, or already older than
``command_timeout_s`` (uvms_ros.inputs). A state that diverges (uvms_plant.divergence) is
reported by :meth:`integrate` before anything publishes it.

Start-up (``start_when_heard``): the stepper may begin *held*: the plant's clock stays at 0 and
every ``dt / h`` ticks is a control instant of step 0 (the node re-publishes /clock 0 and the
initial state), nothing is integrated and nothing counts as failsafe, until :meth:`release`
starts the clock at 0 (the node releases it once :func:`graph_hears` holds, or after its
start-up timeout). The planner and controller step on timers of that clock (use_sim_time), so
a clock held at 0 keeps them idle; it starts when the graph can hear it, and from then on it is
the wall clock's, as before.

``settings`` holds ``command_timeout_s`` and ``future_stamp_tolerance_s`` [s], read at each use
(live parameters). No ROS and no threads here: the node shell calls :meth:`offer` from its
executor thread and :meth:`instant` / :meth:`integrate` from the stepping thread (a command is
one Sample object, replaced whole).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np

from uvms_ros.inputs import LatestInput

from .divergence import DivergenceLimits
from .lockstep import Settings
from .simulator import PlantSimulator

_NS = 1_000_000_000
TOO_OLD = "stamp older than command_timeout_s"  # the refusal's name on /diagnostics


@dataclass(frozen=True)
class Instant:
    """Tick at ``t_ns``: a control instant (publish step k's state) or a plant step (/clock)."""

    t_ns: int
    k: int
    control: bool
    last: bool  # the end of the run: publish step k, then stop
    held: bool = False  # the clock is held at 0: publish (if control), integrate nothing


@dataclass(frozen=True)
class Endpoint:
    """One of the plant's state publishers as the graph sees it: the subscriptions it matched,
    and the nodes (fully qualified names) the graph lists as subscribing to its topic."""

    topic: str
    matched: int
    subscribers: Collection[str]


def graph_hears(
    command_publishers: Sequence[int], answering: Collection[str], state: Sequence[Endpoint]
) -> str | None:
    """What the graph still lacks before the plant's clock may start; None: nothing.

    command_publishers: the publishers matched by each command subscription (each needs one);
    answering: the nodes publishing the commands (the controller); state: /clock, odometry and
    joint_states, each matched with every subscription the graph lists for it (so the planner's
    and the recorder's too, once discovered), those of the answering nodes among them.
    """
    if not answering or min(command_publishers, default=0) < 1:
        return "no command publisher matched"
    for endpoint in state:
        missing = sorted(set(answering) - set(endpoint.subscribers))
        if missing:
            return f"{', '.join(missing)} not subscribed to {endpoint.topic}"
        if endpoint.matched < len(endpoint.subscribers):
            listed = len(endpoint.subscribers)
            return f"{endpoint.topic}: {endpoint.matched} of {listed} subscriptions matched"
    return None


@dataclass(frozen=True)
class Integrated:
    """The outcome of one plant step: the command condition changed; why the state diverged."""

    stale_changed: bool
    diverged: str | None


class RealtimeStepper:
    """The real-time stepping of a :class:`PlantSimulator` on its own clock, in ticks of h."""

    def __init__(
        self,
        sim: PlantSimulator,
        dt_s: float,
        steps_total: int,
        settings: Settings,
        limits: DivergenceLimits,
        held: bool = False,
    ):
        self.sim = sim
        self.held = held  # the clock is held at 0 until release()
        self.held_ticks = 0
        self.plant_step_ns = round(sim.plant_step_s * _NS)
        self.per_control = round(dt_s * _NS / self.plant_step_ns)
        self.steps_total = steps_total
        self._end_requested = False  # end_here(): the next control instant ends the run
        self._limits = limits
        self._start_p = sim.state.p.copy()
        self._failsafe = np.zeros(6 + sim.description.n_joints)
        self._settings = settings
        self.commands: LatestInput[np.ndarray] = LatestInput("commands", 1, 0)
        self._read_limits()
        self.substeps = 0  # plant steps integrated
        self.k = 0  # the control step of the last control instant
        self.stale = True  # the failsafe is applied (no command pair, or too old)
        self.stale_age_s: float | None = None  # the pair's age when the condition changed [s]
        self.failsafe_ticks = 0
        self.thrust = np.zeros(len(sim.description.thrusters))  # over the last plant step
        self.tau_q_applied = np.zeros(sim.description.n_joints)

    def _read_limits(self) -> None:
        """The staleness limits of now (live parameters)."""
        self.commands.timeout_ns = round(self._settings["command_timeout_s"] * _NS)
        self.commands.future_tolerance_ns = round(self._settings["future_stamp_tolerance_s"] * _NS)

    @property
    def now_ns(self) -> int:
        """The plant's clock: the simulated time of the next tick [ns]."""
        return self.substeps * self.plant_step_ns

    def offer(self, tau: np.ndarray, stamp_ns: int) -> bool:
        """A command pair τ (6 + n,) stamped ``stamp_ns``: adopted, or refused and counted."""
        self._read_limits()
        return self.commands.offer_fresh(tau, stamp_ns, self.now_ns, TOO_OLD)

    def end_here(self) -> None:
        """End the run at the next control instant (step 0's, while the clock is held): its
        state is published and the run is over, as at the end of its duration, ``steps_total``
        then the steps run. A period under way is integrated to its end, so the last state
        published is the one the last command acted to. (Any thread: a flag that the next
        tick's :meth:`instant` reads.)"""
        self._end_requested = True

    def release(self) -> None:
        """Start the plant's clock (at 0: the next tick is control step 0)."""
        self.held = False

    def instant(self) -> Instant:
        """What the tick at the plant's clock is (call it first in each tick; while held, a
        tick of step 0 that integrates nothing: do not call :meth:`integrate`)."""
        if self.held:
            control = self.held_ticks % self.per_control == 0
            self.held_ticks += 1
            return Instant(0, 0, control, False, held=True)
        control = self.substeps % self.per_control == 0
        if control:
            self.k = self.substeps // self.per_control
            if self._end_requested:
                self.steps_total = min(self.steps_total, self.k)
        return Instant(self.now_ns, self.k, control, control and self.k >= self.steps_total)

    def integrate(self) -> Integrated:
        """One plant step with the latest fresh command pair, else the failsafe."""
        self._read_limits()
        now = self.now_ns
        sample = self.commands.latest
        age_ns = None if sample is None else now - sample.stamp_ns
        stale = age_ns is None or age_ns > self.commands.timeout_ns
        changed = stale != self.stale
        if changed:
            self.stale = stale
            self.stale_age_s = None if age_ns is None else age_ns / _NS
        if stale:
            self.failsafe_ticks += 1
        tau = self._failsafe if stale or sample is None else sample.value
        applied = self.sim.advance(tau, self.sim.plant_step_s)
        self.tau_q_applied = applied.tau[6:]
        self.thrust = applied.thrust
        self.substeps += 1
        return Integrated(changed, self._limits.check(self.sim.state, self._start_p))
