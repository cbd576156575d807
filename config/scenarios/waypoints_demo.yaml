# A waypoint scenario with orientation changes: from the article's start A to its end B through
# two intermediate points near the arc, with the EE attitude turning by about 20 deg between
# waypoints. World frame NED (map_ned); metres, seconds; rpy_deg are ZYX roll, pitch, yaw of the
# EE in NED (the first equals the initial EE attitude of MATH.md 7.2). Positions follow a clamped
# cubic spline (zero velocity at both ends); orientations a SLERP per segment with the time law.
extends: paper_arc
name: waypoints_demo
summary: Four waypoints with EE attitude changes, the article's disturbances and model error.

trajectory:
  type: waypoints
  time_law: cubic
  waypoints:
    - {position_m: [-0.90, 0.70, 0.00], rpy_deg: [139.0, 0.0, 90.0], time_s: 0.0}
    - {position_m: [-1.15, 0.80, 0.55], rpy_deg: [139.0, 15.0, 105.0], time_s: 10.0}
    - {position_m: [-1.65, 0.95, 1.05], rpy_deg: [125.0, 10.0, 95.0], time_s: 20.0}
    - {position_m: [-2.11, 1.10, 1.35], rpy_deg: [139.0, 0.0, 90.0], time_s: 30.0}
