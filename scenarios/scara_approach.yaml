# The SCARA example (examples/scara_kdhd.py) as a scenario: a rectangular approach/depart reference
# (down, across with a 45° turn of the tool, up) and a push on the tool from t = 1 s.
#   kdhd-drake run scenarios/scara_approach.yaml --out /tmp/kdhd/scara
name: scara_KDHD
robot: !Serial
  model: scara.sdf                 # models/scara.sdf
  end_effector_frame: tool_frame
  coordinates: schoenflies         # x, y, z [m] and yaw [rad]
  q_guess: [0.3, 1.2, 0.0, 0.0]
plant_config:
  time_step: 0.001
gravity: true                    # compensated from the plant's gravity generalized forces
controller:
  law: KDHD
  k_P: [3000.0, 1000.0, 2000.0, 20.0]   # N/m x3, N m/rad
  principal_rotation_z_deg: 30.0
  mass_P: [8.0, 8.0, 2.5, 0.01]         # kg x3, kg m^2
  comparison: II
trajectory:
  kind: piecewise_linear
  start_W: [0.45, 0.25, 0.1, 0.0]
  times: [0.0, 0.5, 1.5, 2.0, 3.0, 3.5, 5.0]
  positions_W:
  - [0.45, 0.25, 0.1, 0.0]
  - [0.45, 0.25, 0.0, 0.0]
  - [0.45, 0.25, 0.0, 0.0]
  - [0.35, 0.4, 0.0, 0.7853981633974483]
  - [0.35, 0.4, 0.0, 0.7853981633974483]
  - [0.35, 0.4, 0.1, 0.7853981633974483]
  - [0.35, 0.4, 0.1, 0.7853981633974483]
wrench:
  force_W: [0.0, 0.0, -10.0]
  torque_W: [0.0, 0.0, 0.2]
  t_start: 1.0
duration: 5.0
