// bacsim evaluate on recordings made from our own simulation in every shape real recordings come
// in: each IMU on its own clock, an orientation reference on its own clock (an attitude reference
// at 10 Hz, EuRoC's raw vicon0 at 100 Hz, or the ground truth as the only source at 10 Hz,
// quantised to 0.1 deg as a flight controller logs it), a ground truth on its own clock, four IMUs
// one of which barely correlates, dropped, duplicated and hand-typed rows, single-sample gaps and
// a 32-bit microsecond clock that wraps. IMU errors of the `paper` scenario.
//
// For each shape the offsets must come back within 0.5 ms, the self-check must pass, and the
// scores (mean error over the tracks per method and horizon, as the summary reports them) must be
// within 5 % of the clean path: the same tracks, references, truth and calibration file scored in
// memory on the true clocks. And a recording whose ground truth is used on a wrong clock (an
// offset declared but wrong: the error users met, a reference offset applied to the aiding but
// not to the scoring) must be refused by the self-check, not scored.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <array>
#include <map>
#include <random>

#include "bacsim/data/calibration_io.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/pipeline/fuse.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/core/so3.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/sim/driver.h"
#include "common/temp_path.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace bpl = bacsim::pipeline;
namespace bf = bacsim::fusion;
namespace bs = bacsim::sim;
namespace bd = bacsim::data;
namespace bc = bacsim::core;
namespace fs = std::filesystem;

namespace {

constexpr int64_t kEpochNs = 1700000000000000000;
constexpr double kSigmaDeg = 0.02;  // [deg] per-axis noise of the attitude and vicon references
constexpr double kDeg = M_PI / 180.0;

bs::RigSpec Rig(int imus) {
  bs::RigSpec rig = bs::DefaultRigSpec();
  rig.camera.time_offset_s = 0.0;
  rig.camera.synthetic_noise_deg = kSigmaDeg;
  const bsc::Scenario paper = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  for (size_t i = 0; i < rig.imus.size() && i < paper.imus.size(); ++i) rig.imus[i].errors = paper.imus[i].errors;
  if (imus == 4) {
    bs::ImuSpec s = rig.imus[0];
    s.name = "imu3";
    s.R_m_i = bc::Rz(-3.0 * kDeg) * bc::Rx(1.5 * kDeg);
    s.position_m = Eigen::Vector3d(0.0, 0.03, -0.01);
    rig.imus.push_back(s);
  }
  return rig;
}

bd::Track Simulate(int imus, double duration_s, uint64_t track) {
  bs::SimOptions o;
  o.duration_s = duration_s;
  return bs::SimulateTrack(Rig(imus), bs::MotionParams{}, o, 77, track);
}

// A recording's shape: what is written and how it is damaged.
struct Shape {
  std::string name;
  int imus = 3;
  double seconds = 16.0;  // [s] of recording: one window of 10 s aided + 5 s open loop per 15 s
  int tracks = 4;         // recordings (tracks) compared
  std::vector<double> imu_offsets_s = {0.0, 0.0237, -0.0291};  // t_imuK = t_true + offset
  double drop = 0.01;                                          // share of IMU rows dropped
  double dup = 0.01;                                           // share of IMU rows written twice
  bool attitude = true;                                        // attitude0 at 10 Hz (the camera's every third frame)
  double attitude_offset_s = 0.7;
  enum class Truth { kNone, kImuRate, kOnlySource } truth = Truth::kImuRate;
  double truth_offset_s = 0.0;  // the ground truth's clock
  bool vicon = false;           // vicon0 at 100 Hz, EuRoC's raw layout, the only source
  double vicon_offset_s = 0.0;
  int weak_imu = -1;                       // this IMU's rates drowned in noise (left out)
  double weak_noise = 0.0;                 // [rad/s] per-axis white noise added to it
  bool hand_typed = false;                 // imu1: rows typed twice, single samples missing, a wrapping 32-bit us clock
  std::map<std::string, double> declared;  // --time-offset given to evaluate
};

Shape Named(const std::string& name) {
  Shape s;
  s.name = name;
  return s;
}

int64_t Ns(double t_s) { return kEpochNs + static_cast<int64_t>(std::llround(t_s * 1e9)); }

// The orientation as a flight controller logs it: ZYX Euler angles in 0.1 deg steps.
Eigen::Matrix3d Quantised(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d e = R.eulerAngles(2, 1, 0);
  const double step = 0.1 * kDeg;
  const auto q = [&](double a) { return std::round(a / step) * step; };
  return (Eigen::AngleAxisd(q(e(0)), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(q(e(1)), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(q(e(2)), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The orientation samples a shape's reference holds, on the true clock, with their covariance.
std::vector<bf::OrientationReference> ReferenceOf(const bd::Track& t, const Shape& s, uint32_t seed) {
  std::vector<bf::OrientationReference> r;
  const bc::Mat3 cov = bc::Mat3::Identity() * std::pow(kSigmaDeg * kDeg, 2);
  if (s.truth == Shape::Truth::kOnlySource || s.vicon) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, kSigmaDeg * kDeg);
    const int every = s.vicon ? 342 / 100 : 342 / 10;  // ~100 Hz or ~10 Hz of the 342 Hz truth
    for (int k = 171; k < t.NumImuSamples() - 30; k += every) {
      if (s.vicon)
        r.push_back({t.t_imu_s[k], t.R_w_m[k] * bc::Exp(Eigen::Vector3d(n(rng), n(rng), n(rng))), cov});
      else
        r.push_back({t.t_imu_s[k], Quantised(t.R_w_m[k]), bc::Mat3::Identity() * std::pow(0.03 * kDeg, 2)});
    }
    return r;
  }
  for (int j = 0; j < t.NumFrames(); j += 3)  // every third valid camera frame: 10 Hz
    if (t.ref_valid[j] && t.t_cam_exposure_s[j] >= 0.5 && t.t_cam_exposure_s[j] <= s.seconds - 1.5)
      r.push_back({t.t_cam_exposure_s[j], t.R_w_m_ref[j], cov});
  return r;
}

// Stamps of imu1 from a 32-bit microsecond counter that wraps 8 s into the recording; every other
// stream on a 64-bit clock of the same origin (so no offset: only the wrap).
constexpr int64_t kWrapUs = int64_t{1} << 32;
constexpr int64_t kWrapBaseNs = (kWrapUs - 8000000) * 1000;

int64_t StampNs(double t_s, const Shape& s, bool wrapped) {
  if (!s.hand_typed) return Ns(t_s);
  const int64_t ns = kWrapBaseNs + static_cast<int64_t>(std::llround(t_s * 1e9));
  return wrapped ? (ns / 1000 % kWrapUs) * 1000 + ns % 1000 : ns;
}

void WriteImus(const fs::path& mav0, const bd::Track& t, const Shape& s, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> weak(0.0, s.weak_noise);
  for (int i = 0; i < t.NumImus(); ++i) {
    const fs::path d = mav0 / ("imu" + std::to_string(i));
    fs::create_directories(d);
    std::ofstream f(d / "data.csv");
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    f.precision(17);
    const bool typed = s.hand_typed && i == 1;
    for (int k = 0; k < t.NumImuSamples(); ++k) {
      const double p = u(rng);
      if (k > 0 && k + 1 < t.NumImuSamples() && p < s.drop) continue;  // dropped
      if (typed && k % 997 == 500) continue;                           // one sample missing
      const int copies = p > 1.0 - s.dup || (typed && k % 1009 == 300) ? 2 : 1;
      Eigen::Vector3d w = t.w_meas.w.block<3, 1>(3 * i, k);
      if (i == s.weak_imu) w += Eigen::Vector3d(weak(rng), weak(rng), weak(rng));
      for (int c = 0; c < copies; ++c) {
        f << StampNs(t.t_imu_s[k] + s.imu_offsets_s[static_cast<size_t>(i)], s, typed);
        for (int a = 0; a < 3; ++a) f << "," << w(a);
        for (int a = 0; a < 3; ++a) f << "," << t.f_true(3 * i + a, k);
        f << "\n";
      }
    }
    std::ofstream y(d / "sensor.yaml");
    const Eigen::Matrix3d R = t.calib_true[i].R_m_i;
    y << "sensor_type: imu\ncomment: simulated\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) y << (r || c ? ", " : "") << (r < 3 && c < 3 ? R(r, c) : (r == c ? 1.0 : 0.0));
    y << "]\nrate_hz: 342\n";
  }
}

// EuRoC's state_groundtruth_estimate0 (17 columns) of the samples `truth` (stamps + offset).
void WriteGroundTruth(const fs::path& mav0, const std::vector<double>& t_s, const std::vector<Eigen::Matrix3d>& R,
                      double offset_s, const Shape& s) {
  const fs::path g = mav0 / "state_groundtruth_estimate0";
  fs::create_directories(g);
  std::ofstream gt(g / "data.csv");
  gt << "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x [m s^-1],"
        "v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],b_w_RS_S_z [rad s^-1],"
        "b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],b_a_RS_S_z [m s^-2]\n";
  gt.precision(17);
  for (size_t k = 0; k < t_s.size(); ++k) {
    const Eigen::Quaterniond q(R[k]);
    gt << StampNs(t_s[k] + offset_s, s, false) << ",0.1,0.2,0.3," << q.w() << "," << q.x() << "," << q.y() << ","
       << q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

void WriteRecording(const fs::path& dir, const bd::Track& t, const std::vector<bf::OrientationReference>& refs,
                    uint32_t seed, const Shape& s) {
  const fs::path mav0 = dir / "mav0";
  WriteImus(mav0, t, s, seed);
  std::vector<double> tr;
  std::vector<Eigen::Matrix3d> Rr;
  for (const auto& r : refs) tr.push_back(r.t_s), Rr.push_back(r.R_w_m);
  if (s.truth == Shape::Truth::kOnlySource) {
    WriteGroundTruth(mav0, tr, Rr, s.truth_offset_s, s);
    return;
  }
  if (s.vicon) {
    fs::create_directories(mav0 / "vicon0");
    std::ofstream f(mav0 / "vicon0" / "data.csv");
    f << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
    f.precision(17);
    for (size_t k = 0; k < tr.size(); ++k) {
      const Eigen::Quaterniond q(Rr[k]);
      f << StampNs(tr[k] + s.vicon_offset_s, s, false) << ",1.5,-0.5,0.8," << q.w() << "," << q.x() << "," << q.y()
        << "," << q.z() << "\n";
    }
    return;
  }
  fs::create_directories(mav0 / "attitude0");
  std::ofstream f(mav0 / "attitude0" / "data.csv");
  f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  f.precision(17);
  for (size_t k = 0; k < tr.size(); ++k) {
    const Eigen::Quaterniond q(Rr[k]);
    f << StampNs(tr[k] + s.attitude_offset_s, s, false) << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z()
      << "\n";
  }
  if (s.truth == Shape::Truth::kImuRate) WriteGroundTruth(mav0, t.t_imu_s, t.R_w_m, s.truth_offset_s, s);
}

// The stage-A file every recording of a test is evaluated with: a 30 s calibration track on the
// true clocks.
std::string CalibrationFile(const fs::path& root, int imus) {
  const bd::Track cal = Simulate(imus, 30.0, 100);
  std::vector<bf::OrientationReference> refs;
  for (int j = 0; j < cal.NumFrames(); j += 3)
    if (cal.ref_valid[j])
      refs.push_back({cal.t_cam_exposure_s[j], cal.R_w_m_ref[j], bc::Mat3::Identity() * std::pow(kSigmaDeg * kDeg, 2)});
  fs::create_directories(root);
  const std::string path = (root / "calib.yaml").string();
  bd::WriteCalibrationYaml(bf::CalibrateStageA(cal.w_meas, refs, std::vector<bf::ImuNoiseDensities>(cal.NumImus())),
                           path);
  return path;
}

// The clean path of one track: what evaluate should reproduce, scored in memory on true clocks
// (the weak IMU, which evaluate leaves out, left out here too).
bpl::ScoredTrack Clean(const bd::Track& t_all, const std::vector<bf::OrientationReference>& refs, const Shape& s,
                       const bf::StageAResult& calib, double t0) {
  std::vector<int> keep;
  for (int i = 0; i < t_all.NumImus(); ++i)
    if (i != s.weak_imu) keep.push_back(i);
  bd::Track t = t_all;
  t.imu_names.clear();
  Eigen::MatrixXd w(3 * keep.size(), t_all.w_meas.w.cols());
  std::vector<bf::GyroCalibration> calibs;
  std::vector<bf::ImuNoiseDensities> dens;
  for (size_t q = 0; q < keep.size(); ++q) {
    w.middleRows(3 * q, 3) = t_all.w_meas.w.middleRows(3 * keep[q], 3);
    t.imu_names.push_back(t_all.imu_names[keep[q]]);
    calibs.push_back(calib.calibs[keep[q]]);
    dens.push_back(calib.imus[keep[q]].noise);
  }
  t.w_meas.w = w;
  std::vector<bf::OrientationReference> aided;
  for (const auto& r : refs)
    if (r.t_s >= t0 - 1e-9 && r.t_s <= t0 + 10.0 + 1e-9)
      aided.push_back(r);  // the reference on the bound in, as evaluate does
  bf::StageCOptions c_opt;
  if (s.weak_imu == 1 || s.weak_imu == 2) c_opt.bac2_imus = {};
  double aided_end = t0 + 10.0;
  const auto it = std::lower_bound(t.t_imu_s.begin(), t.t_imu_s.end(), aided.back().t_s - 1e-12);
  if (it != t.t_imu_s.end()) aided_end = *it;
  if (s.truth == Shape::Truth::kOnlySource) {
    std::vector<double> tq;
    std::vector<Eigen::Matrix3d> Rq;
    for (const auto& r : refs) tq.push_back(r.t_s), Rq.push_back(r.R_w_m);
    for (int k = 0; k < t.NumImuSamples(); ++k)  // the truth where the 10 Hz samples cover it
      t.R_w_m[k] = t.t_imu_s[k] <= tq.front()  ? Rq.front()
                   : t.t_imu_s[k] >= tq.back() ? Rq.back()
                                               : bf::InterpolateRotation(tq, Rq, t.t_imu_s[k]);
  }
  // Stage B weighs the frames as evaluate does by default: the fixed sigma, here the one the
  // recording's reference is given with (Compare's ref_sigma_deg).
  bf::ReferenceWeightingOptions weighting;
  weighting.weighting = bf::ReferenceWeighting::kFixed;
  weighting.fixed_sigma_rad = (s.truth == Shape::Truth::kOnlySource ? 0.03 : kSigmaDeg) * kDeg;
  if (s.vicon)
    return bpl::ScoreTrack(t, aided, calibs, dens, c_opt, aided_end, 5.0, 0, refs,
                           (refs.back().t_s - refs.front().t_s) / (refs.size() - 1), weighting);
  return bpl::ScoreTrack(t, aided, calibs, dens, c_opt, aided_end, 5.0, 0, {}, 0.0, weighting);
}

struct Agreement {
  double worst_offset_ms = 0.0;  // worst |estimated - true| clock offset
  double worst_rel = 0.0;        // worst |mean evaluate - mean clean| / mean clean over methods, horizons
  std::string worst_what;        // where
  double worst_track_rel = 0.0;  // the same per single track
  int windows = 0;               // compared
  int same_bac_choice = 0;       // of them, with the same BAC choice in both paths
};

void CheckOffsets(const bpl::EvaluateResult& r, const Shape& s, const std::string& who, Agreement* out) {
  const auto& c = r.synced.imu_offsets;
  EXPECT_EQ(c.size(), static_cast<size_t>(s.imus)) << who;
  if (c.size() != static_cast<size_t>(s.imus)) return;
  for (int i = 1; i < s.imus; ++i) {
    if (i == s.weak_imu) continue;
    const double e = c[i].offset_s - (s.imu_offsets_s[i] - s.imu_offsets_s[0]);
    EXPECT_NEAR(e, 0.0, 5e-4) << who << " imu" << i;
    out->worst_offset_ms = std::max(out->worst_offset_ms, 1e3 * std::abs(e));
  }
  const double want_ref = (s.truth == Shape::Truth::kOnlySource ? s.truth_offset_s
                           : s.vicon                            ? s.vicon_offset_s
                                                                : s.attitude_offset_s) -
                          s.imu_offsets_s[0];
  const double e_ref = r.synced.reference_offset.offset_s - want_ref;
  EXPECT_NEAR(e_ref, 0.0, 5e-4) << who << " reference";
  out->worst_offset_ms = std::max(out->worst_offset_ms, 1e3 * std::abs(e_ref));
  if (s.truth == Shape::Truth::kImuRate) {
    const double e_gt = r.synced.ground_truth_offset.offset_s - (s.truth_offset_s - s.imu_offsets_s[0]);
    EXPECT_NEAR(e_gt, 0.0, 5e-4) << who << " ground truth";
    out->worst_offset_ms = std::max(out->worst_offset_ms, 1e3 * std::abs(e_gt));
  }
}

// The recording's name of a clean-path method (the clean path numbers the kept IMUs 0..).
std::string RecordingName(const std::string& m, const Shape& s) {
  if (s.weak_imu < 0 || m.size() < 4 || m.compare(0, 3, "imu") != 0) return m;
  const int q = std::stoi(m.substr(3));
  return "imu" + std::to_string(q >= s.weak_imu ? q + 1 : q);
}

// The clean path's choice (its IMUs numbered 0..) equal to evaluate's (the recording's numbers).
bool SameChoice(const std::array<int, 3>& clean, const std::array<int, 3>& got, const Shape& s) {
  for (int a = 0; a < 3; ++a) {
    const int c = clean[a] < 0 || s.weak_imu < 0 || clean[a] < s.weak_imu ? clean[a] : clean[a] + 1;
    if (c != got[a]) return false;
  }
  return true;
}

// evaluate on kTracks recordings of `shape`, against the clean path.
Agreement Compare(const fs::path& root, const Shape& s) {
  const int tracks = s.tracks;
  const std::string calib_path = CalibrationFile(root, s.imus);
  const bf::StageAResult calib = bd::ReadCalibrationYaml(calib_path);
  bpl::EvaluateOptions opt;
  opt.calib_file = calib_path;
  opt.ref_sigma_deg = s.truth == Shape::Truth::kOnlySource ? 0.03 : kSigmaDeg;
  opt.clocks.declared_s = s.declared;
  Agreement out;
  std::map<std::string, std::map<double, std::pair<double, double>>> mean;  // method -> h -> (evaluate, clean)
  for (int tr = 0; tr < tracks; ++tr) {
    const bd::Track t = Simulate(s.imus, s.seconds, static_cast<uint64_t>(tr));
    const std::vector<bf::OrientationReference> refs = ReferenceOf(t, s, 50 + tr);
    const fs::path dir = root / ("rec" + std::to_string(tr));
    WriteRecording(dir, t, refs, 10 + tr, s);
    const std::string who = s.name + " track " + std::to_string(tr);
    const bpl::EvaluateResult r =
        bpl::EvaluateRecording(dir.string(), (root / ("out" + std::to_string(tr))).string(), opt);
    CheckOffsets(r, s, who, &out);
    EXPECT_TRUE(r.suspect.empty()) << who << ": " << (r.suspect.empty() ? "" : r.suspect[0]);
    EXPECT_EQ(r.synced.has_truth, s.truth != Shape::Truth::kNone && !s.vicon) << who;
    EXPECT_EQ(r.synced.left_out.size(), s.weak_imu >= 0 ? 1u : 0u) << who;
    if (s.weak_imu >= 0 && r.synced.left_out.size() == 1u) {
      // Left out for its peak (0.64-0.80 measured, below the default 0.85), named with it; kept with a lower
      // --min-correlation; an error with --require-all-imus.
      const bpl::LeftOutImu& l = r.synced.left_out[0];
      EXPECT_EQ(l.name, "imu" + std::to_string(s.weak_imu));
      EXPECT_GT(l.peak_correlation, 0.6) << who;
      EXPECT_LT(l.peak_correlation, 0.85) << who;
      EXPECT_NE(l.reason.find("peak"), std::string::npos) << l.reason;
      std::printf("%s: %s left out, peak %.3f\n", who.c_str(), l.name.c_str(), l.peak_correlation);
      if (tr == 0) {
        bpl::EvaluateOptions low = opt;
        low.clocks.sync.min_peak_correlation = 0.5;
        EXPECT_TRUE(bpl::EvaluateRecording(dir.string(), (root / "out_low").string(), low).synced.left_out.empty());
        bpl::EvaluateOptions all = opt;
        all.clocks.require_all_imus = true;
        EXPECT_THROW(bpl::EvaluateRecording(dir.string(), (root / "out_all").string(), all), std::invalid_argument);
      }
    }
    // The windows start at evaluate's first reference (a reference whose stamp its offset error
    // moves out of the data is not used), here on the true clock.
    double t_first = refs.front().t_s;
    for (const auto& ref : refs)
      if (std::abs(ref.t_s - r.synced.refs.front().t_s) < std::abs(t_first - r.synced.refs.front().t_s))
        t_first = ref.t_s;
    const double t_end =
        s.truth == Shape::Truth::kImuRate ? std::min(t.t_imu_s.back(), refs.back().t_s + 5.0) : refs.back().t_s;
    const size_t windows = static_cast<size_t>((t_end - t_first + 1e-6) / 15.0);
    EXPECT_EQ(r.windows.size(), windows) << who;
    if (r.windows.size() != windows) return out;
    for (size_t w = 0; w < windows; ++w) {
      EXPECT_FALSE(r.windows[w].excluded) << r.windows[w].exclusion_reason;
      const bpl::ScoredTrack clean = Clean(t, refs, s, calib, t_first + 15.0 * w);
      ++out.windows;
      out.same_bac_choice += SameChoice(clean.scores.bac_imu, r.windows[w].bac_imu, s);
      for (const auto& [method, ang] : clean.scores.angle_rad) {
        const std::string name = RecordingName(method, s);
        if (!r.windows[w].angle_rad.count(name)) {
          EXPECT_TRUE(method == "oracle" && !r.synced.has_truth) << who << ": " << name << " not scored";
          continue;
        }
        // The hybrids weigh the window by the reference's covariance, which the clean path here
        // does not pass (a uniform default) while evaluate reads attitude0's: compared elsewhere.
        if (method == "mse_weighted" || method == "pruned_ave") continue;
        // BAC and the oracle are compared where both paths chose the same axes (a near tie flips
        // with any perturbation, and a flipped choice is another estimate); how often they agree
        // is asserted below.
        if ((method == "bac" && !SameChoice(clean.scores.bac_imu, r.windows[w].bac_imu, s)) ||
            (method == "oracle" && !SameChoice(clean.scores.oracle_imu, r.windows[w].oracle_imu, s)))
          continue;
        const auto& got = r.windows[w].angle_rad.at(name);
        for (double h : {1.0, 2.0, 5.0}) {
          size_t q = 0;
          while (q < clean.scores.horizons_s.size() && std::abs(clean.scores.horizons_s[q] - h) > 1e-9) ++q;
          EXPECT_LT(q, got.size()) << who;
          EXPECT_LT(q, clean.scores.horizons_s.size()) << who;
          if (q >= got.size() || q >= clean.scores.horizons_s.size()) continue;
          out.worst_track_rel = std::max(out.worst_track_rel, std::abs(got[q] - ang[q]) / ang[q]);
          mean[name][h].first += got[q] / (tracks * windows);
          mean[name][h].second += ang[q] / (tracks * windows);
        }
      }
    }
  }
  for (const auto& [method, by_h] : mean)
    for (const auto& [h, m] : by_h) {
      const double rel = std::abs(m.first - m.second) / m.second;
      if (rel > out.worst_rel) {
        out.worst_rel = rel;
        out.worst_what = method + " at " + std::to_string(h) + " s";
      }
    }
  std::printf(
      "%s: worst offset error %.4f ms; mean scores within %.2f %% of the clean path (%s; single tracks "
      "within %.1f %%); the same BAC choice in %d of %d windows\n",
      s.name.c_str(), out.worst_offset_ms, 100.0 * out.worst_rel, out.worst_what.c_str(), 100.0 * out.worst_track_rel,
      out.same_bac_choice, out.windows);
  return out;
}

void ExpectAgreement(const Shape& s) {
  const fs::path root = bacsim::testutil::TempPath("bacsim_test_evaluate_e2e_" + s.name);
  fs::remove_all(root);
  const Agreement a = Compare(root, s);
  EXPECT_LT(a.worst_rel, 0.05) << s.name << ": " << a.worst_what;
  EXPECT_GE(a.same_bac_choice, 0.75 * a.windows) << s.name;
  fs::remove_all(root);
}

}  // namespace

// An attitude reference 0.7 s ahead, a ground truth on imu0's clock, IMUs +-30 ms apart, 1 % of
// rows dropped and 1 % duplicated.
TEST(EvaluateEndToEnd, ForeignFormatRecordingsRecoverOffsetsAndScores) { ExpectAgreement(Named("all")); }

// (a) The ground truth as the only orientation source: 10 Hz, on its own clock 0.7 s off,
// quantised to 0.1 deg. One offset for aiding and scoring.
TEST(EvaluateEndToEnd, GroundTruthAsTheOnlyReferenceOnItsOwnClock) {
  Shape s = Named("truth_only");
  s.attitude = false;
  s.truth = Shape::Truth::kOnlySource;
  s.truth_offset_s = 0.7;
  s.seconds = 62.0;
  s.tracks = 6;
  ExpectAgreement(s);
}

// (b) An attitude reference and a ground truth, each on its own clock.
TEST(EvaluateEndToEnd, ReferenceAndGroundTruthEachOnItsOwnClock) {
  Shape s = Named("own_clocks");
  s.attitude_offset_s = 0.7;
  s.truth_offset_s = -0.45;
  ExpectAgreement(s);
}

// (c) EuRoC's raw vicon0 (position and orientation, 100 Hz) as the only source, on its own clock.
TEST(EvaluateEndToEnd, RawVicon0AsTheReference) {
  Shape s = Named("vicon0");
  s.attitude = false;
  s.truth = Shape::Truth::kNone;
  s.vicon = true;
  s.vicon_offset_s = -0.3;
  s.seconds = 62.0;
  ExpectAgreement(s);
}

// (d) Four IMUs on clocks up to +-100 ms apart; imu2's rates drowned in noise (peak about 0.8) is
// left out with a warning, the other three are evaluated under their own names.
TEST(EvaluateEndToEnd, FourImusOneWeaklyCorrelatedIsLeftOut) {
  Shape s = Named("four_imus");
  s.imus = 4;
  s.imu_offsets_s = {0.0, 0.1, -0.1, 0.06};
  s.weak_imu = 2;
  s.weak_noise = 1.5;
  ExpectAgreement(s);
}

// (e) Damage typed by hand into imu1: rows written twice, single samples missing, and its clock a
// 32-bit microsecond counter that wraps 8 s into the recording: unwrapped with a warning naming
// the row, counted, and scored as the clean path.
TEST(EvaluateEndToEnd, HandTypedDuplicatesGapsAndAWrappedClock) {
  Shape s = Named("hand_typed");
  s.hand_typed = true;
  s.imu_offsets_s = {0.0, 0.0, 0.0};
  s.drop = s.dup = 0.0;
  ExpectAgreement(s);
  const fs::path dir = bacsim::testutil::TempPath("bacsim_test_evaluate_e2e_hand_typed_read");
  fs::remove_all(dir);
  const bd::Track t = Simulate(3, 16.0, 0);
  WriteRecording(dir, t, ReferenceOf(t, s, 50), 10, s);
  const bd::Recording rec = bd::ReadRecording(dir.string());
  const bd::SampleCounts& c = rec.imus[1].counts;
  EXPECT_EQ(c.wraps, 1);
  EXPECT_GT(c.first_wrap_line, 2700);  // 8 s at 342 Hz, after the header
  EXPECT_GE(c.duplicates, 5);
  EXPECT_GE(c.gaps, 5);
  EXPECT_EQ(c.missing, c.gaps);
  EXPECT_EQ(c.non_monotonic, 0);
  EXPECT_EQ(rec.imus[1].gyro.t_s.size(), rec.imus[0].gyro.t_s.size() - static_cast<size_t>(c.missing));
  bool named = false;
  for (const auto& w : rec.warnings)
    named = named || (w.find("imu1/data.csv:" + std::to_string(c.first_wrap_line)) != std::string::npos &&
                      w.find("wrap") != std::string::npos);
  EXPECT_TRUE(named) << "no warning naming the wrapped row";
  fs::remove_all(dir);
}

// A ground truth on its own clock 0.7 s off, declared (wrongly) on imu0's: the scores would be
// those of a wrong clock, and the self-check must say so instead of reporting them.
TEST(EvaluateEndToEnd, GroundTruthOnAWrongClockIsRefusedBySelfCheck) {
  const fs::path root = bacsim::testutil::TempPath("bacsim_test_evaluate_e2e_wrong_clock");
  fs::remove_all(root);
  Shape s = Named("wrong_clock");
  s.truth_offset_s = 0.7;
  s.declared = {{"ground_truth", 0.0}};
  bpl::EvaluateOptions opt;
  opt.calib_file = CalibrationFile(root, 3);
  opt.ref_sigma_deg = kSigmaDeg;
  opt.clocks.declared_s = s.declared;
  int refused = 0;
  for (int tr = 0; tr < 2; ++tr) {
    const bd::Track t = Simulate(3, 16.0, static_cast<uint64_t>(tr));
    const fs::path dir = root / ("rec" + std::to_string(tr));
    WriteRecording(dir, t, ReferenceOf(t, s, 50 + tr), 10 + tr, s);
    const bpl::EvaluateResult r = bpl::EvaluateRecording(dir.string(), (root / "out").string(), opt);
    ASSERT_FALSE(r.suspect.empty()) << "track " << tr << ": scores of a wrong clock not flagged";
    EXPECT_NE(r.suspect[0].find("clock offset"), std::string::npos) << r.suspect[0];
    EXPECT_FALSE(r.summary.verdict_withheld.empty());
    for (const auto& m : r.summary.methods)
      for (const auto& h : m.horizons)
        if (h.tested) {
          EXPECT_EQ(h.verdict, brs::kVerdictWithheld) << m.method;
        }
    refused += !r.suspect.empty();
  }
  EXPECT_EQ(refused, 2);
  fs::remove_all(root);
}
