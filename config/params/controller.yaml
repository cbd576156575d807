# ROS 2 parameters of uvms_controller (also read by the library closed loop).
# c1: task-space outer-loop SMC (MATH.md 3); gains per unit of task/joint-space inertia (see
#     uvms_controller/task_smc.py): k_s [1/s], gamma [m/s^2, rad/s^2], phi [m/s, rad/s].
#     Task vectors are [x y z | rot x y z] in NED; joint vectors follow zeta = [nu; q_dot].
# c2: classic joint-space SMC (MATH.md 6.3), gains in force units (N, N m per m/s, rad/s).
uvms_controller:
  ros__parameters:
    # The ROS shell (uvms_controller/node.py); the controller core reads the gains below.
    scenario: paper_arc        # scenario file or name: nominal model, control rate (read-only)
    mode: lockstep             # lockstep | realtime: the input watchdog's failsafe is real time only
    auto_arm: false            # false: disarmed (zero commands) until ~/arm (std_srvs/SetBool) true; `uvms run` sets true (read-only)
    thruster_output: none      # none | force | pwm: also controller/thrusters, allocated per thruster [N] or ESC PWM [us] (read-only)
    thrust_curve: t200_16v.yaml  # pwm: thrust-vs-PWM table in config/description/ or a path (read-only)
    joint_effort_array: false  # also controller/joint_effort_array (Float64MultiArray, ros2_control) (read-only)
    input_timeout_s: 0.25      # lockstep: wall time without a complete state + reference set -> STALE [s]
    internals_every: 1         # controller/internals every N control steps; 0: none (read-only)
    # Real time (mode: realtime): latest-value inputs, own timer, delay compensation.
    step_trigger: timer              # timer | odometry | joint_states (read-only)
    odometry_timeout_s: 0.2          # odometry older than this -> failsafe [s]
    joint_states_timeout_s: 0.1      # joint_states older than this -> failsafe [s]
    reference_timeout_s: 0.1         # planner references older than this -> failsafe [s]
    future_stamp_tolerance_s: 0.05   # inputs stamped further ahead of the clock are refused [s]
    delay_compensation: false        # experimental: see bench/bench_delay.py before turning it on
    actuation_delay_s: 0.0           # expected command -> action delay of the vehicle [s]
    realtime_priority: 45            # SCHED_FIFO priority of the executor thread (0: normal; read-only)
    cpu_affinity: all                # CPUs of the executor thread, e.g. "1" or "0,1" (read-only)
    # Frames of odometry and controller/wrench on the wire (ned: the contract; enu: REP-103).
    frame_convention: ned      # ned | enu (read-only)
    world_frame_id: map_ned    # odometry header.frame_id (read-only)
    body_frame_id: base_link_fsd  # odometry child_frame_id, controller/wrench frame_id (read-only)
    diagnostics_period_s: 1.0  # /diagnostics period [s] (read-only)
    hold_kp: [100.0, 100.0, 100.0]  # realtime failsafe: joints held, PD gain [N m/rad]
    hold_kd: [6.0, 6.0, 6.0]        # realtime failsafe: joints held, damping [N m s/rad]
    restart_after_s: 0.5            # realtime: a failsafe spell longer than this restarts the controller; shorter: resumes it [s]
    controller: c1
    c1:
      k_p: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      k_i: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
      integral_limit: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
      k_s: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
      gamma: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
      phi: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
      k_n: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
      k_ni: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
      gamma_n: [0.2, 0.2, 0.2, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      phi_n: [0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
      null_integral_limit: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      filter_time_constant_s: 0.05
      mobility_epsilon: 0.002      # damped inverse of J M^-1 P J^T below this singular value
      mobility_lambda_max: 0.002   # its largest damping (MATH.md 4.1 variable damping)
    c2:
      lambda_q: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      k_q: [60.0, 60.0, 60.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0]
      gamma_q: [10.0, 10.0, 10.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      phi_q: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
      filter_time_constant_s: 0.05
    # Output limits: body wrench [N, N m] (before thruster allocation) and joint torques [N m].
    wrench_limit: [150.0, 150.0, 200.0, 40.0, 40.0, 40.0]
    effort_limit: [30.0, 30.0, 30.0]
