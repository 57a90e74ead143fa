// bacsim simulate SCENARIO --out DIR [--tracks N] [--seed S] [--frames] [--calibration] [--epoch-ns E] [--quiet]
// Writes simulated tracks of a scenario as EuRoC/ASL datasets (data/dataset.h), one folder per
// track, with the truth beside the measurements and the true calibration as Kalibr writes it.
// Each track comes from the runner's track simulator (runner::Worker::Simulate: physics, camera,
// the noise stage's gyro and accelerometer), the one `bacsim run` calls; this file parses the
// options and writes the datasets.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "bacsim/data/dataset.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/noise/seed.h"
#include "bacsim/runner/progress.h"
#include "bacsim/runner/runner.h"
#include "bacsim/runner/sim_worker.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/sim/tag_board.h"
#include "commands.h"
#include "programs.h"
#include "usage.h"

namespace bacsim::cli {
namespace {

namespace fs = std::filesystem;

// The same seed streams as `bacsim run`: track k of a run and of `simulate` draw the same motion,
// camera noise and IMU errors (a run's scored track is 50 ms longer, see docs/architecture.md), and
// the calibration track is stage A's.
using noise::kCalibrationTrack;

struct SimulateArgs {
  std::string scenario;
  std::string out;
  int tracks = 1;
  long long seed = -1;
  bool frames = false;
  bool calibration = false;
  long long epoch_ns = data::kDefaultEpochNs;
  bool force = false;
  bool quiet = false;
};

// One dataset to write: the track's motion, length, stream id and folder.
struct TrackPlan {
  const sim::MotionParams& motion;
  double duration_s;
  uint64_t track_id;
  fs::path dir;
};

// The rig as the dataset states it: the IMU sensors' densities and the accelerometers' models.
data::DatasetRig DatasetRigWithNoise(const sim::RigSpec& rig) {
  data::DatasetRig drig = sim::DatasetRigOf(rig);
  for (size_t i = 0; i < rig.imus.size(); ++i) {
    const noise::ImuErrorParams& e = rig.imus[i].errors;
    const fusion::ImuNoiseDensities d = runner::DensitiesOf(e);
    drig.imus[i].gyroscope_noise_density = d.noise_density;
    drig.imus[i].gyroscope_random_walk = d.bias_random_walk;
    drig.imus[i].accelerometer_noise_density = e.accel.noise_density.maxCoeff();
    drig.imus[i].accelerometer_random_walk = e.accel.random_walk.maxCoeff();
    drig.imus[i].accelerometer_C = e.accel.C;
    drig.imus[i].g_sensitivity = e.g_sensitivity;
  }
  return drig;
}

// The dataset's options for a simulated track: its accelerometer streams (moved out of *track) and
// its reference's covariance (rendered: per frame; synthetic: the scenario's sigma).
data::DatasetWriteOptions WriteOptionsOf(const scenario::Scenario& sc, const SimulateArgs& args, uint64_t track_id,
                                         data::Track* track, std::vector<core::Mat3> cov) {
  data::DatasetWriteOptions w;
  w.imu_rate_hz = sc.imu_rate_hz;
  w.seed = sc.seed;
  w.track = track_id;
  w.epoch_ns = args.epoch_ns;
  w.frames = args.frames;
  if (sc.camera.render) {
    w.ref_cov = std::move(cov);
  } else {
    // Synthetic reference: truth * Exp(n), n ~ N(0, sigma^2) per axis.
    w.ref_sigma_rad = sc.camera.synthetic_noise_deg * M_PI / 180.0;
    w.ref_source = "camera (synthetic)";
  }
  w.a_meas = std::move(track->a_meas);
  w.a_bias = std::move(track->a_bias);
  return w;
}

// The summary line of a written track: samples, frames measured, time, and the time offset the
// cross-correlation of angular speeds finds.
std::string SummaryLine(const data::Track& track, const fs::path& dir, double sim_s, int valid) {
  char line[256];
  std::string sync = "time offset not estimated";
  try {
    const data::TimeOffsetEstimate est =
        data::EstimateTimeOffset(track.t_cam_s, track.R_w_m_ref, track.ref_valid, track.w_meas);
    std::snprintf(line, sizeof(line), "time offset %+.2f ms (true %+.2f ms)", 1e3 * est.offset_s,
                  1e3 * track.time_offset_s);
    sync = line;
  } catch (const std::invalid_argument& e) {
    sync = std::string("time offset not estimated: ") + e.what();
  }
  std::snprintf(line, sizeof(line), "%s: %d IMU samples, %d/%d frames measured, %.2f s; ", dir.string().c_str(),
                track.NumImuSamples(), valid, track.NumFrames(), sim_s);
  return line + sync;
}

// Simulates one track into dir by the runner's track simulator, every frame measured; returns a
// line for the summary.
std::string WriteTrack(const scenario::Scenario& sc, const SimulateArgs& args, runner::Worker* worker,
                       const TrackPlan& plan, const fs::path& dir, const std::atomic<bool>* interrupt,
                       int* frames_measured) {
  data::PrepareDatasetDir(dir.string(), args.frames);
  runner::FrameMeasured write_frame;
  if (args.frames)
    write_frame = [&](const sim::CameraFrame& f, const sim::CameraReference& camera) {
      camera.WriteFramePng(data::FramePath(dir.string(), f.t_stamp_s, args.epoch_ns));
    };
  std::vector<core::Mat3> cov;
  const auto t0 = std::chrono::steady_clock::now();
  data::Track track = worker->Simulate(plan.motion, plan.duration_s, plan.track_id, plan.duration_s, 1, 0, &cov,
                                       interrupt, write_frame);
  const double sim_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const data::DatasetWriteOptions w = WriteOptionsOf(sc, args, plan.track_id, &track, std::move(cov));
  data::WriteDataset(dir.string(), track, DatasetRigWithNoise(worker->rig()), w);
  int valid = 0;
  for (bool v : track.ref_valid) valid += v ? 1 : 0;
  *frames_measured = valid;
  return SummaryLine(track, dir, sim_s, valid);
}

// A track is written whole or not at all: into <dir>.partial/, renamed to dir when complete; on
// any failure (a full disk, Ctrl-C, a refused value) the partial folder is removed and dir left as
// it was. A <dir>.partial/ left by a killed process is removed first.
std::string WriteOne(const scenario::Scenario& sc, const SimulateArgs& args, runner::Worker* worker,
                     const TrackPlan& plan, const std::atomic<bool>* interrupt, int* frames_measured) {
  const fs::path& dir = plan.dir;
  const fs::path partial = dir.string() + ".partial";
  std::error_code ec;
  fs::remove_all(partial, ec);
  std::string line;
  try {
    line = WriteTrack(sc, args, worker, plan, partial, interrupt, frames_measured);
    if (fs::exists(fs::symlink_status(dir, ec))) fs::remove_all(dir);  // --force: the old track replaced
    fs::rename(partial, dir);
  } catch (...) {
    fs::remove_all(partial, ec);
    throw;
  }
  // The line names the track's folder, not the partial one it was written in.
  const std::string from = partial.string(), to = dir.string();
  for (size_t at = 0; (at = line.find(from, at)) != std::string::npos; at += to.size())
    line.replace(at, from.size(), to);
  return line;
}

// The datasets a call writes: the calibration track first (--calibration), then track_000, ...
std::vector<TrackPlan> PlanTracks(const scenario::Scenario& sc, const SimulateArgs& args, const fs::path& out) {
  std::vector<TrackPlan> plans;
  if (args.calibration)
    plans.push_back({sc.calibration_motion, sc.protocol.calibration_s, kCalibrationTrack, out / "calibration"});
  const double duration_s = sc.protocol.aided_s + sc.protocol.open_loop_s;
  for (int k = 0; k < args.tracks; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "track_%03d", k);
    plans.push_back({sc.motion, duration_s, static_cast<uint64_t>(k), out / name});
  }
  return plans;
}

// A dataset without a single reference frame cannot be calibrated or fused: written (it is what
// the scenario asks for, and shows what the camera saw), but not a success.
void RefuseFramelessTracks(const scenario::Scenario& sc, const std::vector<std::string>& no_frames) {
  if (no_frames.empty()) return;
  std::string list;
  for (const auto& n : no_frames) list += (list.empty() ? "" : ", ") + n;
  throw std::runtime_error("the camera measured no frame in " + list +
                           " (the tag board is not in view, too "
                           "small or too blurred: check camera and screen in " +
                           sc.source_file + "); such a dataset has no reference for calibrate or fuse");
}

void RunSimulate(const SimulateArgs& args) {
  scenario::Scenario sc = scenario::LoadScenario(scenario::FindScenarioFile(args.scenario));
  if (args.seed >= 0) sc.seed = static_cast<uint64_t>(args.seed);
  if (args.frames && !sc.camera.render)
    throw std::invalid_argument("--frames needs a rendered camera (camera.render: true in " + sc.source_file + ")");
  const fs::path out(args.out);
  RequireEmptyFolder(out.string(), args.force, "--out");
  data::PrepareOutputDir(out.string());
  scenario::WriteResolvedScenario(sc, (out / "scenario.resolved.yaml").string());
  const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
  const sim::ScreenModel screen = sim::MakeScreenModel(board, (out / "tag_board.png").string());
  runner::Worker worker(sc, screen, board, /*truth_dir=*/{}, /*whole_frame=*/args.frames);  // written frames are whole
  // Ctrl-C stops after the track under way is abandoned: its folder is removed, the finished
  // ones are kept, exit status 130.
  const std::atomic<bool>* interrupt = CatchInterrupts();
  const std::vector<TrackPlan> plans = PlanTracks(sc, args, out);
  runner::Progress progress(!args.quiet, "simulate: tracks written", static_cast<int>(plans.size()), 0);
  std::vector<std::string> no_frames;  // tracks whose camera measured no frame
  bool finished = true;
  int written = 0;
  for (size_t q = 0; finished && q < plans.size(); ++q) {
    const TrackPlan& plan = plans[q];
    try {
      int measured = 0;
      std::cout << WriteOne(sc, args, &worker, plan, interrupt, &measured) << std::endl;
      progress.Step();
      if (sc.camera.render && measured == 0) no_frames.push_back(plan.dir.filename().string());
    } catch (const runner::Interrupted&) {  // WriteOne removed the track under way
      finished = false;
    }
    finished = finished && !interrupt->load();
    if (plan.track_id != kCalibrationTrack && (finished || fs::exists(plan.dir))) ++written;
  }
  if (!finished) {
    std::cerr << "bacsim simulate: interrupted: " << written << " finished track(s) kept in " << out.string()
              << ", the track under way removed\n";
    SetExitCode(130);
    return;
  }
  std::cout << "wrote " << args.tracks << " track(s) of scenario '" << sc.name << "' (seed " << sc.seed << ") to "
            << out.string() << "\n";
  RefuseFramelessTracks(sc, no_frames);
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand("simulate",
                                     "Simulate tracks of a scenario and write them as EuRoC/ASL datasets (measured "
                                     "and true rates, ground truth, camera-derived orientations, TUM files)");
  cmd->add_option("scenario", args->scenario, "scenario YAML file, or the name of a shipped one (paper, white, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--out", args->out, "output folder (track_000/, track_001/, ... inside)")->required();
  AddTracksOption(cmd, &args->tracks, "number of tracks (default 1)");
  AddSeedOption(cmd, &args->seed);
  cmd->add_flag("--force", args->force, "write into --out even when it is not empty (files are overwritten)");
  cmd->add_flag("--frames", args->frames, "write the rendered PNG frames to cam0/data/ (needs camera.render: true)");
  cmd->add_flag("--calibration", args->calibration, "also write the stage-A calibration track to calibration/");
  cmd->add_flag("--quiet", args->quiet, "no progress display");
  cmd->add_option("--epoch-ns", args->epoch_ns,
                  "absolute timestamp [ns] of t = 0 (default 1.7e18, Nov 2023; stamps under 1 s "
                  "are refused, as Kalibr's bag creator does)")
      ->check(WholeNumber(1000000000LL, 4000000000000000000LL, "ns"));
  cmd->callback([args]() { RunSimulate(*args); });
}

namespace {
const bool kRegistered = RegisterSubcommand(50, RegisterSimulateCommand);
}  // namespace

}  // namespace bacsim::cli
