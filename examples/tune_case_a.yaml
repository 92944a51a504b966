# Tune zeta and psi of KDHD on case A (comparison I's stiffness, t_ramp = 0.5 s) for the lowest
# summed IAE, with the largest motor force no higher than KD's with comparison I (33.70 N in our
# run: kdhd-drake run scenarios/case_a.yaml with controller.law KD; the paper's Table 3: 34.74 N).
#   kdhd-drake tune examples/tune_case_a.yaml --out out/tune
base: ../scenarios/case_a.yaml
changes: {controller.law: KDHD, controller.comparison: ""}
parameters:
  - {path: controller.zeta, low: 0.1, high: 1.2}
  - {path: controller.psi, low: 0.0, high: 3.0}
objective: {iae_total_mm_s: 1.0}
constraints:
  - {metric: tau_max_overall_N, max: 33.70}
trials: 48
seed: 0
