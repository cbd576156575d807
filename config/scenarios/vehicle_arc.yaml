# The article's arc for a real vehicle (config/params/vehicle/: planner and controller, no plant):
# the controller's model is the description as it is, with no deliberate model error (on a
# vehicle the error is whatever the description gets wrong). paper_arc's current and payload act
# only on the simulated plant, and no plant runs here.
extends: paper_arc
name: vehicle_arc
summary: >-
  The article's arc and control rate against a real vehicle: the description's own model (no
  model error).
model_error:
  scale: 0.0
