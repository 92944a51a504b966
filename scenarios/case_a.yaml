# Case study A (Section 5.2): four-phase trapezoidal reference, isotropic stiffness, no force.
name: case_a_I_KDHD_ramp0.5
controller:
  law: KDHD             # KD or KDHD
  k_P: [1.0e3, 1.0e3, 1.0e3]   # N/m
  comparison: I         # Table 2: I, II or III
  Ts: 0.005             # s
  n: 10                 # eq. 2 with n + 1 terms
trajectory:
  kind: trapezoid
  start_W: [0.0, 0.0, -0.35]       # m, (0, 0, z_d,in)
  displacement_W: [0.1, 0.1, 0.1]  # m
  t_ramp: 0.5           # s
  t_stop: 3.0           # s
robot: !Puu3
  leg_inertia: thin_rod # or point_mass
gravity: false
plant_config:           # Drake's MultibodyPlantConfig
  time_step: 0.001      # s, the plant's discrete step (SAP)
