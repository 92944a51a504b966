# Case study A of the paper (the four-phase trapezoid) on a planar five-bar (robot: !ClosedChain,
# 2 DOF in the x-y plane): models/five_bar.sdf is the tree (two actuated base joints, two distal
# links), closed here where the distal links' tips meet (a ball constraint; in the plane its third
# row is redundant). The tuning masses come from the robot's task-space inertia (auto_mass).
#   kdhd-drake run scenarios/five_bar_case_a.yaml --out /tmp/kdhd/five_bar_a
name: five_bar_case_a_I_KDHD_ramp0.5
robot: !ClosedChain
  model: five_bar.sdf
  end_effector_frame: tip
  coordinates: planar
  keeps_orientation: false          # (the tip is a joint: it turns)
  closures:
    - !Ball {body_A: distal_1, p_A: [0.3, 0.0, 0.0], body_B: distal_2, p_B: [0.3, 0.0, 0.0]}
gravity: false                      # (the plane is horizontal)
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
controller:
  law: KDHD
  k_P: [1.0e3, 1.0e3]               # N/m
  auto_mass: true
  comparison: I
  Ts: 0.005
  n: 10
trajectory:
  kind: trapezoid
  start_W: [0.0, 0.36]              # m
  displacement_W: [0.05, 0.05]      # m
  t_ramp: 0.5
  t_stop: 3.0
