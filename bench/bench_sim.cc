// Speed of the MuJoCo side of the simulator: raw MuJoCo steps of the rig model, the driver's
// steps, and whole 15 s tracks without rendering (the 44 tracks + calibration of a run must leave
// most of a 60 s budget to rendering).
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include "bacsim/sim/driver.h"
#include "bacsim/sim/motion.h"
#include "bacsim/sim/rig_model.h"

namespace bacsim::sim {
namespace {

// mj_step of the rig model (free body, 3 gyros) with a constant body rate.
void BM_MujocoStep(benchmark::State& state) {
  MujocoModel mj = LoadRigModel(DefaultRigSpec());
  mjModel* m = mj.model();
  mjData* d = mj.data();
  m->opt.timestep = 1.0 / (342.0 * 4);
  m->opt.gravity[2] = 0.0;
  d->qvel[3] = 0.3;
  d->qvel[4] = -0.2;
  d->qvel[5] = 0.5;
  for (auto _ : state) {
    mj_step(m, d);
    benchmark::DoNotOptimize(d->sensordata[0]);
  }
  state.counters["steps/s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MujocoStep);

// mj_forward alone (what the driver calls at each sample instant).
void BM_MujocoForward(benchmark::State& state) {
  MujocoModel mj = LoadRigModel(DefaultRigSpec());
  mjData* d = mj.data();
  d->qvel[3] = 0.3;
  for (auto _ : state) {
    mj_forward(mj.model(), d);
    benchmark::DoNotOptimize(d->sensordata[0]);
  }
  state.counters["calls/s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MujocoForward);

// One 15 s hand-held track at 342 Hz, 4 steps per sample, 30 fps synthetic reference.
// Arg 0: ideal IMUs, 1: the mpu9150 error preset on all three.
void BM_Track15s(benchmark::State& state) {
  RigSpec rig = DefaultRigSpec();
  if (state.range(0) == 1) {
    for (ImuSpec& imu : rig.imus) imu.errors = noise::Preset("mpu9150");
  }
  RigSimulator sim(rig);
  const SimOptions options;
  const Motion motion = MakeMotion(MotionParams{}, rig.screen.distance_m, options.duration_s, 1);
  uint64_t track = 0;
  for (auto _ : state) {
    data::Track tr = sim.Simulate(motion, options, 1, track++);
    benchmark::DoNotOptimize(tr.w_meas.w.data());
  }
  const double steps = options.duration_s * options.imu_rate_hz * options.substeps;
  state.counters["driver steps/s"] = benchmark::Counter(state.iterations() * steps, benchmark::Counter::kIsRate);
  state.counters["tracks/s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Track15s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Building the hand-held motion of a 15 s track (includes the RMS-rate scaling).
void BM_MakeMotion15s(benchmark::State& state) {
  uint64_t seed = 0;
  for (auto _ : state) {
    Motion mo = MakeMotion(MotionParams{}, 0.6, 15.0, seed++);
    benchmark::DoNotOptimize(mo.rotation_terms().data());
  }
}
BENCHMARK(BM_MakeMotion15s)->Unit(benchmark::kMillisecond);

// The one-call path: model compile + motion + simulation.
void BM_SimulateTrack15s(benchmark::State& state) {
  const RigSpec rig = DefaultRigSpec();
  uint64_t track = 0;
  for (auto _ : state) {
    data::Track tr = SimulateTrack(rig, MotionParams{}, SimOptions{}, 1, track++);
    benchmark::DoNotOptimize(tr.w_meas.w.data());
  }
}
BENCHMARK(BM_SimulateTrack15s)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace bacsim::sim

BENCHMARK_MAIN();
