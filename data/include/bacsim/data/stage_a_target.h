// What stage A can recover from a simulated calibration track: the simulator's true C(t) varies
// (scale drift, regimes, temperature, schedule steps: noise/gyro_simulator.h), while stage A fits
// one constant C. The target it is judged against is therefore not the nominal C0 but the
// constant C that best explains the track's noise-free, bias-free rates in least squares, with
// the spread of C(t) about it that no constant model can represent.
#pragma once

#include <vector>

#include "bacsim/data/track.h"
#include "bacsim/fusion/calibration.h"

namespace bacsim::data {

// Per IMU over the samples with t_begin_s <= t <= t_end_s: u_k = C(t_k)^-1 w_true_k (what the
// gyro would read without noise or bias) and, per row r of C, the lower-triangular row that
// minimises sum_k (C(r, 0..r) u_k(0..r) - w_true_k(r))^2 (exact when C(t) is constant). The spread
// of element (r, c) is the rms of C(t_k)(r, c) - C(r, c) weighted by u_k(c)^2 (how much the fit
// sees of that element at each sample). R_m_i is the true mounting (constant in the simulator).
// Throws std::invalid_argument when the track has no per-sample C(t), fewer than 10 samples in
// the span, or a motion that leaves a row of C undetermined.
std::vector<fusion::CalibrationTarget> ConstantCTargets(const Track& track, double t_begin_s, double t_end_s);

// The span stage A sees of a track: from the first to the last valid reference's exposure
// instant (the whole track when it has no valid reference).
void ReferenceSpan(const Track& track, double* t_begin_s, double* t_end_s);

}  // namespace bacsim::data
