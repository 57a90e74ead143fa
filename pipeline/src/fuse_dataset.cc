#include "bacsim/pipeline/fuse_dataset.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "bacsim/data/references.h"
#include "bacsim/pipeline/evaluate.h"

namespace bacsim::pipeline {

fusion::TrackFusionResult FuseDataset(const data::Dataset& dataset, const fusion::StageAResult& calib,
                                      const FuseOptions& options) {
  const data::Track& t = dataset.track;
  if (t.NumImuSamples() < 2) throw std::invalid_argument("fuse: the dataset has fewer than 2 IMU samples");
  const double t0 = t.t_imu_s.front();
  const double t_aided_end = t0 + options.aided_s;
  const bool camera = options.score_against == fusion::ScoreAgainst::kCamera;
  if (camera && !(dataset.camera.rate_hz > 0.0))
    throw std::invalid_argument("fuse: score_against camera needs the camera rate (mav0/cam0/sensor.yaml rate_hz > 0)");
  // Each frame weighted by its own covariance where the dataset has one.
  const std::vector<core::Mat3> cov = FrameCovariances(dataset, options.ref_sigma_deg * M_PI / 180.0);
  data::ReferenceOptions ref_opt;
  ref_opt.time_offset_s = dataset.camera.time_offset_s;
  std::vector<fusion::OrientationReference> score_frames;
  if (camera) score_frames = TrackReferences(t, cov, ref_opt);
  ref_opt.until_s = t_aided_end;
  const std::vector<fusion::OrientationReference> refs = TrackReferences(t, cov, ref_opt);
  std::vector<fusion::ImuNoiseDensities> densities;
  for (const auto& imu : calib.imus) densities.push_back(imu.noise);
  if (densities.empty()) densities.assign(calib.calibs.size(), fusion::ImuNoiseDensities{});
  fusion::TrackFusionOptions f_opt;
  f_opt.aided_end_s = t_aided_end;
  f_opt.open_loop_s = options.open_loop_s;
  f_opt.stage_c = options.stage_c;
  f_opt.frame_period_s = camera ? 1.0 / dataset.camera.rate_hz : 0.0;
  f_opt.reference.weighting = options.reference_weighting;
  f_opt.reference.fixed_sigma_rad =
      dataset.ref_sigma_rad > 0.0 ? dataset.ref_sigma_rad : options.ref_sigma_deg * M_PI / 180.0;
  try {
    return fusion::FuseTrack(t.w_meas, t.R_w_m, refs, calib.calibs, densities, f_opt, score_frames);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("fuse: ") + e.what());
  }
}

std::vector<std::string> SelfCheckFusedDataset(const data::Dataset& data, const fusion::StageAResult& calib,
                                               const FuseOptions& opt, const ScoredTrack& r) {
  CheckContext check;
  check.has_truth = opt.score_against == fusion::ScoreAgainst::kTruth;
  std::vector<fusion::OrientationReference> stated;
  const auto cov = data::FrameCovariances(data, opt.ref_sigma_deg * M_PI / 180.0);
  for (int j = 0; j < data.track.NumFrames(); ++j)
    if (data.track.ref_valid[j]) stated.push_back({0.0, core::Mat3::Identity(), cov[j]});
  // Judged against the sigma stage B weighed the frames by (as evaluate's self-check): the
  // fixed one under `fixed` (FuseDataset's rule), else the stated median.
  check.ref_sigma_rad = opt.reference_weighting == fusion::ReferenceWeighting::kFixed
                            ? (data.ref_sigma_rad > 0.0 ? data.ref_sigma_rad : opt.ref_sigma_deg * M_PI / 180.0)
                            : StatedSigma(stated);
  check.truth_sigma_rad = check.has_truth ? 0.0 : check.ref_sigma_rad;
  for (const auto& imu : calib.imus)
    check.max_noise_density = std::max(check.max_noise_density, imu.noise.noise_density);
  return CheckScores({CheckFusedTrack(r, data.track, check)}, check.has_truth ? "ground truth" : "reference");
}

}  // namespace bacsim::pipeline
