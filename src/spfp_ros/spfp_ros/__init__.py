"""ROS 2 glue shared by the spfp nodes (the only place, with the nodes, that imports rclpy)."""
