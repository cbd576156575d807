"""`uvms run` of the full 30 s paper_arc scenario, proposed_c1, lockstep: the reference run.

One run (module fixture) serves every test: the metrics computed from its bag equal the library
closed loop's (same cores, same order, ARCHITECTURE.md 4), every topic holds the messages its
rate implies, and the bag opens with rosbags and with the mcap reader, its metadata intact. The
bag is read back (read_run) once and analysed (`uvms analyse`) once, for the tests that look at
what those give.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader

from uvms_analysis.analyse import analyse
from uvms_analysis.run_record import read_run
from uvms_analysis.series import figure_series
from uvms_bringup.visual import ROBOT_DESCRIPTION_TOPIC, TF_STATIC_TOPIC

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CASE = "proposed_c1"
STEPS = 3001  # t_0 .. t_3000 at 100 Hz over 30 s
PER_STEP = (
    "/clock",
    "/odometry",
    "/joint_states",
    "/planner/vehicle_reference",
    "/planner/joint_reference",
    "/planner/ee_reference",
    "/planner/internals",
    "/controller/wrench",
    "/controller/joint_effort",
    "/controller/internals",
    "/plant/ee_pose",
    "/plant/disturbance",
    "/plant/thrusters",
)
# Metrics that do not depend on the wall clock.
SIMULATED = (
    "duration_s",
    "ee_position_error_rms_m",
    "ee_position_error_max_m",
    "ee_position_error_final_m",
    "ee_orientation_error_rms_rad",
    "vehicle_pitch_max_abs_deg",
    "vehicle_pitch_at_15s_deg",
    "vehicle_pitch_at_30s_deg",
    "vehicle_roll_max_abs_deg",
    "joint_limit_violation_s",
    "joint_limit_margin_min_rad",
    "energy_J",
    "control_total_variation",
    "thruster_saturation_fraction",
    "steps",
    "missed_steps",
)


@pytest.fixture(scope="module")
def run(tmp_path_factory, graph_tools):
    out = tmp_path_factory.mktemp("paper_arc")
    result = graph_tools.uvms_run(
        "--scenario", "paper_arc", "--case", CASE, "--out", str(out), timeout=600
    )
    assert result.returncode == 0, result.stderr
    return {"out": out / CASE, "stderr": result.stderr}


@pytest.fixture(scope="module")
def library(paper_arc_loop):
    assert paper_arc_loop.metrics["case"] == CASE
    return paper_arc_loop.metrics


@pytest.fixture(scope="module")
def recorded(run):
    """read_run of the run's bag: (RunRecord, extras)."""
    return read_run(run["out"] / "bag")


@pytest.fixture(scope="module")
def analysed(run, tmp_path_factory):
    """`uvms analyse` of the run's bag: (exit code, output folder)."""
    out = tmp_path_factory.mktemp("analysed")
    return analyse([run["out"] / "bag"], out), out


def test_metrics_from_the_bag_equal_the_library_closed_loop(run, library):
    metrics = json.loads((run["out"] / "metrics.json").read_text())
    assert metrics["case"] == CASE and metrics["scenario"] == "paper_arc"
    for key in SIMULATED:
        expected = library[key]
        if expected is None:
            assert metrics[key] is None, key
        else:
            assert metrics[key] == pytest.approx(expected, rel=1e-9, abs=1e-10), key
    assert metrics["wall_time_s"] > 0 and metrics["real_time_factor"] > 0
    assert metrics["ee_pose_source"] == "plant/ee_pose"


def test_every_topic_has_the_message_count_its_rate_implies(run):
    with Reader(run["out"] / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert {topic: counts.get(topic) for topic in PER_STEP} == dict.fromkeys(PER_STEP, STEPS)
    # about 1 Hz from each of plant, planner, controller and recorder, plus changes of level
    assert counts["/diagnostics"] >= 4 * 20


def test_the_bag_opens_with_rosbags_and_mcap_and_keeps_the_run_metadata(run):
    bag = run["out"] / "bag"
    with Reader(bag) as reader:
        assert reader.message_count > 13 * STEPS
        for connection in reader.connections:
            qos = connection.ext.offered_qos_profiles
            assert qos, connection.topic
            assert qos[0].reliability == QosReliability.RELIABLE, connection.topic
            latched = connection.topic in (ROBOT_DESCRIPTION_TOPIC, TF_STATIC_TOPIC)
            durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
            assert qos[0].durability == durability, connection.topic
    with next(bag.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and len(summary.chunk_indexes) > 1
        assert {c.topic for c in summary.channels.values()} >= set(PER_STEP)
        assert sum(1 for _ in reader.iter_messages()) == summary.statistics.message_count
        records = {record.name: record.metadata for record in reader.iter_metadata()}
    stored = yaml.safe_load(records["rosbag2"]["serialized_metadata"])["custom_data"]
    from_yaml = yaml.safe_load((bag / "metadata.yaml").read_text())
    assert stored == from_yaml["rosbag2_bagfile_information"]["custom_data"]
    assert yaml.safe_load(stored["scenario"])["name"] == "paper_arc"
    parameters = yaml.safe_load(stored["parameters"])
    assert parameters["uvms_planner"]["ros__parameters"]["method"] == "proposed"
    assert parameters["uvms_controller"]["ros__parameters"]["controller"] == "c1"
    assert parameters["uvms_plant"]["ros__parameters"]["mode"] == "lockstep"
    # every parameter as the nodes reported it, not only the runner's overrides
    assert "step_timeout_s" in parameters["uvms_plant"]["ros__parameters"]
    assert "k_p" in parameters["uvms_planner"]["ros__parameters"]
    assert not any("_note" in block["ros__parameters"] for block in parameters.values())
    assert len(stored["git_revision"].removesuffix("-dirty")) in (40, len("unknown"))


def test_read_run_rebuilds_the_whole_run_with_its_scenario_and_case(recorded):
    record, extras = recorded
    assert record.t.size == STEPS
    assert extras["incomplete_steps"] == 0 and not extras["missing"] and not extras["conflicts"]
    assert extras["case"] == CASE
    assert extras["scenario"].name == "paper_arc"


def test_the_run_folder_holds_the_logs_and_the_parameters(run):
    out = run["out"]
    for role in ("plant", "planner", "controller", "recorder"):
        assert (out / "logs" / f"{role}.log").is_file()
    assert "finished" in (out / "logs" / "plant.log").read_text()
    assert (out / "logs" / "ros").is_dir()
    assert "uvms_plant" in yaml.safe_load((out / "parameters.yaml").read_text())
    assert "t =  30.0 / 30.0 s" in run["stderr"]
    assert "Traceback" not in run["stderr"]


def test_figure_series_and_figures_come_from_the_bag(run, recorded, analysed):
    _, extras = recorded
    series = figure_series(run["out"] / "bag", extras["stamps_ns"])
    assert series["vehicle_p"].shape == (STEPS, 3) and np.all(np.isfinite(series["vehicle_p"]))
    assert series["zeta_r"].shape == (STEPS, 9) and np.all(np.isfinite(series["zeta_r"]))
    assert set(series["gains"]) == {"alpha_jl", "alpha_va", "beta"}
    assert series["sliding"].shape == (STEPS, 6)
    # `uvms analyse` plots them from the bag: every figure (the joints' too: it gives the joint
    # limits), those of the series included
    figures = {path.name for path in (analysed[1] / CASE).glob("*.png")}
    assert len(figures) == 11
    assert {"vehicle_position.png", "joint_velocity_reference.png"} <= figures
    assert {"fuzzy_gains.png", "sliding_variable.png", "joint_positions.png"} <= figures


def test_uvms_analyse_rewrites_the_metrics_and_figures_from_the_bag(run, analysed):
    code, out = analysed
    assert code == 0
    ours = json.loads((out / CASE / "metrics.json").read_text())
    runner = json.loads((run["out"] / "metrics.json").read_text())
    for key in SIMULATED:
        assert ours[key] == runner[key], key
    assert (out / CASE / "ee_path_3d.png").is_file()


def test_uvms_analyse_refuses_a_folder_that_is_no_bag(tmp_path, capsys):
    assert analyse([tmp_path / "nothing"], tmp_path) == 1
    assert "not a bag folder" in capsys.readouterr().err
