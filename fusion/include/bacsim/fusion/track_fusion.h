// Stages B and C on one track, the pipeline every Monte Carlo track and `bacsim fuse` run: stage B
// (bias tracking, Ceres) over the aided part's references, then stage C (BAC's choice, the
// oracle, the open loop of every method) from the last reference on, scored at horizons every
// horizon_step_s plus StandardHorizons() up to open_loop_s, clipped to the data.
//
// Without score frames the open loop starts from the true orientation at the last reference and
// is scored against the truth. With score frames (the camera's valid frames on the IMU clock,
// ascending, e.g. the whole track's; those before the open loop are ignored) it starts from the
// last reference itself, as a real experiment must, and is scored against the frames by
// RunStageC's nearest-frame rule (section VI of the paper).
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/stage_clock.h"

namespace bacsim::fusion {

// What the open loop of a track is scored against.
enum class ScoreAgainst {
  kTruth,   // the exact orientation; the open loop starts from the true orientation
  kCamera,  // the camera's valid frames; the open loop starts from the last reference (section VI)
};
inline constexpr std::array<ScoreAgainst, 2> kScoreAgainsts = {ScoreAgainst::kTruth, ScoreAgainst::kCamera};
// The name scenario files, the command line and the outputs use: "truth", "camera".
const char* ToString(ScoreAgainst score_against);

// Stage B's reference weighting (reference_weighting.h) and the sigma of its fixed choice.
struct ReferenceWeightingOptions {
  ReferenceWeighting weighting = kDefaultReferenceWeighting;
  double fixed_sigma_rad = kDefaultRefSigmaDeg * M_PI / 180.0;  // [rad] per axis, kFixed only
};

struct TrackFusionOptions {
  double aided_end_s = kDefaultAidedS;     // [s] IMU clock: the last sample of stage B's part
  double open_loop_s = kDefaultOpenLoopS;  // [s] scored open loop after the last reference
  double horizon_step_s = 0.05;            // [s] scored horizon grid, plus StandardHorizons()
  StageCOptions stage_c;                   // window, condition limit, criterion, BAC-2, rate hold
  // The score frames' period [s] (needed with score frames: the nearest-frame rule).
  double frame_period_s = 0.0;
  // How stage B weighs refs; stage C's weighted MSE (cov_ref) sees the same covariances.
  ReferenceWeightingOptions reference;
};

struct TrackFusionResult {
  StageBResult stage_b;
  StageCResult stage_c;
  double t_open_s = 0.0;  // [s] start of the open loop (the last aided reference)
  // Time this call spent in stage B (TrackStageB) and in stage C (its input, the horizon grid,
  // RunStageC): what the runner's timings.json reports as stage_b and stage_c.
  StageClock stage_b_time, stage_c_time;
  // [-] stage B's chi2/dof, the median over the IMUs (StageBResult::MedianChi2PerDof) of the solve
  // used; ~1 where the weighting's covariance and the gyro densities describe the residuals.
  double stage_b_chi2_dof = 0.0;
  // [-] kRescaled: the factor the stated covariances were multiplied by (the first solve's
  // chi2/dof); 1 otherwise.
  double reference_scale = 1.0;
};

// imu: the whole track's measured rates; R_w_m_true: the exact orientation at imu.t_s (the oracle
// and truth scoring need it); refs: stage B's references (all within the aided part). Throws
// std::invalid_argument when the calibrations and the IMUs disagree in number, the track ends
// less than one horizon step after its aided part, or stage B or RunStageC rejects its input: a
// rate sample that is not finite or above options.stage_c.max_abs_rate_rad_s anywhere in the data
// stages B and C integrate refuses the track, naming the sample (RunStageC's rule), and a
// fixed_sigma_rad that is not > 0 with kFixed.
TrackFusionResult FuseTrack(const MultiImuSeries& imu, const std::vector<core::Mat3>& R_w_m_true,
                            const std::vector<OrientationReference>& refs, const std::vector<GyroCalibration>& calibs,
                            const std::vector<ImuNoiseDensities>& densities, const TrackFusionOptions& options,
                            const std::vector<OrientationReference>& score_frames = {});

}  // namespace bacsim::fusion
