# ROS 2 parameters of uvms_allocator (uvms_controller/allocator.py): controller/wrench ->
# controller/thrusters, for drivers that take per-thruster commands while the controller
# publishes the wrench only (thruster_output: none).
uvms_allocator:
  ros__parameters:
    scenario: paper_arc          # the description's thrusters (order, geometry, limits) (read-only)
    thruster_output: pwm         # force [N] | pwm [us] through thrust_curve (read-only)
    thrust_curve: t200_16v.yaml  # thrust-vs-PWM table in config/description/ or a path (read-only)
    wrench_timeout_s: 0.2        # no valid wrench for this long: neutral (0 N / 1500 us) [s]
    frame_convention: ned        # frames of controller/wrench: ned | enu (read-only)
    world_frame_id: map_ned      # (not used by the allocator; one rule for the frame names)
    body_frame_id: base_link_fsd # controller/wrench frame_id (read-only)
    diagnostics_period_s: 1.0    # /diagnostics period [s] (read-only)
