// Stage C on synthetic tracks without the simulator: BAC's choice, the oracle, every method's
// open-loop error at the horizons.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/open_loop.h"
#include "bacsim/fusion/track_fusion.h"
#include "common/message_of.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {
constexpr double kImuHz = 342.0, kCamHz = 30.0;

bc::Vec3 TrueRateM(double t) {
  return bc::Vec3(0.8 * std::sin(2.1 * t) + 0.3 * std::sin(5.3 * t + 0.4),
                  0.6 * std::cos(1.7 * t + 0.2) - 0.2 * std::sin(4.1 * t),
                  0.7 * std::sin(1.3 * t + 1.0) + 0.25 * std::cos(6.2 * t));
}

// Three IMUs; IMU `bad` has an unknown scale error on axis `axis`; references with noise sigma_ref.
bf::StageCInput MakeTrack(int bad, int axis, double scale, double sigma_ref, uint64_t seed) {
  bf::StageCInput in;
  const std::vector<bc::Mat3> mount = {bc::Mat3::Identity(), bc::Exp(bc::Vec3(0.05, -0.03, 0.04)),
                                       bc::Exp(bc::Vec3(-0.04, 0.06, -0.02))};
  in.calibs.resize(3);
  for (int i = 0; i < 3; ++i) in.calibs[i].R_m_i = mount[i];
  in.biases.assign(3, bc::Vec3::Zero());
  const int K = static_cast<int>(15.0 * kImuHz) + 1;
  in.imu.w.resize(9, K);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1e-3), gr(0.0, sigma_ref);
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kImuHz;
    in.imu.t_s.push_back(t);
    in.R_w_m_true.push_back(R);
    for (int i = 0; i < 3; ++i) {
      bc::Vec3 w = mount[i].transpose() * TrueRateM(t);
      if (i == bad) w(axis) *= scale;
      in.imu.w.block<3, 1>(3 * i, k) = w + bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, TrueRateM(t), 1.0 / kImuHz);
  }
  in.t_open_s = 10.0;
  // Camera references at 30 fps over the aided part: truth at the IMU sample nearest below.
  for (int j = 0; j <= 300; ++j) {
    const double t = j / kCamHz;
    const int k = static_cast<int>(std::floor(t * kImuHz + 1e-9));
    // Truth between samples: the held rate of sample k (Assumption 1).
    const bc::Mat3 R_t = in.R_w_m_true[k] * bc::Exp(TrueRateM(in.imu.t_s[k]) * (t - in.imu.t_s[k]));
    in.t_ref_s.push_back(t);
    in.R_w_m_ref.push_back(R_t * bc::Exp(bc::Vec3(gr(rng), gr(rng), gr(rng))));
  }
  const int k_open = static_cast<int>(10.0 * kImuHz);
  in.R_w_m_open0 = in.R_w_m_true[k_open];
  return in;
}

// Camera frames over the open loop (score_against camera): 30 fps from t_open to the track's end,
// the exact orientation times a rotation noise of sigma_ref per axis; the frame at t_open is the
// last aided reference, which the open loop then starts from.
void AddScoreFrames(bf::StageCInput* in, double sigma_ref, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gr(0.0, sigma_ref);
  in->score_period_s = 1.0 / kCamHz;
  for (int j = 300; j <= 450; ++j) {
    const double t = j / kCamHz;
    in->t_score_s.push_back(t);
    in->R_w_m_score.push_back(j == 300 ? in->R_w_m_ref.back()
                                       : bf::InterpolateRotation(in->imu.t_s, in->R_w_m_true, t) *
                                             bc::Exp(bc::Vec3(gr(rng), gr(rng), gr(rng))));
  }
  in->R_w_m_open0 = in->R_w_m_ref.back();
}

bf::StageCOptions ReplayOptions(std::vector<double> horizons_s) {
  bf::StageCOptions opt;
  opt.hold = bf::RateHold::kZeroOrder;
  opt.criterion = bf::BacCriterion::kReplay;
  opt.bac_window = 60;
  opt.horizons_s = std::move(horizons_s);
  return opt;
}
}  // namespace

TEST(StageC, HorizonGrid) {
  const auto h = bf::HorizonGrid(5.0, 0.5, {0.25, 1.0, 5.0});
  EXPECT_EQ(h.size(), 12u);
  EXPECT_DOUBLE_EQ(h.front(), 0.0);
  EXPECT_DOUBLE_EQ(h[1], 0.25);
  EXPECT_DOUBLE_EQ(h.back(), 5.0);
}

// With exact references the replay criterion and the oracle both avoid the corrupted axis, and BAC
// beats AVE at 2 s; every method starts with zero error.
TEST(StageC, ReplayCriterionAvoidsCorruptedAxis) {
  for (int axis = 0; axis < 3; ++axis) {
    auto in = MakeTrack(2, axis, 1.02, 0.0, 10 + axis);
    bf::StageCOptions opt;
    opt.hold = bf::RateHold::kZeroOrder;  // the synthetic truth follows Assumption 1 exactly
    opt.criterion = bf::BacCriterion::kReplay;
    opt.bac_window = 60;
    opt.horizons_s = bf::HorizonGrid(5.0, 0.5, {});
    const auto r = bf::RunStageC(in, opt);
    EXPECT_NE(r.bac.imu_of_axis[axis], 2);
    EXPECT_NE(r.oracle.imu_of_axis[axis], 2);
    for (const auto& [name, ang] : r.angle_rad) {
      ASSERT_EQ(ang.size(), opt.horizons_s.size()) << name;
      EXPECT_LT(ang[0], 1e-12) << name;
    }
    EXPECT_LT(r.angle_rad.at("bac")[4], r.angle_rad.at("ave")[4]);
    EXPECT_TRUE(r.angle_rad.count("bac2") && r.angle_rad.count("imu2") && r.angle_rad.count("oracle"));
  }
}

// With reference noise far above the per-axis error signal, BAC's choice no longer tracks the
// oracle: over many tracks the agreement falls well below the clean case.
TEST(StageC, ReferenceNoiseDegradesTheChoice) {
  int agree_clean = 0, agree_noisy = 0, total = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    bf::StageCOptions opt;
    opt.hold = bf::RateHold::kZeroOrder;  // the synthetic truth follows Assumption 1 exactly
    opt.criterion = bf::BacCriterion::kReplay;
    opt.bac_window = 30;
    opt.horizons_s = {0.0, 1.0};
    const auto clean = bf::RunStageC(MakeTrack(1, 1, 1.003, 0.0, seed), opt);
    const auto noisy = bf::RunStageC(MakeTrack(1, 1, 1.003, 0.01, seed), opt);
    for (int a = 0; a < 3; ++a) {
      agree_clean += clean.bac.imu_of_axis[a] == clean.oracle.imu_of_axis[a];
      agree_noisy += noisy.bac.imu_of_axis[a] == noisy.oracle.imu_of_axis[a];
      ++total;
    }
  }
  EXPECT_GE(agree_clean, total * 3 / 4);
  EXPECT_LT(agree_noisy, agree_clean);
}

TEST(StageC, BadInput) {
  auto in = MakeTrack(-1, 0, 1.0, 0.0, 1);
  bf::StageCOptions opt;
  opt.hold = bf::RateHold::kZeroOrder;
  opt.horizons_s = {0.0, 1.0};
  opt.criterion = bf::BacCriterion::kStageB;  // no stage-B estimates given
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
  opt.criterion = bf::BacCriterion::kReplay;
  opt.bac_window = 1000;
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
  opt.bac_window = 30;
  opt.horizons_s = {6.0};
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
  opt.horizons_s = {1.0};
  opt.bac2_imus = {0, 5};
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
}

// Camera frames equal to the truth, scored on horizons that fall on frame times: the same numbers
// as the truth path, for every method and horizon.
TEST(StageC, CameraScoresEqualTruthScoresWithExactFrames) {
  const auto truth_in = MakeTrack(2, 1, 1.02, 0.0, 21);
  auto cam_in = truth_in;
  AddScoreFrames(&cam_in, 0.0, 5);
  const auto opt = ReplayOptions(bf::HorizonGrid(5.0, 0.1, {}));  // every third frame
  const auto truth = bf::RunStageC(truth_in, opt);
  const auto cam = bf::RunStageC(cam_in, opt);
  ASSERT_EQ(cam.angle_rad.size(), truth.angle_rad.size());
  EXPECT_EQ(cam.bac.imu_of_axis, truth.bac.imu_of_axis);
  for (const auto& [name, ang] : truth.angle_rad) {
    const auto& ang_cam = cam.angle_rad.at(name);
    ASSERT_EQ(ang_cam.size(), ang.size()) << name;
    for (size_t q = 0; q < ang.size(); ++q) {
      EXPECT_NEAR(ang_cam[q], ang[q], 1e-9) << name << " at h = " << opt.horizons_s[q];
      EXPECT_NEAR(cam.t_scored_s[q], 10.0 + opt.horizons_s[q], 1e-12);
    }
  }
  EXPECT_GT(truth.angle_rad.at("imu2").back(), 1e-3);  // the corrupted IMU does drift
}

// Noisy camera frames: zero error at h = 0 (the start is that frame), then the scores carry the
// two references' noise (start and scored frame, each sigma per axis: mean norm 2.26 sigma),
// far above the gyros' own drift over the first second, which the truth path shows.
TEST(StageC, CameraScoresCarryTheReferenceNoise) {
  const double sigma = 1e-3;  // [rad]
  const auto truth_in = MakeTrack(-1, 0, 1.0, sigma, 31);
  auto cam_in = truth_in;
  AddScoreFrames(&cam_in, sigma, 7);
  const auto opt = ReplayOptions(bf::HorizonGrid(1.0, 0.05, {}));
  const auto truth = bf::RunStageC(truth_in, opt);
  const auto cam = bf::RunStageC(cam_in, opt);
  for (const auto& [name, ang] : cam.angle_rad) {
    EXPECT_LT(ang[0], 1e-12) << name;
    double mean_cam = 0.0, mean_truth = 0.0;
    for (size_t q = 1; q < ang.size(); ++q) {
      EXPECT_GT(ang[q], 0.1 * sigma) << name << " at h = " << opt.horizons_s[q];
      mean_cam += ang[q] / (ang.size() - 1);
      mean_truth += truth.angle_rad.at(name)[q] / (ang.size() - 1);
    }
    EXPECT_GT(mean_cam, 1.3 * sigma) << name;
    EXPECT_LT(mean_cam, 3.5 * sigma) << name;
    EXPECT_LT(mean_truth, 0.2 * sigma) << name;
  }
  // Each horizon is scored at the frame nearest to it; halfway between two frames, the earlier.
  for (size_t q = 0; q < opt.horizons_s.size(); ++q)
    EXPECT_LE(std::abs(cam.t_scored_s[q] - (10.0 + opt.horizons_s[q])), 0.5 / kCamHz + 1e-9) << q;
  EXPECT_NEAR(cam.t_scored_s[1], 10.0 + 1.0 / kCamHz, 1e-9);  // h = 0.05: frames 10.033, 10.067
}

// A dropped frame is replaced by its neighbour (within one period); two in a row leave a horizon
// without a frame, which is refused naming it.
TEST(StageC, CameraScoresAcrossDroppedFrames) {
  auto in = MakeTrack(-1, 0, 1.0, 0.0, 41);
  AddScoreFrames(&in, 0.0, 9);
  const auto opt = ReplayOptions({0.0, 0.5, 1.0});
  auto drop = [&in](double t_from, double t_to) {
    for (size_t j = 0; j < in.t_score_s.size();)
      if (in.t_score_s[j] > t_from && in.t_score_s[j] < t_to) {
        in.t_score_s.erase(in.t_score_s.begin() + j);
        in.R_w_m_score.erase(in.R_w_m_score.begin() + j);
      } else {
        ++j;
      }
  };
  drop(10.49, 10.51);  // the frame at 10.5 s
  const auto r = bf::RunStageC(in, opt);
  EXPECT_NEAR(r.t_scored_s[1], 10.5 - 1.0 / kCamHz, 1e-9);
  EXPECT_EQ(bf::NearestScoreFrame(in.t_score_s, 1.0 / kCamHz, 10.5, 10.0, 15.0),
            bf::NearestScoreFrame(in.t_score_s, 1.0 / kCamHz, 10.5 - 1.0 / kCamHz, 10.0, 15.0));
  EXPECT_EQ(bf::NearestScoreFrame(in.t_score_s, 1.0 / kCamHz, 14.99, 10.0, 14.9), -1);  // beyond t_max
  drop(10.95, 11.05);  // the frames at 10.967, 11.0 and 11.033 s
  try {
    bf::RunStageC(in, opt);
    FAIL() << "a horizon without a camera frame was scored";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera lost the screen in the open loop at h = 1 s"), std::string::npos)
        << e.what();
  }
  in.score_period_s = 0.0;
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
  in.score_period_s = 1.0 / kCamHz;
  in.R_w_m_score.pop_back();
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
}

// BAC-2's IMU spec, the one parser of the scenario files and the command line.
TEST(StageC, ParseBac2Imus) {
  EXPECT_EQ(bf::ParseBac2Imus("1,2"), (std::vector<int>{1, 2}));
  EXPECT_EQ(bf::ParseBac2Imus(" 2 , 0 "), (std::vector<int>{2, 0}));
  EXPECT_TRUE(bf::ParseBac2Imus("").empty());
  EXPECT_TRUE(bf::ParseBac2Imus("  ").empty());
  EXPECT_EQ(bf::Bac2ImusToString({0, 3}), "0,3");
  EXPECT_EQ(bf::Bac2ImusToString({}), "");
  const auto error = [](const std::string& spec) {
    try {
      bf::ParseBac2Imus(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("1,1"), "the two IMUs of BAC-2 must differ, got '1,1' (BAC-2 of one IMU is that IMU)");
  EXPECT_EQ(error("1"), "BAC-2 takes exactly two IMUs \"i,j\" (or \"\" for none), got '1'");
  EXPECT_EQ(error("0,1,2"), "BAC-2 takes exactly two IMUs \"i,j\" (or \"\" for none), got '0,1,2'");
  EXPECT_EQ(error("0;1"), "BAC-2 takes exactly two IMUs \"i,j\" (or \"\" for none), got '0;1'");
  EXPECT_EQ(error("x,1"), "'x' in 'x,1' is not an IMU number (0-based, imu0 = 0)");
  EXPECT_EQ(error("1,+2"), "'+2' in '1,+2' is not an IMU number (0-based, imu0 = 0)");
  EXPECT_EQ(error("1,99999999999"), "'99999999999' in '1,99999999999' is not an IMU number (0-based, imu0 = 0)");
}

// The names the files and the command line use, one per value.
TEST(StageC, ChoiceNames) {
  EXPECT_STREQ(bf::ToString(bf::BacCriterion::kStageB), "stage_b");
  EXPECT_STREQ(bf::ToString(bf::BacCriterion::kReplay), "replay");
  EXPECT_STREQ(bf::ToString(bf::ScoreAgainst::kTruth), "truth");
  EXPECT_STREQ(bf::ToString(bf::ScoreAgainst::kCamera), "camera");
  EXPECT_STREQ(bf::ToString(bf::RateHold::kLinear), "linear");
  EXPECT_STREQ(bf::ToString(bf::RateHold::kZeroOrder), "zero_order");
}

// ---------------------------------------------------------------------------------------------
// Issue 23, point 3: a non-finite or implausible sample in the data stage C integrates refuses
// the track, naming the sample; before, one 1e200 sample in the open loop gave -nan for every
// method using that IMU (and the hybrids vanished without a word).

namespace {
using bacsim::testutil::MessageOf;

// Every angle of every method is finite.
bool AllFinite(const bf::StageCResult& r) {
  for (const auto& [name, ang] : r.angle_rad)
    for (double a : ang)
      if (!std::isfinite(a)) return false;
  return true;
}
}  // namespace

TEST(StageCHardening, ImplausibleOpenLoopSampleRefusesTheTrack) {
  const bf::StageCOptions opt = ReplayOptions({0.0, 1.0, 2.0, 5.0});
  const int k = static_cast<int>(12.0 * kImuHz);  // 2 s into the open loop
  for (double bad :
       {1e200, -150.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    auto in = MakeTrack(-1, 0, 1.0, 0.0, 3);
    in.imu.w(3, k) = bad;  // IMU 1, axis x
    std::string msg;
    EXPECT_THROW(
        try { bf::RunStageC(in, opt); } catch (const std::invalid_argument& e) {
          msg = e.what();
          throw;
        },
        std::invalid_argument)
        << "sample " << bad;
    EXPECT_NE(msg.find("rate of IMU 1 axis x at sample " + std::to_string(k)), std::string::npos) << msg;
  }
  // A plausible rate is scored; every angle finite.
  auto in = MakeTrack(-1, 0, 1.0, 0.0, 3);
  in.imu.w(3, k) = 90.0;
  const auto r = bf::RunStageC(in, opt);
  EXPECT_TRUE(AllFinite(r));
  for (const auto& [name, reason] : r.failed_methods)  // pruned_ave fails here: no reference covariance
    EXPECT_EQ(reason.find("not finite"), std::string::npos) << name << ": " << reason;
  EXPECT_TRUE(r.angle_rad.count("ave") && r.angle_rad.count("imu1") && r.angle_rad.count("mse_weighted"));
}

// The rule covers what is integrated only: a corrupt sample after the last scored time (beyond
// the one the linear hold reads) does not refuse the track; one at the start of BAC's window
// (the replay criterion and the oracle integrate it) does.
TEST(StageCHardening, OnlyTheIntegratedSpanIsChecked) {
  bf::StageCOptions opt = ReplayOptions({0.0, 1.0, 2.0});
  auto in = MakeTrack(-1, 0, 1.0, 0.0, 4);
  in.imu.w(5, static_cast<int>(13.5 * kImuHz)) = 1e200;
  const auto r = bf::RunStageC(in, opt);
  EXPECT_TRUE(AllFinite(r));
  EXPECT_TRUE(r.angle_rad.count("ave") && r.angle_rad.count("imu1") && r.angle_rad.count("bac"));

  auto w = MakeTrack(-1, 0, 1.0, 0.0, 4);
  const double t_window = w.t_ref_s[w.t_ref_s.size() - opt.bac_window];
  const int k = static_cast<int>(std::ceil(t_window * kImuHz)) + 1;
  w.imu.w(0, k) = 1e200;
  EXPECT_NE(MessageOf([&] { bf::RunStageC(w, opt); }).find("rate of IMU 0 axis x at sample " + std::to_string(k)),
            std::string::npos);
}

// A truth or score frame that is not a rotation refuses the track instead of scoring nan.
TEST(StageCHardening, NonFiniteScoringReferenceRefusesTheTrack) {
  const bf::StageCOptions opt = ReplayOptions({0.0, 1.0, 2.0});
  auto in = MakeTrack(-1, 0, 1.0, 0.0, 5);
  const int k = static_cast<int>(11.0 * kImuHz);  // the truth sample at h = 1 s
  in.R_w_m_true[k](0, 0) = std::numeric_limits<double>::quiet_NaN();
  in.R_w_m_true[k + 1](0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(MessageOf([&] { bf::RunStageC(in, opt); }).find("stage C: the truth at h = 1 s"), std::string::npos)
      << MessageOf([&] { bf::RunStageC(in, opt); });
  auto cam = MakeTrack(-1, 0, 1.0, 0.0, 5);
  AddScoreFrames(&cam, 0.0, 6);
  cam.R_w_m_score[30] = bc::Mat3::Constant(std::numeric_limits<double>::quiet_NaN());  // t = 11 s
  EXPECT_NE(MessageOf([&] { bf::RunStageC(cam, opt); }).find("stage C: the score frame at h = 1 s"), std::string::npos)
      << MessageOf([&] { bf::RunStageC(cam, opt); });
}

// The whole pipeline of `bacsim fuse` and every Monte Carlo track: the aided part is stage B's
// (already refused there), the open loop stage C's; either way the track is refused by the same
// limit, never scored with nan.
TEST(StageCHardening, FuseTrackRefusesAnImplausibleOpenLoopSample) {
  auto in = MakeTrack(-1, 0, 1.0, 0.05 * M_PI / 180.0, 7);
  std::vector<bf::OrientationReference> refs;
  for (size_t j = 0; j < in.t_ref_s.size(); ++j) {
    bf::OrientationReference r;
    r.t_s = in.t_ref_s[j];
    r.R_w_m = in.R_w_m_ref[j];
    r.cov = bc::Mat3::Identity() * std::pow(0.05 * M_PI / 180.0, 2);
    refs.push_back(r);
  }
  bf::TrackFusionOptions opt;
  opt.aided_end_s = 10.0;
  opt.open_loop_s = 3.0;
  opt.stage_c.bac_window = 30;
  const std::vector<bf::ImuNoiseDensities> dens(3);
  const auto clean = bf::FuseTrack(in.imu, in.R_w_m_true, refs, in.calibs, dens, opt);
  EXPECT_TRUE(AllFinite(clean.stage_c));
  const int k_open = static_cast<int>(12.0 * kImuHz);
  in.imu.w(7, k_open) = 1e200;  // IMU 2, axis y, in the open loop
  EXPECT_NE(MessageOf([&] {
              bf::FuseTrack(in.imu, in.R_w_m_true, refs, in.calibs, dens, opt);
            }).find("stage C: rate of IMU 2 axis y at sample " + std::to_string(k_open)),
            std::string::npos);
  in.imu.w(7, k_open) = 0.0;
  const int k_aided = static_cast<int>(9.5 * kImuHz);
  in.imu.w(7, k_aided) = 1e200;  // in the aided part: stage B's refusal
  EXPECT_NE(MessageOf([&] {
              bf::FuseTrack(in.imu, in.R_w_m_true, refs, in.calibs, dens, opt);
            }).find("TrackStageB: rate of IMU 2 axis y at sample " + std::to_string(k_aided)),
            std::string::npos);
}

// BAC's window has one check, shared by the scenario parser, the runner and stage C: p in
// [1, the aided references], the references a protocol guarantees being floor(aided_s x rate).
TEST(BacWindow, OneCheckForEveryCaller) {
  EXPECT_EQ(bf::BacWindowProblem(1, 1), "");
  EXPECT_EQ(bf::BacWindowProblem(300, 300), "");
  EXPECT_EQ(bf::BacWindowProblem(301, 300),
            "BAC window p = 301 must be in [1, 300], the aided reference frames "
            "(floor(aided_s x camera.rate_hz) in a scenario)");
  EXPECT_NE(bf::BacWindowProblem(0, 300), "");
  EXPECT_NE(bf::BacWindowProblem(-3, 300), "");
  EXPECT_EQ(bf::GuaranteedAidedReferences(10.0, 30.0), 300);
  EXPECT_EQ(bf::GuaranteedAidedReferences(0.99, 30.0), 29);  // floor(29.7)
  EXPECT_EQ(bf::GuaranteedAidedReferences(0.0, 30.0), 0);
}
