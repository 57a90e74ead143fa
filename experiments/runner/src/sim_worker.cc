#include "sim_worker.h"

#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>

#include "bacsim/runner/runner.h"
#include "bacsim/data/references.h"
#include "bacsim/core/text_io.h"
#include "bacsim/runner/truth_cache.h"
#include "bacsim/sim/rig_model.h"

namespace bacsim::runner {

namespace {

using noise::kCameraStream;

// The camera pipeline's settings (the library's defaults): what the camera measures with and what
// the truth cache's key records, so the two cannot drift apart.
const sim::CameraReferenceParams& CameraParams() {
  static const sim::CameraReferenceParams params;
  return params;
}

}  // namespace

int FrameBlock() { return CameraParams().tracking.keyframe_every; }

bool FrameInPart(int j, int parts, int part) { return (j / FrameBlock()) % parts == part; }

Worker::Worker(const scenario::Scenario& c, const sim::ScreenModel& screen, const sim::TagBoard& board,
               const std::filesystem::path& truth_dir, bool whole_frame)
    : config_(c),
      rig_(RigOf(c)),
      sim_(rig_, screen),
      board_(board),
      truth_dir_(truth_dir),
      camera_params_(CameraParams()) {
  camera_params_.whole_frame = whole_frame;
  if (c.camera.render)
    camera_ = std::make_unique<sim::CameraReference>(sim_.mujoco().model(), c.camera, board_, 0, camera_params_);
  if (!truth_dir_.empty()) {
    model_bytes_ = core::ReadTextFile(sim::RigModelFile(rig_.model_file));
    if (!screen.texture_png.empty()) texture_bytes_ = core::ReadTextFile(screen.texture_png);
  }
}

data::Track Worker::Simulate(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                             double reference_until_s, int frame_stride, int frame_offset, std::vector<core::Mat3>* cov,
                             const std::atomic<bool>* interrupt, const FrameMeasured& measured) {
  sim::StageTimer timer(&simulate_);
  data::Track track;
  if (truth_dir_.empty()) {
    SimulateTruth(motion_params, duration_s, track_id, reference_until_s, frame_stride, frame_offset, &track, cov,
                  interrupt, measured);
  } else {
    const TruthRequest request{motion_params, duration_s, track_id, reference_until_s, frame_stride, frame_offset};
    const std::string key = TruthKey(config_, request, camera_params_, model_bytes_, texture_bytes_);
    std::ostringstream name;
    if (track_id == kCalibrationTrack)
      name << "calibration_" << frame_offset << "_of_" << frame_stride << ".bin";
    else
      name << "track_" << std::setw(4) << std::setfill('0') << track_id << ".bin";
    const std::string file = (truth_dir_ / name.str()).string();
    std::optional<CachedTruth> cached = ReadCachedTruth(file, key);
    if (!cached) {
      cached.emplace();
      SimulateTruth(motion_params, duration_s, track_id, reference_until_s, frame_stride, frame_offset, &cached->track,
                    &cached->cov, interrupt, measured);
      WriteCachedTruth(file, key, *cached);
    }
    track = std::move(cached->track);
    *cov = std::move(cached->cov);
  }
  sim::ApplyImuErrors(rig_, config_.imu_rate_hz, config_.seed, track_id, &track);
  return track;
}

void Worker::SimulateTruth(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                           double reference_until_s, int frame_stride, int frame_offset, data::Track* track,
                           std::vector<core::Mat3>* cov, const std::atomic<bool>* interrupt,
                           const FrameMeasured& measured) {
  sim::SimOptions opt;
  opt.duration_s = duration_s;
  opt.imu_rate_hz = config_.imu_rate_hz;
  const sim::Motion motion = sim::MakeMotion(motion_params, config_.screen.distance_m, duration_s,
                                             sim::TrackStreamSeed(config_.seed, track_id, sim::kMotionStream));
  cov->clear();
  const double synth_var = std::pow(config_.camera.synthetic_noise_deg * M_PI / 180.0, 2);
  if (!camera_) {
    *track = sim_.SimulateTruth(motion, opt, config_.seed, track_id);
    cov->assign(track->NumFrames(), core::Mat3::Identity() * synth_var);
    return;
  }
  camera_->Reset(sim::TrackStreamSeed(config_.seed, track_id, kCameraStream));
  std::vector<core::Mat3>& covs = *cov;
  sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    if (interrupt && interrupt->load()) throw Interrupted();
    sim::CameraReading r;
    if (static_cast<int>(covs.size()) <= f.index) covs.resize(f.index + 1, core::Mat3::Zero());
    if (f.t_exposure_s > reference_until_s + 1e-9 || !FrameInPart(f.index, frame_stride, frame_offset)) return r;
    const auto pose = camera_->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (measured) measured(f, *camera_);
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    covs[f.index] = pose->cov_rot;
    return r;
  };
  *track = sim_.SimulateTruth(motion, opt, config_.seed, track_id, hook);
  covs.resize(track->NumFrames(), core::Mat3::Zero());
}

void Worker::AddTimes(const std::string& prefix, std::map<std::string, double>* timings) const {
  sim::CameraStageTimes cam;
  if (camera_) cam = camera_->stage_times();
  sim::StageClock camera_total = cam.render;
  camera_total += cam.noise;
  camera_total += cam.detect;
  camera_total += cam.track;
  camera_total += cam.pose;
  const std::pair<const char*, sim::StageClock> stages[] = {
      {"render", cam.render},
      {"noise", cam.noise},
      {"detect", cam.detect},
      {"track", cam.track},
      {"pose", cam.pose},
      {"simulate", {simulate_.wall_s - camera_total.wall_s, simulate_.cpu_s - camera_total.cpu_s}}};
  for (const auto& [name, clock] : stages) AddStageTime(prefix + name, clock, timings);
}

void AddStageTime(const std::string& name, const fusion::StageClock& clock, std::map<std::string, double>* timings) {
  (*timings)[name] += clock.wall_s;
  (*timings)[name + "_cpu"] += clock.cpu_s;
}

std::shared_ptr<Worker> TimedWorker(const scenario::Scenario& c, const sim::ScreenModel& screen,
                                    const sim::TagBoard& board, const std::filesystem::path& truth_dir,
                                    const std::string& prefix, std::map<std::string, double>* timings,
                                    std::mutex* lock) {
  fusion::StageClock setup;  // the simulator, the GL context, the detector
  Worker* worker = nullptr;
  {
    fusion::StageTimer timer(&setup);
    worker = new Worker(c, screen, board, truth_dir);
  }
  return std::shared_ptr<Worker>(worker, [prefix, timings, lock, setup](Worker* w) {
    {
      std::lock_guard<std::mutex> guard(*lock);
      w->AddTimes(prefix, timings);
      AddStageTime(prefix + "setup", setup, timings);
    }
    delete w;
  });
}

double ExplainedWall(const std::map<std::string, double>& timings, int threads) {
  auto get = [&](const std::string& k) {
    const auto it = timings.find(k);
    return it == timings.end() ? 0.0 : it->second;
  };
  double parallel = 0.0;
  for (const std::string& stage : ThreadStages()) parallel += get(stage);
  double serial = 0.0;
  for (const char* stage : {"stage_a_solve", "summary", "report"}) serial += get(stage);
  return parallel / std::max(1, threads) + serial;
}

const std::vector<std::string>& ThreadStages() {
  static const std::vector<std::string> stages = [] {
    std::vector<std::string> v;
    for (const char* stage : {"setup", "render", "noise", "detect", "track", "pose", "simulate"})
      v.push_back(std::string("stage_a_") + stage);
    for (const char* stage :
         {"setup", "render", "noise", "detect", "track", "pose", "simulate", "stage_b", "stage_c", "other"})
      v.push_back(std::string("tracks_") + stage);
    return v;
  }();
  return stages;
}

std::vector<fusion::OrientationReference> ReferencesOf(const data::Track& t, const std::vector<core::Mat3>& cov,
                                                       double time_offset_est_s, double until_s) {
  data::ReferenceOptions o;
  o.time_offset_s = time_offset_est_s;
  o.until_s = until_s;
  // A maximum, not added: only a degenerate covariance (a synthetic camera without noise) is
  // raised, to 1e-6 rad per axis, 100x below the rendered frames' median sigma (1.2e-4 rad).
  o.cov_floor_rad2 = 1e-12;
  return data::TrackReferences(t, cov, o);
}

}  // namespace bacsim::runner
