#include "bacsim/runner/track_stage.h"

#include "stopwatch.h"

#include <map>

#include "bacsim/results/method_failures.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "bacsim/pipeline/fuse.h"
#include "bacsim/core/parallel_for.h"
#include "bacsim/results/results.h"
#include "bacsim/runner/runner.h"
#include "bacsim/core/text_io.h"
#include "bacsim/runner/progress.h"
#include "sim_worker.h"

namespace bacsim::runner {
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

constexpr double kTrackMargin_s = 0.05;      // [s] simulated beyond the last horizon
constexpr double kMinValidFrameShare = 0.5;  // fewer measured frames: track excluded

struct TrackOutcome {
  results::TrackScores scores;
  std::vector<results::TypicalTrackRow> typical;
  std::map<std::string, std::string> failed_methods;  // registered estimator -> why it failed here
};

// The one place a scored track is simulated: truth motion, IMU measurements and camera
// references of track k (the aided part only, or the whole track when scoring against the camera).
data::Track SimulateTrack(Worker& worker, const scenario::Scenario& config, int k, std::vector<core::Mat3>* cov) {
  const scenario::Protocol& p = config.protocol;
  const double duration_s = p.aided_s + p.open_loop_s + kTrackMargin_s;
  const bool score_camera = p.score_against == fusion::ScoreAgainst::kCamera;
  return worker.Simulate(config.motion, duration_s, static_cast<uint64_t>(k), score_camera ? duration_s : p.aided_s, 1,
                         0, cov);
}

// A track worker's times outside the camera's stages, summed over its tracks.
struct TrackTimes {
  fusion::StageClock item;              // whole tracks, from the claim to the done mark
  fusion::StageClock simulate;          // Worker::Simulate (its own stages are the worker's entries)
  fusion::StageClock stage_b, stage_c;  // fusion::FuseTrack's
};

// Track k through stages B and C, scored; an exception excludes the track with its reason.
TrackOutcome RunOneTrack(Worker& worker, const scenario::Scenario& config, const CalibrationStage& stage_a,
                         const std::vector<fusion::ImuNoiseDensities>& densities, const fusion::StageCOptions& c_opt,
                         const fusion::ReferenceWeightingOptions& reference, int k, TrackTimes* times) {
  const scenario::Protocol& p = config.protocol;
  TrackOutcome o;
  o.scores.track = k;
  try {
    std::vector<core::Mat3> cov;
    data::Track t;
    {
      fusion::StageTimer timer(&times->simulate);
      t = SimulateTrack(worker, config, k, &cov);
    }
    const auto refs = ReferencesOf(t, cov, stage_a.time_offset_s, p.aided_s);
    int frames_aided = 0;
    for (int j = 0; j < t.NumFrames(); ++j) frames_aided += t.t_cam_exposure_s[j] <= p.aided_s + 1e-9;
    if (refs.size() < kMinValidFrameShare * frames_aided) {
      std::ostringstream os;
      os << "camera lost the screen: " << refs.size() << " of " << frames_aided << " aided frames measured";
      throw std::runtime_error(os.str());
    }
    // Scored against the camera (section VI): the open loop's frames are measured too.
    std::vector<fusion::OrientationReference> score_frames;
    if (p.score_against == fusion::ScoreAgainst::kCamera)
      score_frames = ReferencesOf(t, cov, stage_a.time_offset_s, p.aided_s + p.open_loop_s + kTrackMargin_s);
    pipeline::ScoredTrack st = pipeline::ScoreTrack(t, refs, stage_a.calibs, densities, c_opt, p.aided_s, p.open_loop_s,
                                                    k, score_frames, 1.0 / config.camera.rate_hz, reference);
    times->stage_b += st.stage_b_time;
    times->stage_c += st.stage_c_time;
    o.scores = std::move(st.scores);
    o.failed_methods = st.stage_c.failed_methods;
    o.typical = std::move(st.rows);
  } catch (const std::exception& e) {
    o.scores.excluded = true;
    o.scores.exclusion_reason = e.what();
  }
  return o;
}

}  // namespace

TrackStageResult RunTrackStage(const scenario::Scenario& config, const results::RunFolder& folder,
                               const CalibrationStage& stage_a, const sim::ScreenModel& screen,
                               const sim::TagBoard& board, const TrackStageOptions& options) {
  const scenario::Protocol& p = config.protocol;
  TrackStageResult result;
  std::vector<int> todo;
  int share = 0;
  const int tracks = options.track_limit > 0 ? std::min(options.track_limit, p.tracks) : p.tracks;
  for (int k = 0; k < tracks; ++k) {
    if (!options.shard.Owns(k)) continue;
    ++share;
    if (folder.TrackDone(k))
      ++result.resumed;
    else
      todo.push_back(k);
  }
  std::vector<fusion::ImuNoiseDensities> densities;
  for (const auto& imu : config.imus) densities.push_back(DensitiesOf(imu.errors));
  Progress progress(options.progress, "tracks", share, result.resumed);
  std::atomic<int> ran{0}, busy{0}, excluded{0}, late{0};
  std::mutex timing_mutex;
  const auto t0 = Clock::now();
  core::ParallelFor(
      todo.size(), options.threads,
      [&](int) -> core::ItemFn {
        auto worker =
            TimedWorker(config, screen, board, options.truth_dir, "tracks_", &result.timings_s, &timing_mutex);
        // Per-worker timings, added up when the worker ends: stages B and C, and the rest of a
        // track outside Simulate (its references, scores and result files).
        auto times = std::shared_ptr<TrackTimes>(new TrackTimes, [&](TrackTimes* t) {
          fusion::StageClock other = t->item;
          other -= t->simulate;
          other -= t->stage_b;
          other -= t->stage_c;
          std::lock_guard<std::mutex> lock(timing_mutex);
          AddStageTime("tracks_stage_b", t->stage_b, &result.timings_s);
          AddStageTime("tracks_stage_c", t->stage_c, &result.timings_s);
          AddStageTime("tracks_other", other, &result.timings_s);
          delete t;
        });
        return [&, worker, times](size_t q) {
          fusion::StageTimer timer(&times->item);
          const int k = todo[q];
          const auto lock = folder.ClaimTrack(k);
          if (!lock) {
            ++busy;
            return;
          }
          if (folder.TrackDone(k)) {  // finished by another process since the list was made
            ++late;
            return;
          }
          const TrackOutcome o =
              RunOneTrack(*worker, config, stage_a, densities, options.stage_c, options.reference, k, times.get());
          const std::string dir = folder.TrackDir(k);
          fs::create_directories(dir);
          results::WriteResultFolder(dir, {o.scores});
          results::WriteMethodFailures(dir, o.failed_methods);
          if (!o.typical.empty())
            results::WriteTypicalTrackCsv((fs::path(dir) / "typical_track.csv").string(), o.typical);
          folder.MarkTrackDone(k, options.shard);
          excluded += o.scores.excluded;
          ++ran;
          progress.Step();
        };
      },
      options.interrupt, "track worker");
  result.timings_s["tracks_wall"] = Seconds(t0, Clock::now());
  result.run = ran.load();
  result.resumed += late.load();
  result.busy = busy.load();
  result.excluded = excluded.load();
  result.interrupted =
      options.interrupt && options.interrupt->load() && result.run + result.resumed + result.busy < share;
  return result;
}

}  // namespace bacsim::runner
