// `bacsim fuse --online`: one streaming estimator (fusion/streaming.h) run over a recording or a
// simulated dataset as a live system runs it, the fused orientation written per IMU sample.
//
// Causal. The IMU samples are given one at a time in time order, each reference frame right after
// the first IMU sample at or after its time (the order StreamOpenLoopRates uses), references only
// up to aided_end = first IMU sample + aided_s; the row of sample k is written once sample k and
// the frames up to it are in, from nothing later. The estimator's context is built before the
// stream starts from what a live system has then: stage A's calibration file (its C, R_m_i, noise
// densities and its last bias estimate, FinalBiases; no batch stage B over the aided part),
// BAC's window p, the hold and the condition limit, and times that come from the protocol, not
// from the data: t_first_ref_s = t_window_s = the first IMU sample, t_open_s = aided_end. Its
// window evidence holds no window MSE and no BAC choice (those are the batch's, made at the end
// of the aided part). bac_online is thus given every reference and chooses on the last p frames'
// drift since the first one (its trackers anchored there); the batch run anchors at the p-th last
// reference, which a stream cannot know before references stop.
//
// The orientation written: before the first reference, the fused rate integrated from the
// identity at the first sample (phase "unreferenced": a live system has no world orientation yet;
// left out of the TUM file); at each reference the orientation is reset to that reference and
// integrated with the estimator's fused rate from there (phase "aided" up to aided_end); after
// aided_end references stop and it is open loop from the last reference (phase "open_loop").
// Between two rate samples the integration is IntegrateToTimes' (the hold's midpoint rule on the
// fused-rate series), so every row after the last reference equals IntegrateToTimes of the
// identity map over StreamOpenLoopRates' series from the last reference, to rounding.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "bacsim/data/dataset.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/fusion/streaming.h"

namespace bacsim::pipeline {

// What a live system is given, all on imu0's clock.
struct OnlineStream {
  fusion::MultiImuSeries imu;                      // every IMU sample, [w_1; ...; w_N]
  std::vector<fusion::OrientationReference> refs;  // every valid reference, ascending
  std::vector<core::Mat3> truth;                   // at imu.t_s (scoring only, never streamed); empty: none
  std::string truth_name;                          // "simulator truth" | "ground truth" (with truth)
  int64_t epoch_ns = 0;                            // absolute stamp of t = 0 (the TUM file's stamps)
};

struct OnlineOptions {
  std::string method = fusion::kDefaultOnlineMethod;  // a registered streaming estimator
  double aided_s = fusion::kDefaultAidedS;            // [s] from the first IMU sample: references given up to there
  int bac_window = fusion::kDefaultBacWindow;         // p (bac_online)
  fusion::BacOptions bac;                             // condition-number limit (bac_online)
  fusion::RateHold hold = fusion::kDefaultRateHold;
};

enum class OnlinePhase { kUnreferenced, kAided, kOpenLoop };
// "unreferenced", "aided", "open_loop": the CSV's phase column.
const char* ToString(OnlinePhase phase);

struct OnlineRow {
  double t_s = 0.0;                           // [s] the IMU sample
  core::Mat3 R_w_m = core::Mat3::Identity();  // fused Master orientation
  core::Vec3 w_m = core::Vec3::Zero();        // [rad/s] the estimator's fused Master rate at t_s
  OnlinePhase phase = OnlinePhase::kUnreferenced;
  double error_rad = 0.0;  // |Log(R_true^T R_w_m)| when the stream has a truth
};

struct OnlineResult {
  std::string method;
  std::vector<OnlineRow> rows;  // one per IMU sample
  bool has_truth = false;       // error_rad is filled
  int references_given = 0;
  double t_aided_end_s = 0.0;  // [s] first IMU sample + aided_s
  double t_last_ref_s = 0.0;   // [s] the last reference given (the open loop starts there)
  double stream_wall_s = 0.0;  // [s] wall time of the streaming loop (estimator + integration)
};

// The registered streaming estimator of that name. Throws std::invalid_argument "must be one of
// bac_online, ... (the streaming estimators), got 'NAME'" (the message of a choice option); for an
// affine method's name (bac, ave, imu0, mse_weighted, ...) it adds that an affine map is fixed at
// the end of the aided part and so is not a streaming estimator.
fusion::RegisteredStreamingEstimator FindStreamingEstimator(const std::string& name);
// "bac_online, kf_virtual_gyro, median_axes, ..." in name order.
std::string StreamingEstimatorNames();

// The stream of a simulated dataset: its IMU samples, its valid camera frames stamped on the IMU
// clock with their covariance (attitude0's, else ref_sigma_deg), the simulator's exact truth.
OnlineStream StreamOfDataset(const data::Dataset& dataset, double ref_sigma_deg);
// The stream of a recording read and synchronised as evaluate does (SyncRecording): the
// evaluated IMUs on imu0's clock, the references, the ground truth where it has one.
OnlineStream StreamOfRecording(const SyncedRecording& synced, int64_t epoch_ns);

// The context the estimator is made from, as the header comment says: calibs must be the
// stream's IMUs in order; calib holds their densities (default densities where it has none).
fusion::StreamContext OnlineContext(const fusion::StageAResult& calib, const OnlineStream& stream,
                                    const OnlineOptions& options);

// Streams the whole stream through the estimator. Throws std::invalid_argument when the
// calibration and the stream disagree in IMU count or the stream has fewer than 2 samples, and
// std::runtime_error "estimator 'NAME': ..." when the estimator does not apply to the rig (its
// factory returns nullptr), throws, or gives a rate that is not finite.
OnlineResult StreamFuse(const fusion::RegisteredStreamingEstimator& estimator, const fusion::StreamContext& context,
                        const OnlineStream& stream, const OnlineOptions& options);

// The self-check of a streamed fusion: evaluate's (evaluate.h) on what a stream has.
// - spans (evaluate's fit): the aided part cut into spans from a reference to the first one at
//   least kOnlineCheckSpanS later; in each, the calibrated IMUs' rates (the stream through
//   kOnlineCheckRates, each IMU corrected by the calibration and its fixed biases; rates linear
//   between rows) integrated from the span's first reference, against each reference in it. The
//   errors' residual after a straight line per axis (the anchor frame's error and a constant bias
//   error) must stay within kFitSigmas of the references' stated per-axis 1-sigma (median over
//   the spans). A wrong clock offset, a reference of another body frame, rates in other units or
//   a calibration of another rig show here, with or without a truth. Not the estimator's own
//   rate: one that tracks biases against the references absorbs part of a wrong clock while aided.
// - open loop (evaluate's growth): the estimator's error at the last of kOnlineCheckHorizonsS the
//   open loop reaches, against the truth, else against the first reference at or after that time
//   (the row carried to its time by its rate), within evaluate's bound of what the IMUs can do
//   (kStartSigmas sigma of the two ends' noise per axis, kGrowthSigmas sigma of the noisiest
//   IMU's angle random walk, a bias error of kGrowthBiasRadS, kGrowthScale of the angle turned).
// A check over its limit is a reason the results cannot be right (reasons; empty: they can).
inline constexpr double kOnlineCheckSpanS = 1.0;  // [s]
inline constexpr const char* kOnlineCheckRates = "median_axes";
inline constexpr double kOnlineCheckHorizonsS[] = {0.5, 1.0, 2.0, 5.0};
struct OnlineCheck {
  int spans = 0;
  double span_ratio = std::numeric_limits<double>::quiet_NaN();    // [-] median residual / stated sigma
  double horizon_s = 0.0;                                          // [s] the open loop's horizon checked; 0: none
  double growth_ratio = std::numeric_limits<double>::quiet_NaN();  // [-] error / bound there
  std::vector<std::string> reasons;
};
// ref_sigma_rad: the references' per-axis 1-sigma (StatedSigma); max_noise_density: the noisiest
// IMU's gyro white noise [rad/s/sqrt(Hz)].
// calibrated: the stream through kOnlineCheckRates.
OnlineCheck CheckOnline(const OnlineResult& result, const OnlineResult& calibrated, const OnlineStream& stream,
                        double ref_sigma_rad, double max_noise_density);
// The same, streaming kOnlineCheckRates itself (with the context and options result was made with).
OnlineCheck CheckOnline(const OnlineResult& result, const OnlineStream& stream, const fusion::StreamContext& context,
                        const OnlineOptions& options, double ref_sigma_rad, double max_noise_density);

// The CSV text: header "time_s,phase,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s" (+ ",error_rad" with
// a truth), one row per IMU sample, numbers by core::ExactNumber, quaternion w >= 0.
std::string OnlineCsv(const OnlineResult& result);
// The TUM trajectory "stamp 0 0 0 qx qy qz qw" (stamp: integer ns of epoch_ns + t printed as
// seconds, the position unknown, so zero) of the referenced rows, for tools such as evo.
std::string OnlineTum(const OnlineResult& result, int64_t epoch_ns);
// OUT/fused_online.csv and OUT/fused_online.tum, written atomically (out_dir is created).
void WriteOnlineResult(const std::string& out_dir, const OnlineResult& result, int64_t epoch_ns);

}  // namespace bacsim::pipeline
