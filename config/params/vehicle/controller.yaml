# uvms_controller against a real vehicle (README "On a real vehicle"): pass with
#   uvms_controller --ros-args --params-file config/params/vehicle/controller.yaml
# Only the values that differ from config/params/controller.yaml (the defaults) are here.
uvms_controller:
  ros__parameters:
    use_sim_time: false        # the wall clock of the vehicle computer (no /clock on a vehicle)
    scenario: vehicle_arc      # the description as the model (no model error), 100 Hz
    mode: realtime             # latest inputs, own timer, input watchdog with the failsafe
    auto_arm: false            # start disarmed: zero commands until `uvms arm controller on`
    thruster_output: pwm       # controller/thrusters: T200 ESC PWM [us] per thruster, 1500 neutral
    joint_effort_array: true   # controller/joint_effort_array: τ_q [N m] for a forward effort controller
    frame_convention: enu      # the drivers publish REP-103 (mavros): ENU world, FLU body
    world_frame_id: odom       # the odometry's header.frame_id as the driver writes it
    body_frame_id: base_link   # its child_frame_id; also the frame_id of controller/wrench
    odometry_timeout_s: 0.2    # older odometry -> failsafe [s] (a 10-30 Hz EKF: >= 3 periods)
    joint_states_timeout_s: 0.1
    reference_timeout_s: 0.2   # planner on a topside computer, over the tether
    actuation_delay_s: 0.02    # measured command -> thrust delay of the ESCs [s]; measure yours
    realtime_priority: 45      # SCHED_FIFO; needs CAP_SYS_NICE or an rtprio limit (else a warning)
    cpu_affinity: "1"          # keep the controller off the CPU of the drivers
    # c1 for a loop with delay (bench/bench_delay.py --params this file). Inside the boundary
    # layer the sliding variable obeys ds/dt = -K s(t - d) per unit inertia, K = k_s + gamma/phi,
    # d the effective loop delay: the odometry's age, half its period (held between samples),
    # half the control period (zero-order hold) and the actuation delay. Stable while K d < pi/2;
    # the defaults' K = 40 + 5/0.05 = 140 1/s lose it at d = 11 ms (50 Hz odometry with 10 ms of
    # delay already oscillates). Here K = 10 + 5/0.5 = 20 1/s: 45 deg of phase margin at
    # d = 39 ms (50 Hz odometry delayed 20 ms: d = 35 ms), stable to 78 ms. gamma is kept (the
    # same reaching condition gamma > |disturbance| per unit inertia): only the layer is wider.
    # The outer PI loop stays about 7 times slower than K: k_p 4, k_i 8 (natural frequency
    # 2.8 rad/s, damping 0.71); the null-space gains (about 10 1/s) keep the defaults.
    c1:
      k_p: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
      k_i: [8.0, 8.0, 8.0, 8.0, 8.0, 8.0]
      k_s: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      phi: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
