// The truth cache in the runner, end to end with the rendered camera: a run reading another run's
// truth gives the same numbers as simulating it; changing an IMU error model reuses the truth
// (same numbers as a run that simulates everything); changing the rig's geometry rebuilds it; with
// the cache off nothing is written under DIR/truth, the numbers are byte-identical, and resume works
// whatever the setting.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/core/text_io.h"
#include "common/temp_path.h"
#include "bacsim/runner/truth_cache.h"  // kTruthCacheOff

namespace bsc = bacsim::scenario;
namespace brn = bacsim::runner;
namespace fs = std::filesystem;

namespace {

bsc::Scenario Short() {
  bsc::Scenario s = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  s.protocol.tracks = 2;
  s.protocol.aided_s = 2.0;
  s.protocol.open_loop_s = 1.0;
  s.protocol.calibration_s = 12.0;
  return s;
}

fs::path Fresh(const std::string& name) {
  const fs::path d = bacsim::testutil::TempPath("bacsim_test_truth_" + name);
  fs::remove_all(d);
  return d;
}

brn::RunResult RunIn(const bsc::Scenario& s, const fs::path& out, const std::string& truth_cache = {},
                     bool resume = false) {
  brn::RunOptions o;
  o.out_dir = out.string();
  o.truth_cache = truth_cache;
  o.resume = resume;
  o.threads = 2;
  o.progress = false;
  return brn::RunExperiment(s, o);
}

// Modification time of every cache file.
std::map<std::string, fs::file_time_type> Stamps(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = e.last_write_time();
  return m;
}

std::string Csv(const fs::path& out) { return bacsim::core::ReadTextFile((out / "tracks.csv").string()); }
std::string Summary(const fs::path& out) { return bacsim::core::ReadTextFile((out / "summary.json").string()); }

}  // namespace

TEST(TruthCacheRun, ReusedForImuErrorsRebuiltForGeometry) {
  const bsc::Scenario s = Short();
  const fs::path a = Fresh("a");
  RunIn(s, a);
  const fs::path truth = a / "truth";
  ASSERT_TRUE(fs::exists(truth / "track_0000.bin"));
  ASSERT_TRUE(fs::exists(truth / "calibration_0_of_2.bin"));
  const auto stamps = Stamps(truth);
  EXPECT_EQ(stamps.size(), 4u);  // two tracks, the calibration track in two parts

  // The same scenario from the cache: the same numbers, nothing simulated again.
  const fs::path b = Fresh("b");
  RunIn(s, b, truth.string());
  EXPECT_EQ(Csv(b), Csv(a));
  EXPECT_EQ(Stamps(truth), stamps);
  EXPECT_FALSE(fs::exists(b / "truth"));

  // Other IMU errors: the truth is reused, and the numbers are those of a run simulating it all.
  bsc::Scenario noisier = s;
  for (auto& imu : noisier.imus) imu.errors.gyroscope_noise_density *= 2.0;
  const fs::path c = Fresh("c"), d = Fresh("d");
  RunIn(noisier, c, truth.string());
  EXPECT_EQ(Stamps(truth), stamps);
  RunIn(noisier, d);
  EXPECT_EQ(Csv(c), Csv(d));
  EXPECT_NE(Csv(c), Csv(a));

  // Another mounting: every cache file is stale, rebuilt (never reused), and the numbers are those
  // of a run simulating it all.
  bsc::Scenario turned = s;
  turned.imus[1].mounting_rpy_deg.x() += 1.0;
  const fs::path e = Fresh("e"), g = Fresh("g");
  RunIn(turned, e, truth.string());
  for (const auto& [name, t] : Stamps(truth)) EXPECT_NE(t, stamps.at(name)) << name << " was not rebuilt";
  RunIn(turned, g);
  EXPECT_EQ(Csv(e), Csv(g));
  for (const fs::path& p : {a, b, c, d, e, g}) fs::remove_all(p);
}

// --truth-cache off: nothing under DIR/truth (nor anywhere else: the run folder holds what a cached
// run holds but truth/), summary.json and tracks.csv byte-identical to the cached run's; a run
// whose tracks were partly run with the cache off resumes with it off or on, to the same bytes.
TEST(TruthCacheRun, OffWritesNoTruthAndGivesTheSameNumbersAndResumes) {
  const bsc::Scenario s = Short();
  const fs::path on = Fresh("on"), off = Fresh("off");
  const brn::RunResult r_on = RunIn(s, on);
  ASSERT_TRUE(r_on.summarized);
  ASSERT_TRUE(fs::exists(on / "truth" / "track_0001.bin"));
  const brn::RunResult r_off = RunIn(s, off, brn::kTruthCacheOff);
  ASSERT_TRUE(r_off.summarized);
  EXPECT_FALSE(fs::exists(off / "truth"));
  EXPECT_FALSE(fs::exists(fs::path(brn::kTruthCacheOff)));  // "off" is no folder name
  EXPECT_EQ(Summary(off), Summary(on));
  EXPECT_EQ(Csv(off), Csv(on));
  std::set<std::string> top_on, top_off;
  for (const auto& e : fs::directory_iterator(on)) top_on.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(off)) top_off.insert(e.path().filename().string());
  top_on.erase("truth");
  EXPECT_EQ(top_off, top_on);

  // Resume with the cache off: a lost track is run again (simulated in memory), the rest resumed.
  fs::remove_all(off / "tracks" / "track_0001");
  fs::remove(off / "summary.json");
  const brn::RunResult again = RunIn(s, off, brn::kTruthCacheOff, /*resume=*/true);
  EXPECT_EQ(again.tracks_run, 1);
  EXPECT_EQ(again.tracks_resumed, 1);
  EXPECT_FALSE(fs::exists(off / "truth"));
  EXPECT_EQ(Summary(off), Summary(on));
  EXPECT_EQ(Csv(off), Csv(on));

  // The run's identity does not hold the setting: the same folder resumes with the cache on, which
  // caches only what it simulates (the lost track), to the same bytes.
  fs::remove_all(off / "tracks" / "track_0000");
  const brn::RunResult on_again = RunIn(s, off, "", /*resume=*/true);
  EXPECT_EQ(on_again.tracks_run, 1);
  EXPECT_TRUE(fs::exists(off / "truth" / "track_0000.bin"));
  EXPECT_FALSE(fs::exists(off / "truth" / "track_0001.bin"));
  EXPECT_EQ(Summary(off), Summary(on));
  for (const fs::path& p : {on, off}) fs::remove_all(p);
}
