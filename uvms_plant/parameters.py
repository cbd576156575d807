"""The ROS parameters of the plant node: meaning, unit, rule (uvms_model.config_reader.Rule).

The defaults are in config/params/plant.yaml (uvms_ros.parameters).
"""

from typing import Final

from uvms_model.config_reader import choice, flag, integer, non_negative, positive, text
from uvms_ros.realtime import MODES, REALTIME_PARAMETERS

NODE_NAME: Final = "uvms_plant"

PARAMETERS: Final = {
    "scenario": text(
        "scenario YAML file, or a scenario name in config/scenarios (e.g. paper_arc)",
        read_only=True,
    ),
    "mode": choice(
        MODES,
        "lockstep: the plant owns time and waits for each step's commands; realtime: a "
        "stepping thread integrates on wall-clock deadlines with the latest command "
        "(zero-order hold)",
        read_only=True,
    ),
    "duration_s": non_negative(
        "simulated run length; 0 runs the scenario's duration_s", "s", read_only=True
    ),
    "step_timeout_s": positive(
        "lockstep: wall time to wait for a step's commands before the step is counted as "
        "missed and integrated with the failsafe (zero wrench, zero joint torque)",
        "s",
    ),
    "startup_timeout_s": non_negative(
        "lockstep: wall time to wait for the first commands while re-publishing the initial "
        "state; realtime: to hold the clock at 0 for the graph (start_when_heard), then it "
        "starts anyway with a warning; 0 waits forever",
        "s",
    ),
    "start_when_heard": flag(
        "realtime: hold the clock at 0 (/clock 0 and the initial state every control period, "
        "nothing integrated) until the graph hears the plant: both command subscriptions "
        "matched with a publisher, and /clock, odometry, joint_states matched with every "
        "subscription the graph lists, the command publishers' among them; false starts the "
        "clock at once",
        read_only=True,
    ),
    "start_on_signal": flag(
        "realtime, with start_when_heard: hold the clock at 0 also until START_SIGNAL "
        "(SIGUSR1), which uvms run sends once the recorder has heard the plant on every "
        "recorded topic and planner and controller report their inputs matched (DDS matches "
        "the two ends separately: the plant's writers matched do not mean the readers are); "
        "the runner's start-up timeout fails the run without it",
        read_only=True,
    ),
    "republish_period_s": positive(
        "lockstep: wall-time period of the initial-state re-publication before the first command",
        "s",
        read_only=True,
    ),
    "max_missed_steps": integer(
        "lockstep: stop the run (ERROR 'aborted' on /diagnostics, exit code 1) after this many "
        "missed steps; 0 never stops"
    ),
    "command_timeout_s": positive(
        "realtime: staleness limit of a command pair (now - its stamp, on the plant's clock): "
        "an older one is never applied, the failsafe (zero wrench, zero joint torque) is",
        "s",
    ),
    "future_stamp_tolerance_s": REALTIME_PARAMETERS["future_stamp_tolerance_s"],
    "realtime_priority": integer(
        "realtime: SCHED_FIFO priority (1-99) of the plant's stepping thread, for a steady loop "
        "on a loaded machine (as ros2_control's controller manager does); 0 keeps normal "
        "scheduling. Needs CAP_SYS_NICE or an rtprio limit, else one warning and normal "
        "scheduling",
        at_most=99,
        read_only=True,
    ),
    "max_position_offset_m": positive(
        "divergence: stop the run (ERROR 'aborted: diverged', exit code 1) when the vehicle is "
        "further than this from its start position",
        "m",
    ),
    "max_linear_speed_m_s": positive(
        "divergence: stop the run when |nu_1..3|, the body linear speed, exceeds this",
        "m/s",
        read_only=True,
    ),
    "max_angular_speed_rad_s": positive(
        "divergence: stop the run when |nu_4..6|, the body angular speed, exceeds this",
        "rad/s",
        read_only=True,
    ),
    "max_joint_rate_rad_s": positive(
        "divergence: stop the run when a joint rate |q_dot_i| exceeds this",
        "rad/s",
        read_only=True,
    ),
    "ground_truth_every": integer(
        "publish the ground truth (plant/ee_pose, plant/disturbance) every N control steps "
        "(1: every step, the article's runs; N > 1: a lighter step for campaigns; 0: never, no "
        "publishers): the control loop does not read it, the analysis then takes the EE pose "
        "from the recorded state (msg_defs.topics.OPTIONAL)",
        read_only=True,
    ),
    "exit_on_finish": flag(
        "exit with code 0 once the end of the run is reported on /diagnostics ('finished')"
    ),
    "diagnostics_period_s": positive(
        "wall-time period of the /diagnostics report", "s", read_only=True
    ),
}
