"""Packaging of the ``uvms`` ROS 2 package (ament_python).

The same file serves two installers:

* ``colcon build`` (colcon-ros, build type ament_python from package.xml) runs this setup.py and,
  through setup.cfg, puts the console scripts in ``<prefix>/lib/uvms`` where ``ros2 run`` looks.
* ``pip install -e .`` (``make setup``) installs the same console scripts into the venv's ``bin``.

Data files go to ``<prefix>/share``: the ament index marker, package.xml and every file under
``config/`` (sub-folders kept), and ``bags/`` when present. Code finds the configuration through
``uvms_model.paths.config_dir()``, which prefers the source tree's ``config/`` (source checkout,
editable install) over the installed ``share/uvms/config``.
"""

import os
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE_NAME = "uvms"
HERE = Path(__file__).resolve().parent


def tree_data_files(top: str) -> list[tuple[str, list[str]]]:
    """Map every file under ``top`` (relative to this file) to ``share/uvms/<same sub-folder>``.

    Returns setuptools ``data_files`` entries, one per folder that holds files, sorted so that
    builds are reproducible. A missing ``top`` gives an empty list.
    """
    entries: list[tuple[str, list[str]]] = []
    root = HERE / top
    if not root.is_dir():
        return entries
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith((".", "__pycache__")))
        wanted = sorted(f for f in files if not f.startswith(".") and not f.endswith(".pyc"))
        if not wanted:
            continue
        rel_folder = Path(folder).relative_to(HERE).as_posix()
        entries.append(
            (f"share/{PACKAGE_NAME}/{rel_folder}", [f"{rel_folder}/{name}" for name in wanted])
        )
    return entries


setup(
    name=PACKAGE_NAME,
    version="0.1.0",
    packages=find_packages(
        include=[
            "uvms_model*",
            "uvms_planner*",
            "uvms_controller*",
            "uvms_plant*",
            "msg_defs*",
            "uvms_ros*",
            "uvms_bringup*",
            "uvms_analysis*",
        ],
        exclude=["test", "test.*"],
    ),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE_NAME}"]),
        (f"share/{PACKAGE_NAME}", ["package.xml"]),
        *tree_data_files("config"),
        *tree_data_files("bags"),
    ],
    # Runtime dependencies come from package.xml (rosdep) or requirements.txt (pip, `make setup`);
    # listing them here too would make colcon/pip try to install ROS wheels on a ROS install.
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="uvms developers",
    maintainer_email="uvms@example.invalid",
    description=(
        "ROS 2 node graph for an underwater vehicle-manipulator system: networked-fuzzy "
        "task-priority planner and task-space outer-loop sliding-mode controller."
    ),
    license="Apache-2.0",
    python_requires=">=3.11",
    entry_points={
        "console_scripts": [
            "uvms_plant = uvms_plant.node:main",
            "uvms_planner = uvms_planner.node:main",
            "uvms_controller = uvms_controller.node:main",
            "uvms_allocator = uvms_controller.allocator:main",
            "uvms_recorder = uvms_bringup.recorder:main",
            "uvms = uvms_bringup.cli:main",
        ],
    },
)
