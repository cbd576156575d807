"""`colcon build` of a copy of the repository installs what `ros2 run uvms <exe>` needs.

colcon (colcon-core + colcon-ros from PyPI) runs in this interpreter, so the ament_python build
uses the venv's setuptools and the installed console scripts start the venv's Python. The checks:
the ament index marker, package.xml and every config/ (and bags/) file under share/, each
executable under lib/uvms/, and `uvms --help` started from the install itself.
"""

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXECUTABLES = (
    "uvms_plant",
    "uvms_planner",
    "uvms_controller",
    "uvms_allocator",
    "uvms_recorder",
    "uvms",
)
PYTHON_PACKAGES = (
    "uvms_model",
    "uvms_planner",
    "uvms_controller",
    "uvms_plant",
    "msg_defs",
    "uvms_ros",
    "uvms_bringup",
    "uvms_analysis",
)

# Not part of the source: at the top, virtual environments, colcon's and the demo's outputs and
# version control; anywhere, caches and egg-info.
IGNORED_AT_TOP = {".venv", "venv", "build", "install", "log", "out", ".git"}
IGNORED_ANYWHERE = shutil.ignore_patterns(
    "__pycache__", "*.pyc", ".pytest_cache", ".ruff_cache", "*.egg-info"
)

# Environment that belongs to some other ROS install or workspace, never to this build.
LEAKY_VARIABLES = (
    "PYTHONPATH",
    "AMENT_PREFIX_PATH",
    "COLCON_PREFIX_PATH",
    "CMAKE_PREFIX_PATH",
    "UVMS_CONFIG_DIR",
    "_ROS_WHEELS_BOOTSTRAP_COMPLETE",
)

COLCON = [
    sys.executable,
    "-c",
    "import sys; from colcon_core.command import main; sys.exit(main())",
]

pytestmark = pytest.mark.slow


def clean_environment(**extra: str) -> dict[str, str]:
    """This process's environment without another workspace's paths, plus ``extra``."""
    env = {key: value for key, value in os.environ.items() if key not in LEAKY_VARIABLES}
    env.update(extra)
    return env


def files_under(root: Path) -> list[Path]:
    """Every file below ``root``, relative to it, sorted."""
    return sorted(path.relative_to(root) for path in root.rglob("*") if path.is_file())


def source_only(folder: str, names: list[str]) -> set[str]:
    """`shutil.copytree` ignore callback: the names in ``folder`` that are not source."""
    ignored = set(IGNORED_ANYWHERE(folder, names))
    if Path(folder) == REPO:
        ignored |= IGNORED_AT_TOP.intersection(names)
    return ignored


def copy_repository(destination: Path) -> Path:
    """Copy the repository's source (no venv, build products or caches) to ``destination``."""
    shutil.copytree(REPO, destination, ignore=source_only, symlinks=True)
    return destination


def colcon_build(root: Path, *options: str) -> None:
    """Run `colcon build` in ``root``; fail with colcon's output when it does not succeed."""
    result = subprocess.run(
        [*COLCON, "build", "--event-handlers", "console_direct+", *options],
        cwd=root,
        env=clean_environment(),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, f"colcon build failed:\n{result.stdout}\n{result.stderr}"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A copy of the repository, built with `colcon build`; yields the copy's root."""
    root = copy_repository(tmp_path_factory.mktemp("colcon") / "uvms")
    # Probes: nested config sub-folders and a bags/ folder must install with their layout.
    probe_config = root / "config" / "_packaging_probe" / "nested" / "probe.yaml"
    probe_config.parent.mkdir(parents=True)
    probe_config.write_text("probe: true\n")
    probe_bag = root / "bags" / "_packaging_probe" / "metadata.yaml"
    probe_bag.parent.mkdir(parents=True, exist_ok=True)
    probe_bag.write_text("probe: true\n")

    colcon_build(root)
    yield root


def installed_site_packages(prefix: Path) -> Path:
    """The install prefix's lib/pythonX.Y/site-packages folder."""
    candidates = sorted(prefix.glob("lib/python3*/site-packages"))
    assert len(candidates) == 1, f"expected one site-packages under {prefix}, got {candidates}"
    return candidates[0]


def install_environment(prefix: Path) -> dict[str, str]:
    """Environment of a sourced install: its python path and ament prefix."""
    return clean_environment(
        PYTHONPATH=str(installed_site_packages(prefix)), AMENT_PREFIX_PATH=str(prefix)
    )


def test_ament_index_marker_and_manifest_are_installed(workspace: Path) -> None:
    prefix = workspace / "install" / "uvms"
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "uvms").is_file()
    assert (prefix / "share" / "uvms" / "package.xml").is_file()


def test_every_config_and_bag_file_is_installed_with_its_sub_folders(workspace: Path) -> None:
    share = workspace / "install" / "uvms" / "share" / "uvms"
    for top in ("config", "bags"):
        source = files_under(workspace / top)
        installed = files_under(share / top)
        assert source, f"nothing under {top}/ to install"
        assert installed == source, f"{top}/ installed differently from the source"
    assert (share / "config" / "_packaging_probe" / "nested" / "probe.yaml").is_file()


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_every_python_package_is_installed(workspace: Path, name: str) -> None:
    installed = installed_site_packages(workspace / "install" / "uvms") / name / "__init__.py"
    assert installed.is_file(), (
        f"{name} is not in the install: setup.py ships only folders with an __init__.py "
        f"(does {name}/__init__.py exist?)"
    )


@pytest.mark.parametrize("executable", EXECUTABLES)
def test_executable_is_installed_where_ros2_run_looks(workspace: Path, executable: str) -> None:
    path = workspace / "install" / "uvms" / "lib" / "uvms" / executable
    assert path.is_file(), f"{path} missing: ros2 run uvms {executable} would not find it"
    assert os.access(path, os.X_OK), f"{path} is not executable"


def run_installed_help(prefix: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Start ``<prefix>/lib/uvms/uvms --help`` the way a sourced install would."""
    return subprocess.run(
        [str(prefix / "lib" / "uvms" / "uvms"), "--help"],
        cwd=cwd,
        env=install_environment(prefix),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_installed_uvms_command_starts_from_the_install(workspace: Path) -> None:
    prefix = workspace / "install" / "uvms"
    env = install_environment(prefix)
    outside = workspace.parent  # not the source copy: imports must come from the install

    where = subprocess.run(
        [sys.executable, "-c", "import uvms_bringup; print(uvms_bringup.__file__)"],
        cwd=outside,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert Path(where.stdout.strip()).is_relative_to(prefix), where.stdout

    result = run_installed_help(prefix, cwd=outside)
    assert result.returncode == 0, result.stderr
    for subcommand in ("run", "analyse", "replay", "bench"):
        assert subcommand in result.stdout


def test_installed_code_finds_the_installed_config(workspace: Path) -> None:
    prefix = workspace / "install" / "uvms"
    result = subprocess.run(
        [sys.executable, "-c", "from uvms_model.paths import config_dir; print(config_dir())"],
        cwd=workspace.parent,
        env=install_environment(prefix),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == prefix / "share" / "uvms" / "config"


def test_symlink_install_also_installs_every_executable(tmp_path: Path) -> None:
    root = copy_repository(tmp_path / "uvms")
    colcon_build(root, "--symlink-install")
    prefix = root / "install" / "uvms"
    for executable in EXECUTABLES:
        assert os.access(prefix / "lib" / "uvms" / executable, os.X_OK), executable
    assert (prefix / "share" / "uvms" / "package.xml").exists()
    result = run_installed_help(prefix, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
