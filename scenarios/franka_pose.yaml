# The Panda (models/panda.urdf) on a real Franka's terms: the controller at the FCI's 1 kHz, the
# whole pose under impedance, a smooth reference (a 2 cm trapezoid in y_W and z_W: a Franka refuses a
# step's torque), from franka-sim's start pose. Runs three ways:
#   kdhd-drake run scenarios/franka_pose.yaml --out /tmp/kdhd/franka_pose          (our Drake plant)
#   kdhd-drake franka-sim scenarios/franka_pose.yaml &                                (franka-sim, 127.0.0.1)
#   kdhd-drake franka scenarios/franka_pose.yaml --out /tmp/kdhd/franka_pose_fci     (libfranka's loop)
# On a real arm: --robot-ip <the FCI's address> --realtime enforce (docs/franka.md).
name: franka_pose_KDHD
robot: !Serial
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785]   # franka-sim's start (and a real arm's: the program starts where it is)
  nullspace: {kind: dynamic, stiffness: [10.0], damping: [1.0]}
  # The motors' reflected inertia (MuJoCo's armature), the same in franka-sim's model: of the order
  # of a Franka's (MuJoCo Menagerie's FR3: 0.1 on every joint), and enough for franka-sim's own idle
  # servo (an explicit PD of 450 and 200 N m s/rad at 1 ms) to hold the arm still.
  reflected_inertia: [0.3, 0.3, 0.3, 0.3, 0.15, 0.15, 0.15]
gravity: true                 # kdhd-drake run: compensated by the controller; on a Franka, left to the robot
plant_config:
  time_step: 0.001
driver: !LibfrankaDriver {robot_ip: 127.0.0.1, realtime: ignore}
controller:
  law: KDHD
  Ts: 0.001                   # the FCI's cycle
  k_P: [1000.0, 1000.0, 1000.0]
  k_R: [30.0, 30.0, 10.0]
  auto_mass: true             # the tuning rule's masses and inertias from the arm's task-space inertia at the start
  comparison: I
trajectory:
  kind: trapezoid
  start_W: [0.554434181292189, 0.0, 0.521405763298798]   # the tool point at q_guess
  start_rpy_deg: [180.0, 0.0, -44.97718691776962]     # (q7 = 0.785, not pi/4)
  displacement_W: [0.0, 0.02, -0.02]
  t_ramp: 1.0
  t_stop: 1.5
