# Case A over zeta and psi, KD against KDHD: the Pareto fronts of IAE against total effort.
#   kdhd-drake sweep examples/sweep_case_a.yaml --out out/sweep [--ray local]
base: ../scenarios/case_a.yaml
changes: {controller.comparison: ""}     # damping from zeta and psi, not from Table 2
axes:
  - {path: controller.law, values: [KD, KDHD]}
  - {path: controller.zeta, linspace: [0.3, 1.2, 7]}
  - {path: controller.psi, values: [0.0, 0.8, 1.6]}   # KD ignores psi: its three rows coincide
metrics: [iae_total_mm_s, E_tot_N2s, tau_max_overall_N, table3]
pareto: [iae_total_mm_s, E_tot_N2s]
group_by: controller.law
