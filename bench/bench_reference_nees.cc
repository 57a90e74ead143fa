// Consistency of stage A's stated uncertainty: over S seeds of a scenario's calibration track
// (rendered camera, true camera-IMU offset), the NEES of each IMU's calibration,
//   NEES = d^T Cov^-1 d,   d = (C - C_target lower triangle, Log(R_m_i,true^T R_m_i,est)),
// of R_m_i (3 dof), of C (6: stage A's lower-triangular C) and of the joint 9, whose means are 3,
// 6 and 9 when the reported covariance is right, and the chi2/dof of the fit. C_target is the
// constant C the track supports (data::ConstantCTargets; the true C where it is constant).
// Each line: mean NEES +- its standard error over the IMUs x seeds, and the mean standardised
// error of C and R_m_i (d_k / sigma_k averaged over the 9 parameters' absolute means: a bias of
// the estimate shows as a value well above its standard error, ~1 / sqrt(n)).
//
// Frame weightings (what stage A is given per frame):
//   own     the board pose's stated covariance (what the dataset carries)
//   fixed   sigma^2 I, one SIGMA_DEG for every frame
//   pooled  the board pose's geometry [(J^T J)^-1]_rot with one corner variance for the track
//           (the median of the frames' own), i.e. own * median(sigma_px^2) / sigma_px^2
//   iso     trace(own) / 3 * I (the stated size, no anisotropy)
//   truth   the exact exposure pose with the own covariance (no frame error: what is left is the
//           gyro side's and the target's)
//   synthetic the exact pose times Exp(e), e drawn from the own covariance (frames exactly as stated)
// Stage A models: info (I^-1), sand (sandwich, L from the data), sand5, sand30 (fixed L); a
// suffix -lin integrates the rates by the line between samples (StageAOptions::cubic_rates false).
// TALLIES: comma list of WEIGHTING:MODEL (default: own:info,own:sand,own:sand5,own:sand30,
// fixed:info,fixed:sand,pooled:sand,iso:sand).
// Also the frames' own NEES against the exact exposure pose, binned by stated sigma and by the
// corner variance (a ratio that moves with the bin says the covariance's shape is wrong).
//
// usage: bench_reference_nees [SCENARIO=white] [SEEDS=10] [SECONDS=calibration_s] [SIGMA_DEG=0.05]
//                             [TALLIES] [CACHE_DIR]
// CACHE_DIR: each seed's rendered track (rates, frames, their truth and targets) is written there
// once and read back by later runs with the same scenario, seconds and seed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "bacsim/data/stage_a_target.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/stage_a_nees.h"
#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: bench-local shorthand

// One seed's calibration track as stage A sees it, plus the truth of each frame.
struct SeedData {
  fusion::MultiImuSeries w;
  std::vector<fusion::OrientationReference> refs;  // the board pose's own covariance
  std::vector<core::Mat3> R_true;                  // exact exposure pose of each reference
  std::vector<double> sigma2_px;                   // the residual's corner variance SSR / dof, scaled
  std::vector<fusion::CalibrationTarget> targets;
};

template <typename T>
void Put(std::ofstream& f, const T& v) {
  f.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void Get(std::ifstream& f, T* v) {
  f.read(reinterpret_cast<char*>(v), sizeof(T));
}

void Save(const SeedData& d, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  Put(f, static_cast<int64_t>(d.w.t_s.size()));
  Put(f, static_cast<int64_t>(d.w.w.rows()));
  f.write(reinterpret_cast<const char*>(d.w.t_s.data()), d.w.t_s.size() * sizeof(double));
  f.write(reinterpret_cast<const char*>(d.w.w.data()), d.w.w.size() * sizeof(double));
  Put(f, static_cast<int64_t>(d.refs.size()));
  for (size_t j = 0; j < d.refs.size(); ++j) {
    Put(f, d.refs[j].t_s), Put(f, d.refs[j].R_w_m), Put(f, d.refs[j].cov), Put(f, d.R_true[j]);
    Put(f, d.sigma2_px[j]);
  }
  Put(f, static_cast<int64_t>(d.targets.size()));
  for (const auto& t : d.targets) Put(f, t.calib.C), Put(f, t.calib.R_m_i), Put(f, t.C_nominal), Put(f, t.C_spread);
}

bool Load(const std::string& path, SeedData* d) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  int64_t k = 0, rows = 0, n = 0;
  Get(f, &k), Get(f, &rows);
  d->w.t_s.resize(k);
  d->w.w.resize(rows, k);
  f.read(reinterpret_cast<char*>(d->w.t_s.data()), k * sizeof(double));
  f.read(reinterpret_cast<char*>(d->w.w.data()), rows * k * sizeof(double));
  Get(f, &n);
  d->refs.resize(n), d->R_true.resize(n), d->sigma2_px.resize(n);
  for (int64_t j = 0; j < n; ++j) {
    Get(f, &d->refs[j].t_s), Get(f, &d->refs[j].R_w_m), Get(f, &d->refs[j].cov), Get(f, &d->R_true[j]);
    Get(f, &d->sigma2_px[j]);
  }
  Get(f, &n);
  d->targets.resize(n);
  for (auto& t : d->targets) Get(f, &t.calib.C), Get(f, &t.calib.R_m_i), Get(f, &t.C_nominal), Get(f, &t.C_spread);
  return static_cast<bool>(f);
}

struct World {
  scenario::Scenario sc;
  sim::RigSpec rig;
  sim::TagBoard board;
  std::unique_ptr<sim::RigSimulator> simulator;
  std::unique_ptr<sim::CameraReference> camera;
};

SeedData Render(World& w, uint64_t seed, double seconds) {
  sim::SimOptions opt;
  opt.duration_s = seconds;
  opt.imu_rate_hz = w.sc.imu_rate_hz;
  const sim::Motion motion = sim::MakeMotion(w.sc.calibration_motion, w.sc.screen.distance_m, seconds,
                                             sim::TrackStreamSeed(seed, 0, sim::kMotionStream));
  w.camera->Reset(sim::TrackStreamSeed(seed, 0, noise::kCameraStream));
  const sim::BoardPoseParams& bp = w.camera->params().pose;
  struct Frame {
    core::Mat3 cov = core::Mat3::Zero(), R_true = core::Mat3::Identity();
    double sigma2 = 0.0;
  };
  std::vector<Frame> frames;
  const sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    sim::CameraReading r;
    if (static_cast<int>(frames.size()) <= f.index) frames.resize(f.index + 1);
    const auto pose = w.camera->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    const int n_pts = 4 * pose->n_tags;
    const double dof = std::max(1, 2 * n_pts - 6);
    frames[f.index] = {pose->cov_rot, f.R_w_m,
                       std::max(bp.residual_variance_factor * pose->rms_px * pose->rms_px * n_pts / dof,
                                bp.min_sigma_px * bp.min_sigma_px)};
    return r;
  };
  const data::Track t = w.simulator->Simulate(motion, opt, seed, 0, hook);
  SeedData d;
  d.w = t.w_meas;
  for (int j = 0; j < t.NumFrames(); ++j) {
    if (!t.ref_valid[j]) continue;
    d.refs.push_back({t.t_cam_s[j] - t.time_offset_s, t.R_w_m_ref[j], frames[j].cov});
    d.R_true.push_back(frames[j].R_true);
    d.sigma2_px.push_back(frames[j].sigma2);
  }
  double tb = 0.0, te = 0.0;
  data::ReferenceSpan(t, &tb, &te);
  d.targets = data::ConstantCTargets(t, tb, te);
  return d;
}

struct Tally {
  std::string weighting, model_name;
  fusion::StageAOptions options;
  std::vector<double> nees_R, nees_C, nees_joint, chi2, bandwidth;
  std::vector<Eigen::Matrix<double, 9, 1>> z;      // standardised errors
  std::vector<Eigen::Matrix<double, 9, 1>> d, sd;  // errors and their stated sigmas
};

std::vector<Tally> ParseTallies(const std::string& list) {
  std::vector<Tally> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t colon = item.find(':');
    Tally t;
    t.weighting = item.substr(0, colon);
    t.model_name = colon == std::string::npos ? "sand" : item.substr(colon + 1);
    if (t.model_name.rfind("sand30", 0) == 0) t.options.hac_bandwidth = 30;
    if (t.model_name.rfind("sand5", 0) == 0) t.options.hac_bandwidth = 5;
    const size_t lin = t.model_name.find("-lin");
    if (lin != std::string::npos) t.options.cubic_rates = false;
    t.options.model =
        t.model_name.rfind("info", 0) == 0 ? fusion::CovarianceModel::kInformation : fusion::CovarianceModel::kSandwich;
    if (t.weighting != "own" && t.weighting != "fixed" && t.weighting != "pooled" && t.weighting != "iso" &&
        t.weighting != "truth" && t.weighting != "synthetic") {
      std::fprintf(stderr, "unknown weighting '%s' (own, fixed, pooled, iso, truth, synthetic)\n", t.weighting.c_str());
      std::exit(2);
    }
    out.push_back(t);
  }
  return out;
}

std::vector<fusion::OrientationReference> Weighted(const SeedData& d, const std::string& weighting, double sigma_rad) {
  std::vector<fusion::OrientationReference> refs = d.refs;
  std::vector<double> s2 = d.sigma2_px;
  std::nth_element(s2.begin(), s2.begin() + s2.size() / 2, s2.end());
  const double pooled = s2[s2.size() / 2];
  std::mt19937_64 rng(static_cast<uint64_t>(refs.size()) * 7919 + static_cast<uint64_t>(1e6 * refs.front().t_s));
  std::normal_distribution<double> normal(0.0, 1.0);
  for (size_t j = 0; j < refs.size(); ++j) {
    if (weighting == "fixed") refs[j].cov = core::Mat3::Identity() * sigma_rad * sigma_rad;
    if (weighting == "pooled") refs[j].cov *= pooled / d.sigma2_px[j];
    if (weighting == "iso") refs[j].cov = core::Mat3::Identity() * refs[j].cov.trace() / 3.0;
    if (weighting == "truth") refs[j].R_w_m = d.R_true[j];
    if (weighting == "synthetic") {
      const core::Mat3 L = refs[j].cov.llt().matrixL();
      core::Vec3 n;
      for (int a = 0; a < 3; ++a) n(a) = normal(rng);
      refs[j].R_w_m = d.R_true[j] * core::Exp(L * n);
    }
  }
  return refs;
}

void Solve(const SeedData& d, double sigma_rad, const std::vector<fusion::ImuNoiseDensities>& dens, uint64_t seed,
           Tally* tally) {
  const fusion::StageAResult r =
      fusion::CalibrateStageA(d.w, Weighted(d, tally->weighting, sigma_rad), dens, tally->options);
  for (size_t i = 0; i < r.imus.size(); ++i) {
    const fusion::StageAImu& m = r.imus[i];
    if (!m.converged) {
      std::fprintf(stderr, "seed %llu imu%zu: stage A did not converge; left out\n",
                   static_cast<unsigned long long>(seed), i);
      continue;
    }
    const fusion::StageANees e = fusion::NeesOf(m, d.targets[i]);
    tally->nees_R.push_back(e.R_m_i);
    tally->nees_C.push_back(e.C);
    tally->nees_joint.push_back(e.joint);
    tally->chi2.push_back(m.chi2_per_dof);
    tally->bandwidth.push_back(m.hac_bandwidth);
    tally->z.push_back(e.z);
    tally->d.push_back(e.z.cwiseProduct(m.cov.diagonal().cwiseSqrt()));
    tally->sd.push_back(m.cov.diagonal().cwiseSqrt());
  }
}

void MeanSe(const std::vector<double>& v, double* mean, double* se) {
  double m = 0.0, q = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  for (double x : v) q += (x - m) * (x - m);
  *mean = m;
  *se = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1) / static_cast<double>(v.size())) : 0.0;
}

void PrintTally(const Tally& t) {
  if (t.nees_R.empty()) return;
  double r, r_se, c, c_se, j, j_se, x, x_se, l, l_se;
  MeanSe(t.nees_R, &r, &r_se);
  MeanSe(t.nees_C, &c, &c_se);
  MeanSe(t.nees_joint, &j, &j_se);
  MeanSe(t.chi2, &x, &x_se);
  MeanSe(t.bandwidth, &l, &l_se);
  Eigen::Matrix<double, 9, 1> zm = Eigen::Matrix<double, 9, 1>::Zero();
  Eigen::Matrix<double, 9, 1> dm = zm, sm = zm;
  for (const auto& z : t.z) zm += z / static_cast<double>(t.z.size());
  for (const auto& v : t.d) dm += v / static_cast<double>(t.d.size());
  for (const auto& v : t.sd) sm += v.cwiseAbs2() / static_cast<double>(t.sd.size());
  sm = sm.cwiseSqrt();
  std::printf(
      "  %-7s %-6s NEES R_m_i %6.2f +- %.2f (3)  C %6.2f +- %.2f (6)  joint %6.2f +- %.2f (9)  chi2/dof %.3f  L %.1f  "
      "(n %zu)\n",
      t.weighting.c_str(), t.model_name.c_str(), r, r_se, c, c_se, j, j_se, x, l, t.nees_R.size());
  std::printf("                 mean d/sigma C %+.2f %+.2f %+.2f %+.2f %+.2f %+.2f  R %+.2f %+.2f %+.2f  (se %.2f)\n",
              zm(0), zm(1), zm(2), zm(3), zm(4), zm(5), zm(6), zm(7), zm(8),
              1.0 / std::sqrt(static_cast<double>(t.z.size())));
  std::printf("                 mean d [1e-5]  C %+.2f %+.2f %+.2f %+.2f %+.2f %+.2f  R %+.2f %+.2f %+.2f\n",
              1e5 * dm(0), 1e5 * dm(1), 1e5 * dm(2), 1e5 * dm(3), 1e5 * dm(4), 1e5 * dm(5), 1e5 * dm(6), 1e5 * dm(7),
              1e5 * dm(8));
  std::printf("                 rms sigma [1e-5] C %5.2f %5.2f %5.2f %5.2f %5.2f %5.2f  R %5.2f %5.2f %5.2f\n",
              1e5 * sm(0), 1e5 * sm(1), 1e5 * sm(2), 1e5 * sm(3), 1e5 * sm(4), 1e5 * sm(5), 1e5 * sm(6), 1e5 * sm(7),
              1e5 * sm(8));
}

// The frames' own NEES against their exact exposure pose, by quintile of a key (of frame j of d).
template <typename Key>
void FrameBins(const std::vector<SeedData>& all, const char* key_name, const Key& key_of) {
  std::vector<std::pair<double, double>> kv;  // key, NEES
  for (const SeedData& d : all) {
    for (size_t j = 0; j < d.refs.size(); ++j) {
      const core::Vec3 e = core::Log(d.R_true[j].transpose() * d.refs[j].R_w_m);
      kv.push_back({key_of(d, j), e.dot(d.refs[j].cov.ldlt().solve(e))});
    }
  }
  std::sort(kv.begin(), kv.end());
  std::printf("  frame NEES (3) by quintile of %s:", key_name);
  for (int q = 0; q < 5; ++q) {
    const size_t b = kv.size() * q / 5, e = kv.size() * (q + 1) / 5;
    double m = 0.0;
    for (size_t i = b; i < e; ++i) m += kv[i].second / static_cast<double>(e - b);
    std::printf("  [%.3g..%.3g] %.2f", kv[b].first, kv[e - 1].first, m);
  }
  std::printf("\n");
}

// The whitened frame errors' autocorrelation (mean over the 3 axes) at a few lags [frames].
void FrameCorrelation(const std::vector<SeedData>& all) {
  std::printf("  whitened frame error autocorrelation at lag");
  for (int lag : {1, 3, 10, 30, 100}) {
    double num = 0.0, den = 0.0;
    for (const SeedData& d : all) {
      std::vector<core::Vec3> u(d.refs.size());
      for (size_t j = 0; j < u.size(); ++j) {
        const core::Mat3 L = d.refs[j].cov.llt().matrixL();
        u[j] = L.inverse() * core::Log(d.R_true[j].transpose() * d.refs[j].R_w_m);
      }
      for (size_t j = 0; j + lag < u.size(); ++j) num += u[j].dot(u[j + lag]);
      for (const auto& v : u) den += v.squaredNorm();
    }
    std::printf("  %d: %.3f", lag, num / den);
  }
  std::printf("\n");
}

double RateOf(const SeedData& d, size_t j) {
  const size_t a = j == 0 ? 0 : j - 1, b = std::min(j + 1, d.refs.size() - 1);
  return core::Log(d.R_true[a].transpose() * d.R_true[b]).norm() / (d.refs[b].t_s - d.refs[a].t_s);
}

void FrameDiagnostics(const std::vector<SeedData>& all) {
  FrameBins(all, "stated sigma [deg]",
            [](const SeedData& d, size_t j) { return std::sqrt(d.refs[j].cov.trace() / 3.0) * 180.0 / M_PI; });
  FrameBins(all, "corner sigma [px]", [](const SeedData& d, size_t j) { return std::sqrt(d.sigma2_px[j]); });
  FrameBins(all, "geometry sigma / corner sigma [deg/px]", [](const SeedData& d, size_t j) {
    return std::sqrt(d.refs[j].cov.trace() / 3.0 / d.sigma2_px[j]) * 180.0 / M_PI;
  });
  FrameBins(all, "anisotropy sqrt(max/min eig)", [](const SeedData& d, size_t j) {
    const Eigen::SelfAdjointEigenSolver<core::Mat3> es(d.refs[j].cov);
    return std::sqrt(es.eigenvalues()(2) / es.eigenvalues()(0));
  });
  FrameBins(all, "angular rate [rad/s]", RateOf);
  FrameCorrelation(all);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "white";
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 10;
  World w;
  w.sc = scenario::LoadScenario(scenario::FindScenarioFile(name));
  const double seconds = argc > 3 ? std::atof(argv[3]) : w.sc.protocol.calibration_s;
  const double sigma_rad = (argc > 4 ? std::atof(argv[4]) : 0.05) * M_PI / 180.0;
  std::vector<Tally> tallies = ParseTallies(
      argc > 5 ? argv[5] : "own:info,own:sand,own:sand5,own:sand30,fixed:info,fixed:sand,pooled:sand,iso:sand");
  const std::string cache = argc > 6 ? argv[6] : "";
  if (!w.sc.camera.render) {
    std::fprintf(stderr, "scenario '%s' has no rendered camera\n", name.c_str());
    return 2;
  }
  w.rig = runner::RigOf(w.sc);
  w.board = sim::MakeTagBoard(w.sc.screen);
  const std::string texture =
      (std::filesystem::temp_directory_path() / ("bacsim_nees_board_" + w.sc.name + ".png")).string();
  w.simulator = std::make_unique<sim::RigSimulator>(w.rig, sim::MakeScreenModel(w.board, texture));
  w.camera = std::make_unique<sim::CameraReference>(w.simulator->mujoco().model(), w.sc.camera, w.board, 0);
  std::vector<fusion::ImuNoiseDensities> dens;
  for (const auto& imu : w.rig.imus) dens.push_back(runner::DensitiesOf(imu.errors));

  std::vector<SeedData> all;
  double median_sigma_deg = 0.0;
  for (int s = 0; s < seeds; ++s) {
    const uint64_t seed = w.sc.seed + static_cast<uint64_t>(s);
    const std::string path = cache.empty() ? ""
                                           : cache + "/" + w.sc.name + "_" + std::to_string(static_cast<int>(seconds)) +
                                                 "s_seed" + std::to_string(seed) + ".bin";
    SeedData d;
    if (path.empty() || !Load(path, &d)) {
      d = Render(w, seed, seconds);
      if (!path.empty()) Save(d, path);
    }
    std::vector<double> sig;
    for (const auto& r : d.refs) sig.push_back(std::sqrt(r.cov.trace() / 3.0));
    std::nth_element(sig.begin(), sig.begin() + sig.size() / 2, sig.end());
    median_sigma_deg += sig[sig.size() / 2] * 180.0 / M_PI / seeds;
    for (Tally& tally : tallies) Solve(d, sigma_rad, dens, seed, &tally);
    std::fprintf(stderr, "seed %llu done (%zu frames)\n", static_cast<unsigned long long>(seed), d.refs.size());
    all.push_back(std::move(d));
  }
  std::printf("scenario %s, %d seeds x %zu IMUs, %.0f s calibration track, median reference sigma %.4f deg\n",
              w.sc.name.c_str(), seeds, w.rig.imus.size(), seconds, median_sigma_deg);
  FrameDiagnostics(all);
  for (const Tally& tally : tallies) PrintTally(tally);
  std::printf("  (fixed sigma: %.3f deg per axis)\n", sigma_rad * 180.0 / M_PI);
  return 0;
}
