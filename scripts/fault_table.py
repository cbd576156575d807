"""``make faults``: a handful of issue 11's faults against short `uvms run`s, as one table.

Each fault is one `uvms run` subprocess of proposed_c1 on a 2 s arc (``extends: paper_arc``) in a
temporary folder, this host only (uvms_bringup.isolation), with the fault applied from outside,
by a node of this script on the run's domain (from the runner's log; started with the nodes, so
discovered before the run) once /clock passes 0.5 s:

* a killed planner: SIGKILL to the planner's process (its pid from the runner's log);
* a NaN state, a forged far-ahead stamp: five ``odometry`` + ``joint_states`` pairs, NaN in p_x,
  or stamped 1000 s ahead;
* a divergent scenario: a current of 100 m/s;
* ROS_SECURITY_ENABLE=true; ``--jobs 0``.

Printed per fault: what must hold (issue 11), what was observed (exit code and the run's one-line
reason, with the rejections the nodes reported on /diagnostics as the bag holds them), and the
data lost (whether the bag reads, steps recorded of the run's). About two minutes of two cores;
not part of `make test`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uvms_bringup import isolation
from uvms_model.paths import config_dir

REPO = Path(__file__).resolve().parents[1]
DURATION_S = 2.0
CASE = "proposed_c1"
MID_RUN_S = 0.5
WAIT_S = 120.0


@dataclass(frozen=True)
class Fault:
    name: str
    expected: str
    scenario_extra: str = ""
    options: tuple[str, ...] = ()
    env: tuple[tuple[str, str], ...] = ()
    during: Callable[[Path, _Injector], None] | None = None  # (run folder, ...), at t >= 0.5 s


def _environment(extra: tuple[tuple[str, str], ...]) -> dict[str, str]:
    env = dict(os.environ)
    for leaked in ("ROS_DOMAIN_ID", "ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "ROS_NAMESPACE"):
        env.pop(leaked, None)
    isolation.apply(env, isolation.HOST)
    env["PYTHONUNBUFFERED"] = "1"
    env.update(extra)
    return env


def _log_value(run_dir: Path, pattern: str) -> str | None:
    log = run_dir / "logs" / "runner.log"
    match = re.search(pattern, log.read_text()) if log.is_file() else None
    return match.group(1) if match else None


class _Injector:
    """The runner's GraphMonitor on a run's domain (its /clock), and publishers of states."""

    def __init__(self, domain_id: int):
        from msg_defs.topics import JOINT_STATES, ODOMETRY
        from uvms_bringup.monitor import GraphMonitor

        self.monitor = GraphMonitor(domain_id)
        self.publishers = {
            topic.name: self.monitor.node.create_publisher(topic.msg_type, topic.name, topic.qos)
            for topic in (ODOMETRY, JOINT_STATES)
        }

    @property
    def sim_time(self) -> float:
        return self.monitor.sim_time

    def close(self) -> None:
        self.monitor.close()


def _wait(condition: Callable[[], Any], timeout: float) -> Any:
    deadline = time.monotonic() + timeout
    while not (value := condition()) and time.monotonic() < deadline:
        time.sleep(0.02)
    return value


def _kill_planner(run_dir: Path, injector: _Injector) -> None:
    pid = _log_value(run_dir, r"started the planner \(pid (\d+)\)")
    if pid is not None:
        with contextlib.suppress(ProcessLookupError):  # the run ended already: the table says
            os.kill(int(pid), signal.SIGKILL)


def _send_state(nan: bool, ahead_s: float) -> Callable[[Path, _Injector], None]:
    def send(run_dir: Path, injector: _Injector) -> None:
        from msg_defs import convert
        from uvms_model.scenario import load_scenario, scenario_path

        scenario = load_scenario(scenario_path("paper_arc"))
        odometry, joints = convert.state_to_messages(
            scenario.initial_state, scenario.description.arm_joints, injector.sim_time + ahead_s
        )
        if nan:
            odometry.pose.pose.position.x = float("nan")
        for _ in range(5):  # a few: the planner and controller count each one they refuse
            injector.publishers["odometry"].publish(odometry)
            injector.publishers["joint_states"].publish(joints)
            time.sleep(0.02)

    return send


FAULTS = (
    Fault(
        "planner killed (SIGKILL) mid-run",
        "exit 1 naming the planner; bag readable, steps so far kept",
        during=_kill_planner,
    ),
    Fault(
        "NaN odometry injected",
        "refused and counted on /diagnostics; run completes (exit 0)",
        during=_send_state(nan=True, ahead_s=0.0),
    ),
    Fault(
        "state stamped 1000 s ahead",
        "refused and counted, never adopted; run completes (exit 0)",
        during=_send_state(nan=False, ahead_s=1000.0),
    ),
    Fault(
        "divergent: current 100 m/s",
        "one-line error, ERROR on /diagnostics, exit 1; bag readable",
        scenario_extra="disturbances:\n  current:\n    velocity_ned_m_s: [100.0, 0.0, 0.0]\n",
    ),
    Fault(
        "ROS_SECURITY_ENABLE=true",
        "refused in one line, non-zero exit; never unsecured",
        env=(("ROS_SECURITY_ENABLE", "true"),),
    ),
    Fault("--jobs 0", "refused in one line, non-zero exit", options=("--jobs", "0")),
)


def _scenario(folder: Path, extra: str) -> Path:
    shutil.copy(config_dir() / "scenarios" / "paper_arc.yaml", folder / "paper_arc.yaml")
    path = folder / "fault.yaml"
    path.write_text(f"extends: paper_arc\nname: fault\nduration_s: {DURATION_S}\n{extra}")
    return path


def _data(run_dir: Path, expected_steps: int) -> tuple[str, str]:
    """(data lost, the nodes' rejections) of the run's bag."""
    from uvms_analysis.bag import BagError
    from uvms_analysis.run_record import read_run
    from uvms_analysis.salvage import readable_bag

    bags = sorted({p.parent for p in run_dir.glob("**/*.mcap")}) if run_dir.is_dir() else []
    if not bags:
        return "no bag", ""
    try:
        with readable_bag(bags[0]) as (path, recovery):
            record, extras = read_run(path)
    except BagError as error:
        return f"bag unreadable: {str(error)[-60:]}", ""
    lost = "bag readable" if recovery is None else "bag recovered (truncated)"
    nodes = extras["contract"]["nodes"]
    rejections = ", ".join(
        f"{node.removeprefix('uvms_')} {report['rejected_messages']}"
        for node, report in nodes.items()
    )
    by_topic = extras["contract"]["messages"].values()
    refused = sum(n for reasons in by_topic for n in reasons.values())
    kept_out = f", {refused} recorded messages against the contract kept out" if refused else ""
    return f"{lost}, {record.t.size}/{expected_steps} steps{kept_out}", rejections


def _reason(stderr: str) -> str:
    """The one-line reason of a run's stderr: its first ``uvms run:`` error (without the log
    excerpt that follows) and the first ERROR a node logged (unless the error says it already),
    else the last line."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    errors = [x for x in lines if x.startswith("uvms run:") and "warning:" not in x]
    if not errors:
        return lines[-1].split(" -> ")[0] if lines else "(nothing on stderr)"
    reason = errors[0].removeprefix("uvms run: ").split("; its last log lines")[0]
    logged = [x.split("]: ", 1)[-1] for x in lines if x.startswith("[ERROR]")]
    return f"{reason} ({logged[0]})" if logged and logged[0] not in reason else reason


def run_fault(fault: Fault, root: Path) -> tuple[str, str, str, str]:
    """(fault, expected, observed, data lost) of one fault."""
    from uvms_model.scenario import load_scenario

    folder = root / re.sub(r"\W+", "_", fault.name)
    folder.mkdir()
    scenario = _scenario(folder, fault.scenario_extra)
    expected_steps = round(DURATION_S / load_scenario(scenario).control_period_s) + 1
    out = folder / "out"
    command = [sys.executable, "-m", "uvms_bringup.cli", "run", "--scenario", str(scenario)]
    command += ["--case", CASE, "--out", str(out), "--timeout", "60", *fault.options]
    stderr_path = folder / "stderr.txt"
    with stderr_path.open("w") as stderr:
        run = subprocess.Popen(
            command,
            cwd=REPO,
            env=_environment(fault.env),
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            text=True,
        )
        run_dir = out / CASE
        try:
            if fault.during is not None:
                domain = _wait(
                    lambda: run.poll() is None and _log_value(run_dir, r"ROS domain (\d+)"),
                    WAIT_S,
                )
                if domain:  # on the domain while the nodes start: discovered before the run
                    injector = _Injector(int(domain))
                    try:
                        if _wait(lambda: injector.sim_time >= MID_RUN_S, WAIT_S):
                            fault.during(run_dir, injector)
                    finally:
                        injector.close()
            code = run.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            run.send_signal(signal.SIGINT)
            code = run.wait(30)
    reason = _reason(stderr_path.read_text())
    lost, rejections = _data(run_dir, expected_steps)
    observed = f"exit {code}: {reason[:160]}"
    if rejections:
        observed += f" [rejected: {rejections}]"
    return fault.name, fault.expected, observed, lost


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--keep", type=Path, help="keep the runs' folders here (else a tmp dir)")
    args = parser.parse_args(argv)
    isolation.apply(os.environ, isolation.HOST)  # before this process's first rclpy.init
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="uvms_faults_") as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        rows = []
        for fault in FAULTS:
            rows.append(run_fault(fault, root))
            print(f"  ran: {fault.name} ({time.monotonic() - started:.0f} s)", file=sys.stderr)
    header = ("fault", "expected", "observed", "data lost")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for row in rows:
        print("| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |")
    print(f"\n{len(rows)} faults in {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
