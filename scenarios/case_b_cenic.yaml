# Case study B on a continuous plant integrated by Drake's error-controlled CENIC (README: "The
# plant's discretisation error"), with the same loop closures as the 1 ms SAP plant.
#   kdhd-drake run scenarios/case_b_cenic.yaml --out /tmp/kdhd/bc
name: case_b_KDHDc_cenic
controller:
  law: KDHDc
  k_P: [2.0e4, 2.0e4, 1.0e3]
  comparison: II
trajectory:
  kind: constant
  start_W: [0.0, 0.0, -0.35]
wrench:
  force_W: [100.0, 100.0, 100.0]
duration: 3.0
plant_config:
  time_step: 0.0               # continuous
simulator_config:
  integration_scheme: cenic
  accuracy: 1.0e-7             # 1e-6 to 1e-8 converge
  max_step_size: 0.005         # at most Ts
  use_error_control: true
