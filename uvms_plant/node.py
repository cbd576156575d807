"""ROS 2 shell of the plant (the true-model simulator); a placeholder until issue 4 (node graph).

The executable exists already (`ros2 run uvms uvms_plant`, `uvms_plant`,
`python -m uvms_plant`) so that packaging can be tested; it refuses to run until the node is
written.
"""

import sys

NOT_IMPLEMENTED_EXIT_CODE = 2


def main(args: list[str] | None = None) -> None:
    """Report that the node is not implemented yet and exit with code 2."""
    del args  # the real node hands them to rclpy.init
    print("uvms_plant: not implemented yet (see issue 4: the node graph)", file=sys.stderr)
    sys.exit(NOT_IMPLEMENTED_EXIT_CODE)


if __name__ == "__main__":
    main()
