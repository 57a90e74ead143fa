// Stages A, B and C on a dataset folder through an installed bacsim (bacsim::pipeline + bacsim::data + bacsim::fusion),
// as a library user without the simulator would run them. Args: CALIBRATION_DATASET TRACK_DATASET.
// Exit 0 when stage A can be trusted (StageAProblems against the dataset's true calibration),
// every IMU's stage-B bias at the end of the aided part is within kMaxBiasError of the truth and
// removes at least half of it, and
// BAC's and AVE's open-loop errors are finite and below kMaxAngle at every horizon up to 2 s.
#include <bacsim/data/dataset.h>
#include <bacsim/pipeline/fuse_dataset.h>
#include <bacsim/data/references.h>
#include <bacsim/fusion/calibration.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

namespace {
// [rad/s] per IMU, norm of the 3-axis bias error; and at most kMaxBiasShare of the true bias (the
// paper's IMUs drift and switch regimes, so a 10 s window does not pin the bias exactly).
constexpr double kMaxBiasError = 3e-3;
constexpr double kMaxBiasShare = 0.5;
constexpr double kMaxAngle = 0.02;  // [rad] BAC and AVE open-loop error, horizons <= 2 s
}  // namespace

int main(int argc, char** argv) try {
  namespace bd = bacsim::data;
  namespace bf = bacsim::fusion;
  namespace bc = bacsim::core;
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuse_dataset CALIBRATION_DATASET TRACK_DATASET\n");
    return 2;
  }
  // Stage A, each frame weighted by its own covariance.
  const bd::Dataset cal = bd::ReadDataset(argv[1]);
  bd::ReferenceOptions ref_opt;
  ref_opt.time_offset_s = cal.camera.time_offset_s;
  const auto refs = bd::TrackReferences(cal.track, bd::FrameCovariances(cal, 0.05 * M_PI / 180.0), ref_opt);
  std::vector<bf::ImuNoiseDensities> dens;
  for (const auto& s : cal.imu_sensors) dens.push_back({s.gyroscope_noise_density, s.gyroscope_random_walk});
  const bf::StageAResult a = bf::CalibrateStageA(cal.track.w_meas, refs, dens);
  int failures = 0;
  for (const auto& p : bf::StageAProblems(a, cal.track.calib_true)) {
    std::fprintf(stderr, "stage A: %s\n", p.c_str());
    ++failures;
  }

  // Stages B and C on the track.
  const bd::Dataset ds = bd::ReadDataset(argv[2]);
  bacsim::pipeline::FuseOptions opt;
  opt.aided_s = 10.0;
  opt.open_loop_s = 2.0;
  opt.stage_c.bac2_imus = {};
  const bf::TrackFusionResult r = bacsim::pipeline::FuseDataset(ds, a, opt);
  const auto& t = ds.track;
  const std::vector<bc::Vec3> b = r.stage_b.FinalBiases();
  // The true bias at the last reference stage B used.
  const double t_last = r.stage_b.t_ref_s.back();
  const int k = static_cast<int>(std::lower_bound(t.t_imu_s.begin(), t.t_imu_s.end(), t_last) - t.t_imu_s.begin());
  for (int i = 0; i < t.NumImus(); ++i) {
    const bc::Vec3 b_true = t.bias_true.block<3, 1>(3 * i, std::min(k, t.NumImuSamples() - 1));
    const double e = (b[i] - b_true).norm();
    std::printf("imu%d: stage-B bias error %.3g rad/s, true bias %.3g rad/s (bounds %.3g, %.2f of it)\n", i, e,
                b_true.norm(), kMaxBiasError, kMaxBiasShare);
    if (!(e <= kMaxBiasError) || !(e <= kMaxBiasShare * b_true.norm())) ++failures;
  }
  for (const char* m : {"bac", "ave"}) {
    const auto& ang = r.stage_c.angle_rad.at(m);
    double worst = 0.0;
    for (size_t q = 0; q < ang.size(); ++q)
      if (r.stage_c.horizons_s[q] <= 2.0 + 1e-9) worst = std::isfinite(ang[q]) ? std::max(worst, ang[q]) : INFINITY;
    std::printf("%s: worst open-loop error up to 2 s %.3g rad (bound %.3g)\n", m, worst, kMaxAngle);
    if (!(worst <= kMaxAngle)) ++failures;
  }
  return failures == 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "fuse_dataset: %s\n", e.what());
  return 1;
}
