"""uvms_plant.lockstep: the plant's lockstep protocol over the simulator, on a fake wall clock.

The clock only moves when a test moves it, so every timeout is exact; the simulator is the real
one of paper_arc (dt = 10 ms), and what the stepper asks to publish is checked against it.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvms_model.scenario import load_scenario, scenario_path
from uvms_plant.divergence import DivergenceLimits
from uvms_plant.lockstep import (
    Aborted,
    Finished,
    LockstepStepper,
    Missed,
    PublishStep,
    Republish,
    Started,
)
from uvms_plant.simulator import PlantSimulator

SCENARIO = load_scenario(scenario_path("paper_arc"))
DT_NS = 10_000_000
LOOSE = DivergenceLimits(1e3, 20.0, 20.0, 50.0)


class FakeClock:
    def __init__(self) -> None:
        self.now = 50.0

    def __call__(self) -> float:
        return self.now


def _stepper(steps: int = 5, limits: DivergenceLimits = LOOSE, **settings: float):
    clock = FakeClock()
    values = {
        "step_timeout_s": 1.0,
        "startup_timeout_s": 10.0,
        "republish_period_s": 0.2,
        "max_missed_steps": 3,
    }
    values.update(settings)
    sim = PlantSimulator.from_scenario(SCENARIO)
    return LockstepStepper(sim, 0.01, steps, values, limits, clock=clock), clock, values


def _tau(z: float = 0.0) -> np.ndarray:
    tau = np.zeros(9)
    tau[2] = z
    return tau


def test_step_0_is_published_then_republished_until_the_first_commands():
    stepper, clock, _ = _stepper()
    assert stepper.start() == [PublishStep(0, None)]
    clock.now += 0.1
    assert stepper.watch() == []
    clock.now += 0.15
    assert stepper.watch() == [Republish()]
    clock.now += 0.1
    assert stepper.watch() == []  # 0.1 s since the last re-publication
    clock.now += 0.1
    assert stepper.watch() == [Republish()]
    assert stepper.k == 0 and stepper.sim.t == 0.0 and not stepper.started


def test_only_the_pair_stamped_t_k_completes_a_step_and_other_stamps_are_counted():
    stepper, clock, _ = _stepper()
    stepper.start()
    assert stepper.offer(0, DT_NS, "wrench of t_1") is None  # ahead of t_0
    assert stepper.offer(1, DT_NS, "effort of t_1") is None  # would complete t_1: never kept
    assert stepper.offer(0, 0, "wrench") is None
    assert stepper.offer(1, 5, "effort 5 ns late") is None
    assert stepper.ignored == 3
    assert stepper.offer(1, 0, "effort") == ["wrench", "effort"]
    clock.now += 1.5
    actions = stepper.command(_tau(10.0))
    assert actions[0] == Started(pytest.approx(1.5))
    step = actions[1]
    assert isinstance(step, PublishStep) and step.k == 1 and step.thrust is not None
    assert stepper.sim.t == pytest.approx(0.01) and stepper.k == 1
    assert np.any(step.thrust != 0)
    assert stepper.offer(0, 0, "t_0 again") is None  # the step is done: t_0 is foreign now
    assert stepper.ignored == 4


def test_a_missing_answer_is_a_missed_step_with_the_failsafe_and_too_many_abort():
    stepper, clock, settings = _stepper(max_missed_steps=2)
    stepper.start()
    stepper.offer(0, 0, "w")
    stepper.command(_tau(10.0))  # step 1 published at clock 50.0
    clock.now += 0.999
    assert stepper.watch() == []
    clock.now += 0.002
    actions = stepper.watch()
    assert isinstance(actions[0], Missed) and actions[0].k == 1
    assert "no commands for t = 0.010 s" in actions[0].reason
    assert isinstance(actions[1], PublishStep) and actions[1].k == 2
    np.testing.assert_array_equal(actions[1].thrust, np.zeros_like(actions[1].thrust))
    assert stepper.missed == 1
    settings["step_timeout_s"] = 3.0  # a live change acts at once
    clock.now += 2.0
    assert stepper.watch() == []
    clock.now += 1.5
    actions = stepper.watch()
    assert isinstance(actions[0], Missed)
    assert actions[1] == Aborted("aborted: 2 missed steps (max_missed_steps 2)")
    assert stepper.over and stepper.k == 2
    clock.now += 10.0
    assert stepper.watch() == [] and stepper.offer(0, 2 * DT_NS, "late") is None


def test_no_first_commands_within_the_startup_timeout_is_a_missed_step():
    stepper, clock, _ = _stepper(startup_timeout_s=2.0, republish_period_s=5.0)
    stepper.start()
    clock.now += 2.01
    actions = stepper.watch()
    assert isinstance(actions[0], Missed) and "initial state within 2.0 s" in actions[0].reason
    assert isinstance(actions[1], PublishStep) and actions[1].k == 1
    assert stepper.started and stepper.run_start == clock.now


def test_startup_timeout_0_waits_forever():
    stepper, clock, _ = _stepper(startup_timeout_s=0.0, republish_period_s=1e9)
    stepper.start()
    clock.now += 1e6
    assert stepper.watch() == [] and stepper.missed == 0


def test_the_last_pair_is_actuated_not_integrated_and_the_run_finishes():
    stepper, _, _ = _stepper(steps=2)
    stepper.start()
    for k in (0, 1):
        stepper.offer(0, k * DT_NS, "w")
        stepper.offer(1, k * DT_NS, "e")
        stepper.command(_tau(10.0))
    assert stepper.k == 2
    assert stepper.offer(0, 2 * DT_NS, "w") is None
    assert stepper.offer(1, 2 * DT_NS, "e") == ["w", "e"]
    actions = stepper.command(_tau(10.0))
    assert len(actions) == 1 and isinstance(actions[0], Finished) and actions[0].k == 2
    np.testing.assert_allclose(actions[0].thrust, stepper.sim.actuate(_tau(10.0)).thrust)
    assert stepper.sim.t == pytest.approx(0.02) and stepper.over
    assert stepper.offer(0, 2 * DT_NS, "w") is None


def test_end_here_finishes_the_run_at_the_published_step_once_its_pair_comes():
    stepper, _, _ = _stepper(steps=100)
    stepper.start()
    stepper.offer(0, 0, "w")
    stepper.offer(1, 0, "e")
    stepper.command(_tau())
    stepper.end_here()  # step 1 published, its commands awaited
    assert stepper.steps_total == 1 and not stepper.over
    stepper.offer(0, DT_NS, "w")
    assert stepper.offer(1, DT_NS, "e") == ["w", "e"]
    actions = stepper.command(_tau(10.0))
    assert len(actions) == 1 and isinstance(actions[0], Finished) and actions[0].k == 1
    assert stepper.over and stepper.sim.t == pytest.approx(0.01)
    stepper.end_here()  # once over, nothing changes
    assert stepper.steps_total == 1


def test_end_here_finishes_with_the_failsafe_when_the_pair_never_comes():
    stepper, clock, _ = _stepper(steps=100)
    stepper.start()
    stepper.end_here()  # before the first commands: step 0 is the last
    clock.now += 10.5
    actions = stepper.watch()
    assert [type(action) for action in actions] == [Republish, Missed, Finished]
    assert actions[-1].k == 0 and stepper.over


def test_a_diverged_state_aborts_before_it_is_published():
    stepper, _, _ = _stepper(limits=DivergenceLimits(1e3, 1e-9, 20.0, 50.0))
    stepper.start()
    stepper.offer(0, 0, "w")
    actions = stepper.command(_tau(500.0))
    assert len(actions) == 2 and isinstance(actions[0], Started)
    assert isinstance(actions[1], Aborted)
    assert actions[1].message.startswith("aborted: diverged: |v| = ")
    assert actions[1].message.endswith("> 1e-09 m/s at t = 0.010 s")
    assert stepper.k == 0 and stepper.over  # step 1 is never published
