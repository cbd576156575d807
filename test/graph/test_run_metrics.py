"""`uvms run`'s own metrics.json says what `uvms analyse` says of the same bag, ``contract``
included (both come from uvms_analysis.run_record.report_of_run).

The run is the session's shared short run (test/conftest.py short_run_bag: 2 s of paper_arc,
proposed_c1, lockstep), not one of its own.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uvms_analysis.analyse import analyse

pytestmark = pytest.mark.graph  # the bag comes from a run of the graph

CLEAN = {"messages": {}, "publishers": {}, "nodes": {}}


def test_the_runners_metrics_carry_the_contract_report_of_uvms_analyse(
    short_run_bag: Path, tmp_path: Path
) -> None:
    runner = json.loads((short_run_bag.parent / "metrics.json").read_text())
    assert analyse([short_run_bag], tmp_path) == 0
    (folder,) = tmp_path.iterdir()
    analysed = json.loads((folder / "metrics.json").read_text())
    assert runner["contract"] == analysed["contract"] == CLEAN  # a clean run breaks nothing
    shared = set(analysed) - {"git_revision"}
    assert shared <= set(runner)
    assert {key: runner[key] for key in shared} == {key: analysed[key] for key in shared}
