// The parallel robots' controller-side models in closed form: the 3-PUU (core.puu3_kinematics) and
// the Gough-Stewart platform (core.stewart_kinematics), transcribed function by function.
#pragma once

#include "laws.hpp"

namespace kdhd {

// Puu3Kinematics: x = the platform origin (W frame), q = the three slider positions.
struct Puu3 : Kinematics {
  double l = 0.5, rho = 0.0;
  double F[4] = {0, 0, 0, 0};         // fk_matrix, row-major 2 x 2
  double rho_u0[2] = {0, 0};          // rho u_1, horizontal
  double rho_u[3][2] = {};            // rho u_i, horizontal (rows)
  double u[3][3] = {};                // u_i (rows)
  double m_platform = 5, m_leg = 1, m_slider = 1.5, s_min = 0.0;
  Vec3 g_W = Vec3::Zero();
  bool gravity = false;

  Puu3() { parallel = true; num_q = 3; }

  // forward_kinematics: the intersection of three spheres, the lower root.
  bool forward(const double* q, double* x) override {
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(q[i])) return false;
    const double q0 = q[0], q1 = q[1], q2 = q[2];
    const double q0_sq = q0 * q0;
    const double b0 = q1 * q1 - q0_sq, b1 = q2 * q2 - q0_sq;
    const double p0[2] = {F[0] * b0 + F[1] * b1, F[2] * b0 + F[3] * b1};
    const double c0 = -2.0 * (q1 - q0), c1 = -2.0 * (q2 - q0);
    const double p1[2] = {F[0] * c0 + F[1] * c1, F[2] * c0 + F[3] * c1};
    const double w0 = p0[0] - rho_u0[0], w1 = p0[1] - rho_u0[1];
    const double qa = (p1[0] * p1[0] + p1[1] * p1[1]) + 1.0;
    const double qb = 2.0 * ((w0 * p1[0] + w1 * p1[1]) - q0);
    const double qc = (w0 * w0 + w1 * w1) + q0_sq - l * l;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0) return false;
    const double z = (-qb - std::sqrt(disc)) / (2.0 * qa);
    x[0] = p0[0] + p1[0] * z, x[1] = p0[1] + p1[1] * z, x[2] = z;
    return true;
  }

  // jacobian_at: J_p at a consistent pair (q, x), s_i = q_i - z.
  void jacobian(const double* q, const double* x, MatrixXd& J) override {
    for (int i = 0; i < 3; ++i) {
      const double s = q[i] - x[2];
      J(i, 0) = (rho_u[i][0] - x[0]) / s, J(i, 1) = (rho_u[i][1] - x[1]) / s, J(i, 2) = 1.0;
    }
  }

  // gravity_effort: tau_g = J_p^-T [-(m_p + 3 m_l/2) g - (g.e)(m_s + m_l/2) J_p^T 1], with J_p
  // from the square roots (jacobian(x)); false outside the workspace (leg_heights' check).
  bool gravity_effort(const double*, const double* x, double* tau_g) override {
    if (!gravity) {
      for (int i = 0; i < 3; ++i) tau_g[i] = 0.0;
      return true;
    }
    Mat3 Jx;
    for (int i = 0; i < 3; ++i) {
      const double h0 = x[0] - rho * u[i][0], h1 = x[1] - rho * u[i][1];
      const double s2 = l * l - (h0 * h0 + h1 * h1);
      if (s2 < s_min * s_min) return false;
      const double s = std::sqrt(std::max(s2, 0.0));
      Jx(i, 0) = -h0 / s, Jx(i, 1) = -h1 / s, Jx(i, 2) = 1.0;
    }
    const Vec3 grad = -(m_platform + 1.5 * m_leg) * g_W - g_W(2) * (m_slider + 0.5 * m_leg) * (Jx.transpose() * Vec3::Ones());
    Map<Vec3> out(tau_g);
    out = Jx.transpose().partialPivLu().solve(grad);
    return true;
  }
};

// StewartKinematics: x = the platform pose, q = the six leg lengths; the forward kinematics by
// Newton's method from the previous sample's pose.
struct Stewart : Kinematics {
  Eigen::Matrix<double, 6, 3> A, b;  // base joints A_i (W), platform joints b_i (platform frame)
  double m_platform = 3, m_cylinder = 0.8, m_rod = 0.4, cylinder_length = 0.2, rod_length = 0.2;
  double G = 9.81, tol = 1e-13, eps = 1e-6;
  int max_iter = 30;
  bool gravity = false;
  Eigen::Matrix<double, 7, 1> last;

  Stewart() { parallel = true; num_q = 6; }

  // leg_vectors: L_i = p + R b_i - A_i (rows).
  Eigen::Matrix<double, 6, 3> legs(const double* pose) const {
    const Mat3 R = quat_to_matrix(pose);
    const Eigen::RowVector3d p(pose[4], pose[5], pose[6]);
    Eigen::Matrix<double, 6, 3> L = b * R.transpose();
    L.rowwise() += p;
    return L - A;
  }

  // jacobian (of the pose): row i = [(R b_i x n_i)^T, n_i^T].
  Eigen::Matrix<double, 6, 6> jacobian_of(const double* pose) const {
    const Mat3 R = quat_to_matrix(pose);
    const Eigen::Matrix<double, 6, 3> L = legs(pose);
    const Eigen::Matrix<double, 6, 3> Rb = b * R.transpose();
    Eigen::Matrix<double, 6, 6> J;
    for (int i = 0; i < 6; ++i) {
      const Vec3 n = L.row(i).transpose() / L.row(i).norm();
      J.block<1, 3>(i, 0) = Rb.row(i).transpose().cross(n).transpose();
      J.block<1, 3>(i, 3) = n.transpose();
    }
    return J;
  }

  // displace: R -> exp(dtheta) R, p -> p + dp.
  static Eigen::Matrix<double, 7, 1> displace(const double* pose, const Eigen::Matrix<double, 6, 1>& xi) {
    const Mat3 R = quat_to_matrix(pose);
    Eigen::Matrix<double, 7, 1> out;
    out.head<4>() = matrix_to_quat(axis_angle_to_matrix(xi.head<3>()) * R);
    for (int i = 0; i < 3; ++i) out(4 + i) = pose[4 + i] + xi(3 + i);
    return out;
  }

  // forward_kinematics from the previous pose.
  bool forward(const double* q, double* x) override {
    Eigen::Matrix<double, 7, 1> pose = last;
    for (int it = 0; it < max_iter; ++it) {
      const Eigen::Matrix<double, 6, 3> L = legs(pose.data());
      Eigen::Matrix<double, 6, 1> r;
      for (int i = 0; i < 6; ++i) r(i) = L.row(i).norm() - q[i];
      if (r.cwiseAbs().maxCoeff() < tol) {
        last = pose;
        Map<Eigen::Matrix<double, 7, 1>> out(x);
        out = pose;
        return true;
      }
      const Eigen::Matrix<double, 6, 6> J = jacobian_of(pose.data());
      Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(J);
      const auto s = svd.singularValues();
      if (!(s(0) / s(5) <= 1e10)) break;
      pose = displace(pose.data(), J.partialPivLu().solve(-r));
    }
    return false;
  }

  void jacobian(const double*, const double* x, MatrixXd& J) override { J = jacobian_of(x); }

  // core.stewart_kinematics.pose_fault at the pose x: each leg's length within its stroke, then
  // its lean within its cone (limits: stroke_min, stroke_max, cone_limit_deg, max_condition), then
  // cond(J_p) at most max_condition.
  Fault health(const double*, const double* x, const MatrixXd& J, const VectorXd& limits) override {
    const Eigen::Matrix<double, 6, 3> L = legs(x);
    for (int i = 0; i < 6; ++i) {
      const double q = L.row(i).norm();
      if (!(limits(0) <= q && q <= limits(1))) return Fault{LEG_STROKE, i, q};
      const double cone = std::acos(std::max(-1.0, std::min(1.0, L(i, 2) / q))) * (180.0 / M_PI);  // (math.degrees)
      if (cone > limits(2)) return Fault{LEG_CONE, i, cone};
    }
    Eigen::JacobiSVD<MatrixXd> svd(J);
    const auto s = svd.singularValues();
    const double c = s(0) / s(s.size() - 1);
    if (c > limits(3)) return Fault{NEAR_SINGULAR, -1, c};
    return {};
  }

  // potential: V = g sum m z of the platform, the cylinders and the rods.
  double potential(const double* pose) const {
    const Mat3 R = quat_to_matrix(pose);
    Eigen::Matrix<double, 6, 3> B = b * R.transpose();
    B.rowwise() += Eigen::RowVector3d(pose[4], pose[5], pose[6]);
    const Eigen::Matrix<double, 6, 3> L = B - A;
    double z_cyl = 0.0, z_rod = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double nz = L(i, 2) / L.row(i).norm();
      z_cyl += A(i, 2) + 0.5 * cylinder_length * nz;
      z_rod += B(i, 2) - 0.5 * rod_length * nz;
    }
    return G * (m_platform * pose[6] + m_cylinder * z_cyl + m_rod * z_rod);
  }

  // gravity_effort: tau_g = J_p^-T dV/dxi, dV/dxi by central differences.
  bool gravity_effort(const double*, const double* x, double* tau_g) override {
    if (!gravity) {
      for (int i = 0; i < 6; ++i) tau_g[i] = 0.0;
      return true;
    }
    Eigen::Matrix<double, 6, 1> grad;
    for (int d = 0; d < 6; ++d) {
      Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
      xi(d) = eps;
      const auto plus = displace(x, xi), minus = displace(x, -xi);
      grad(d) = (potential(plus.data()) - potential(minus.data())) / (2 * eps);
    }
    Map<Eigen::Matrix<double, 6, 1>> out(tau_g);
    out = jacobian_of(x).transpose().partialPivLu().solve(grad);
    return true;
  }
};

}  // namespace kdhd
