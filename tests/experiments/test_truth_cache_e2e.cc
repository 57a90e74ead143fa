// The truth cache in the runner, end to end with the rendered camera: a run reading another run's
// truth gives the same numbers as simulating it; changing an IMU error model reuses the truth
// (same numbers as a run that simulates everything); changing the rig's geometry rebuilds it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "bacsim/experiments/runner.h"
#include "bacsim/experiments/scenario.h"
#include "bacsim/data/text_io.h"

namespace be = bacsim::experiments;
namespace fs = std::filesystem;

namespace {

be::Scenario Short() {
  be::Scenario s = be::LoadScenario(be::FindScenarioFile("paper"));
  s.protocol.tracks = 2;
  s.protocol.aided_s = 2.0;
  s.protocol.open_loop_s = 1.0;
  s.protocol.calibration_s = 12.0;
  return s;
}

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bacsim_test_truth_" + name);
  fs::remove_all(d);
  return d;
}

be::RunResult RunIn(const be::Scenario& s, const fs::path& out, const fs::path& truth_dir = {}) {
  be::RunOptions o;
  o.out_dir = out.string();
  o.truth_dir = truth_dir.string();
  o.threads = 2;
  o.progress = false;
  return be::RunExperiment(s, o);
}

// Modification time of every cache file.
std::map<std::string, fs::file_time_type> Stamps(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = e.last_write_time();
  return m;
}

std::string Csv(const fs::path& out) { return bacsim::data::ReadTextFile((out / "tracks.csv").string()); }

}  // namespace

TEST(TruthCacheRun, ReusedForImuErrorsRebuiltForGeometry) {
  const be::Scenario s = Short();
  const fs::path a = Fresh("a");
  RunIn(s, a);
  const fs::path truth = a / "truth";
  ASSERT_TRUE(fs::exists(truth / "track_0000.bin"));
  ASSERT_TRUE(fs::exists(truth / "calibration_0_of_2.bin"));
  const auto stamps = Stamps(truth);
  EXPECT_EQ(stamps.size(), 4u);  // two tracks, the calibration track in two parts

  // The same scenario from the cache: the same numbers, nothing simulated again.
  const fs::path b = Fresh("b");
  RunIn(s, b, truth);
  EXPECT_EQ(Csv(b), Csv(a));
  EXPECT_EQ(Stamps(truth), stamps);
  EXPECT_FALSE(fs::exists(b / "truth"));

  // Other IMU errors: the truth is reused, and the numbers are those of a run simulating it all.
  be::Scenario noisier = s;
  for (auto& imu : noisier.imus) imu.errors.gyroscope_noise_density *= 2.0;
  const fs::path c = Fresh("c"), d = Fresh("d");
  RunIn(noisier, c, truth);
  EXPECT_EQ(Stamps(truth), stamps);
  RunIn(noisier, d);
  EXPECT_EQ(Csv(c), Csv(d));
  EXPECT_NE(Csv(c), Csv(a));

  // Another mounting: every cache file is stale, rebuilt (never reused), and the numbers are those
  // of a run simulating it all.
  be::Scenario turned = s;
  turned.imus[1].mounting_rpy_deg.x() += 1.0;
  const fs::path e = Fresh("e"), g = Fresh("g");
  RunIn(turned, e, truth);
  for (const auto& [name, t] : Stamps(truth)) EXPECT_NE(t, stamps.at(name)) << name << " was not rebuilt";
  RunIn(turned, g);
  EXPECT_EQ(Csv(e), Csv(g));
  for (const fs::path& p : {a, b, c, d, e, g}) fs::remove_all(p);
}
