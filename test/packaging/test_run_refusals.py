"""`uvms run` refuses bad input before any node starts: one line, a non-zero exit, no traceback,
and no output folder left behind (uvms_bringup.preflight, the scenario and YAML readers)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from uvms_bringup import preflight
from uvms_model.config_reader import QUOTED_MAX_CHARS
from uvms_model.paths import config_dir

REPO = Path(__file__).resolve().parents[2]


def uvms_run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "uvms_bringup.cli", "run", "--case", "pse_c1", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def one_line_refusal(result: subprocess.CompletedProcess[str], *words: str) -> str:
    """The single stderr line of a refused run, after checking it names ``words``."""
    assert result.returncode != 0, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("uvms run: "), lines[0]
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def scenario(folder: Path, body: str, name: str = "bad") -> Path:
    """A scenario ``extends: paper_arc`` with ``body`` appended, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(config_dir() / "scenarios" / "paper_arc.yaml", folder / "paper_arc.yaml")
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: paper_arc\nname: {name}\n{body}")
    return path


@pytest.mark.parametrize(
    ("option", "words"),
    [
        (("--jobs", "0"), ("--jobs 0", "at least")),
        (("--jobs", "-4"), ("--jobs -4", "at least")),
        (("--timeout", "nan"), ("--timeout nan", "finite")),
        (("--timeout", "-1"), ("--timeout -1", "finite")),
        (("--timeout", "inf"), ("--timeout inf", "finite")),
        (("--min-answered", "1.5"), ("--min-answered 1.5", "fraction in [0, 1]")),
        (("--max-failsafe", "-1"), ("--max-failsafe -1.0", "time >= 0 s")),
        (("--max-failsafe", "nan"), ("--max-failsafe nan", "time >= 0 s")),
        (("--ground-truth-every", "-1"), ("--ground-truth-every -1", "0 (never) or N >= 1")),
        (("--internals-every", "-2"), ("--internals-every -2", "0 (never) or N >= 1")),
        (
            ("--ground-truth-every", "0", "--mode", "realtime"),
            ("--ground-truth-every 0", "lockstep only", "plant/ee_pose"),
        ),
    ],
)
def test_meaningless_numbers_are_refused(tmp_path, option, words):
    out = tmp_path / "out"
    one_line_refusal(uvms_run("--scenario", "paper_arc", "--out", str(out), *option), *words)
    assert not out.exists()


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    out = tmp_path / "a_file"
    out.write_text("")
    one_line_refusal(uvms_run("--scenario", "paper_arc", "--out", str(out)), "not a folder")


def test_an_output_folder_that_cannot_be_written_is_refused(tmp_path):
    parent = tmp_path / "read_only"
    parent.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro", "tmpfs", str(parent)]).returncode:
        pytest.skip("cannot mount a read-only tmpfs here (needs root)")
    try:
        result = uvms_run("--scenario", "paper_arc", "--out", str(parent / "out"))
        one_line_refusal(result, "cannot write there", "Read-only file system")
    finally:
        subprocess.run(["umount", str(parent)], check=True)


def test_a_binary_scenario_file_is_refused(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(bytes(range(128, 256)) * 4)
    out = tmp_path / "out"
    one_line_refusal(uvms_run("--scenario", str(path), "--out", str(out)), "not a text file")
    assert not out.exists()


def test_a_run_of_fewer_than_the_minimum_steps_is_refused(tmp_path):
    path = scenario(
        tmp_path, "duration_s: 3.0\ntiming: {control_rate_hz: 0.1, plant_step_s: 0.01}\n"
    )
    out = tmp_path / "out"
    line = one_line_refusal(uvms_run("--scenario", str(path), "--out", str(out)), "control step")
    assert f"at least {preflight.MIN_CONTROL_STEPS}" in line
    assert not out.exists()


def test_an_absurd_duration_is_refused(tmp_path):
    path = scenario(tmp_path, "duration_s: 1.0e+9\n")
    out = tmp_path / "out"
    one_line_refusal(uvms_run("--scenario", str(path), "--out", str(out)), "duration_s", "limit")
    assert not out.exists()


def test_a_trajectory_error_is_refused_before_any_node_starts(tmp_path):
    # the arc's centre on its start point: the planner's trajectory code refuses it
    body = (
        "trajectory: {type: arc, start_m: [-0.9, 0.7, 0.0], end_m: [-2.11, 1.1, 1.35],\n"
        "  centre_m: [-0.9, 0.7, 0.0], duration_s: 30.0}\n"
    )
    path = scenario(tmp_path, body)
    out = tmp_path / "out"
    result = uvms_run("--scenario", str(path), "--out", str(out))
    one_line_refusal(result, "trajectory.centre_m", "must differ")
    assert not out.exists()  # so the corrected command runs without cleaning up
    assert "started the" not in result.stdout + result.stderr


def test_a_bad_value_is_quoted_short_not_the_whole_file(tmp_path):
    path = scenario(tmp_path, "description: ../../../../etc/passwd\n")
    line = one_line_refusal(uvms_run("--scenario", str(path), "--out", str(tmp_path / "out")))
    assert "description" in line
    quoted_value = line.split("got ", 1)[1]
    assert len(quoted_value) <= QUOTED_MAX_CHARS
