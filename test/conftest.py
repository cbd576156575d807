"""Shared fixtures: the default description, seeded random UVMS states, the bag of one short
lockstep run of the graph shared by the tests that read a bag, and the library closed loop of
paper_arc's proposed_c1 shared by the tests that compare a bag with it (each made once per
session)."""

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from uvms_bringup import isolation
from uvms_model.description import UvmsDescription, load_description
from uvms_model.paths import config_dir
from uvms_model.state import UvmsState

# DDS of the test session on this host only (uvms_bringup.isolation), before any rclpy.init of
# this process; the processes the tests start inherit it.
isolation.apply(os.environ, isolation.HOST)


@pytest.fixture(scope="session")
def description() -> UvmsDescription:
    return load_description()


@pytest.fixture(scope="session")
def random_state(description):
    """A factory: random_state(rng, speed=0.5) -> a UvmsState of the default description."""
    return lambda rng, speed=0.5: _random_state(rng, description, speed)


def _random_state(
    rng: np.random.Generator, description: UvmsDescription, speed: float
) -> UvmsState:
    """Attitude within ±57° of level, joints inside their limits, random velocities."""
    rpy = rng.uniform([-1.0, -1.0, -np.pi], [1.0, 1.0, np.pi])
    eta = np.concatenate([rng.uniform(-2.0, 2.0, 3), rpy])
    q = rng.uniform(description.q_min + 0.05, description.q_max - 0.05)
    n = description.n_joints
    return UvmsState.from_eta(
        eta, q, nu=speed * rng.standard_normal(6), q_dot=speed * rng.standard_normal(n)
    )


SHORT_RUN_S = 2.0  # simulated length of the shared short run [s]
SHORT_RUN_CASE = "proposed_c1"


def uvms_run(scenario_text: str, name: str, case: str, root: Path) -> Path:
    """The bag of ``uvms run`` of a scenario (YAML text ``scenario_text`` saved as ``name``.yaml
    beside a copy of paper_arc, which it may extend) and ``case``, under ``root``."""
    scenarios = root / "scenarios"
    scenarios.mkdir(parents=True, exist_ok=True)
    shutil.copy(config_dir() / "scenarios" / "paper_arc.yaml", scenarios / "paper_arc.yaml")
    scenario = scenarios / f"{name}.yaml"
    scenario.write_text(scenario_text)
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ROS_NAMESPACE")}
    result = subprocess.run(
        [sys.executable, "-m", "uvms_bringup.cli", "run", "--scenario", str(scenario)]
        + ["--case", case, "--out", str(root / "out")],
        cwd=Path(__file__).resolve().parents[1],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return root / "out" / case / "bag"


@pytest.fixture(scope="session")
def uvms_run_bag():
    """``uvms_run`` (above) as a fixture, for the test modules (conftest is not importable)."""
    return uvms_run


@pytest.fixture(scope="session")
def short_run_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The bag of a short lockstep run of the graph (2 s of paper_arc, proposed_c1)."""
    root = tmp_path_factory.getbasetemp() / "uvms_short_run"
    text = f"extends: paper_arc\nname: short_arc\nduration_s: {SHORT_RUN_S}\n"
    return uvms_run(text, "short_arc", SHORT_RUN_CASE, root)


@pytest.fixture(scope="session")
def paper_arc_loop():
    """The library closed loop (uvms_bringup.closed_loop.run_case) of the full paper_arc
    scenario, proposed_c1: its RunResult (read it, do not change it)."""
    from uvms_bringup.closed_loop import run_case
    from uvms_model.scenario import load_scenario, scenario_path

    return run_case(load_scenario(scenario_path("paper_arc")), "proposed_c1")


@pytest.fixture
def small_disk(tmp_path: Path):
    """A factory: small_disk(kib) -> an empty folder on a tmpfs of that size (a disk that fills
    up); skips the test where mounting is not permitted (not root, no tmpfs)."""
    mounted: list[Path] = []

    def mount(kib: int) -> Path:
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        result = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs", str(folder)],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            pytest.skip(f"cannot mount a small tmpfs: {result.stderr.strip() or 'not permitted'}")
        mounted.append(folder)
        return folder

    yield mount
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True, check=False)


@pytest.fixture
def fill_disk():
    """fill_disk(folder): write a file into ``folder`` until its file system has no space left."""

    def fill(folder: Path) -> None:
        with (folder / "filler").open("wb", buffering=0) as filler:
            with contextlib.suppress(OSError):
                while True:
                    filler.write(b"\0" * 4096)

    return fill
