// Stages B and C on a dataset folder's track with a stage-A calibration: what `bacsim fuse` runs,
// and what a library user calls to get BAC, AVE and the single IMUs on a recording.
#pragma once

#include <string>
#include <vector>

#include "bacsim/data/dataset.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/fusion/track_fusion.h"
#include "bacsim/pipeline/fuse.h"

namespace bacsim::pipeline {

struct FuseOptions {
  double aided_s = fusion::kDefaultAidedS;         // [s] from the first IMU sample: camera-aided part (stage B)
  double open_loop_s = fusion::kDefaultOpenLoopS;  // [s] scored open loop after it (clipped to the data)
  double ref_sigma_deg =
      fusion::kDefaultRefSigmaDeg;  // [deg] per-axis 1-sigma of references without their own covariance
  // Stage B's weighting of the references; fixed: every frame the recording's one sigma
  // (attitude0/sensor.yaml sigma_rad), else ref_sigma_deg.
  fusion::ReferenceWeighting reference_weighting = fusion::kDefaultReferenceWeighting;
  fusion::ScoreAgainst score_against = fusion::ScoreAgainst::kTruth;  // ground truth | camera poses (section VI)
  fusion::StageCOptions stage_c;                                      // window, condition limit, criterion, BAC-2 IMUs
};

// Throws std::invalid_argument starting "fuse: " when the calibration and the dataset disagree
// (IMU count), the aided part holds too few valid references, the open loop is shorter than one
// horizon step, or (score_against camera) a horizon has no valid camera pose within one frame
// period.
fusion::TrackFusionResult FuseDataset(const data::Dataset& dataset, const fusion::StageAResult& calib,
                                      const FuseOptions& options);

// The self-check of a fused dataset: evaluate's (evaluate.h, CheckScores) on its one window,
// judged against the sigma stage B weighed the frames by (the fixed one under `fixed`, as
// FuseDataset weighs them; else the stated median) and the calibration's noisiest IMU. The
// reasons the scores cannot be right; empty: they can.
std::vector<std::string> SelfCheckFusedDataset(const data::Dataset& dataset, const fusion::StageAResult& calib,
                                               const FuseOptions& options, const ScoredTrack& scored);

}  // namespace bacsim::pipeline
