// The paper's protocol on a recording (real, or written by a simulator in the same layout):
// one clock model per recording, stage A on a calibration recording or segment, then windows of
// aided (stage B) + open loop (stage C) over the whole recording, every method scored against the
// ground truth where the recording has one, else against its reference, a self-check of the
// scores, summarised and reported as `bacsim run` does.
//
// Clocks. imu0's clock is the time base. Every other stream (each IMU, the reference, the ground
// truth) has one offset to it, t_stream = t_imu0 + offset, declared (an option, else
// `time_offset_s` in the stream's sensor.yaml) or estimated, and that one offset is applied
// wherever the stream is used (aiding, scoring, stage A, the figures):
// - an IMU: gyro-gyro speed correlation against imu0 on its own stamps; its rates are then
//   linearly interpolated onto imu0's stamps (offset removed) over the span all IMUs cover. An
//   IMU whose estimate is refused (peak below min_correlation, at the edge of the search,
//   ambiguous) is left out with a warning naming it, its peak and the reason, unless
//   require_all_imus (then it is an error); the rest are evaluated under their own numbers.
// - the reference: its interval speeds against the aligned IMUs, then refined on the vectors.
// - the ground truth: when it is the reference (state_groundtruth_estimate0 as the only
//   orientation source) it has the reference's offset, one for both; otherwise its own,
//   estimated against the aligned IMUs as the reference is.
// All searches are centred on 0 (the files of one recording carry stamps of roughly one epoch)
// with the options' half-width.
//
// Windows. Tiled from the start of the data, or, with a calibration segment, before the segment
// (if one fits) and from the segment's end on, so that no window overlaps stage A's data. Each
// window's IMU slice covers its first and last reference (one sample beyond when a stamp falls
// between samples), its aided part ends at the first IMU sample at or after its last reference,
// and references within 1 ns of a window bound belong to it: so a window holds the same
// references whatever the offsets do to their stamps.
//
// Self-check (CheckScores): scores that cannot be right are not a verdict. Per window:
// - start: the rotation of the scoring source (truth, else the reference) from the window's
//   first aided reference to its last, against stage B's estimate of the same rotation (stage B
//   has just aligned to the reference there), must be within kStartSigmas sigma of the two
//   sources' noise (the sigma stage B weighed the reference by, or stage B's measured residual
//   when larger);
//   a constant frame difference of the world cancels, a clock or body-frame difference does not.
// - fit: stage B's residuals against the references, per axis, within kFitSigmas of the sigma
//   stage B weighed them by (the gyros follow the reference while aided): the fixed sigma under
//   `fixed` weighting, else the reference's stated one.
// - growth: the best method's open-loop error at the last horizon within what the IMUs can do:
//   kGrowthSigmas x the angle random walk and a bias error of kGrowthBiasRadS, plus
//   kGrowthScale of the angle turned.
// The median over the windows is compared, so one bad window does not decide. A failed check
// fills EvaluateResult::suspect (what is inconsistent and the likely causes: clock, units,
// frames) and withholds every verdict; the CLI exits 3 unless --accept-suspect.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "bacsim/pipeline/fuse.h"
#include "bacsim/results/results.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/data/dataset.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/data/track.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::pipeline {

// The clock of one stream: t_stream = t_imu0 + offset_s.
struct StreamClock {
  std::string stream;      // imu0, imu1, ..., "reference", "ground_truth"
  std::string file;        // its data.csv
  std::string how;         // "time base" | "estimated" | "declared (option)" | "declared (sensor.yaml)"
                           // | "the reference's (one source)"
  double offset_s = 0.0;   // [s]
  bool estimated = false;  // estimate holds the peak quality
  data::TimeOffsetEstimate estimate;
  std::string Describe() const;  // one line: offset in ms, how, peak and second-peak ratio
};

// An IMU of the recording that is not evaluated, and why.
struct LeftOutImu {
  std::string name;
  double peak_correlation = 0.0;  // [-] of its offset estimate, NaN when the search gave none
  std::string reason;
};

struct ClockOptions {
  data::TimeOffsetOptions sync;  // search; min_peak_correlation: an IMU below it is left out
  // Declared offsets [s] by stream name (imuK, reference, ground_truth), t_stream = t_imu0 +
  // offset; they come before a sensor.yaml's time_offset_s, which comes before the estimate.
  std::map<std::string, double> declared_s;
  bool require_all_imus = false;  // an IMU that cannot be synchronised is an error, not left out
};

struct SyncedRecording {
  data::Track track;  // imu_names, t_imu_s (imu0 clock), w_meas (the evaluated IMUs on it), R_w_m
                      // (truth or the reference interpolated: see has_truth)
  std::vector<fusion::OrientationReference> refs;  // valid reference samples on imu0's clock
  double reference_period_s = 0.0;                 // [s] median spacing of the reference
  bool has_truth = false;
  bool truth_is_reference = false;  // the ground truth is the only orientation source
  // Per IMU of the recording (left-out ones included, K = 0: zero): t_imuK = t_imu0 + offset.
  std::vector<data::TimeOffsetEstimate> imu_offsets;
  data::TimeOffsetEstimate reference_offset;     // t_ref = t_imu0 + offset
  data::TimeOffsetEstimate ground_truth_offset;  // t_gt = t_imu0 + offset (has_truth)
  std::vector<StreamClock> clocks;  // every stream of the recording: imu0, imu1, ..., reference, ground_truth
  std::vector<int> imu_index;       // the recording's index of each evaluated IMU (track order)
  std::vector<LeftOutImu> left_out;
  std::vector<std::string> warnings;  // left-out IMUs, the reader's warnings
};

// Offsets and the common series. sigma_default_rad is the reference's per-axis 1-sigma where the
// file gives neither covariances nor sigma_rad. Throws std::invalid_argument with the likely cause:
// no reference, a reference that never overlaps the IMUs, an offset peak at the edge of the search
// or ambiguous, a reference that does not fit the gyros (naming a quaternion order x, y, z, w when
// that order fits), an IMU that cannot be synchronised under require_all_imus, fewer than one IMU.
SyncedRecording SyncRecording(const data::Recording& rec, const ClockOptions& clocks, double sigma_default_rad);

// The static segment of a recording and the gyro white-noise densities read off it.
struct StaticNoiseEstimate {
  bool found = false;
  double t0_s = 0.0, t1_s = 0.0;  // [s] the longest still segment on imu0's clock
  // [rad/s/sqrt(Hz)] per IMU and axis: noise::WhiteNoiseDensity of the IMU's own samples (its own
  // clock and rate, not resampled) over the segment.
  std::vector<Eigen::Vector3d> density;
};

// Still: 1 s blocks of imu0 in which every axis's standard deviation is below 0.01 rad/s and the
// mean rate below 0.1 rad/s (a gyro bias, no rotation); the longest run of such blocks if it lasts
// min_static_s or more. imu_offsets_s[K]: t_imuK = t_imu0 + offset.
StaticNoiseEstimate EstimateStaticNoise(const data::Recording& rec, const std::vector<double>& imu_offsets_s,
                                        double min_static_s = 5.0);

struct EvaluateOptions {
  double aided_s = fusion::kDefaultAidedS;         // [s] stage-B part of each window
  double open_loop_s = fusion::kDefaultOpenLoopS;  // [s] scored open loop after it
  double stride_s = 0.0;                           // [s] between window starts; 0 = aided_s + open_loop_s (disjoint)
  double ref_sigma_deg = fusion::kDefaultRefSigmaDeg;  // [deg] reference 1-sigma where the recording gives none
  // Stage B's weighting of the references; fixed: every frame the recording's one sigma
  // (sigma_rad), else ref_sigma_deg. Stage A weighs each frame by its stated covariance.
  fusion::ReferenceWeighting reference_weighting = fusion::kDefaultReferenceWeighting;
  // Stage A's gyro noise, per IMU, the first available of: these options (all IMUs), the IMU's
  // sensor.yaml, the Allan estimate over a still segment of >= static_min_s (white noise only:
  // the random walk needs a far longer record), the defaults of fusion::ImuNoiseDensities with a
  // warning. Stage A's covariance is rescaled by its chi2/dof outside [0.5, 2] with a warning
  // (fusion::ScaleStageACovariance).
  double gyro_noise_density = 0.0;  // [rad/s/sqrt(Hz)] 0 = not given
  double gyro_random_walk = 0.0;    // [rad/s^2/sqrt(Hz)] 0 = not given
  double static_min_s = 5.0;        // [s]
  // Stage A: a calibration file (bacsim calibrate), else a calibration recording, else a segment
  // [begin, end) of this recording in seconds from its start (windows overlapping it are
  // skipped), else the whole recording (reported as optimistic).
  std::string calib_file;
  std::string calibration_dir;
  double calibration_begin_s = std::numeric_limits<double>::quiet_NaN();
  double calibration_end_s = std::numeric_limits<double>::quiet_NaN();
  ClockOptions clocks;  // search centred on 0 unless set
  fusion::StageCOptions stage_c;
  bool bac2_given = false;  // stage_c.bac2_imus set by the user (else {1, 2} when >= 3 IMUs)
  uint64_t seed = 1;        // bootstrap seed of the summary
  // The format of the recording and its calibration recording (data/recording_source.h): a
  // format's name, or data::kAutoFormat (each detected).
  std::string format = data::kAutoFormat;
  // Called with each line worth printing as soon as it is known (what each recording read holds,
  // its damage, its clocks), so that it is seen even when a later step refuses the recording.
  std::function<void(const std::string&)> progress;
};

// The self-check's bounds (see the header comment).
inline constexpr double kStartSigmas = 5.0;      // [sigma] relative rotation at the open-loop start
inline constexpr double kFitSigmas = 10.0;       // [sigma] stage B's residual RMS per axis
inline constexpr double kGrowthSigmas = 5.0;     // [sigma] angle random walk
inline constexpr double kGrowthBiasRadS = 0.01;  // [rad/s] bias error allowed in the open loop
inline constexpr double kGrowthScale = 0.05;     // [-] share of the angle turned

// [rad] The growth bound, what the IMUs can do over h_s seconds from a start whose two sources
// differ by start_sigma_rad per axis: kStartSigmas sqrt(3) start_sigma_rad + sqrt(3) (kGrowthSigmas
// max_noise_density sqrt(h_s) + kGrowthBiasRadS h_s) + kGrowthScale turned_rad.
double GrowthBound(double start_sigma_rad, double max_noise_density, double h_s, double turned_rad);

// What the self-check looks at in one scored window.
struct WindowCheck {
  double start_rad = 0.0;         // [rad] |Log| of (source rotation)^T (stage B rotation) over the aided part
  double start_sigma_rad = 0.0;   // [rad] per-axis 1-sigma of that difference
  double fit_ratio = 0.0;         // [-] stage B's residual RMS per axis / CheckContext::ref_sigma_rad
  double growth_rad = 0.0;        // [rad] the best method's error at the last horizon
  double growth_bound_rad = 0.0;  // [rad] what the IMUs can do by then
};

// What the self-check knows of the sources besides a fused track.
struct CheckContext {
  bool has_truth = false;      // scored against a truth held in the track's R_w_m, else the reference
  double ref_sigma_rad = 0.0;  // [rad] per-axis 1-sigma stage B weighed the references by (fixed, or the stated median)
  double truth_sigma_rad = 0.0;    // [rad] per-axis 1-sigma of the scoring source
  double max_noise_density = 0.0;  // [rad/s/sqrt(Hz)] the noisiest IMU's gyro white noise
};

// The median stated per-axis 1-sigma of references, sqrt(trace(cov) / 3).
double StatedSigma(const std::vector<fusion::OrientationReference>& refs);

// The self-check's view of one fused track (track: its IMU samples and, with has_truth, the truth).
WindowCheck CheckFusedTrack(const ScoredTrack& st, const data::Track& track, const CheckContext& context);

// The reasons the windows' scores cannot be right (empty: they can). score_source names what the
// scores are against ("ground truth", "reference").
std::vector<std::string> CheckScores(const std::vector<WindowCheck>& windows, const std::string& score_source);

// What an evaluation was, in words, for the CLI and summary.json's metadata (the same text).
struct EvaluateDescription {
  std::string imus;                      // how many IMUs the recording has
  std::string score_against;             // what the windows are scored against
  std::string stage_a;                   // where stage A came from
  std::string windows;                   // "N of A s aided + O s open loop, stride S s"
  std::string evaluated_imus;            // their names, space separated
  std::string still_segment;             // empty: none found
  std::vector<std::string> gyro_noise;   // per IMU of the recording: density, source, Allan
  std::vector<std::string> stage_a_fit;  // per evaluated IMU: chi2/dof, sigmas; empty with --calib
  std::string bac;                       // empty: BAC applies
};

struct EvaluateResult {
  SyncedRecording synced;
  std::vector<results::TrackScores> windows;
  results::ExperimentSummary summary;
  EvaluateDescription description;
  std::map<std::string, std::string> metadata;  // summary.json's: description's text and the rest
  std::vector<std::string> warnings;            // also printed by the CLI
  StaticNoiseEstimate static_noise;
  std::vector<fusion::ImuNoiseDensities> densities;  // what stage A used, per IMU
  std::vector<std::string> density_source;           // per IMU: option | sensor.yaml | allan | default
  fusion::StageAResult stage_a;                      // covariance rescaled as above (not for --calib)
  // The self-check's findings: why the scores cannot be right (one sentence each, with the likely
  // causes). Not empty: summary's verdicts are withheld for them, and the CLI exits 3 unless
  // --accept-suspect.
  std::vector<std::string> suspect;
  std::vector<WindowCheck> checks;  // per scored window
};

// Stage A on a whole recording with evaluate's clock model and noise policy (what `bacsim
// calibrate` does on a recording that is not a simulated dataset): read (reported through
// options.progress), clocks, noise densities, stage A, the covariance rescaled by chi2/dof. Throws
// as EvaluateRecording does; writes nothing.
struct RecordingCalibration {
  data::Recording recording;
  SyncedRecording synced;
  fusion::StageAResult stage_a;  // for synced.imu_index, in that order
  std::vector<std::string> warnings;
  std::vector<std::string> problems;  // fusion::StageAProblems: why it cannot be trusted
};
RecordingCalibration CalibrateRecording(const std::string& dataset_dir, const EvaluateOptions& options);

// The calibration files of a stage-A result for the evaluated IMUs of a recording: calib.yaml
// (+ its bias CSV) at calib_path, Kalibr's results layout at <stem>-imu.yaml beside it.
void WriteRecordingCalibration(const data::Recording& rec, const SyncedRecording& synced,
                               const fusion::StageAResult& stage_a, const std::string& calib_path);
// Kalibr's view of stage A on a simulated dataset, <stem>-imu.yaml and <stem>-camchain-imucam.yaml:
// the densities, C, bias and R_m_i stage A found; rates, accelerometer densities and positions
// from the dataset; the camera's offset as the dataset states it (stage A does not estimate it).
void WriteDatasetKalibrView(const data::Dataset& data, const fusion::StageAResult& stage_a, const std::string& stem);

// Everything is computed before the first file is written to out_dir; bad input throws
// std::invalid_argument / std::runtime_error naming what is wrong and leaves out_dir untouched.
EvaluateResult EvaluateRecording(const std::string& dataset_dir, const std::string& out_dir,
                                 const EvaluateOptions& options);

}  // namespace bacsim::pipeline
