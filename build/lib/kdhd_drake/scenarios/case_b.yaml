# Case study B (Section 5.3): constant reference, diagonal anisotropic stiffness, step force.
name: case_b_KDHDc
controller:
  law: KDHDc          # KD, KDHD or KDHDc
  k_P: [2.0e4, 2.0e4, 1.0e3]   # N/m, principal frame = world frame
  comparison: II      # Table 2 tuning, damping per axis with m = 5 kg
  Ts: 0.005
  n: 10
trajectory:
  kind: constant
  start_W: [0.0, 0.0, -0.35]
wrench:
  force_W: [100.0, 100.0, 100.0]
  t_start: 0.0
duration: 3.0
