# The article's reference scenario (IJARS 2021, doi 10.1177/17298814211012229), MATH.md section 7.
# World frame NED (map_ned); metres, seconds.
#
# trajectory: the EE arc of MATH.md 7.1 from A to B about the centre c, cubic time law over 30 s.
# The radius is blended from |A - c| = 1.808 m to |B - c| = 1.782 m so both endpoints are exact;
# the EE orientation is held at its initial attitude (RPY [139, 0, 90] deg).
trajectory:
  type: arc
  start_m: [-0.90, 0.70, 0.0]
  end_m: [-2.11, 1.10, 1.35]
  centre_m: [-2.60, 1.20, -0.36]
  duration_s: 30.0
  time_law: cubic

name: paper_arc
summary: >-
  The article's arc, 30 s, BlueROV2 Heavy + RRR arm, 10 % model error, a 0.2 m/s current and a
  1 kg payload that the controller does not know about.
description: description/bluerov2_heavy_rrr.yaml
duration_s: 30.0

# MATH.md 7.2: a level vehicle, q0 inside the limits; the tool rotation and the vehicle position
# are computed so that the EE starts exactly at the article's initial pose.
initial:
  joint_positions_deg: [0.0, 45.0, 90.0]
  vehicle_rpy_deg: [0.0, 0.0, 0.0]
  ee_position_m: [-0.90, 0.70, 0.0]
  ee_rpy_deg: [139.0, 0.0, 90.0]

disturbances:
  current:
    velocity_ned_m_s: [0.2, 0.0, 0.0]
  payload:
    mass_kg: 1.0
    volume_m3: 0.0004
    attach_time_s: 0.0

# The controller's nominal model: every dynamic parameter x (1 - 0.1) (MATH.md 2.2).
model_error:
  scale: 0.1

timing:
  control_rate_hz: 100.0
  plant_step_s: 0.01    # RK4 step: within 1e-10 m of a 1 ms run at 1/10 the cost (bench_plant_step)
