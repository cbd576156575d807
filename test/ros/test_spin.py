"""The executor of the node processes (uvms_ros.spin.executor_choice): the default, and a bad
value refused with one line naming the variable."""

import pytest

from uvms_ros.parameters import ParameterError
from uvms_ros.spin import EXECUTOR_VARIABLE, executor_choice


def test_the_executor_is_single_threaded_unless_the_environment_names_events():
    assert executor_choice({}) == "single"
    assert executor_choice({EXECUTOR_VARIABLE: ""}) == "single"
    assert executor_choice({EXECUTOR_VARIABLE: "events"}) == "events"


def test_an_unknown_executor_is_refused_with_the_variable_and_the_choices():
    with pytest.raises(ParameterError) as refused:
        executor_choice({EXECUTOR_VARIABLE: "multi"})
    assert str(refused.value) == "UVMS_EXECUTOR=multi: expected one of single, events"
