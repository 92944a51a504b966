// The impedance laws of kdhd_drake, compiled: one sample in one call.
//
// This is a transcription of the Python law, which is its specification and which the tests keep
// equal to it: kdhd_drake.core.control.ImpedanceControlLaw.step (the sample), core.discretizations
// (the filters), core.task_space (the errors), core.impedance (the wrench and the efforts),
// core.puu3_kinematics and core.stewart_kinematics (the parallel robots), robots.serial (the serial
// arms: here through Pinocchio, from a model the Python side builds from the same Drake plant).
// Each function names the Python function it transcribes. Spatial vectors are in Drake's order
// [w; v], W frame; a pose is [quaternion (w, x, y, z); p_W].
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace kdhd {

using Eigen::Map;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec4 = Eigen::Vector4d;

// ---------------------------------------------------------------- rotations (core.rotation)

// R(q) for a quaternion (w, x, y, z), normalised here: quat_to_matrix.
inline Mat3 quat_to_matrix(const double* q_in) {
  const double n = std::sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
  const double w = q_in[0] / n, x = q_in[1] / n, y = q_in[2] / n, z = q_in[3] / n;
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// The unit quaternion (w >= 0) of a rotation matrix, Shepperd's method: matrix_to_quat.
inline Vec4 matrix_to_quat(const Mat3& R) {
  const double t = R.trace();
  Vec4 q;
  if (t > std::max({R(0, 0), R(1, 1), R(2, 2)})) {
    const double s = std::sqrt(1.0 + t) * 2;
    q << 0.25 * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s;
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double s = std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2)) * 2;
    q << (R(2, 1) - R(1, 2)) / s, 0.25 * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s;
  } else if (R(1, 1) >= R(2, 2)) {
    const double s = std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2)) * 2;
    q << (R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, 0.25 * s, (R(1, 2) + R(2, 1)) / s;
  } else {
    const double s = std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1)) * 2;
    q << (R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, 0.25 * s;
  }
  q /= q.norm();
  return q(0) < 0 ? Vec4(-q) : q;
}

// exp([r]x), Rodrigues: axis_angle_to_matrix.
inline Mat3 axis_angle_to_matrix(const Vec3& r) {
  const double theta = r.norm();
  if (theta < 1e-300) return Mat3::Identity();
  const Vec3 k = r / theta;
  Mat3 K;
  K << 0, -k(2), k(1), k(2), 0, -k(0), -k(1), k(0), 0;
  return Mat3::Identity() + std::sin(theta) * K + (1 - std::cos(theta)) * K * K;
}

// e_R of the desired q_d from the measured q (W frame): orientation_error (0: rotation vector,
// 1: the quaternion's vector part).
inline void orientation_error(const double* qd, const double* q, int kind, double* out) {
  // q_d q* (Hamilton product with the conjugate of q)
  const double aw = qd[0], ax = qd[1], ay = qd[2], az = qd[3];
  const double bw = q[0], bx = -q[1], by = -q[2], bz = -q[3];
  double e[4] = {aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                 aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw};
  if (e[0] < 0)
    for (double& c : e) c = -c;
  if (kind == 1) {
    out[0] = e[1], out[1] = e[2], out[2] = e[3];
    return;
  }
  const double s = std::sqrt(e[1] * e[1] + e[2] * e[2] + e[3] * e[3]);  // quat_log
  const double f = s < 1e-12 ? 2.0 / e[0] : 2.0 * std::atan2(s, e[0]) / s;
  out[0] = f * e[1], out[1] = f * e[2], out[2] = f * e[3];
}

// ---------------------------------------------------------------- task space (core.task_space)

// The codes the Python side names (exported by nb::enum_: Task, Orientation, Nullspace, Fault; the
// Python side takes them by name from there, core.health's fault names held equal by a test).
enum class Task { translation = 0, schoenflies = 1, pose = 2 };
enum class Orientation { rotation_vector = 0, quaternion = 1 };
enum class Nullspace { none = 0, dynamic = 1, classic = 2 };

struct TaskSpace {
  Task kind = Task::translation;
  int size = 3;         // a translation's coordinates
  int orientation = 0;  // 0 rotation vector, 1 quaternion
  std::vector<int> selection;
  int num_e = 3, num_x = 3;

  TaskSpace() = default;
  TaskSpace(int kind_, int size_, int orientation_) : kind(static_cast<Task>(kind_)), size(size_), orientation(orientation_) {
    if (kind == Task::translation) {
      for (int i = 0; i < size; ++i) selection.push_back(3 + i);
      num_x = size;
    } else if (kind == Task::schoenflies) {
      selection = {3, 4, 5, 2};
      num_x = 4;
    } else {
      selection = {0, 1, 2, 3, 4, 5};
      num_x = 7;
    }
    num_e = static_cast<int>(selection.size());
  }

  // e = x_d (-) x: TaskSpace.error.
  void error(const double* xd, const double* x, double* e) const {
    if (kind == Task::translation) {
      for (int i = 0; i < size; ++i) e[i] = xd[i] - x[i];
    } else if (kind == Task::schoenflies) {
      for (int i = 0; i < 4; ++i) e[i] = xd[i] - x[i];
      // wrap_angle: (a + pi) mod 2 pi - pi, Python's modulo (the sign of the divisor)
      const double two_pi = 2 * M_PI;
      double m = std::fmod(e[3] + M_PI, two_pi);
      if (m < 0) m += two_pi;
      e[3] = m - M_PI;
    } else {
      orientation_error(xd, x, orientation, e);
      for (int i = 0; i < 3; ++i) e[3 + i] = xd[4 + i] - x[4 + i];
    }
  }
};

// ---------------------------------------------------------------- filters (core.discretizations)

struct Filter {
  int dim = 3;
  virtual ~Filter() = default;
  virtual int state_size() const = 0;
  virtual void initial_state(const double* first, double* state) const = 0;
  // state_in may not alias state_out
  virtual void step(const double* state_in, const double* sample, double* state_out, double* estimate) const = 0;
};

// TruncatedGL: the n + 1 samples newest first; the estimate Ts^-alpha sum_j w_j x_(k-j)  (eq. 2).
struct TruncatedGL : Filter {
  VectorXd w;
  double ts_alpha = 1.0;  // Ts**alpha as Python computes it
  bool zeros = false;
  int state_size() const override { return static_cast<int>(w.size()) * dim; }
  void initial_state(const double* first, double* state) const override {
    for (int j = 0; j < w.size(); ++j)
      for (int c = 0; c < dim; ++c) state[j * dim + c] = zeros ? 0.0 : first[c];
  }
  void step(const double* in, const double* sample, double* out, double* y) const override {
    const int m = static_cast<int>(w.size());
    for (int c = 0; c < dim; ++c) out[c] = sample[c];
    for (int k = 0; k < (m - 1) * dim; ++k) out[dim + k] = in[k];
    for (int c = 0; c < dim; ++c) {
      double s = 0.0;
      for (int j = 0; j < m; ++j) s += w(j) * out[j * dim + c];
      y[c] = s / ts_alpha;
    }
  }
};

// LongMemoryGL: the same sum over a ring buffer; the state's last entry is the newest row.
struct LongMemoryGL : TruncatedGL {
  int state_size() const override { return static_cast<int>(w.size()) * dim + 1; }
  void initial_state(const double* first, double* state) const override {
    TruncatedGL::initial_state(first, state);
    state[w.size() * dim] = 0.0;
  }
  void step(const double* in, const double* sample, double* out, double* y) const override {
    const int m = static_cast<int>(w.size());
    std::copy(in, in + m * dim + 1, out);
    const int head = (static_cast<int>(in[m * dim]) + 1) % m;
    for (int c = 0; c < dim; ++c) out[head * dim + c] = sample[c];
    out[m * dim] = head;
    for (int c = 0; c < dim; ++c) {
      double s = 0.0;
      for (int r = 0; r < m; ++r) s += w((head - r + m) % m) * out[r * dim + c];
      y[c] = s / ts_alpha;
    }
  }
};

// IIRFilter: x' = A x + B u, y = C x + D u, per component; the state order x dim, row-major.
struct IIRFilter : Filter {
  MatrixXd A;
  VectorXd B, C, x_unit;  // x_unit = (I - A)^-1 B, as Python computes it
  double D = 0.0;
  int state_size() const override { return static_cast<int>(A.rows()) * dim; }
  void initial_state(const double* first, double* state) const override {
    for (int i = 0; i < A.rows(); ++i)
      for (int c = 0; c < dim; ++c) state[i * dim + c] = x_unit(i) * first[c];
  }
  void step(const double* in, const double* u, double* out, double* y) const override {
    const int n = static_cast<int>(A.rows());
    for (int c = 0; c < dim; ++c) {
      double s = 0.0;
      for (int i = 0; i < n; ++i) s += C(i) * in[i * dim + c];
      y[c] = s + D * u[c];
    }
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < dim; ++c) {
        double s = 0.0;
        for (int j = 0; j < n; ++j) s += A(i, j) * in[j * dim + c];
        out[i * dim + c] = s + B(i) * u[c];
      }
  }
};

// ---------------------------------------------------------------- kinematics (RobotKinematics)

// A fault the health check in the compiled call found (core.health.Fault: the same codes,
// held equal by a test): its code (HEALTHY: none), the joint or leg it names (-1: none), its value.
enum FaultCode : int { HEALTHY = 0, JOINT_LIMIT = 1, SINGULAR = 2, LEG_STROKE = 3, LEG_CONE = 4, NEAR_SINGULAR = 5 };
struct Fault {
  int code = HEALTHY, index = -1;
  double value = 0.0;
};

// The smallest singular value of J (the damped inverses' switch, the serial arms' health check).
inline double smallest_singular_value(const MatrixXd& J) {
  Eigen::JacobiSVD<MatrixXd> svd(J);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

struct Kinematics {
  bool parallel = true;  // J_p with q_dot = J_p t (parallel), or J with t = J q_dot (serial)
  int num_q = 3;
  bool needs_joint_velocity = false;
  virtual ~Kinematics() = default;
  virtual bool forward(const double* q, double* x) = 0;  // false: no pose (a workspace error)
  virtual void jacobian(const double* q, const double* x, MatrixXd& J) = 0;
  virtual bool gravity_effort(const double* q, const double* x, double* tau_g) = 0;
  // The null-space term of a redundant arm, added to tau (none by default).
  virtual void add_nullspace(const double*, const MatrixXd&, const double*, double*) {}
  // The robot's health check on this sample's q, pose x and J, with the robot's limits (its
  // kinematics' health_check in Python, the same checks in the same order); none by default.
  virtual Fault health(const double*, const double*, const MatrixXd&, const VectorXd&) { return {}; }
};

// ---------------------------------------------------------------- the law (core.control)

// What the Python side gives: the gains in W, the filter, the derivative.
struct Law {
  TaskSpace task;
  std::unique_ptr<Filter> filter;
  std::unique_ptr<Kinematics> kin;
  MatrixXd K_eff, D, HD;
  bool use_hd = true, measured_velocity = false;
  double Ts = 0.005;
  // work buffers
  MatrixXd J;
  VectorXd wrench, tau_g, twist;
  std::vector<double> f0;  // a first sample's filter state
  // The health check in the call: every health_every samples from a first one (0: off), with the
  // robot's limits; the last fault found.
  int health_every = 0;
  long health_k = 0;
  VectorXd health_limits;
  Fault fault;
};

}  // namespace kdhd
