# Press, then slide: the tool is pressed 20 mm past the wall's surface, then the reference moves
# 50 mm along x_W at 50 mm/s with Coulomb friction (static 0.4, dynamic 0.3), then holds. The
# tangential tracking error and the friction force are the questions.
#   kdhd-drake run scenarios/contact_slide.yaml --out /tmp/kdhd/slide
name: contact_slide_KDHDc
controller:
  law: KDHDc
  k_P: [1.0e3, 1.0e3, 1.0e3]
  comparison: I
trajectory:
  kind: piecewise_linear
  start_W: [0.0, 0.0, -0.39]
  times: [0.0, 1.5, 2.0, 3.0, 4.0]
  positions_W: [[0.0, 0.0, -0.39], [0.0, 0.0, -0.42], [0.0, 0.0, -0.42], [0.05, 0.0, -0.42], [0.05, 0.0, -0.42]]
plant_config:
  time_step: 0.001
  discrete_contact_approximation: similar
tool: {shape: sphere, radius: 0.02, offset: [0.0, 0.0, -0.03], friction: [0.4, 0.3]}
environment:
- {name: wall, shape: half_space, position_W: [0.0, 0.0, -0.45], stiffness: 1.0e5, dissipation: 1.0,
   friction: [0.4, 0.3]}
duration: 4.0
