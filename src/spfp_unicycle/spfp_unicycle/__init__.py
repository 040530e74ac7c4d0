"""The unicycle's controller node of spfp (/unicycle_controller): an adapter of a spfp_core team session.

May import spfp_core, spfp_ros, rclpy and the message packages."""
