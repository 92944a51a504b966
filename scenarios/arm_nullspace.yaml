# The Panda holding its tool's pose (stiff task impedance) while its elbow is pushed sideways,
# along the elbow's self-motion (-y_W at the ready pose) from t = 0.5 s: the elbow yields by the
# null-space stiffness, the tool stays where it is.
#   kdhd-drake run scenarios/arm_nullspace.yaml --out /tmp/kdhd/arm_nullspace
name: arm_nullspace_KDHDc
robot: !Serial
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  nullspace: {kind: dynamic, stiffness: [20.0], damping: [2.0]}   # N m/rad, N m s/rad, toward the start posture
  # The motors' reflected inertia (MuJoCo's armature), as franka-sim's model and scenarios/franka_pose.yaml
  # have it: of the order of a real Franka's, whose joints are not as light as the links alone.
  reflected_inertia: [0.3, 0.3, 0.3, 0.3, 0.15, 0.15, 0.15]
gravity: true
plant_config:
  time_step: 0.001
# The FCI's torque rate (1000 N m/s), kept as libfranka's limitRate keeps a command inside it: with
# gravity left to the robot, on the command alone (the robot's tau_g is its own).
actuators: {slew_rate_limit: [999.999]}
controller:
  Ts: 0.001                          # the FCI's cycle (a real Franka's); 2 ms of delay changes no error by 10% of its peak
  n: 50                              # the fractional memory kept at the paper's n Ts = 50 ms (its H(1) too: W(n)/Ts^(1/2) 2.52 s^-1/2)
  auto_mass: true                    # the tuning rule's masses and inertias from the arm's own task-space inertia at the start
  law: KDHDc
  k_P: [2500.0, 2500.0, 2500.0]      # N/m: the tool pose held stiffly (5000 N/m is unstable at Ts = 5 ms)
  k_R: [100.0, 100.0, 20.0]          # N m/rad
  comparison: I
trajectory:
  kind: constant
  start_W: [0.3068905673, 0.0, 0.4868820518]
  start_rpy_deg: [180.0, 0.0, -45.0]
wrench:
  body: panda_link4                  # the elbow link, at its joint (the frame's origin)
  point_B: [0.0, 0.0, 0.0]
  force_W: [0.0, -2.0, 0.0]
  t_start: 0.5
duration: 4.0
