"""Choosing the plant's RK4 step: accuracy against a 1 ms reference run, and cost.

Runs proposed_c1 on the article's scenario with plant steps of 1, 2, 5 and 10 ms (control at
100 Hz) and prints, for each, the largest deviation of the true EE and vehicle trajectories from
the 1 ms run, the change of the headline metrics, and the wall time.
"""

import dataclasses

import numpy as np

from uvms_bringup.closed_loop import run_case
from uvms_model.scenario import load_scenario, scenario_path

STEPS_S = (0.001, 0.002, 0.005, 0.010)
KEYS = ("ee_position_error_rms_m", "vehicle_pitch_max_abs_deg", "energy_J")


def main() -> None:
    scenario = load_scenario(scenario_path("paper_arc"))
    runs = {
        dt: run_case(dataclasses.replace(scenario, plant_step_s=dt), "proposed_c1")
        for dt in STEPS_S
    }
    ref = runs[STEPS_S[0]]
    print(
        f"plant step vs the 1 ms run (proposed_c1, {scenario.duration_s:.0f} s, 100 Hz control;"
        f" scenario default {scenario.plant_step_s * 1000:.0f} ms)"
    )
    print(
        "  step   max|Δp_ee| [m]  max|Δp_vehicle| [m]  "
        + "  ".join(f"Δ{k}" for k in KEYS)
        + "  wall [s]"
    )
    for dt, run in runs.items():
        d_ee = np.max(np.linalg.norm(run.series["p_ee"] - ref.series["p_ee"], axis=1))
        d_v = np.max(np.linalg.norm(run.series["p"] - ref.series["p"], axis=1))
        deltas = "  ".join(f"{run.metrics[k] - ref.metrics[k]:+.2e}" for k in KEYS)
        print(
            f"  {dt * 1000:4.0f} ms  {d_ee:12.2e}  {d_v:14.2e}      {deltas}  "
            f"{run.metrics['wall_time_s']:7.1f}"
        )


if __name__ == "__main__":
    main()
