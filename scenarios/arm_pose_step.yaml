# The Franka Emika Panda (models/panda.urdf), impedance on the whole pose (serial.coordinates: pose),
# at rest in Franka's "ready" pose, pushed from t = 0.5 s by a step wrench on the tool (a force and a
# torque, W frame). The null space holds the start posture.
#   kdhd-drake run scenarios/arm_pose_step.yaml --out /tmp/kdhd/arm_step
name: arm_pose_step_KDHD
robot: !Serial
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  nullspace: {kind: dynamic, stiffness: [10.0], damping: [1.0]}
gravity: true                      # compensated from the plant's gravity generalized forces
plant_config:
  time_step: 0.001
controller:
  law: KDHD
  k_P: [1500.0, 1500.0, 1500.0]      # N/m, principal frame = W
  mass: 4.0                          # kg, the m of eqs. 17, 21, 22 for the translations
  k_R: [60.0, 60.0, 20.0]            # N m/rad about x_W, y_W, z_W
  inertia_R: [0.15, 0.15, 0.01]      # kg m^2 per rotational axis
  comparison: I
trajectory:
  kind: constant
  start_W: [0.3068905673, 0.0, 0.4868820518]   # m: the tool point in the ready pose
  start_rpy_deg: [180.0, 0.0, -45.0]           # the tool pointing down
wrench:
  force_W: [5.0, -5.0, 8.0]
  torque_W: [0.5, -0.5, 0.3]
  t_start: 0.5
duration: 3.0
