// Stage C of the paper (section IV-C/D) on one track: BAC's axis choice from the end of the aided
// part, then the open loop of every method from the same starting orientation, scored at fixed
// horizons against the exact truth or, as the paper does (section VI), against the camera. Also
// the oracle choice only a simulation can make.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::fusion {

struct StageCInput {
  std::vector<GyroCalibration> calibs;  // stage A (or the true values)
  std::vector<core::Vec3> biases;       // [rad/s] per IMU, stage B's last estimate
  // The aided window BAC selects on: reference times and orientations (the camera), and each
  // IMU's stage-B Master orientation at the same times (the paper's criterion).
  std::vector<double> t_ref_s;
  std::vector<core::Mat3> R_w_m_ref;
  std::vector<std::vector<core::Mat3>> R_w_m_est;  // [imu][ref]; may be empty for BacCriterion::kReplay
  std::vector<core::Mat3> cov_ref;                 // [rad^2] covariance of each reference (optional:
                                                   // empty = unknown, pruned_ave then fails)
  // Each IMU's gyro noise densities (stage A's; optional: empty = unknown, noise_weighted then
  // fails). Registered estimators find them in WindowEvidence::densities.
  std::vector<ImuNoiseDensities> densities;
  MultiImuSeries imu;                               // measured rates of the whole track
  std::vector<core::Mat3> R_w_m_true;               // exact truth at imu.t_s
  double t_open_s = 0.0;                            // [s] start of the open loop (end of aided part)
  core::Mat3 R_w_m_open0 = core::Mat3::Identity();  // orientation the open loop starts from
  // Optional (score_against camera, section VI): the camera frames of the open loop, valid ones
  // only, on the IMU clock, ascending. Non-empty: every method is scored against these instead of
  // R_w_m_true (see RunStageC); empty: against the truth.
  std::vector<double> t_score_s;
  std::vector<core::Mat3> R_w_m_score;
  double score_period_s = 0.0;  // [s] camera frame period, needed with t_score_s
};

// What BAC's per-axis MSE of eq. (18) is computed from over the window.
enum class BacCriterion {
  kStageB,  // each IMU's stage-B orientation against the references (the paper)
  kReplay,  // each IMU integrated alone over the window from its first reference
};
inline constexpr std::array<BacCriterion, 2> kBacCriteria = {BacCriterion::kStageB, BacCriterion::kReplay};
// The name scenario files, the command line and the outputs use: "stage_b", "replay".
const char* ToString(BacCriterion criterion);

// BAC-2's IMUs from their spec: two different 0-based IMU numbers "i,j", or "" for none (spaces
// around the numbers are allowed). Throws std::invalid_argument saying what is wrong with the
// spec; whether the IMUs exist is the caller's check (RunStageC checks it too).
std::vector<int> ParseBac2Imus(const std::string& spec);
// The spec of ParseBac2Imus: "1,2", or "" for none.
std::string Bac2ImusToString(const std::vector<int>& imus);

// BAC's window p, one name everywhere (protocol.bac_window in scenarios, --bac-window on the
// command line, StageCOptions::bac_window, OnlineBacOptions::bac_window, WindowEvidence::bac_window)
// and this one check: empty when 1 <= p <= aided_references, else why not.
std::string BacWindowProblem(int p, int aided_references);
// The aided references a protocol of aided_s seconds at rate_hz guarantees stage C: floor(aided_s x
// rate_hz). The frame at the start is not counted: once the camera's time offset is applied it may
// precede the first IMU sample and be dropped.
int GuaranteedAidedReferences(double aided_s, double rate_hz);

struct StageCOptions {
  int bac_window = kDefaultBacWindow;  // p, in reference samples (eq. 18); checked by BacWindowProblem
  BacOptions bac;                      // condition-number limit
  BacCriterion criterion = BacCriterion::kStageB;
  std::vector<int> bac2_imus = {1, 2};  // 0-based IMUs of BAC-2; empty = no BAC-2
  std::vector<double> horizons_s;       // [s] scored horizons after t_open_s
  RateHold hold = kDefaultRateHold;     // rate between samples (open loop, replay)
  // [rad/s] a sample of the data stage C integrates (see RunStageC) that is not finite or exceeds
  // this on any axis refuses the track (kMaxAbsRateRadS, the limit stages A and B apply).
  double max_abs_rate_rad_s = kMaxAbsRateRadS;
};

struct StageCResult {
  std::vector<double> horizons_s;
  std::vector<double> t_scored_s;                          // [s] when each horizon was scored
  std::map<std::string, std::vector<double>> angle_rad;    // method -> |Log(R_ref^T R_est)|
  std::map<std::string, std::vector<core::Vec3>> error_m;  // method -> Log(R_ref^T R_est)
  BacChoice bac, bac2, oracle;                             // bac2 in the subset's IMU numbering
  std::vector<int> bac2_imus;
  // Methods that cannot be scored on this track: name -> reason. A registered estimator
  // (estimator_registry.h) that cannot be built, or any method whose orientation error is not
  // finite at some horizon. They are not in angle_rad / error_m: no angle there is non-finite.
  std::map<std::string, std::string> failed_methods;
};

// The window's per-axis MSE of each IMU for BAC's criterion (eq. 16-18).
Eigen::MatrixXd CriterionMse(const StageCInput& in, const StageCOptions& opt);

// The oracle's per-axis MSE: each IMU replayed alone over the same time span from the exact
// orientation, against the exact truth at every IMU sample (no reference noise).
Eigen::MatrixXd OracleMse(const StageCInput& in, const StageCOptions& opt);

// Runs the methods bac, bac2, ave, imu0..imu<N-1>, oracle (BAC with the oracle's choice), every
// registered estimator (hybrids, baselines, plug-ins; a failing one is left out and named) and
// every registered streaming estimator (streaming.h: given the track from the first reference
// on, its fused rate integrated with the identity map; StreamOpenLoopRates) open loop
// from R_w_m_open0 at t_open_s and scores them at every horizon h. Against the truth (no score
// frames): at t_open + h, R_ref interpolated on SO(3) between the IMU samples. Against the camera:
// at the time t_j of the score frame nearest to t_open + h, R_ref = R_w_m_score[j], R_est
// integrated to t_j exactly; the frame must lie within half a frame period of t_open + h, or
// within one period when the frame there was not measured (one dropped frame). Throws
// std::invalid_argument naming the horizon when no frame is that close ("camera lost the screen
// in the open loop"), so a runner can exclude the track.
//
// The rule for implausible data (issue 23): every IMU sample stage C integrates, from the sample
// at or before the first reference (the streaming estimators; BAC's window for the replay
// criterion and the oracle lies within) to the one after the last
// scored time (the linear hold reads it), on every IMU, must be finite and within
// opt.max_abs_rate_rad_s on every axis; a sample that is not refuses the whole track with
// std::invalid_argument naming the IMU, axis, sample, time and value ("stage C: rate of IMU 1 axis
// x at sample 1201 (t = 6.005 s) is 1e+200 rad/s ..."), as stage B refuses its aided part: the
// methods are compared on the same data or not at all, so a runner excludes the track with that
// reason and `fuse` refuses it. Likewise a scoring reference (truth or score frame) or the start
// orientation that is not a finite rotation. A method whose error still comes out non-finite is
// listed in failed_methods with the horizon, never scored as NaN.
StageCResult RunStageC(const StageCInput& in, const StageCOptions& opt);

// The score frame used for the time t_s under the rule above: the index into t_frames_s, or -1
// when no frame lies within one period. Only frames in [t_min_s, t_max_s] are considered (the
// open loop's span of IMU data).
int NearestScoreFrame(const std::vector<double>& t_frames_s, double period_s, double t_s, double t_min_s,
                      double t_max_s);

// The exact orientation at t_s, interpolated on SO(3) between the samples (t_samples_s, R) that
// enclose it. Throws when t_s lies outside the samples.
core::Mat3 InterpolateRotation(const std::vector<double>& t_samples_s, const std::vector<core::Mat3>& R, double t_s);

// The horizons every track is tested and reported at [s]: 0.25, 0.5, 1, 1.5, 2, 2.5, 3, 4, 5.
const std::vector<double>& StandardHorizons();

// Horizons 0, step, 2 step, ... up to `length_s`, plus each of `extra_s` within it, sorted.
std::vector<double> HorizonGrid(double length_s, double step_s, const std::vector<double>& extra_s);

}  // namespace bacsim::fusion
