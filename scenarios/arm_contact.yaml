# The Panda pressing its tool (a sphere 20 mm in front of the tool point) on a table while holding
# its orientation: down at 0.1 m/s until the reference is 20 mm past the table's surface, then hold.
# At rest the table pushes back with k_s k_e / (k_s + k_e) 0.02 m, k_s the controller's 1500 N/m.
#   kdhd-drake run scenarios/arm_contact.yaml --out /tmp/kdhd/arm_contact
name: arm_contact_KDHDc
robot: !Serial
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  nullspace: {kind: dynamic, stiffness: [10.0], damping: [1.0]}
  # The motors' reflected inertia (MuJoCo's armature), as franka-sim's model and scenarios/franka_pose.yaml
  # have it: of the order of a real Franka's, whose joints are not as light as the links alone.
  reflected_inertia: [0.3, 0.3, 0.3, 0.3, 0.15, 0.15, 0.15]
gravity: true
plant_config:
  time_step: 0.001
  discrete_contact_approximation: similar   # SAP's solver, with Hunt-Crossley dissipation
# The FCI's torque rate (1000 N m/s), kept as libfranka's limitRate keeps a command inside it: with
# gravity left to the robot, on the command alone (the robot's tau_g is its own).
actuators: {slew_rate_limit: [999.999]}
controller:
  Ts: 0.001                          # the FCI's cycle (a real Franka's); 2 ms of delay changes no error by 10% of its peak
  n: 50                              # the fractional memory kept at the paper's n Ts = 50 ms (its H(1) too: W(n)/Ts^(1/2) 2.52 s^-1/2)
  auto_mass: true                    # the tuning rule's masses and inertias from the arm's own task-space inertia at the start
  law: KDHDc
  k_P: [1500.0, 1500.0, 1500.0]
  k_R: [60.0, 60.0, 20.0]
  comparison: I
trajectory:
  kind: piecewise_linear
  start_W: [0.3068905673, 0.0, 0.4868820518]
  start_rpy_deg: [180.0, 0.0, -45.0]
  times: [0.0, 1.4688205180, 3.5]
  positions_W: [[0.3068905673, 0.0, 0.4868820518], [0.3068905673, 0.0, 0.34], [0.3068905673, 0.0, 0.34]]
tool: {shape: sphere, radius: 0.02, offset: [0.0, 0.0, 0.02]}   # along the tool's z: the approach direction
environment:
- {name: table, shape: half_space, position_W: [0.0, 0.0, 0.32], stiffness: 1.0e5, dissipation: 1.0}
