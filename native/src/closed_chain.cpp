// A closed chain's controller-side model through Pinocchio (header-only use): the transcription of
// robots.closed_chain.ClosedChainKinematics, whose tree the Python side describes joint by joint
// from the same Drake plant. Its own coordinates are Pinocchio's (a free body's velocity in its
// local frame, not Drake's [w; v] in W): J_E S and S^T g, the only things the law takes, are the
// same in any coordinates of the tree.

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "closed_chain.hpp"
#include "pinocchio_tree.hpp"

namespace kdhd {
namespace {

struct Closure {
  int kind = 0;  // 0 ball (3 rows), 1 distance (1 row)
  pinocchio::FrameIndex a = 0, b = 0;
  double length = 0.0;
};

struct ClosedChain : PinocchioTree {
  double tol = 1e-12;
  int max_iter = 50;
  std::vector<Closure> closures;
  std::vector<int> qa, va, vp;  // the actuated positions' and velocities' indices, the passive velocities'
  std::vector<int> free_q;  // the first position of each free joint (its quaternion at +3, Pinocchio's x, y, z, w)
  VectorXd lower, upper, q_last, qa_at;
  bool solved = false;
  int rows = 0;
  // work
  VectorXd c, dv;
  MatrixXd C, S, JE;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6;

  ClosedChain() { parallel = true, gravity = false; }

  void kinematics(const VectorXd& q) {
    pinocchio::computeJointJacobians(model, *data, q);  // (and the forward kinematics)
    pinocchio::updateFramePlacements(model, *data);
  }

  Vec3 point(pinocchio::FrameIndex f) const { return data->oMf[f].translation(); }

  // The rows of a point's translational velocity Jacobian, W frame (LOCAL_WORLD_ALIGNED: [J_v; J_w]).
  Eigen::Matrix<double, 3, Eigen::Dynamic> point_jacobian(pinocchio::FrameIndex f) {
    J6.setZero();
    pinocchio::getFrameJacobian(model, *data, f, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    return J6.topRows<3>();
  }

  // ClosedChainKinematics.closure: (c, C) at the data's positions.
  void closure() {
    int r = 0;
    for (const Closure& k : closures) {
      const Vec3 d = point(k.a) - point(k.b);
      const Eigen::Matrix<double, 3, Eigen::Dynamic> J = point_jacobian(k.a) - point_jacobian(k.b);
      if (k.kind == 0) {
        c.segment<3>(r) = d, C.middleRows<3>(r) = J;
        r += 3;
      } else {
        const double n = d.norm();
        c(r) = n - k.length, C.row(r) = d.transpose() * J / n;
        r += 1;
      }
    }
  }

  // The columns idx of C.
  MatrixXd columns(const std::vector<int>& idx) const {
    MatrixXd out(C.rows(), static_cast<Eigen::Index>(idx.size()));
    for (size_t j = 0; j < idx.size(); ++j) out.col(static_cast<Eigen::Index>(j)) = C.col(idx[j]);
    return out;
  }

  // The least-squares (minimum-norm) solution of A X = B (NumPy's lstsq with rcond 1e-10).
  static MatrixXd least_squares(const MatrixXd& A, const MatrixXd& B) {
    Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(A);
    cod.setThreshold(1e-10);
    return cod.solve(B);
  }

  // ClosedChainKinematics.positions: Newton on the passive positions from the last solution
  // (least-squares steps, the actuated positions held, the others within their limits).
  bool solve(const double* q_a) {
    Map<const VectorXd> a(q_a, static_cast<Eigen::Index>(qa.size()));
    if (solved && qa_at == a) return true;
    VectorXd q = q_last;
    for (size_t i = 0; i < qa.size(); ++i) q(qa[i]) = a(i);
    within_limits(q);
    bool polished = false;
    for (int it = 0; it <= max_iter; ++it) {
      kinematics(q);
      closure();
      if (polished) break;
      polished = c.cwiseAbs().maxCoeff() < tol;  // (then one more step: to round-off, as the Python specification)
      if (it == max_iter) {
        if (c.cwiseAbs().maxCoeff() < 1e3 * tol) break;
        solved = false;
        return false;
      }
      const VectorXd dvp = -least_squares(columns(vp), c);
      dv.setZero();
      for (size_t j = 0; j < vp.size(); ++j) dv(vp[j]) = dvp(static_cast<Eigen::Index>(j));
      q = pinocchio::integrate(model, q, dv);
      for (size_t i = 0; i < qa.size(); ++i) q(qa[i]) = a(i);
      within_limits(q);
    }
    // S = [I; -C_p^+ C_a] at the solution
    S.setZero();
    for (size_t j = 0; j < va.size(); ++j) S(va[j], static_cast<Eigen::Index>(j)) = 1.0;
    if (rows > 0) {
      const MatrixXd Sp = -least_squares(columns(vp), columns(va));
      for (size_t j = 0; j < vp.size(); ++j) S.row(vp[j]) = Sp.row(static_cast<Eigen::Index>(j));
    }
    // J_E in W: the point's translational rows, or for a pose [J_w; J_v] (Pinocchio's is [J_v; J_w])
    J6.setZero();
    pinocchio::getFrameJacobian(model, *data, frame, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    if (task.kind == Task::pose)
      JE << J6.bottomRows<3>(), J6.topRows<3>();
    else
      JE = J6.topRows(task.num_e);
    q_last = q, qa_at = a, solved = true;
    return true;
  }

  // q within the joints' limits (a free joint's quaternion normalized): ClosedChainKinematics._within_limits.
  void within_limits(VectorXd& q) const {
    for (Eigen::Index i = 0; i < q.size(); ++i) q(i) = std::min(std::max(q(i), lower(i)), upper(i));
    for (int s : free_q) q.segment<4>(s + 3).normalize();
  }

  bool forward(const double* q, double* x) override {
    for (int i = 0; i < num_q; ++i)
      if (!std::isfinite(q[i])) return false;
    if (!solve(q)) return false;
    const auto& X = data->oMf[frame];
    if (task.kind == Task::pose) {
      Map<Vec4> quat(x);
      quat = matrix_to_quat(X.rotation());
      for (int i = 0; i < 3; ++i) x[4 + i] = X.translation()(i);
    } else {
      for (int i = 0; i < task.num_x; ++i) x[i] = X.translation()(i);
    }
    return true;
  }

  // J_p = (J_E S)^-1 (eq. 7)
  void jacobian(const double* q, const double*, MatrixXd& J) override {
    solve(q);
    J = (JE * S).inverse();
  }

  // ClosedChainRobot.controller_health: J_p's condition number (J_E S's) at or above limits(0) is a fault.
  Fault health(const double*, const double*, const MatrixXd& J, const VectorXd& limits) override {
    const Eigen::JacobiSVD<MatrixXd> svd(J);
    const VectorXd& s = svd.singularValues();
    const double cond = s(0) / s(s.size() - 1);
    if (!(cond < limits(0))) return Fault{SINGULAR, -1, cond};
    return {};
  }

  // tau_g = -S^T g(q): Pinocchio's generalized gravity is the effort that balances it (the negative of Drake's force of gravity)
  bool gravity_effort(const double* q, const double*, double* tau_g) override {
    Map<VectorXd> out(tau_g, num_q);
    if (!gravity) {
      out.setZero();
      return true;
    }
    if (!solve(q)) return false;
    out = S.transpose() * pinocchio::computeGeneralizedGravity(model, *data, q_last);
    kinematics(q_last);  // (computeGeneralizedGravity moved data's placements: they are the solution's again)
    return true;
  }
};

ClosedChain& chain_of(Kinematics& k) {
  auto* chain = dynamic_cast<ClosedChain*>(&k);
  if (chain == nullptr) throw std::invalid_argument("not a closed chain's law");
  return *chain;
}

}  // namespace

std::unique_ptr<Kinematics> make_closed_chain(const TaskSpace& task, bool gravity, double tol, int max_iter) {
  auto k = std::make_unique<ClosedChain>();
  k->task = task, k->gravity = gravity, k->tol = tol, k->max_iter = max_iter;
  k->model.gravity.linear(Vec3(0.0, 0.0, -9.81));
  return k;
}

std::pair<int, int> chain_add_joint(Kinematics& k, int parent, int kind, const Vec3& axis, const Eigen::Matrix4d& X_parent_joint,
                                    double lower, double upper) {
  auto& m = chain_of(k).model;
  pinocchio::JointIndex j;
  if (kind == 0)
    j = m.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), se3(X_parent_joint), "j" + std::to_string(m.njoints));
  else if (kind == 1)
    j = m.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(axis), se3(X_parent_joint), "j" + std::to_string(m.njoints));
  else
    j = m.addJoint(parent, pinocchio::JointModelFreeFlyer(), se3(X_parent_joint), "j" + std::to_string(m.njoints));
  const int iq = m.idx_qs[j];
  if (kind == 2) {
    chain_of(k).free_q.push_back(iq);
  } else {
    m.lowerPositionLimit[iq] = lower, m.upperPositionLimit[iq] = upper;
  }
  return {static_cast<int>(j), iq};
}

void chain_add_body(Kinematics& k, int joint, double mass, const Vec3& com, const Mat3& I_com, const Eigen::Matrix4d& X_joint_body) {
  chain_of(k).model.appendBodyToJoint(joint, pinocchio::Inertia(mass, com, I_com), se3(X_joint_body));
}

void chain_add_closure(Kinematics& k, int kind, int joint_a, const Vec3& p_a, int joint_b, const Vec3& p_b, double length) {
  auto& chain = chain_of(k);
  auto& m = chain.model;
  Closure c;
  c.kind = kind, c.length = length;
  const std::string n = "closure" + std::to_string(chain.closures.size());
  c.a = m.addFrame(pinocchio::Frame(n + "a", joint_a, 0, pinocchio::SE3(Mat3::Identity(), p_a), pinocchio::OP_FRAME));
  c.b = m.addFrame(pinocchio::Frame(n + "b", joint_b, 0, pinocchio::SE3(Mat3::Identity(), p_b), pinocchio::OP_FRAME));
  chain.closures.push_back(c);
  chain.rows += kind == 0 ? 3 : 1;
}

void chain_finalize(Kinematics& k, int joint, const Eigen::Matrix4d& X_joint_frame, const std::vector<int>& actuated,
                    const VectorXd& q_zero) {
  auto& chain = chain_of(k);
  auto& m = chain.model;
  chain.frame = m.addFrame(pinocchio::Frame("end_effector", joint, 0, se3(X_joint_frame), pinocchio::OP_FRAME));
  chain.data = std::make_unique<pinocchio::Data>(m);
  if (q_zero.size() != m.nq) throw std::invalid_argument("the zero configuration: " + std::to_string(m.nq) + " positions expected");
  chain.num_q = static_cast<int>(actuated.size());
  chain.qa = actuated;
  std::vector<bool> is_actuated(m.nv, false);
  for (int iq : actuated) {
    int jv = -1;
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(m.njoints); ++j)
      if (m.idx_qs[j] == iq && m.nqs[j] == 1) jv = m.idx_vs[j];
    if (jv < 0) throw std::invalid_argument("an actuated joint must be revolute or prismatic");
    chain.va.push_back(jv), is_actuated[jv] = true;
  }
  for (int i = 0; i < m.nv; ++i)
    if (!is_actuated[i]) chain.vp.push_back(i);
  chain.lower = m.lowerPositionLimit, chain.upper = m.upperPositionLimit;
  for (int s : chain.free_q)
    for (int i = 0; i < 7; ++i) chain.lower(s + i) = -std::numeric_limits<double>::infinity(), chain.upper(s + i) = std::numeric_limits<double>::infinity();
  chain.q_last = q_zero;
  chain.c.setZero(chain.rows), chain.C.setZero(chain.rows, m.nv), chain.dv.setZero(m.nv), chain.S.setZero(m.nv, chain.num_q);
  chain.J6.setZero(6, m.nv), chain.JE.setZero(chain.task.kind == Task::pose ? 6 : chain.task.num_e, m.nv);
  chain.solved = false;
}

}  // namespace kdhd
