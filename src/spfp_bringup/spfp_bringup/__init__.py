"""Tools and bringup of spfp: the command line behind ./spfp, scenarios, bags, figures, metrics."""
