# Case study A of the paper (the four-phase trapezoid, Section 5.2) on a Delta robot (robot:
# !ClosedChain): models/delta.sdf is the tree (three actuated shoulders, the platform a free body),
# closed here by its six forearm rods, each a distance constraint between an elbow's ball centre
# and the platform's (a spatial parallelogram per arm: the platform keeps its orientation). The
# tuning masses come from the robot's task-space inertia at the start (auto_mass).
#   kdhd-drake run scenarios/delta_case_a.yaml --out /tmp/kdhd/delta_a
name: delta_case_a_I_KDHD_ramp0.5
robot: !ClosedChain
  model: delta.sdf
  end_effector_frame: tool          # the platform's centre
  coordinates: translation
  keeps_orientation: true
  closures:                         # elbow i at (LA, +-w/2, 0) in upper_arm_i; on the platform at r u_i +- (w/2) t_i
    - !Distance {body_A: upper_arm_1, p_A: [0.3, 0.05, 0.0], body_B: platform, p_B: [0.05, 0.05, 0.0], length: 0.7}
    - !Distance {body_A: upper_arm_1, p_A: [0.3, -0.05, 0.0], body_B: platform, p_B: [0.05, -0.05, 0.0], length: 0.7}
    - !Distance {body_A: upper_arm_2, p_A: [0.3, 0.05, 0.0], body_B: platform, p_B: [-0.0683012701892, 0.0183012701892, 0.0], length: 0.7}
    - !Distance {body_A: upper_arm_2, p_A: [0.3, -0.05, 0.0], body_B: platform, p_B: [0.0183012701892, 0.0683012701892, 0.0], length: 0.7}
    - !Distance {body_A: upper_arm_3, p_A: [0.3, 0.05, 0.0], body_B: platform, p_B: [0.0183012701892, -0.0683012701892, 0.0], length: 0.7}
    - !Distance {body_A: upper_arm_3, p_A: [0.3, -0.05, 0.0], body_B: platform, p_B: [-0.0683012701892, -0.0183012701892, 0.0], length: 0.7}
gravity: false                      # as in the paper's case studies
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap   # (the closures are SAP constraints)
controller:
  law: KDHD
  k_P: [1.0e3, 1.0e3, 1.0e3]        # N/m, the paper's
  auto_mass: true
  comparison: I
  Ts: 0.005
  n: 10
trajectory:
  kind: trapezoid
  start_W: [0.0, 0.0, -0.65]        # m
  displacement_W: [0.1, 0.1, 0.1]   # m, the paper's
  t_ramp: 0.5
  t_stop: 3.0
