# ROS 2 parameters of uvms_plant, the true-model simulator (ARCHITECTURE.md 4). Times in seconds.
# Lockstep (simulation, tests): the plant owns time; step k publishes /clock = t_k and the state
# stamped t_k, waits for controller/wrench and controller/joint_effort stamped t_k, then integrates
# to t_k+1. Real time: a wall-clock timer integrates at the plant step with the latest command.
uvms_plant:
  ros__parameters:
    scenario: paper_arc        # scenario file, or a name in config/scenarios (read-only)
    mode: lockstep             # lockstep | realtime (read-only)
    duration_s: 0.0            # simulated run length [s]; 0: the scenario's duration_s (read-only)
    step_timeout_s: 5.0        # lockstep: wall time to wait for a step's commands, then the failsafe
    startup_timeout_s: 60.0    # wall time to wait for the first commands (lockstep) or for the
                               # graph (real time, start_when_heard); 0: forever
    start_when_heard: true     # real time: /clock held at 0 until the graph hears the plant
    start_on_signal: false     # real time: and until START_SIGNAL (uvms run: the recorder hears it)
    republish_period_s: 0.2    # lockstep: re-publication period of the initial state (read-only)
    max_missed_steps: 10       # lockstep: stop the run (ERROR, exit 1) after this many; 0: never
    command_timeout_s: 0.25    # real time: a command stamped longer ago is never applied (failsafe)
    future_stamp_tolerance_s: 0.05  # real time: commands stamped further ahead are refused [s]
    realtime_priority: 50      # real time: SCHED_FIFO priority of the stepping thread (read-only)
    # Divergence: a state beyond one of these bounds stops the run (ERROR, exit 1) unpublished.
    max_position_offset_m: 1000.0   # distance of the vehicle from its start position [m]
    max_linear_speed_m_s: 20.0      # body linear speed |nu_1..3| [m/s]
    max_angular_speed_rad_s: 20.0   # body angular speed |nu_4..6| [rad/s]
    max_joint_rate_rad_s: 50.0      # fastest joint |q_dot_i| [rad/s]
    ground_truth_every: 1      # plant/ee_pose, plant/disturbance every N steps; 0: none (read-only)
    exit_on_finish: true       # exit (code 0) once the end of the run is reported on /diagnostics
    diagnostics_period_s: 1.0  # /diagnostics period (read-only)
