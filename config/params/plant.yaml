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
    startup_timeout_s: 60.0    # lockstep: wall time to wait for the first commands; 0: forever
    republish_period_s: 0.2    # lockstep: re-publication period of the initial state (read-only)
    max_missed_steps: 10       # lockstep: stop the run (ERROR, exit 1) after this many; 0: never
    command_timeout_s: 0.25    # real time: a command older than this is replaced by the failsafe
    realtime_priority: 50      # real time: SCHED_FIFO priority of the stepping thread (read-only)
    exit_on_finish: true       # exit (code 0) once the end of the run is reported on /diagnostics
    diagnostics_period_s: 1.0  # /diagnostics period (read-only)
