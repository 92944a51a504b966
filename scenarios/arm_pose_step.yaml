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
  # The motors' reflected inertia (MuJoCo's armature), as franka-sim's model and scenarios/franka_pose.yaml
  # have it: of the order of a real Franka's, whose joints are not as light as the links alone.
  reflected_inertia: [0.3, 0.3, 0.3, 0.3, 0.15, 0.15, 0.15]
gravity: true                      # compensated from the plant's gravity generalized forces
plant_config:
  time_step: 0.001
# The FCI's torque rate (1000 N m/s), kept as libfranka's limitRate keeps a command inside it: with
# gravity left to the robot, on the command alone (the robot's tau_g is its own).
actuators: {slew_rate_limit: [999.999]}
controller:
  Ts: 0.001                          # the FCI's cycle (a real Franka's); 2 ms of delay changes no error by 10% of its peak
  n: 50                              # the fractional memory kept at the paper's n Ts = 50 ms (its H(1) too: W(n)/Ts^(1/2) 2.52 s^-1/2)
  auto_mass: true                    # the tuning rule's masses and inertias from the arm's own task-space inertia at the start
  law: KDHD
  k_P: [1500.0, 1500.0, 1500.0]      # N/m, principal frame = W
  k_R: [60.0, 60.0, 20.0]            # N m/rad about x_W, y_W, z_W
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
