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

# Team state (docs/faults.md): the sender's watchdogs.
uint8 TEAM_SYNCHRONIZED = 0 # the peer's path states are fresh: synchronized
uint8 TEAM_PEER_LOST = 1    # the peer's newest path state is older than peer_timeout: degraded, each robot
                            # stays on its path and slows down along it (to rest, or the unicycle's creep)
uint8 TEAM_PLANT_LOST = 2   # no plant state for plant_timeout (wall): not commanding
uint8 team
float64 peer_age            # stamp of this step - stamp of the peer's newest path state [s]
