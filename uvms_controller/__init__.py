"""Sliding-mode controllers of the UVMS: task-space outer-loop SMC (c1) and joint-space SMC (c2).

The algorithm modules are pure (no rclpy); ``node.py`` is the ROS shell.
"""
