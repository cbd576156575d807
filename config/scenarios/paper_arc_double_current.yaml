# The article's arc with twice the current (0.4 m/s): the same gains must still track it.
extends: paper_arc
name: paper_arc_double_current
summary: The article's arc with a 0.4 m/s current.
disturbances:
  current:
    velocity_ned_m_s: [0.4, 0.0, 0.0]
