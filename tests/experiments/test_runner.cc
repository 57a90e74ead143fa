// End-to-end runs of the experiment runner through the real MuJoCo, OSMesa, AprilTag and Ceres
// path, on short tracks: outputs, determinism across thread counts, resume, bad output folders.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bacsim/experiments/runner.h"
#include "bacsim/data/text_io.h"
#include "bacsim/experiments/scenario.h"

namespace be = bacsim::experiments;
namespace fs = std::filesystem;

namespace {

be::Scenario ShortPaper() {
  be::Scenario s = be::LoadScenario(be::FindScenarioFile("paper"));
  s.protocol.tracks = 3;
  s.protocol.aided_s = 3.0;
  s.protocol.open_loop_s = 1.0;
  s.protocol.calibration_s = 12.0;
  return s;
}

std::string Slurp(const fs::path& p) { return bacsim::data::ReadTextFile(p.string()); }

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bacsim_test_runner_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

be::RunOptions Options(const fs::path& out, int threads) {
  be::RunOptions o;
  o.out_dir = out.string();
  o.threads = threads;
  o.progress = false;
  o.report = false;
  return o;
}

}  // namespace

TEST(Runner, ShortPaperRunIsCompleteAndThreadCountIndependent) {
  const be::Scenario s = ShortPaper();
  const fs::path a = FreshDir("t1"), b = FreshDir("t2");
  const be::RunResult ra = be::RunExperiment(s, Options(a, 1));
  const be::RunResult rb = be::RunExperiment(s, Options(b, 2));
  EXPECT_EQ(ra.tracks_run, 3);
  EXPECT_EQ(ra.tracks_excluded, 0);
  EXPECT_EQ(ra.summary.tracks_included, 3);
  for (const char* f : {"tracks.csv", "axis_choice.csv", "summary.json", "scenario.resolved.yaml", "calib.yaml",
                        "typical_track.csv", "run.json"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  // Every method of the protocol is scored, starting at zero error.
  for (const char* m : {"bac", "bac2", "ave", "imu1", "imu2", "imu3", "oracle"}) {
    const auto* ms = ra.summary.Find(m);
    ASSERT_NE(ms, nullptr) << m;
    EXPECT_LT(ms->horizons.front().mean_rad, 1e-9) << m;
    EXPECT_GT(ms->horizons.back().mean_rad, 1e-5) << m;  // a real gyro drifts
  }
  // Identical numbers whatever the thread count.
  EXPECT_EQ(Slurp(a / "tracks.csv"), Slurp(b / "tracks.csv"));
  EXPECT_EQ(Slurp(a / "axis_choice.csv"), Slurp(b / "axis_choice.csv"));
  EXPECT_EQ(Slurp(a / "calib.yaml").size() > 0, true);

  // Resume: a track whose files are gone is run again, the others are kept, the result is the same.
  const std::string before = Slurp(a / "tracks.csv");
  fs::remove_all(a / "tracks" / "track_0001");
  be::RunOptions o = Options(a, 2);
  o.resume = true;
  const be::RunResult rr = be::RunExperiment(s, o);
  EXPECT_EQ(rr.tracks_resumed, 2);
  EXPECT_EQ(rr.tracks_run, 1);
  EXPECT_EQ(Slurp(a / "tracks.csv"), before);

  // The same folder without --resume, or with a different run, is refused with a clear error.
  try {
    be::RunExperiment(s, Options(a, 1));
    FAIL() << "rerun without --resume accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  be::Scenario other = s;
  other.seed = 99;
  try {
    be::RunExperiment(other, o);
    FAIL() << "a different run accepted in the same folder";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("different run"), std::string::npos) << e.what();
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

// score_against camera (the paper's section VI): the open loop's frames are rendered and measured
// too, every method is scored against them, starting from the last aided frame (zero error at
// h = 0), and one frame later already carrying the references' own error (two AprilTag poses of
// ~0.05 deg each, far above a gyro's drift over 0.05 s).
TEST(Runner, ScoreAgainstCameraScoresEveryMethodAgainstTheFrames) {
  be::Scenario s = ShortPaper();
  s.protocol.tracks = 2;
  s.protocol.stage_a = "truth";
  s.protocol.score_against = "camera";
  const fs::path d = FreshDir("camera");
  const be::RunResult r = be::RunExperiment(s, Options(d, 2));
  EXPECT_EQ(r.tracks_run, 2);
  EXPECT_EQ(r.tracks_excluded, 0);
  EXPECT_EQ(r.summary.tracks_included, 2);
  for (const char* m : {"bac", "bac2", "ave", "imu1", "imu2", "imu3", "oracle"}) {
    const auto* ms = r.summary.Find(m);
    ASSERT_NE(ms, nullptr) << m;
    ASSERT_GE(ms->horizons.size(), 2u) << m;
    EXPECT_LT(ms->horizons.front().mean_rad, 1e-9) << m;
    EXPECT_NEAR(ms->horizons[1].horizon_s, 0.05, 1e-9) << m;
    EXPECT_GT(ms->horizons[1].mean_rad, 1e-4) << m;
    for (const auto& h : ms->horizons) EXPECT_TRUE(std::isfinite(h.mean_rad)) << m << " at " << h.horizon_s;
  }
  EXPECT_NE(Slurp(d / "summary.json").find("\"score_against\": \"camera\""), std::string::npos);
  fs::remove_all(d);
}

TEST(Runner, BadProtocolIsRefusedBeforeAnyWork) {
  be::Scenario s = ShortPaper();
  s.protocol.bac_window = 1000;
  const fs::path d = FreshDir("bad");
  try {
    be::RunExperiment(s, Options(d, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bac_window"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "run.json"));
  s = ShortPaper();
  s.imus.resize(1);
  EXPECT_THROW(be::RunExperiment(s, Options(d, 1)), std::invalid_argument);
  fs::remove_all(d);
}
