// Stages B and C on one track: what every Monte Carlo track runs after simulation, and what
// `bacsim fuse` runs on a dataset folder (EuRoC layout, data/dataset.h) with a stage-A calibration.
#pragma once

#include <string>
#include <vector>

#include "bacsim/experiments/results.h"
#include "bacsim/experiments/stage_c.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/data/dataset.h"

namespace bacsim::experiments {

struct ScoredTrack {
  TrackScores scores;                 // errors against the truth or the camera (ScoreTrack)
  StageCResult stage_c;
  fusion::StageBResult stage_b;
  std::vector<TypicalTrackRow> rows;  // Fig. 4 material: stage-B per-axis errors, open-loop errors
};

// Stage B over the references (all within the aided part), then stage C from the last reference
// on, scored at horizons every 0.05 s (plus the test horizons) up to open_loop_s, clipped to the
// data. `options.horizons_s` is filled here.
// Without score frames the open loop starts from the true orientation at the last reference and
// is scored against the track's truth. With score frames (score_against camera, section VI: the
// camera's valid frames, IMU clock, ascending, e.g. the whole track's; those before the open loop
// are ignored) it starts from the last reference itself, as a real experiment must, and is scored
// against the frames by RunStageC's nearest-frame rule; `frame_period_s` is the camera's period.
ScoredTrack ScoreTrack(const data::Track& track, const std::vector<fusion::OrientationReference>& refs,
                       const std::vector<fusion::GyroCalibration>& calibs,
                       const std::vector<fusion::ImuNoiseDensities>& densities, StageCOptions options,
                       double aided_end_s, double open_loop_s, int track_index,
                       const std::vector<fusion::OrientationReference>& score_frames = {},
                       double frame_period_s = 0.0);

// The horizons the runner tests and reports on, always on the scored grid.
const std::vector<double>& TestHorizons();

struct FuseOptions {
  double aided_s = 10.0;        // [s] from the first IMU sample: camera-aided part (stage B)
  double open_loop_s = 5.0;     // [s] scored open loop after it (clipped to the data)
  double ref_sigma_deg = 0.05;  // [deg] per-axis 1-sigma of the camera references
  std::string score_against = "truth";  // "truth" (ground truth) | "camera" (cam0 poses, section VI)
  StageCOptions stage_c;        // window, condition limit, criterion, BAC-2 IMUs
};

// Throws std::invalid_argument when the calibration and the dataset disagree (IMU count), the
// aided part holds too few valid references, the open loop is shorter than one horizon step, or
// (score_against camera) a horizon has no valid camera pose within one frame period.
ScoredTrack FuseDataset(const data::Dataset& data, const fusion::StageAResult& calib, const FuseOptions& options);

}  // namespace bacsim::experiments
