// Stage B's reference weighting (fusion::ReferenceWeighting) through the per-track pipeline
// FuseTrack, on synthetic tracks whose gyro noise matches the densities given and whose
// references carry per-frame covariances: fixed is the stated pipeline with every covariance
// sigma^2 I, rescaled the stated one with each covariance times the first solve's chi2/dof.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/track_fusion.h"
#include "common/message_of.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;
using bacsim::testutil::MessageOf;

namespace {
constexpr double kImuHz = 200.0, kCamHz = 30.0, kDeg = M_PI / 180.0;
constexpr double kNoiseDensity = 2e-4;  // [rad/s/sqrt(Hz)]

bc::Vec3 TrueRateM(double t) {
  return bc::Vec3(0.8 * std::sin(2.1 * t) + 0.3 * std::sin(5.3 * t + 0.4),
                  0.6 * std::cos(1.7 * t + 0.2) - 0.2 * std::sin(4.1 * t),
                  0.7 * std::sin(1.3 * t + 1.0) + 0.25 * std::cos(6.2 * t));
}

struct Synthetic {
  bf::MultiImuSeries imu;
  std::vector<bc::Mat3> R_w_m_true;
  std::vector<bf::OrientationReference> refs;  // aided part, [0, 5] s
  std::vector<bf::GyroCalibration> calibs;
  std::vector<bf::ImuNoiseDensities> dens;
};

// Three IMUs with constant biases and white noise of kNoiseDensity over 8 s (zero-order hold,
// exact); references at 30 Hz over the first 5 s, frame j drawn with per-axis noise sigma_j (0.01
// to 0.1 deg, varying from frame to frame) and stating stated_factor^2 sigma_j^2 I.
Synthetic MakeSynthetic(double stated_factor, uint64_t seed) {
  Synthetic s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const std::vector<bc::Mat3> mount = {bc::Mat3::Identity(), bc::Exp(bc::Vec3(0.05, -0.03, 0.04)),
                                       bc::Exp(bc::Vec3(-0.04, 0.06, -0.02))};
  const std::vector<bc::Vec3> bias = {bc::Vec3(0.002, -0.001, 0.0015), bc::Vec3(-0.003, 0.002, 0.001),
                                      bc::Vec3(0.001, 0.0025, -0.002)};
  s.calibs.resize(3);
  for (int i = 0; i < 3; ++i) s.calibs[i].R_m_i = mount[i];
  bf::ImuNoiseDensities d;
  d.noise_density = kNoiseDensity;
  d.bias_random_walk = 1e-5;
  s.dens.assign(3, d);
  const int K = static_cast<int>(8.0 * kImuHz) + 1;
  const double sigma_sample = kNoiseDensity * std::sqrt(kImuHz);
  s.imu.w.resize(9, K);
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kImuHz;
    s.imu.t_s.push_back(t);
    s.R_w_m_true.push_back(R);
    for (int i = 0; i < 3; ++i) {
      const bc::Vec3 w = mount[i].transpose() * TrueRateM(t) + bias[i];
      s.imu.w.block<3, 1>(3 * i, k) = w + sigma_sample * bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, TrueRateM(t), 1.0 / kImuHz);
  }
  for (int j = 0; j <= 150; ++j) {
    const double t = j / kCamHz;
    const int k = static_cast<int>(std::floor(t * kImuHz + 1e-9));
    const bc::Mat3 R_t = s.R_w_m_true[k] * bc::Exp(TrueRateM(s.imu.t_s[k]) * (t - s.imu.t_s[k]));
    const double sigma = (0.01 + 0.09 * std::abs(std::sin(0.7 * j))) * kDeg;
    bf::OrientationReference r;
    r.t_s = t;
    r.R_w_m = R_t * bc::Exp(sigma * bc::Vec3(g(rng), g(rng), g(rng)));
    r.cov = bc::Mat3::Identity() * std::pow(stated_factor * sigma, 2);
    s.refs.push_back(r);
  }
  return s;
}

bf::TrackFusionOptions Options(bf::ReferenceWeighting w, double fixed_sigma_rad = 0.05 * kDeg) {
  bf::TrackFusionOptions o;
  o.aided_end_s = 5.0;
  o.open_loop_s = 2.0;
  o.stage_c.hold = bf::RateHold::kZeroOrder;  // the synthetic truth follows Assumption 1 exactly
  o.stage_c.bac_window = 30;
  o.reference.weighting = w;
  o.reference.fixed_sigma_rad = fixed_sigma_rad;
  return o;
}

bf::TrackFusionResult Fuse(const Synthetic& s, const std::vector<bf::OrientationReference>& refs,
                           const bf::TrackFusionOptions& o) {
  return bf::FuseTrack(s.imu, s.R_w_m_true, refs, s.calibs, s.dens, o);
}

// The same stage B and stage C, bit for bit.
void ExpectSame(const bf::TrackFusionResult& a, const bf::TrackFusionResult& b) {
  ASSERT_EQ(a.stage_b.imus.size(), b.stage_b.imus.size());
  for (size_t i = 0; i < a.stage_b.imus.size(); ++i) {
    EXPECT_EQ(a.stage_b.imus[i].bias_end, b.stage_b.imus[i].bias_end) << "imu" << i;
    EXPECT_EQ(a.stage_b.imus[i].chi2_per_dof, b.stage_b.imus[i].chi2_per_dof) << "imu" << i;
  }
  EXPECT_EQ(a.stage_b_chi2_dof, b.stage_b_chi2_dof);
  EXPECT_EQ(a.stage_c.angle_rad, b.stage_c.angle_rad);
}

double MaxBiasDifference(const bf::TrackFusionResult& a, const bf::TrackFusionResult& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.stage_b.imus.size(); ++i)
    m = std::max(m, (a.stage_b.imus[i].bias_end - b.stage_b.imus[i].bias_end).norm());
  return m;
}

}  // namespace

TEST(ReferenceWeighting, NamesAreTheFileAndCommandLineSpellings) {
  EXPECT_STREQ(bf::ToString(bf::ReferenceWeighting::kFixed), "fixed");
  EXPECT_STREQ(bf::ToString(bf::ReferenceWeighting::kStated), "stated");
  EXPECT_STREQ(bf::ToString(bf::ReferenceWeighting::kRescaled), "rescaled");
  // One default, the one the library, the scenario and the command line take.
  EXPECT_EQ(bf::ReferenceWeightingOptions{}.weighting, bf::kDefaultReferenceWeighting);
  EXPECT_EQ(bf::ReferenceWeightingOptions{}.fixed_sigma_rad, bf::kDefaultRefSigmaDeg * M_PI / 180.0);
}

TEST(ReferenceWeighting, MedianChi2PerDofOverTheImus) {
  bf::StageBResult r;
  EXPECT_EQ(r.MedianChi2PerDof(), 0.0);
  for (double c : {5.0, 0.5, 1.5}) {
    r.imus.emplace_back();
    r.imus.back().chi2_per_dof = c;
  }
  EXPECT_EQ(r.MedianChi2PerDof(), 1.5);  // one bad IMU does not move it
  r.imus.pop_back();
  EXPECT_EQ(r.MedianChi2PerDof(), 2.75);  // even count: the middle two's mean
}

TEST(ReferenceWeighting, FixedIsEveryFrameWithTheFixedSigma) {
  const Synthetic s = MakeSynthetic(1.0, 11);
  const double sigma = 0.03 * kDeg;
  std::vector<bf::OrientationReference> uniform = s.refs;
  for (auto& r : uniform) r.cov = bc::Mat3::Identity() * sigma * sigma;
  const auto fixed = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kFixed, sigma));
  ExpectSame(fixed, Fuse(s, uniform, Options(bf::ReferenceWeighting::kStated)));
  EXPECT_EQ(fixed.reference_scale, 1.0);
  // ... and not the stated weighting of these frames, whose sigmas differ tenfold.
  const auto stated = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kStated));
  EXPECT_GT(MaxBiasDifference(fixed, stated), 1e-7);
  // The stated weighting with consistent covariances and densities: chi2/dof near 1.
  EXPECT_GT(stated.stage_b_chi2_dof, 0.8);
  EXPECT_LT(stated.stage_b_chi2_dof, 1.25);
}

TEST(ReferenceWeighting, RescaledIsTheStatedCovarianceTimesTheFirstChi2) {
  // Covariances stated 3x too large in sigma: the stated fit's chi2/dof falls well below 1.
  const Synthetic s = MakeSynthetic(3.0, 12);
  const auto stated = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kStated));
  EXPECT_LT(stated.stage_b_chi2_dof, 0.6);
  const auto rescaled = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kRescaled));
  EXPECT_EQ(rescaled.reference_scale, stated.stage_b_chi2_dof);
  std::vector<bf::OrientationReference> scaled = s.refs;
  for (auto& r : scaled) r.cov *= stated.stage_b_chi2_dof;
  ExpectSame(rescaled, Fuse(s, scaled, Options(bf::ReferenceWeighting::kStated)));
  // The rescaled fit is nearer chi2/dof 1 than the stated one.
  EXPECT_LT(std::abs(rescaled.stage_b_chi2_dof - 1.0), std::abs(stated.stage_b_chi2_dof - 1.0));
  EXPECT_GT(rescaled.stage_b_chi2_dof, 0.7);
}

TEST(ReferenceWeighting, StatedKeepsTheGivenCovariances) {
  const Synthetic s = MakeSynthetic(1.0, 13);
  const auto a = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kStated, 0.2 * kDeg));
  const auto b = Fuse(s, s.refs, Options(bf::ReferenceWeighting::kStated, 0.01 * kDeg));
  ExpectSame(a, b);  // the fixed sigma plays no part
  EXPECT_EQ(a.reference_scale, 1.0);
}

TEST(ReferenceWeighting, FixedNeedsAPositiveSigma) {
  const Synthetic s = MakeSynthetic(1.0, 14);
  for (double bad : {0.0, -1e-4, std::nan("")}) {
    const std::string m = MessageOf([&] { Fuse(s, s.refs, Options(bf::ReferenceWeighting::kFixed, bad)); });
    EXPECT_NE(m.find("reference weighting fixed: the fixed sigma must be > 0 rad"), std::string::npos) << m;
  }
}
