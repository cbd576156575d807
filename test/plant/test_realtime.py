"""uvms_plant.realtime: the real-time tick on the plant's own clock (the simulated time).

No wall clock is involved: the plant's clock is the tick count times the plant step, so the
tests drive the ticks by hand. The simulator is paper_arc's (plant step 10 ms) with a control
period of 30 ms, three ticks per control instant.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvms_model.scenario import load_scenario, scenario_path
from uvms_plant.divergence import DivergenceLimits
from uvms_plant.realtime import TOO_OLD, Endpoint, RealtimeStepper, graph_hears
from uvms_plant.simulator import PlantSimulator
from uvms_ros.inputs import OUT_OF_ORDER, STAMP_AHEAD

SCENARIO = load_scenario(scenario_path("paper_arc"))
MS = 1_000_000
LOOSE = DivergenceLimits(1e3, 20.0, 20.0, 50.0)
PUSH = np.array([0.0, 0.0, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _stepper(
    steps: int = 4, limits: DivergenceLimits = LOOSE, held: bool = False, **settings: float
):
    values = {"command_timeout_s": 0.025, "future_stamp_tolerance_s": 0.005}
    values.update(settings)
    sim = PlantSimulator.from_scenario(SCENARIO)
    return RealtimeStepper(sim, 0.03, steps, values, limits, held=held), values


def _tick(stepper: RealtimeStepper):
    instant = stepper.instant()
    return instant, None if instant.last else stepper.integrate()


def test_control_instants_every_dt_and_the_run_ends_at_t_n():
    stepper, _ = _stepper(steps=2)
    seen = []
    while True:
        instant, _ = _tick(stepper)
        seen.append((instant.t_ns // MS, instant.k, instant.control, instant.last))
        if instant.last:
            break
    assert seen == [
        (0, 0, True, False),
        (10, 0, False, False),
        (20, 0, False, False),
        (30, 1, True, False),
        (40, 1, False, False),
        (50, 1, False, False),
        (60, 2, True, True),
    ]
    assert stepper.sim.t == pytest.approx(0.06)


def test_without_commands_the_failsafe_is_applied_and_a_fresh_pair_takes_over():
    stepper, _ = _stepper()
    _, step = _tick(stepper)
    assert stepper.stale and not step.stale_changed and step.diverged is None
    assert stepper.failsafe_ticks == 1 and not np.any(stepper.thrust)
    assert stepper.offer(PUSH, 5 * MS)  # stamped 5 ms ago on the plant's clock (now 10 ms)
    _, step = _tick(stepper)
    assert step.stale_changed and not stepper.stale
    assert np.any(stepper.thrust != 0) and stepper.failsafe_ticks == 1
    # it grows old on the plant's clock: 25 ms after its stamp it is still applied, then not
    _, step = _tick(stepper)  # now 20 ms: 15 ms old
    assert not stepper.stale
    _, step = _tick(stepper)  # now 30 ms: 25 ms old
    assert not stepper.stale
    _, step = _tick(stepper)  # now 40 ms: 35 ms old
    assert step.stale_changed and stepper.stale
    assert stepper.stale_age_s == pytest.approx(0.035)
    assert not np.any(stepper.thrust) and stepper.failsafe_ticks == 2


def test_a_command_stamped_longer_ago_than_the_timeout_is_never_applied():
    stepper, settings = _stepper()
    for _ in range(6):
        _tick(stepper)  # now 60 ms
    assert not stepper.offer(PUSH, 30 * MS)  # 30 ms old > 25 ms
    assert stepper.commands.refused[TOO_OLD] == 1
    assert "0.030 s old" in stepper.commands.last_refusal
    _, step = _tick(stepper)
    assert stepper.stale and not step.stale_changed and not np.any(stepper.thrust)
    settings["command_timeout_s"] = 0.1  # a live change acts at once
    assert stepper.offer(PUSH, 30 * MS)
    _tick(stepper)
    assert not stepper.stale and np.any(stepper.thrust != 0)


def test_a_command_stamped_ahead_of_the_plants_clock_or_out_of_order_is_refused():
    stepper, _ = _stepper()
    _tick(stepper)  # now 10 ms
    assert not stepper.offer(PUSH, 16 * MS)  # 6 ms ahead > 5 ms
    assert stepper.commands.refused[STAMP_AHEAD] == 1
    assert stepper.offer(PUSH, 15 * MS)  # 5 ms ahead: within the tolerance
    assert not stepper.offer(PUSH, 12 * MS)
    assert stepper.commands.refused[OUT_OF_ORDER] == 1
    assert stepper.commands.refused_total == 2 and stepper.commands.accepted == 1


def test_a_diverged_state_is_reported_by_the_step_that_made_it():
    stepper, _ = _stepper(limits=DivergenceLimits(1e3, 1e-9, 20.0, 50.0))
    stepper.offer(PUSH, 0)
    instant, step = _tick(stepper)
    assert instant.control and instant.t_ns == 0
    assert step.diverged is not None and step.diverged.startswith("diverged: |v| = ")


def test_a_held_clock_stays_at_0_integrating_nothing_until_released():
    stepper, _ = _stepper(steps=2, held=True)
    start = stepper.sim.state.p.copy()
    held = [stepper.instant() for _ in range(7)]
    # every dt / h = 3 ticks a control instant of step 0 (re-publish the initial state)
    assert [(i.t_ns, i.k, i.control, i.held, i.last) for i in held] == [
        (0, 0, c, True, False) for c in (True, False, False, True, False, False, True)
    ]
    assert stepper.sim.t == 0.0 and np.array_equal(stepper.sim.state.p, start)
    assert stepper.failsafe_ticks == 0  # no simulated time passed on the failsafe

    stepper.release()
    seen = []
    while True:
        instant, _ = _tick(stepper)
        seen.append((instant.t_ns // MS, instant.control, instant.held))
        if instant.last:
            break
    assert seen[0] == (0, True, False)  # the clock starts at 0, with step 0's control instant
    assert seen[-1] == (60, True, False) and stepper.sim.t == pytest.approx(0.06)
    assert stepper.failsafe_ticks == 6  # no commands: the failsafe, from the clock's start on


def _run_out(stepper: RealtimeStepper) -> list[tuple[int, int, bool]]:
    """Tick until the run's end: (t [ms], k, last) of each control instant."""
    seen = []
    while True:
        instant, _ = _tick(stepper)
        if instant.control:
            seen.append((instant.t_ns // MS, instant.k, instant.last))
        if instant.last:
            return seen


@pytest.mark.parametrize("ticks", [4, 6], ids=["mid_period", "on_a_control_instant"])
def test_an_end_request_makes_the_next_control_instant_the_last(ticks):
    stepper, _ = _stepper(steps=10)
    for _ in range(ticks):  # now 40 ms (in step 1's period) or 60 ms (step 2's instant next)
        _tick(stepper)
    stepper.end_here()
    seen = _run_out(stepper)
    assert seen == [(60, 2, True)]  # the period under way integrated to its end, then over
    assert stepper.steps_total == 2 == stepper.k  # the steps run: the finished line's, reported
    assert stepper.sim.t == pytest.approx(0.06)


def test_an_end_request_while_the_clock_is_held_ends_the_run_at_step_0_once_released():
    stepper, _ = _stepper(steps=10, held=True)
    stepper.instant()
    stepper.end_here()
    assert not any(stepper.instant().last for _ in range(6))  # held: nothing ends, nothing runs
    stepper.release()
    assert _run_out(stepper) == [(0, 0, True)]
    assert stepper.steps_total == 0 and stepper.sim.t == 0.0


CONTROLLER = "/uvms_controller"
PLANNER = "/uvms_planner"


def _state(*subscribers: str, matched: int | None = None) -> list[Endpoint]:
    count = len(subscribers) if matched is None else matched
    return [
        Endpoint(topic, count, subscribers) for topic in ("/clock", "odometry", "joint_states")
    ]


def test_the_graph_hears_the_plant_once_commands_and_every_listed_subscription_are_matched():
    assert graph_hears([1, 1], {CONTROLLER}, _state(PLANNER, CONTROLLER)) is None
    assert graph_hears([1, 1], {CONTROLLER}, _state(PLANNER, CONTROLLER, "/rec", "/rec")) is None


def test_the_clock_waits_for_the_command_publishers():
    assert graph_hears([1, 0], {CONTROLLER}, _state(CONTROLLER)) == "no command publisher matched"
    assert graph_hears([], set(), _state(CONTROLLER)) == "no command publisher matched"
    assert graph_hears([1, 1], set(), _state(CONTROLLER)) == "no command publisher matched"


def test_the_clock_waits_for_the_controller_to_subscribe_and_every_subscription_to_match():
    lacking = graph_hears([1, 1], {CONTROLLER}, _state(PLANNER))
    assert lacking == "/uvms_controller not subscribed to /clock"
    lacking = graph_hears([1, 1], {CONTROLLER}, _state(PLANNER, CONTROLLER, matched=1))
    assert lacking == "/clock: 1 of 2 subscriptions matched"
    only_joints = [*_state(CONTROLLER)[:2], Endpoint("joint_states", 0, [CONTROLLER])]
    assert graph_hears([1, 1], {CONTROLLER}, only_joints) == (
        "joint_states: 0 of 1 subscriptions matched"
    )
