<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uvms</name>
  <version>0.1.0</version>
  <description>
    ROS 2 node graph for an underwater vehicle-manipulator system (UVMS): true-model plant,
    networked-fuzzy task-priority motion planner, task-space outer-loop sliding-mode controller,
    MCAP recorder and analysis, reproducing "Combined dynamics and kinematics networked fuzzy
    task priority motion planning" (IJARS 2021, doi 10.1177/17298814211012229).
  </description>
  <maintainer email="uvms@example.invalid">uvms developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS client library and the message packages of the topic contract (msg_defs). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <!-- Numerics, configuration, figures, rigid-body dynamics. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <!-- Monte Carlo seeds on a Dask cluster (uvms_bringup.cluster). -->
  <exec_depend>python3-distributed</exec_depend>

  <!-- pip-only: rosbags (MCAP rosbag2 writer/reader) and mcap have no rosdep key in rosdistro.
       The keys below follow the "-pip" convention; until they exist upstream, install them with
       `pip install -r requirements.txt -c constraints.txt` (what `make setup` does) and give
       both keys to rosdep's skip-keys option. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
