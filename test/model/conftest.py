"""Fixtures of the model tests: a vehicle-only description (the BlueROV2 Heavy hull, no arm)."""

from pathlib import Path

import pytest
import yaml

from uvms_model.paths import default_description_path

URDF = """<?xml version="1.0"?>
<robot name="bluerov2_heavy_only">
  <link name="base_link">
    <inertial>
      <origin xyz="{cg}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="0.26" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.37"/>
    </inertial>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ee_link"/>
    <origin xyz="0.3 0 0.2" rpy="0 0 0"/>
  </joint>
  <link name="ee_link"/>
</robot>
"""


def _write_vehicle_only(
    folder: Path, *, mass: float = 13.5, cg: str = "0 0 0", **vehicle_overrides
) -> Path:
    """Write URDF + YAML for the default vehicle alone; returns the YAML path."""
    default = yaml.safe_load(default_description_path().read_text())
    vehicle = dict(default["bodies"][0], **vehicle_overrides)
    data = {
        "name": "bluerov2_heavy_only",
        "urdf": "vehicle_only.urdf",
        "water_density_kg_m3": default["water_density_kg_m3"],
        "gravity_m_s2": default["gravity_m_s2"],
        "vehicle_link": "base_link",
        "ee_frame": "ee_link",
        "arm_joints": [],
        "bodies": [vehicle],
        "thrusters": default["thrusters"],
    }
    (folder / "vehicle_only.urdf").write_text(URDF.format(mass=mass, cg=cg))
    path = folder / "vehicle_only.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def write_vehicle_only(tmp_path):
    """A factory: write_vehicle_only(mass=..., cg=..., <vehicle body key>=...) -> YAML path."""
    return lambda **overrides: _write_vehicle_only(tmp_path, **overrides)
