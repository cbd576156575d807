"""package.xml is a valid format-3 ament_python manifest that declares what the source imports.

rosdep installs exactly what package.xml declares, so an import that is not declared works in the
developer's venv and breaks on a ROS machine. These tests read the imports of the shipped python
packages (not test/ or bench/) and check each against the manifest.
"""

import ast
import sys
from pathlib import Path

import pytest
from catkin_pkg.package import Package, parse_package

REPO = Path(__file__).resolve().parents[2]

SHIPPED_PACKAGES = (
    "uvms_model",
    "uvms_planner",
    "uvms_controller",
    "uvms_plant",
    "msg_defs",
    "uvms_ros",
    "uvms_bringup",
    "uvms_analysis",
)

# The message packages of the topic contract (ARCHITECTURE.md section 3): always declared, even
# before msg_defs imports them.
CONTRACT_MESSAGE_PACKAGES = (
    "std_msgs",
    "geometry_msgs",
    "sensor_msgs",
    "nav_msgs",
    "diagnostic_msgs",
    "rosgraph_msgs",
)

# Third-party (non-ROS) imports and the rosdep key that provides each one. An import missing here
# fails test_every_third_party_import_has_a_rosdep_key: add the module and its key to both lists.
ROSDEP_KEY_OF_MODULE = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "mpl_toolkits": "python3-matplotlib",
    "pinocchio": "pinocchio",
    "distributed": "python3-distributed",
    "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip",
}


@pytest.fixture(scope="module")
def package() -> Package:
    """The parsed package.xml of the repository."""
    return parse_package(str(REPO / "package.xml"))


def exec_depend_names(package: Package) -> set[str]:
    """Names of the exec_depend (and plain depend) entries of ``package``."""
    return {dependency.name for dependency in package.exec_depends}


def ros_package_names() -> set[str]:
    """ROS packages known to this environment's ament index (the ROS wheels register theirs)."""
    index = Path(sys.prefix) / "share" / "ament_index" / "resource_index" / "packages"
    return {marker.name for marker in index.iterdir()} if index.is_dir() else set()


def is_ros_module(name: str, known_ros_packages: set[str]) -> bool:
    """True for a top-level module that is a ROS package (rclpy, *_msgs, *_interfaces, ...)."""
    return name in known_ros_packages or name.endswith(("_msgs", "_srvs", "_interfaces"))


def imported_top_level_modules() -> dict[str, set[str]]:
    """Top-level modules imported by the shipped packages -> the files that import them.

    Relative imports and imports of the project's own packages are left out.
    """
    found: dict[str, set[str]] = {}
    for package_name in SHIPPED_PACKAGES:
        for source in sorted((REPO / package_name).rglob("*.py")):
            tree = ast.parse(source.read_text(encoding="utf-8"), filename=str(source))
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    if top not in SHIPPED_PACKAGES:
                        found.setdefault(top, set()).add(str(source.relative_to(REPO)))
    return found


def test_manifest_is_a_format_3_ament_python_package_named_uvms(package: Package) -> None:
    package.validate()
    assert package.name == "uvms"
    assert package.package_format == 3
    assert package.get_build_type() == "ament_python"
    assert [license_.strip() for license_ in package.licenses] == ["Apache-2.0"]


def test_contract_message_packages_are_exec_depends(package: Package) -> None:
    missing = set(CONTRACT_MESSAGE_PACKAGES) - exec_depend_names(package)
    assert not missing, f"package.xml lacks <exec_depend> for {sorted(missing)}"


def test_every_imported_ros_package_is_an_exec_depend(package: Package) -> None:
    known = ros_package_names()
    declared = exec_depend_names(package)
    undeclared = {
        module: files
        for module, files in imported_top_level_modules().items()
        if is_ros_module(module, known) and module not in declared
    }
    assert not undeclared, f"imported but not <exec_depend> in package.xml: {undeclared}"


def test_every_third_party_import_has_a_rosdep_key(package: Package) -> None:
    known = ros_package_names()
    declared = exec_depend_names(package)
    problems = []
    for module, files in sorted(imported_top_level_modules().items()):
        if module in sys.stdlib_module_names or module == "__future__":
            continue
        if is_ros_module(module, known):
            continue
        key = ROSDEP_KEY_OF_MODULE.get(module)
        if key is None:
            problems.append(
                f"{module} (imported by {sorted(files)}) has no rosdep key in this test"
            )
        elif key not in declared:
            problems.append(f"{module} needs <exec_depend>{key}</exec_depend> in package.xml")
    assert not problems, "\n".join(problems)


def test_tests_depend_on_pytest(package: Package) -> None:
    assert "python3-pytest" in {dependency.name for dependency in package.test_depends}
