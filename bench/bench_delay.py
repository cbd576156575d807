"""Loop delay in one process: EE RMS and max |pitch| against the odometry delay and rate, with and
without the delay compensation of the real-time nodes (uvms_model.prediction).

The article's scenario (paper_arc: 10 % model error, current, unknown payload), proposed_c1, the
plant at a 2 ms step. Odometry is sampled at ``rate`` Hz and reaches the loop ``delay`` s after
its sampling instant; joint states are sampled every control period (an arm driver at 100 Hz);
each command acts ``--actuation-delay`` s after it is computed. Without compensation the planner
and controller act on the newest state as it is; with it, as the real-time nodes do, the planner
carries the state to now at its own velocity and the controller carries it to when the command
acts on the nominal model under the commands already sent, the reference along its velocity.
No ROS and no wall clock: the figures depend on the model only, not on the machine's load.

By default the planner and the controller step at the instants odometry arrives, the joints
sampled then. ``--node-timing`` holds the samples as the real-time nodes against the bridge double
do: the joints sampled at their own 100 Hz instants, the planner and the controller on their own
timers at other phases (NODE_PHASES), the controller acting on the planner's last reference, so
that the odometry is 26-36 ms old (50 Hz, 20 ms late) where it is 20-30 ms at arrival; the EE
error is taken at the planner's steps (its reference against the true EE then, as the bag's).

Run: ``python bench/bench_delay.py`` (a few points), ``--full`` (delays 0-80 ms x rates 10-100 Hz,
a few minutes) or ``--rates ... --delays ...`` with ``--figure out/bench/delay.png``;
``--params config/params/vehicle/controller.yaml`` for the real-time profile's c1 gains.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from uvms_bringup.closed_loop import CASES, build_planner
from uvms_controller.factory import controller_from_params
from uvms_model.dynamics import Dynamics
from uvms_model.paths import overlaid_parameters, ros_parameters
from uvms_model.prediction import (
    CommandHistory,
    StatePredictor,
    align_joints,
    compensate_delay,
    extrapolate,
)
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.state import UvmsState
from uvms_plant.simulator import PlantSimulator

PLANT_STEP_S = 0.002
QUICK = {"delays_ms": (0, 20, 40), "rates_hz": (50,)}
FULL = {"delays_ms": (0, 10, 20, 40, 80), "rates_hz": (10, 25, 50, 100)}
NS = 1_000_000_000
NODE_PHASES = (1, 3, 2)
"""--node-timing: the plant steps after an odometry sampling instant (a multiple of the control
period) at which the planner steps, the controller steps, the joints are sampled: 2, 6, 4 ms."""


def run(
    delay_s: float,
    rate_hz: float,
    compensate: bool,
    duration_s: float,
    actuation_s: float,
    params: Mapping[str, Any] | None = None,
    node_timing: bool = False,
) -> tuple[float, float]:
    """(EE position RMS [m], max |pitch| [deg]) of one run; ``params``: uvms_controller's
    parameters (default: config/params/controller.yaml); ``node_timing``: the nodes' sample and
    hold (module docstring, NODE_PHASES)."""
    scenario = dataclasses.replace(
        load_scenario(scenario_path("paper_arc")), plant_step_s=PLANT_STEP_S
    )
    case = CASES["proposed_c1"]
    plant = PlantSimulator.from_scenario(scenario)
    planner = build_planner(scenario, case)
    controller = controller_from_params(
        scenario, case.controller, params or ros_parameters("uvms_controller")
    )
    controller.reset()
    predictor = StatePredictor(Dynamics(scenario.nominal_description()), scenario.control_period_s)
    commands = CommandHistory(6 + scenario.description.n_joints)
    dt = scenario.control_period_s
    per_control = round(dt / PLANT_STEP_S)
    sample_every = max(1, round(1.0 / (rate_hz * PLANT_STEP_S)))
    delay_steps, act_steps = round(delay_s / PLANT_STEP_S), round(actuation_s / PLANT_STEP_S)
    odometry: deque[tuple[int, UvmsState]] = deque()  # (sampling step, measured state)
    pending: deque[tuple[int, np.ndarray]] = deque()  # (step it acts from, τ)
    tau_acting = np.zeros(6 + scenario.description.n_joints)
    latest = None
    joints: tuple[int, UvmsState] | None = None  # (sampling step, measured joints)
    plan: tuple[int, Any] | None = None  # (step, the planner's output)
    plan_step, control_step, joints_step = NODE_PHASES if node_timing else (0, 0, 0)
    step_ns = round(PLANT_STEP_S * NS)
    errors, pitches = [], []
    for i in range(round(duration_s / PLANT_STEP_S) + 1):
        if i % sample_every == 0:
            odometry.append((i, plant.measure()))
        while odometry and odometry[0][0] + delay_steps <= i:
            latest = odometry.popleft()
        while pending and pending[0][0] <= i:
            tau_acting = pending.popleft()[1]
        phase = i % per_control
        if phase == joints_step and latest is not None:
            joints = (i, plant.measure())
        if latest is not None and joints is not None and phase in (plan_step, control_step):
            t_ns, stamp_ns, joints_ns = i * step_ns, latest[0] * step_ns, joints[0] * step_ns
            odom, arm = latest[1], joints[1]
            measured = UvmsState(odom.p, odom.quat, arm.q, odom.nu, arm.q_dot)
            state = align_joints(measured, joints_ns, stamp_ns)
            if phase == plan_step:
                carried = extrapolate(state, (t_ns - stamp_ns) / NS, predictor.dynamics.model)
                plan = (t_ns, planner.update(t_ns / NS, carried if compensate else state))
                true = plant.state
                p_ee, _ = plant.kinematics.ee_pose(true.q_pin)
                errors.append(np.linalg.norm(p_ee - plan[1].reference.p_d))
                pitches.append(np.degrees(abs(true.rpy[1])))
            if phase == control_step and plan is not None:
                reference = plan[1].reference
                t_act = t_ns + act_steps * step_ns
                if compensate:
                    state, reference = compensate_delay(
                        predictor,
                        commands,
                        measured,
                        stamp_ns,
                        reference,
                        plan[0],
                        t_act,
                        joints_ns,
                    )
                tau = controller.update(state, reference).tau
                commands.add(t_act, tau)
                pending.append((i + act_steps, tau))
        plant.advance(tau_acting, PLANT_STEP_S)
    return float(np.sqrt(np.mean(np.square(errors)))), float(np.max(pitches))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--full", action="store_true", help="the whole delay x rate grid")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds [s]")
    parser.add_argument("--actuation-delay", type=float, default=0.0, help="[s]")
    parser.add_argument(
        "--node-timing", action="store_true", help="the nodes' sample and hold (docstring)"
    )
    parser.add_argument("--figure", type=Path, help="write EE RMS and max pitch vs delay here")
    parser.add_argument(
        "--params",
        type=Path,
        help="a uvms_controller parameter file over config/params/controller.yaml, e.g. the "
        "real-time profile config/params/vehicle/controller.yaml (its c1 gains)",
    )
    parser.add_argument("--rates", type=float, nargs="+", help="odometry rates [Hz] (a grid)")
    parser.add_argument("--delays", type=float, nargs="+", help="odometry delays [ms] (a grid)")
    args = parser.parse_args()
    grid = dict(FULL if args.full else QUICK)
    if args.rates:
        grid["rates_hz"] = tuple(args.rates)
    if args.delays:
        grid["delays_ms"] = tuple(args.delays)
    params = overlaid_parameters("uvms_controller", args.params) if args.params else None
    print(
        f"delay study: proposed_c1 on paper_arc, {args.duration:.0f} s, actuation delay "
        f"{args.actuation_delay * 1000:.0f} ms, plant step {PLANT_STEP_S * 1000:.0f} ms, "
        f"{'node timing' if args.node_timing else 'steps at odometry arrival'}, "
        f"gains {args.params or 'config/params/controller.yaml'}"
    )
    print("  odom [Hz]  delay [ms]   EE RMS off / on [mm]   max|pitch| off / on [deg]  wall [s]")
    results = {}
    for rate in grid["rates_hz"]:
        for delay in grid["delays_ms"]:
            start = time.perf_counter()
            common = (args.duration, args.actuation_delay, params, args.node_timing)
            off = run(delay / 1000, rate, False, *common)
            on = run(delay / 1000, rate, True, *common)
            results[rate, delay] = (off, on)
            print(
                f"  {rate:9.0f}  {delay:10.0f}   {off[0] * 1000:8.1f} / {on[0] * 1000:<8.1f}"
                f"    {off[1]:8.1f} / {on[1]:<8.1f}       {time.perf_counter() - start:6.1f}"
            )
    if args.figure:
        write_figure(results, grid, args.figure)
        print(f"figure: {args.figure}")


def write_figure(results: dict, grid: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, (ax_ee, ax_pitch) = plt.subplots(1, 2, figsize=(10, 4))
    for colour, rate in enumerate(grid["rates_hz"]):
        for index, style in ((0, "--"), (1, "-")):
            label = f"{rate:.0f} Hz, {'compensated' if index else 'raw'}"
            rms = [results[rate, d][index][0] * 1000 for d in grid["delays_ms"]]
            pitch = [results[rate, d][index][1] for d in grid["delays_ms"]]
            line = {"color": f"C{colour}", "marker": "o", "label": label}
            ax_ee.plot(grid["delays_ms"], rms, style, **line)
            ax_pitch.plot(grid["delays_ms"], pitch, style, **line)
    ax_ee.set(xlabel="odometry delay [ms]", ylabel="EE position RMS [mm]", yscale="log")
    ax_pitch.set(xlabel="odometry delay [ms]", ylabel="max |pitch| [deg]")
    ax_ee.legend(fontsize=7)
    fig.suptitle("proposed_c1 on paper_arc: loop delay, odometry rate, compensation")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
