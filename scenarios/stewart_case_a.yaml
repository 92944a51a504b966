# Case study A of the paper in six coordinates, on the Gough–Stewart platform (6-UPS, robot: !Stewart):
# the four-phase trapezoid applied to a pose displacement, 30 mm along x, y, z and 5 degrees in roll,
# pitch and yaw, out in t_ramp, held t_stop, back, held. Gains per axis from Table 2 (the comparison),
# with the platform's 3 kg for the translations and its inertia per rotational axis.
#   kdhd-drake run scenarios/stewart_case_a.yaml --out /tmp/kdhd/stewart_a
name: stewart_case_a_I_KDHD_ramp0.5
robot: !Stewart {}                    # the reference design (its keys: the Stewart variant's)
gravity: false                      # as in the paper's case studies
plant_config:
  time_step: 0.001
controller:
  law: KDHD
  k_P: [1.0e3, 1.0e3, 1.0e3]          # N/m, as the paper's k
  mass: 3.0                           # kg: the platform (eqs. 17, 21, 22)
  k_R: [4.0, 4.0, 8.0]                # N m/rad: the translations' natural frequency on the platform's inertia
  inertia_R: [0.01083, 0.01083, 0.0216]   # kg m^2: the disc, about x, y, z
  comparison: I
  Ts: 0.005
  n: 10
trajectory:
  kind: trapezoid
  start_W: [0.0, 0.0, 0.30]           # m: home
  displacement_W: [0.03, 0.03, 0.03]
  start_rpy_deg: [0.0, 0.0, 0.0]
  displacement_rpy_deg: [5.0, 5.0, 5.0]
  t_ramp: 0.5
  t_stop: 3.0
