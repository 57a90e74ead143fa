#include "bacsim/pipeline/fuse.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "bacsim/core/number_text.h"

namespace bacsim::pipeline {

ScoredTrack ScoredTrackOf(fusion::TrackFusionResult fused, int track_index) {
  ScoredTrack r;
  r.stage_b = std::move(fused.stage_b);
  r.stage_c = std::move(fused.stage_c);
  r.stage_b_time = fused.stage_b_time;
  r.stage_c_time = fused.stage_c_time;
  const int n = static_cast<int>(r.stage_b.imus.size());
  r.scores.track = track_index;
  r.scores.horizons_s = r.stage_c.horizons_s;
  r.scores.angle_rad = r.stage_c.angle_rad;
  r.scores.bac_imu = r.stage_c.bac.imu_of_axis;
  r.scores.oracle_imu = r.stage_c.oracle.imu_of_axis;
  r.scores.bac_fallback = r.stage_c.bac.fallback;
  r.scores.bac_condition = r.stage_c.bac.condition;
  r.scores.stage_b_chi2_dof = fused.stage_b_chi2_dof;
  for (size_t q = 0; q < r.stage_b.t_ref_s.size(); ++q)
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        r.rows.push_back(
            {r.stage_b.t_ref_s[q], "aided", "e_imu" + std::to_string(i) + "_" + "xyz"[a], r.stage_b.imus[i].e_i[q](a)});
  for (int a = 0; a < 3; ++a)
    r.rows.push_back({fused.t_open_s, "aided", std::string("bac_chosen_") + "xyz"[a],
                      static_cast<double>(r.stage_c.bac.imu_of_axis[a])});
  for (const auto& [method, ang] : r.stage_c.angle_rad)
    for (size_t h = 0; h < r.stage_c.horizons_s.size(); ++h)
      r.rows.push_back({r.stage_c.t_scored_s[h], "open_loop", method + "_angle", ang[h]});
  return r;
}

ScoredTrack ScoreTrack(const data::Track& t, const std::vector<fusion::OrientationReference>& refs,
                       const std::vector<fusion::GyroCalibration>& calibs,
                       const std::vector<fusion::ImuNoiseDensities>& densities, const fusion::StageCOptions& options,
                       double aided_end_s, double open_loop_s, int track_index,
                       const std::vector<fusion::OrientationReference>& score_frames, double frame_period_s,
                       const fusion::ReferenceWeightingOptions& reference) {
  fusion::TrackFusionOptions f_opt;
  f_opt.aided_end_s = aided_end_s;
  f_opt.open_loop_s = open_loop_s;
  f_opt.stage_c = options;
  f_opt.frame_period_s = frame_period_s;
  f_opt.reference = reference;
  return ScoredTrackOf(fusion::FuseTrack(t.w_meas, t.R_w_m, refs, calibs, densities, f_opt, score_frames), track_index);
}

}  // namespace bacsim::pipeline
