// End-to-end runs of the experiment runner through the real MuJoCo, OSMesa, AprilTag and Ceres
// path, on short tracks: outputs, determinism across thread counts, resume, bad output folders.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <thread>

#include "bacsim/results/run_folder.h"
#include "bacsim/runner/runner.h"
#include "bacsim/core/text_io.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/results/summarize.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace brn = bacsim::runner;
namespace fs = std::filesystem;

namespace {

bsc::Scenario ShortPaper() {
  bsc::Scenario s = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  s.protocol.tracks = 3;
  s.protocol.aided_s = 3.0;
  s.protocol.open_loop_s = 1.0;
  s.protocol.calibration_s = 12.0;
  return s;
}

std::string Slurp(const fs::path& p) { return bacsim::core::ReadTextFile(p.string()); }

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bacsim_test_runner_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

brn::RunOptions Options(const fs::path& out, int threads) {
  brn::RunOptions o;
  o.out_dir = out.string();
  o.threads = threads;
  o.progress = false;
  return o;
}

}  // namespace

TEST(Runner, ShortPaperRunIsCompleteAndThreadCountIndependent) {
  const bsc::Scenario s = ShortPaper();
  const fs::path a = FreshDir("t1"), b = FreshDir("t2");
  const brn::RunResult ra = brn::RunExperiment(s, Options(a, 1));
  const brn::RunResult rb = brn::RunExperiment(s, Options(b, 2));
  EXPECT_EQ(ra.tracks_run, 3);
  EXPECT_EQ(ra.tracks_excluded, 0);
  EXPECT_EQ(ra.summary.tracks_included, 3);
  for (const char* f : {"tracks.csv", "axis_choice.csv", "summary.json", "scenario.resolved.yaml", "calib.yaml",
                        "typical_track.csv", "run.json", "stage_a.json", "timings.json"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  // Every method of the protocol is scored, starting at zero error.
  for (const char* m : {"bac", "bac2", "ave", "imu0", "imu1", "imu2", "oracle"}) {
    const auto* ms = ra.summary.Find(m);
    ASSERT_NE(ms, nullptr) << m;
    EXPECT_LT(ms->horizons.front().mean_rad, 1e-9) << m;
    EXPECT_GT(ms->horizons.back().mean_rad, 1e-5) << m;  // a real gyro drifts
  }
  // Identical numbers whatever the thread count.
  EXPECT_EQ(Slurp(a / "tracks.csv"), Slurp(b / "tracks.csv"));
  EXPECT_EQ(Slurp(a / "axis_choice.csv"), Slurp(b / "axis_choice.csv"));
  EXPECT_EQ(Slurp(a / "summary.json"), Slurp(b / "summary.json"));

  // Resume: a track whose files are gone is run again, the others are kept, the result is the same.
  const std::string before = Slurp(a / "tracks.csv");
  fs::remove_all(a / "tracks" / "track_0001");
  brn::RunOptions o = Options(a, 2);
  o.resume = true;
  const brn::RunResult rr = brn::RunExperiment(s, o);
  EXPECT_EQ(rr.tracks_resumed, 2);
  EXPECT_EQ(rr.tracks_run, 1);
  EXPECT_EQ(Slurp(a / "tracks.csv"), before);

  // The same folder without --resume, or with a different run, is refused with a clear error.
  try {
    brn::RunExperiment(s, Options(a, 1));
    FAIL() << "rerun without --resume accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  bsc::Scenario other = s;
  other.seed = 99;
  try {
    brn::RunExperiment(other, o);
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
  bsc::Scenario s = ShortPaper();
  s.protocol.tracks = 2;
  s.protocol.stage_a = bsc::StageA::kTruth;
  s.protocol.score_against = bacsim::fusion::ScoreAgainst::kCamera;
  const fs::path d = FreshDir("camera");
  const brn::RunResult r = brn::RunExperiment(s, Options(d, 2));
  EXPECT_EQ(r.tracks_run, 2);
  EXPECT_EQ(r.tracks_excluded, 0);
  EXPECT_EQ(r.summary.tracks_included, 2);
  for (const char* m : {"bac", "bac2", "ave", "imu0", "imu1", "imu2", "oracle"}) {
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
  bsc::Scenario s = ShortPaper();
  s.protocol.bac_window = 1000;
  const fs::path d = FreshDir("bad");
  try {
    brn::RunExperiment(s, Options(d, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bac_window"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "run.json"));
  s = ShortPaper();
  s.imus.resize(1);
  EXPECT_THROW(brn::RunExperiment(s, Options(d, 1)), std::invalid_argument);
  fs::remove_all(d);
}

namespace {

// A run of the synthetic camera (no rendering): seconds, for the shard tests.
bsc::Scenario SyntheticShort(int tracks) {
  bsc::Scenario s = ShortPaper();
  s.camera.render = false;
  s.protocol.tracks = tracks;
  return s;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// Shards of one run in one folder, summarised, give the single-process run's files byte for byte;
// stage A is computed by one shard only.
TEST(Runner, ShardsSummarisedEqualTheSingleProcessRun) {
  const bsc::Scenario s = SyntheticShort(5);
  const fs::path one = FreshDir("single"), sh = FreshDir("shards");
  const brn::RunResult r1 = brn::RunExperiment(s, Options(one, 2));
  ASSERT_TRUE(r1.summarized);
  int computed = 0, ran = 0;
  for (int k = 1; k <= 3; ++k) {
    brn::RunOptions o = Options(sh, 1);
    o.shard = brs::ParseShard(std::to_string(k) + "/3");
    const brn::RunResult r = brn::RunExperiment(s, o);
    EXPECT_FALSE(r.summarized);
    EXPECT_EQ(r.tracks_run, k <= 2 ? 2 : 1) << k;  // tracks 0,3 / 1,4 / 2
    computed += r.stage_a_computed_here;
    ran += r.tracks_run;
    EXPECT_TRUE(fs::exists(sh / "shards" / ("shard_" + std::to_string(k) + "_of_3.json")));
  }
  EXPECT_EQ(computed, 1);
  EXPECT_EQ(ran, 5);
  EXPECT_NE(Slurp(sh / "tracks" / "track_0004" / "done").find("shard=2/3"), std::string::npos);
  EXPECT_FALSE(fs::exists(sh / "summary.json"));
  brs::SummarizeRun(sh.string());
  for (const char* f : {"summary.json", "tracks.csv", "axis_choice.csv", "typical_track.csv"})
    EXPECT_EQ(Slurp(one / f), Slurp(sh / f)) << f;

  // A shard of another seed or scenario into the same folder is refused, naming the folder.
  bsc::Scenario other = s;
  other.seed = 7;
  brn::RunOptions o = Options(sh, 1);
  o.shard = brs::ParseShard("1/3");
  std::string e = ErrorOf([&] { brn::RunExperiment(other, o); });
  EXPECT_NE(e.find("holds a different run"), std::string::npos) << e;
  EXPECT_NE(e.find(sh.string()), std::string::npos) << e;
  EXPECT_NE(e.find("seed 7"), std::string::npos) << e;
  bsc::Scenario longer = s;
  longer.protocol.tracks = 6;
  e = ErrorOf([&] { brn::RunExperiment(longer, o); });
  EXPECT_NE(e.find("holds a different run"), std::string::npos) << e;

  // Missing tracks: named, and summarised without them only when asked.
  fs::remove_all(sh / "tracks" / "track_0001");
  fs::remove_all(sh / "tracks" / "track_0003");
  e = ErrorOf([&] { brs::SummarizeRun(sh.string()); });
  EXPECT_NE(e.find("2 of 5 tracks missing: track_0001, track_0003"), std::string::npos) << e;
  EXPECT_NE(e.find("--allow-missing"), std::string::npos) << e;
  EXPECT_NE(e.find(sh.string()), std::string::npos) << e;
  brs::SummarizeOptions so;
  so.allow_missing = true;
  const brs::SummarizeResult part = brs::SummarizeRun(sh.string(), so);
  EXPECT_EQ(part.summary.tracks_included, 3);
  EXPECT_EQ(part.missing, (std::vector<int>{1, 3}));
  EXPECT_NE(Slurp(sh / "summary.json").find("\"tracks_missing\": \"2 (track_0001, track_0003)\""), std::string::npos);

  // Rerunning the shards completes the folder without redoing finished tracks.
  int redone = 0;
  for (int k = 1; k <= 3; ++k) {
    o.shard = brs::ParseShard(std::to_string(k) + "/3");
    const brn::RunResult r = brn::RunExperiment(s, o);
    EXPECT_FALSE(r.stage_a_computed_here);
    redone += r.tracks_run;
  }
  EXPECT_EQ(redone, 2);
  brs::SummarizeRun(sh.string());
  EXPECT_EQ(Slurp(one / "summary.json"), Slurp(sh / "summary.json"));
  fs::remove_all(one);
  fs::remove_all(sh);
}

// Two processes working on the same shard at once (a resubmitted array task while the first still
// runs) never run a track twice: each track is claimed under its own lock.
TEST(Runner, TwoWorkersOnOneShardNeverRunATrackTwice) {
  const bsc::Scenario s = SyntheticShort(6);
  const fs::path d = FreshDir("concurrent");
  brn::RunOptions o = Options(d, 1);
  o.shard = brs::ParseShard("1/1");
  brn::RunResult ra, rb;
  std::string ea, eb;
  std::thread ta([&] { ea = ErrorOf([&] { ra = brn::RunExperiment(s, o); }); });
  std::thread tb([&] { eb = ErrorOf([&] { rb = brn::RunExperiment(s, o); }); });
  ta.join();
  tb.join();
  EXPECT_EQ(ea, "");
  EXPECT_EQ(eb, "");
  EXPECT_EQ(ra.tracks_run + rb.tracks_run, 6);
  EXPECT_EQ(ra.stage_a_computed_here + rb.stage_a_computed_here, 1);
  const brs::RunFolder folder = brs::RunFolder::Existing(d.string());
  EXPECT_TRUE(folder.MissingTracks().empty());
  fs::remove_all(d);
}

// A track folder of another run is refused on resume, naming it; it is never merged.
TEST(Runner, ResumeRefusesAForeignTrack) {
  const bsc::Scenario s = SyntheticShort(2);
  bsc::Scenario other = s;
  other.seed = 5;
  const fs::path a = FreshDir("mine"), b = FreshDir("foreign");
  brn::RunExperiment(s, Options(a, 1));
  brn::RunExperiment(other, Options(b, 1));
  fs::remove_all(a / "tracks" / "track_0001");
  fs::copy(b / "tracks" / "track_0001", a / "tracks" / "track_0001");
  brn::RunOptions o = Options(a, 1);
  o.resume = true;
  const std::string e = ErrorOf([&] { brn::RunExperiment(s, o); });
  EXPECT_NE(e.find("track folder " + (a / "tracks" / "track_0001").string() + " belongs to another run"),
            std::string::npos)
      << e;
  fs::remove_all(a);
  fs::remove_all(b);
}

// Ctrl-C during stage A stops it at once: nothing of stage A is written.
TEST(Runner, InterruptDuringStageAStopsAtOnce) {
  bsc::Scenario s = ShortPaper();
  s.protocol.calibration_s = 60.0;
  const fs::path d = FreshDir("interrupt");
  std::atomic<bool> stop{false};
  brn::RunOptions o = Options(d, 2);
  o.interrupt = &stop;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    stop = true;
  });
  const auto t0 = std::chrono::steady_clock::now();
  const brn::RunResult r = brn::RunExperiment(s, o);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.join();
  EXPECT_TRUE(r.interrupted);
  EXPECT_FALSE(fs::exists(d / "stage_a.json"));
  EXPECT_FALSE(fs::exists(d / "calib.yaml"));
  EXPECT_EQ(r.tracks_run, 0);
  // Rendering 1,800 frames takes well over 10 s on two threads here; stopping took a frame or two.
  EXPECT_LT(took_s, 10.0);
  fs::remove_all(d);
}

// A shard whose stage A is held by another process that never finishes gives up after
// --wait-stage-a with a message naming the folder, the lock and the option.
TEST(Runner, WaitingForStageATimesOutClearly) {
  const bsc::Scenario s = SyntheticShort(2);
  const fs::path d = FreshDir("stage_a_wait");
  const brs::RunFolder folder = brs::RunFolder::Open(d.string(), s, brs::FolderMode::kJoin);
  const auto held = brs::FileLock::TryAcquire(folder.LockPath("stage_a"));
  ASSERT_TRUE(held.has_value());
  brn::RunOptions o = Options(d, 1);
  o.shard = brs::ParseShard("2/2");
  o.stage_a_wait_s = 0.5;
  const std::string e = ErrorOf([&] { brn::RunExperiment(s, o); });
  EXPECT_NE(e.find("shard 2/2: waited 0.5 s for stage A in " + d.string()), std::string::npos) << e;
  EXPECT_NE(e.find(folder.LockPath("stage_a")), std::string::npos) << e;
  EXPECT_NE(e.find("--wait-stage-a"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d / "tracks" / "track_0001" / "done"));
  fs::remove_all(d);
}
