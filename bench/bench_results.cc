// Speed of the experiment statistics and result files at the paper's protocol size: 44 tracks,
// 7 methods, open-loop errors at every 342 Hz sample over 5 s (1711 horizons).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include "bacsim/experiments/results.h"

namespace {

using namespace bacsim::experiments;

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

}  // namespace

BENCHMARK_MAIN();
