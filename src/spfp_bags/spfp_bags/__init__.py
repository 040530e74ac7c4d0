"""spfp's rosbag2 work-alike: `bag record / play / info / reindex`, the embedded run's bag writer and the
column readers of metrics and figures.

May import spfp_core, spfp_ros, rclpy, rosbags and the message packages; never spfp_viz or spfp_bringup."""
