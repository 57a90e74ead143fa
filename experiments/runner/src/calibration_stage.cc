#include "bacsim/runner/calibration_stage.h"

#include "stopwatch.h"

#include <mutex>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/json.h"
#include "bacsim/core/parallel_for.h"
#include "bacsim/results/results.h"
#include "bacsim/runner/runner.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/data/stage_a_target.h"
#include "bacsim/core/text_io.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/pipeline/stage_a.h"
#include "bacsim/runner/progress.h"
#include "bacsim/core/number_text.h"
#include "sim_worker.h"

namespace bacsim::runner {
// Names of the rooms below used throughout this file.
using core::ItemFn;
using core::kMaxThreads;
using core::WorkerCount;
using results::RunFolder;
using scenario::Protocol;
using scenario::Scenario;
using scenario::StageA;
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

std::string StageAJson(const CalibrationStage& s) {
  core::Json j;
  j["format"] = "bacsim-stage-a";
  j["time_offset_s"] = s.time_offset_s;
  j["description"] = s.description;
  j["warnings"] = s.warnings;
  j["failure"] = s.failure;
  core::JsonStyle style;
  style.significant = 17;  // the offset to 17 significant digits, as stage_a.json always had it
  return core::JsonText(j, style);
}

// A failed stage A is printed to stderr (terminal or not); without accept_suspect it stops the run.
void ReportFailure(const std::string& failure, bool accept_suspect) {
  if (failure.empty()) return;
  std::fprintf(stderr, "bacsim: %s\n", failure.c_str());
  if (!accept_suspect)
    throw results::SuspectResultError(
        failure + " (pass --accept-suspect to run the tracks anyway; the verdict is then withheld)");
}

// Stage A as saved in the folder by whichever process computed it.
CalibrationStage ReadStageA(const scenario::Scenario& config, const results::RunFolder& folder, bool accept_suspect) {
  const std::string file = folder.Path("stage_a.json");
  CalibrationStage s;
  const core::Json doc = core::ReadJsonFile(file);
  const core::JsonFields n(doc, file);
  s.time_offset_s = n.Number("time_offset_s");
  s.description = n.String("description");
  s.warnings = n.String("warnings");
  if (n.Has("failure")) s.failure = n.String("failure");
  if (config.protocol.stage_a == scenario::StageA::kTruth) {
    for (const auto& imu : config.imus) s.calibs.push_back(imu.TrueCalibration());
  } else {
    s.calibs = data::ReadCalibrationYaml(folder.Path("calib.yaml")).calibs;
    if (s.calibs.size() != config.imus.size())
      throw std::runtime_error(folder.Path("calib.yaml") + ": " + std::to_string(s.calibs.size()) +
                               " IMUs, the scenario has " + std::to_string(config.imus.size()));
  }
  ReportFailure(s.failure, accept_suspect);
  return s;
}

// Stage A as the truth (protocol.stage_a: truth): the true calibrations, the true time offset;
// stage_a.json written.
CalibrationStage TruthStageA(const Scenario& config, const RunFolder& folder) {
  CalibrationStage out;
  out.computed_here = true;
  for (const auto& imu : config.imus) out.calibs.push_back(imu.TrueCalibration());
  out.time_offset_s = config.camera.time_offset_s;
  out.description = "truth";
  WriteAtomically(folder.Path("stage_a.json"), StageAJson(out), core::Parent::kCreate);
  return out;
}

// The calibration track and the covariance of each of its references.
struct CalibrationTrack {
  data::Track track;
  std::vector<core::Mat3> cov;
};

// The calibration track rendered by parts threads: part w measures the blocks of frames
// FrameInPart gives it; each frame's pixel noise depends only on j and the camera tracks tags
// only within a block, so the merged track does not depend on the thread count. The workers'
// timings into *timings_s; nothing when interrupted.
std::optional<CalibrationTrack> SimulateCalibrationTrack(const Scenario& config, const sim::ScreenModel& screen,
                                                         const sim::TagBoard& board,
                                                         const CalibrationStageOptions& options, int parts,
                                                         Progress* progress, std::map<std::string, double>* timings_s) {
  const Protocol& p = config.protocol;
  std::vector<data::Track> tracks(parts);
  std::mutex timing_mutex;
  std::vector<std::vector<core::Mat3>> covs(parts);
  try {
    core::ParallelFor(
        parts, parts,
        [&](int) -> ItemFn {
          auto worker = TimedWorker(config, screen, board, options.truth_dir, "stage_a_", timings_s, &timing_mutex);
          return [&, worker](size_t w) {
            tracks[w] =
                worker->Simulate(config.calibration_motion, p.calibration_s, kCalibrationTrack, p.calibration_s, parts,
                                 static_cast<int>(w), &covs[w], options.interrupt,
                                 [&](const sim::CameraFrame&, const sim::CameraReference&) { progress->Step(); });
          };
        },
        options.interrupt, "stage A calibration track");
  } catch (const std::runtime_error& e) {
    if (options.interrupt && options.interrupt->load()) return std::nullopt;
    throw;
  }
  if (options.interrupt && options.interrupt->load()) return std::nullopt;
  CalibrationTrack c{tracks[0], covs[0]};
  for (int j = 0; j < c.track.NumFrames(); ++j) {
    const int w = (j / FrameBlock()) % parts;
    c.track.R_w_m_ref[j] = tracks[w].R_w_m_ref[j];
    c.track.ref_valid[j] = tracks[w].ref_valid[j];
    c.cov[j] = covs[w][j];
  }
  return c;
}

// Stage A's description: its accuracy against the truth the simulator knows (targets: the
// mounting, and the constant C the track supports) and the check's worst ratio.
std::string StageAAccuracy(const std::vector<fusion::GyroCalibration>& calibs,
                           const std::vector<fusion::CalibrationTarget>& targets, const fusion::StageACheck& check,
                           size_t n_refs) {
  double worst_R_deg = 0.0, worst_C = 0.0;
  for (size_t i = 0; i < calibs.size(); ++i) {
    worst_R_deg = std::max(worst_R_deg, core::AngleBetween(calibs[i].R_m_i, targets[i].calib.R_m_i) * 180 / M_PI);
    worst_C = std::max(worst_C, (calibs[i].C - targets[i].calib.C).cwiseAbs().maxCoeff());
  }
  std::ostringstream os;
  os << "estimate: worst R_m_i error " << std::setprecision(3) << worst_R_deg
     << " deg, worst C element error (against the constant C the track supports) " << worst_C
     << ", worst error / tolerance " << check.worst_ratio << " (" << check.worst << "), " << n_refs << " references";
  return os.str();
}

std::optional<CalibrationStage> ComputeStageA(const Scenario& config, const RunFolder& folder,
                                              const sim::ScreenModel& screen, const sim::TagBoard& board,
                                              const CalibrationStageOptions& options) {
  const Protocol& p = config.protocol;
  if (p.stage_a == StageA::kTruth) return TruthStageA(config, folder);
  CalibrationStage out;
  out.computed_here = true;
  std::vector<fusion::ImuNoiseDensities> densities;
  for (const auto& imu : config.imus) densities.push_back(DensitiesOf(imu.errors));

  const auto t0 = Clock::now();
  const int parts = WorkerCount(options.threads, static_cast<size_t>(kMaxThreads));
  const int frames = static_cast<int>(std::floor(p.calibration_s * config.camera.rate_hz)) + 1;
  Progress progress(options.progress, "stage A frames", config.camera.render ? frames : 0, 0);
  progress.Message("stage A: simulating and rendering the " + core::ReadableNumber(p.calibration_s) +
                   " s calibration track on " + std::to_string(parts) + " threads");
  const std::optional<CalibrationTrack> calib =
      SimulateCalibrationTrack(config, screen, board, options, parts, &progress, &out.timings_s);
  if (!calib) return std::nullopt;
  const data::Track& calib_track = calib->track;
  const auto t1 = Clock::now();
  const double cpu1 = ProcessCpuSeconds();
  out.timings_s["stage_a_simulate_render"] = Seconds(t0, t1);
  // The camera-IMU time offset the references are stamped with: estimated on the calibration
  // track by cross-correlating angular speeds (data/time_sync.h), as a real rig would. The search
  // covers +-1 s, or a quarter of a shorter calibration track (so that most of it overlaps at
  // every lag).
  data::TimeOffsetOptions sync;
  sync.max_offset_s = std::min(sync.max_offset_s, 0.25 * p.calibration_s);
  out.time_offset_s = data::EstimateTimeOffset(calib_track.t_cam_s, calib_track.R_w_m_ref, calib_track.ref_valid,
                                               calib_track.w_meas, sync)
                          .offset_s;
  const auto refs = ReferencesOf(calib_track, calib->cov, out.time_offset_s, p.calibration_s);
  progress.Message("stage A: solving with " + std::to_string(refs.size()) + " references");
  // The one stage A (pipeline/stage_a.h), judged against the truth the simulator knows: the
  // mounting, and the constant C this track supports (the simulator's C(t) varies;
  // data/stage_a_target.h). A failed one writes nothing unless the user goes on, and then
  // withholds the verdict.
  pipeline::StageARun run;
  run.solve.solve.num_threads = parts;
  run.solve.solve.rate_hold = options.rate_hold;
  run.targets = data::ConstantCTargets(calib_track, refs.front().t_s, refs.back().t_s);
  const pipeline::StageAOutcome outcome = pipeline::RunStageA(calib_track.w_meas, refs, densities, run);
  const fusion::StageAResult& a = outcome.result;
  const fusion::StageACheck& check = outcome.check;
  const std::vector<fusion::CalibrationTarget>& targets = run.targets;
  out.timings_s["stage_a_solve"] = Seconds(t1, Clock::now());
  out.timings_s["stage_a_solve_cpu"] = ProcessCpuSeconds() - cpu1;  // the solve's threads
  out.calibs = a.calibs;
  out.description = StageAAccuracy(out.calibs, targets, check, refs.size());
  for (const auto& w : a.warnings) {
    progress.Message("stage A warning: " + w);
    out.warnings += (out.warnings.empty() ? "" : "; ") + w;
  }
  for (const auto& q : check.problems) out.failure += (out.failure.empty() ? "stage A failed: " : "; ") + q;
  ReportFailure(out.failure, options.accept_suspect);
  data::WriteCalibrationYaml(a, folder.Path("calib.yaml"));
  WriteAtomically(folder.Path("stage_a.json"), StageAJson(out),
                  core::Parent::kCreate);  // last: its presence means done
  return out;
}

}  // namespace

std::optional<CalibrationStage> RunCalibrationStage(const scenario::Scenario& config, const results::RunFolder& folder,
                                                    const sim::ScreenModel& screen, const sim::TagBoard& board,
                                                    const CalibrationStageOptions& options) {
  const std::string done = folder.Path("stage_a.json");
  const std::string lock_path = folder.LockPath("stage_a");
  const auto t0 = Clock::now();
  bool said_waiting = false;
  for (;;) {
    if (fs::exists(done)) return ReadStageA(config, folder, options.accept_suspect);
    if (auto lock = results::FileLock::TryAcquire(lock_path)) {
      // Another process may have finished between the check and the lock.
      if (fs::exists(done)) return ReadStageA(config, folder, options.accept_suspect);
      return ComputeStageA(config, folder, screen, board, options);
    }
    if (options.interrupt && options.interrupt->load()) return std::nullopt;
    const double waited_s = Seconds(t0, Clock::now());
    if (waited_s > options.wait_s) {
      std::ostringstream os;
      os << (options.who.empty() ? std::string("run") : options.who) << ": waited " << options.wait_s
         << " s for stage A in " << folder.dir() << ": " << done << " is not written and another process holds "
         << lock_path << "; raise --wait-stage-a, or rerun once that process has ended";
      throw std::runtime_error(os.str());
    }
    if (!said_waiting && options.progress && isatty(STDERR_FILENO)) {
      std::fprintf(stderr, "[bacsim] waiting for stage A of another process (%s)\n", lock_path.c_str());
      said_waiting = true;
    }
    ::usleep(200000);
  }
}

}  // namespace bacsim::runner
