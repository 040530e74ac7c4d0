# A team of eight: four of the paper's unicycles on four ellipses and four of the paper's arms at four bases,
# on a spanning tree of seven edges (docs/scenario.md, "A team"). SI units (REP-103). At t = 25 s the edge
# between the first unicycle and the first arm switches from a line to a circle, as the paper's pair does.
duration: 50.0            # [s]
control_rate: 1000.0      # [Hz]
uncertainty: {armature: 0.01, damping: 0.01, mass: 0.005, seed: 1}   # each arm draws its own (seed, seed + 1, ...)
velocity_profile: {mean: 0.05, amplitude: 0.025, period: 10.0}       # the paper's v(t) [m/s]
sync_gains: {ke: [-10.0, -6.0], kv: -7.0, max_accel: 1.0}

members:
  - name: base1
    kind: unicycle
    curve: {type: ellipse, a1: 0.08, a2: 0.0, a3: 0.05, a4: 0.5}
    initial: {x1: 0.1, x2: 0.50, x3: 1.7708, x4: 0.0}
  - name: base2
    kind: unicycle
    curve: {type: ellipse, a1: 0.1, a2: 0.6, a3: 0.06, a4: 0.5}
    initial: {x1: 0.72, x2: 0.50, x3: 1.7708, x4: 0.0}
  - name: base3
    kind: unicycle
    curve: {type: ellipse, a1: 0.09, a2: 1.2, a3: 0.05, a4: 0.5}
    initial: {x1: 1.31, x2: 0.50, x3: 1.7708, x4: 0.0}
  - name: base4
    kind: unicycle
    curve: {type: ellipse, a1: 0.07, a2: 1.8, a3: 0.06, a4: 0.5}
    initial: {x1: 1.89, x2: 0.50, x3: 1.7708, x4: 0.0}
  - name: arm1
    kind: manipulator
    base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    curve: {type: limacon, b1: 0.10, b2: 0.05, b3: 0.07, b4: 0.10, b5: 0.0, b6: 0.5, b7: 0.2}
    initial: {wrist: [0.146, 0.504, 0.364], q_guess: [1.29, -0.99, 1.5, -0.51]}
  - name: arm2
    kind: manipulator
    base: {xyz: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    curve: {type: limacon, b1: 0.10, b2: 0.05, b3: 0.07, b4: 0.10, b5: 1.0, b6: 0.5, b7: 0.2}
    initial: {wrist: [1.146, 0.504, 0.364], q_guess: [1.29, -0.99, 1.5, -0.51]}
  - name: arm3
    kind: manipulator
    base: {xyz: [2.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    curve: {type: limacon, b1: 0.10, b2: 0.05, b3: 0.07, b4: 0.10, b5: 2.0, b6: 0.5, b7: 0.2}
    initial: {wrist: [2.146, 0.504, 0.364], q_guess: [1.29, -0.99, 1.5, -0.51]}
  - name: arm4
    kind: manipulator
    base: {xyz: [3.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    curve: {type: limacon, b1: 0.10, b2: 0.05, b3: 0.07, b4: 0.10, b5: 3.0, b6: 0.5, b7: 0.2}
    initial: {wrist: [3.146, 0.504, 0.364], q_guess: [1.29, -0.99, 1.5, -0.51]}

edges:
  - name: base1_arm1
    between: [base1, arm1]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}
      circle: {type: circle, center: [0.2, 0.4], radius: 0.1}
  - name: bases12
    between: [base1, base2]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}
  - name: base2_arm2
    between: [base2, arm2]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}
  - name: bases23
    between: [base2, base3]
    constraints:
      periodic: {type: periodic, c1: 0.05, c2: 0.0}
  - name: base3_arm3
    between: [base3, arm3]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}
  - name: bases34
    between: [base3, base4]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}
  - name: base4_arm4
    between: [base4, arm4]
    constraints:
      line: {type: line, c1: 1.0, c2: 1.0}

schedule:
  - {time: 0.0, edge: base1_arm1, constraint: line}
  - {time: 0.0, edge: bases12, constraint: line}
  - {time: 0.0, edge: base2_arm2, constraint: line}
  - {time: 0.0, edge: bases23, constraint: periodic}
  - {time: 0.0, edge: base3_arm3, constraint: line}
  - {time: 0.0, edge: bases34, constraint: line}
  - {time: 0.0, edge: base4_arm4, constraint: line}
  - {time: 25.0, edge: base1_arm1, constraint: circle}
