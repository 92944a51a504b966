// kdhd_drake_native._laws: the compiled law behind nanobind. One call per sample (Law.step), into
// buffers the caller owns (Drake's own state vectors): raw nb::ndarray, no conversion.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "bus.hpp"
#include "closed_chain.hpp"
#include "laws.hpp"
#include "parallel.hpp"
#include "serial.hpp"
#include "step.hpp"

namespace nb = nanobind;
using namespace kdhd;

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

namespace kdhd {
namespace {

VectorXd vec(const In& a) { return Map<const VectorXd>(a.data(), static_cast<Eigen::Index>(a.shape(0))); }

MatrixXd mat(const In2& a) {
  return Map<const RowMatrixXd>(a.data(), static_cast<Eigen::Index>(a.shape(0)), static_cast<Eigen::Index>(a.shape(1)));
}

void need(const char* what, size_t got, size_t want) {
  if (got != want)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(got) + " entries, expected " + std::to_string(want));
}

Eigen::Matrix4d pose(const In2& X) {
  if (X.shape(0) != 4 || X.shape(1) != 4) throw std::invalid_argument("a pose: a 4 x 4 homogeneous matrix");
  return mat(X);
}

double step(Law& L, const In& state_in, bool started, const In& q, const In& x_d, const In& q_dot, const In& x_d_dot,
            Out state_out, Out diag, Out tau_out) {
  const int ne = L.task.num_e, nx = L.task.num_x, nq = L.kin->num_q, nf = L.filter->state_size();
  need("state", state_in.shape(0), nf + ne);
  need("state_out", state_out.shape(0), nf + ne);
  need("q", q.shape(0), nq);
  need("x_d", x_d.shape(0), nx);
  need("diagnostics", diag.shape(0), 2 * nx + 3 * ne + 2 * nq);
  need("tau", tau_out.shape(0), nq);
  if (L.measured_velocity || L.kin->needs_joint_velocity) need("q_dot", q_dot.shape(0), nq);
  if (L.measured_velocity) need("x_d_dot", x_d_dot.shape(0), ne);
  return step_raw(L, state_in.data(), started, q.data(), x_d.data(), q_dot.data(), x_d_dot.data(), state_out.data(), diag.data(),
                  tau_out.data());
}

void resize(Law& L) {
  const int ne = L.task.num_e, nq = L.kin->num_q;
  L.J.setZero(L.kin->parallel ? nq : ne, L.kin->parallel ? ne : nq);
  L.wrench.setZero(ne);
  L.tau_g.setZero(nq);
  L.twist.setZero(ne);
}

}  // namespace
}  // namespace kdhd

using Out2 = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

NB_MODULE(_laws, m) {
  m.def("sample_of", &sample_of, nb::arg("utime"), nb::arg("utime0"), nb::arg("Ts"));  // (the bus's clock rule)
  nb::enum_<Task>(m, "Task").value("translation", Task::translation).value("schoenflies", Task::schoenflies).value("pose", Task::pose);
  nb::enum_<Orientation>(m, "Orientation")
      .value("rotation_vector", Orientation::rotation_vector)
      .value("quaternion", Orientation::quaternion);
  nb::enum_<Nullspace>(m, "Nullspace").value("none", Nullspace::none).value("dynamic", Nullspace::dynamic).value("classic", Nullspace::classic);
  nb::enum_<FaultCode>(m, "Fault")
      .value("healthy", HEALTHY)
      .value("joint_limit", JOINT_LIMIT)
      .value("singular", SINGULAR)
      .value("leg_stroke", LEG_STROKE)
      .value("leg_cone", LEG_CONE)
      .value("near_singular", NEAR_SINGULAR);
  m.doc() = "The impedance laws of kdhd_drake compiled (C++17, Eigen, Pinocchio): one call per sample.";
  // Laws held by Drake systems until the interpreter exits are not leaks.
  nb::set_leak_warnings(false);

  nb::class_<Law>(m, "Law")
      .def("__init__", [](Law* L, Task task, int size, Orientation orientation) {
        new (L) Law();
        L->task = TaskSpace(static_cast<int>(task), size, static_cast<int>(orientation));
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
      .def("set_serial", [](Law& L, bool gravity, Nullspace nullspace, const In& K_n, const In& D_n, double damping_eps,
                            double damping_max) {
        L.kin = make_serial_arm(L.task, gravity, static_cast<int>(nullspace), vec(K_n), vec(D_n), damping_eps, damping_max);
      })
      .def("add_joint", [](Law& L, int parent, int kind, const In& axis, const In2& X_parent_joint, const std::string& name,
                           double armature) {
        return serial_add_joint(*L.kin, parent, kind, Map<const Vec3>(axis.data()), pose(X_parent_joint), name, armature);
      })
      .def("add_body", [](Law& L, int joint, double mass, const In& com, const In2& I_com, const In2& X_joint_body) {
        serial_add_body(*L.kin, joint, mass, Map<const Vec3>(com.data()), Mat3(mat(I_com)), pose(X_joint_body));
      })
      .def("add_frame", [](Law& L, int joint, const In2& X_joint_frame, const std::string& name) {
        serial_add_frame(*L.kin, joint, pose(X_joint_frame), name);
        resize(L);
      })
      .def("set_posture", [](Law& L, const In& q_n) { serial_set_posture(*L.kin, vec(q_n)); })
      .def("mass_matrix", [](Law& L, const In& q) {  // M(q), for the tests against Drake's and Pinocchio's
        const MatrixXd M = serial_mass_matrix(*L.kin, vec(q));
        return std::vector<double>(M.data(), M.data() + M.size());
      })
      .def("smallest_singular_value", [](Law& L, const In& q) {  // of J at q (the serial arms' health check)
        need("q", q.shape(0), L.kin->num_q);
        std::vector<double> x(L.task.num_x);
        if (!L.kin->forward(q.data(), x.data())) return std::numeric_limits<double>::quiet_NaN();
        MatrixXd J = L.J;
        L.kin->jacobian(q.data(), x.data(), J);
        return smallest_singular_value(J);
      })
      // A closed chain: its tree joint by joint (robots.closed_chain.describe_closed_chain), its
      // closures, its end effector, its actuated joints and its assembled zero configuration.
      .def("set_closed_chain", [](Law& L, bool gravity, double tol, int max_iter) {
        L.kin = make_closed_chain(L.task, gravity, tol, max_iter);
      })
      .def("chain_add_joint", [](Law& L, int parent, int kind, const In& axis, const In2& X_parent_joint, double lower, double upper) {
        return chain_add_joint(*L.kin, parent, kind, Map<const Vec3>(axis.data()), pose(X_parent_joint), lower, upper);
      })
      .def("chain_add_body", [](Law& L, int joint, double mass, const In& com, const In2& I_com, const In2& X_joint_body) {
        chain_add_body(*L.kin, joint, mass, Map<const Vec3>(com.data()), Mat3(mat(I_com)), pose(X_joint_body));
      })
      .def("chain_add_closure", [](Law& L, int kind, int joint_a, const In& p_a, int joint_b, const In& p_b, double length) {
        chain_add_closure(*L.kin, kind, joint_a, Map<const Vec3>(p_a.data()), joint_b, Map<const Vec3>(p_b.data()), length);
      })
      .def("chain_finalize", [](Law& L, int joint, const In2& X_joint_frame, const std::vector<int>& actuated, const In& q_zero) {
        chain_finalize(*L.kin, joint, pose(X_joint_frame), actuated, vec(q_zero));
        resize(L);
      })
      .def("set_health", [](Law& L, int every, const In& limits) {  // the health check in the call (0: off)
        L.health_every = every, L.health_limits = vec(limits), L.health_k = 0;
      }, nb::arg("every"), nb::arg("limits"))
      .def_prop_ro("fault", [](const Law& L) {  // (code, index, value) of the last fault the call found
        return std::make_tuple(L.fault.code, L.fault.index, L.fault.value);
      })
      .def("step", &kdhd::step, nb::arg("state"), nb::arg("started"), nb::arg("q"), nb::arg("x_d"), nb::arg("q_dot"),
           nb::arg("x_d_dot"), nb::arg("state_out"), nb::arg("diagnostics"), nb::arg("tau"));

  // robots.puu3.closure_errors' arithmetic on the bodies' poses (3 x 4 each: the platform, then the
  // three legs): (largest closure error [m], platform rotation angle [rad]).
  m.def("puu3_closure", [](const In2& X_P, const In2& X_legs, const In2& p_leg, const In2& p_plat, double L) {
    need("X_P rows", X_P.shape(0), 3);
    need("X_legs rows", X_legs.shape(0), 9);
    const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> P = Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(X_P.data());
    const RowMatrixXd legs = mat(X_legs), pl = mat(p_leg), pp = mat(p_plat);  // 9 x 4, 3 x 2, 3 x 6
    double worst = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 2; ++c) {
        const Vec3 on_leg = legs.block<3, 3>(3 * i, 0) * pl.col(c) + legs.block<3, 1>(3 * i, 3);
        const Vec3 on_platform = P.block<3, 1>(0, 3) + P.block<3, 3>(0, 0) * pp.col(2 * i + c);
        const double dist = (on_leg - on_platform).norm();
        worst = std::max(worst, c == 0 ? dist : std::abs(dist - std::sqrt(2.0) * L));
      }
    const Vec3 skew = 0.5 * Vec3(P(2, 1) - P(1, 2), P(0, 2) - P(2, 0), P(1, 0) - P(0, 1));
    const double angle = std::atan2(skew.norm(), (P(0, 0) + P(1, 1) + P(2, 2) - 1.0) / 2.0);
    return nb::make_tuple(worst, angle);
  });

  nb::class_<BusAnswerer>(m, "BusAnswerer")
      .def("__init__", [](BusAnswerer* b, Law& law, size_t status_size, uint64_t status_fingerprint, size_t off_time, size_t off_q,
                          size_t off_v, nb::bytes command, size_t off_command_utime, size_t off_torque, bool wall_clock_stamp,
                          bool subtract_gravity, double Ts, const In2& reference, const In2& reference_dot, Out2 diag_log, Out2 tau_log,
                          Out2 q_log, Out answered) {
        new (b) BusAnswerer();
        const int nq = law.kin->num_q, nx = law.task.num_x, ne = law.task.num_e;
        b->law = &law;
        b->status_size = status_size, b->status_fingerprint = status_fingerprint;
        b->off_time = off_time, b->off_q = off_q, b->off_v = off_v;
        const auto* c = reinterpret_cast<const uint8_t*>(command.c_str());
        b->command.assign(c, c + command.size());
        if (off_command_utime + 8 > command.size() || off_torque + 8 * nq > command.size())
          throw std::invalid_argument("the command's offsets lie outside its template");
        b->off_command_utime = off_command_utime, b->off_torque = off_torque;
        b->wall_clock_stamp = wall_clock_stamp, b->subtract_gravity = subtract_gravity, b->Ts = Ts;
        b->n = static_cast<long>(reference.shape(0));
        if (static_cast<int>(reference.shape(1)) != nx) throw std::invalid_argument("reference: one pose per row");
        b->reference = mat(reference);
        if (reference_dot.shape(0) > 0) b->reference_dot = mat(reference_dot);
        b->diag_size = 2 * nx + 3 * ne + 2 * nq;
        need("diag_log rows", diag_log.shape(0), b->n);
        need("diag_log columns", diag_log.shape(1), b->diag_size);
        need("tau_log columns", tau_log.shape(1), nq);
        need("q_log columns", q_log.shape(1), nq);
        need("tau_log rows", tau_log.shape(0), b->n);
        need("q_log rows", q_log.shape(0), b->n);
        need("answered", answered.shape(0), b->n);
        b->diag_log = diag_log.data(), b->tau_log = tau_log.data(), b->q_log = q_log.data(), b->answered = answered.data();
        const int ns = law.filter->state_size() + ne;
        b->state_a.setZero(ns), b->state_b.setZero(ns), b->q.setZero(nq), b->q_dot.setZero(nq), b->tau.setZero(nq);
        b->diag.setZero(b->diag_size);
      }, nb::keep_alive<1, 2>(), nb::keep_alive<1, 16>(), nb::keep_alive<1, 17>(), nb::keep_alive<1, 18>(), nb::keep_alive<1, 19>())
      .def("answer", [](BusAnswerer& b, nb::bytes data) {
        return b.answer(reinterpret_cast<const uint8_t*>(data.c_str()), data.size());
      }, "A status's bytes: the sample k answered (the command ready), or REPEAT, UNREADABLE, NO_POSE, BEYOND, CLOCK_BACK, CLOCK_JUMP.")
      .def("command", [](const BusAnswerer& b) { return nb::bytes(reinterpret_cast<const char*>(b.command.data()), b.command.size()); })
      .def("restamp", &BusAnswerer::restamp)
      .def_ro("k_done", &BusAnswerer::k_done)
      .def_ro("sample_utime", &BusAnswerer::sample_utime)
      .def_ro("utime0", &BusAnswerer::utime0)
      .def_rw("max_gap", &BusAnswerer::max_gap);
  m.attr("REPEAT") = static_cast<long>(kRepeat);
  m.attr("CLOCK_BACK") = static_cast<long>(kClockBack);
  m.attr("CLOCK_JUMP") = static_cast<long>(kClockJump);
  m.attr("UNREADABLE") = static_cast<long>(kUnreadable);
  m.attr("NO_POSE") = static_cast<long>(kNoPose);
  m.attr("BEYOND") = static_cast<long>(kBeyond);
}
