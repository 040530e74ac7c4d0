# Parameters of the three spfp nodes, for `ros2 run ... --ros-args --params-file spfp.params.yaml`
# (installed as share/spfp_bringup/config/spfp.params.yaml). SI units. Without a `scenario` entry every
# node reads the paper's scenario (share/spfp_core/scenarios/paper.yaml); the live parameters below
# override its initial values.
/**:
  ros__parameters:
    mode: lockstep              # lockstep | realtime (all three nodes must agree)
/unicycle_controller:
  ros__parameters:
    use_sim_time: true
    constraint: line
    velocity_profile.mean: 0.05        # [m/s]
    velocity_profile.amplitude: 0.025  # [m/s]
    velocity_profile.period: 10.0      # [s]
/manipulator_controller:
  ros__parameters:
    use_sim_time: true
    constraint: line
    constraints.circle.center: [0.2, 0.4]   # [m]
    constraints.circle.radius: 0.1          # [m]
/plant_sim:
  ros__parameters:
    use_sim_time: false   # the plant publishes /clock
    duration: 50.0        # [s] simulated
    nominal: false        # true: no model uncertainty
