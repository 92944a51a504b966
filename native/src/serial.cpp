// The serial arms' controller-side model through Pinocchio (header-only use: nothing to link): the
// transcription of robots.serial.PlantKinematics, whose model the Python side describes joint by
// joint from the same Drake plant (so whatever the plant holds, the model holds). A unit of its
// own: Pinocchio's templates take most of the build, in parallel with the bindings.

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "pinocchio_tree.hpp"
#include "serial.hpp"

namespace kdhd {
namespace {

// Damping of the inverses near a singularity (robots.serial.DAMPING_EPS, DAMPING_MAX).
struct Damping {
  double eps = 0.05, max = 0.05;
  // damped_inverse: (A + lambda^2 I)^-1, lambda^2 = max^2 (1 - (s_min/eps)^2) below eps.
  MatrixXd inverse(const MatrixXd& A, double s_min) const {
    const double lam2 = s_min < eps ? max * max * (1.0 - (s_min / eps) * (s_min / eps)) : 0.0;
    return (A + lam2 * MatrixXd::Identity(A.rows(), A.cols())).inverse();
  }
};

struct SerialArm : PinocchioTree {
  int nullspace = 0;  // 0 none, 1 dynamic, 2 classic
  VectorXd K_n, D_n, q_n;
  bool has_posture = false;
  Damping damping;
  // work
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6;
  VectorXd q_last;
  bool fresh = false;

  SerialArm() { parallel = false; }

  void finalize() {
    data = std::make_unique<pinocchio::Data>(model);
    num_q = model.nv;
    J6.setZero(6, model.nv);
    needs_joint_velocity = nullspace != 0;
  }

  // Kinematics at q, once per q (PlantKinematics._at).
  void at(const double* q) {
    Map<const VectorXd> qv(q, model.nq);
    if (fresh && q_last == qv) return;
    q_last = qv;
    pinocchio::forwardKinematics(model, *data, q_last);
    pinocchio::updateFramePlacement(model, *data, frame);
    fresh = true;
  }

  // forward: the frame's position, and its yaw or its whole orientation.
  bool forward(const double* q, double* x) override {
    for (int i = 0; i < model.nq; ++i)
      if (!std::isfinite(q[i])) return false;
    at(q);
    const auto& X = data->oMf[frame];
    const Vec3 p = X.translation();
    if (task.kind == Task::translation) {
      for (int i = 0; i < task.size; ++i) x[i] = p(i);
    } else if (task.kind == Task::schoenflies) {
      x[0] = p(0), x[1] = p(1), x[2] = p(2), x[3] = std::atan2(X.rotation()(1, 0), X.rotation()(0, 0));
    } else {
      Map<Vec4> quat(x);
      quat = matrix_to_quat(X.rotation());
      x[4] = p(0), x[5] = p(1), x[6] = p(2);
    }
    return true;
  }

  // spatial_jacobian, selected: the rows [J_w; J_v] of the tool point in W (Pinocchio's
  // LOCAL_WORLD_ALIGNED frame Jacobian is [J_v; J_w]).
  void jacobian(const double* q, const double*, MatrixXd& J) override {
    at(q);
    J6.setZero();
    pinocchio::computeFrameJacobian(model, *data, q_last, frame, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    for (int r = 0; r < task.num_e; ++r) {
      const int s = task.selection[r];
      J.row(r) = J6.row(s < 3 ? s + 3 : s - 3);
    }
  }

  bool gravity_effort(const double* q, const double*, double* tau_g) override {
    if (!gravity) {
      for (int i = 0; i < model.nv; ++i) tau_g[i] = 0.0;
      return true;
    }
    Map<VectorXd> out(tau_g, model.nv);
    out = pinocchio::computeGeneralizedGravity(model, *data, Map<const VectorXd>(q, model.nq));
    return true;
  }

  // SerialRobot.health_check: a joint at its limit (limits: the lower limits + margin, then the upper
  // - margin, nq each), then J's smallest singular value below limits(2 nq).
  Fault health(const double* q, const double*, const MatrixXd& J, const VectorXd& limits) override {
    const int n = model.nv;
    for (int i = 0; i < n; ++i)
      if (q[i] <= limits(i) || q[i] >= limits(n + i)) return Fault{JOINT_LIMIT, i, q[i]};
    const double s_min = smallest_singular_value(J);
    if (s_min < limits(2 * n)) return Fault{SINGULAR, -1, s_min};
    return {};
  }

  // nullspace_projector and the term N (-K_n (q - q_n) - D_n q_dot).
  void add_nullspace(const double* q, const MatrixXd& J, const double* q_dot, double* tau) override {
    if (nullspace == 0) return;
    const int n = model.nv;
    const double s_min = smallest_singular_value(J);
    MatrixXd J_bar;
    if (nullspace == 1) {
      Map<const VectorXd> qv(q, n);
      pinocchio::crba(model, *data, qv, pinocchio::Convention::WORLD);
      data->M.triangularView<Eigen::StrictlyLower>() = data->M.transpose().triangularView<Eigen::StrictlyLower>();
      const MatrixXd M_inv = data->M.inverse();
      J_bar = M_inv * J.transpose() * damping.inverse(J * M_inv * J.transpose(), s_min);
    } else {
      J_bar = J.transpose() * damping.inverse(J * J.transpose(), s_min);
    }
    const MatrixXd N = MatrixXd::Identity(n, n) - J.transpose() * J_bar.transpose();
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = -(has_posture ? K_n(i) * (q[i] - q_n(i)) : 0.0) - D_n(i) * q_dot[i];
    Map<VectorXd> out(tau, n);
    out += N * v;
  }
};

}  // namespace

std::unique_ptr<Kinematics> make_serial_arm(const TaskSpace& task, bool gravity, int nullspace, const VectorXd& K_n,
                                            const VectorXd& D_n, double damping_eps, double damping_max) {
  auto k = std::make_unique<SerialArm>();
  k->task = task, k->gravity = gravity, k->nullspace = nullspace;
  k->K_n = K_n, k->D_n = D_n, k->damping.eps = damping_eps, k->damping.max = damping_max;
  k->model.gravity.linear(Vec3(0, 0, -9.81));
  return k;
}

static SerialArm& arm_of(Kinematics& k) {
  auto* arm = dynamic_cast<SerialArm*>(&k);
  if (arm == nullptr) throw std::invalid_argument("not a serial arm's law");
  return *arm;
}

int serial_add_joint(Kinematics& k, int parent, int kind, const Vec3& axis, const Eigen::Matrix4d& X_parent_joint,
                     const std::string& name, double armature) {
  auto& m = arm_of(k).model;
  pinocchio::JointIndex j;
  if (kind == 0)
    j = m.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), se3(X_parent_joint), name);
  else
    j = m.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(axis), se3(X_parent_joint), name);
  m.armature[m.idx_vs[j]] = armature;
  return static_cast<int>(j);
}

void serial_add_body(Kinematics& k, int joint, double mass, const Vec3& com, const Mat3& I_com, const Eigen::Matrix4d& X_joint_body) {
  arm_of(k).model.appendBodyToJoint(joint, pinocchio::Inertia(mass, com, I_com), se3(X_joint_body));
}

void serial_add_frame(Kinematics& k, int joint, const Eigen::Matrix4d& X_joint_frame, const std::string& name) {
  auto& arm = arm_of(k);
  arm.frame = arm.model.addFrame(pinocchio::Frame(name, joint, 0, se3(X_joint_frame), pinocchio::OP_FRAME));
  arm.finalize();
}

void serial_set_posture(Kinematics& k, const VectorXd& q_n) {
  auto& arm = arm_of(k);
  arm.q_n = q_n, arm.has_posture = q_n.size() > 0;
}

MatrixXd serial_mass_matrix(Kinematics& k, const VectorXd& q) {
  auto& arm = arm_of(k);
  pinocchio::crba(arm.model, *arm.data, q, pinocchio::Convention::WORLD);
  MatrixXd M = arm.data->M;
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  arm.fresh = false;
  return M;
}

}  // namespace kdhd
