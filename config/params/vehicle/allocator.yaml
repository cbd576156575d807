# uvms_allocator beside a vehicle's thruster driver (README "On a real vehicle", "Who allocates"):
#   uvms_allocator --ros-args --params-file config/params/vehicle/allocator.yaml
# with the controller's thruster_output: none. Only the values that differ from
# config/params/allocator.yaml (the defaults) are here.
uvms_allocator:
  ros__parameters:
    use_sim_time: false        # the wall clock of the vehicle computer
    frame_convention: enu      # as the vehicle controller.yaml: controller/wrench in FLU
    world_frame_id: odom
    body_frame_id: base_link   # the frame_id of controller/wrench
