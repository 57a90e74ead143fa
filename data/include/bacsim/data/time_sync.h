// Clock offsets between sensors of one rigid body from the angular speed they all see (the paper
// reached < 3 ms camera-IMU; real multi-IMU logs need the same per IMU and for any reference).
//
// Signals. A gyro log (own stamps, own rate) is low-passed to the body-motion band first (zero-
// phase: a second-order Butterworth run forward and backward on a uniform resampling at the log's
// median period, so the cut-off `lowpass_hz` is the -6 dB point and no delay is added; motor
// vibration and other high-frequency content would otherwise dominate and bias the peak), then
// its speed |w| is integrated to S(t) = int |w| dt, so the mean speed over any interval [a, b] is
// (S(b) - S(a)) / (b - a). An orientation reference gives the mean speed over each pair of
// consecutive valid samples, |Log(R_j^T R_(j+1))| / (t_(j+1) - t_j).
//
// Why |w|: the speed is invariant to the unknown rotation between two gyros (or between a gyro and
// the reference's frame), so no mounting is needed before the offset is known; the relative
// rotation can be solved afterwards on the aligned rates. Biases add to |w| only in second order
// while the body moves; `static_s` removes each gyro's mean over a still start when one exists.
//
// Offset convention: t_A = t_B + offset (A = the first argument; for a reference, t_ref = t_gyro +
// offset). For a candidate offset d each interval [a, b] of A maps to [a - d, b - d] on B's clock;
// the normalised cross-correlation of the two interval-speed series is evaluated on a lag grid
// around `center_s`, the best grid point is refined below one grid step by maximising the
// (continuous) correlation with a golden-section search between its neighbours. The offset is
// then refined once more on the vectors, within one grid step, by golden section: gyro against
// gyro, the lag minimising the misfit of A's low-passed rates against B's, w_A(t) ~ M w_B(t - d)
// + c (M a 3x3 matrix: the rotation between the gyros and their scale/misalignment differences,
// c their bias difference; ~0.01 ms instead of 0.1-0.25 ms on the `paper` IMUs); a reference,
// the lag minimising the misfit of its relative rotations Log(R_j^T R_(j+1)) against each gyro's
// integrated rotation over the same interval, v_ref ~ M v_gyro + c dt (~0.03 ms on a 10 Hz
// reference of 0.02 deg). Either refinement is skipped when the vectors do not fit (misfit > 0.25).
//
// Peak quality: the main lobe is the run of lags around the best one over which the correlation
// falls monotonically; the highest correlation outside it is the second peak. Refused (thrown, with
// the likely cause): the best lag at the edge of the search (offset outside the range, or the logs
// do not overlap), a second peak above `max_second_peak_ratio` times the first (periodic or too
// little motion: ambiguous), a peak correlation below `min_peak_correlation` (the logs are not of
// one rigid body, wrong units, or the motion is too weak).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bacsim/fusion/integration.h"

namespace bacsim::data {

struct TimeOffsetOptions {
  double max_offset_s = 1.0;  // [s] search range center_s +- max_offset_s
  // [s] search center; NaN = automatic: 0 when the two logs' spans overlap, otherwise the
  // difference of their first stamps (the logs were started together on unrelated clocks).
  double center_s = std::numeric_limits<double>::quiet_NaN();
  double grid_step_s = 0.0;            // [s] lag grid; 0 = max(gyro sample period, 1 / (10 lowpass_hz))
  double lowpass_hz = 15.0;            // [Hz] body-motion band of the gyro rates; <= 0: no filter
  double static_s = 0.0;               // [s] each gyro's mean rate over its first static_s is removed
  double max_second_peak_ratio = 0.9;  // [-] refuse when the second peak reaches this share
  double min_peak_correlation = 0.85;  // [-] refuse a weaker peak (one rigid body: > 0.95 typical)
};

struct TimeOffsetEstimate {
  double offset_s = 0.0;           // [s] t_A = t_B + offset_s
  double peak_correlation = 0.0;   // [-] normalised correlation at the refined offset
  double second_peak_ratio = 0.0;  // [-] highest correlation outside the main lobe / the peak
  double second_peak_offset_s = std::numeric_limits<double>::quiet_NaN();  // [s] where
  double center_s = 0.0;                                                   // [s] the search center used
  double max_offset_s = 0.0;                                               // [s] the search half-width used
  double grid_step_s = 0.0;                                                // [s] the lag grid used
  double lowpass_hz = 0.0;                                                 // [Hz] the cut-off used (0 = none)
  int intervals_used = 0;           // intervals of A inside B's span at every lag
  std::vector<double> lags_s;       // [s] the lag grid searched
  std::vector<double> correlation;  // [-] the correlation at each lag
};

// One gyro on its own clock: stamps strictly increasing, rates [rad/s] in the gyro's frame.
struct RateLog {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> w;
};

// Gyro A against gyro B (t_A = t_B + offset). Throws std::invalid_argument as described above and
// for logs shorter than 10 intervals of overlap.
TimeOffsetEstimate EstimateGyroOffset(const RateLog& a, const RateLog& b, const TimeOffsetOptions& options = {});

// Orientation reference (stamps on its own clock, R_w_m, valid flags) against a gyro log:
// t_ref = t_gyro + offset.
TimeOffsetEstimate EstimateReferenceOffset(const std::vector<double>& t_ref_s,
                                           const std::vector<Eigen::Matrix3d>& R_w_m_ref,
                                           const std::vector<bool>& valid, const RateLog& gyro,
                                           const TimeOffsetOptions& options = {});

// Camera-IMU offset of a simulated track (camera clock minus IMU clock): the reference against
// the speed averaged over the synchronised IMUs. Same rules and errors.
TimeOffsetEstimate EstimateTimeOffset(const std::vector<double>& t_cam_s, const std::vector<Eigen::Matrix3d>& R_w_m_cam,
                                      const std::vector<bool>& valid, const fusion::MultiImuSeries& gyro,
                                      const TimeOffsetOptions& options = {});

// The body-motion band of a gyro log: the zero-phase low-pass above, on the uniform grid of the
// log's median period from its first stamp (linear interpolation across gaps). cutoff_hz <= 0 or
// at or above 0.45 of the grid rate: resampled only.
RateLog LowPassRates(const RateLog& log, double cutoff_hz);

}  // namespace bacsim::data
