// Speed of the gyro error model: samples per second of one IMU with every term of the MPU-9150
// preset plus the paper scenario's systematic errors, with white noise only, and of the batch
// SimulateGyros for three IMUs, and of the noise stage MeasureTrack (gyro and accelerometer) for
// three IMUs. Run: build/bench/bench_noise
#include <benchmark/benchmark.h>

#include "bacsim/noise/gyro_simulator.h"
#include "bacsim/noise/measure_track.h"

namespace bn = bacsim::noise;

namespace {
constexpr double kRateHz = 342.0;

bn::ImuErrorParams FullModel() {
  bn::ImuErrorParams p = bn::Preset("mpu9150");
  p.C = bn::CFromScaleAndCrossAxis(bn::Vec3(0.011, -0.007, 0.014), bn::Vec3(0.006, -0.004, 0.009));
  p.temperature.ramp_degc_per_s = 0.004;
  p.temperature.amplitude_degc = 0.3;
  p.scale_drift.sigma = bn::Vec3(0.0015, 0.005, 0.002);
  p.scale_drift.tau_s = bn::Vec3::Constant(30.0);
  p.bias_drift.sigma = bn::Vec3(3e-4, 9e-4, 4e-4);
  p.bias_drift.tau_s = bn::Vec3::Constant(20.0);
  p.scale_regime.sigma = bn::Vec3(0.001, 0.003, 0.0015);
  p.bias_regime.sigma = bn::Vec3(2e-4, 6e-4, 3e-4);
  p.schedule = {{5.0, bn::Vec3(0, 1e-3, 0), bn::Vec3::Zero()}};
  return p;
}

void RunOne(benchmark::State& state, const bn::ImuErrorParams& p) {
  bn::GyroSimulator sim(p, kRateHz, {1, 0, 0});
  const bn::Vec3 w(0.3, -0.2, 0.5), f(0.0, -9.81, 0.0);
  long long k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.Measure(k / kRateHz, w, f));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
}  // namespace

static void BM_MeasureFullModel(benchmark::State& state) { RunOne(state, FullModel()); }
BENCHMARK(BM_MeasureFullModel);

static void BM_MeasureWhiteOnly(benchmark::State& state) {
  bn::ImuErrorParams p;
  p.gyroscope_noise_density = bn::Vec3::Constant(8.73e-5);
  RunOne(state, p);
}
BENCHMARK(BM_MeasureWhiteOnly);

// One 15 s track of three IMUs (5130 samples each) through SimulateGyros; items = IMU samples.
static void BM_SimulateGyrosTrack(benchmark::State& state) {
  const int K = 15 * 342;
  bacsim::fusion::MultiImuSeries truth;
  truth.w = Eigen::MatrixXd::Constant(9, K, 0.2);
  for (int k = 0; k < K; ++k) truth.t_s.push_back(k / kRateHz);
  const std::vector<bn::ImuErrorParams> ps(3, FullModel());
  std::uint64_t track = 0;
  for (auto _ : state) benchmark::DoNotOptimize(bn::SimulateGyros(ps, kRateHz, 1, track++, truth));
  state.SetItemsProcessed(state.iterations() * 3 * K);
}
BENCHMARK(BM_SimulateGyrosTrack);

// The same track through the noise stage (MeasureTrack): gyro and accelerometer, as the runner
// and `simulate` measure every track; items = IMU samples.
static void BM_MeasureTrack(benchmark::State& state) {
  const int K = 15 * 342;
  bacsim::fusion::MultiImuSeries truth;
  truth.w = Eigen::MatrixXd::Constant(9, K, 0.2);
  for (int k = 0; k < K; ++k) truth.t_s.push_back(k / kRateHz);
  const Eigen::MatrixXd f = Eigen::MatrixXd::Constant(9, K, 3.0);
  const std::vector<bn::ImuErrorParams> ps(3, FullModel());
  std::uint64_t track = 0;
  for (auto _ : state) benchmark::DoNotOptimize(bn::MeasureTrack(ps, kRateHz, 1, track++, truth, f));
  state.SetItemsProcessed(state.iterations() * 3 * K);
}
BENCHMARK(BM_MeasureTrack);

BENCHMARK_MAIN();
