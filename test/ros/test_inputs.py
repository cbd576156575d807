"""uvms_ros.inputs: latest-value inputs keep the newest valid sample and say why others went."""

import pytest

from uvms_ros.inputs import (
    OUT_OF_ORDER,
    STAMP_AHEAD,
    TOO_OLD,
    LatestInput,
    clock_started,
    stale_inputs,
)

MS = 1_000_000


def test_the_newest_sample_is_held_with_its_own_stamp_and_age() -> None:
    odometry = LatestInput("odometry", timeout_ns=100 * MS, future_tolerance_ns=5 * MS)
    assert odometry.offer("a", stamp_ns=1000 * MS, now_ns=1020 * MS)
    assert odometry.offer("b", stamp_ns=1010 * MS, now_ns=1030 * MS)
    assert odometry.latest is not None
    assert (odometry.latest.value, odometry.latest.stamp_ns) == ("b", 1010 * MS)
    assert odometry.latest.received_ns == 1030 * MS
    assert odometry.age_ns(1050 * MS) == 40 * MS
    assert odometry.accepted == 2 and odometry.refused_total == 0


def test_an_older_stamp_is_refused_and_the_newer_sample_kept() -> None:
    joints = LatestInput("joint_states", timeout_ns=100 * MS, future_tolerance_ns=0)
    joints.offer("new", 2000 * MS, 2001 * MS)
    assert not joints.offer("late", 1990 * MS, 2002 * MS)
    assert joints.latest.value == "new"
    assert joints.refused[OUT_OF_ORDER] == 1


def test_a_stamp_far_ahead_of_the_clock_is_refused_never_adopted() -> None:
    """A forged state stamped 1000 s ahead would make every true state look old."""
    odometry = LatestInput("odometry", timeout_ns=100 * MS, future_tolerance_ns=50 * MS)
    odometry.offer("true", 1000 * MS, 1000 * MS)
    assert not odometry.offer("forged", 1_001_000 * MS, 1001 * MS)
    assert odometry.offer("true again", 1002 * MS, 1002 * MS)  # not latched by the forgery
    assert odometry.refused[STAMP_AHEAD] == 1
    assert "ahead" in odometry.last_refusal
    assert odometry.offer("slightly ahead", 1040 * MS, 1003 * MS)  # within the tolerance


def test_freshness_follows_the_timeout_and_reasons_name_each_stale_input() -> None:
    odometry = LatestInput("odometry", timeout_ns=100 * MS, future_tolerance_ns=0)
    joints = LatestInput("joint_states", timeout_ns=50 * MS, future_tolerance_ns=0)
    assert stale_inputs([odometry, joints], 0) == ["no odometry", "no joint_states"]
    odometry.offer(1, 1000 * MS, 1000 * MS)
    joints.offer(2, 1000 * MS, 1000 * MS)
    assert odometry.fresh(1100 * MS) and not odometry.fresh(1101 * MS)
    assert stale_inputs([odometry, joints], 1040 * MS) == []
    assert stale_inputs([odometry, joints], 1060 * MS) == ["joint_states 0.06 s old"]


def test_contract_rejections_are_counted_under_their_reason_and_reset_forgets() -> None:
    odometry = LatestInput("odometry", timeout_ns=100 * MS, future_tolerance_ns=0)
    odometry.reject("contract", "odometry: p: not finite")
    odometry.offer(1, 10 * MS, 10 * MS)
    odometry.reset()
    assert odometry.latest is None and odometry.refused["contract"] == 1
    assert odometry.last_refusal == "odometry: p: not finite"


def test_bad_limits_are_refused() -> None:
    with pytest.raises(ValueError, match="timeout_ns > 0"):
        LatestInput("odometry", timeout_ns=0, future_tolerance_ns=0)


def test_before_the_clock_runs_a_stamp_ahead_is_counted_apart_and_never_refused() -> None:
    """Issue 9: a controller on sim time that had not heard /clock refused the planner's
    references as 'ahead of the clock'; the far-ahead refusal stays for a running clock."""
    assert not clock_started(0) and clock_started(1)  # sim time reads 0 before /clock passes 0
    item: LatestInput[str] = LatestInput("references", 100, 5)
    assert item.offer_when_running("early", 2_130_000_000, 0) is None
    assert item.latest is None and item.refused_total == 0 and item.before_clock == 1
    assert item.offer_when_running("far", 2_130_000_000, 1_000_000_000) is False
    assert item.refused[STAMP_AHEAD] == 1 and item.latest is None
    assert item.offer_when_running("now", 1_000_000_000, 1_000_000_000) is True
    assert item.latest is not None and item.latest.value == "now"


def test_a_command_already_older_than_its_timeout_is_refused_on_arrival():
    commands = LatestInput("commands", timeout_ns=100, future_tolerance_ns=10)
    assert not commands.offer_fresh("late", stamp_ns=1_000, now_ns=1_101)
    assert commands.refused[TOO_OLD] == 1 and commands.latest is None
    assert commands.last_refusal == "commands: stamp 0.000 s old (> 1e-07 s)"
    assert commands.offer_fresh("on time", stamp_ns=1_000, now_ns=1_100)
    assert not commands.offer_fresh("ahead", stamp_ns=1_200, now_ns=1_100)
    assert commands.refused[STAMP_AHEAD] == 1 and commands.latest.value == "on time"
