"""What a user looks at: the live web view of a running team (or a bag played) and Figures 3-7 of a run.

May import spfp_core, spfp_ros, spfp_bags, rclpy, matplotlib and the message packages; never spfp_bringup."""
