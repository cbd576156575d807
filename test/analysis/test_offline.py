"""uvms_analysis/offline.py: the planner and controller cores re-run on a bag of the graph.

The bag is a 2 s run of the graph (`uvms run`, proposed_c1, lockstep), made once per session and
shared with test/bringup/test_replay.py; doctored copies of it (one command changed, a gain
changed in the stored parameters) show that the comparison finds what differs, where.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from uvms_analysis.bag import BagError, custom_data
from uvms_analysis.offline import DEFAULT_TOLERANCE, OUTPUTS, compare_offline
from uvms_bringup import cli

REPO = Path(__file__).resolve().parents[2]
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
DURATION_S = 2.0
CASE = "proposed_c1"
STEPS = 201  # 2 s at 100 Hz, t_0 .. t_200
REFERENCE_BAGS = REPO / "bags"

pytestmark = pytest.mark.graph  # the bag comes from a run of the graph


@pytest.fixture(scope="module")
def bag(short_run_bag: Path) -> Path:
    return short_run_bag


def copy_bag(
    source: Path,
    target: Path,
    edit: Callable[[str, int, bytes], bytes] | None = None,
    custom: dict[str, str] | None = None,
) -> Path:
    """A copy of a bag, each message through ``edit(topic, stamp, raw)``, with ``custom`` data."""
    custom = custom_data(source) if custom is None else custom
    writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    with Reader(source) as reader:
        connections = {
            c.id: writer.add_connection(
                c.topic,
                c.msgtype,
                typestore=TYPESTORE,
                offered_qos_profiles=c.ext.offered_qos_profiles,
            )
            for c in reader.connections
        }
        for connection, stamp, raw in reader.messages():
            data = edit(connection.topic, stamp, raw) if edit else raw
            writer.write(connections[connection.id], stamp, data)
    for key, value in custom.items():
        writer.set_custom_data(key, value)
    writer.close()
    return target


def stored_parameters(bag: Path) -> dict:
    return yaml.safe_load(custom_data(bag)["parameters"])


def test_rerun_of_the_graphs_own_lockstep_bag_reproduces_every_output(bag: Path) -> None:
    report = compare_offline(bag)

    assert report.case == CASE
    assert report.scenario == "short_arc"
    assert report.planner_steps == STEPS
    assert report.controller_steps == STEPS
    assert set(report.outputs) == set(OUTPUTS)
    for name, difference in report.outputs.items():
        assert difference.steps == STEPS, name
        assert difference.max_abs <= DEFAULT_TOLERANCE, (name, difference)
        assert difference.rms <= DEFAULT_TOLERANCE, (name, difference)
    assert report.within_tolerance()
    assert report.warnings == []


def test_one_doctored_wrench_is_found_at_its_stamp_with_its_size(
    bag: Path, tmp_path: Path
) -> None:
    doctored_stamp = 1_000_000_000  # t = 1 s
    doctored_topic = "/controller/wrench"

    def add_one_newton(topic: str, stamp: int, raw: bytes) -> bytes:
        if topic != doctored_topic or stamp != doctored_stamp:
            return raw
        msg = TYPESTORE.deserialize_cdr(raw, "geometry_msgs/msg/WrenchStamped")
        msg.wrench.force.x += 1.0
        return bytes(TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped"))

    doctored = copy_bag(bag, tmp_path / "doctored", edit=add_one_newton)
    report = compare_offline(doctored)

    wrench = report.outputs["controller/wrench"]
    assert wrench.steps == STEPS
    assert wrench.max_abs == pytest.approx(1.0, abs=1e-6)
    assert wrench.worst_stamp_ns == doctored_stamp
    # one component of one step of six components: RMS = 1 / sqrt(6 * STEPS)
    assert wrench.rms == pytest.approx(1.0 / np.sqrt(6 * STEPS), rel=1e-6)
    for name in OUTPUTS:
        if name != "controller/wrench":
            assert report.outputs[name].max_abs <= DEFAULT_TOLERANCE, name
    assert not report.within_tolerance()
    assert cli.main(["replay", str(doctored), "--offline"]) == cli.OFFLINE_DIFFERS_EXIT_CODE


def test_a_changed_planner_gain_in_the_bag_shows_in_the_planner_references_only(
    bag: Path, tmp_path: Path
) -> None:
    parameters = stored_parameters(bag)
    planner = parameters["uvms_planner"]["ros__parameters"]
    planner["k_p"] = [1.1 * k for k in planner["k_p"]]
    custom = custom_data(bag)
    custom["parameters"] = yaml.safe_dump(parameters, sort_keys=False)
    report = compare_offline(copy_bag(bag, tmp_path / "doctored", custom=custom))

    assert report.outputs["planner/vehicle_reference"].max_abs > 1e-6
    assert report.outputs["planner/joint_reference"].max_abs > 1e-6
    # The EE reference is the path itself, and the controller is fed the recorded references.
    for name in ("planner/ee_reference", "controller/wrench", "controller/joint_effort"):
        assert report.outputs[name].max_abs <= DEFAULT_TOLERANCE, name
    assert not report.within_tolerance()


def test_a_controller_gain_override_changes_the_commands_and_not_the_references(
    bag: Path,
) -> None:
    k_s = stored_parameters(bag)["uvms_controller"]["ros__parameters"]["c1"]["k_s"]
    report = compare_offline(bag, overrides={"uvms_controller": {"c1": {"k_s": [k_s[0] / 2] * 6}}})

    assert report.outputs["controller/wrench"].max_abs > 1e-3
    assert report.outputs["controller/joint_effort"].max_abs > 1e-6
    for name in ("planner/vehicle_reference", "planner/joint_reference", "planner/ee_reference"):
        assert report.outputs[name].max_abs <= DEFAULT_TOLERANCE, name


def test_a_bag_without_its_scenario_is_refused_with_one_line(bag: Path, tmp_path: Path) -> None:
    custom = {k: v for k, v in custom_data(bag).items() if k != "scenario"}
    stripped = copy_bag(bag, tmp_path / "no_scenario", custom=custom)

    with pytest.raises(BagError, match="no scenario stored") as error:
        compare_offline(stripped)
    assert "\n" not in str(error.value)


def test_uvms_replay_offline_prints_the_table_and_writes_the_json(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "report" / "offline.json"

    assert cli.main(["replay", str(bag), "--offline", "--out", str(out)]) == 0

    printed = capsys.readouterr().out
    for name in OUTPUTS:
        assert name in printed
    assert "all within the tolerance 1e-09" in printed
    data = json.loads(out.read_text())
    assert data["within_tolerance"] is True
    assert data["tolerance"] == DEFAULT_TOLERANCE
    assert {name: d["steps"] for name, d in data["outputs"].items()} == dict.fromkeys(
        OUTPUTS, STEPS
    )


def test_a_reference_bag_without_vehicle_and_joint_references_is_compared_where_it_can_be() -> (
    None
):
    # bags/ records the EE reference and the commands, not the vehicle and joint references:
    # the controller is then fed the re-run planner's references, through their messages
    report = compare_offline(REFERENCE_BAGS / "proposed_c1")

    assert report.outputs["planner/vehicle_reference"].steps == 0
    assert report.outputs["planner/joint_reference"].steps == 0
    for name in ("planner/ee_reference", "controller/wrench", "controller/joint_effort"):
        assert report.outputs[name].steps == 3001, name
        assert report.outputs[name].max_abs <= DEFAULT_TOLERANCE, name
    assert report.within_tolerance()
    assert any("fed the re-run planner's references" in w for w in report.warnings)
    assert any(w.startswith("planner/vehicle_reference: not in the bag") for w in report.warnings)
