"""A real-time run's pass/fail decision (uvms_bringup.realtime_limits) from /diagnostics values."""

import pytest

from uvms_bringup.realtime_limits import RealtimeLimits, realtime_failure, realtime_report

DT = 0.01  # control period [s]
STEP = 0.005  # plant step [s]


def _status(name: str, **values: object) -> dict:
    return {"name": name, "values": {key: str(value) for key, value in values.items()}}


def _statuses(answered: int, t: float, controller_failsafe: int, plant_failsafe: int) -> list:
    return [
        _status("uvms_controller", t=0.0, steps=0, failsafe_periods=0),  # waiting for inputs
        _status("uvms_controller", t=0.5, steps=11, failsafe_periods=0),  # first answer at 0.4 s
        _status("uvms_plant", t=t, steps=round(t / DT), failsafe_periods=plant_failsafe),
        _status("uvms_controller", t=t, steps=answered, failsafe_periods=controller_failsafe),
    ]


def test_the_last_reports_make_the_figures():
    report = realtime_report(_statuses(2900, 29.99, 40, 120), DT, STEP)
    assert report is not None
    assert report.periods == 3000
    assert report.answered == 2900
    assert report.answered_fraction == pytest.approx(2900 / 3000)
    assert report.plant_failsafe_s == pytest.approx(0.6)
    assert report.controller_failsafe_s == pytest.approx(0.4)
    assert report.failsafe_s == pytest.approx(1.0)
    assert report.first_answer_s == pytest.approx(0.4)


def test_a_run_within_the_limits_passes():
    report = realtime_report(_statuses(2990, 29.99, 2, 10), DT, STEP)
    assert realtime_failure(report, RealtimeLimits()) is None


def test_too_few_answered_periods_fail_with_one_line():
    report = realtime_report(_statuses(2000, 29.99, 0, 0), DT, STEP)
    reason = realtime_failure(report, RealtimeLimits(min_answered=0.95, max_failsafe_s=100.0))
    assert reason is not None and "\n" not in reason
    assert "2000 of 3000 control periods answered" in reason
    assert reason.endswith("the controller's first answer at t = 0.40 s")
    assert "on the failsafe" not in reason


def test_too_long_on_the_failsafe_fails_and_names_both_sides():
    report = realtime_report(_statuses(2999, 29.99, 50, 200), DT, STEP)  # 0.5 s + 1.0 s
    reason = realtime_failure(report, RealtimeLimits(min_answered=0.0, max_failsafe_s=1.0))
    assert reason is not None and "\n" not in reason
    assert "1.50 s on the failsafe" in reason
    assert "plant 1.00 s" in reason and "controller 0.50 s" in reason
    assert "answered" not in reason


def test_a_controller_ending_on_its_failsafe_counts_those_periods():
    # its last law step early, then failsafe periods: they are control periods of the run
    report = realtime_report(_statuses(1000, 9.99, 2000, 0), DT, STEP)
    assert report is not None and report.periods == 3000
    assert "1000 of 3000" in realtime_failure(report, RealtimeLimits(max_failsafe_s=100.0))


def test_no_report_of_a_node_fails():
    only_plant = [_status("uvms_plant", t=30.0, steps=3000, failsafe_periods=0)]
    assert realtime_report(only_plant, DT, STEP) is None
    reason = realtime_failure(None, RealtimeLimits())
    assert reason is not None and "no /diagnostics report" in reason


def test_unreadable_values_count_as_nothing():
    statuses = [
        _status("uvms_plant", failsafe_periods="nan"),
        _status("uvms_controller", t=9.99, steps="x", failsafe_periods=0),
    ]
    report = realtime_report(statuses, DT, STEP)
    assert report is not None and report.answered == 0 and report.plant_failsafe_s == 0.0
    assert report.first_answer_s is None
    assert realtime_failure(report, RealtimeLimits()).endswith("first answer never")


@pytest.mark.parametrize(
    ("min_answered", "max_failsafe_s"), [(-0.1, 1.0), (1.5, 1.0), (0.9, -1.0), (0.9, float("nan"))]
)
def test_limits_out_of_range_are_refused(min_answered, max_failsafe_s):
    with pytest.raises(ValueError, match="expected"):
        RealtimeLimits(min_answered, max_failsafe_s)
