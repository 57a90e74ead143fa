// Registered estimators in stage C: the built-in hybrids are scored like the other methods; a
// plug-in that throws or gives a NaN map is left out and named; DropFailedMethods takes a method
// that failed on one track out of every track before the summary.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <limits>
#include <random>
#include <unistd.h>

#include "bacsim/results/method_failures.h"
#include "bacsim/fusion/stage_c.h"
#include "bacsim/core/text_io.h"
#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/streaming.h"

namespace brs = bacsim::results;
namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {
constexpr double kImuHz = 342.0, kCamHz = 30.0;

const bool kThrower = bf::RegisterEstimator(
    "test_thrower", "always throws",
    [](const bf::WindowEvidence&) -> bf::LinearFusion { throw std::runtime_error("deliberate failure"); });
const bool kNan = bf::RegisterEstimator("test_nan", "NaN map", [](const bf::WindowEvidence& ev) {
  auto f = bf::MakeAve(ev.calibs, ev.biases);
  f.M(0, 0) = std::numeric_limits<double>::quiet_NaN();
  return f;
});

// Streaming plug-ins: AVE streamed sample by sample, which must score as the built-in AVE, and one
// whose factory throws, which is named and left out.
const bool kStreamAve =
    bf::RegisterStreamingEstimator("test_stream_ave", "AVE streamed", [](const bf::StreamContext& c) {
      const auto f = bf::MakeAve(c.evidence.calibs, c.evidence.biases);
      return std::make_unique<bf::PerSampleStream>(static_cast<int>(c.evidence.calibs.size()), c.hold,
                                                   [f](const Eigen::VectorXd& w) { return f.Apply(w); });
    });
const bool kStreamThrower = bf::RegisterStreamingEstimator(
    "test_stream_thrower", "throws", [](const bf::StreamContext&) -> std::unique_ptr<bf::StreamingEstimator> {
      throw std::runtime_error("deliberate streaming failure");
    });

// Three IMUs, IMU `bad`'s axis `axis` with an unknown scale error, white noise, references with
// rotation noise sigma_ref (known covariance); criterion "replay".
bacsim::fusion::StageCInput MakeTrack(int bad, int axis, double scale, double sigma_ref, uint64_t seed) {
  bacsim::fusion::StageCInput in;
  const std::vector<bc::Mat3> mount = {bc::Mat3::Identity(), bc::Exp(bc::Vec3(0.05, -0.03, 0.04)),
                                       bc::Exp(bc::Vec3(-0.04, 0.06, -0.02))};
  in.calibs.resize(3);
  for (int i = 0; i < 3; ++i) in.calibs[i].R_m_i = mount[i];
  in.biases.assign(3, bc::Vec3::Zero());
  const int K = static_cast<int>(13.0 * kImuHz) + 1;
  in.imu.w.resize(9, K);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 2e-3), gr(0.0, sigma_ref);
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kImuHz;
    const bc::Vec3 w_m(0.8 * std::sin(2.1 * t), 0.6 * std::cos(1.7 * t + 0.2), 0.7 * std::sin(1.3 * t + 1.0));
    in.imu.t_s.push_back(t);
    in.R_w_m_true.push_back(R);
    for (int i = 0; i < 3; ++i) {
      bc::Vec3 w = mount[i].transpose() * w_m;
      if (i == bad) w(axis) *= scale;
      in.imu.w.block<3, 1>(3 * i, k) = w + bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, w_m, 1.0 / kImuHz);
  }
  in.t_open_s = 10.0;
  for (int j = 0; j <= 300; ++j) {
    const double t = j / kCamHz;
    in.t_ref_s.push_back(t);
    in.R_w_m_ref.push_back(bacsim::fusion::InterpolateRotation(in.imu.t_s, in.R_w_m_true, t) *
                           bc::Exp(bc::Vec3(gr(rng), gr(rng), gr(rng))));
    in.cov_ref.push_back(bc::Mat3::Identity() * sigma_ref * sigma_ref);
  }
  in.R_w_m_open0 = in.R_w_m_ref.back();
  return in;
}

bacsim::fusion::StageCOptions Options() {
  bacsim::fusion::StageCOptions opt;
  opt.criterion = bf::BacCriterion::kReplay;
  opt.bac_window = 30;
  opt.bac2_imus = {};
  opt.horizons_s = {0.5, 1.0, 2.0};
  opt.hold = bf::RateHold::kZeroOrder;  // the truth above holds each rate over its sample
  return opt;
}
}  // namespace

TEST(Plugins, HybridsScoredFailingPluginsNamedAndLeftOut) {
  ASSERT_TRUE(kThrower && kNan);
  const auto r = bacsim::fusion::RunStageC(MakeTrack(1, 0, 1.03, 2e-4, 3), Options());
  for (const char* m : {"mse_weighted", "pruned_ave", "bac", "ave"}) EXPECT_TRUE(r.angle_rad.count(m)) << m;
  EXPECT_FALSE(r.angle_rad.count("test_thrower"));
  EXPECT_FALSE(r.angle_rad.count("test_nan"));
  ASSERT_TRUE(r.failed_methods.count("test_thrower"));
  EXPECT_EQ(r.failed_methods.at("test_thrower"), "estimator 'test_thrower': deliberate failure");
  ASSERT_TRUE(r.failed_methods.count("test_nan"));
  EXPECT_NE(r.failed_methods.at("test_nan").find("NaN"), std::string::npos);
  // Without the reference covariance pruned_ave names what it lacks.
  auto in = MakeTrack(1, 0, 1.03, 2e-4, 3);
  in.cov_ref.clear();
  const auto r2 = bacsim::fusion::RunStageC(in, Options());
  ASSERT_TRUE(r2.failed_methods.count("pruned_ave"));
  EXPECT_NE(r2.failed_methods.at("pruned_ave").find("reference covariance"), std::string::npos);
}

// A failing axis (3 % scale error unknown to the calibration): both hybrids beat AVE on every
// one of 8 tracks at 1 s. Identical IMUs (white noise only): pruned_ave stays AVE (it prunes an
// axis only on significant evidence), so over the 8 tracks its summed error is within 5 % of
// AVE's, while BAC (which always selects) is worse than AVE.
TEST(Plugins, HybridsOnFailingAxisAndWhite) {
  int beat_w = 0, beat_p = 0;
  double sum_ave = 0.0, sum_pruned = 0.0, sum_bac = 0.0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const auto r = bacsim::fusion::RunStageC(MakeTrack(1, 0, 1.03, 2e-4, seed), Options());
    beat_w += r.angle_rad.at("mse_weighted")[1] < r.angle_rad.at("ave")[1];
    beat_p += r.angle_rad.at("pruned_ave")[1] < r.angle_rad.at("ave")[1];
    const auto w = bacsim::fusion::RunStageC(MakeTrack(-1, 0, 1.0, 2e-4, seed), Options());
    sum_ave += w.angle_rad.at("ave")[1];
    sum_pruned += w.angle_rad.at("pruned_ave")[1];
    sum_bac += w.angle_rad.at("bac")[1];
  }
  EXPECT_EQ(beat_w, 8);
  EXPECT_EQ(beat_p, 8);
  EXPECT_LT(sum_pruned, 1.05 * sum_ave);
  EXPECT_GT(sum_bac, sum_ave);
}

TEST(Plugins, AStreamingPluginIsScoredLikeTheBuiltInMethods) {
  ASSERT_TRUE(kStreamAve && kStreamThrower);
  for (auto hold : {bf::RateHold::kZeroOrder, bf::RateHold::kLinear}) {
    auto opt = Options();
    opt.hold = hold;
    const auto r = bacsim::fusion::RunStageC(MakeTrack(1, 0, 1.03, 2e-4, 5), opt);
    ASSERT_TRUE(r.angle_rad.count("test_stream_ave"));
    for (size_t q = 0; q < r.horizons_s.size(); ++q)
      EXPECT_NEAR(r.angle_rad.at("test_stream_ave")[q], r.angle_rad.at("ave")[q], 1e-13);
    EXPECT_FALSE(r.angle_rad.count("test_stream_thrower"));
    ASSERT_TRUE(r.failed_methods.count("test_stream_thrower"));
    EXPECT_EQ(r.failed_methods.at("test_stream_thrower"),
              "estimator 'test_stream_thrower': deliberate streaming failure");
  }
}

TEST(Plugins, DropFailedMethodsNamesThemAndRemovesThemEverywhere) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("bacsim_plugins_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::vector<std::string> dirs;
  std::vector<brs::TrackScores> tracks(3);
  for (int k = 0; k < 3; ++k) {
    dirs.push_back((dir / ("track_" + std::to_string(k))).string());
    fs::create_directories(dirs.back());
    tracks[k].track = k;
    tracks[k].horizons_s = {1.0};
    tracks[k].angle_rad = {{"ave", {1e-3}}, {"bac", {1e-3}}, {"mine", {1e-3}}};
  }
  brs::WriteMethodFailures(dirs[1], {{"mine", "estimator 'mine': boom"}});
  tracks[1].angle_rad.erase("mine");
  const auto dropped = brs::DropFailedMethods(dirs, &tracks);
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_NE(dropped.at("mine").find("failed on 1 of 3 tracks"), std::string::npos) << dropped.at("mine");
  EXPECT_NE(dropped.at("mine").find("boom"), std::string::npos) << dropped.at("mine");
  for (const auto& t : tracks) EXPECT_FALSE(t.angle_rad.count("mine"));
  EXPECT_TRUE(tracks[0].angle_rad.count("bac"));
  fs::remove_all(dir);
}
