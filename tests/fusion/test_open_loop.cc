// IntegrateToTimes: evaluation times branch off the sample-to-sample trajectory and never change
// it; one rate-hold default (linear) for every open-loop function.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "bacsim/fusion/open_loop.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {

bf::MultiImuSeries RandomSeries(int n_imus, int K, double rate_hz, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.8);
  bf::MultiImuSeries s;
  s.w.resize(3 * n_imus, K);
  for (int k = 0; k < K; ++k) {
    s.t_s.push_back(k / rate_hz);
    for (int r = 0; r < 3 * n_imus; ++r) s.w(r, k) = g(rng);
  }
  return s;
}

bf::LinearFusion Average(int n) {
  std::vector<bf::GyroCalibration> c(n);
  c[1].R_m_i = bc::Exp(bc::Vec3(0.03, -0.02, 0.05));
  return bf::MakeAve(c, std::vector<bc::Vec3>(n, bc::Vec3(1e-3, -2e-3, 5e-4)));
}

TEST(IntegrateToTimes, AddedEvaluationTimesLeaveTheOtherResultsBitIdentical) {
  const bf::MultiImuSeries s = RandomSeries(2, 400, 342.0, 7);
  const bf::LinearFusion f = Average(2);
  const double t0 = 0.0123;  // between samples
  const std::vector<double> sparse = {0.05, 0.5, 1.0};
  std::vector<double> dense;
  for (double t = 0.013; t < 1.0; t += 0.0071) dense.push_back(t);  // none on a sample
  for (double t : sparse) dense.push_back(t);
  std::sort(dense.begin(), dense.end());
  for (bf::RateHold hold : {bf::RateHold::kLinear, bf::RateHold::kZeroOrder}) {
    const auto a = bf::IntegrateToTimes(f, bc::Mat3::Identity(), t0, s, sparse, hold);
    const auto b = bf::IntegrateToTimes(f, bc::Mat3::Identity(), t0, s, dense, hold);
    for (size_t q = 0; q < sparse.size(); ++q) {
      const size_t j = std::find(dense.begin(), dense.end(), sparse[q]) - dense.begin();
      ASSERT_LT(j, dense.size());
      EXPECT_TRUE(a[q] == b[j]) << "t = " << sparse[q] << " differs by " << bc::AngleBetween(a[q], b[j]) << " rad";
    }
  }
}

TEST(IntegrateToTimes, SampleTimesMatchTheWholeTrajectory) {
  // From a sample, evaluated at every later sample: IntegrateFusion's trajectory (to rounding: the
  // midpoint rate is formed as (1 - u) w_k + u w_k+1 with u = 1/2 here, as 0.5 (w_k + w_k+1) there).
  const bf::MultiImuSeries s = RandomSeries(2, 200, 342.0, 8);
  const bf::LinearFusion f = Average(2);
  const auto R = bf::IntegrateFusion(f, bc::Mat3::Identity(), s);
  const auto Q = bf::IntegrateToTimes(f, bc::Mat3::Identity(), s.t_s[0], s, s.t_s);
  ASSERT_EQ(R.size(), Q.size());
  for (size_t k = 0; k < R.size(); ++k) ASSERT_LT(bc::AngleBetween(R[k], Q[k]), 1e-14) << k;
}

TEST(IntegrateToTimes, DefaultRateHoldIsLinear) {
  const bf::MultiImuSeries s = RandomSeries(2, 50, 342.0, 9);
  const bf::LinearFusion f = Average(2);
  const std::vector<double> t = {0.05, 0.1};
  const auto d = bf::IntegrateToTimes(f, bc::Mat3::Identity(), 0.0, s, t);
  const auto lin = bf::IntegrateToTimes(f, bc::Mat3::Identity(), 0.0, s, t, bf::RateHold::kLinear);
  const auto zoh = bf::IntegrateToTimes(f, bc::Mat3::Identity(), 0.0, s, t, bf::RateHold::kZeroOrder);
  EXPECT_TRUE(d[1] == lin[1]);
  EXPECT_GT(bc::AngleBetween(d[1], zoh[1]), 1e-6);
  EXPECT_TRUE(bf::IntegrateFusion(f, bc::Mat3::Identity(), s).back() ==
              bf::IntegrateFusion(f, bc::Mat3::Identity(), s, bf::RateHold::kLinear).back());
}

TEST(IntegrateToTimes, DescendingOrOutsideTimesAreNamed) {
  const bf::MultiImuSeries s = RandomSeries(2, 50, 342.0, 10);
  const bf::LinearFusion f = Average(2);
  try {
    bf::IntegrateToTimes(f, bc::Mat3::Identity(), 0.0, s, {0.05, 0.04});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("query time 1 (0.04 s) is before the previous one or the start"),
              std::string::npos)
        << e.what();
  }
  try {
    bf::IntegrateToTimes(f, bc::Mat3::Identity(), 0.0, s, {1.0});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("query time 0 (1 s) is after the last IMU sample"), std::string::npos)
        << e.what();
  }
}

}  // namespace
