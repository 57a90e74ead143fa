// Parameter sweeps end to end on the synthetic reference (real simulator, real stage B/C): a bad
// point stops the sweep before anything runs, a sweep is the same whatever the thread count and
// resumes, and shards summarised give the unsharded sweep's tables. The grid alone is tested in
// tests/results/test_sweep_grid.cc.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <set>
#include <sstream>

#include "bacsim/scenario/scenario.h"
#include "bacsim/runner/sweep.h"
#include "bacsim/core/text_io.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace brn = bacsim::runner;
namespace fs = std::filesystem;

namespace {

std::string Slurp(const fs::path& p) { return bacsim::core::ReadTextFile(p.string()); }

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bacsim_test_sweep_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The paper's rig on the synthetic reference with the true calibration and short tracks.
fs::path ShortScenarioFile(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path f = dir / "short.yaml";
  std::ofstream(f) << "base: " << bsc::FindScenarioFile("paper") << "\n"
                   << "camera: {render: false}\n"
                   << "protocol: {tracks: 3, aided_s: 3.0, open_loop_s: 1.0, stage_a: truth}\n";
  return f;
}

std::vector<std::vector<std::string>> CsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::istringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) row.push_back(f);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST(Sweep, ABadPointStopsTheSweepBeforeAnythingRuns) {
  // RunSweep validates the whole grid first: the bad last point stops it before point 0 runs.
  const std::string paper = bsc::FindScenarioFile("paper");
  const fs::path out = FreshDir("bad");
  brn::SweepOptions o;
  o.out_dir = out.string();
  o.progress = false;
  const std::string e =
      ErrorOf([&] { brn::RunSweep(paper, {brs::ParseSweepAxis("camera.pixel_noise_sigma=1,-1")}, o); });
  EXPECT_NE(e.find("camera.pixel_noise_sigma"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Sweep, EndToEndIsThreadCountIndependentAndResumes) {
  const fs::path tmp = FreshDir("e2e");
  const std::string scenario = ShortScenarioFile(tmp).string();
  const std::vector<brs::SweepAxis> axes = {brs::ParseSweepAxis("protocol.bac_window=10,30")};
  brn::SweepOptions o;
  o.progress = false;
  o.out_dir = (tmp / "t1").string();
  o.threads = 1;
  const brn::SweepResult r1 = brn::RunSweep(scenario, axes, o);
  o.out_dir = (tmp / "t2").string();
  o.threads = 2;
  const brn::SweepResult r2 = brn::RunSweep(scenario, axes, o);
  ASSERT_FALSE(r1.interrupted);
  ASSERT_EQ(r1.results.size(), 2u);
  EXPECT_EQ(r1.results[0].run.summary.tracks_included, 3);

  const std::string csv = Slurp(tmp / "t1" / "sweep.csv");
  EXPECT_EQ(csv, Slurp(tmp / "t2" / "sweep.csv"));
  const auto rows = CsvRows(csv);
  ASSERT_FALSE(rows.empty());
  const std::vector<std::string> header = {"point",
                                           "protocol.bac_window",
                                           "method",
                                           "horizon_s",
                                           "mean_rad",
                                           "baseline_mean_rad",
                                           "improvement_pct",
                                           "ci_lo",
                                           "ci_hi",
                                           "p_holm",
                                           "verdict",
                                           "better_up_to_s",
                                           "agreement_all_axes",
                                           "tracks_included"};
  EXPECT_EQ(rows[0], header);
  // 2 points x 12 tested methods (bac, bac2, oracle, imu0-2, then the registered mse_weighted,
  // pruned_ave, noise_weighted and the streaming median_axes, kf_virtual_gyro, bac_online) x the
  // report horizons within 1 s (0.5, 1).
  ASSERT_EQ(rows.size(), 1u + 2 * 12 * 2);
  std::set<std::string> methods;
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), header.size()) << i;
    const int point = (i - 1) / 24;
    EXPECT_EQ(rows[i][0], std::to_string(point));
    EXPECT_EQ(rows[i][1], point == 0 ? "10" : "30");
    EXPECT_TRUE(rows[i][3] == "0.5" || rows[i][3] == "1") << rows[i][3];
    EXPECT_EQ(rows[i][13], "3");
    methods.insert(rows[i][2]);
  }
  EXPECT_EQ(methods,
            (std::set<std::string>{"bac", "bac2", "oracle", "imu0", "imu1", "imu2", "mse_weighted", "pruned_ave",
                                   "noise_weighted", "median_axes", "kf_virtual_gyro", "bac_online"}));
  // The window changes BAC but not the single IMUs.
  EXPECT_EQ(rows[1 + 6 * 2 - 1][4], rows[1 + 24 + 6 * 2 - 1][4]);  // imu2 at 1 s
  for (const char* f : {"sweep.json", "sweep.id", "sweep.grid.json"}) EXPECT_TRUE(fs::exists(tmp / "t1" / f)) << f;
  EXPECT_TRUE(fs::exists(tmp / "t1" / "points" / "00_protocol.bac_window=10" / "summary.json"));
  EXPECT_NE(Slurp(tmp / "t1" / "sweep.json").find("\"resolved_scenario\""), std::string::npos);

  // The same folder again: refused without --resume, kept (every track resumed) with it.
  std::string e = ErrorOf([&] { brn::RunSweep(scenario, axes, o); });
  EXPECT_NE(e.find("--resume"), std::string::npos) << e;
  e = ErrorOf([&] { brn::RunSweep(scenario, {brs::ParseSweepAxis("protocol.bac_window=10,31")}, o); });
  EXPECT_NE(e.find("different sweep"), std::string::npos) << e;
  o.resume = true;
  fs::remove_all(tmp / "t2" / "points" / "01_protocol.bac_window=30" / "tracks" / "track_0002");
  const brn::SweepResult rr = brn::RunSweep(scenario, axes, o);
  EXPECT_EQ(rr.results[0].run.tracks_resumed, 3);
  EXPECT_EQ(rr.results[1].run.tracks_resumed, 2);
  EXPECT_EQ(rr.results[1].run.tracks_run, 1);
  EXPECT_EQ(Slurp(tmp / "t2" / "sweep.csv"), csv);
  fs::remove_all(tmp);
}

// A sweep split into shards (points x shards) and summarised gives the unsharded sweep's table.
TEST(Sweep, ShardsSummarisedEqualTheUnshardedSweep) {
  const fs::path tmp = FreshDir("shards");
  const std::string scenario = ShortScenarioFile(tmp).string();
  const std::vector<brs::SweepAxis> axes = {brs::ParseSweepAxis("protocol.bac_window=10,30")};
  brn::SweepOptions o;
  o.progress = false;
  o.threads = 1;
  o.out_dir = (tmp / "whole").string();
  const brn::SweepResult whole = brn::RunSweep(scenario, axes, o);
  ASSERT_TRUE(whole.summarized);
  o.out_dir = (tmp / "sharded").string();
  for (const char* k : {"1/2", "2/2"}) {
    o.shard = brs::ParseShard(k);
    const brn::SweepResult r = brn::RunSweep(scenario, axes, o);
    EXPECT_FALSE(r.summarized) << k;
  }
  EXPECT_FALSE(fs::exists(tmp / "sharded" / "sweep.csv"));
  fs::remove_all(tmp / "sharded" / "points" / "01_protocol.bac_window=30" / "tracks" / "track_0001");
  const std::string e = ErrorOf([&] { brs::SummarizeSweep((tmp / "sharded").string(), false, 2); });
  EXPECT_NE(e.find("points/01_protocol.bac_window=30: track_0001"), std::string::npos) << e;
  o.shard = brs::ParseShard("2/2");
  brn::RunSweep(scenario, axes, o);
  ASSERT_TRUE(brs::IsSweepFolder((tmp / "sharded").string()));
  brs::SummarizeSweep((tmp / "sharded").string(), false, 2);
  EXPECT_EQ(Slurp(tmp / "whole" / "sweep.csv"), Slurp(tmp / "sharded" / "sweep.csv"));
  for (const char* p : {"00_protocol.bac_window=10", "01_protocol.bac_window=30"})
    EXPECT_EQ(Slurp(tmp / "whole" / "points" / p / "summary.json"),
              Slurp(tmp / "sharded" / "points" / p / "summary.json"));
  fs::remove_all(tmp);
}
