"""uvms_ros.answers: one answer per lockstep stamp, repeated, old and wild stamps sorted out."""

import pytest

from uvms_ros.answers import AnswerCache, Verdict, ahead_reason

DT = 10_000_000  # 10 ms [ns]


def test_a_repeated_stamp_gets_the_cached_answer_and_older_ones_are_dropped() -> None:
    cache = AnswerCache(max_ahead_ns=3 * DT)
    assert cache.classify(0) is Verdict.NEW
    cache.store(0, ("reference at 0",))
    assert cache.classify(0) is Verdict.REPEAT and cache.answer == ("reference at 0",)
    assert cache.classify(DT) is Verdict.NEW
    cache.store(DT, ("reference at 1",))
    assert cache.classify(0) is Verdict.OLD
    assert (cache.repeated, cache.old, cache.ahead) == (1, 1, 0)


def test_a_stamp_far_past_the_last_answer_is_refused_and_latches_nothing() -> None:
    cache = AnswerCache(max_ahead_ns=3 * DT)
    cache.store(5 * DT, ("step 5",))
    assert cache.classify(5 * DT + 1000 * 1_000_000_000) is Verdict.AHEAD
    assert cache.classify(6 * DT) is Verdict.NEW  # the true next state still gets its answer
    assert cache.classify(8 * DT) is Verdict.NEW  # one lost state is within the margin
    assert cache.classify(9 * DT) is Verdict.AHEAD
    assert cache.ahead == 2


def test_a_stamp_ahead_of_the_clock_is_refused_even_as_the_first() -> None:
    cache = AnswerCache(max_ahead_ns=3 * DT)
    assert cache.classify(10**12, now_ns=0) is Verdict.AHEAD
    assert cache.classify(0, now_ns=0) is Verdict.NEW


def test_reset_starts_again_from_nothing() -> None:
    cache = AnswerCache(max_ahead_ns=DT)
    cache.store(50 * DT, ("late in a run",))
    cache.reset()
    assert cache.classify(0) is Verdict.NEW and cache.answer == ()
    with pytest.raises(ValueError):
        AnswerCache(max_ahead_ns=0)


def test_each_message_can_be_sorted_out_on_arrival_and_is_counted() -> None:
    cache = AnswerCache(max_ahead_ns=3 * DT)
    assert not cache.older(0) and not cache.too_far_ahead(10**12)  # nothing answered yet
    assert cache.too_far_ahead(10**12, now_ns=0)
    cache.store(5 * DT, ("step 5",))
    assert cache.older(4 * DT) and not cache.older(5 * DT)
    assert cache.too_far_ahead(9 * DT) and not cache.too_far_ahead(8 * DT)
    assert (cache.old, cache.ahead) == (1, 2)
    assert ahead_reason(1000 * 1_000_000_000) == "stamp t = 1000.000 s is ahead of the run's time"
