"""uvms_plant.pacing: ticks on absolute deadlines, overruns skipped, jitter measured.

A fake clock makes the timing deterministic: ``sleep`` advances it, a tick may spend time too.
"""

import threading

import pytest

from uvms_plant.pacing import Pacer


class FakeClock:
    """Wall time that only moves when the loop sleeps or a tick spends time."""

    def __init__(self) -> None:
        self.now = 100.0
        self.wakeup_delay = 0.0  # extra lateness of every wake-up [s]

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds + self.wakeup_delay


def _pacer(clock: FakeClock, durations: list[float], period: float = 0.01) -> tuple[Pacer, list]:
    starts: list[float] = []

    def tick() -> bool:
        starts.append(clock.now)
        clock.now += durations[len(starts) - 1]
        return len(starts) < len(durations)

    return Pacer(period, tick, clock=clock, sleep=clock.sleep), starts


def test_ticks_fall_on_absolute_deadlines_whatever_each_tick_costs():
    clock = FakeClock()
    pacer, starts = _pacer(clock, [0.001, 0.007, 0.002, 0.009, 0.0])
    pacer.run(threading.Event())
    assert starts == pytest.approx([100.0 + 0.01 * i for i in range(5)], abs=1e-12)
    assert pacer.overruns == 0
    assert pacer.jitter_s() == pytest.approx(0.0, abs=1e-12)


def test_late_wakeups_do_not_accumulate_into_drift():
    clock = FakeClock()
    clock.wakeup_delay = 0.0015
    pacer, starts = _pacer(clock, [0.001] * 50)
    pacer.run(threading.Event())
    # every tick 1.5 ms late, none later: a relative timer would drift by 1.5 ms per tick
    lateness = [start - (100.0 + 0.01 * i) for i, start in enumerate(starts)]
    assert max(lateness) == pytest.approx(0.0015, abs=1e-9)
    assert lateness[-1] == pytest.approx(0.0015, abs=1e-9)
    # only the first period (the first tick does not sleep) is off: the median period is exact
    assert pacer.jitter_s(50.0) == pytest.approx(0.0, abs=1e-9)


def test_a_tick_that_runs_past_deadlines_skips_them_instead_of_bursting():
    clock = FakeClock()
    pacer, starts = _pacer(clock, [0.001, 0.025, 0.001, 0.0])
    pacer.run(threading.Event())
    # tick 1 (at 10 ms) ends at 35 ms: the deadlines at 20 and 30 ms are skipped, next at 40 ms
    assert starts == pytest.approx([100.0, 100.01, 100.04, 100.05], abs=1e-12)
    assert pacer.overruns == 2
    assert pacer.jitter_s(100.0) == pytest.approx(0.02, abs=1e-12)


def test_stop_event_ends_the_loop_before_the_next_tick():
    clock = FakeClock()
    stop = threading.Event()
    calls: list[float] = []

    def tick() -> bool:
        calls.append(clock.now)
        if len(calls) == 3:
            stop.set()
        return True

    Pacer(0.005, tick, clock=clock, sleep=clock.sleep).run(stop)
    assert len(calls) == 3


def test_period_must_be_positive_and_jitter_needs_two_ticks():
    with pytest.raises(ValueError, match="period_s must be positive"):
        Pacer(0.0, lambda: True)
    assert Pacer(0.01, lambda: True).jitter_s() is None
