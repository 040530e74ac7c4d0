# Input u_a of the dynamic unicycle (1), held over one control period. SI units.
std_msgs/Header header      # stamp: simulated time of the state this command was computed from
float64 u1                  # forward acceleration d(x4)/dt [m/s^2]
float64 u2                  # turn rate d(x3)/dt [rad/s]
