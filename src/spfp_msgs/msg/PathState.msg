# State of one robot relative to its closed path, in path following coordinates (paper (5)-(8)).
# Published by each robot's controller every control step; the peer controller feeds it back (Assumption 2).
# All values SI (REP-103).

std_msgs/Header header      # stamp: simulated time of the plant state this was computed from

float64 eta1                # arc length of the projection onto the path, in [0, path_length) [m]
float64 eta2                # d(eta1)/dt, speed along the path [m/s]
float64 path_length         # L, length of the closed path [m]

# Transversal state xi = (alpha, d(alpha)/dt) of (6) or (7): for the unicycle
# [signed lateral distance [m], its rate [m/s]]; for the manipulator
# [s1 [m], s2 [m], ds1/dt [m/s], ds2/dt [m/s]] in the path's normal frame.
float64[] xi
float64 distance            # Euclidean distance of the output point to the path [m]

uint8 MODE_STARTUP = 0      # start-up law (robot not yet on its normal form)
uint8 MODE_NORMAL_FORM = 1  # feedback linearization to (6) / (7)
uint8 MODE_SINGULAR = 2     # unicycle inside M_delta: feedback (9) with law (13)
uint8 mode

# The sender's latest synchronization configuration (spfp_core.sync_config): both controllers switch
# to the newest config whose effective time has come, at the same step.
string constraint           # name, e.g. "line", "circle"
string constraint_kind      # "line" (17), "periodic" (16), "circle" (18), "velocity" (27)
float64[] constraint_params # line/periodic: (c1, c2); circle: (c1 [m], c2 [m], r [m]); velocity: (g_a, g_b)
float64[3] profile          # velocity profile v(t): (mean [m/s], amplitude [m/s], period [s])
uint32 config_version
uint8 config_origin         # 0 unicycle controller, 1 manipulator controller
int64 config_effective_ns   # simulated time from which the config applies [ns]
