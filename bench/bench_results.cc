// Speed of the experiment statistics and result files at the paper's protocol size: 44 tracks,
// 7 methods, open-loop errors at every 342 Hz sample over 5 s (1711 horizons); and of the report
// (make_report.py, the runner's last stage) on a folder shaped as a `paper` run's.
#include <benchmark/benchmark.h>
#include <spawn.h>
#include <sys/resource.h>
#include <fcntl.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

#include "bacsim/results/results.h"

namespace {

using namespace bacsim::results;

std::vector<TrackScores> PaperSizedTracks() {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> grid;
  for (int k = 0; k <= 1710; ++k) grid.push_back(k / 342.0);
  std::vector<TrackScores> tracks(44);
  for (int i = 0; i < 44; ++i) {
    tracks[i].track = i;
    tracks[i].horizons_s = grid;
    for (const char* m : {"ave", "bac", "bac2", "oracle", "imu0", "imu1", "imu2"}) {
      for (double h : grid) tracks[i].angle_rad[m].push_back(std::abs(1e-3 * h * (1 + 0.1 * normal(rng))));
    }
    tracks[i].bac_imu = {{0, 1, 2}};
    tracks[i].oracle_imu = {{0, 1, 1}};
  }
  return tracks;
}

void BM_ComputeSummary(benchmark::State& state) {
  const auto tracks = PaperSizedTracks();
  SummaryOptions o;
  o.bootstrap = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(ComputeSummary(tracks, o));
}
BENCHMARK(BM_ComputeSummary)->Arg(2000)->Unit(benchmark::kMillisecond);

void BM_WriteReadResultFolder(benchmark::State& state) {
  const auto tracks = PaperSizedTracks();
  const std::string dir = (std::filesystem::temp_directory_path() / "bacsim_bench_results").string();
  for (auto _ : state) {
    WriteResultFolder(dir, tracks);
    benchmark::DoNotOptimize(ReadResultFolder(dir));
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteReadResultFolder)->Unit(benchmark::kMillisecond);

void BM_Wilcoxon44(benchmark::State& state) {
  std::vector<double> d(44);
  for (int i = 0; i < 44; ++i) d[i] = std::sin(1.0 + i);
  for (auto _ : state) benchmark::DoNotOptimize(WilcoxonSignedRank(d));
}
BENCHMARK(BM_Wilcoxon44);

// A result folder shaped as a `paper` run's (44 tracks; horizons every 0.05 s to 5 s; the 9
// methods of the paper scenario; a typical track of 10 s aided at 30 fps and 5 s open loop).
std::string PaperShapedRunFolder() {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> grid;
  for (int k = 0; k <= 100; ++k) grid.push_back(0.05 * k);
  std::vector<TrackScores> tracks(44);
  for (int i = 0; i < 44; ++i) {
    tracks[i].track = i;
    tracks[i].horizons_s = grid;
    for (const char* m : {"ave", "bac", "bac2", "oracle", "imu0", "imu1", "imu2", "mse_weighted", "pruned_ave"})
      for (double h : grid) tracks[i].angle_rad[m].push_back(std::abs(1e-3 * h * (1 + 0.3 * normal(rng))));
    tracks[i].bac_imu = {{i % 3, (i + 1) % 3, 2}};
    tracks[i].oracle_imu = {{i % 3, 1, 2}};
    tracks[i].bac_condition = 1.5 + 0.01 * i;
  }
  const std::string dir = (std::filesystem::temp_directory_path() / "bacsim_bench_report").string();
  std::filesystem::remove_all(dir);
  WriteResultFolder(dir, tracks);
  WriteSummaryJson(dir + "/summary.json", ComputeSummary(tracks, SummaryOptions{}),
                   {{"scenario", "paper-shaped"}, {"seed", "2"}, {"typical_track", "0"}});
  std::vector<TypicalTrackRow> rows;
  for (int q = 0; q <= 300; ++q)
    for (int imu = 0; imu < 3; ++imu)
      for (const char* a : {"x", "y", "z"})
        rows.push_back({q / 30.0, "aided", "e_imu" + std::to_string(imu) + "_" + a, 1e-3 * normal(rng)});
  for (const char* a : {"x", "y", "z"}) rows.push_back({10.0, "aided", std::string("bac_chosen_") + a, 1.0});
  for (const char* m : {"ave", "bac", "bac2", "oracle", "imu0", "imu1", "imu2", "mse_weighted", "pruned_ave"})
    for (double h : grid) rows.push_back({10.0 + h, "open_loop", std::string(m) + "_angle", 1e-3 * h});
  WriteTypicalTrackCsv(dir + "/typical_track.csv", rows);
  return dir;
}

// The report drawn from the folder, a whole python3 process per iteration as `bacsim run` starts
// it. Manual time: its wall time; counter cpu_s: its user + system time (the budget).
void BM_Report(benchmark::State& state) {
  const std::string dir = PaperShapedRunFolder();
  std::vector<std::string> argv = {BACSIM_PYTHON3, BACSIM_REPORT_SCRIPT, dir};
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  double cpu_s = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    posix_spawn_file_actions_t quiet;  // the report's "written to" line
    posix_spawn_file_actions_init(&quiet);
    posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    if (posix_spawnp(&pid, args[0], &quiet, nullptr, args.data(), environ) != 0)
      throw std::runtime_error(std::string("cannot start ") + args[0]);
    posix_spawn_file_actions_destroy(&quiet);
    int status = 0;
    rusage u{};
    wait4(pid, &status, 0, &u);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError("make_report.py failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpu_s += static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  state.counters["cpu_s"] = benchmark::Counter(cpu_s / std::max<double>(1.0, static_cast<double>(state.iterations())));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Report)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
