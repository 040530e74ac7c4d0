# Synchronization status of the team (paper Section VI), SI units.
std_msgs/Header header      # stamp: simulated time of the control step

string constraint           # name of the active constraint, e.g. "line", "circle"
string kind                 # its type: "periodic" (16), "line" (17), "circle" (18), "velocity" (27)
float64 g                   # G(eta1_a, eta1_b) (position) or G(eta2_a, eta2_b) (velocity)
float64 e1                  # e1 = G
float64 e2                  # e2 = dG/dt
float64 e_v                 # velocity tracking error (24) [m/s]
float64 v_ref               # velocity profile v(t) [m/s]
float64 grad_norm           # |dG| at the current eta1
