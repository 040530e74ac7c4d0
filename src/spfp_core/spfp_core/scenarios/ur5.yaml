# A UR5 (6 joints, example-robot-data's ur5_robot.urdf) beside the paper's unicycle: the paper's velocity profile,
# constraints and schedule (line, then a circle at 25 s), the arm's closed path the paper's limacon moved
# into its workspace. A team of two in the team format (docs/scenario.md, "A team"; docs/arms.md). SI units.
duration: 50.0            # [s]
control_rate: 1000.0      # [Hz]
uncertainty: {armature: 0.01, damping: 0.01, mass: 0.005, seed: 1}
velocity_profile: {mean: 0.05, amplitude: 0.025, period: 10.0}
sync_gains: {ke: [-10.0, -6.0], kv: -7.0, max_accel: 1.0}
speed_metric: euclidean
orientation: continuous

members:
  - name: base
    kind: unicycle
    curve: {type: ellipse, a1: 0.08, a2: 0.0, a3: 0.05, a4: 0.5}
    initial: {x1: 0.10, x2: 0.50, x3: 1.7708, x4: 0.0}
  - name: arm
    kind: manipulator
    urdf: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
    tool: tool0
    redundancy: computed
    gains: {observer_bandwidth: 50.0}   # [rad/s] the disturbance observer (docs/results.md): the UR5's heavy links
    base: {xyz: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    curve: {type: limacon, b1: 0.1000, b2: 0.0500, b3: 0.0700, b4: 0.1000, b5: 1.4155, b6: 0.2893, b7: 0.1199}
    initial: {wrist: [1.5615, 0.2933, 0.2839], q_guess: [0.3, -1.2, 1.5, -1.9, -1.57, 0.2]}

edges:
  - name: sync
    between: [base, arm]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}                      # (17)
      circle: {type: circle, center: [0.2, 0.4], radius: 0.1}   # (18) [m]

schedule:
  - {time: 0.0, constraint: line}
  - {time: 25.0, constraint: circle}
