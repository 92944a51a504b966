# A SCARA (models/scara.sdf) in Schoenflies motion (x, y, z, yaw): constant reference, a step
# wrench on the tool (a force and a torque about z), stiffness in a principal frame rotated 30°
# about z (non-diagonal in W).
name: scara_step_KDHDc
robot: !Serial
  model: scara.sdf
  end_effector_frame: tool_frame
  coordinates: schoenflies
  q_guess: [0.3, 1.2, 0.0, 0.0]
controller:
  law: KDHDc
  k_P: [3.0e3, 1.0e3, 2.0e3, 20.0]   # N/m along x_P, y_P, z_P; N m/rad about z
  principal_rotation_z_deg: 30.0
  comparison: II
  mass_P: [8.0, 8.0, 2.5, 0.01]      # kg (translations) and kg m^2 (yaw) for eqs. 17, 21, 22
trajectory:
  kind: constant
  start_W: [0.45, 0.25, 0.05, 0.3]   # m, m, m, rad
wrench:
  force_W: [20.0, -10.0, 15.0]
  torque_W: [0.0, 0.0, 0.5]
gravity: true
duration: 3.0
