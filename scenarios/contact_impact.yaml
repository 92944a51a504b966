# Contact at speed: the reference flies the tool at 0.2 m/s from 50 mm above the wall to 20 mm past
# its surface, then holds (the first contact happens at speed).
#   kdhd-drake run scenarios/contact_impact.yaml --out /tmp/kdhd/impact
name: contact_impact_KDHDc
controller:
  law: KDHDc
  k_P: [1.0e3, 1.0e3, 1.0e3]
  comparison: I
trajectory:
  kind: piecewise_linear
  start_W: [0.0, 0.0, -0.35]          # the tool 50 mm above the wall
  times: [0.0, 0.35, 2.0]
  positions_W: [[0.0, 0.0, -0.35], [0.0, 0.0, -0.42], [0.0, 0.0, -0.42]]   # 0.2 m/s, 20 mm past
plant_config:
  time_step: 0.001
  discrete_contact_approximation: similar
tool: {shape: sphere, radius: 0.02, offset: [0.0, 0.0, -0.03]}
environment:
- {name: wall, shape: half_space, position_W: [0.0, 0.0, -0.45], stiffness: 1.0e5, dissipation: 1.0}
duration: 2.0
