// The baselines (noise_weighted, median_axes, kf_virtual_gyro, bac_online) and the streaming
// interface, and one conformance suite instantiated for every registered estimator, affine or
// streaming: finite errors on a noisy track, the same errors whatever the order of the IMUs, exact
// on a noise-free constant rotation. The limits where they apply: noise_weighted is AVE for equal
// densities, median_axes is AVE for two IMUs, bac_online is bac under the replay criterion, a
// streamed affine map is that map.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>

#include "bacsim/fusion/baselines.h"
#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/hybrid.h"
#include "bacsim/fusion/open_loop.h"
#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/streaming.h"
#include "bacsim/fusion/track_fusion.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {
constexpr double kImuHz = 342.0, kCamHz = 30.0;

bc::Vec3 TrueRateM(double t) {
  return bc::Vec3(0.8 * std::sin(2.1 * t) + 0.3 * std::sin(5.3 * t + 0.4),
                  0.6 * std::cos(1.7 * t + 0.2) - 0.2 * std::sin(4.1 * t),
                  0.7 * std::sin(1.3 * t + 1.0) + 0.25 * std::cos(6.2 * t));
}

struct TrackSpec {
  int n = 3;
  bool constant_rate = false;  // w_M = (0.3, -0.2, 0.5) rad/s
  double noise = 1e-3;         // [rad/s] white noise per sample
  double sigma_ref = 2e-4;     // [rad] reference noise per axis
  int bad = 1;                 // IMU with an unknown 3 % scale error on axis x (-1: none)
  bool identity_c = false;
  uint64_t seed = 1;
};

// N IMUs with their own mountings, C and biases (known to the calibration), the measured rates
// C_i^-1 (R_i_m w + b_i) + noise, references at 30 Hz over 10 s, 5 s open loop; zero-order hold
// as the truth is integrated.
bf::StageCInput MakeTrack(const TrackSpec& s) {
  bf::StageCInput in;
  const double dt = 1.0 / kImuHz;
  in.calibs.resize(s.n);
  in.biases.resize(s.n);
  in.densities.resize(s.n);
  for (int i = 0; i < s.n; ++i) {
    in.calibs[i].R_m_i = bc::Exp(bc::Vec3(0.05 * std::sin(1.0 + i), -0.04 * std::cos(2.0 * i), 0.03 * (i % 3 - 1)));
    if (!s.identity_c) {
      in.calibs[i].C(0, 0) = 1.0 + 0.004 * i;
      in.calibs[i].C(1, 0) = 2e-3 * (i - 1);
      in.calibs[i].C(2, 2) = 1.0 - 0.003 * i;
    }
    in.biases[i] = bc::Vec3(1e-3 * (i - 1), -5e-4 * i, 2e-4);
    in.densities[i].noise_density = s.noise * std::sqrt(dt);
    in.densities[i].bias_random_walk = 1e-5;
  }
  const int K = static_cast<int>(15.0 * kImuHz) + 1;
  in.imu.w.resize(3 * s.n, K);
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> g(0.0, 1.0);
  bc::Mat3 R = bc::Mat3::Identity();
  std::vector<bc::Vec3> w_true;
  for (int k = 0; k < K; ++k) {
    const double t = k * dt;
    const bc::Vec3 w = s.constant_rate ? bc::Vec3(0.3, -0.2, 0.5) : TrueRateM(t);
    in.imu.t_s.push_back(t);
    in.R_w_m_true.push_back(R);
    w_true.push_back(w);
    for (int i = 0; i < s.n; ++i) {
      bc::Vec3 y = in.calibs[i].R_m_i.transpose() * w + in.biases[i];
      if (i == s.bad) y(0) *= 1.03;
      in.imu.w.block(3 * i, k, 3, 1) = in.calibs[i].C.inverse() * y + s.noise * bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, w, dt);
  }
  in.t_open_s = 10.0;
  for (int j = 0; j <= 300; ++j) {
    const double t = j / kCamHz;
    const int k = std::min(K - 2, static_cast<int>(std::floor(t * kImuHz + 1e-9)));
    const bc::Mat3 R_t = in.R_w_m_true[k] * bc::Exp(w_true[k] * (t - in.imu.t_s[k]));
    in.t_ref_s.push_back(t);
    in.R_w_m_ref.push_back(R_t * bc::Exp(s.sigma_ref * bc::Vec3(g(rng), g(rng), g(rng))));
    in.cov_ref.push_back(bc::Mat3::Identity() * std::max(s.sigma_ref * s.sigma_ref, 1e-14));
  }
  in.R_w_m_open0 = bf::InterpolateRotation(in.imu.t_s, in.R_w_m_true, in.t_open_s);
  // stage_b criterion needs per-IMU estimates; the suite uses replay.
  return in;
}

bf::StageCOptions Options() {
  bf::StageCOptions opt;
  opt.criterion = bf::BacCriterion::kReplay;
  opt.bac2_imus = {};
  opt.horizons_s = {0.25, 1.0, 2.0, 5.0};
  opt.hold = bf::RateHold::kZeroOrder;
  return opt;
}

// The same track with its IMUs in the order `perm` (new IMU j = old IMU perm[j]).
bf::StageCInput Permuted(const bf::StageCInput& in, const std::vector<int>& perm) {
  bf::StageCInput out = in;
  for (size_t j = 0; j < perm.size(); ++j) {
    out.calibs[j] = in.calibs[perm[j]];
    out.biases[j] = in.biases[perm[j]];
    out.densities[j] = in.densities[perm[j]];
    out.imu.w.middleRows(3 * j, 3) = in.imu.w.middleRows(3 * perm[j], 3);
  }
  return out;
}

std::vector<std::string> AllEstimatorNames() {
  std::vector<std::string> names;
  for (const auto& e : bf::RegisteredEstimators()) names.push_back(e.name);
  for (const auto& e : bf::RegisteredStreamingEstimators()) names.push_back(e.name);
  return names;
}

const std::vector<double>& Errors(const bf::StageCResult& r, const std::string& name) {
  const auto it = r.angle_rad.find(name);
  if (it == r.angle_rad.end()) {
    const auto f = r.failed_methods.find(name);
    ADD_FAILURE() << name << " not scored: " << (f == r.failed_methods.end() ? "absent" : f->second);
    static const std::vector<double> none;
    return none;
  }
  return it->second;
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, FiniteOnANoisyTrackWithAFailingAxis) {
  const auto r = bf::RunStageC(MakeTrack({}), Options());
  const auto& e = Errors(r, GetParam());
  ASSERT_EQ(e.size(), 4u);
  for (double v : e) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_LT(v, 0.1) << "rad: not a usable orientation";
  }
}

TEST_P(Conformance, InvariantToTheOrderOfTheImus) {
  const auto in = MakeTrack({});
  const auto a = bf::RunStageC(in, Options());
  const auto b = bf::RunStageC(Permuted(in, {2, 0, 1}), Options());
  const auto& ea = Errors(a, GetParam());
  const auto& eb = Errors(b, GetParam());
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t q = 0; q < ea.size(); ++q) EXPECT_NEAR(ea[q], eb[q], 1e-9) << "horizon " << q;
}

TEST_P(Conformance, ExactOnANoiseFreeConstantRotation) {
  TrackSpec s;
  s.constant_rate = true;
  s.noise = 0.0;
  s.sigma_ref = 0.0;
  s.bad = -1;
  auto in = MakeTrack(s);
  for (auto& d : in.densities) d.noise_density = 1e-4;  // densities stay positive
  const auto r = bf::RunStageC(in, Options());
  for (double v : Errors(r, GetParam())) EXPECT_LT(v, 1e-10);
}

INSTANTIATE_TEST_SUITE_P(EveryRegisteredEstimator, Conformance, ::testing::ValuesIn(AllEstimatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace

TEST(Baselines, TheBuiltInsAreRegistered) {
  const auto names = AllEstimatorNames();
  for (const char* m : {"noise_weighted", "median_axes", "kf_virtual_gyro", "bac_online", "mse_weighted"})
    EXPECT_NE(std::find(names.begin(), names.end(), m), names.end()) << m;
  // One name space for both kinds.
  EXPECT_THROW(bf::RegisterStreamingEstimator("noise_weighted", "dup", bf::MakeMedianAxesStream),
               std::invalid_argument);
  EXPECT_THROW(bf::RegisterEstimator("median_axes", "dup",
                                     [](const bf::WindowEvidence& ev) { return bf::MakeAve(ev.calibs, ev.biases); }),
               std::invalid_argument);
}

TEST(Baselines, NoiseWeightedIsInverseVarianceAndAveForEqualDensities) {
  TrackSpec s;
  s.identity_c = true;
  const auto in = MakeTrack(s);
  const auto ave = bf::MakeAve(in.calibs, in.biases);
  const auto nw = bf::MakeNoiseWeighted(in.densities, in.calibs, in.biases);
  EXPECT_LT((nw.M - ave.M).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((nw.c - ave.c).cwiseAbs().maxCoeff(), 1e-14);
  // Identity mountings and C: axis alpha is sum_i y_ia / N_ia^2 / sum_i 1 / N_ia^2.
  std::vector<bf::GyroCalibration> calibs(3);
  std::vector<bf::ImuNoiseDensities> dens(3);
  dens[0].axis_noise_density = bc::Vec3(1e-4, 2e-4, 1e-4);
  dens[1].axis_noise_density = bc::Vec3(2e-4, 1e-4, 0.0);  // z: noise_density
  dens[2].noise_density = 4e-4;
  const std::vector<bc::Vec3> zero(3, bc::Vec3::Zero());
  const auto f = bf::MakeNoiseWeighted(dens, calibs, zero);
  for (int a = 0; a < 3; ++a) {
    double total = 0.0;
    for (int i = 0; i < 3; ++i) total += 1.0 / std::pow(bf::AxisNoiseDensity(dens[i])(a), 2);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(f.M(a, 3 * i + a), 1.0 / std::pow(bf::AxisNoiseDensity(dens[i])(a), 2) / total, 1e-14);
  }
  EXPECT_NEAR(bf::AxisNoiseDensity(dens[1])(2), dens[1].noise_density, 0.0);
  // Without densities it says what it lacks (RunStageC lists it as failed).
  auto no = MakeTrack({});
  no.densities.clear();
  const auto r = bf::RunStageC(no, Options());
  ASSERT_TRUE(r.failed_methods.count("noise_weighted"));
  EXPECT_NE(r.failed_methods.at("noise_weighted").find("noise densities"), std::string::npos);
  ASSERT_TRUE(r.failed_methods.count("kf_virtual_gyro"));
}

TEST(Baselines, MedianAxesIsTheMedianAndAveForTwoImus) {
  std::vector<bf::GyroCalibration> calibs(3);
  const std::vector<bc::Vec3> zero(3, bc::Vec3::Zero());
  Eigen::VectorXd w(9);
  w << 1, 5, -2, 3, 4, 0, 2, 100, -1;  // IMU 1 x, IMU 2 y: outliers
  EXPECT_LT((bf::MedianAxesRate(calibs, zero, w) - bc::Vec3(2, 5, -1)).norm(), 1e-15);
  TrackSpec s;
  s.n = 2;
  s.bad = -1;
  const auto in = MakeTrack(s);
  const auto r = bf::RunStageC(in, Options());
  for (size_t q = 0; q < r.horizons_s.size(); ++q)
    EXPECT_NEAR(r.angle_rad.at("median_axes")[q], r.angle_rad.at("ave")[q], 1e-12);
  // One failing axis: the median is not pulled by it, the mean is.
  const auto f = bf::RunStageC(MakeTrack({}), Options());
  EXPECT_LT(f.angle_rad.at("median_axes")[3], f.angle_rad.at("ave")[3]);
}

TEST(Baselines, OnlineBacEqualsBatchBacUnderTheReplayCriterion) {
  for (auto hold : {bf::RateHold::kZeroOrder, bf::RateHold::kLinear})
    for (uint64_t seed : {1, 2, 3}) {
      TrackSpec s;
      s.seed = seed;
      auto opt = Options();
      opt.hold = hold;
      const auto r = bf::RunStageC(MakeTrack(s), opt);
      for (size_t q = 0; q < r.horizons_s.size(); ++q)
        EXPECT_NEAR(r.angle_rad.at("bac_online")[q], r.angle_rad.at("bac")[q], 1e-12) << "seed " << seed;
    }
  // One IMU: not applicable, left out without a failure.
  TrackSpec one;
  one.n = 1;
  one.bad = -1;
  auto opt = Options();
  const auto r = bf::RunStageC(MakeTrack(one), opt);
  EXPECT_FALSE(r.angle_rad.count("bac_online"));
  EXPECT_FALSE(r.failed_methods.count("bac_online"));
  EXPECT_TRUE(r.angle_rad.count("median_axes") && r.angle_rad.count("kf_virtual_gyro"));
}

// The Kalman filter: with the references it learns a bias stage B got wrong, so its open loop
// beats AVE's on the same wrong biases; its rate-noise estimate follows the motion.
TEST(Baselines, KalmanFilterLearnsAWrongBiasFromTheReferences) {
  TrackSpec s;
  s.bad = -1;
  auto in = MakeTrack(s);
  const auto truth = in.biases;
  for (auto& b : in.biases) b += bc::Vec3(2e-3, -1.5e-3, 1e-3);  // stage B off by ~0.15 deg/s
  const auto r = bf::RunStageC(in, Options());
  for (size_t q = 1; q < r.horizons_s.size(); ++q)
    EXPECT_LT(r.angle_rad.at("kf_virtual_gyro")[q], 0.5 * r.angle_rad.at("ave")[q]) << "horizon " << q;
  // The filter itself: its biases at the open loop near the truth.
  bf::KfVirtualGyro kf(in.calibs, in.biases, in.densities);
  size_t j = 0;
  for (int k = 0; in.imu.t_s[k] <= in.t_open_s; ++k) {
    kf.AddImu(in.imu.t_s[k], in.imu.w.col(k));
    for (; j < in.t_ref_s.size() && in.t_ref_s[j] <= in.imu.t_s[k]; ++j)
      kf.AddReference(in.t_ref_s[j], in.R_w_m_ref[j], in.cov_ref[j]);
  }
  for (int i = 0; i < 3; ++i) EXPECT_LT((kf.Biases()[i] - truth[i]).norm(), 5e-4) << "IMU " << i;
  EXPECT_GT(kf.RatePsd(), 1e-3);
  EXPECT_TRUE(kf.Covariance().allFinite());
}

// A streamed affine map is scored exactly as the map itself: the streaming path integrates the
// same rate over the same intervals.
TEST(Baselines, StreamedAffineMapEqualsTheBatchPath) {
  const auto in = MakeTrack({});
  for (auto hold : {bf::RateHold::kZeroOrder, bf::RateHold::kLinear}) {
    auto opt = Options();
    opt.hold = hold;
    opt.horizons_s = {0.0, 0.0101, 0.5, 4.99};
    const auto r = bf::RunStageC(in, opt);
    bf::RegisteredStreamingEstimator ave_stream{"ave_stream", "", [&](const bf::StreamContext& c) {
                                                  const auto f = bf::MakeAve(c.evidence.calibs, c.evidence.biases);
                                                  return std::make_unique<bf::PerSampleStream>(
                                                      3, c.hold, [f](const Eigen::VectorXd& w) { return f.Apply(w); });
                                                }};
    bf::StreamContext ctx;
    ctx.evidence.calibs = in.calibs;
    ctx.evidence.biases = in.biases;
    ctx.t_open_s = in.t_open_s;
    ctx.hold = hold;
    const int k_last = static_cast<int>(15.0 * kImuHz) - 1;
    const auto rates =
        bf::StreamOpenLoopRates(ave_stream, ctx, in.imu, 0, k_last, in.t_ref_s, in.R_w_m_ref, in.cov_ref);
    EXPECT_EQ(rates.t_s.front(), in.t_open_s);
    bf::LinearFusion id;
    id.M = bc::Mat3::Identity();
    std::vector<double> t_q;
    for (double h : opt.horizons_s) t_q.push_back(in.t_open_s + h);
    const auto R = bf::IntegrateToTimes(id, in.R_w_m_open0, in.t_open_s, rates, t_q, hold);
    const auto R_ave =
        bf::IntegrateToTimes(bf::MakeAve(in.calibs, in.biases), in.R_w_m_open0, in.t_open_s, in.imu, t_q, hold);
    for (size_t q = 0; q < t_q.size(); ++q) EXPECT_LT(bc::AngleBetween(R[q], R_ave[q]), 1e-13) << "query " << q;
  }
}
