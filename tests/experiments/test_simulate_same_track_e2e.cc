// `bacsim simulate` and `bacsim run` measure a track in one loop: the runner's track simulator
// (runner::Worker::Simulate, which the calibration stage and the track stage call) gives, for the
// same scenario, seed, track and length, exactly the IMU samples (gyro and accelerometer) and
// camera references that `bacsim simulate` writes, for a scored track and for stage A's
// calibration track (the same call as the calibration stage's, one part). Rendered `paper`,
// shortened to 3 s tracks and a 6 s calibration track.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bacsim/data/dataset.h"
#include "bacsim/noise/seed.h"
#include "bacsim/runner/sim_worker.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"
#include "common/temp_path.h"

namespace bsc = bacsim::scenario;
namespace fs = std::filesystem;

namespace {

// The IMU samples and references of a dataset against the runner's track, bit for bit (the
// dataset's numbers are written with 17 digits).
void ExpectSameTrack(const bacsim::data::Track& runner, const bacsim::data::Dataset& ds, const std::string& who) {
  ASSERT_EQ(ds.track.NumImuSamples(), runner.NumImuSamples()) << who;
  ASSERT_EQ(ds.track.NumFrames(), runner.NumFrames()) << who;
  EXPECT_EQ(ds.track.w_meas.w, runner.w_meas.w) << who << ": gyro samples";
  EXPECT_EQ(ds.a_meas, runner.a_meas) << who << ": accelerometer samples";
  EXPECT_EQ(ds.track.w_true.w, runner.w_true.w) << who << ": true rates";
  EXPECT_EQ(ds.track.ref_valid, runner.ref_valid) << who << ": frames measured";
  int valid = 0;
  for (int j = 0; j < runner.NumFrames(); ++j) {
    if (!runner.ref_valid[j]) continue;
    ++valid;
    // Written as a unit quaternion: equal to the rounding of that conversion.
    EXPECT_LT((ds.track.R_w_m_ref[j] - runner.R_w_m_ref[j]).cwiseAbs().maxCoeff(), 1e-12) << who << " frame " << j;
  }
  EXPECT_GT(valid, runner.NumFrames() / 2) << who;
  // The accelerometer sees gravity: not an empty or zero stream.
  EXPECT_GT(runner.a_meas.cwiseAbs().maxCoeff(), 5.0) << who;
}

// Runs argv[0] with argv (no shell: an argument vector), stdout and stderr into log_path; its exit
// status, or -1 if it could not be started or did not exit normally.
int RunProgram(const std::vector<std::string>& argv, const std::string& log_path) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(SimulateSameTrack, SimulateWritesTheRunnersTracks) {
  bsc::Scenario sc = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  sc.seed = 23;
  sc.protocol.aided_s = 2.0;
  sc.protocol.open_loop_s = 1.0;
  sc.protocol.calibration_s = 6.0;
  const fs::path dir = bacsim::testutil::TempPath("bacsim_test_simulate_same_track");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string yaml = (dir / "short.yaml").string();
  bsc::WriteResolvedScenario(sc, yaml);
  const fs::path out = dir / "datasets";
  // The program and its arguments as a vector (no shell), its output into log.txt.
  ASSERT_EQ(
      RunProgram({BACSIM_EXE, "simulate", yaml, "--tracks", "2", "--calibration", "--quiet", "--out", out.string()},
                 (dir / "log.txt").string()),
      0)
      << "bacsim simulate failed; see " << (dir / "log.txt").string();

  const bsc::Scenario loaded = bsc::LoadScenario(yaml);
  const bacsim::sim::TagBoard board = bacsim::sim::MakeTagBoard(loaded.screen);
  const bacsim::sim::ScreenModel screen = bacsim::sim::MakeScreenModel(board, (dir / "board.png").string());
  bacsim::runner::Worker worker(loaded, screen, board, /*truth_dir=*/{});
  std::vector<bacsim::core::Mat3> cov;
  const double track_s = loaded.protocol.aided_s + loaded.protocol.open_loop_s;
  const bacsim::data::Track track1 = worker.Simulate(loaded.motion, track_s, 1, track_s, 1, 0, &cov);
  ExpectSameTrack(track1, bacsim::data::ReadDataset((out / "track_001").string()), "track_001");
  const double calib_s = loaded.protocol.calibration_s;
  const bacsim::data::Track calib =
      worker.Simulate(loaded.calibration_motion, calib_s, bacsim::noise::kCalibrationTrack, calib_s, 1, 0, &cov);
  ExpectSameTrack(calib, bacsim::data::ReadDataset((out / "calibration").string()), "calibration");
  fs::remove_all(dir);
}

}  // namespace
