"""``uvms analyse`` on damaged input, made from a reference bag (bags/proposed_c1, no ROS graph).

The behaviour asked for: a truncated bag (recorder killed) is analysed up to its last complete
chunk, with a warning saying how much was lost; a bag missing topics is refused with a message
naming them; a message layout the contract does not know is refused with the reason; a path that
is no bag is a one-line error. Never a traceback.
"""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from uvms_analysis.analyse import analyse
from uvms_analysis.bag import custom_data, read_messages
from uvms_analysis.offline import DEFAULT_TOLERANCE, compare_offline

REFERENCE = Path(__file__).resolve().parents[2] / "bags" / "proposed_c1"
STEPS = 3001
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
ODOMETRY_TOPICS = ("/odometry", "/planner/ee_reference")


def _analyse(bag: Path, out: Path) -> tuple[int, str]:
    stream = io.StringIO()
    code = analyse([bag], out, stream)
    return code, stream.getvalue()


def cut(target: Path, fraction: float, *, keep_metadata: bool = False) -> Path:
    """A copy of the reference bag whose MCAP ends at ``fraction`` of its size, mid-chunk."""
    target.mkdir(parents=True)
    if keep_metadata:
        shutil.copy(REFERENCE / "metadata.yaml", target / "metadata.yaml")
    (source,) = REFERENCE.glob("*.mcap")
    data = source.read_bytes()
    (target / source.name).write_bytes(data[: int(len(data) * fraction)])
    return target


def rewrite(
    target: Path,
    *,
    drop: tuple[str, ...] = (),
    retype: dict[str, str] | None = None,
    msgdef: dict[str, str] | None = None,
) -> Path:
    """The reference bag written again (rosbags Writer) without the ``drop`` topics, with the
    ``retype`` topics' messages converted to another type (only Odometry -> PoseStamped), or with
    another message definition stored for the ``msgdef`` topics."""
    retype, msgdef = retype or {}, msgdef or {}
    writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    with Reader(REFERENCE) as reader:
        connections = {}
        for c in reader.connections:
            if c.topic in drop:
                continue
            qos = c.ext.offered_qos_profiles
            if c.topic in retype:
                connections[c.id] = writer.add_connection(
                    c.topic, retype[c.topic], typestore=TYPESTORE, offered_qos_profiles=qos
                )
            elif c.topic in msgdef:
                connections[c.id] = writer.add_connection(
                    c.topic,
                    c.msgtype,
                    msgdef=msgdef[c.topic],
                    rihs01=_rihs01(msgdef[c.topic], c.msgtype),
                    offered_qos_profiles=qos,
                )
            else:
                connections[c.id] = writer.add_connection(
                    c.topic, c.msgtype, typestore=TYPESTORE, offered_qos_profiles=qos
                )
        for c, stamp, raw in reader.messages():
            if c.id not in connections:
                continue
            if c.topic in retype:
                odometry = TYPESTORE.deserialize_cdr(raw, c.msgtype)
                pose_type = TYPESTORE.types["geometry_msgs/msg/PoseStamped"]
                pose = pose_type(header=odometry.header, pose=odometry.pose.pose)
                raw = TYPESTORE.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped")
            writer.write(connections[c.id], stamp, raw)
    for key, value in custom_data(REFERENCE).items():
        writer.set_custom_data(key, value)
    writer.close()
    return target


def _rihs01(definition: str, msgtype: str) -> str:
    """The type hash of a message definition, as a recorder that has it would store it."""
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(definition, msgtype))
    return store.hash_rihs01(msgtype)


_TRUNCATION = re.compile(
    r"analysed up to its last complete chunk, (\d+) steps \(t = 0\.00 \.\. ([\d.]+) s\) of the "
    r"(\d+) the plant reported: (\d+) steps \(([\d.]+) s\) lost"
)


def test_a_killed_recorders_bag_is_analysed_up_to_its_last_complete_chunk(tmp_path):
    bag = cut(tmp_path / "killed" / "bag", 0.5)
    before = sorted(p.name for p in bag.iterdir())
    code, output = _analyse(bag, tmp_path / "out")
    assert code == 0, output
    assert "Traceback" not in output
    assert "truncated bag (no metadata.yaml" in output
    found = _TRUNCATION.search(output)
    assert found, output
    recovered, t_end, expected, lost, lost_s = found.groups()
    assert int(expected) == STEPS
    assert int(recovered) + int(lost) == STEPS
    assert 0.3 * STEPS < int(recovered) < 0.7 * STEPS  # about half of the file, half the run
    # independently, from the full file's chunk index: the steps up to the end time of the last
    # chunk that the cut left whole (bag times are the lockstep stamps t_k)
    (mcap_file,) = REFERENCE.glob("*.mcap")
    size = next(bag.glob("*.mcap")).stat().st_size
    with mcap_file.open("rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= size]
    last_end_ns = max(c.message_end_time for c in whole)
    assert abs(int(recovered) - (last_end_ns // 10_000_000 + 1)) <= 1
    assert float(lost_s) == pytest.approx(int(lost) * 0.01, abs=0.006)
    assert re.search(r"a torn tail of \d+ of \d+ bytes of bag\.mcap dropped", output)
    assert "metadata (scenario, parameters) was lost" in output
    # metrics of the recovered part, named after the folder (no parameters survived)
    metrics = json.loads((tmp_path / "out" / "killed" / "metrics.json").read_text())
    assert metrics["steps"] == int(recovered)
    assert metrics["duration_s"] == pytest.approx(float(t_end), abs=0.006)
    assert "lost" in metrics["truncated"]
    assert sorted(p.name for p in bag.iterdir()) == before  # the bag itself is left alone


def test_a_bag_cut_short_under_its_metadata_keeps_the_run_info(tmp_path):
    bag = cut(tmp_path / "bag", 0.3, keep_metadata=True)
    code, output = _analyse(bag, tmp_path / "out")
    assert code == 0, output
    assert "bag.mcap ends without its MCAP footer" in output
    assert "metadata (scenario, parameters) was lost" not in output
    metrics = json.loads((tmp_path / "out" / "proposed_c1" / "metrics.json").read_text())
    assert metrics["case"] == "proposed_c1"
    assert 0 < metrics["steps"] < STEPS


def test_a_bag_missing_topics_is_refused_naming_them(tmp_path):
    bag = rewrite(tmp_path / "bag", drop=("/controller/wrench", "/joint_states"))
    code, output = _analyse(bag, tmp_path / "out")
    assert code == 1
    assert output.count("\n") == 1, output  # one line
    assert "no joint_states, controller/wrench in the bag" in output
    assert not (tmp_path / "out").exists()


def test_a_topic_of_another_type_is_refused_with_both_types(tmp_path):
    bag = rewrite(tmp_path / "bag", retype={"/odometry": "geometry_msgs/msg/PoseStamped"})
    code, output = _analyse(bag, tmp_path / "out")
    assert code == 1
    assert output.count("\n") == 1, output
    assert (
        "topic /odometry holds geometry_msgs/msg/PoseStamped messages, the contract says "
        "nav_msgs/msg/Odometry"
    ) in output


def test_a_message_definition_unlike_jazzys_is_refused_with_the_difference(tmp_path):
    definition, _ = TYPESTORE.generate_msgdef("nav_msgs/msg/Odometry", ros_version=2)
    changed = definition.replace(
        "string child_frame_id\n", "string child_frame_id\nuint8 quality\n"
    )
    assert changed != definition
    # An MCAP holds one schema per type: both Odometry topics get the other definition.
    bag = rewrite(tmp_path / "bag", msgdef=dict.fromkeys(ODOMETRY_TOPICS, changed))
    code, output = _analyse(bag, tmp_path / "out")
    assert code == 1
    assert output.count("\n") == 1, output
    assert re.search(
        r"topic (/odometry|/planner/ee_reference) \(nav_msgs/msg/Odometry\) was recorded with "
        r"a message definition unlike ROS 2 Jazzy's",
        output,
    )
    assert "nav_msgs/msg/Odometry: fields ['quality'] not in Jazzy's" in output


def test_a_definition_with_comments_is_the_same_layout(tmp_path):
    """A ``ros2 bag`` recording stores the .msg files with their comments: not a difference."""
    definition, _ = TYPESTORE.generate_msgdef("nav_msgs/msg/Odometry", ros_version=2)
    commented = "# This represents an estimate of a position and velocity in free space.\n"
    bag = rewrite(tmp_path / "bag", msgdef=dict.fromkeys(ODOMETRY_TOPICS, commented + definition))
    messages = read_messages(bag, ["odometry", "planner/ee_reference"])
    assert len(messages.by_topic["odometry"]) == STEPS


def test_the_command_line_gives_one_line_per_bad_input_and_no_traceback(tmp_path):
    """``uvms analyse`` as a user runs it, on every kind of bad input at once: exit code 1, the
    good (truncated) bag still analysed."""
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk.mcap").write_bytes(b"not an mcap file at all")
    text_file = tmp_path / "notes.txt"
    text_file.write_text("hello\n")
    inputs = [
        cut(tmp_path / "killed" / "bag", 0.4),
        rewrite(tmp_path / "missing", drop=("/controller/joint_effort",)),
        junk,
        text_file,
        tmp_path / "empty",
    ]
    (tmp_path / "empty").mkdir()
    uvms = Path(sys.executable).with_name("uvms")
    command = [str(uvms)] if uvms.exists() else [sys.executable, "-m", "uvms_bringup.cli"]
    done = subprocess.run(
        [*command, "analyse", *map(str, inputs), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    output = done.stdout + done.stderr
    assert done.returncode == 1, output
    assert "Traceback" not in output
    errors = [line for line in output.splitlines() if "warning" not in line and ": " in line]
    assert any("no controller/joint_effort in the bag" in line for line in errors), output
    assert any("junk.mcap: not an MCAP file" in line for line in errors), output
    assert any("notes.txt: not a bag folder" in line for line in errors), output
    assert any("empty: not a bag (no metadata.yaml, no .mcap file)" in line for line in errors)
    assert "truncated bag" in output
    assert (tmp_path / "out" / "killed" / "metrics.json").is_file()


def test_offline_replay_of_a_bag_cut_under_its_metadata_compares_what_is_left(tmp_path):
    bag = cut(tmp_path / "cut" / "bag", 0.5, keep_metadata=True)
    report = compare_offline(bag)
    compared = report.outputs["controller/wrench"].steps
    assert 0.3 * STEPS < compared < 0.7 * STEPS
    assert report.outputs["controller/wrench"].max_abs <= DEFAULT_TOLERANCE
    assert report.warnings[0].startswith("truncated bag (")
    assert report.bag == bag
