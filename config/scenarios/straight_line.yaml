# A straight-line variant of the article's scenario: the same start and end as paper_arc.yaml
# (chord 1.857 m instead of the 1.95 m arc), same cubic time law over 30 s.
# World frame NED (map_ned); metres, seconds. The EE orientation is held at its initial attitude.
extends: paper_arc
name: straight_line
summary: The article's scenario with a straight EE path between the same endpoints.

trajectory:
  type: line
  start_m: [-0.90, 0.70, 0.0]
  end_m: [-2.11, 1.10, 1.35]
  duration_s: 30.0
  time_law: cubic
