// The paper's protocol on a recording (real, or written by a simulator in the same layout):
// clocks aligned per recording, stage A on a calibration recording or segment, then windows of
// aided (stage B) + open loop (stage C) over the whole recording, every method scored against the
// ground truth where the recording has one, else against its reference, summarised and reported
// as `bacsim run` does.
//
// Clocks. imu0's clock is the time base. Each further IMU's offset to it (t_imuK = t_imu0 + d_K)
// comes from gyro-gyro speed correlation on its own stamps; its rates are then linearly
// interpolated onto imu0's stamps (d_K removed) over the span all IMUs cover, gaps included. The
// reference's offset (t_ref = t_imu0 + d_ref) comes from the reference's interval speeds against
// the aligned IMUs. Ground truth is taken to be on imu0's clock. All searches are centred on 0
// (the files of one recording carry stamps of roughly one epoch) with the options' half-width.
//
// Windows. Each window's IMU slice covers its first and last reference (one sample beyond when a
// stamp falls between samples), its aided part ends at the first IMU sample at or after its last
// reference, and references within 1 ns of a window bound belong to it: so a window holds the
// same references whatever the offsets do to their stamps.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bacsim/experiments/fuse.h"
#include "bacsim/experiments/results.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/data/track.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::experiments {

struct SyncedRecording {
  data::Track track;  // imu_names, t_imu_s (imu0 clock), w_meas (all IMUs on it), R_w_m (truth or
                     // the reference interpolated: see has_truth)
  std::vector<fusion::OrientationReference> refs;  // valid reference samples on imu0's clock
  double reference_period_s = 0.0;                 // [s] median spacing of the reference
  bool has_truth = false;
  std::vector<data::TimeOffsetEstimate> imu_offsets;  // [K] t_imuK = t_imu0 + offset (K = 0: zero)
  data::TimeOffsetEstimate reference_offset;          // t_ref = t_imu0 + offset
};

// Offsets and the common series. sigma_default_rad is the reference's per-axis 1-sigma where the
// file gives neither covariances nor sigma_rad. Throws std::invalid_argument with the likely cause:
// no reference, a reference that never overlaps the IMUs, an offset peak at the edge of the search
// or ambiguous, a reference that does not fit the gyros (naming a quaternion order x, y, z, w when
// that order fits).
SyncedRecording SyncRecording(const data::Recording& rec, const data::TimeOffsetOptions& sync,
                              double sigma_default_rad);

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
  double aided_s = fusion::kDefaultAidedS;        // [s] stage-B part of each window
  double open_loop_s = fusion::kDefaultOpenLoopS;  // [s] scored open loop after it
  double stride_s = 0.0;      // [s] between window starts; 0 = aided_s + open_loop_s (disjoint)
  double ref_sigma_deg = fusion::kDefaultRefSigmaDeg;  // [deg] reference 1-sigma where the recording gives none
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
  data::TimeOffsetOptions sync;  // center 0 unless set
  fusion::StageCOptions stage_c;
  bool bac2_given = false;      // stage_c.bac2_imus set by the user (else {1, 2} when >= 3 IMUs)
  uint64_t seed = 1;            // bootstrap seed of the summary
};

struct EvaluateResult {
  SyncedRecording synced;
  std::vector<TrackScores> windows;
  ExperimentSummary summary;
  std::map<std::string, std::string> metadata;
  std::vector<std::string> warnings;  // also printed by the CLI
  StaticNoiseEstimate static_noise;
  std::vector<fusion::ImuNoiseDensities> densities;  // what stage A used, per IMU
  std::vector<std::string> density_source;           // per IMU: option | sensor.yaml | allan | default
  fusion::StageAResult stage_a;                      // covariance rescaled as above (not for --calib)
  // The self-check's findings: why the scores cannot be right (one sentence each, with the likely
  // causes). Not empty: summary's verdicts are withheld for them, and the CLI exits 3 unless
  // --accept-suspect.
  std::vector<std::string> suspect;
};

// Everything is computed before the first file is written to out_dir; bad input throws
// std::invalid_argument / std::runtime_error naming what is wrong and leaves out_dir untouched.
EvaluateResult EvaluateRecording(const std::string& dataset_dir, const std::string& out_dir,
                                 const EvaluateOptions& options);

}  // namespace bacsim::experiments
