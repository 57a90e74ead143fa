// The truth cache: an exact round trip, stale and damaged files refused, the key covering what the
// truth depends on and nothing else, and IMU errors applied to cached truth giving the same
// measurements as applying them during the simulation; the option that moves or turns it off.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/runner/sweep.h"
#include "bacsim/core/text_io.h"
#include "bacsim/runner/truth_cache.h"
#include "bacsim/noise/gyro_simulator.h"
#include "bacsim/sim/driver.h"
#include "common/temp_path.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace brn = bacsim::runner;
namespace sim = bacsim::sim;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  bsc::Scenario scenario = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  sim::RigSpec rig;
  sim::SimOptions options = Options();
  sim::Motion motion = sim::MakeMotion(scenario.motion, scenario.screen.distance_m, options.duration_s, 99);

  static sim::SimOptions Options() {
    sim::SimOptions o;
    o.duration_s = 3.0;
    return o;
  }
  Fixture() {
    for (const auto& imu : scenario.imus) {
      sim::ImuSpec s;
      s.name = imu.name;
      s.R_m_i = imu.R_m_i();
      s.position_m = imu.position_m;
      s.errors = imu.errors;
      rig.imus.push_back(s);
    }
    rig.camera = scenario.camera;
    rig.camera.render = false;  // synthetic reference: the truth without rendering
    rig.screen = scenario.screen;
    options.imu_rate_hz = scenario.imu_rate_hz;
  }
};

std::string Key(const bsc::Scenario& s, const brn::TruthRequest& r = {}) {
  return brn::TruthKey(s, r, sim::CameraReferenceParams{}, "model", "texture");
}

template <class A>
bool Same(const A& a, const A& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}
template <class M>
bool SameMats(const std::vector<M>& a, const std::vector<M>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(a[i].data(), b[i].data(), sizeof(double) * a[i].size()) != 0) return false;
  return true;
}
bool SameMatrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

}  // namespace

TEST(TruthCache, RoundTripIsExactAndMeasuringCachedTruthEqualsMeasuringDuringTheSimulation) {
  Fixture f;
  sim::RigSimulator simulator(f.rig);
  const bacsim::data::Track direct = simulator.Simulate(f.motion, f.options, 7, 3);
  brn::CachedTruth truth;
  truth.track = simulator.SimulateTruth(f.motion, f.options, 7, 3);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 1e-6);
  for (int j = 0; j < truth.track.NumFrames(); ++j) {
    truth.cov.push_back(Eigen::Matrix3d::NullaryExpr([&] { return n(rng); }));
  }
  const fs::path file = bacsim::testutil::TempPath("bacsim_truth_cache_roundtrip") / "track_0003.bin";
  fs::remove_all(file.parent_path());
  const std::string key = Key(f.scenario);
  brn::WriteCachedTruth(file.string(), key, truth);
  std::string why;
  std::optional<brn::CachedTruth> back = brn::ReadCachedTruth(file.string(), key, &why);
  ASSERT_TRUE(back) << why;
  const bacsim::data::Track& a = truth.track;
  bacsim::data::Track b = back->track;
  EXPECT_TRUE(Same(a.t_imu_s, b.t_imu_s));
  EXPECT_TRUE(SameMats(a.R_w_m, b.R_w_m));
  EXPECT_TRUE(SameMats(a.p_w_m, b.p_w_m));
  EXPECT_TRUE(SameMatrix(a.w_true.w, b.w_true.w));
  EXPECT_TRUE(Same(a.w_true.t_s, b.w_true.t_s));
  EXPECT_TRUE(SameMatrix(a.f_true, b.f_true));
  EXPECT_TRUE(Same(a.t_cam_s, b.t_cam_s));
  EXPECT_TRUE(Same(a.t_cam_exposure_s, b.t_cam_exposure_s));
  EXPECT_TRUE(SameMats(a.R_w_m_cam, b.R_w_m_cam));
  EXPECT_TRUE(SameMats(a.p_w_m_cam, b.p_w_m_cam));
  EXPECT_TRUE(SameMats(a.R_w_m_ref, b.R_w_m_ref));
  EXPECT_EQ(a.ref_valid, b.ref_valid);
  EXPECT_EQ(a.time_offset_s, b.time_offset_s);
  EXPECT_TRUE(SameMats(truth.cov, back->cov));

  // The IMU errors applied to the cached truth give the measurements of the one-pass simulation,
  // bit for bit, and those of the error models run sample by sample over all IMUs at once (the
  // order the simulator measured in before truth and measurement were split).
  sim::ApplyImuErrors(f.rig, f.options.imu_rate_hz, 7, 3, &b);
  EXPECT_TRUE(SameMatrix(direct.w_meas.w, b.w_meas.w));
  EXPECT_TRUE(SameMatrix(direct.bias_true, b.bias_true));
  EXPECT_EQ(direct.imu_names, b.imu_names);
  std::vector<bacsim::noise::GyroSimulator> gyros;
  for (int i = 0; i < b.NumImus(); ++i)
    gyros.emplace_back(f.rig.imus[i].errors, f.options.imu_rate_hz, bacsim::noise::SeedStream{7, 3, uint64_t(i)});
  Eigen::MatrixXd interleaved(3 * b.NumImus(), b.NumImuSamples());
  for (int k = 0; k < b.NumImuSamples(); ++k)
    for (int i = 0; i < b.NumImus(); ++i)
      interleaved.block<3, 1>(3 * i, k) =
          gyros[i].Measure(b.t_imu_s[k], b.w_true.w.block<3, 1>(3 * i, k), b.f_true.block<3, 1>(3 * i, k));
  EXPECT_TRUE(SameMatrix(interleaved, b.w_meas.w));
  EXPECT_GT((b.w_meas.w - b.w_true.w).norm(), 1e-3);  // the errors are there

  // Another key (the scenario changed): stale, refused, never reused.
  bsc::Scenario moved = f.scenario;
  moved.imus[0].position_m.x() += 0.001;
  EXPECT_FALSE(brn::ReadCachedTruth(file.string(), Key(moved), &why));
  EXPECT_NE(why.find("stale"), std::string::npos) << why;
  // A damaged payload or a truncated file: refused.
  std::string bytes = bacsim::core::ReadTextFile(file.string());
  std::string damaged = bytes;
  damaged[damaged.size() - 100] ^= 0x10;
  std::ofstream(file, std::ios::binary | std::ios::trunc) << damaged;
  EXPECT_FALSE(brn::ReadCachedTruth(file.string(), key, &why));
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 8);
  EXPECT_FALSE(brn::ReadCachedTruth(file.string(), key, &why));
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  EXPECT_FALSE(brn::ReadCachedTruth((file.parent_path() / "none.bin").string(), key, &why));
  fs::remove_all(file.parent_path());
}

TEST(TruthCache, KeyHoldsWhatTheTruthDependsOnAndNothingElse) {
  const bsc::Scenario base = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  const std::string k0 = Key(base);
  // What changes the truth changes the key.
  const auto changes = [&](const std::function<void(bsc::Scenario*)>& edit, const char* what) {
    bsc::Scenario s = base;
    edit(&s);
    EXPECT_NE(Key(s), k0) << what;
  };
  changes([](bsc::Scenario* s) { s->seed += 1; }, "seed");
  changes([](bsc::Scenario* s) { s->imu_rate_hz = 200.0; }, "imu_rate_hz");
  changes([](bsc::Scenario* s) { s->imus[1].mounting_rpy_deg.y() += 0.01; }, "mounting");
  changes([](bsc::Scenario* s) { s->imus[2].position_m.z() += 0.001; }, "position");
  changes([](bsc::Scenario* s) { s->imus.pop_back(); }, "IMU count");
  changes([](bsc::Scenario* s) { s->camera.pixel_noise_sigma = 3.0; }, "camera.pixel_noise_sigma");
  changes([](bsc::Scenario* s) { s->camera.time_offset_s += 0.001; }, "camera.time_offset_s");
  changes([](bsc::Scenario* s) { s->camera.render = !s->camera.render; }, "camera.render");
  changes([](bsc::Scenario* s) { s->screen.distance_m = 0.7; }, "screen.distance_m");
  changes([](bsc::Scenario* s) { s->screen.rows = 3; }, "screen.rows");
  brn::TruthRequest r;
  r.duration_s = 15.05;
  const std::string kr = Key(base, r);
  const auto request_changes = [&](const std::function<void(brn::TruthRequest*)>& edit, const char* what) {
    brn::TruthRequest q = r;
    edit(&q);
    EXPECT_NE(Key(base, q), kr) << what;
  };
  request_changes([](brn::TruthRequest* q) { q->track_id = 5; }, "track");
  request_changes([](brn::TruthRequest* q) { q->duration_s = 20.0; }, "duration");
  request_changes([](brn::TruthRequest* q) { q->reference_until_s = 15.0; }, "reference_until_s");
  request_changes([](brn::TruthRequest* q) { q->frame_stride = 2; }, "frames");
  request_changes([](brn::TruthRequest* q) { q->motion.rate_rms_dps = 50.0; }, "motion");
  EXPECT_NE(brn::TruthKey(base, r, sim::CameraReferenceParams{}, "model2", "texture"), kr) << "model file";
  EXPECT_NE(brn::TruthKey(base, r, sim::CameraReferenceParams{}, "model", "texture2"), kr) << "board image";
  sim::CameraReferenceParams detector;
  detector.detector.quad_decimate = 1.0;
  EXPECT_NE(brn::TruthKey(base, r, detector, "model", "texture"), kr) << "detector";
  // IMU error models, IMU names and protocol keys do not change the truth: the same key.
  bsc::Scenario s = base;
  s.imus[0].errors.gyroscope_noise_density *= 3.0;
  s.imus[1].errors.C(0, 1) += 0.01;
  s.imus[2].name = "other";
  s.protocol.bac_window += 5;
  s.protocol.tracks = 7;
  s.protocol.criterion = bacsim::fusion::BacCriterion::kReplay;
  s.name = "renamed";
  EXPECT_EQ(Key(s), k0);
}

// The option (RunOptions::truth_cache, --truth-cache): default, off, a folder; bad values named,
// and refused by the runner before it creates the run folder.
TEST(TruthCacheOption, BadValuesAreRefusedBeforeAnyWork) {
  EXPECT_EQ(brn::TruthCacheFolder("", "run"), (fs::path("run") / "truth").string());
  EXPECT_EQ(brn::TruthCacheFolder("off", "run"), "");
  EXPECT_EQ(brn::TruthCacheFolder("./off", "run"), "./off");
  EXPECT_EQ(brn::TruthCacheProblem("elsewhere/truth"), "");
  EXPECT_NE(brn::TruthCacheProblem("").find("must be a folder or 'off'"), std::string::npos);
  for (const char* v : {"OFF", "Off", "none", "no", "false", "0", "disabled"})
    EXPECT_NE(brn::TruthCacheProblem(v).find("write 'off'"), std::string::npos) << v;
  const fs::path file = bacsim::testutil::TempPath("bacsim_test_truth_option_file");
  bacsim::core::WriteAtomically(file.string(), "x\n");
  EXPECT_NE(brn::TruthCacheProblem(file.string()).find("exists and is not a folder"), std::string::npos);

  const fs::path out = bacsim::testutil::TempPath("bacsim_test_truth_option_refused");
  fs::remove_all(out);
  brn::RunOptions o;
  o.out_dir = out.string();
  o.truth_cache = "None";
  o.progress = false;
  try {
    brn::RunExperiment(bsc::LoadScenario(bsc::FindScenarioFile("paper")), o);
    ADD_FAILURE() << "--truth-cache None accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("truth cache: 'None' is ambiguous"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  brn::SweepOptions so;
  so.out_dir = out.string();
  so.truth_cache = file.string();
  so.progress = false;
  try {
    brn::RunSweep(bsc::FindScenarioFile("paper"), {brs::ParseSweepAxis("systematic_scale=0,1")}, so);
    ADD_FAILURE() << "a sweep with a file as its truth cache accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": exists and is not a folder"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(file);
}
