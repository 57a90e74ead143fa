// `bacsim fuse --online`'s library (experiments/online_fuse.h) on a synthetic three-IMU track with
// known truth: causal (a truncated stream gives the same rows), the rows after the last reference
// equal the batch path's integration of the same estimator (StreamOpenLoopRates +
// IntegrateToTimes), the aided error at the reference's level, the open-loop error growing with a
// bias error, the CSV read back by the one CSV reader, the method names.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bacsim/core/csv.h"
#include "bacsim/core/so3.h"
#include "bacsim/data/references.h"
#include "bacsim/pipeline/online_fuse.h"
#include "bacsim/fusion/open_loop.h"
#include "common/message_of.h"
#include "data/synthetic_track.h"

namespace bacsim::pipeline {
namespace {

using core::Mat3;
using core::Vec3;

constexpr double kRefSigmaDeg = 0.05;
constexpr double kAidedS = 3.0;

struct Fixture {
  data::Track track;
  OnlineStream stream;
  fusion::StageAResult calib;
};

// 6 s at 342 Hz, camera at 30 Hz; the calibration the true one with each IMU's bias off by
// R_m_i^T (bias_error, 0, 0), so every IMU's Master-frame rate is off by (bias_error, 0, 0).
Fixture MakeFixture(double bias_error_rad_s) {
  data::testing::SyntheticTrackOptions o;
  o.duration_s = 6.0;
  o.ref_sigma_deg = kRefSigmaDeg;
  Fixture f;
  f.track = data::testing::SyntheticTrack(o);
  f.stream.imu = f.track.w_meas;
  f.stream.refs = data::TrackReferences(f.track, data::UniformFrameCovariance(f.track, kRefSigmaDeg * M_PI / 180.0),
                                        data::ReferenceOptions{});
  f.stream.truth = f.track.R_w_m;
  f.stream.truth_name = "simulator truth";
  f.stream.epoch_ns = 1700000000000000000LL;
  for (int i = 0; i < f.track.NumImus(); ++i) {
    fusion::StageAImu imu;
    imu.calib = f.track.calib_true[static_cast<size_t>(i)];
    imu.noise.noise_density = o.gyro_sigma / std::sqrt(o.imu_rate_hz);
    imu.noise.bias_random_walk = 1e-5;
    const Vec3 b_true = f.track.bias_true.block<3, 1>(3 * i, 0);
    imu.bias.b.push_back(b_true - imu.calib.R_m_i.transpose() * Vec3(bias_error_rad_s, 0.0, 0.0));
    f.calib.calibs.push_back(imu.calib);
    f.calib.imus.push_back(imu);
  }
  return f;
}

OnlineOptions Options(const std::string& method) {
  OnlineOptions opt;
  opt.method = method;
  opt.aided_s = kAidedS;
  opt.bac_window = 10;
  return opt;
}

OnlineResult Stream(const Fixture& f, const OnlineStream& stream, const OnlineOptions& opt) {
  return StreamFuse(FindStreamingEstimator(opt.method), OnlineContext(f.calib, stream, opt), stream, opt);
}

// The stream up to and including t_end_s.
OnlineStream Truncated(const OnlineStream& s, double t_end_s) {
  OnlineStream out = s;
  int K = 0;
  while (K < s.imu.NumSamples() && s.imu.t_s[static_cast<size_t>(K)] <= t_end_s) ++K;
  out.imu.t_s.resize(static_cast<size_t>(K));
  out.imu.w = s.imu.w.leftCols(K);
  out.truth.resize(static_cast<size_t>(K));
  out.refs.clear();
  for (const auto& r : s.refs)
    if (r.t_s <= t_end_s) out.refs.push_back(r);
  return out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) out.push_back(line);
  return out;
}

const std::vector<std::string> kMethods = {"bac_online", "kf_virtual_gyro", "median_axes"};

TEST(OnlineFuse, TruncatedStreamGivesTheSameRowsUpToItsEnd) {
  const Fixture f = MakeFixture(0.0);
  for (const auto& m : kMethods) {
    const std::vector<std::string> full = Lines(OnlineCsv(Stream(f, f.stream, Options(m))));
    for (double T : {1.0, 2.5, 4.2}) {  // two in the aided part, one in the open loop
      const OnlineStream cut = Truncated(f.stream, T);
      const std::vector<std::string> part = Lines(OnlineCsv(Stream(f, cut, Options(m))));
      ASSERT_EQ(part.size(), static_cast<size_t>(cut.imu.NumSamples()) + 1) << m;
      ASSERT_LT(part.size(), full.size());
      for (size_t q = 0; q < part.size(); ++q) ASSERT_EQ(part[q], full[q]) << m << " cut at " << T << " s, line " << q;
    }
  }
}

TEST(OnlineFuse, RowsAfterTheLastReferenceEqualTheBatchIntegration) {
  const Fixture f = MakeFixture(0.0);
  for (const auto hold : fusion::kRateHolds)
    for (const auto& m : kMethods) {
      OnlineOptions opt = Options(m);
      opt.hold = hold;
      const auto e = FindStreamingEstimator(m);
      const fusion::StreamContext ctx = OnlineContext(f.calib, f.stream, opt);
      const OnlineResult r = StreamFuse(e, ctx, f.stream, opt);
      // The same estimator through the batch path: every reference the stream gave, the rate series
      // from the last one, integrated with the identity map from that reference.
      std::vector<double> t_ref;
      std::vector<Mat3> R_ref, cov;
      for (const auto& ref : f.stream.refs)
        if (ref.t_s <= r.t_aided_end_s + 1e-9) {
          t_ref.push_back(ref.t_s);
          R_ref.push_back(ref.R_w_m);
          cov.push_back(ref.cov);
        }
      ASSERT_EQ(static_cast<int>(t_ref.size()), r.references_given);
      fusion::StreamContext batch = ctx;
      batch.t_open_s = t_ref.back();
      const fusion::MultiImuSeries rates =
          fusion::StreamOpenLoopRates(e, batch, f.stream.imu, 0, f.stream.imu.NumSamples() - 1, t_ref, R_ref, cov);
      std::vector<double> t_q;
      std::vector<Mat3> R_online;
      for (const auto& row : r.rows)
        if (row.t_s >= t_ref.back()) {
          t_q.push_back(row.t_s);
          R_online.push_back(row.R_w_m);
        }
      fusion::LinearFusion identity;
      identity.M = Mat3::Identity();
      const auto R_batch = fusion::IntegrateToTimes(identity, R_ref.back(), t_ref.back(), rates, t_q, hold);
      ASSERT_EQ(R_batch.size(), R_online.size());
      ASSERT_GT(R_batch.size(), 900u);  // 3 s of open loop at 342 Hz
      double worst = 0.0;
      for (size_t q = 0; q < R_batch.size(); ++q)
        worst = std::max(worst, core::Log(R_batch[q].transpose() * R_online[q]).norm());
      EXPECT_LT(worst, 1e-12) << m << " hold " << fusion::ToString(hold);
      // The fused rate written is the batch series' rate at the same sample.
      EXPECT_LT((r.rows.back().w_m - Vec3(rates.w.col(rates.NumSamples() - 1))).norm(), 1e-15) << m;
    }
}

TEST(OnlineFuse, AidedErrorAtTheReferenceLevelOpenLoopGrowsWithTheBiasError) {
  const double sigma = kRefSigmaDeg * M_PI / 180.0;
  const double ref_rms = std::sqrt(3.0) * sigma;  // [rad] RMS angle of a reference frame's error
  const double delta = 0.005;                     // [rad/s] bias error on Master x
  const Fixture f = MakeFixture(delta);
  for (const std::string m : {"bac_online", "median_axes"}) {
    const OnlineResult r = Stream(f, f.stream, Options(m));
    ASSERT_TRUE(r.has_truth);
    EXPECT_EQ(r.references_given, 91);  // frames 0..90 at 30 Hz up to 3 s
    double sum2 = 0.0;
    int n = 0;
    for (const auto& row : r.rows) {
      EXPECT_EQ(row.phase, row.t_s <= kAidedS + 1e-9 ? OnlinePhase::kAided : OnlinePhase::kOpenLoop) << row.t_s;
      if (row.phase == OnlinePhase::kAided) sum2 += row.error_rad * row.error_rad, ++n;
    }
    // Reset to each frame, 33 ms of a 5 mrad/s bias error: 0.08 mrad on top of the frame's error.
    const double aided_rms = std::sqrt(sum2 / n);
    EXPECT_GT(aided_rms, 0.6 * ref_rms) << m;
    EXPECT_LT(aided_rms, 1.5 * ref_rms) << m;
    // Open loop: |e(h)| ~ delta h (the start error ~1.5 mrad, the white noise below 0.3 mrad).
    auto error_at = [&](double h) {
      for (const auto& row : r.rows)
        if (row.t_s >= r.t_last_ref_s + h) return row.error_rad;
      return -1.0;
    };
    for (double h : {1.0, 2.0, 2.9}) {
      EXPECT_GT(error_at(h), 0.7 * delta * h - 3 * ref_rms) << m << " h " << h;
      EXPECT_LT(error_at(h), 1.1 * delta * h + 3 * ref_rms) << m << " h " << h;
    }
    EXPECT_GT(error_at(2.9), error_at(0.5) + delta * 2.4 * 0.5) << m;
  }
}

TEST(OnlineFuse, UnreferencedRowsBeforeTheFirstReference) {
  Fixture f = MakeFixture(0.0);
  std::vector<fusion::OrientationReference> late;
  for (const auto& r : f.stream.refs)
    if (r.t_s >= 0.5) late.push_back(r);
  f.stream.refs = late;
  const OnlineResult r = Stream(f, f.stream, Options("median_axes"));
  EXPECT_TRUE(r.rows.front().R_w_m.isApprox(Mat3::Identity(), 0.0));
  for (const auto& row : r.rows)
    EXPECT_EQ(row.phase == OnlinePhase::kUnreferenced, row.t_s < late.front().t_s) << row.t_s;
  // The TUM file leaves them out: its header and one line per referenced row.
  int referenced = 0;
  for (const auto& row : r.rows) referenced += row.phase != OnlinePhase::kUnreferenced;
  const auto tum = Lines(OnlineTum(r, f.stream.epoch_ns));
  ASSERT_EQ(tum.size(), static_cast<size_t>(referenced) + 1);
  EXPECT_EQ(tum[0].substr(0, 1), "#");
  // Integer nanoseconds as seconds: epoch 1700000000 s plus the first referenced row's time.
  const auto first = std::find_if(r.rows.begin(), r.rows.end(),
                                  [](const OnlineRow& row) { return row.phase != OnlinePhase::kUnreferenced; });
  const long long ns = std::llround(first->t_s * 1e9);
  char stamp[64];
  std::snprintf(stamp, sizeof stamp, "%lld.%09lld 0 0 0 ", 1700000000LL + ns / 1000000000LL, ns % 1000000000LL);
  EXPECT_EQ(tum[1].substr(0, std::string(stamp).size()), stamp);
}

TEST(OnlineFuse, CsvReadsBackWithTheCsvReader) {
  const Fixture f = MakeFixture(0.0);
  const OnlineResult r = Stream(f, f.stream, Options("bac_online"));
  core::CsvOptions o;
  o.header = core::CsvHeader::kRequired;
  o.expected_header = "time_s,phase,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s,error_rad";
  const core::CsvFile csv = core::ParseCsv(OnlineCsv(r), "fused_online.csv", o);
  ASSERT_EQ(csv.rows.size(), r.rows.size());
  for (size_t k = 0; k < r.rows.size(); ++k) {
    const auto& row = csv.rows[k];
    EXPECT_EQ(core::CsvDouble(csv, row, 0, "time_s"), r.rows[k].t_s);
    EXPECT_EQ(row.cells[1], ToString(r.rows[k].phase));
    const Eigen::Quaterniond q(core::CsvDouble(csv, row, 2, "qw"), core::CsvDouble(csv, row, 3, "qx"),
                               core::CsvDouble(csv, row, 4, "qy"), core::CsvDouble(csv, row, 5, "qz"));
    EXPECT_GE(q.w(), 0.0);
    EXPECT_LT(core::Log(q.toRotationMatrix().transpose() * r.rows[k].R_w_m).norm(), 1e-14);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(core::CsvDouble(csv, row, 6 + a, "w"), r.rows[k].w_m(a));
    EXPECT_EQ(core::CsvDouble(csv, row, 9, "error_rad"), r.rows[k].error_rad);
  }
  // Without a truth there is no error column.
  OnlineStream no_truth = f.stream;
  no_truth.truth.clear();
  const std::string text = OnlineCsv(Stream(f, no_truth, Options("bac_online")));
  EXPECT_EQ(text.substr(0, text.find('\n')), "time_s,phase,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s");
}

TEST(OnlineFuse, MethodNames) {
  EXPECT_EQ(FindStreamingEstimator("kf_virtual_gyro").name, "kf_virtual_gyro");
  const std::string names = StreamingEstimatorNames();
  EXPECT_NE(names.find("bac_online, kf_virtual_gyro, median_axes"), std::string::npos) << names;
  const std::string choice = "must be one of " + names + " (the streaming estimators), got '";
  for (const std::string affine : {"bac", "ave", "imu0", "mse_weighted", "noise_weighted"}) {
    const std::string msg = testutil::MessageOf([&] { FindStreamingEstimator(affine); });
    EXPECT_EQ(msg.find(choice + affine + "': an affine method, fixed at the end of the aided part"), 0u) << msg;
  }
  const std::string msg = testutil::MessageOf([] { FindStreamingEstimator("bac_onlin"); });
  EXPECT_EQ(msg, choice + "bac_onlin'");
}

TEST(OnlineFuse, CalibrationOfAnotherRigIsRefused) {
  Fixture f = MakeFixture(0.0);
  f.calib.calibs.pop_back();
  f.calib.imus.pop_back();
  const OnlineOptions opt = Options("median_axes");
  const std::string msg = testutil::MessageOf(
      [&] { StreamFuse(FindStreamingEstimator("median_axes"), OnlineContext(f.calib, f.stream, opt), f.stream, opt); });
  EXPECT_EQ(msg, "fuse --online: the calibration has 2 IMUs, the data 3");
}

}  // namespace
}  // namespace bacsim::pipeline

namespace bacsim::pipeline {
namespace {

// The self-check: a right stream passes for every streaming estimator, with and without a truth;
// references on a clock 0.2 s off, references of another body frame (turned 90 deg about z) and
// rates in deg/s each fail it while aided (spans), whatever the truth says.
TEST(OnlineFuse, SelfCheckPassesARightStreamAndRefusesAWrongClockFrameOrUnit) {
  const Fixture f = MakeFixture(0.0);
  const double sigma = kRefSigmaDeg * M_PI / 180.0;
  const double density = f.calib.imus[0].noise.noise_density;
  OnlineStream no_truth = f.stream;
  no_truth.truth.clear();
  for (const std::string& m : kMethods)
    for (const OnlineStream* s : std::vector<const OnlineStream*>{&f.stream, &no_truth}) {
      const OnlineCheck c = CheckOnline(Stream(f, *s, Options(m)), *s, OnlineContext(f.calib, *s, Options(m)),
                                        Options(m), sigma, density);
      EXPECT_TRUE(c.reasons.empty()) << m << ": " << (c.reasons.empty() ? "" : c.reasons.front());
      EXPECT_EQ(c.spans, 3) << m;         // references at 0, 1, 2, 3 s
      EXPECT_GT(c.span_ratio, 0.7) << m;  // the references' own noise
      EXPECT_LT(c.span_ratio, 2.0) << m;
      EXPECT_EQ(c.horizon_s, 2.0) << m;  // 3 s of open loop
      EXPECT_LT(c.growth_ratio, 0.5) << m;
    }
  OnlineStream late = f.stream, turned = f.stream, degrees = f.stream;
  for (auto& r : late.refs) r.t_s += 0.2;
  for (auto& r : turned.refs) r.R_w_m = r.R_w_m * core::Rz(M_PI / 2.0);
  degrees.imu.w *= 180.0 / M_PI;
  for (const OnlineStream* s : {&late, &turned, &degrees})
    for (const std::string& m : kMethods) {
      const OnlineCheck c = CheckOnline(Stream(f, *s, Options(m)), *s, OnlineContext(f.calib, *s, Options(m)),
                                        Options(m), sigma, density);
      EXPECT_GT(c.span_ratio, 2.0 * kFitSigmas) << m;
      ASSERT_FALSE(c.reasons.empty()) << m;
      EXPECT_NE(c.reasons.front().find("the gyros do not follow the reference"), std::string::npos)
          << c.reasons.front();
    }
}

}  // namespace
}  // namespace bacsim::pipeline
