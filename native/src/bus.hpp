// The controller program's real-time path (kdhd_drake.app.bus.controller): a status's bytes in, the
// command's bytes out, in one call. The messages (Drake's lcmt_iiwa_* and lcmt_panda_*) are read and
// written at byte offsets the Python side computes once from their LCM definitions for the robot's
// joint count; a status of another size or fingerprint is left to the Python side to name.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "laws.hpp"
#include "step.hpp"

namespace kdhd {

// The controller's sample of a status stamped utime [us], the first stamped utime0: the nearest
// integer to (utime - utime0) 1e-6 / Ts, halves away from zero (app.bus.transport.sample_of, its
// specification, held equal by a test).
inline long sample_of(int64_t utime, int64_t utime0, double Ts) {
  return std::lround(static_cast<double>(utime - utime0) * 1e-6 / Ts);
}

inline uint64_t read_be64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return __builtin_bswap64(v);
}

inline void write_be64(uint8_t* p, uint64_t v) {
  v = __builtin_bswap64(v);
  std::memcpy(p, &v, 8);
}

inline double read_double(const uint8_t* p) {
  const uint64_t v = read_be64(p);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

inline void write_double(uint8_t* p, double d) {
  uint64_t v;
  std::memcpy(&v, &d, 8);
  write_be64(p, v);
}

// What answer() returns besides a sample index k >= 0.
// The controller's time is the robot's clock relative to the first status answered: sample k is
// the status whose clock reads k Ts after that one's. A clock that goes back, or jumps ahead by
// more than max_gap samples, is a fault (CLOCK_BACK, CLOCK_JUMP), not a silent re-time.
enum Answer : long { kRepeat = -1, kUnreadable = -3, kNoPose = -4, kBeyond = -5, kClockBack = -6, kClockJump = -7 };

struct BusAnswerer {
  Law* law = nullptr;
  // the status: its size, fingerprint and the offsets of the sample's utime, q and q_dot
  size_t status_size = 0, off_time = 0, off_q = 0, off_v = 0;
  uint64_t status_fingerprint = 0;
  // the command: a template (encoded by the Python side), the offsets of its utime and torques
  std::vector<uint8_t> command;
  size_t off_command_utime = 0, off_torque = 0;
  bool wall_clock_stamp = false;  // real time, Panda: the command's utime is the wall clock when sent
  bool subtract_gravity = false;  // gravity_by robot: the command leaves tau_g(q) out
  double Ts = 0.005;
  long n = 0;  // samples of the run
  RowMatrixXd reference, reference_dot;  // x_d(k Ts), x_d_dot(k Ts), row k
  // logs, row k (the caller's arrays)
  double *diag_log = nullptr, *tau_log = nullptr, *q_log = nullptr, *answered = nullptr;
  int diag_size = 0;
  // the law's state, double-buffered
  VectorXd state_a, state_b, q, q_dot, tau, diag;
  bool started = false;
  long k_done = -1;
  int64_t sample_utime = 0;  // of the newest status answered
  int64_t utime0 = 0;        // of the first
  long max_gap = 200;        // samples

  long answer(const uint8_t* data, size_t size) {
    if (size != status_size || read_be64(data) != status_fingerprint) return kUnreadable;
    const int64_t utime = static_cast<int64_t>(read_be64(data + off_time));
    const long k = started ? sample_of(utime, utime0, Ts) : 0;
    if (started && k == k_done) return kRepeat;
    if (started && k < k_done) return kClockBack;
    if (k >= n) return kBeyond;
    if (started && k - k_done > max_gap) return kClockJump;
    const int nq = law->kin->num_q;
    for (int i = 0; i < nq; ++i) {
      q(i) = read_double(data + off_q + 8 * i);
      q_dot(i) = read_double(data + off_v + 8 * i);
    }
    const double* x_dot = reference_dot.size() ? reference_dot.row(k).data() : nullptr;
    const double angle = step_raw(*law, state_a.data(), started, q.data(), reference.row(k).data(), q_dot.data(), x_dot,
                                  state_b.data(), diag.data(), tau.data());
    if (angle != angle) return kNoPose;
    state_a.swap(state_b);
    if (!started) utime0 = utime;
    started = true;
    k_done = k;
    sample_utime = utime;
    std::copy(diag.data(), diag.data() + diag_size, diag_log + k * diag_size);
    std::copy(tau.data(), tau.data() + nq, tau_log + k * nq);
    std::copy(q.data(), q.data() + nq, q_log + k * nq);
    answered[k] = 1.0;
    if (subtract_gravity) {  // tau - tau_g(q), tau_g of the same model (with_gravity's sign -1)
      law->kin->gravity_effort(q.data(), diag.data() + law->task.num_x, law->tau_g.data());
      tau -= law->tau_g;
    }
    const int64_t stamp = wall_clock_stamp
        ? std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count()
        : utime;
    write_be64(command.data() + off_command_utime, static_cast<uint64_t>(stamp));
    for (int i = 0; i < nq; ++i) write_double(command.data() + off_torque + 8 * i, tau(i));
    return k;
  }

  // The command again (a repeated status): restamped on the wall clock where it is.
  void restamp() {
    if (!wall_clock_stamp) return;
    const int64_t stamp =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    write_be64(command.data() + off_command_utime, static_cast<uint64_t>(stamp));
  }
};

}  // namespace kdhd
