# The scenario of Section VII of the paper, in SI units (REP-103: metres, seconds, radians).
# Table I's gains; those whose unit matters are converted from the paper's millimetres (PAPER_NOTES.md).
duration: 50.0            # [s]
control_rate: 1000.0      # [Hz] both controllers, zero-order hold
plant_substeps: 2         # RK4 steps per control period (0.5 ms)
record_rate: 1000.0       # [Hz] rate of the recorded bag

# The plant differs from the controllers' nominal model: +-1 % motor (rotor) inertia and damping,
# +-0.5 % link masses, drawn uniformly with this seed. `./spfp demo --nominal` sets all three to 0.
uncertainty: {armature: 0.01, damping: 0.01, mass: 0.005, seed: 1}

velocity_profile: {mean: 0.05, amplitude: 0.025, period: 10.0}   # v(t) = 0.05 + 0.025 cos(2 pi t / 10) [m/s]
sync_gains:
  ke: [-10.0, -6.0]       # K_e of (19)
  kv: -7.0                # K_v of (26)
  kvel: [-5.0, -5.0]      # K_a^v, K_b^v of (27)
  max_accel: 1.0          # [m/s^2] bound on the tangential commands (our addition; the paper's run needs 0.26)

constraints:
  line: {type: line, c1: 1.0, c2: 1.0}                       # G2 (17)
  circle: {type: circle, center: [0.2, 0.4], radius: 0.1}    # G3 (18) [m]
  periodic: {type: periodic, c1: 0.05, c2: 0.0}              # G1 (16): c1 [m], c2 [rad]
  velocity: {type: velocity, weights: [2.4162, -1.2076]}     # (27): eta2_a / L_a - eta2_b / L_b [1/s]
schedule:
  - {time: 0.0, constraint: line}
  - {time: 25.0, constraint: circle}

unicycle:
  curve: {type: ellipse, a1: 0.08, a2: 0.0, a3: 0.05, a4: 0.5}   # sigma_a(l) = (0.08 cos l, 0.05 sin l + 0.5)
  initial: {x1: 0.10, x2: 0.50, x3: 1.7708, x4: 0.0}             # at rest, 20 mm outside, heading 0.2 rad off
  gains:
    transversal: [-104.0, -20.0]   # K_a of (11): poles -10 +- 2j
    delta: 3.0e-4                  # M_delta radius: 0.3 in mm units
    k1: 1.0e+6                     # K1 = 1 mm^-2 [1/m^2]
    k2: 1414.2135623730951         # K2 = sqrt(2) mm^-1 [1/m]

manipulator:
  # urdf: a path; defaults to spfp_arm.urdf beside this file (spfp_core's package data)
  curve: {type: limacon, b1: 0.10, b2: 0.05, b3: 0.07, b4: 0.10, b5: 0.0, b6: 0.5, b7: 0.2}
  initial:
    wrist: [0.146, 0.504, 0.364]         # at rest, 8 mm off sigma_b(0) = (0.15, 0.5, 0.37)
    q_guess: [1.29, -0.99, 1.5, -0.51]   # elbow up; inverse kinematics starts here
  gains:
    transversal: [-104.0, -20.0]   # K_b of (11)
    zeta: [-100.0, -20.0]          # K_zeta: v_zeta = K_zeta zeta
    pitch: 0.0                     # phi_ref: tool pitch q2 + q3 + q4 held at 0 rad
