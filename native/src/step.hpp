// The compiled law's sample (core.control.ImpedanceControlLaw.step, its specification), on raw
// buffers: what the bindings (module.cpp) and the bus's answerer (bus.hpp) call.
#pragma once

#include "laws.hpp"

namespace kdhd {

// The law of core.control.ImpedanceControlLaw.step for one sample, on raw buffers (sizes checked by
// the callers). Returns the orientation error's angle (rad; 0 without an orientation), NaN when
// the measured q gives no pose (a workspace error, which the Python law then names), or -1 when
// the health check ran at this sample and found a fault (L.fault; Python says it in words).
double step_raw(Law& L, const double* state_in, bool started, const double* q, const double* x_d, const double* q_dot,
                const double* x_d_dot, double* f_out, double* d, double* tau_out);

}  // namespace kdhd
