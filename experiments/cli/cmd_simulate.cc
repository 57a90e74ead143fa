// bacsim simulate SCENARIO --out DIR [--tracks N] [--seed S] [--frames] [--calibration] [--epoch-ns E] [--quiet]
// Writes simulated tracks of a scenario as EuRoC/ASL datasets (data/dataset.h), one folder per
// track, with the truth beside the measurements and the true calibration as Kalibr writes it.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "bacsim/runner/progress.h"
#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/data/dataset.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/noise/accel_simulator.h"
#include "bacsim/noise/seed.h"
#include "commands.h"
#include "usage.h"
#include "programs.h"

namespace bacsim::cli {
namespace {

namespace fs = std::filesystem;

// The same seed streams as `bacsim run`: track k of a run and of `simulate` are the same track.
using noise::kCalibrationTrack;
using noise::kCameraStream;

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

// Thrown from the camera hook when Ctrl-C arrives: the track under way is abandoned.
struct Interrupted : std::exception {
  const char* what() const noexcept override { return "interrupted"; }
};

// Simulates one track into dir; returns a line for the summary.
std::string WriteTrack(const scenario::Scenario& sc, const sim::RigSpec& rig,
                       sim::RigSimulator* simulator, sim::CameraReference* camera,
                       const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                       bool frames, int64_t epoch_ns, const fs::path& dir,
                       const std::atomic<bool>* interrupt, int* frames_measured) {
  data::PrepareDatasetDir(dir.string(), frames);
  sim::SimOptions opt;
  opt.duration_s = duration_s;
  opt.imu_rate_hz = sc.imu_rate_hz;
  const sim::Motion motion =
      sim::MakeMotion(motion_params, sc.screen.distance_m, duration_s,
                      sim::TrackStreamSeed(sc.seed, track_id, sim::kMotionStream));
  sim::CameraHook hook;
  std::vector<Eigen::Matrix3d> ref_cov;  // per frame: the board pose's rotation covariance
  if (camera) {
    camera->Reset(sim::TrackStreamSeed(sc.seed, track_id, kCameraStream));
    hook = [&](const sim::CameraFrame& f) {
      if (interrupt->load()) throw Interrupted();
      sim::CameraReading r;
      const auto pose = camera->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
      if (frames) camera->WriteFramePng(data::FramePath(dir.string(), f.t_stamp_s, epoch_ns));
      if (static_cast<int>(ref_cov.size()) <= f.index) ref_cov.resize(f.index + 1, Eigen::Matrix3d::Zero());
      if (pose) {
        r.valid = true;
        r.R_w_m = pose->R_w_m;
        ref_cov[f.index] = pose->cov_rot;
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
  w.track = track_id;
  w.epoch_ns = epoch_ns;
  w.frames = frames;
  if (camera) {
    ref_cov.resize(track.NumFrames(), Eigen::Matrix3d::Zero());
    w.ref_cov = std::move(ref_cov);
  } else {
    // Synthetic reference: truth * Exp(n), n ~ N(0, sigma^2) per axis.
    w.ref_sigma_rad = sc.camera.synthetic_noise_deg * M_PI / 180.0;
    w.ref_source = "camera (synthetic)";
  }
  data::DatasetRig drig = sim::DatasetRigOf(rig);
  const int n = track.NumImus(), K = track.NumImuSamples();
  w.a_meas.resize(3 * n, K);
  w.a_bias.resize(3 * n, K);
  for (int i = 0; i < n; ++i) {
    const noise::ImuErrorParams& e = rig.imus[i].errors;
    const fusion::ImuNoiseDensities d = runner::DensitiesOf(e);
    drig.imus[i].gyroscope_noise_density = d.noise_density;
    drig.imus[i].gyroscope_random_walk = d.bias_random_walk;
    drig.imus[i].accelerometer_noise_density = e.accel.noise_density.maxCoeff();
    drig.imus[i].accelerometer_random_walk = e.accel.random_walk.maxCoeff();
    drig.imus[i].accelerometer_C = e.accel.C;
    drig.imus[i].g_sensitivity = e.g_sensitivity;
    // The accelerometer from the true specific force, on its own streams of IMU i.
    noise::AccelSimulator acc(e.accel, sc.imu_rate_hz, noise::SeedStream{sc.seed, track_id, static_cast<uint64_t>(i)},
                              rig.imus[i].name);
    for (int k = 0; k < K; ++k) {
      w.a_meas.block<3, 1>(3 * i, k) = acc.Measure(track.t_imu_s[k], track.f_true.block<3, 1>(3 * i, k));
      w.a_bias.block<3, 1>(3 * i, k) = acc.Bias();
    }
  }
  data::WriteDataset(dir.string(), track, drig, w);

  int valid = 0;
  for (bool v : track.ref_valid) valid += v ? 1 : 0;
  *frames_measured = valid;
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

// A track is written whole or not at all: into <dir>.partial/, renamed to dir when complete; on
// any failure (a full disk, Ctrl-C, a refused value) the partial folder is removed and dir left as
// it was. A <dir>.partial/ left by a killed process is removed first.
std::string WriteOne(const scenario::Scenario& sc, const sim::RigSpec& rig,
                     sim::RigSimulator* simulator, sim::CameraReference* camera,
                     const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                     bool frames, int64_t epoch_ns, const fs::path& dir,
                     const std::atomic<bool>* interrupt, int* frames_measured) {
  const fs::path partial = dir.string() + ".partial";
  std::error_code ec;
  fs::remove_all(partial, ec);
  std::string line;
  try {
    line = WriteTrack(sc, rig, simulator, camera, motion_params, duration_s, track_id, frames, epoch_ns, partial,
                      interrupt, frames_measured);
    if (fs::exists(fs::symlink_status(dir, ec))) fs::remove_all(dir);  // --force: the old track replaced
    fs::rename(partial, dir);
  } catch (...) {
    fs::remove_all(partial, ec);
    throw;
  }
  // The line names the track's folder, not the partial one it was written in.
  const std::string from = partial.string(), to = dir.string();
  for (size_t at = 0; (at = line.find(from, at)) != std::string::npos; at += to.size()) line.replace(at, from.size(), to);
  return line;
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Simulate tracks of a scenario and write them as EuRoC/ASL datasets (measured "
                  "and true rates, ground truth, camera-derived orientations, TUM files)");
  cmd->add_option("scenario", args->scenario,
                  "scenario YAML file, or the name of a shipped one (paper, white, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--out", args->out, "output folder (track_000/, track_001/, ... inside)")
      ->required();
  AddTracksOption(cmd, &args->tracks, "number of tracks (default 1)");
  AddSeedOption(cmd, &args->seed);
  cmd->add_flag("--force", args->force, "write into --out even when it is not empty (files are overwritten)");
  cmd->add_flag("--frames", args->frames,
                "write the rendered PNG frames to cam0/data/ (needs camera.render: true)");
  cmd->add_flag("--calibration", args->calibration,
                "also write the stage-A calibration track to calibration/");
  cmd->add_flag("--quiet", args->quiet, "no progress display");
  cmd->add_option("--epoch-ns", args->epoch_ns,
                  "absolute timestamp [ns] of t = 0 (default 1.7e18, Nov 2023; stamps under 1 s "
                  "are refused, as Kalibr's bag creator does)")
      ->check(WholeNumber(1000000000LL, 4000000000000000000LL, "ns"));
  cmd->callback([args]() {
    scenario::Scenario sc =
        scenario::LoadScenario(scenario::FindScenarioFile(args->scenario));
    if (args->seed >= 0) sc.seed = static_cast<uint64_t>(args->seed);
    if (args->frames && !sc.camera.render) {
      throw std::invalid_argument("--frames needs a rendered camera (camera.render: true in " +
                                  sc.source_file + ")");
    }
    const fs::path out(args->out);
    RequireEmptyFolder(out.string(), args->force, "--out");
    data::PrepareOutputDir(out.string());
    scenario::WriteResolvedScenario(sc, (out / "scenario.resolved.yaml").string());

    const sim::RigSpec rig = runner::RigOf(sc);
    const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
    const sim::ScreenModel screen = sim::MakeScreenModel(board, (out / "tag_board.png").string());
    sim::RigSimulator simulator(rig, screen);
    std::unique_ptr<sim::CameraReference> camera;
    if (sc.camera.render) {
      sim::CameraReferenceParams params;
      params.whole_frame = args->frames;  // written frames are whole
      camera = std::make_unique<sim::CameraReference>(simulator.mujoco().model(), sc.camera, board, 0, params);
    }
    const double duration_s = sc.protocol.aided_s + sc.protocol.open_loop_s;
    // Ctrl-C stops after the track under way is abandoned: its folder is removed, the finished
    // ones are kept, exit status 130.
    const std::atomic<bool>* interrupt = CatchInterrupts();
    runner::Progress progress(!args->quiet, "simulate: tracks written", args->tracks + (args->calibration ? 1 : 0),
                                   0);
    std::vector<std::string> no_frames;  // tracks whose camera measured no frame
    auto write_one = [&](const sim::MotionParams& motion, double seconds, uint64_t track_id, const fs::path& dir) {
      if (interrupt->load()) return false;
      try {
        int measured = 0;
        const std::string line = WriteOne(sc, rig, &simulator, camera.get(), motion, seconds, track_id,
                                          args->frames, args->epoch_ns, dir, interrupt, &measured);
        std::cout << line << std::endl;
        progress.Step();
        if (camera && measured == 0) no_frames.push_back(dir.filename().string());
      } catch (const Interrupted&) {  // WriteOne removed the track under way
        return false;
      }
      return !interrupt->load();
    };
    bool finished = !args->calibration ||
                    write_one(sc.calibration_motion, sc.protocol.calibration_s, kCalibrationTrack, out / "calibration");
    int written = 0;
    for (int k = 0; finished && k < args->tracks; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "track_%03d", k);
      finished = write_one(sc.motion, duration_s, static_cast<uint64_t>(k), out / name);
      if (finished || fs::exists(out / name)) ++written;
    }
    if (!finished) {
      std::cerr << "bacsim simulate: interrupted: " << written << " finished track(s) kept in " << out.string()
                << ", the track under way removed\n";
      SetExitCode(130);
      return;
    }
    std::cout << "wrote " << args->tracks << " track(s) of scenario '" << sc.name << "' (seed "
              << sc.seed << ") to " << out.string() << "\n";
    // A dataset without a single reference frame cannot be calibrated or fused: written (it is
    // what the scenario asks for, and shows what the camera saw), but not a success.
    if (!no_frames.empty()) {
      std::string list;
      for (const auto& n : no_frames) list += (list.empty() ? "" : ", ") + n;
      throw std::runtime_error("the camera measured no frame in " + list + " (the tag board is not in view, too "
                               "small or too blurred: check camera and screen in " + sc.source_file +
                               "); such a dataset has no reference for calibrate or fuse");
    }
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(50, RegisterSimulateCommand);
}  // namespace

}  // namespace bacsim::cli
