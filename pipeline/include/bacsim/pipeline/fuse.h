// Stages B and C of one track as an experiment scores it: fusion::FuseTrack (the pipeline),
// turned into the per-track result rows (TrackScores) and the Fig. 4 material of results.h.
#pragma once

#include <vector>

#include "bacsim/data/track.h"
#include "bacsim/results/results.h"
#include "bacsim/fusion/track_fusion.h"

namespace bacsim::pipeline {

struct ScoredTrack {
  results::TrackScores scores;  // errors against the truth or the camera
  fusion::StageCResult stage_c;
  fusion::StageBResult stage_b;
  std::vector<results::TypicalTrackRow> rows;     // Fig. 4 material: stage-B per-axis errors, open-loop errors
  fusion::StageClock stage_b_time, stage_c_time;  // fusion::TrackFusionResult's
};

// The scores and rows of a fused track, numbered track_index.
ScoredTrack ScoredTrackOf(fusion::TrackFusionResult fused, int track_index);

// fusion::FuseTrack on a simulated track (measured rates, truth) with aided part up to
// aided_end_s, then ScoredTrackOf. frame_period_s: the camera's period (with score frames);
// reference: stage B's reference weighting.
ScoredTrack ScoreTrack(const data::Track& track, const std::vector<fusion::OrientationReference>& refs,
                       const std::vector<fusion::GyroCalibration>& calibs,
                       const std::vector<fusion::ImuNoiseDensities>& densities, const fusion::StageCOptions& options,
                       double aided_end_s, double open_loop_s, int track_index,
                       const std::vector<fusion::OrientationReference>& score_frames = {}, double frame_period_s = 0.0,
                       const fusion::ReferenceWeightingOptions& reference = {});

// The horizons the runner tests and reports on, always on the scored grid.
inline const std::vector<double>& TestHorizons() { return fusion::StandardHorizons(); }

}  // namespace bacsim::pipeline
