// Benchmarks of the fusion core's hot paths: Exp, one integration step, and one open-loop step of
// AVE and BAC with N = 3, and the online BAC per IMU sample. Run: build/bench/bench_fusion
#include <benchmark/benchmark.h>

#include <random>

#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/online_bac.h"
#include "bacsim/fusion/open_loop.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {
constexpr int kSamples = 4096;
constexpr double kDt = 1.0 / 342.0;

std::vector<bc::Vec3> RandomRates(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<bc::Vec3> w(n);
  for (auto& v : w) v = bc::Vec3(g(rng), g(rng), g(rng));
  return w;
}

std::vector<bf::GyroCalibration> ThreeImus() {
  std::vector<bf::GyroCalibration> c(3);
  c[1].R_m_i = bc::Exp(bc::Vec3(0.05, -0.03, 0.02));
  c[2].R_m_i = bc::Exp(bc::Vec3(-0.02, 0.04, -0.05));
  c[1].C(1, 0) = 1e-3;
  c[2].C(0, 0) = 1.002;
  return c;
}

bf::MultiImuSeries Series3() {
  bf::MultiImuSeries s;
  s.w.resize(9, kSamples);
  const auto w = RandomRates(3 * kSamples, 7);
  for (int k = 0; k < kSamples; ++k) {
    s.t_s.push_back(k * kDt);
    for (int i = 0; i < 3; ++i) s.w.block<3, 1>(3 * i, k) = w[3 * k + i];
  }
  return s;
}
}  // namespace

static void BM_Exp(benchmark::State& state) {
  const auto w = RandomRates(kSamples, 1);
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bc::Exp(w[k++ & (kSamples - 1)] * kDt));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Exp);

// The bare step R = R * Exp(w dt) that the fused steps are compared with.
static void BM_IntegrateStep(benchmark::State& state) {
  const auto w = RandomRates(kSamples, 2);
  bc::Mat3 R = bc::Mat3::Identity();
  size_t k = 0;
  for (auto _ : state) {
    R = bf::IntegrateStep(R, w[k++ & (kSamples - 1)], kDt);
    benchmark::DoNotOptimize(R);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IntegrateStep);

static void RunFusedSteps(benchmark::State& state, const bf::LinearFusion& f) {
  const auto s = Series3();
  bc::Mat3 R = bc::Mat3::Identity();
  Eigen::Index k = 0;
  for (auto _ : state) {
    R = bf::IntegrateStep(R, f.Apply(s.w.col(k)), kDt);
    k = (k + 1) & (kSamples - 1);
    benchmark::DoNotOptimize(R);
  }
  state.SetItemsProcessed(state.iterations());
}

static void BM_OpenLoopStepAve3(benchmark::State& state) {
  const auto calibs = ThreeImus();
  RunFusedSteps(state, bf::MakeAve(calibs, std::vector<bc::Vec3>(3, bc::Vec3(1e-3, 0, 0))));
}
BENCHMARK(BM_OpenLoopStepAve3);

static void BM_OpenLoopStepBac3(benchmark::State& state) {
  const auto calibs = ThreeImus();
  Eigen::MatrixXd mse(3, 3);
  mse << 1, 2, 3, 3, 1, 2, 2, 3, 1;
  const auto choice = bf::ChooseBestAxes(mse, calibs);
  RunFusedSteps(state, bf::MakeBac(choice, calibs, std::vector<bc::Vec3>(3, bc::Vec3(1e-3, 0, 0))));
}
BENCHMARK(BM_OpenLoopStepBac3);

// The whole open-loop evaluation (integration + error against truth) per sample; range(0) = 1
// uses the linear hold of instantaneous samples (the runner's default), 0 the paper's eq. (9).
static void BM_EvaluateOpenLoopBac3(benchmark::State& state) {
  const auto hold = state.range(0) ? bf::RateHold::kLinear : bf::RateHold::kZeroOrder;
  const auto calibs = ThreeImus();
  Eigen::MatrixXd mse(3, 3);
  mse << 1, 2, 3, 3, 1, 2, 2, 3, 1;
  const auto f = bf::MakeBac(bf::ChooseBestAxes(mse, calibs), calibs, std::vector<bc::Vec3>(3, bc::Vec3::Zero()));
  const auto s = Series3();
  const std::vector<bc::Mat3> truth(kSamples, bc::Mat3::Identity());
  for (auto _ : state) benchmark::DoNotOptimize(bf::EvaluateOpenLoop(f, bc::Mat3::Identity(), s, truth, hold));
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_EvaluateOpenLoopBac3)->Arg(0)->Arg(1);

// Online BAC (online_bac.h) per multi-IMU sample (N = 3, 342 Hz) with a reference frame every
// 11.4 samples (30 Hz) arriving 3 samples late: trackers, window, re-selection and the fused rate;
// range(0) = 1 also asks for the fused orientation after every sample. Items = samples of all N
// IMUs together.
static void BM_OnlineBac3(benchmark::State& state) {
  const bool orientation = state.range(0) != 0;
  const auto calibs = ThreeImus();
  const auto s = Series3();
  bf::OnlineBacOptions opt;
  bf::OnlineBac online(calibs, std::vector<bc::Vec3>(3, bc::Vec3(1e-3, 0, 0)), opt);
  const auto jitter = RandomRates(64, 9);
  Eigen::Index k = 0;
  double t = 0.0, t_next_ref = 0.0;
  int64_t i = 0;
  for (auto _ : state) {
    online.AddImu(t, s.w.col(k));
    if (t >= t_next_ref + 3 * kDt) {
      online.AddReference(t_next_ref, bc::Exp(1e-3 * jitter[i++ & 63]));
      t_next_ref += 1.0 / 30.0;
    }
    benchmark::DoNotOptimize(online.Rate());
    if (orientation && online.FramesSeen() > 0) benchmark::DoNotOptimize(online.Orientation());
    k = (k + 1) & (kSamples - 1);
    t += kDt;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OnlineBac3)->Arg(0)->Arg(1);

BENCHMARK_MAIN();
