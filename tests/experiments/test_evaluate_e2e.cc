// bacsim evaluate on foreign-format recordings made from our own simulation: each IMU on its own
// clock (known offsets within +-30 ms), a 10 Hz reference 0.7 s ahead, dropped and duplicated IMU
// rows, 7-column IMU files, no simulator truth. IMU errors of the `paper` scenario. The offsets
// must come back within 0.5 ms. The scores (mean error over the tracks per method and horizon, as
// the summary reports them) are compared with the clean path: the same tracks scored in memory on
// the true clocks. Asserted within 5 % (measured 1.5 %), every perturbation alone and all together.
// With the true offsets given the two paths agree exactly; the gaps of 19 % measured before came
// from references dropped at the window's ends (stamps off the IMU grid) and from offset errors of
// 0.1-0.25 ms (speed-only estimate), which the stage-B bias turns into rate errors of
// angular acceleration x offset.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "bacsim/experiments/evaluate.h"
#include "bacsim/experiments/fuse.h"
#include "bacsim/experiments/scenario.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/sim/driver.h"

namespace be = bacsim::experiments;
namespace bf = bacsim::fusion;
namespace bs = bacsim::sim;
namespace bd = bacsim::data;
namespace fs = std::filesystem;

namespace {

constexpr int64_t kEpochNs = 1700000000000000000;
constexpr double kRefOffsetS = 0.7;
const std::vector<double> kImuOffsetsS = {0.0, 0.0237, -0.0291};

bs::RigSpec Rig() {
  bs::RigSpec rig = bs::DefaultRigSpec();
  rig.camera.time_offset_s = 0.0;
  rig.camera.synthetic_noise_deg = 0.02;
  const be::Scenario paper = be::LoadScenario(be::FindScenarioFile("paper"));
  for (size_t i = 0; i < rig.imus.size() && i < paper.imus.size(); ++i) rig.imus[i].errors = paper.imus[i].errors;
  return rig;
}

bd::Track Simulate(double duration_s, uint64_t track) {
  bs::SimOptions o;
  o.duration_s = duration_s;
  return bs::SimulateTrack(Rig(), bs::MotionParams{}, o, 77, track);
}

// Every third valid camera frame within [t_from, t_to] (IMU clock): the 10 Hz reference.
std::vector<bf::OrientationReference> TenHertz(const bd::Track& t, double t_from, double t_to, double sigma_rad) {
  std::vector<bf::OrientationReference> r;
  for (int j = 0; j < t.NumFrames(); j += 3)
    if (t.ref_valid[j] && t.t_cam_exposure_s[j] >= t_from && t.t_cam_exposure_s[j] <= t_to)
      r.push_back({t.t_cam_exposure_s[j], t.R_w_m_ref[j], bf::Mat3::Identity() * sigma_rad * sigma_rad});
  return r;
}

int64_t Ns(double t_s) { return kEpochNs + static_cast<int64_t>(std::llround(t_s * 1e9)); }

// Which perturbations a recording carries (all in the real test; one at a time in the ablation).
struct Perturb {
  std::string name;
  bool imu_offsets = true;  // imu1, imu2 on clocks offset by kImuOffsetsS
  bool ref_offset = true;   // reference kRefOffsetS ahead
  bool drops = true;        // 1 % of IMU rows dropped
  bool dups = true;         // 1 % of IMU rows duplicated
};

void WriteRecording(const fs::path& dir, const bd::Track& t, const std::vector<bf::OrientationReference>& refs,
                    uint32_t seed, const Perturb& pert) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < t.NumImus(); ++i) {
    const fs::path d = dir / "mav0" / ("imu" + std::to_string(i));
    fs::create_directories(d);
    std::ofstream f(d / "data.csv");
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    f.precision(17);
    for (int k = 0; k < t.NumImuSamples(); ++k) {
      const double p = u(rng);
      if (pert.drops && k > 0 && k + 1 < t.NumImuSamples() && p < 0.01) continue;  // dropped
      const int copies = pert.dups && p > 0.99 ? 2 : 1;                            // duplicated
      for (int c = 0; c < copies; ++c) {
        f << Ns(t.t_imu_s[k] + (pert.imu_offsets ? kImuOffsetsS[i] : 0.0));
        for (int a = 0; a < 3; ++a) f << "," << t.w_meas.w(3 * i + a, k);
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
  const fs::path a = dir / "mav0" / "attitude0";
  fs::create_directories(a);
  std::ofstream f(a / "data.csv");
  f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  f.precision(17);
  for (const auto& r : refs) {
    const Eigen::Quaterniond q(r.R_w_m);
    f << Ns(r.t_s + (pert.ref_offset ? kRefOffsetS : 0.0)) << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << "\n";
  }
  const fs::path g = dir / "mav0" / "state_groundtruth_estimate0";
  fs::create_directories(g);
  std::ofstream gt(g / "data.csv");
  gt << "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x [m s^-1],"
        "v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],b_w_RS_S_z [rad s^-1],"
        "b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],b_a_RS_S_z [m s^-2]\n";
  gt.precision(17);
  for (int k = 0; k < t.NumImuSamples(); ++k) {
    const Eigen::Quaterniond q(t.R_w_m[k]);
    gt << Ns(t.t_imu_s[k]) << "," << t.p_w_m[k].x() << "," << t.p_w_m[k].y() << "," << t.p_w_m[k].z() << "," << q.w()
       << "," << q.x() << "," << q.y() << "," << q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

struct Agreement {
  double worst_offset_ms = 0.0;  // worst |estimated - true| clock offset
  double worst_rel = 0.0;        // worst |mean evaluate - mean clean| / mean clean over methods, horizons
  std::string worst_what;        // where
  double worst_track_rel = 0.0;  // the same per single track
};

// evaluate on kTracks recordings carrying `pert`, against the clean path: the same tracks and
// reference scored in memory on the true clocks with the same calibration file.
Agreement Compare(const fs::path& root, const Perturb& pert) {
  const double sigma = 0.02 * M_PI / 180.0;
  // Stage A once on a 30 s calibration track (true clocks), through the calibration file.
  const bd::Track cal = Simulate(30.0, 100);
  const std::vector<bf::OrientationReference> cal_refs = TenHertz(cal, 0.0, 30.0, sigma);
  const std::vector<bf::ImuNoiseDensities> dens(cal.NumImus());
  fs::create_directories(root);
  const std::string calib_path = (root / "calib.yaml").string();
  bacsim::data::WriteCalibrationYaml(bf::CalibrateStageA(cal.w_meas, cal_refs, dens), calib_path);
  const bf::StageAResult calib = bacsim::data::ReadCalibrationYaml(calib_path);
  std::vector<bf::ImuNoiseDensities> dens_b;
  for (const auto& imu : calib.imus) dens_b.push_back(imu.noise);

  be::EvaluateOptions opt;
  opt.calib_file = calib_path;
  opt.ref_sigma_deg = 0.02;
  Agreement out;
  constexpr int kTracks = 4;
  std::map<std::string, std::map<double, std::pair<double, double>>> mean;  // method -> h -> (evaluate, clean)
  for (uint32_t tr = 0; tr < kTracks; ++tr) {
    const bd::Track t = Simulate(16.0, tr);
    const std::vector<bf::OrientationReference> refs = TenHertz(t, 0.5, 14.5, sigma);
    const fs::path dir = root / ("rec" + std::to_string(tr));
    WriteRecording(dir, t, refs, 10 + tr, pert);
    const be::EvaluateResult r = be::EvaluateRecording(dir.string(), (root / ("out" + std::to_string(tr))).string(), opt);
    EXPECT_EQ(r.synced.imu_offsets.size(), kImuOffsetsS.size());
    if (r.synced.imu_offsets.size() != kImuOffsetsS.size()) return out;
    for (size_t i = 1; i < kImuOffsetsS.size(); ++i) {
      const double want = pert.imu_offsets ? kImuOffsetsS[i] : 0.0;
      EXPECT_NEAR(r.synced.imu_offsets[i].offset_s, want, 5e-4) << pert.name << " track " << tr << " imu" << i;
      out.worst_offset_ms = std::max(out.worst_offset_ms, 1e3 * std::abs(r.synced.imu_offsets[i].offset_s - want));
    }
    const double want_ref = pert.ref_offset ? kRefOffsetS : 0.0;
    EXPECT_NEAR(r.synced.reference_offset.offset_s, want_ref, 5e-4) << pert.name << " track " << tr;
    out.worst_offset_ms = std::max(out.worst_offset_ms, 1e3 * std::abs(r.synced.reference_offset.offset_s - want_ref));
    std::printf("%s track %u: offset errors imu1 %+.4f ms, imu2 %+.4f ms, reference %+.4f ms\n", pert.name.c_str(), tr,
                1e3 * (r.synced.imu_offsets[1].offset_s - (pert.imu_offsets ? kImuOffsetsS[1] : 0.0)),
                1e3 * (r.synced.imu_offsets[2].offset_s - (pert.imu_offsets ? kImuOffsetsS[2] : 0.0)),
                1e3 * (r.synced.reference_offset.offset_s - want_ref));
    EXPECT_TRUE(r.synced.has_truth);
    EXPECT_EQ(r.windows.size(), 1u);
    if (r.windows.size() != 1u) return out;
    EXPECT_FALSE(r.windows[0].excluded) << r.windows[0].exclusion_reason;

    // Clean path: the same track and reference on the true clock.
    const double t0 = refs.front().t_s;
    std::vector<bf::OrientationReference> aided;
    for (const auto& ref : refs)
      if (ref.t_s <= t0 + 10.0 + 1e-9) aided.push_back(ref);  // the reference on the bound in, as evaluate does
    bacsim::fusion::StageCOptions c_opt;
    const be::ScoredTrack clean = be::ScoreTrack(t, aided, calib.calibs, dens_b, c_opt, t0 + 10.0, 5.0, 0);
    for (const auto& [method, ang] : clean.scores.angle_rad) {
      EXPECT_TRUE(r.windows[0].angle_rad.count(method)) << method;
      if (!r.windows[0].angle_rad.count(method)) continue;
      // The hybrids weigh the window by the reference's covariance, which the clean path here
      // does not pass (a uniform default) while evaluate reads attitude0's: compared elsewhere.
      if (method == "mse_weighted" || method == "pruned_ave") continue;
      const auto& got = r.windows[0].angle_rad.at(method);
      for (double h : {1.0, 2.0, 5.0}) {
        size_t q = 0;
        while (q < clean.scores.horizons_s.size() && std::abs(clean.scores.horizons_s[q] - h) > 1e-9) ++q;
        EXPECT_LT(q, clean.scores.horizons_s.size());
        EXPECT_LT(q, got.size());
        if (q >= got.size() || q >= clean.scores.horizons_s.size()) continue;
        out.worst_track_rel = std::max(out.worst_track_rel, std::abs(got[q] - ang[q]) / ang[q]);
        mean[method][h].first += got[q] / kTracks;
        mean[method][h].second += ang[q] / kTracks;
      }
    }
  }
  for (const auto& [method, by_h] : mean)
    for (const auto& [h, m] : by_h) {
      const double rel = std::abs(m.first - m.second) / m.second;
      std::printf("%s %s h=%g: evaluate %.4g clean %.4g (%+.1f %%)\n", pert.name.c_str(), method.c_str(), h, m.first,
                  m.second, 100.0 * (m.first - m.second) / m.second);
      if (rel > out.worst_rel) {
        out.worst_rel = rel;
        out.worst_what = method + " at " + std::to_string(h) + " s";
      }
    }
  return out;
}

}  // namespace

TEST(EvaluateEndToEnd, ForeignFormatRecordingsRecoverOffsetsAndScores) {
  const fs::path root = fs::temp_directory_path() / "bacsim_test_evaluate_e2e";
  fs::remove_all(root);
  const Agreement a = Compare(root, Perturb{"all"});
  EXPECT_LT(a.worst_rel, 0.05) << a.worst_what;
  std::printf("evaluate e2e: worst offset error %.4f ms; mean scores within %.2f %% of the clean path (%s; single "
              "tracks within %.1f %%)\n", a.worst_offset_ms, 100.0 * a.worst_rel, a.worst_what.c_str(),
              100.0 * a.worst_track_rel);
  fs::remove_all(root);
}

// One perturbation at a time: the gap each causes on its own.
TEST(EvaluateEndToEnd, AblationOnePerturbationAtATime) {
  const fs::path root = fs::temp_directory_path() / "bacsim_test_evaluate_ablation";
  std::vector<Perturb> cases = {{"none", false, false, false, false},
                                {"imu_offsets", true, false, false, false},
                                {"ref_offset", false, true, false, false},
                                {"drops", false, false, true, false},
                                {"dups", false, false, false, true},
                                {"all", true, true, true, true}};
  std::string table;
  for (const auto& c : cases) {
    fs::remove_all(root);
    const Agreement a = Compare(root, c);
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %.4f | %.2f | %s | %.1f |\n", c.name.c_str(), a.worst_offset_ms,
                  100.0 * a.worst_rel, a.worst_what.c_str(), 100.0 * a.worst_track_rel);
    table += line;
    EXPECT_LT(a.worst_rel, 0.05) << c.name << ": " << a.worst_what;
  }
  std::printf("| perturbation | worst offset error [ms] | worst mean gap [%%] | where | worst single track [%%] |\n%s",
              table.c_str());
  fs::remove_all(root);
}
