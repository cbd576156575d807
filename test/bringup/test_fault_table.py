"""scripts/fault_table.py (`make faults`): the table of issue 11's faults against `uvms run`.

The whole table starts six short runs (some 50 s of two cores, several minutes under load), so it
stays out of the suite, as the Makefile says; here it is printed for the faults refused before
any node starts (ROS_SECURITY_ENABLE=true, --jobs 0): one row each, with the exit code and the
one-line reason observed, and no bag.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[2]


def fault_table() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "fault_table", REPO / "scripts" / "fault_table.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up here
    spec.loader.exec_module(module)
    return module


def test_the_table_has_a_row_per_fault_with_its_exit_code_reason_and_data(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module = fault_table()
    before_any_node = tuple(f for f in module.FAULTS if f.during is None and not f.scenario_extra)
    assert [f.name for f in before_any_node] == ["ROS_SECURITY_ENABLE=true", "--jobs 0"]
    monkeypatch.setattr(module, "FAULTS", before_any_node)
    assert module.main([]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == ["| fault | expected | observed | data lost |", "|---|---|---|---|"]
    rows = [[cell.strip() for cell in line.strip("|").split(" | ")] for line in lines[2:4]]
    assert [row[0] for row in rows] == [f.name for f in before_any_node]
    for (_, expected, observed, lost), fault in zip(rows, before_any_node, strict=True):
        assert expected == fault.expected
        assert lost == "no bag"
        assert re.match(r"exit [1-9]\d*: ", observed) and "Traceback" not in observed
    # each refusal's one line, from the run's stderr
    assert rows[0][2].split(": ", 2)[1] == "ROS_SECURITY_ENABLE=true"
    assert rows[1][2] == "exit 2: --jobs 0: expected at least 1"
    assert lines[4] == "" and lines[5].startswith("2 faults in ")
