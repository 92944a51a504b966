# The Panda pressing its tool on a table at 10 N while it slides 0.1 m along it (friction 0.3),
# holding its orientation: the reference comes down to 5 mm above the table (no contact from
# the impedance alone), the force loop (from t = 1 s) moves it down along -z_W until the table
# pushes back 10 N, then the tool slides along x_W.
# The force from a force-torque sensor at the weld before the tool (panda_tool_joint).
#   kdhd-drake run scenarios/arm_force_slide.yaml --out /tmp/kdhd/arm_force_slide
name: arm_force_slide_KDHDc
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
  k_R: [30.0, 30.0, 10.0]            # N m/rad: softer than the arm scenarios at rest, so that 2 ms of delay changes its errors by < 10%
  comparison: I
trajectory:
  kind: piecewise_linear
  start_W: [0.3068905673, 0.0, 0.4868820518]
  start_rpy_deg: [180.0, 0.0, -45.0]
  times: [0.0, 1.0, 3.0, 7.0, 8.0]
  positions_W: [[0.3068905673, 0.0, 0.4868820518], [0.3068905673, 0.0, 0.365], [0.3068905673, 0.0, 0.365],
                [0.4068905673, 0.0, 0.365], [0.4068905673, 0.0, 0.365]]
tool: {shape: sphere, radius: 0.02, offset: [0.0, 0.0, 0.02], friction: [0.3, 0.3]}
environment:
- {name: table, shape: half_space, position_W: [0.0, 0.0, 0.32], stiffness: 1.0e5, dissipation: 1.0, friction: [0.3, 0.3]}
# A 10 ms first-order filter on the reading: unfiltered, the loop takes in the contact's chatter
# while sliding and KDHD and KDHDc bounce on the table (docs/force.md).
force_sensor: {joint: panda_tool_joint, filter_time_constant_s: 0.01}
force: {direction_W: [0.0, 0.0, -1.0], setpoint: 10.0, source: sensor, ki: 0.002, max_speed: 0.02, t_start: 1.0}
