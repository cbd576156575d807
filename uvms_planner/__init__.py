"""Task-priority motion planner of the UVMS (MATH.md §4-§7): computes the reference ζ_r.

Math cores (no ROS):

* ``trajectory``: desired EE trajectories of a scenario (arc, line, waypoints) in NED;
* ``fuzzy``: the networked fuzzy network giving the gains α_JL, α_VA and the share β;
* ``tasks``: the secondary tasks (joint limits of q2, q3; vehicle pitch) and their Jacobians;
* ``weighting``: the weighting matrix W = W_JL · W_coord and the actuated-direction restriction;
* ``inverses``: pseudoinverse, weighted pseudoinverse, damped least squares, null-space projector.

``node`` is the ROS 2 shell; ``python -m uvms_planner`` starts it.
"""
