// bacsim simulate SCENARIO --out DIR [--tracks N] [--seed S] [--frames] [--calibration]
// Writes simulated tracks of a scenario as EuRoC/ASL datasets (data/dataset.h), one folder per
// track, with the truth beside the measurements.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "bacsim/experiments/runner.h"
#include "bacsim/experiments/scenario.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/data/dataset.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/data/time_sync.h"
#include "commands.h"

namespace bacsim::cli {
namespace {

namespace fs = std::filesystem;

// The same seed streams as `bacsim run`: track k of a run and of `simulate` are the same track.
constexpr uint64_t kCalibrationTrack = 0xca11b000ULL;
constexpr uint64_t kCameraStream = 0x63616dULL;

struct SimulateArgs {
  std::string scenario;
  std::string out;
  int tracks = 1;
  long long seed = -1;
  bool frames = false;
  bool calibration = false;
  bool force = false;
};

// Simulates one track into dir; returns a line for the summary.
std::string WriteOne(const experiments::Scenario& sc, const sim::RigSpec& rig,
                     sim::RigSimulator* simulator, sim::CameraReference* camera,
                     const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                     bool frames, const fs::path& dir) {
  data::PrepareDatasetDir(dir.string(), frames);
  sim::SimOptions opt;
  opt.duration_s = duration_s;
  opt.imu_rate_hz = sc.imu_rate_hz;
  const sim::Motion motion =
      sim::MakeMotion(motion_params, sc.screen.distance_m, duration_s,
                      sim::TrackStreamSeed(sc.seed, track_id, sim::kMotionStream));
  sim::CameraHook hook;
  if (camera) {
    camera->Reset(sim::TrackStreamSeed(sc.seed, track_id, kCameraStream));
    hook = [&](const sim::CameraFrame& f) {
      sim::CameraReading r;
      const auto pose = camera->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
      if (frames) camera->WriteFramePng(data::FramePath(dir.string(), f.t_stamp_s));
      if (pose) {
        r.valid = true;
        r.R_w_m = pose->R_w_m;
      }
      return r;
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  const data::Track track = simulator->Simulate(motion, opt, sc.seed, track_id, hook);
  const double sim_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  data::DatasetWriteOptions w;
  w.imu_rate_hz = sc.imu_rate_hz;
  w.seed = sc.seed;
  w.frames = frames;
  data::WriteDataset(dir.string(), track, sim::DatasetRigOf(rig), w);

  int valid = 0;
  for (bool v : track.ref_valid) valid += v ? 1 : 0;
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
  std::snprintf(line, sizeof(line), "%s: %d IMU samples, %d/%d frames measured, %.2f s; ",
                dir.string().c_str(), track.NumImuSamples(), valid, track.NumFrames(), sim_s);
  return line + sync;
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Simulate tracks of a scenario and write them as EuRoC/ASL datasets (measured "
                  "and true rates, ground truth, camera-derived orientations, TUM files)");
  cmd->add_option("scenario", args->scenario,
                  "scenario YAML file, or the name of a shipped one (paper, white, ...)")
      ->required();
  cmd->add_option("--out", args->out, "output folder (track_000/, track_001/, ... inside)")
      ->required();
  AddTracksOption(cmd, &args->tracks, "number of tracks (default 1)");
  AddSeedOption(cmd, &args->seed);
  cmd->add_flag("--force", args->force, "write into --out even when it is not empty (files are overwritten)");
  cmd->add_flag("--frames", args->frames,
                "write the rendered PNG frames to cam0/data/ (needs camera.render: true)");
  cmd->add_flag("--calibration", args->calibration,
                "also write the stage-A calibration track to calibration/");
  cmd->callback([args]() {
    experiments::Scenario sc =
        experiments::LoadScenario(experiments::FindScenarioFile(args->scenario));
    if (args->seed >= 0) sc.seed = static_cast<uint64_t>(args->seed);
    if (args->frames && !sc.camera.render) {
      throw std::invalid_argument("--frames needs a rendered camera (camera.render: true in " +
                                  sc.source_file + ")");
    }
    const fs::path out(args->out);
    RequireEmptyFolder(out.string(), args->force, "--out");
    data::PrepareOutputDir(out.string());
    experiments::WriteResolvedScenario(sc, (out / "scenario.resolved.yaml").string());

    const sim::RigSpec rig = experiments::RigOf(sc);
    const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
    const sim::ScreenModel screen = sim::MakeScreenModel(board, (out / "tag_board.png").string());
    sim::RigSimulator simulator(rig, screen);
    std::unique_ptr<sim::CameraReference> camera;
    if (sc.camera.render) {
      camera = std::make_unique<sim::CameraReference>(simulator.mujoco().model(), sc.camera, board, 0);
    }
    const double duration_s = sc.protocol.aided_s + sc.protocol.open_loop_s;
    if (args->calibration) {
      std::cout << WriteOne(sc, rig, &simulator, camera.get(), sc.calibration_motion,
                            sc.protocol.calibration_s, kCalibrationTrack, args->frames,
                            out / "calibration")
                << "\n";
    }
    for (int k = 0; k < args->tracks; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "track_%03d", k);
      std::cout << WriteOne(sc, rig, &simulator, camera.get(), sc.motion, duration_s,
                            static_cast<uint64_t>(k), args->frames, out / name)
                << "\n";
    }
    std::cout << "wrote " << args->tracks << " track(s) of scenario '" << sc.name << "' (seed "
              << sc.seed << ") to " << out.string() << "\n";
  });
}

}  // namespace bacsim::cli
