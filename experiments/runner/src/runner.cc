#include "bacsim/runner/runner.h"

#include "stopwatch.h"
#include "sim_worker.h"

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "bacsim/runner/calibration_stage.h"
#include "bacsim/core/json.h"
#include "bacsim/core/parallel_for.h"
#include "bacsim/core/seed.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/results/summarize.h"
#include "bacsim/core/text_io.h"
#include "bacsim/runner/track_stage.h"
#include "bacsim/runner/truth_cache.h"
#include "bacsim/noise/seed.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::runner {
// Names of the rooms below used throughout this file.
using results::FolderMode;
using results::RunFolder;
using results::SummarizeResult;
using results::SummarizeRun;
using scenario::Protocol;
using scenario::Scenario;
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

void ValidateConfig(const scenario::Scenario& c) {
  const scenario::Protocol& p = c.protocol;
  const int n = static_cast<int>(c.imus.size());
  if (n < 2)
    throw std::invalid_argument("scenario '" + c.name + "': BAC needs at least 2 IMUs, got " + std::to_string(n));
  if (p.tracks < 1) throw std::invalid_argument("protocol.tracks must be >= 1");
  if (!(p.aided_s > 0) || !(p.open_loop_s > 0))
    throw std::invalid_argument("protocol.aided_s and open_loop_s must be > 0");
  const std::string window_problem =
      fusion::BacWindowProblem(p.bac_window, fusion::GuaranteedAidedReferences(p.aided_s, c.camera.rate_hz));
  if (!window_problem.empty()) throw std::invalid_argument("protocol.bac_window: " + window_problem);
  // The parser checks a bac2_imus it reads against the rig; the default (1, 2) or a base's value
  // may still name an IMU a smaller rig lacks.
  if (!p.bac2_imus.empty() && (p.bac2_imus.size() != 2 || p.bac2_imus[0] == p.bac2_imus[1]))
    throw std::invalid_argument("protocol.bac2_imus: BAC-2 takes two different IMUs, got '" +
                                fusion::Bac2ImusToString(p.bac2_imus) + "'");
  for (int i : p.bac2_imus)
    if (i < 0 || i >= n)
      throw std::invalid_argument("protocol.bac2_imus: IMU " + std::to_string(i) + " does not exist: scenario '" +
                                  c.name + "' has " + std::to_string(n) + " IMUs, imu0..imu" + std::to_string(n - 1) +
                                  (n == 2 ? " (with two IMUs BAC itself is BAC-2: set bac2_imus: \"\")" : ""));
  if (c.camera.render && c.camera.motion_blur_s > 0.0)
    throw std::invalid_argument("camera.motion_blur_s: the runner renders single exposures; set it to 0");
}

}  // namespace

sim::RigSpec RigOf(const scenario::Scenario& s) {
  sim::RigSpec rig;
  for (const auto& imu : s.imus) {
    sim::ImuSpec spec;
    spec.name = imu.name;
    spec.R_m_i = imu.R_m_i();
    spec.position_m = imu.position_m;
    spec.errors = imu.errors;
    rig.imus.push_back(spec);
  }
  rig.camera = s.camera;
  rig.screen = s.screen;
  return rig;
}

uint64_t TrackSeed(uint64_t base_seed, int track) {
  return core::DeriveSeed(base_seed, {static_cast<uint64_t>(track)});
}

fusion::ImuNoiseDensities DensitiesOf(const noise::ImuErrorParams& p) {
  fusion::ImuNoiseDensities d;
  // The solve takes one density per IMU: the largest axis (conservative), floored so that an
  // ideal IMU still has a finite weight.
  d.noise_density = std::max(p.gyroscope_noise_density.maxCoeff(), 1e-6);
  d.axis_noise_density = p.gyroscope_noise_density.cwiseMax(1e-6);  // the baselines weight each axis
  double rw = p.gyroscope_random_walk.maxCoeff();
  // A Gauss-Markov bias of sigma and tau drives like a random walk of sigma sqrt(2 / tau).
  const auto gm_rw = [](const noise::GaussMarkovParams& gm) {
    double v = 0.0;
    for (int a = 0; a < 3; ++a)
      if (gm.sigma(a) > 0) v = std::max(v, gm.sigma(a) * std::sqrt(2.0 / gm.tau_s(a)));
    return v;
  };
  rw = std::max({rw, gm_rw(p.bias_gm), gm_rw(p.bias_drift)});
  d.bias_random_walk = std::max(rw, 1e-7);
  return d;
}

namespace {

// Per-process facts of a run (timings, threads, what was resumed): beside the summary, never in
// it, so that summary.json does not depend on how the tracks were run.
void WriteTimings(const RunResult& r) {
  core::Json j;
  j["format"] = "bacsim-timings";
  j["shard"] = r.shard.Label();
  j["threads"] = r.threads;
  j["tracks_run"] = r.tracks_run;
  j["tracks_resumed"] = r.tracks_resumed;
  j["tracks_busy"] = r.tracks_busy;
  j["stage_a_computed_here"] = r.stage_a_computed_here;
  j["timings_s"] = core::Json::object();
  for (const auto& [k, v] : r.timings_s) j["timings_s"][k] = v;
  core::JsonStyle style;
  style.significant = 6;  // seconds to 6 significant digits
  // Two processes of one shard (a resubmitted task while the first still runs) end together.
  std::optional<results::FileLock> timings_lock;
  for (int i = 0; !(timings_lock = results::FileLock::TryAcquire(r.timings_lock)) && i < 100; ++i) ::usleep(50000);
  core::WriteJsonFile(r.timings_file, j, style, core::Parent::kCreate);
}

// total_wall's explained part and share from the stage entries.
void Explain(RunResult* r) {
  auto& t = r->timings_s;
  t["explained_wall"] = ExplainedWall(t, r->threads);
  t["explained_fraction"] = t["total_wall"] > 0 ? t["explained_wall"] / t["total_wall"] : 0.0;
}

}  // namespace

double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void AddReportTime(RunResult* r, double wall_s, double cpu_s) {
  if (r->timings_file.empty()) throw std::logic_error("AddReportTime: the run wrote no timings.json");
  r->timings_s["report"] = wall_s;
  r->timings_s["report_cpu"] = cpu_s;
  r->timings_s["total_wall"] += wall_s;
  Explain(r);
  WriteTimings(*r);
}

namespace {

// The screen of the run: its texture, generated from the tag family's code bits, written into
// folder under a name of this process and renamed into place, so that shards starting together
// never read a torn file.
sim::ScreenModel PlaceScreenTexture(const sim::TagBoard& board, const RunFolder& folder) {
  const std::string texture = folder.Path("tag_board.png");
  static std::atomic<int> texture_count{0};
  const std::string texture_tmp =
      texture + "." + std::to_string(::getpid()) + "." + std::to_string(texture_count++) + ".tmp";
  sim::ScreenModel screen = sim::MakeScreenModel(board, texture_tmp);
  std::error_code ec;
  fs::rename(texture_tmp, texture, ec);
  if (ec) throw std::runtime_error(texture + ": cannot rename the temporary file into place: " + ec.message());
  screen.texture_png = fs::absolute(texture).string();
  return screen;
}

// Stage A's options of a run of protocol p by process options (who: "run" or "shard K/N").
CalibrationStageOptions StageAOptions(const Protocol& p, const RunOptions& options, int threads, const std::string& who,
                                      const std::string& truth_dir) {
  CalibrationStageOptions a_opt;
  a_opt.threads = threads;
  a_opt.progress = options.progress;
  a_opt.wait_s = options.stage_a_wait_s;
  a_opt.who = who;
  a_opt.rate_hold = p.rate_hold;
  a_opt.interrupt = options.interrupt;
  a_opt.truth_dir = truth_dir;
  a_opt.accept_suspect = options.accept_suspect;
  return a_opt;
}

// The track stage's options of a run of protocol p by process options.
TrackStageOptions TrackOptions(const Protocol& p, const RunOptions& options, int threads,
                               const std::string& truth_dir) {
  TrackStageOptions t_opt;
  t_opt.threads = threads;
  t_opt.progress = options.progress;
  t_opt.shard = options.shard;
  t_opt.interrupt = options.interrupt;
  t_opt.truth_dir = truth_dir;
  t_opt.stage_c.bac_window = p.bac_window;
  t_opt.stage_c.bac.max_condition = p.max_condition;
  t_opt.stage_c.criterion = p.criterion;
  t_opt.stage_c.bac2_imus = p.bac2_imus;
  t_opt.stage_c.hold = p.rate_hold;
  t_opt.track_limit = options.track_limit;
  t_opt.reference.weighting = p.reference_weighting;
  return t_opt;
}

// The summary of the whole folder into result, with its wall and CPU time.
void SummarizeFolder(const RunFolder& folder, RunResult* result) {
  const auto t_sum = Clock::now();
  const double cpu_sum = ProcessCpuSeconds();
  const SummarizeResult s = SummarizeRun(folder.dir());
  result->summary = s.summary;
  result->tracks_excluded = s.tracks_excluded;
  result->summarized = true;
  result->timings_s["summary"] = Seconds(t_sum, Clock::now());
  result->timings_s["summary_cpu"] = ProcessCpuSeconds() - cpu_sum;
}

}  // namespace

RunResult RunExperiment(const Scenario& config, const RunOptions& options) {
  const auto t_start = Clock::now();
  ValidateConfig(config);
  const scenario::Protocol& p = config.protocol;
  const int threads = core::WorkerCount(options.threads, static_cast<size_t>(core::kMaxThreads));
  RunResult result;
  result.tracks_total = p.tracks;
  result.shard = options.shard;
  const bool sharded = options.shard.given;
  const std::string who = sharded ? "shard " + options.shard.Label() : "run";

  // A bad truth cache option is refused before the folder is touched.
  const std::string truth_dir = TruthCacheFolder(options.truth_cache, options.out_dir);
  const RunFolder folder = RunFolder::Open(options.out_dir, config,
                                           sharded          ? FolderMode::kJoin
                                           : options.resume ? FolderMode::kResume
                                                            : FolderMode::kFresh);
  const sim::TagBoard board = sim::MakeTagBoard(config.screen);
  const sim::ScreenModel screen = PlaceScreenTexture(board, folder);

  // Stage A, once per run folder.
  const std::optional<CalibrationStage> stage_a =
      RunCalibrationStage(config, folder, screen, board, StageAOptions(p, options, threads, who, truth_dir));
  if (!stage_a) {
    result.interrupted = true;
    return result;
  }
  result.stage_a_computed_here = stage_a->computed_here;
  for (const auto& [k, v] : stage_a->timings_s) result.timings_s[k] = v;

  // The tracks of this shard.
  const TrackStageResult tracks =
      RunTrackStage(config, folder, *stage_a, screen, board, TrackOptions(p, options, threads, truth_dir));
  for (const auto& [k, v] : tracks.timings_s) result.timings_s[k] = v;
  result.tracks_run = tracks.run;
  result.tracks_resumed = tracks.resumed;
  result.tracks_busy = tracks.busy;
  result.tracks_excluded = tracks.excluded;
  result.interrupted = tracks.interrupted;

  // A whole run summarises the folder at once; a shard leaves that to `bacsim summarize`, run
  // when every shard has finished. Tracks another process held (a `run --resume` of the same
  // folder started alongside) are finished by it: whichever process marks the folder's last track
  // done writes the summary. Each process marks its own tracks done before it looks, so the one
  // that looks last sees every track done; two processes on one folder never both end without a
  // summary (and when both see all done they write the same deterministic summary.json).
  const bool summarize = !sharded && !result.interrupted && options.track_limit == 0 &&
                         (tracks.busy == 0 || folder.MissingTracks().empty());
  if (summarize) SummarizeFolder(folder, &result);
  result.timings_s["total_wall"] = Seconds(t_start, Clock::now());
  result.threads = threads;
  Explain(&result);
  result.timings_file = sharded ? folder.Path("shards/shard_" + std::to_string(options.shard.index) + "_of_" +
                                              std::to_string(options.shard.count) + ".json")
                                : folder.Path("timings.json");
  result.timings_lock = folder.LockPath("timings");
  WriteTimings(result);
  return result;
}

}  // namespace bacsim::runner
