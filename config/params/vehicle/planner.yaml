# uvms_planner against a real vehicle (README "On a real vehicle"): pass with
#   uvms_planner --ros-args --params-file config/params/vehicle/planner.yaml
uvms_planner:
  ros__parameters:
    use_sim_time: false
    scenario: vehicle_arc      # the article's EE path, its shape and timing
    trajectory_anchor: ee_at_arming  # the path starts at the EE where it is at arming, turned by the vehicle's heading
    mode: realtime
    auto_arm: false            # no references until `uvms arm planner on` (after the controller's)
    frame_convention: enu      # as the controller: the odometry of a REP-103 driver
    world_frame_id: odom
    body_frame_id: base_link
    odometry_timeout_s: 0.2
    joint_states_timeout_s: 0.1
    realtime_priority: 40
    cpu_affinity: all
