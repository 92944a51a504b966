// The compiled law's sample: core.control.ImpedanceControlLaw.step transcribed (step.hpp).
#include "step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kdhd {

double step_raw(Law& L, const double* state_in, bool started, const double* q, const double* x_d, const double* q_dot,
                const double* x_d_dot, double* f_out, double* d, double* tau_out) {
  Kinematics& kin = *L.kin;
  const int ne = L.task.num_e, nx = L.task.num_x, nq = kin.num_q, nf = L.filter->state_size();
  double *xd_s = d, *x = d + nx, *e = d + 2 * nx, *e_dot = e + ne, *e_frac = e_dot + ne, *q_used = e_frac + ne,
         *tau = q_used + nq;
  std::copy(x_d, x_d + nx, xd_s);
  std::copy(q, q + nq, q_used);
  if (!kin.forward(q, x)) return std::numeric_limits<double>::quiet_NaN();
  L.task.error(x_d, x, e);
  if (started) {
    const double* e_previous = state_in + nf;
    L.filter->step(state_in, e, f_out, e_frac);
    for (int i = 0; i < ne; ++i) e_dot[i] = (e[i] - e_previous[i]) / L.Ts;
  } else {
    L.f0.resize(nf);
    L.filter->initial_state(e, L.f0.data());
    L.filter->step(L.f0.data(), e, f_out, e_frac);
    for (int i = 0; i < ne; ++i) e_dot[i] = 0.0;
  }
  std::copy(e, e + ne, f_out + nf);
  kin.jacobian(q, x, L.J);
  if (L.measured_velocity) {  // x_d_dot - the twist from q_dot
    Map<const VectorXd> qd(q_dot, nq);
    if (kin.parallel)
      L.twist = L.J.partialPivLu().solve(qd);
    else
      L.twist = L.J * qd;
    for (int i = 0; i < ne; ++i) e_dot[i] = x_d_dot[i] - L.twist(i);
  }
  Map<VectorXd> ev(e, ne), edv(e_dot, ne), efv(e_frac, ne);
  L.wrench = L.K_eff * ev + L.D * edv;  // impedance_wrench: eqs. 6, 10, 24
  if (L.use_hd) L.wrench += L.HD * efv;
  if (!kin.gravity_effort(q, x, L.tau_g.data())) return std::numeric_limits<double>::quiet_NaN();
  Map<VectorXd> tv(tau, nq);
  if (kin.parallel)
    tv = L.J.transpose().partialPivLu().solve(L.wrench) + L.tau_g;  // parallel_joint_effort: eqs. 6, 10, 24
  else
    tv = L.J.transpose() * L.wrench + L.tau_g;  // serial_joint_effort: eqs. 13, 14
  if (kin.needs_joint_velocity) kin.add_nullspace(q, L.J, q_dot, tau);
  std::copy(tau, tau + nq, tau_out);
  if (!started) L.health_k = 0;
  if (L.health_every > 0 && L.health_k++ % L.health_every == 0) {  // (core.health.HealthCheck: the same rule)
    L.fault = kin.health(q, x, L.J, L.health_limits);  // (a q that is not finite has no pose: NaN above)
    if (L.fault.code != HEALTHY) return -1.0;
  }
  if (L.task.kind != Task::pose) return 0.0;
  const double a = Map<Vec3>(e).norm();
  return L.task.orientation == 1 ? 2.0 * std::asin(std::min(a, 1.0)) : a;
}

}  // namespace kdhd
