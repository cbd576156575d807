"""uvms_bringup/monte_carlo.py: `uvms run --seeds N`, seeded variations through the graph.

Pure part (no ROS): the variation files, the summary of given per-seed metrics, a failing seed,
Ctrl-C, the usage errors; run_one is replaced by a fake that makes metrics from the seed's
scenario file. Graph part: `uvms run --seeds 2 --jobs 2` of a 2 s arc, its summary checked
against the metrics of the two bags. Dask part (uvms_bringup/cluster.py, `--cluster`): the
embedded LocalCluster (two worker processes, the library loop, a 1 s arc) gives the per-seed
metrics and summary of `--jobs 2` in this process and listens on 127.0.0.1 only; an in-process
cluster (threads, reached by its tcp:// address like a remote scheduler) runs the fakes: failed
seeds reported, Ctrl-C, a worker that does not see --out.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import matplotlib.image
import numpy as np
import psutil
import pytest

from uvms_bringup import cli, cluster, isolation, monte_carlo
from uvms_bringup.runner import RunOutcome
from uvms_model.paths import config_dir
from uvms_model.scenario import load_scenario, scenario_path

REPO = Path(__file__).resolve().parents[2]
PAPER_ARC = scenario_path("paper_arc")


def short_arc(folder: Path, duration_s: float) -> Path:
    """``extends: paper_arc`` with another duration (as test/graph/conftest.py does)."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(config_dir() / "scenarios" / "paper_arc.yaml", folder / "paper_arc.yaml")
    path = folder / "short_arc.yaml"
    path.write_text(f"extends: paper_arc\nname: short_arc\nduration_s: {duration_s}\n")
    return path


# --- pure: variations and summary ---------------------------------------------------------------


def test_variation_files_are_distinct_per_seed_and_reproducible(tmp_path):
    first = monte_carlo.write_variations(PAPER_ARC, [0, 1, 2, 3], tmp_path / "a")
    again = monte_carlo.write_variations(PAPER_ARC, [0, 1, 2, 3], tmp_path / "b")
    alone = monte_carlo.write_variations(PAPER_ARC, [2], tmp_path / "c")
    texts = {seed: path.read_text() for seed, path in first.items()}
    assert {seed: path.read_text() for seed, path in again.items()} == texts
    assert alone[2].read_text() == texts[2]  # a seed's file does not depend on the others
    assert len(set(texts.values())) == 4
    loaded = [load_scenario(path) for path in first.values()]
    speeds = [np.linalg.norm(s.current["velocity_ned_m_s"]) for s in loaded]
    masses = [s.payload.mass_kg for s in loaded]
    assert len(set(speeds)) == 4 and len(set(masses)) == 4
    assert [s.model_error["seed"] for s in loaded] == [0, 1, 2, 3]


def _fake_metrics(scenario_file: Path) -> dict[str, float | int | str]:
    """Metrics made from the variation, so that each seed's numbers are known and differ."""
    scenario = load_scenario(scenario_file)
    speed = float(np.linalg.norm(scenario.current["velocity_ned_m_s"]))
    return {
        "case": "proposed_c1",
        "scenario": scenario.name,
        "ee_position_error_rms_m": 0.001 + 0.01 * speed,
        "joint_limit_margin_min_rad": 1.0 - 0.1 * scenario.payload.mass_kg,
        "energy_J": 10.0 + scenario.payload.mass_kg,
        "vehicle_pitch_max_abs_deg": 5.0 + speed,
        "steps": 201,
        "domain_id": 42,
    }


class _FakeRuns:
    """Stands in for runner.run_one: seed ``raises`` raises, seed ``fails`` returns an error."""

    def __init__(self, raises: int | None = None, fails: int | None = None):
        self.raises, self.fails = raises, fails
        self.ran: list[int] = []

    def __call__(self, spec, stop, progress):
        seed = int(spec.out.name.removeprefix("seed_"))
        self.ran.append(seed)
        progress(spec.case, 1.0, spec.duration_s, 2.0)
        if seed == self.raises:
            raise RuntimeError("no free ROS domain (fake)")
        if seed == self.fails:
            return RunOutcome(spec.case, spec.run_dir, error="the planner died (fake)")
        metrics = _fake_metrics(spec.scenario_path)
        spec.run_dir.mkdir(parents=True)
        (spec.run_dir / "metrics.json").write_text(json.dumps(metrics))
        return RunOutcome(spec.case, spec.run_dir, metrics=metrics)


def test_summary_of_the_seeds_matches_numpy_and_names_the_worst_seed(tmp_path, monkeypatch):
    monkeypatch.setattr(monte_carlo, "run_one", _FakeRuns())
    out, stream = tmp_path / "mc", io.StringIO()
    code = monte_carlo.run_monte_carlo(
        "paper_arc", "proposed_c1", 6, out, seed_base=10, jobs=2, stream=stream
    )
    assert code == 0, stream.getvalue()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == list(range(10, 16)) and summary["completed"] == 6
    assert summary["failed"] == [] and summary["not_run"] == []
    expected = [
        _fake_metrics(out / "variations" / f"paper_arc_mc{s:03d}.yaml") for s in range(10, 16)
    ]
    assert [run["metrics"] for run in summary["runs"]] == expected
    stats = summary["statistics"]
    assert "domain_id" not in stats and "case" not in stats
    for key in ("ee_position_error_rms_m", "energy_J", "joint_limit_margin_min_rad"):
        values = np.array([m[key] for m in expected])
        smaller_is_worse = key == "joint_limit_margin_min_rad"
        worst = values.argmin() if smaller_is_worse else values.argmax()
        assert stats[key]["n"] == 6
        assert stats[key]["mean"] == pytest.approx(values.mean(), rel=1e-12)
        assert stats[key]["std"] == pytest.approx(values.std(), rel=1e-12)
        assert stats[key]["worst"] == values[worst]
        assert stats[key]["worst_seed"] == 10 + worst
        assert stats[key]["best"] == (values.max() if smaller_is_worse else values.min())
        for p in (50, 90, 95):
            assert stats[key][f"p{p}"] == pytest.approx(np.percentile(values, p), rel=1e-12)
    assert stats["steps"]["worst_seed"] is None  # every seed took 201 steps: no worst one
    # the variation parameters of each seed are in the summary, as in its scenario file
    for run in summary["runs"]:
        scenario = load_scenario(run["scenario_file"])
        assert run["variation"]["payload_mass_kg"] == scenario.payload.mass_kg
        assert run["variation"]["model_error"] == {"random": 0.1, "seed": run["seed"]}
    table = (out / "summary.md").read_text()
    assert "| energy_J | 6 |" in table and table.count("| ok |") == 6
    assert matplotlib.image.imread(out / "histograms.png").std() > 0.01


@pytest.mark.parametrize("where", ["threads", "cluster"])
def test_a_failing_seed_is_reported_and_the_others_still_finish(
    tmp_path, monkeypatch, request, where
):
    """In two threads of this process, and on a cluster (the in-process one, by its address)."""
    fake = _FakeRuns(raises=1, fails=3)
    monkeypatch.setattr(monte_carlo, "run_one", fake)
    address = request.getfixturevalue("threads_cluster") if where == "cluster" else None
    out, stream = tmp_path / "mc", io.StringIO()
    code = monte_carlo.run_monte_carlo(
        "paper_arc", "proposed_c1", 5, out, jobs=2, cluster=address, stream=stream
    )
    assert code == 1
    assert sorted(fake.ran) == [0, 1, 2, 3, 4]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == 3
    assert summary["failed"] == [
        {"seed": 1, "error": "RuntimeError: no free ROS domain (fake)"},
        {"seed": 3, "error": "the planner died (fake)"},
    ]
    assert summary["statistics"]["energy_J"]["n"] == 3
    assert [r["status"] for r in summary["runs"]] == ["ok", "failed", "ok", "failed", "ok"]
    text = stream.getvalue()
    assert "FAILED seed 1: RuntimeError: no free ROS domain (fake)" in text
    assert "FAILED seed 3: the planner died (fake)" in text
    assert "seeds 5/5 finished, 0 running, 2 failed" in text
    assert "seed 3 failed:" in (out / "summary.md").read_text()
    if address is not None:
        assert f"on the Dask cluster {address}" in text


def test_an_interrupt_stops_starting_seeds_and_exits_130(tmp_path, monkeypatch):
    def interrupted_first(spec, stop, progress):
        stop.set()  # what Ctrl-C does (runner.stop_on_signals)
        return RunOutcome(spec.case, spec.run_dir, error="interrupted at t = 0.50 s",
                          interrupted=True)  # fmt: skip

    monkeypatch.setattr(monte_carlo, "run_one", interrupted_first)
    out, stream = tmp_path / "mc", io.StringIO()
    assert monte_carlo.run_monte_carlo("paper_arc", "pse_c1", 3, out, stream=stream) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] == [0] and summary["not_run"] == [1, 2]
    assert summary["failed"] == [] and summary["statistics"] == {}


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_one_line_rewritten_in_place_on_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setattr(monte_carlo, "run_one", _FakeRuns())
    stream = _Terminal()
    assert monte_carlo.run_monte_carlo("paper_arc", "pse_c1", 2, tmp_path, stream=stream) == 0
    text = stream.getvalue()
    assert "\r\x1b[K[" in text and "seeds 2/2 finished, 0 running, 0 failed, elapsed" in text
    assert "ETA 00:00" in text


def test_a_second_run_into_the_same_folder_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(monte_carlo, "run_one", _FakeRuns())
    assert (
        monte_carlo.run_monte_carlo("paper_arc", "pse_c1", 1, tmp_path, stream=io.StringIO()) == 0
    )
    stream = io.StringIO()
    assert monte_carlo.run_monte_carlo("paper_arc", "pse_c1", 1, tmp_path, stream=stream) == 1
    assert "not overwriting" in stream.getvalue()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--case", "all", "--seeds", "2"], "--seeds 2: expected a single --case, not all"),
        (["--case", "pse_c1", "--seeds", "0"], "--seeds 0: expected at least 1"),
        (["--case", "pse_c1", "--seed-base", "3"], "--seed-base needs --seeds"),
    ],
)
def test_seeds_usage_errors_exit_2_before_anything_runs(tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    assert cli.main(["run", "--scenario", "paper_arc", "--out", str(out), *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


# --- graph: two seeds through the node graph ---------------------------------------------------

# Metrics that the bag determines (not the wall clock).
FROM_BAG = (
    "ee_position_error_rms_m",
    "ee_position_error_max_m",
    "ee_position_error_final_m",
    "ee_orientation_error_rms_rad",
    "vehicle_pitch_max_abs_deg",
    "vehicle_roll_max_abs_deg",
    "joint_limit_margin_min_rad",
    "energy_J",
    "control_total_variation",
    "steps",
)


@pytest.mark.graph
@pytest.mark.slow
def test_two_seeds_run_in_parallel_and_their_summary_matches_the_bags(tmp_path):
    from uvms_analysis.run_record import metrics_from_bag

    scenario = short_arc(tmp_path / "scenarios", duration_s=2.0)
    out = tmp_path / "mc"
    env = dict(os.environ)
    for leaked in ("ROS_DOMAIN_ID", "ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "ROS_NAMESPACE"):
        env.pop(leaked, None)
    env.update(PYTHONUNBUFFERED="1")  # this host only: test/conftest.py applied the isolation
    seeds = ("--case", "proposed_c1", "--seeds", "2", "--jobs", "2")
    run = ["run", "--scenario", str(scenario), "--out", str(out), *seeds]
    command = [sys.executable, "-m", "uvms_bringup.cli", *run]
    started = time.monotonic()
    result = subprocess.run(
        command, cwd=REPO, env=env, capture_output=True, text=True, timeout=240, check=False
    )
    wall = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    print(f"uvms run --seeds 2 --jobs 2 of a 2 s arc: {wall:.1f} s of wall time")
    assert "seeds 2/2 finished, 0 running, 0 failed" in result.stderr

    bags = [out / f"seed_{s:03d}" / "bag" for s in (0, 1)]
    from_bags = [metrics_from_bag(bag) for bag in bags]
    assert [m["scenario"] for m in from_bags] == ["short_arc_mc000", "short_arc_mc001"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == 2 and summary["failed"] == []
    for run, metrics in zip(summary["runs"], from_bags, strict=True):
        for key in FROM_BAG:
            assert run["metrics"][key] == pytest.approx(metrics[key], rel=1e-12), key
    for key in FROM_BAG:
        values = np.array([m[key] for m in from_bags], dtype=float)
        stats = summary["statistics"][key]
        worst = values.min() if key == "joint_limit_margin_min_rad" else values.max()
        assert stats["mean"] == pytest.approx(values.mean(), rel=1e-12), key
        assert stats["worst"] == pytest.approx(worst, rel=1e-12), key
    # the variations did something: the two seeds' results differ
    for key in ("ee_position_error_rms_m", "vehicle_pitch_max_abs_deg", "energy_J"):
        assert from_bags[0][key] != pytest.approx(from_bags[1][key], rel=1e-6), key

    image = matplotlib.image.imread(out / "histograms.png")
    pixels = image.reshape(-1, image.shape[-1])
    assert len(np.unique(pixels, axis=0)) > 10 and image.std() > 0.01
    assert "| ee_position_error_rms_m | 2 |" in (out / "summary.md").read_text()


def test_an_interrupt_with_parallel_seeds_lets_the_running_ones_end_and_starts_no_more(
    tmp_path, monkeypatch
):
    started = threading.Barrier(2)  # two seeds run at once before the interrupt

    def runs(spec, stop, progress):
        seed = int(spec.run_dir.name.split("_")[-1])
        if seed < 2:
            started.wait(timeout=10)
            stop.set()  # what Ctrl-C does (runner.stop_on_signals)
            return RunOutcome(spec.case, spec.run_dir, error="interrupted", interrupted=True)
        return RunOutcome(spec.case, spec.run_dir, metrics={"energy_J": 1.0})

    monkeypatch.setattr(monte_carlo, "run_one", runs)
    out, stream = tmp_path / "mc", io.StringIO()
    code = monte_carlo.run_monte_carlo("paper_arc", "pse_c1", 5, out, jobs=2, stream=stream)
    assert code == 130
    summary = json.loads((out / "summary.json").read_text())
    assert sorted(summary["interrupted"]) == [0, 1]
    assert summary["not_run"] == [2, 3, 4]
    assert summary["failed"] == []


# --- Dask: the seeds on a cluster (uvms_bringup/cluster.py) ------------------------------------


def _reproducible(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k not in monte_carlo.WALL_CLOCK_METRICS}


@pytest.mark.slow
def test_two_local_cluster_workers_give_the_metrics_of_jobs_2(tmp_path):
    scenario = short_arc(tmp_path / "scenarios", duration_s=1.0)
    outs, texts = {}, {}
    for name, where in (("jobs", None), ("dask", cluster.LOCAL)):
        stream = io.StringIO()
        outs[name] = tmp_path / name
        code = monte_carlo.run_monte_carlo(
            str(scenario),
            "proposed_c1",
            3,
            outs[name],
            jobs=2,
            via="library",
            cluster=where,
            stream=stream,
        )
        texts[name] = stream.getvalue()
        assert code == 0, texts[name]
    assert "on the Dask cluster local" in texts["dask"]
    assert "seeds 3/3 finished, 0 running, 0 failed" in texts["dask"]
    summaries = {n: json.loads((out / "summary.json").read_text()) for n, out in outs.items()}
    assert summaries["dask"]["via"] == "library" and summaries["dask"]["completed"] == 3
    for jobs_run, dask_run in zip(
        summaries["jobs"]["runs"], summaries["dask"]["runs"], strict=True
    ):
        assert dask_run["seed"] == jobs_run["seed"]
        written = json.loads((Path(dask_run["run_dir"]) / "metrics.json").read_text())
        assert _reproducible(written) == _reproducible(dask_run["metrics"])
        assert _reproducible(dask_run["metrics"]) == _reproducible(jobs_run["metrics"])
        assert written["steps"] == 101  # 1 s at 100 Hz, both ends
    for key, stats in summaries["jobs"]["statistics"].items():
        if key not in monte_carlo.WALL_CLOCK_METRICS:
            assert summaries["dask"]["statistics"][key] == stats, key
    # the seeds differ from each other: the variations reached the workers
    rms = [run["metrics"]["ee_position_error_rms_m"] for run in summaries["dask"]["runs"]]
    assert len(set(rms)) == 3


@pytest.mark.slow
def test_ctrl_c_on_the_terminal_stops_a_local_cluster_campaign_in_order(tmp_path):
    """The terminal's SIGINT reaches the whole foreground process group: the LocalCluster's
    workers (a process group of their own) must not die of it, or the campaign hangs."""
    scenario = short_arc(tmp_path / "scenarios", duration_s=20.0)
    out, log = tmp_path / "mc", tmp_path / "stderr.txt"
    seeds = ("--seeds", "4", "--jobs", "2", "--via", "library", "--cluster", "local")
    command = [sys.executable, "-m", "uvms_bringup.cli", "run", "--scenario", str(scenario)]
    command += ["--case", "proposed_c1", "--out", str(out), *seeds]
    with log.open("w") as stderr:
        run = subprocess.Popen(command, cwd=REPO, stderr=stderr, start_new_session=True)
    try:
        deadline = time.monotonic() + 180
        while "seed 0: " not in log.read_text() and "seed 1: " not in log.read_text():
            assert run.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.2)
        os.killpg(run.pid, signal.SIGINT)  # what Ctrl-C on the terminal does
        assert run.wait(timeout=120) == 130, log.read_text()
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
    summary = json.loads((out / "summary.json").read_text())
    assert 1 <= summary["completed"] < 4 and summary["failed"] == []
    assert summary["interrupted"] or summary["not_run"]
    assert "Traceback" not in log.read_text()


def test_the_local_cluster_listens_on_loopback_only():
    with cluster.connect(cluster.LOCAL, 2) as client:
        info = client.scheduler_info()
        assert len(info["workers"]) == 2
        addresses = [info["address"], *info["workers"]]
        addresses += [worker["nanny"] for worker in info["workers"].values()]
        assert all(a.startswith(f"tcp://{cluster.LOOPBACK}:") for a in addresses), addresses
        here = psutil.Process()
        listening = [
            (process.pid, connection.laddr)
            for process in [here, *here.children(recursive=True)]
            for connection in process.net_connections(kind="inet")
            if connection.status == psutil.CONN_LISTEN
        ]
    assert len(listening) >= 5  # scheduler, its HTTP port, two workers, two nannies
    assert all(laddr.ip == cluster.LOOPBACK for _, laddr in listening), listening


@pytest.fixture(scope="module")
def threads_cluster():
    """An in-process cluster of two one-thread workers on 127.0.0.1: fakes patched here apply."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",  # not inproc: reached by address, as a remote scheduler is
        host=cluster.LOOPBACK,
        dashboard_address=f"{cluster.LOOPBACK}:0",
    ) as local:
        yield local.scheduler_address


def test_an_interrupt_cancels_the_seeds_not_started_and_stops_the_running_ones(
    tmp_path, monkeypatch, threads_cluster
):
    stop = threading.Event()
    progress = monte_carlo.MonteCarloProgress(4, io.StringIO())

    def runs(spec, seed_stop, report):
        seed = int(spec.run_dir.name.removeprefix("seed_"))
        if seed == 0:  # Ctrl-C (runner.stop_on_signals) once both seeds run, as the client sees
            deadline = time.monotonic() + 30
            while "2 running" not in progress.line() and time.monotonic() < deadline:
                time.sleep(0.05)
            stop.set()
        deadline = time.monotonic() + 30
        while not seed_stop.is_set() and time.monotonic() < deadline:
            report(spec.case, 0.5, 30.0, None)  # the stop request comes with the reports
            time.sleep(0.05)
        assert seed_stop.is_set(), "the stop did not reach the worker"
        return RunOutcome(spec.case, spec.run_dir, error="interrupted", interrupted=True)

    monkeypatch.setattr(monte_carlo, "run_one", runs)
    files = monte_carlo.write_variations(
        monte_carlo.checked_scenario("paper_arc", "lockstep", io.StringIO())[0],
        range(4),
        tmp_path / "variations",
    )
    specs = {
        seed: monte_carlo.SeedRunSpec(f, f.stem, 30.0, "pse_c1", tmp_path / f"seed_{seed:03d}")
        for seed, f in files.items()
    }
    outcomes = cluster.run_on_cluster(threads_cluster, 2, specs, "graph", stop, progress)
    assert [outcomes[s].interrupted for s in (0, 1)] == [True, True]
    assert outcomes[2] is None and outcomes[3] is None


def test_workers_that_do_not_see_the_output_folder_are_named(tmp_path, threads_cluster):
    with cluster.connect(threads_cluster, 2) as client:
        cluster.check_workers(client, tmp_path)
        with pytest.raises(cluster.ClusterError, match=r"2 worker\(s\) do not see .*same path"):
            cluster.check_workers(client, tmp_path / "elsewhere")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--cluster", "local"], "--cluster needs --seeds"),
        (["--seeds", "2", "--cluster", "127.0.0.1:8786"], "expected local or tcp://HOST:PORT"),
        (["--seeds", "2", "--network", "external", "--cluster", "local"], "needs --network host"),
        (["--seeds", "2", "--via", "library", "--mode", "realtime"], "lockstep only"),
    ],
)
def test_cluster_usage_errors_exit_2_before_anything_runs(
    tmp_path, capsys, monkeypatch, extra, message
):
    monkeypatch.setenv(isolation.NETWORK_VARIABLE, isolation.HOST)  # cli.main sets --network
    out = tmp_path / "out"
    args = ["run", "--scenario", "paper_arc", "--case", "pse_c1", "--out", str(out), *extra]
    assert cli.main(args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
