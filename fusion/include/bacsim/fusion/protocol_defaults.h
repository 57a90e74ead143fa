// The paper's protocol (section VI) as defaults: the one place the library's option structs, the
// scenario's protocol and the command line take them from, so that a library user, a scenario
// file without the key and a command without the option all get the same value.
#pragma once

#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/reference_weighting.h"

namespace bacsim::fusion {

inline constexpr double kDefaultAidedS = 10.0;    // [s] camera-aided part of a track or window (stage B)
inline constexpr double kDefaultOpenLoopS = 5.0;  // [s] scored open loop after it (stage C)
inline constexpr int kDefaultBacWindow = 30;      // p, reference frames in BAC's window (eq. 18)
// Instantaneous gyro samples, linear between them: zero order hold lags by half a sample.
inline constexpr RateHold kDefaultRateHold = RateHold::kLinear;
// [deg] per-axis 1-sigma of a reference frame that carries no covariance of its own.
inline constexpr double kDefaultRefSigmaDeg = 0.05;
// How stage B weighs the references: fixed sigma (kDefaultRefSigmaDeg, or the recording's one
// sigma) for every frame, each frame's stated covariance, or that rescaled by stage B's chi2/dof.
// The choice and the measurements behind it: docs/reference-weighting.md.
// The paper's fixed sigma: on every shipped scenario it gives the smallest open-loop errors.
inline constexpr ReferenceWeighting kDefaultReferenceWeighting = ReferenceWeighting::kFixed;
// [rad/s] the largest plausible measured rate on any gyro axis: MEMS gyros end at 2000-4000
// deg/s (35-70 rad/s); beyond this a sample is corrupt or not in rad/s. Stages A and B refuse
// their data with a sample above it (SolveOptions), stage C the data its open loops integrate
// (StageCOptions): one number for every stage.
inline constexpr double kMaxAbsRateRadS = 100.0;
// [rad/s] kf_virtual_gyro's prior 1-sigma on each bias at the start of the aided references
// (baselines.h): stage B's bias is its prior mean; a few 0.01 deg/s, the bias stability MEMS
// datasheets give.
inline constexpr double kDefaultKfBiasPriorSigmaRadS = 1e-3;
// The streaming estimator `bacsim fuse --online` runs without --method (streaming.h).
inline constexpr const char* kDefaultOnlineMethod = "bac_online";

}  // namespace bacsim::fusion
