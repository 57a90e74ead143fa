// Open-loop evaluation (section IV-D): from an initial Master orientation and frozen calibration
// and biases, integrate an estimator's fused rate (eq. 10) and score it against the true
// orientation at every sample.
#pragma once

#include <vector>

#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::fusion {

struct OpenLoopErrors {
  std::vector<double> horizon_s;    // [s] t_k - t_0
  std::vector<core::Vec3> error_m;  // [rad] Log(R_true^T R_est), Master frame, per axis
  std::vector<double> angle_rad;    // [rad] |error_m|
};

// Integrates `fusion` over `series` from R_w_m_0 at series.t_s[0]; R_w_m_true holds the true
// orientations at the same times. Throws on mismatched sizes or invalid series.
OpenLoopErrors EvaluateOpenLoop(const LinearFusion& fusion, const core::Mat3& R_w_m_0, const MultiImuSeries& series,
                                const std::vector<core::Mat3>& R_w_m_true, RateHold hold = kDefaultRateHold);

// The estimated orientations alone (no truth needed).
std::vector<core::Mat3> IntegrateFusion(const LinearFusion& fusion, const core::Mat3& R_w_m_0,
                                        const MultiImuSeries& series, RateHold hold = kDefaultRateHold);

// Orientations at arbitrary query times (ascending, within [t_0, t_last]) from R_w_m_0 at `t_0_s`,
// rates between samples as `hold` says. The trajectory steps sample to sample (the first step from
// t_0); each query branches off it by a partial step, so adding query times leaves every other
// result bit-identical.
// t_0_s may lie between samples. Throws when a query time is outside the series or descending.
std::vector<core::Mat3> IntegrateToTimes(const LinearFusion& fusion, const core::Mat3& R_w_m_0, double t_0_s,
                                         const MultiImuSeries& series, const std::vector<double>& t_query_s,
                                         RateHold hold = kDefaultRateHold);

}  // namespace bacsim::fusion
