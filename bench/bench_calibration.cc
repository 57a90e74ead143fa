// Benchmarks of stage A (calibration) and stage B (bias tracking) on synthetic data of three IMUs
// at 342 Hz with 30 fps references of 0.05 deg noise (tests/fusion/calibration_synthetic.h).
// Targets (2-core machine): stage A on a 60 s track within 10 s, stage B on a 10 s window within
// 0.5 s. Counters: LM iterations and final cost summed over the IMUs, and the largest R_m_i error.
// BM_TrackStageB and BM_TrackStageC: the runner's stages B and C of one track of the paper's
// protocol (fusion::FuseTrack, one thread), each timed by FuseTrack's own stage clocks, the ones
// the runner's timings.json sums as tracks_stage_b and tracks_stage_c.
// Run: build/bench/bench_calibration
#include <benchmark/benchmark.h>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/track_fusion.h"
#include "calibration_synthetic.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;
namespace syn = bacsim::fusion::synthetic;

namespace {

syn::Data MakeData(double duration_s, int num_imus) {
  syn::Scenario sc;
  sc.duration_s = duration_s;
  sc.imus = syn::ThreeImus();
  sc.imus.resize(num_imus);
  sc.ref_sigma_rad = 0.05 * syn::kDeg;
  sc.seed = 42;
  return syn::Generate(sc);
}

void ReportA(benchmark::State& state, const bf::StageAResult& res, const syn::Data& d) {
  double cost = 0.0, iters = 0.0, err_deg = 0.0;
  const auto truth = syn::ThreeImus();
  for (size_t i = 0; i < res.imus.size(); ++i) {
    cost += res.imus[i].final_cost;
    iters += res.imus[i].iterations;
    err_deg = std::max(err_deg, bc::AngleBetween(res.calibs[i].R_m_i, truth[i].calib.R_m_i) / syn::kDeg);
  }
  state.counters["iterations"] = iters;
  state.counters["final_cost"] = cost;
  state.counters["max_R_err_deg"] = err_deg;
  state.counters["warnings"] = static_cast<double>(res.warnings.size());
  state.counters["refs"] = static_cast<double>(d.refs.size());
}

// Args: track length [s], state rate (0 per reference, 1 per IMU sample), threads (0 = auto).
void BM_StageA(benchmark::State& state) {
  const syn::Data d = MakeData(static_cast<double>(state.range(0)), 3);
  bf::StageAOptions opts;
  opts.solve.state_rate = state.range(1) == 0 ? bf::StateRate::kPerReference : bf::StateRate::kPerImuSample;
  opts.solve.num_threads = static_cast<int>(state.range(2));
  bf::StageAResult res;
  for (auto _ : state) res = bf::CalibrateStageA(d.series, d.refs, {bf::ImuNoiseDensities{}}, opts);
  ReportA(state, res, d);
}
BENCHMARK(BM_StageA)
    ->ArgNames({"track_s", "per_sample", "threads"})
    ->Args({60, 0, 0})
    ->Args({60, 0, 1})
    ->Args({10, 0, 0})
    ->Args({10, 1, 0})
    ->Args({60, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// Stage B on a window of track_s seconds with the true calibration.
void BM_StageB(benchmark::State& state) {
  const syn::Data d = MakeData(static_cast<double>(state.range(0)), 3);
  std::vector<bf::GyroCalibration> calibs;
  for (const auto& m : syn::ThreeImus()) calibs.push_back(m.calib);
  bf::StageBOptions opts;
  opts.solve.state_rate = state.range(1) == 0 ? bf::StateRate::kPerReference : bf::StateRate::kPerImuSample;
  bf::StageBResult res;
  for (auto _ : state) res = bf::TrackStageB(d.series, d.refs, calibs, {bf::ImuNoiseDensities{}}, opts);
  double cost = 0.0, iters = 0.0;
  for (const auto& m : res.imus) {
    cost += m.final_cost;
    iters += m.iterations;
  }
  state.counters["iterations"] = iters;
  state.counters["final_cost"] = cost;
}
BENCHMARK(BM_StageB)
    ->ArgNames({"track_s", "per_sample"})
    ->Args({10, 0})
    ->Args({10, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

// One track of the paper's protocol as the runner fuses it: 10 s aided (references every 1/30 s),
// 5 s open loop scored against the truth, three IMUs at 342 Hz with the true calibration.
// Manual time: the stage's wall time as FuseTrack's clock measures it; counter cpu_ms: its CPU time.
void FuseTrackStage(benchmark::State& state, bool stage_c) {
  const double aided_s = bf::kDefaultAidedS, open_loop_s = bf::kDefaultOpenLoopS;
  syn::Scenario sc;
  sc.duration_s = aided_s + open_loop_s + 0.05;
  sc.imus = syn::ThreeImus();
  sc.ref_sigma_rad = 0.05 * syn::kDeg;
  sc.seed = 42;
  syn::Data d = syn::Generate(sc);
  std::vector<bf::OrientationReference> refs;
  for (const auto& r : d.refs)
    if (r.t_s <= aided_s) refs.push_back(r);
  std::vector<bc::Mat3> truth;
  for (double t : d.series.t_s) truth.push_back(sc.motion.R(t));
  std::vector<bf::GyroCalibration> calibs;
  for (const auto& m : sc.imus) calibs.push_back(m.calib);
  const std::vector<bf::ImuNoiseDensities> densities(calibs.size());
  bf::TrackFusionOptions opt;
  opt.aided_end_s = aided_s;
  opt.open_loop_s = open_loop_s;
  double cpu_s = 0.0;
  for (auto _ : state) {
    const bf::TrackFusionResult r = bf::FuseTrack(d.series, truth, refs, calibs, densities, opt);
    const bf::StageClock& clock = stage_c ? r.stage_c_time : r.stage_b_time;
    state.SetIterationTime(clock.wall_s);
    cpu_s += clock.cpu_s;
    benchmark::DoNotOptimize(r.stage_c.angle_rad);
  }
  state.counters["cpu_ms"] = benchmark::Counter(1e3 * cpu_s / static_cast<double>(state.iterations()));
}

void BM_TrackStageB(benchmark::State& state) { FuseTrackStage(state, false); }
BENCHMARK(BM_TrackStageB)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_TrackStageC(benchmark::State& state) { FuseTrackStage(state, true); }
BENCHMARK(BM_TrackStageC)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
