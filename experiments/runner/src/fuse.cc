#include "bacsim/experiments/fuse.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::experiments {

const std::vector<double>& TestHorizons() {
  static const std::vector<double> h = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};
  return h;
}

ScoredTrack ScoreTrack(const sim::Track& t, const std::vector<fusion::OrientationReference>& refs,
                       const std::vector<fusion::GyroCalibration>& calibs,
                       const std::vector<fusion::ImuNoiseDensities>& densities, StageCOptions options,
                       double aided_end_s, double open_loop_s, int track_index,
                       const std::vector<fusion::OrientationReference>& score_frames, double frame_period_s) {
  const int n = t.NumImus();
  if (static_cast<int>(calibs.size()) != n) {
    std::ostringstream os;
    os << "the calibration has " << calibs.size() << " IMUs but the track " << n;
    throw std::invalid_argument(os.str());
  }
  fusion::MultiImuSeries aided;
  int k_end = 0;
  while (k_end < t.NumImuSamples() && t.t_imu_s[k_end] <= aided_end_s + 1e-12) ++k_end;
  aided.t_s.assign(t.t_imu_s.begin(), t.t_imu_s.begin() + k_end);
  aided.w = t.w_meas.w.leftCols(k_end);

  ScoredTrack r;
  fusion::StageBOptions b_opt;
  b_opt.solve.num_threads = 1;  // tracks run in parallel already
  b_opt.solve.rate_hold = options.hold;
  r.stage_b = fusion::TrackStageB(aided, refs, calibs, densities, b_opt);

  StageCInput in;
  in.calibs = calibs;
  in.biases = r.stage_b.FinalBiases();
  in.t_ref_s = r.stage_b.t_ref_s;
  in.R_w_m_ref = r.stage_b.R_w_m_ref;
  in.R_w_m_est = r.stage_b.EstimatedOrientations();
  for (size_t j = 0, q = 0; q < in.t_ref_s.size(); ++q) {  // the covariance of each reference used
    while (j < refs.size() && refs[j].t_s < in.t_ref_s[q] - 1e-12) ++j;
    if (j < refs.size() && std::abs(refs[j].t_s - in.t_ref_s[q]) <= 1e-12) in.cov_ref.push_back(refs[j].cov);
  }
  if (in.cov_ref.size() != in.t_ref_s.size()) in.cov_ref.clear();
  in.imu = t.w_meas;
  in.R_w_m_true = t.R_w_m;
  in.t_open_s = r.stage_b.t_ref_s.back();
  if (score_frames.empty()) {
    in.R_w_m_open0 = InterpolateRotation(t.t_imu_s, t.R_w_m, in.t_open_s);
  } else {
    in.R_w_m_open0 = r.stage_b.R_w_m_ref.back();
    in.score_period_s = frame_period_s;
    for (const auto& f : score_frames)
      if (f.t_s >= in.t_open_s - 1e-9) {
        in.t_score_s.push_back(f.t_s);
        in.R_w_m_score.push_back(f.R_w_m);
      }
  }
  const double length = std::min(open_loop_s, t.t_imu_s.back() - in.t_open_s);
  if (!(length >= 0.05)) throw std::invalid_argument("the track ends less than 0.05 s after its aided part");
  options.horizons_s = HorizonGrid(length, 0.05, TestHorizons());
  r.stage_c = RunStageC(in, options);

  r.scores.track = track_index;
  r.scores.horizons_s = r.stage_c.horizons_s;
  r.scores.angle_rad = r.stage_c.angle_rad;
  r.scores.bac_imu = r.stage_c.bac.imu_of_axis;
  r.scores.oracle_imu = r.stage_c.oracle.imu_of_axis;
  r.scores.bac_fallback = r.stage_c.bac.fallback;
  r.scores.bac_condition = r.stage_c.bac.condition;
  for (size_t q = 0; q < r.stage_b.t_ref_s.size(); ++q)
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        r.rows.push_back({r.stage_b.t_ref_s[q], "aided", "e_imu" + std::to_string(i + 1) + "_" + "xyz"[a],
                          r.stage_b.imus[i].e_i[q](a)});
  for (int a = 0; a < 3; ++a)
    r.rows.push_back({in.t_open_s, "aided", std::string("bac_chosen_") + "xyz"[a],
                      static_cast<double>(r.stage_c.bac.imu_of_axis[a])});
  for (const auto& [method, ang] : r.stage_c.angle_rad)
    for (size_t h = 0; h < r.stage_c.horizons_s.size(); ++h)
      r.rows.push_back({r.stage_c.t_scored_s[h], "open_loop", method + "_angle", ang[h]});
  return r;
}

ScoredTrack FuseDataset(const sim::Dataset& data, const fusion::StageAResult& calib, const FuseOptions& options) {
  const sim::Track& t = data.track;
  if (t.NumImuSamples() < 2) throw std::invalid_argument("fuse: the dataset has fewer than 2 IMU samples");
  const double t0 = t.t_imu_s.front();
  const double t_aided_end = t0 + options.aided_s;
  const double var = std::pow(options.ref_sigma_deg * M_PI / 180.0, 2);
  if (options.score_against != "truth" && options.score_against != "camera")
    throw std::invalid_argument("fuse: score_against '" + options.score_against + "' is not truth or camera");
  const bool camera = options.score_against == "camera";
  if (camera && !(data.camera.rate_hz > 0.0))
    throw std::invalid_argument("fuse: score_against camera needs the camera rate (dataset.yaml cam0.rate_hz > 0)");
  std::vector<fusion::OrientationReference> refs, score_frames;
  for (int j = 0; j < t.NumFrames(); ++j) {
    const double t_imu = t.t_cam_s[j] - data.camera.time_offset_s;
    if (!t.ref_valid[j] || t_imu < t0) continue;
    const fusion::OrientationReference ref{t_imu, t.R_w_m_ref[j], fusion::Mat3::Identity() * var};
    if (t_imu <= t_aided_end) refs.push_back(ref);
    if (camera) score_frames.push_back(ref);
  }
  std::vector<fusion::ImuNoiseDensities> densities;
  for (const auto& imu : calib.imus) densities.push_back(imu.noise);
  if (densities.empty()) densities.assign(calib.calibs.size(), fusion::ImuNoiseDensities{});
  try {
    return ScoreTrack(t, refs, calib.calibs, densities, options.stage_c, t_aided_end, options.open_loop_s, 0,
                      score_frames, camera ? 1.0 / data.camera.rate_hz : 0.0);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("fuse: ") + e.what());
  }
}

}  // namespace bacsim::experiments
