<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>spfp_viz</name>
  <version>0.1.0</version>
  <description>What a user looks at: the live web view of the topics and the paper's Figures 3-7 from a run.</description>
  <maintainer email="dev@spfp.invalid">spfp developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>spfp_core</exec_depend>
  <exec_depend>spfp_ros</exec_depend>
  <exec_depend>spfp_msgs</exec_depend>
  <exec_depend>spfp_bags</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
