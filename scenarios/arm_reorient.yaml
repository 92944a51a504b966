# The Panda moving its tool 0.1 m along x, y and down in 1.5 s while turning it 90 degrees about its
# axis (the orientation by slerp, Drake's PiecewiseQuaternionSlerp), holding, and coming back.
#   kdhd-drake run scenarios/arm_reorient.yaml --out /tmp/kdhd/arm_reorient
name: arm_reorient_KDHD
robot: !Serial
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  nullspace: {kind: dynamic, stiffness: [10.0], damping: [1.0]}
gravity: true
plant_config:
  time_step: 0.001
controller:
  law: KDHD
  k_P: [1500.0, 1500.0, 1500.0]
  mass: 4.0
  k_R: [60.0, 60.0, 20.0]
  inertia_R: [0.15, 0.15, 0.01]
  comparison: I
trajectory:
  kind: trapezoid
  start_W: [0.3068905673, 0.0, 0.4868820518]
  displacement_W: [0.1, 0.1, -0.1]
  start_rpy_deg: [180.0, 0.0, -45.0]
  displacement_rpy_deg: [0.0, 0.0, 90.0]   # a quarter turn about z_W: the tool's own axis here
  t_ramp: 1.5
  t_stop: 1.5
