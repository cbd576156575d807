"""ROS 2 shell of the sliding-mode controller; a placeholder until issue 4 (the node graph).

The executable exists already (`ros2 run uvms uvms_controller`, `uvms_controller`,
`python -m uvms_controller`) so that packaging can be tested; it refuses to run until the node is
written.
"""

import sys

NOT_IMPLEMENTED_EXIT_CODE = 2


def main(args: list[str] | None = None) -> None:
    """Report that the node is not implemented yet and exit with code 2."""
    del args  # the real node hands them to rclpy.init
    print("uvms_controller: not implemented yet (see issue 4: the node graph)", file=sys.stderr)
    sys.exit(NOT_IMPLEMENTED_EXIT_CODE)


if __name__ == "__main__":
    main()
