# Case study C (Section 5.4): principal frame rotated 45 deg about z (eq. 25), step force.
# The paper's text gives F = [0, 100, 100] N; its discussion (x_W displacement slightly larger than
# y_W, "a force along x_W") fits F = [100, 0, 100] N, used here. See README.
name: case_c_KDHDc
controller:
  law: KDHDc
  k_P: [1.0e3, 2.0e4, 2.0e4]     # N/m along x_P, y_P, z_P
  principal_rotation_z_deg: 45.0 # R_W^P = [[c, s, 0], [-s, c, 0], [0, 0, 1]]
  comparison: II
trajectory:
  kind: constant
  start_W: [0.0, 0.0, -0.35]
wrench:
  force_W: [100.0, 0.0, 100.0]
duration: 3.0
