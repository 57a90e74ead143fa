// Stage C on synthetic tracks without the simulator: BAC's choice, the oracle, every method's
// open-loop error at the horizons.
#include <gtest/gtest.h>

#include <random>

#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/open_loop.h"
#include "bacsim/fusion/track_fusion.h"

namespace bf = bacsim::fusion;

namespace {
constexpr double kImuHz = 342.0, kCamHz = 30.0;

bf::Vec3 TrueRateM(double t) {
  return bf::Vec3(0.8 * std::sin(2.1 * t) + 0.3 * std::sin(5.3 * t + 0.4),
                  0.6 * std::cos(1.7 * t + 0.2) - 0.2 * std::sin(4.1 * t),
                  0.7 * std::sin(1.3 * t + 1.0) + 0.25 * std::cos(6.2 * t));
}

// Three IMUs; IMU `bad` has an unknown scale error on axis `axis`; references with noise sigma_ref.
bf::StageCInput MakeTrack(int bad, int axis, double scale, double sigma_ref, uint64_t seed) {
  bf::StageCInput in;
  const std::vector<bf::Mat3> mount = {bf::Mat3::Identity(), bf::Exp(bf::Vec3(0.05, -0.03, 0.04)),
                                       bf::Exp(bf::Vec3(-0.04, 0.06, -0.02))};
  in.calibs.resize(3);
  for (int i = 0; i < 3; ++i) in.calibs[i].R_m_i = mount[i];
  in.biases.assign(3, bf::Vec3::Zero());
  const int K = static_cast<int>(15.0 * kImuHz) + 1;
  in.imu.w.resize(9, K);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1e-3), gr(0.0, sigma_ref);
  bf::Mat3 R = bf::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kImuHz;
    in.imu.t_s.push_back(t);
    in.R_w_m_true.push_back(R);
    for (int i = 0; i < 3; ++i) {
      bf::Vec3 w = mount[i].transpose() * TrueRateM(t);
      if (i == bad) w(axis) *= scale;
      in.imu.w.block<3, 1>(3 * i, k) = w + bf::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, TrueRateM(t), 1.0 / kImuHz);
  }
  in.t_open_s = 10.0;
  // Camera references at 30 fps over the aided part: truth at the IMU sample nearest below.
  for (int j = 0; j <= 300; ++j) {
    const double t = j / kCamHz;
    const int k = static_cast<int>(std::floor(t * kImuHz + 1e-9));
    // Truth between samples: the held rate of sample k (Assumption 1).
    const bf::Mat3 R_t = in.R_w_m_true[k] * bf::Exp(TrueRateM(in.imu.t_s[k]) * (t - in.imu.t_s[k]));
    in.t_ref_s.push_back(t);
    in.R_w_m_ref.push_back(R_t * bf::Exp(bf::Vec3(gr(rng), gr(rng), gr(rng))));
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
                                             bf::Exp(bf::Vec3(gr(rng), gr(rng), gr(rng))));
  }
  in->R_w_m_open0 = in->R_w_m_ref.back();
}

bf::StageCOptions ReplayOptions(std::vector<double> horizons_s) {
  bf::StageCOptions opt;
  opt.hold = bf::RateHold::kZeroOrder;
  opt.criterion = bf::BacCriterion::kReplay;
  opt.window = 60;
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
    opt.window = 60;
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
    opt.window = 30;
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
  opt.window = 1000;
  EXPECT_THROW(bf::RunStageC(in, opt), std::invalid_argument);
  opt.window = 30;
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
