#include "bacsim/pipeline/fuse_dataset.h"

#include <cmath>
#include <stdexcept>

#include "bacsim/data/references.h"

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

}  // namespace bacsim::pipeline
