# Contact: the tool (a 20 mm sphere 30 mm below the platform) is pressed into a wall (a half-space
# at z = -0.45 m, point contact 1e5 N/m) by a reference that moves at 20 mm/s to 20 mm past the
# wall's surface, then holds. Run with KD, KDHD, KDHDc by examples/contact_study.py.
#   kdhd-drake run scenarios/contact_press.yaml --out /tmp/kdhd/press
name: contact_press_KDHDc
controller:
  law: KDHDc
  k_P: [1.0e3, 1.0e3, 1.0e3]
  comparison: I
trajectory:
  kind: piecewise_linear
  start_W: [0.0, 0.0, -0.39]          # the tool 10 mm above the wall
  times: [0.0, 1.5, 3.0]
  positions_W: [[0.0, 0.0, -0.39], [0.0, 0.0, -0.42], [0.0, 0.0, -0.42]]   # 20 mm past the surface
plant_config:
  time_step: 0.001
  discrete_contact_approximation: similar   # SAP's solver, with Hunt-Crossley dissipation
tool: {shape: sphere, radius: 0.02, offset: [0.0, 0.0, -0.03]}
environment:
- {name: wall, shape: half_space, position_W: [0.0, 0.0, -0.45], stiffness: 1.0e5, dissipation: 1.0}
duration: 3.0
