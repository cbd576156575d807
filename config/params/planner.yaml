# ROS 2 parameters of uvms_planner (also read by the library closed loop). MATH.md 4-6.
uvms_planner:
  ros__parameters:
    method: proposed          # pse | wpse | proposed
    feedback: measured        # measured (c1 cases) | integrated (proposed_c2)
    k_p: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]   # EE task gain [1/s], [x y z | rot]
    k_jl: 1.0                 # joint-limit task gain [1/s]
    k_va: 3.0                 # vehicle-pitch task gain [1/s] (MATH.md 4.3 suggests 1; 3 keeps |pitch| < 10 deg)
    wpse_vehicle_weight: 2.0  # W-pse: W = blockdiag(w_v I6, I3), w_v / w_m
    beta_source: network      # network (third fuzzy output) | rule (beta_0 + (1-beta_0) c_beta max(alpha))
    beta_0: 0.2
    c_beta: 0.8
    epsilon_w: 0.05           # regularisation of W_coord
    dls_epsilon: 0.05         # variable damping: sigma_min threshold
    dls_lambda_max: 0.05
    jl_rate_band: 0.05        # W_JL: q_dot band [rad/s] over which a joint's weight switches on
    max_joint_rate: 0.65      # [rad/s]
    max_vehicle_linear: 0.5   # [m/s]
    max_vehicle_angular: 0.5  # [rad/s]
    fuzzy_network: planner/fuzzy_network.yaml   # relative to the config folder
    fuzzy_filter_time_constant_s: 0.2
    gain_source: network      # network (the fuzzy gains) | fixed (fixed_gains: an ablation without fuzzy logic)
    fixed_gains: [1.0, 1.0, 0.2]   # [alpha_jl, alpha_va, beta] when gain_source is fixed
    pitch_lead_s: 0.0         # our extension (docs/math.md): fuzzy pitch input theta + T theta_dot [s]; 0: off (the article)
    trajectory_anchor: absolute   # absolute (the scenario's path in map_ned, from A) | ee_at_arming (the path moved to the EE and turned by the vehicle's heading when it starts)
    # Our extension (docs/math.md), the pitch guard: alpha_VA >= g, g = 0 below pitch_guard_on_deg
    # of |theta + T_g theta_dot|, 1 from on + band on (the envelope's pitch bound is 15 deg)
    pitch_guard: true
    pitch_guard_on_deg: 10.0
    pitch_guard_band_deg: 3.0
    pitch_guard_lead_s: 0.5   # T_g ~ the filter's 0.2 s + 1/k_va: the time the pitch task needs to act [s]
    # Our extension (docs/math.md), under-actuated vehicles only (rank B_T < 6; never acts on a
    # fully actuated one): joint rates k_m h grad_q w in the null space, w = sqrt(det(J S (J S)^T)),
    # h = 1 - sigma_min(J S)/sigma_on while below sigma_on (0.6: the sigma_min of J S of the fully
    # actuated UVMS on the article's arc, 0.59-0.62)
    manipulability_gain: 3.0        # k_m [1/s] (= k_va); 0: off
    manipulability_sigma_on: 0.6    # [-]

# The planner's ROS shell (uvms_planner/node.py). A wildcard block, so that the block above stays
# exactly the PlannerConfig fields (PlannerConfig.from_params refuses keys it does not know); pass
# this file to the planner only. The node reads both blocks (uvms_ros.parameters).
/**:
  ros__parameters:
    scenario: paper_arc        # scenario file or name: EE path, description, rate (read-only)
    mode: lockstep             # lockstep | realtime (read-only)
    auto_arm: true             # true: the path starts at the first state; false: no references until ~/arm (read-only)
    input_timeout_s: 1.0       # lockstep: wall time without a state before /diagnostics reports STALE [s]
    internals_every: 1         # planner/internals every N control steps; 0: none (read-only)
    # Real time (mode: realtime): latest-value inputs, own timer, delay compensation.
    step_trigger: timer              # timer | odometry | joint_states (read-only)
    odometry_timeout_s: 0.2          # odometry older than this: no reference (STALE) [s]
    joint_states_timeout_s: 0.1      # joint_states older than this: no reference (STALE) [s]
    future_stamp_tolerance_s: 0.05   # inputs stamped further ahead of the clock are refused [s]
    delay_compensation: false        # experimental: see bench/bench_delay.py before turning it on
    realtime_priority: 40            # SCHED_FIFO priority of the executor thread (0: normal; read-only)
    cpu_affinity: all                # CPUs of the executor thread, e.g. "1" or "0,1" (read-only)
    # Frames of odometry and controller/wrench on the wire (ned: the contract; enu: REP-103).
    frame_convention: ned      # ned | enu (read-only)
    world_frame_id: map_ned    # odometry header.frame_id (read-only)
    body_frame_id: base_link_fsd  # odometry child_frame_id, controller/wrench frame_id (read-only)
    diagnostics_period_s: 1.0  # /diagnostics period [s] (read-only)
