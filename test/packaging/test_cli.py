"""The executables start: `uvms --help` and `uvms bench` work, each node executable starts and
refuses a bad parameter with one line (their full behaviour is tested in test/nodes)."""

import subprocess
import sys
from pathlib import Path

import pytest

from uvms_bringup import cli

REPO = Path(__file__).resolve().parents[2]
SUBCOMMANDS = ("run", "analyse", "replay", "bench")

# executable -> the module `python -m` runs when the console script is not installed
NODE_EXECUTABLES = {
    "uvms_plant": "uvms_plant",
    "uvms_planner": "uvms_planner",
    "uvms_controller": "uvms_controller",
}


def command_for(executable: str, module: str) -> list[str]:
    """The venv's console script when installed (`make setup`), else `python -m module`."""
    script = Path(sys.executable).parent / executable
    return [str(script)] if script.is_file() else [sys.executable, "-m", module]


def run(command: list[str]) -> subprocess.CompletedProcess[str]:
    """Run ``command`` from the repository root, capturing its text output."""
    return subprocess.run(
        command, cwd=REPO, capture_output=True, text=True, timeout=60, check=False
    )


def test_uvms_help_lists_the_four_subcommands() -> None:
    result = run(command_for("uvms", "uvms_bringup.cli") + ["--help"])
    assert result.returncode == 0, result.stderr
    for subcommand in SUBCOMMANDS:
        assert subcommand in result.stdout


@pytest.mark.parametrize("subcommand", SUBCOMMANDS)
def test_each_subcommand_has_its_own_help(subcommand: str) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main([subcommand, "--help"])
    assert exit_info.value.code == 0


def test_replay_without_a_bag_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["replay"])
    assert exit_info.value.code == cli.USAGE_EXIT_CODE
    assert "bag" in capsys.readouterr().err


@pytest.mark.parametrize("executable", ["uvms_plant", "uvms_planner", "uvms_controller"])
def test_node_executable_starts_and_refuses_a_bad_parameter(executable: str) -> None:
    command = command_for(executable, NODE_EXECUTABLES[executable])
    result = run([*command, "--ros-args", "-p", "scenario:=no_such_scenario"])
    assert result.returncode == 2, result.stderr
    assert "no_such_scenario" in result.stderr
    assert "Traceback" not in result.stderr


def test_bench_runs_every_bench_script_and_reports_failures(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    bench_dir = tmp_path / "bench"
    bench_dir.mkdir()
    (bench_dir / "bench_fast.py").write_text("print('fast: 1.0 ms')\n")
    (bench_dir / "bench_broken.py").write_text("raise SystemExit(3)\n")
    (bench_dir / "helper.py").write_text("raise SystemExit('not a benchmark')\n")

    assert cli.run_bench(bench_dir=bench_dir) == 1
    out = capfd.readouterr().out
    assert "fast: 1.0 ms" in out
    assert "bench_broken.py: exit code 3" in out
    assert "helper" not in out

    assert cli.run_bench(["fast"], bench_dir=bench_dir) == 0


def test_bench_without_a_bench_folder_skips_with_a_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.run_bench(bench_dir=tmp_path / "bench") == 0
    assert "no benchmarks here" in capsys.readouterr().out


@pytest.mark.parametrize("module", ["uvms_plant", "uvms_planner", "uvms_controller"])
def test_node_help_prints_the_parameters_and_starts_no_node(module: str) -> None:
    result = subprocess.run(
        [sys.executable, "-m", module, "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: {module}")
    assert "scenario = 'paper_arc'" in result.stdout and "read-only" in result.stdout
    assert "mode = 'lockstep'" in result.stdout
    assert "[INFO]" not in result.stderr  # no node was started


def test_allocator_help_prints_its_parameters_and_starts_no_node() -> None:
    result = run(command_for("uvms_allocator", "uvms_controller.allocator") + ["--help"])
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: uvms_allocator")
    assert "thruster_output = 'pwm'" in result.stdout and "wrench_timeout_s" in result.stdout
    assert "[INFO]" not in result.stderr
