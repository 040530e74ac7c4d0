"""Bringup of spfp: the launcher of a team's processes and the command line behind ./spfp, with what it runs
(demo, sweep, plot, bench, the graph commands param / topic / node).

May import every other spfp package, rclpy and the message packages; no other spfp package imports it."""
