// Online BAC against the batch BAC on the same data: the per-axis window RMS error (eq. 18), the
// choice (eq. 19) and the fused orientation (eq. 24, integrated) agree to 1e-12 rad whatever the order in
// which the IMU samples and the (late) reference frames arrive; bad orders of arrival are refused
// with a message naming the times.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <random>
#include <set>

#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/online_bac.h"
#include "bacsim/fusion/open_loop.h"
#include "common/message_of.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {

using bacsim::testutil::MessageOf;

constexpr double kImuHz = 342.0;
constexpr double kCamHz = 30.0;

struct Data {
  std::vector<bf::GyroCalibration> calibs;
  std::vector<bc::Vec3> biases;
  bf::MultiImuSeries imu;
  std::vector<double> t_ref_s;
  std::vector<bc::Mat3> R_ref;
};

// Three IMUs whose per-axis scale errors change over time (unknown to the calibration), white
// noise, a small bias, and noisy references at 30 Hz off the IMU grid.
Data MakeData(double seconds, uint64_t seed) {
  Data d;
  d.calibs.resize(3);
  d.calibs[1].R_m_i = bc::Exp(bc::Vec3(0.05, -0.03, 0.04));
  d.calibs[2].R_m_i = bc::Exp(bc::Vec3(-0.04, 0.06, -0.02));
  d.biases = {bc::Vec3(1e-3, 0, 0), bc::Vec3(0, -2e-3, 0), bc::Vec3(0, 0, 5e-4)};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int K = static_cast<int>(seconds * kImuHz) + 1;
  d.imu.w.resize(9, K);
  std::vector<bc::Mat3> truth;
  std::vector<bc::Vec3> w_true;
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = 0.013 + k / kImuHz;
    d.imu.t_s.push_back(t);
    truth.push_back(R);
    const bc::Vec3 w_m(0.8 * std::sin(2.1 * t), 0.6 * std::cos(1.7 * t + 0.2), 0.7 * std::sin(1.3 * t + 1.0));
    w_true.push_back(w_m);
    for (int i = 0; i < 3; ++i) {
      bc::Vec3 w_i = d.calibs[i].R_m_i.transpose() * w_m;
      for (int a = 0; a < 3; ++a) w_i(a) *= 1.0 + 0.01 * std::sin(0.7 * t + i + 2.0 * a);
      d.imu.w.block<3, 1>(3 * i, k) = w_i + d.biases[i] + 2e-3 * bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, w_m, 1.0 / kImuHz);
  }
  for (double t = d.imu.t_s.front() + 0.0071; t < d.imu.t_s.back(); t += 1.0 / kCamHz) {
    d.t_ref_s.push_back(t);
    const int k = static_cast<int>((t - d.imu.t_s.front()) * kImuHz);  // truth: rate held over a sample
    const bc::Mat3 R_t = truth[k] * bc::Exp(w_true[k] * (t - d.imu.t_s[k]));
    d.R_ref.push_back(R_t * bc::Exp(1e-3 * bc::Vec3(g(rng), g(rng), g(rng))));
  }
  return d;
}

// What the online estimator reports after each reference frame.
struct Trace {
  std::vector<Eigen::MatrixXd> mse;
  std::vector<std::array<int, 3>> choice;
  std::vector<int> in_window;
  bc::Mat3 R_end;
  bc::Vec3 w_end;
};

// Feeds the IMU samples up to t_ref + delay before each frame (delay in IMU samples, random in
// [0, max_delay]); frames after `stop_s` are not given (the references stop).
Trace RunOnline(const Data& d, const bf::OnlineBacOptions& opt, int max_delay, double stop_s, uint64_t seed) {
  bf::OnlineBac online(d.calibs, d.biases, opt);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> delay(0, max_delay);
  Trace tr;
  int k = 0;
  const int K = d.imu.NumSamples();
  for (size_t j = 0; j < d.t_ref_s.size() && d.t_ref_s[j] <= stop_s; ++j) {
    // The frame arrives once the IMU samples up to `delay` samples after it are in.
    const int after =
        static_cast<int>(std::upper_bound(d.imu.t_s.begin(), d.imu.t_s.end(), d.t_ref_s[j]) - d.imu.t_s.begin());
    const int until = std::min(K, after + delay(rng) + 1);
    for (; k < until; ++k) online.AddImu(d.imu.t_s[k], d.imu.w.col(k));
    online.AddReference(d.t_ref_s[j], d.R_ref[j]);
    tr.mse.push_back(online.WindowMse());
    tr.choice.push_back(online.HasChoice() ? online.Choice().imu_of_axis : std::array<int, 3>{{-1, -1, -1}});
    tr.in_window.push_back(online.ErrorsInWindow());
  }
  for (; k < K; ++k) online.AddImu(d.imu.t_s[k], d.imu.w.col(k));
  tr.R_end = online.Orientation();
  tr.w_end = online.Rate();
  return tr;
}

// The batch BAC on the same data: each IMU's tracker integrated frame to frame with
// IntegrateToTimes, the window MSE with WindowAxisMse, the choice with ChooseBestAxes and the
// open loop from the last frame with MakeBac.
void ExpectBatchEqual(const Data& d, const bf::OnlineBacOptions& opt, const Trace& tr, double stop_s) {
  const int n = 3;
  std::vector<bc::Mat3> R_track(n, d.R_ref[0]);
  std::vector<bc::Mat3> ref;
  std::vector<std::vector<bc::Mat3>> est(n);
  size_t last = 0;
  bf::BacChoice choice;
  for (size_t j = 1; j < d.t_ref_s.size() && d.t_ref_s[j] <= stop_s; ++j) {
    last = j;
    ref.push_back(d.R_ref[j]);
    for (int i = 0; i < n; ++i) {
      R_track[i] = bf::IntegrateToTimes(bf::MakeSingle(d.calibs, d.biases, i), R_track[i], d.t_ref_s[j - 1], d.imu,
                                        {d.t_ref_s[j]}, opt.hold)[0];
      est[i].push_back(R_track[i]);
      R_track[i] = R_track[i] * bc::Exp(opt.tracking_gain * bc::Log(R_track[i].transpose() * d.R_ref[j]));
    }
    const int p = std::min<int>(opt.bac_window, static_cast<int>(ref.size()));
    ASSERT_EQ(tr.in_window[j], p) << "frame " << j;
    const Eigen::MatrixXd mse = bf::WindowAxisMse(ref, est, d.calibs, p);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(std::sqrt(tr.mse[j](i, a)), std::sqrt(mse(i, a)), 1e-12)  // RMS error [rad]
            << "frame " << j << " IMU " << i << " axis " << a;
    choice = bf::ChooseBestAxes(mse, d.calibs, opt.bac);
    ASSERT_EQ(tr.choice[j], choice.imu_of_axis) << "frame " << j;
  }
  const auto bac = bf::MakeBac(choice, d.calibs, d.biases);
  const bc::Mat3 R_end =
      bf::IntegrateToTimes(bac, d.R_ref[last], d.t_ref_s[last], d.imu, {d.imu.t_s.back()}, opt.hold)[0];
  EXPECT_LT(bc::AngleBetween(tr.R_end, R_end), 1e-12);
  EXPECT_LT((tr.w_end - bac.Apply(d.imu.w.col(d.imu.NumSamples() - 1))).norm(), 1e-12);
}

}  // namespace

TEST(OnlineBac, EqualsBatchBacWhileWindowFillsAndAfter) {
  const Data d = MakeData(6.0, 11);
  bf::OnlineBacOptions opt;
  opt.bac_window = 25;
  const double stop_s = 4.0;  // references stop; the last choice is kept for the open loop
  const Trace tr = RunOnline(d, opt, 0, stop_s, 1);
  ExpectBatchEqual(d, opt, tr, stop_s);
  // The choice changes along the track (otherwise the test would not see a re-selection).
  std::set<std::array<int, 3>> seen(tr.choice.begin() + 1, tr.choice.end());
  EXPECT_GE(seen.size(), 2u);
}

TEST(OnlineBac, SameResultForAnyCausalArrivalOrder) {
  const Data d = MakeData(5.0, 12);
  for (double gain : {1.0, 0.3}) {
    for (auto hold : {bf::RateHold::kLinear, bf::RateHold::kZeroOrder}) {
      bf::OnlineBacOptions opt;
      opt.bac_window = 10;
      opt.tracking_gain = gain;
      opt.hold = hold;
      const Trace late = RunOnline(d, opt, 40, 1e9, 2);  // frames up to 41 IMU samples late
      ExpectBatchEqual(d, opt, late, 1e9);
      const Trace prompt = RunOnline(d, opt, 0, 1e9, 3);
      EXPECT_LT(bc::AngleBetween(late.R_end, prompt.R_end), 1e-13);
    }
  }
}

TEST(OnlineBac, BeforeTheSecondFrameItIsAve) {
  const Data d = MakeData(1.0, 13);
  bf::OnlineBac online(d.calibs, d.biases);
  online.AddImu(d.imu.t_s[0], d.imu.w.col(0));
  EXPECT_FALSE(online.HasChoice());
  EXPECT_LT((online.Rate() - bf::MakeAve(d.calibs, d.biases).Apply(d.imu.w.col(0))).norm(), 1e-15);
  EXPECT_NE(MessageOf([&] { online.Choice(); }).find("no choice yet"), std::string::npos);
  EXPECT_NE(MessageOf([&] { online.Orientation(); }).find("no reference frame yet"), std::string::npos);
}

TEST(OnlineBac, RefusesFramesOutOfOrderInTheFutureOrTooLate) {
  const Data d = MakeData(3.0, 14);
  bf::OnlineBacOptions opt;
  opt.max_reference_delay_s = 0.5;
  bf::OnlineBac online(d.calibs, d.biases, opt);
  EXPECT_NE(MessageOf([&] { online.AddReference(0.1, bc::Mat3::Identity()); }).find("in the future of the IMU stream"),
            std::string::npos);
  for (int k = 0; k < 300; ++k) online.AddImu(d.imu.t_s[k], d.imu.w.col(k));
  const double t_last = d.imu.t_s[299];
  const std::string future = MessageOf([&] { online.AddReference(t_last + 0.01, bc::Mat3::Identity()); });
  EXPECT_NE(future.find("in the future of the IMU stream"), std::string::npos) << future;
  EXPECT_NE(future.find("last IMU sample at"), std::string::npos) << future;
  const std::string late = MessageOf([&] { online.AddReference(t_last - 0.7, bc::Mat3::Identity()); });
  EXPECT_NE(late.find("arrives too late"), std::string::npos) << late;
  EXPECT_NE(late.find("max_reference_delay_s"), std::string::npos) << late;
  online.AddReference(t_last - 0.2, bc::Mat3::Identity());
  const std::string order = MessageOf([&] { online.AddReference(t_last - 0.3, bc::Mat3::Identity()); });
  EXPECT_NE(order.find("out of order"), std::string::npos) << order;
  const std::string again = MessageOf([&] { online.AddImu(t_last, d.imu.w.col(0)); });
  EXPECT_NE(again.find("is not after the previous one"), std::string::npos) << again;
  bf::OnlineBacOptions zero;
  zero.bac_window = 0;
  EXPECT_NE(MessageOf([&] { bf::OnlineBac(d.calibs, d.biases, zero); }).find("window p = 0"), std::string::npos);
}
