"""ROS 2 glue shared by the spfp nodes: topics and QoS, the raw CDR codecs, the controller node base.

May import spfp_core, rclpy and the message packages (the only place, with the nodes, that imports rclpy)."""
