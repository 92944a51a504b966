// kdhd_drake_native._franka: the compiled law in libfranka's own torque loop, on a C++ thread
// (libpyfranka's way: no GIL and no garbage collector between the robot's read and our command).
// Linked against the libfranka of the pylibfranka wheel (its shared library), compiled against
// libfranka's own headers (third_party/libfranka). kdhd_drake.app.franka.run_franka is its
// specification: the same cycle in Python through pylibfranka (readOnce, the law, limitRate,
// writeOnce), and replay_franka holds a session of either loop to the compiled law.
#include <franka/active_control_base.h>
#include <franka/exception.h>
#include <franka/rate_limiting.h>
#include <franka/robot.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "laws.hpp"
#include "step.hpp"

namespace nb = nanobind;
using namespace kdhd;

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out2 = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

namespace {

constexpr int kJoints = 7;

std::array<double, 7> array7(const double* p) {
  std::array<double, 7> a{};
  std::copy(p, p + kJoints, a.begin());
  return a;
}

// What a state holds that the program reads, as Python values (the tests compare it with
// pylibfranka's reading of the same robot: a check that these headers match the wheel's library).
nb::dict state_dict(const franka::RobotState& s) {
  nb::dict d;
  auto list = [](const auto& a) { return std::vector<double>(a.begin(), a.end()); };
  d["q"] = list(s.q), d["dq"] = list(s.dq), d["tau_J"] = list(s.tau_J), d["tau_J_d"] = list(s.tau_J_d);
  d["O_T_EE"] = list(s.O_T_EE), d["m_ee"] = s.m_ee, d["m_total"] = s.m_total;
  d["control_command_success_rate"] = s.control_command_success_rate;
  d["robot_mode"] = static_cast<int>(s.robot_mode);
  d["reflex"] = s.robot_mode == franka::RobotMode::kReflex;
  d["time_s"] = s.time.toSec();
  d["last_motion_errors"] = static_cast<std::string>(s.last_motion_errors);  // ["name", ...]: JSON
  d["current_errors"] = static_cast<std::string>(s.current_errors);
  return d;
}

// The session's buffers (NumPy arrays the Python program owns and keeps alive while the loop runs).
struct Buffers {
  int n = 0, nx = 0, ne = 0, nd = 0, ns = 0;
  const double *reference = nullptr, *reference_dot = nullptr;
  double *q = nullptr, *dq = nullptr, *command = nullptr, *tau_J_d = nullptr, *diag = nullptr;
  double *t = nullptr, *success = nullptr, *cost = nullptr, *motion = nullptr;
};

struct Reflex {
  long k;
  std::string names, what;
};

// One session of the scenario's law on the robot: started by start(), on its own thread.
class TorqueLoop {
 public:
  TorqueLoop(const std::string& ip, bool enforce)
      : robot_(std::make_unique<franka::Robot>(ip, enforce ? franka::RealtimeConfig::kEnforce : franka::RealtimeConfig::kIgnore)) {}

  ~TorqueLoop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

  nb::dict read_once() {
    check_idle();
    return state_dict(robot_->readOnce());
  }

  void automatic_error_recovery() {
    check_idle();
    robot_->automaticErrorRecovery();
  }

  void start(Law& law, const In2& reference, nb::object reference_dot, Out2 q, Out2 dq, Out2 command, Out2 tau_J_d, Out2 diag,
             Out t, Out success, Out cost, Out motion, bool joint_velocity, bool limit_rate, bool recovery, int priority) {
    check_idle();
    law_ = &law;
    const int nq = law.kin->num_q;
    if (nq != kJoints) throw std::invalid_argument("a 7-joint arm's law (a Franka's), not one of " + std::to_string(nq) + " joints");
    Buffers b;
    b.n = static_cast<int>(reference.shape(0)), b.nx = law.task.num_x, b.ne = law.task.num_e;
    b.nd = 2 * b.nx + 3 * b.ne + 2 * nq, b.ns = law.filter->state_size() + b.ne;
    auto need = [&](const char* what, size_t rows, size_t cols, size_t want_cols) {
      if (rows != static_cast<size_t>(b.n) || cols != want_cols)
        throw std::invalid_argument(std::string(what) + ": " + std::to_string(rows) + " x " + std::to_string(cols) + ", expected " +
                                    std::to_string(b.n) + " x " + std::to_string(want_cols));
    };
    need("reference", reference.shape(0), reference.shape(1), b.nx);
    for (auto [name, a] : {std::pair<const char*, Out2*>{"q", &q}, {"dq", &dq}, {"command", &command}, {"tau_J_d", &tau_J_d}})
      need(name, a->shape(0), a->shape(1), kJoints);
    need("diagnostics", diag.shape(0), diag.shape(1), b.nd);
    for (auto [name, a] : {std::pair<const char*, Out*>{"t", &t}, {"success", &success}, {"cost", &cost}, {"motion", &motion}})
      need(name, a->shape(0), 1, 1);
    measured_velocity_ = law.measured_velocity;
    if (measured_velocity_) {
      In2 rd = nb::cast<In2>(reference_dot);
      need("reference_dot", rd.shape(0), rd.shape(1), b.ne);
      b.reference_dot = rd.data();
    }
    keep_ = nb::make_tuple(reference, reference_dot, q, dq, command, tau_J_d, diag, t, success, cost, motion);  // (alive while it runs)
    b.reference = reference.data(), b.q = q.data(), b.dq = dq.data(), b.command = command.data(), b.tau_J_d = tau_J_d.data();
    b.diag = diag.data(), b.t = t.data(), b.success = success.data(), b.cost = cost.data(), b.motion = motion.data();
    buffers_ = b;
    joint_velocity_ = joint_velocity || measured_velocity_ || law.kin->needs_joint_velocity;
    limit_rate_ = limit_rate, recovery_ = recovery, priority_ = priority;
    k_.store(0), motions_ = 0, stop_.store(false), done_.store(false);
    reflexes_.clear(), error_.clear(), fault_.clear(), events_.clear();
    history_.assign(b.ns, 0.0), history_new_.assign(b.ns, 0.0);
    thread_ = std::thread([this] { run(); });
  }

  // Waits up to timeout_s for the session to end (the GIL released meanwhile): whether it ended.
  bool wait(double timeout_s) {
    nb::gil_scoped_release release;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!done_.load()) {
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (thread_.joinable()) thread_.join();
    return true;
  }

  void request_stop() { stop_.store(true); }  // the motion ends at the next cycle (motion_finished)
  long cycles() const { return k_.load(); }
  double last_success_rate() const { return last_success_.load(); }
  bool running() const { return thread_.joinable() && !done_.load(); }

  nb::dict result() {
    check_idle();
    nb::dict d;
    d["cycles"] = k_.load(), d["motions"] = motions_, d["error"] = error_, d["fault"] = fault_;
    nb::list reflexes, events;
    for (const Reflex& r : reflexes_) reflexes.append(nb::make_tuple(r.k, r.names, r.what));
    for (const auto& [k, what] : events_) events.append(nb::make_tuple(k, what));
    d["reflexes"] = reflexes, d["events"] = events;
    return d;
  }

 private:
  void check_idle() const {
    if (running()) throw std::runtime_error("the torque loop is running: wait() for it first");
  }

  void event(long k, std::string what) {
    std::lock_guard<std::mutex> lock(events_mutex_);
    events_.emplace_back(k, std::move(what));
  }

  void set_priority() {
    sched_param p{};
    p.sched_priority = priority_;
    const int err = priority_ > 0 ? pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) : -1;
    event(0, err == 0 ? "real-time priority: SCHED_FIFO " + std::to_string(priority_) + " (the loop thread)"
                      : "real-time priority: not granted (" + std::string(priority_ > 0 ? std::strerror(err) : "not asked") +
                            "); the loop thread runs at normal priority");
  }

  // One motion: from the robot's first state of it until the session's last sample, a stop asked
  // for, a reflex (thrown: franka::ControlException) or a fault of the law.
  void motion() {
    const Buffers& b = buffers_;
    std::unique_ptr<franka::ActiveControlBase> control = robot_->startTorqueControl();
    ++motions_;
    bool first = true, started = false;
    double t0 = 0.0;
    std::array<double, 7> tau{};
    for (long k = k_.load(); k < b.n; ++k) {
      auto [state, period] = control->readOnce();
      (void)period;
      const auto c0 = std::chrono::steady_clock::now();
      const double t_robot = state.time.toSec();
      if (first) t0 = t_robot - static_cast<double>(k) * law_->Ts;  // (the motion's clock continues the session's samples)
      double *q = b.q + kJoints * k, *dq = b.dq + kJoints * k, *last = b.tau_J_d + kJoints * k, *command = b.command + kJoints * k;
      std::copy(state.q.begin(), state.q.end(), q);
      std::copy(state.dq.begin(), state.dq.end(), dq);
      const double angle = step_raw(*law_, history_.data(), started, q, b.reference + b.nx * k, joint_velocity_ ? dq : nullptr,
                                    measured_velocity_ ? b.reference_dot + b.ne * k : nullptr, history_new_.data(),
                                    b.diag + b.nd * k, tau.data());
      std::swap(history_, history_new_);
      started = true;
      if (first)
        std::fill(last, last + kJoints, 0.0);  // (the robot's last command; 0 at a motion's start)
      else
        std::copy(state.tau_J_d.begin(), state.tau_J_d.end(), last);
      const bool bad = angle != angle || angle == -1.0;  // no pose at q, or a fault the health check found
      std::array<double, 7> sent = bad ? array7(last) : (limit_rate_ ? franka::limitRate(franka::kMaxTorqueRate, tau, array7(last)) : tau);
      std::copy(sent.begin(), sent.end(), command);
      franka::Torques torques(sent);
      const bool stop = stop_.load();
      torques.motion_finished = k == b.n - 1 || stop || bad;
      b.cost[k] = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      control->writeOnce(torques);
      b.t[k] = t_robot - t0, b.motion[k] = motions_, b.success[k] = state.control_command_success_rate;
      last_success_.store(state.control_command_success_rate);
      first = false;
      k_.store(k + 1);
      if (bad) {
        fault_ = angle != angle ? "no pose at the measured q (a workspace error)" : "the health check found a fault";
        event(k, "the law's " + fault_ + ": the motion ended");
        return;
      }
      if (stop) {
        event(k, "stopped by Ctrl-C: the motion ended");
        return;
      }
    }
  }

  void run() {
    set_priority();
    try {
      while (k_.load() < buffers_.n && !stop_.load() && fault_.empty()) {
        try {
          motion();
        } catch (const franka::ControlException& err) {
          const franka::RobotState s = robot_->readOnce();
          const std::string names = static_cast<std::string>(s.last_motion_errors);  // ["a", "b"]: JSON, for Python
          reflexes_.push_back({k_.load(), names, err.what()});
          std::string plain;  // a, b: the event as the Python loop words it
          for (char ch : names)
            if (ch != '[' && ch != ']' && ch != '"') plain += ch;
          event(k_.load(), "reflex: " + plain);
          if (!recovery_) break;
          robot_->automaticErrorRecovery();
          event(k_.load(), "automatic error recovery: a new motion from where the arm is");
        }
      }
    } catch (const std::exception& err) {  // (the network, a refused command: the session ends, Python raises it)
      error_ = err.what();
    }
    done_.store(true);
  }

  std::unique_ptr<franka::Robot> robot_;
  Law* law_ = nullptr;
  Buffers buffers_;
  nb::object keep_;
  std::vector<double> history_, history_new_;
  bool joint_velocity_ = false, measured_velocity_ = false, limit_rate_ = true, recovery_ = false;
  int priority_ = 0, motions_ = 0;
  std::atomic<long> k_{0};
  std::atomic<double> last_success_{0.0};
  std::atomic<bool> stop_{false}, done_{true};
  std::vector<Reflex> reflexes_;
  std::string error_, fault_;
  std::mutex events_mutex_;
  std::vector<std::pair<long, std::string>> events_;
  std::thread thread_;
};

}  // namespace

NB_MODULE(_franka, m) {
  m.doc() = "The compiled law in libfranka's torque loop on a C++ thread (libfranka of the pylibfranka wheel).";
  nb::set_leak_warnings(false);
  m.attr("LIBFRANKA_HEADERS") = "0.21.2";  // (third_party/libfranka: the headers this module was compiled against)
  // libfranka's own limitRate for torques (kMaxTorqueRate, kDeltaT): what the loop applies, for
  // the tests of core.fci.limit_rate against it.
  m.def("limit_rate", [](const std::array<double, 7>& tau, const std::array<double, 7>& last) {
    return franka::limitRate(franka::kMaxTorqueRate, tau, last);
  }, nb::arg("tau"), nb::arg("last"));
  nb::class_<TorqueLoop>(m, "TorqueLoop")
      .def(nb::init<const std::string&, bool>(), nb::arg("robot_ip"), nb::arg("enforce_realtime"), nb::call_guard<nb::gil_scoped_release>())
      .def("read_once", &TorqueLoop::read_once)
      .def("automatic_error_recovery", &TorqueLoop::automatic_error_recovery, nb::call_guard<nb::gil_scoped_release>())
      .def("start", &TorqueLoop::start, nb::arg("law"), nb::arg("reference"), nb::arg("reference_dot").none(), nb::arg("q"),
           nb::arg("dq"), nb::arg("command"), nb::arg("tau_J_d"), nb::arg("diagnostics"), nb::arg("t"), nb::arg("success"),
           nb::arg("cost"), nb::arg("motion"), nb::arg("joint_velocity"), nb::arg("limit_rate"), nb::arg("recovery"),
           nb::arg("priority"))
      .def("wait", &TorqueLoop::wait, nb::arg("timeout_s"))
      .def("request_stop", &TorqueLoop::request_stop)
      .def_prop_ro("cycles", &TorqueLoop::cycles)
      .def_prop_ro("last_success_rate", &TorqueLoop::last_success_rate)
      .def_prop_ro("running", &TorqueLoop::running)
      .def("result", &TorqueLoop::result);
}
