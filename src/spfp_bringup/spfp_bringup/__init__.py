"""Tools and bringup of spfp: the command line behind ./spfp, the launcher, bags, the web view, figures, bench.

May import every other spfp package, rclpy and the message packages; no other spfp package imports it."""
