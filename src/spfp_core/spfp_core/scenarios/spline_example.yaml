# A worked example of user-defined paths (docs/scenario.md): the unicycle on a rounded rectangle
# (0.24 m x 0.14 m, corners of radius 0.04 m, 20 waypoints) and the arm's wrist on a
# loop of radius 0.09 m tilted 30 degrees about the x axis (12 waypoints), synchronized as in the paper:
# the line constraint (17) until 25 s, then the circle (18). Everything else is the paper's scenario.
# Run: ./spfp demo --scenario src/spfp_core/spfp_core/scenarios/spline_example.yaml   (add --embedded for one process)
duration: 50.0
control_rate: 1000.0
plant_substeps: 2
record_rate: 1000.0
uncertainty: {armature: 0.01, damping: 0.01, mass: 0.005, seed: 1}
velocity_profile: {mean: 0.05, amplitude: 0.025, period: 10.0}
sync_gains:
  ke: [-10.0, -6.0]
  kv: -7.0
  kvel: [-5.0, -5.0]

constraints:                       # lengths: L_a = 0.6909 m, L_b = 0.5655 m (./spfp demo prints them)
  line: {type: line, c1: 1.0, c2: 1.0}
  circle: {type: circle, center: [0.3, 0.28], radius: 0.1}
  periodic: {type: periodic, c1: 0.05, c2: 0.0}
  velocity: {type: velocity, weights: [1.4474, -1.7684]}    # eta2_a / L_a - eta2_b / L_b [1/s]
schedule:
  - {time: 0.0, constraint: line}
  - {time: 25.0, constraint: circle}

unicycle:
  curve:
    type: spline                   # closed periodic quintic spline through these points [m], in order
    waypoints:                     # the straight sides' ends, corner arcs at 0, 45 and 90 degrees
      - [0.12, 0.5]
      - [0.12, 0.53]
      - [0.1083, 0.5583]
      - [0.08, 0.57]
      - [0.04, 0.57]
      - [0.0, 0.57]
      - [-0.04, 0.57]
      - [-0.08, 0.57]
      - [-0.1083, 0.5583]
      - [-0.12, 0.53]
      - [-0.12, 0.5]
      - [-0.12, 0.47]
      - [-0.1083, 0.4417]
      - [-0.08, 0.43]
      - [-0.04, 0.43]
      - [0.0, 0.43]
      - [0.04, 0.43]
      - [0.08, 0.43]
      - [0.1083, 0.4417]
      - [0.12, 0.47]
  initial: {x1: 0.14, x2: 0.50, x3: 1.7708, x4: 0.0}     # at rest, 20 mm outside, heading 0.2 rad off
  gains:
    transversal: [-104.0, -20.0]
    delta: 3.0e-4
    k1: 1.0e+6
    k2: 1414.2135623730951

manipulator:
  curve:
    type: spline                   # centre (0.05, 0.5, 0.25), radius 0.09, tilted 30 deg about x [m]
    waypoints:
      - [0.14, 0.5, 0.25]
      - [0.1279, 0.539, 0.2725]
      - [0.095, 0.5675, 0.289]
      - [0.05, 0.5779, 0.295]
      - [0.005, 0.5675, 0.289]
      - [-0.0279, 0.539, 0.2725]
      - [-0.04, 0.5, 0.25]
      - [-0.0279, 0.461, 0.2275]
      - [0.005, 0.4325, 0.211]
      - [0.05, 0.4221, 0.205]
      - [0.095, 0.4325, 0.211]
      - [0.1279, 0.461, 0.2275]
  initial:
    wrist: [0.134, 0.504, 0.246]         # at rest, 8.2 mm off the first waypoint
    q_guess: [1.29, -0.99, 1.5, -0.51]
  gains:
    transversal: [-104.0, -20.0]
    zeta: [-100.0, -20.0]
    pitch: 0.0
