"""The 4-joint manipulator's controller node of spfp (/manipulator_controller); the arm's URDF is spfp_core's
(spfp_core/scenarios/spfp_arm.urdf) or a scenario's, published on /manipulator/robot_description.

May import spfp_core, spfp_ros, rclpy and the message packages."""
