<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>spfp_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of spfp: the launcher, the ./spfp command line and what it runs (demo, sweep, bench, the graph commands).</description>
  <maintainer email="dev@spfp.invalid">spfp developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>spfp_core</exec_depend>
  <exec_depend>spfp_ros</exec_depend>
  <exec_depend>spfp_unicycle</exec_depend>
  <exec_depend>spfp_sim</exec_depend>
  <exec_depend>spfp_manipulator</exec_depend>
  <exec_depend>spfp_msgs</exec_depend>
  <exec_depend>spfp_bags</exec_depend>
  <exec_depend>spfp_viz</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
