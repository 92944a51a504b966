// kdhd_drake_native._laws: the compiled law behind nanobind. One call per sample (Law.step), into
// buffers the caller owns (Drake's own state vectors): raw nb::ndarray, no conversion.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "laws.hpp"
#include "parallel.hpp"
#include "serial.hpp"

namespace nb = nanobind;
using namespace kdhd;

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

namespace {

VectorXd vec(const In& a) { return Map<const VectorXd>(a.data(), static_cast<Eigen::Index>(a.shape(0))); }

MatrixXd mat(const In2& a) {
  return Map<const RowMatrixXd>(a.data(), static_cast<Eigen::Index>(a.shape(0)), static_cast<Eigen::Index>(a.shape(1)));
}

void need(const char* what, size_t got, size_t want) {
  if (got != want)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(got) + " entries, expected " + std::to_string(want));
}

pinocchio::SE3 se3(const In2& X) {
  if (X.shape(0) != 4 || X.shape(1) != 4) throw std::invalid_argument("a pose: a 4 x 4 homogeneous matrix");
  const Eigen::Matrix4d T = mat(X);
  return pinocchio::SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

// The law of core.control.ImpedanceControlLaw.step for one sample. Returns the orientation error's
// angle (rad; 0 without an orientation), or NaN when the measured q gives no pose (a workspace
// error, which the Python law then names).
double step(Law& L, const In& state_in, bool started, const In& q, const In& x_d, const In& q_dot, const In& x_d_dot,
            Out state_out, Out diag, Out tau_out) {
  Kinematics& kin = *L.kin;
  const int ne = L.task.num_e, nx = L.task.num_x, nq = kin.num_q, nf = L.filter->state_size();
  need("state", state_in.shape(0), nf + ne);
  need("state_out", state_out.shape(0), nf + ne);
  need("q", q.shape(0), nq);
  need("x_d", x_d.shape(0), nx);
  need("diagnostics", diag.shape(0), 2 * nx + 3 * ne + 2 * nq);
  need("tau", tau_out.shape(0), nq);
  double* d = diag.data();
  double *xd_s = d, *x = d + nx, *e = d + 2 * nx, *e_dot = e + ne, *e_frac = e_dot + ne, *q_used = e_frac + ne,
         *tau = q_used + nq;
  std::copy(x_d.data(), x_d.data() + nx, xd_s);
  std::copy(q.data(), q.data() + nq, q_used);
  if (!kin.forward(q.data(), x)) return std::numeric_limits<double>::quiet_NaN();
  L.task.error(x_d.data(), x, e);
  double* f_out = state_out.data();
  if (started) {
    const double* e_previous = state_in.data() + nf;
    L.filter->step(state_in.data(), e, f_out, e_frac);
    for (int i = 0; i < ne; ++i) e_dot[i] = (e[i] - e_previous[i]) / L.Ts;
  } else {
    std::vector<double> f0(nf);
    L.filter->initial_state(e, f0.data());
    L.filter->step(f0.data(), e, f_out, e_frac);
    for (int i = 0; i < ne; ++i) e_dot[i] = 0.0;
  }
  std::copy(e, e + ne, f_out + nf);
  kin.jacobian(q.data(), x, L.J);
  if (L.measured_velocity) {  // x_d_dot - the twist from q_dot
    need("q_dot", q_dot.shape(0), nq);
    need("x_d_dot", x_d_dot.shape(0), ne);
    Map<const VectorXd> qd(q_dot.data(), nq);
    if (kin.parallel)
      L.twist = L.J.partialPivLu().solve(qd);
    else
      L.twist = L.J * qd;
    for (int i = 0; i < ne; ++i) e_dot[i] = x_d_dot.data()[i] - L.twist(i);
  }
  Map<VectorXd> ev(e, ne), edv(e_dot, ne), efv(e_frac, ne);
  L.wrench = L.K_eff * ev + L.D * edv;  // impedance_wrench: eqs. 6, 10, 24
  if (L.use_hd) L.wrench += L.HD * efv;
  if (!kin.gravity_effort(q.data(), x, L.tau_g.data())) return std::numeric_limits<double>::quiet_NaN();
  Map<VectorXd> tv(tau, nq);
  if (kin.parallel)
    tv = L.J.transpose().partialPivLu().solve(L.wrench) + L.tau_g;  // parallel_joint_effort: eqs. 6, 10, 24
  else
    tv = L.J.transpose() * L.wrench + L.tau_g;  // serial_joint_effort: eqs. 13, 14
  if (kin.needs_joint_velocity) {
    need("q_dot", q_dot.shape(0), nq);
    kin.add_nullspace(q.data(), L.J, q_dot.data(), tau);
  }
  std::copy(tau, tau + nq, tau_out.data());
  if (L.task.kind != Task::pose) return 0.0;
  const double a = Map<Vec3>(e).norm();
  return L.task.orientation == 1 ? 2.0 * std::asin(std::min(a, 1.0)) : a;
}

void resize(Law& L) {
  const int ne = L.task.num_e, nq = L.kin->num_q;
  L.J.setZero(L.kin->parallel ? nq : ne, L.kin->parallel ? ne : nq);
  L.wrench.setZero(ne);
  L.tau_g.setZero(nq);
  L.twist.setZero(ne);
}

}  // namespace

NB_MODULE(_laws, m) {
  m.doc() = "The impedance laws of kdhd_drake compiled (C++17, Eigen, Pinocchio): one call per sample.";
  // Laws held by Drake systems until the interpreter exits are not leaks.
  nb::set_leak_warnings(false);

  nb::class_<Law>(m, "Law")
      .def("__init__", [](Law* L, int task, int size, int orientation) {
        new (L) Law();
        L->task = TaskSpace(task, size, orientation);
      }, nb::arg("task"), nb::arg("size"), nb::arg("orientation"))
      .def_prop_ro("num_e", [](const Law& L) { return L.task.num_e; })
      .def_prop_ro("num_x", [](const Law& L) { return L.task.num_x; })
      .def_prop_ro("state_size", [](const Law& L) { return L.filter->state_size() + L.task.num_e; })
      .def("set_gl", [](Law& L, const In& w, double ts_alpha, bool zeros, bool ring) {
        std::unique_ptr<TruncatedGL> f = ring ? std::make_unique<LongMemoryGL>() : std::make_unique<TruncatedGL>();
        f->w = vec(w), f->ts_alpha = ts_alpha, f->zeros = zeros, f->dim = L.task.num_e;
        L.filter = std::move(f);
      }, nb::arg("weights"), nb::arg("ts_alpha"), nb::arg("zeros"), nb::arg("ring"))
      .def("set_iir", [](Law& L, const In2& A, const In& B, const In& C, double D, const In& x_unit) {
        auto f = std::make_unique<IIRFilter>();
        f->A = mat(A), f->B = vec(B), f->C = vec(C), f->D = D, f->x_unit = vec(x_unit), f->dim = L.task.num_e;
        L.filter = std::move(f);
      })
      .def("set_gains", [](Law& L, const In2& K_eff, const In2& D, const In2& HD, bool use_hd, double Ts, bool measured_velocity) {
        L.K_eff = mat(K_eff), L.D = mat(D), L.HD = mat(HD), L.use_hd = use_hd, L.Ts = Ts, L.measured_velocity = measured_velocity;
      })
      .def("set_puu3", [](Law& L, double l, double rho, const In2& F, const In& rho_u0, const In2& rho_u, const In2& u,
                          double m_platform, double m_leg, double m_slider, double s_min, const In& g_W) {
        auto k = std::make_unique<Puu3>();
        k->l = l, k->rho = rho, k->m_platform = m_platform, k->m_leg = m_leg, k->m_slider = m_slider, k->s_min = s_min;
        for (int i = 0; i < 4; ++i) k->F[i] = F.data()[i];
        k->rho_u0[0] = rho_u0.data()[0], k->rho_u0[1] = rho_u0.data()[1];
        for (int i = 0; i < 3; ++i) {
          k->rho_u[i][0] = rho_u.data()[2 * i], k->rho_u[i][1] = rho_u.data()[2 * i + 1];
          for (int j = 0; j < 3; ++j) k->u[i][j] = u.data()[3 * i + j];
        }
        k->g_W = Map<const Vec3>(g_W.data());
        k->gravity = k->g_W.cwiseAbs().maxCoeff() != 0.0;
        L.kin = std::move(k);
        resize(L);
      })
      .def("set_stewart", [](Law& L, const In2& A, const In2& b, double m_platform, double m_cylinder, double m_rod,
                             double cylinder_length, double rod_length, bool gravity, const In& home) {
        auto k = std::make_unique<Stewart>();
        k->A = mat(A), k->b = mat(b), k->m_platform = m_platform, k->m_cylinder = m_cylinder, k->m_rod = m_rod;
        k->cylinder_length = cylinder_length, k->rod_length = rod_length, k->gravity = gravity;
        k->last = Map<const Eigen::Matrix<double, 7, 1>>(home.data());
        L.kin = std::move(k);
        resize(L);
      })
      .def("stewart_start", [](Law& L, const In& pose) {  // where the forward kinematics starts (StewartKinematics.reset)
        auto* k = dynamic_cast<Stewart*>(L.kin.get());
        if (k == nullptr) throw std::invalid_argument("not a Stewart platform's law");
        k->last = Map<const Eigen::Matrix<double, 7, 1>>(pose.data());
      })
      .def("stewart_last", [](Law& L) {
        auto* k = dynamic_cast<Stewart*>(L.kin.get());
        if (k == nullptr) throw std::invalid_argument("not a Stewart platform's law");
        std::vector<double> v(k->last.data(), k->last.data() + 7);
        return nb::make_tuple(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
      })
      // The serial arm: joints in the order of q (parent: the index of the parent joint, 0 the
      // world; kind 0 revolute, 1 prismatic; X_parent_joint: the joint frame in its parent joint's
      // frame at q = 0), then bodies on joints (inertia about the body's origin, in its frame).
      .def("set_serial", [](Law& L, bool gravity, int nullspace, const In& K_n, const In& D_n, double damping_eps,
                            double damping_max) {
        auto k = std::make_unique<SerialArm>();
        k->task = L.task, k->gravity = gravity, k->nullspace = nullspace;
        k->K_n = vec(K_n), k->D_n = vec(D_n), k->damping.eps = damping_eps, k->damping.max = damping_max;
        k->model.gravity.linear(Vec3(0, 0, -9.81));
        L.kin = std::move(k);
      })
      .def("add_joint", [](Law& L, int parent, int kind, const In& axis, const In2& X_parent_joint, const std::string& name,
                           double armature) {
        auto& m = dynamic_cast<SerialArm&>(*L.kin).model;
        const Vec3 a = Map<const Vec3>(axis.data());
        pinocchio::JointIndex j;
        if (kind == 0)
          j = m.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(a), se3(X_parent_joint), name);
        else
          j = m.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(a), se3(X_parent_joint), name);
        m.armature[m.idx_vs[j]] = armature;
        return static_cast<int>(j);
      })
      .def("add_body", [](Law& L, int joint, double mass, const In& com, const In2& I_com, const In2& X_joint_body) {
        auto& m = dynamic_cast<SerialArm&>(*L.kin).model;
        m.appendBodyToJoint(joint, pinocchio::Inertia(mass, Map<const Vec3>(com.data()), Mat3(mat(I_com))), se3(X_joint_body));
      })
      .def("add_frame", [](Law& L, int joint, const In2& X_joint_frame, const std::string& name) {
        auto& arm = dynamic_cast<SerialArm&>(*L.kin);
        arm.frame = arm.model.addFrame(pinocchio::Frame(name, joint, 0, se3(X_joint_frame), pinocchio::OP_FRAME));
        arm.finalize();
        resize(L);
      })
      .def("set_posture", [](Law& L, const In& q_n) {
        auto& arm = dynamic_cast<SerialArm&>(*L.kin);
        arm.q_n = vec(q_n), arm.has_posture = q_n.shape(0) > 0;
      })
      .def("mass_matrix", [](Law& L, const In& q) {  // M(q), for the tests against Drake's
        auto& arm = dynamic_cast<SerialArm&>(*L.kin);
        pinocchio::crba(arm.model, *arm.data, vec(q), pinocchio::Convention::WORLD);
        MatrixXd M = arm.data->M;
        M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
        arm.fresh = false;
        std::vector<double> flat(M.data(), M.data() + M.size());
        return flat;
      })
      .def("step", &step, nb::arg("state"), nb::arg("started"), nb::arg("q"), nb::arg("x_d"), nb::arg("q_dot"),
           nb::arg("x_d_dot"), nb::arg("state_out"), nb::arg("diagnostics"), nb::arg("tau"));
}
