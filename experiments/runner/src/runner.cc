#include "bacsim/experiments/runner.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bacsim/experiments/fuse.h"
#include "bacsim/experiments/method_failures.h"
#include "bacsim/experiments/results.h"
#include "bacsim/experiments/text_io.h"
#include "bacsim/experiments/stage_c.h"
#include "bacsim/fusion/calibration_io.h"
#include "bacsim/noise/seed.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/motion.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/sim/time_sync.h"

namespace bacsim::experiments {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr uint64_t kCalibrationTrack = 0xca11b000ULL;  // track id of the stage-A track's streams
constexpr uint64_t kCameraStream = 0x63616dULL;        // "cam": pixel noise of a track
constexpr double kTrackMargin_s = 0.05;                // [s] simulated beyond the last horizon
constexpr double kMinValidFrameShare = 0.5;            // fewer measured frames: track excluded

std::string TrackDirName(int track) {
  std::ostringstream os;
  os << "track_" << std::setw(4) << std::setfill('0') << track;
  return os.str();
}

// Progress line on a terminal: tracks done, rate, time left. Quiet otherwise.
class Progress {
 public:
  Progress(bool enabled, int total, int already)
      : enabled_(enabled && isatty(STDERR_FILENO)), total_(total), done_(already), start_done_(already),
        start_(Clock::now()) {}
  void Step() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (!enabled_) return;
    const double el = Seconds(start_, Clock::now());
    const double rate = (done_ - start_done_) / std::max(el, 1e-9);
    const double left = rate > 0 ? (total_ - done_) / rate : 0.0;
    std::fprintf(stderr, "\r[bacsim] tracks %d/%d  %.2f tracks/s  %.0f s left   ", done_, total_, rate, left);
    if (done_ == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
  void Message(const std::string& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (enabled_) std::fprintf(stderr, "[bacsim] %s\n", m.c_str());
  }

 private:
  bool enabled_;
  int total_, done_, start_done_;
  Clock::time_point start_;
  std::mutex mutex_;
};

// The detector searches the whole frame: at the default geometry the screen fills most of it,
// and cropping to the predicted screen region was slower (bench_camera BM_Pipeline: 215 fps full
// frame vs 180 fps region, with pixel noise, one core).
sim::CameraReferenceParams CameraParamsOf() {
  sim::CameraReferenceParams p;
  p.roi = sim::RoiSource::kFullFrame;
  return p;
}

// One thread's simulator and camera: MuJoCo model, OSMesa context, AprilTag detector.
class Worker {
 public:
  Worker(const Scenario& c, const sim::ScreenModel& screen, const sim::TagBoard& board)
      : config_(c), rig_(RigOf(c)), sim_(rig_, screen), board_(board) {
    if (c.camera.render)
      camera_ = std::make_unique<sim::CameraReference>(sim_.mujoco().model(), c.camera, board_, 0, CameraParamsOf());
  }

  // Simulates a track of duration_s; the camera measures the frames exposed up to
  // reference_until_s whose index satisfies `wanted`. Returns the track with R_w_m_ref/ref_valid
  // filled and the references' covariances in *cov.
  sim::Track Simulate(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                      double reference_until_s, const std::function<bool(int)>& wanted,
                      std::vector<fusion::Mat3>* cov) {
    sim::SimOptions opt;
    opt.duration_s = duration_s;
    opt.imu_rate_hz = config_.imu_rate_hz;
    const sim::Motion motion = sim::MakeMotion(
        motion_params, config_.screen.distance_m, duration_s,
        sim::TrackStreamSeed(config_.seed, track_id, sim::kMotionStream));
    cov->clear();
    const double synth_var = std::pow(config_.camera.synthetic_noise_deg * M_PI / 180.0, 2);
    if (!camera_) {
      sim::Track t = sim_.Simulate(motion, opt, config_.seed, track_id);
      cov->assign(t.NumFrames(), fusion::Mat3::Identity() * synth_var);
      return t;
    }
    camera_->Reset(sim::TrackStreamSeed(config_.seed, track_id, kCameraStream));
    std::vector<fusion::Mat3> covs;
    sim::CameraHook hook = [&](const sim::CameraFrame& f) {
      sim::CameraReading r;
      if (static_cast<int>(covs.size()) <= f.index) covs.resize(f.index + 1, fusion::Mat3::Zero());
      if (f.t_exposure_s > reference_until_s + 1e-9 || !wanted(f.index)) return r;
      const auto pose = camera_->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
      if (!pose) return r;
      r.valid = true;
      r.R_w_m = pose->R_w_m;
      covs[f.index] = pose->cov_rot;
      return r;
    };
    sim::Track t = sim_.Simulate(motion, opt, config_.seed, track_id, hook);
    covs.resize(t.NumFrames(), fusion::Mat3::Zero());
    *cov = std::move(covs);
    return t;
  }

 private:
  const Scenario& config_;
  sim::RigSpec rig_;
  sim::RigSimulator sim_;
  sim::TagBoard board_;
  std::unique_ptr<sim::CameraReference> camera_;
};

// References for the fusion core from a track's camera frames up to until_s (IMU clock).
std::vector<fusion::OrientationReference> ReferencesOf(const sim::Track& t, const std::vector<fusion::Mat3>& cov,
                                                       double time_offset_est_s, double until_s) {
  std::vector<fusion::OrientationReference> refs;
  for (int j = 0; j < t.NumFrames(); ++j) {
    const double t_imu = t.t_cam_s[j] - time_offset_est_s;
    if (!t.ref_valid[j] || t_imu > until_s + 1e-9 || t_imu < t.t_imu_s.front()) continue;
    fusion::OrientationReference r;
    r.t_s = t_imu;
    r.R_w_m = t.R_w_m_ref[j];
    // Floor the covariance: a reference is never better than 1e-4 rad per axis.
    r.cov = cov[j] + fusion::Mat3::Identity() * 1e-8;
    refs.push_back(r);
  }
  return refs;
}

std::vector<int> Bac2Imus(const std::string& spec, int n) {
  std::vector<int> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    size_t pos = 0;
    int v = 0;
    try {
      v = std::stoi(item, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos != item.size() || v < 1 || v > n)
      throw std::invalid_argument("protocol.bac2_imus: '" + item + "' is not an IMU number in 1.." + std::to_string(n));
    out.push_back(v - 1);
  }
  if (!out.empty() && out.size() != 2)
    throw std::invalid_argument("protocol.bac2_imus: BAC-2 takes exactly two IMUs, got '" + spec + "'");
  if (out.size() == 2 && out[0] == out[1]) throw std::invalid_argument("protocol.bac2_imus: the two IMUs must differ");
  return out;
}

fusion::RateHold HoldOf(const std::string& s) {
  if (s == "linear") return fusion::RateHold::kLinear;
  if (s == "zero_order") return fusion::RateHold::kZeroOrder;
  throw std::invalid_argument("protocol.rate_hold: '" + s + "' is not linear or zero_order");
}

void ValidateConfig(const Scenario& c) {
  const Protocol& p = c.protocol;
  const int n = static_cast<int>(c.imus.size());
  if (n < 2) throw std::invalid_argument("scenario '" + c.name + "': BAC needs at least 2 IMUs, got " + std::to_string(n));
  if (p.tracks < 1) throw std::invalid_argument("protocol.tracks must be >= 1");
  if (!(p.aided_s > 0) || !(p.open_loop_s > 0)) throw std::invalid_argument("protocol.aided_s and open_loop_s must be > 0");
  const int frames_aided = static_cast<int>(std::floor(p.aided_s * c.camera.rate_hz)) + 1;
  if (p.bac_window < 1 || p.bac_window > frames_aided)
    throw std::invalid_argument("protocol.bac_window = " + std::to_string(p.bac_window) + " must be in [1, " +
                                std::to_string(frames_aided) + "] (camera frames in the aided part)");
  if (p.criterion != "stage_b" && p.criterion != "replay")
    throw std::invalid_argument("protocol.criterion: '" + p.criterion + "' is not stage_b or replay");
  if (p.score_against != "truth" && p.score_against != "camera")
    throw std::invalid_argument("protocol.score_against: '" + p.score_against + "' is not truth or camera");
  if (p.stage_a != "estimate" && p.stage_a != "truth")
    throw std::invalid_argument("protocol.stage_a: '" + p.stage_a + "' is not estimate or truth");
  Bac2Imus(p.bac2_imus, n);
  HoldOf(p.rate_hold);
  if (c.camera.render && c.camera.motion_blur_s > 0.0)
    throw std::invalid_argument("camera.motion_blur_s: the runner renders single exposures; set it to 0");
}

// The run's identity in run.json; a folder holding another identity is refused.
std::string RunJson(const Scenario& c, uint64_t identity) {
  std::ostringstream os;
  os << "{\n  \"format\": \"bacsim-run\",\n  \"identity\": \"" << Hex64(identity) << "\",\n  \"scenario\": \""
     << c.name << "\",\n  \"seed\": " << c.seed << ",\n  \"tracks\": " << c.protocol.tracks << "\n}\n";
  return os.str();
}

std::string IdentityIn(const std::string& run_json) {
  const auto k = run_json.find("\"identity\": \"");
  if (k == std::string::npos) return "";
  return run_json.substr(k + 13, 16);
}

struct TrackOutcome {
  TrackScores scores;
  std::vector<TypicalTrackRow> typical;
};

}  // namespace

sim::RigSpec RigOf(const Scenario& s) {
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
  return noise::SplitMix64(noise::SplitMix64(base_seed) ^ static_cast<uint64_t>(track));
}

fusion::ImuNoiseDensities DensitiesOf(const noise::ImuErrorParams& p) {
  fusion::ImuNoiseDensities d;
  // The solve takes one density per IMU: the largest axis (conservative), floored so that an
  // ideal IMU still has a finite weight.
  d.noise_density = std::max(p.gyroscope_noise_density.maxCoeff(), 1e-6);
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

RunResult RunExperiment(const Scenario& config, const RunOptions& options) {
  const auto t_start = Clock::now();
  ValidateConfig(config);
  const Protocol& p = config.protocol;
  const int n_imus = static_cast<int>(config.imus.size());
  const int threads = options.threads > 0 ? options.threads
                                          : std::max(1u, std::thread::hardware_concurrency());
  RunResult result;
  result.tracks_total = p.tracks;
  const std::string resolved_yaml = ResolvedScenarioYaml(config);

  // Output folder and run identity.
  if (options.out_dir.empty()) throw std::invalid_argument("no output folder given (--out)");
  const fs::path out(options.out_dir);
  std::error_code ec;
  fs::create_directories(out / "tracks", ec);
  if (ec) throw std::runtime_error("cannot create output folder " + (out / "tracks").string() + ": " + ec.message());
  const uint64_t identity = Fnv1a64(resolved_yaml + "\nseed=" + std::to_string(config.seed));
  const fs::path run_json = out / "run.json";
  if (fs::exists(run_json)) {
    const std::string there = IdentityIn(ReadTextFile(run_json));
    if (there != Hex64(identity))
      throw std::invalid_argument("output folder " + out.string() + " holds a different run (identity " + there +
                                  ", this run " + Hex64(identity) + "): choose another --out or delete it");
    if (!options.resume)
      throw std::invalid_argument("output folder " + out.string() +
                                  " holds this run already: pass --resume to continue it, or choose another --out");
  }
  WriteAtomically(run_json, RunJson(config, identity));
  WriteAtomically(out / "scenario.resolved.yaml", resolved_yaml);

  // The screen texture, generated from the tag family's code bits.
  const sim::TagBoard board = sim::MakeTagBoard(config.screen);
  const sim::ScreenModel screen = sim::MakeScreenModel(board, (out / "tag_board.png").string());

  Progress progress(options.progress, p.tracks, 0);

  // Stage A, once per rig: the calibration track, rendered by all threads (frame j by thread
  // j mod threads; each frame's pixel noise depends only on j), then solved per IMU.
  std::vector<fusion::GyroCalibration> calibs;
  std::vector<fusion::ImuNoiseDensities> densities;
  for (const auto& imu : config.imus) densities.push_back(DensitiesOf(imu.errors));
  const fs::path calib_yaml = out / "calib.yaml";
  const fs::path offset_file = out / "time_offset_s.txt";
  std::map<std::string, std::string> metadata;
  // The camera-IMU time offset the references are stamped with: estimated on the calibration
  // track by cross-correlating angular speeds (sim/time_sync.h), as a real rig would; the true
  // one when stage A is skipped.
  double offset_s = config.camera.time_offset_s;
  if (p.stage_a == "truth") {
    for (const auto& imu : config.imus) calibs.push_back(imu.TrueCalibration());
    metadata["stage_a"] = "truth";
  } else if (options.resume && fs::exists(calib_yaml) && fs::exists(offset_file)) {
    calibs = fusion::ReadCalibrationYaml(calib_yaml.string()).calibs;
    offset_s = std::stod(ReadTextFile(offset_file));
    metadata["stage_a"] = "estimate (resumed from calib.yaml)";
  } else {
    const auto t0 = Clock::now();
    progress.Message("stage A: simulating and rendering the " + std::to_string(p.calibration_s) + " s calibration track");
    std::vector<sim::Track> parts(threads);
    std::vector<std::vector<fusion::Mat3>> covs(threads);
    std::vector<std::string> errors(threads);
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w)
      pool.emplace_back([&, w] {
        try {
          Worker worker(config, screen, board);
          parts[w] = worker.Simulate(config.calibration_motion, p.calibration_s, kCalibrationTrack, p.calibration_s,
                                     [&](int j) { return j % threads == w; }, &covs[w]);
        } catch (const std::exception& e) {
          errors[w] = e.what();
        }
      });
    for (auto& t : pool) t.join();
    for (const auto& e : errors)
      if (!e.empty()) throw std::runtime_error("stage A calibration track: " + e);
    sim::Track calib_track = parts[0];
    std::vector<fusion::Mat3> calib_cov = covs[0];
    for (int j = 0; j < calib_track.NumFrames(); ++j) {
      const int w = j % threads;
      calib_track.R_w_m_ref[j] = parts[w].R_w_m_ref[j];
      calib_track.ref_valid[j] = parts[w].ref_valid[j];
      calib_cov[j] = covs[w][j];
    }
    const auto t1 = Clock::now();
    result.timings_s["stage_a_simulate_render"] = Seconds(t0, t1);
    offset_s = sim::EstimateTimeOffset(calib_track.t_cam_s, calib_track.R_w_m_ref, calib_track.ref_valid,
                                       calib_track.w_meas)
                   .offset_s;
    {
      std::ostringstream os;
      os.precision(17);
      os << offset_s << "\n";
      WriteAtomically(offset_file, os.str());
    }
    const auto refs = ReferencesOf(calib_track, calib_cov, offset_s, p.calibration_s);
    progress.Message("stage A: solving with " + std::to_string(refs.size()) + " references");
    fusion::StageAOptions a_opt;
    a_opt.solve.num_threads = threads;
    a_opt.solve.rate_hold = HoldOf(p.rate_hold);
    const fusion::StageAResult a = fusion::CalibrateStageA(calib_track.w_meas, refs, densities, a_opt);
    result.timings_s["stage_a_solve"] = Seconds(t1, Clock::now());
    fusion::WriteCalibrationYaml(a, calib_yaml.string());
    calibs = a.calibs;
    // Stage A's accuracy against the truth the simulator knows.
    double worst_R_deg = 0.0, worst_C = 0.0;
    for (int i = 0; i < n_imus; ++i) {
      worst_R_deg = std::max(worst_R_deg, fusion::AngleBetween(calibs[i].R_m_i, calib_track.calib_true[i].R_m_i) * 180 / M_PI);
      worst_C = std::max(worst_C, (calibs[i].C - calib_track.calib_true[i].C).cwiseAbs().maxCoeff());
    }
    std::ostringstream os;
    os << "estimate: worst R_m_i error " << std::setprecision(3) << worst_R_deg << " deg, worst C element error "
       << worst_C << ", " << refs.size() << " references, " << a.time_s << " s";
    metadata["stage_a"] = os.str();
    for (const auto& w : a.warnings) progress.Message("stage A warning: " + w);
    if (!a.warnings.empty()) {
      std::string all;
      for (const auto& w : a.warnings) all += (all.empty() ? "" : "; ") + w;
      metadata["stage_a_warnings"] = all;
    }
  }

  // The tracks still to run.
  std::vector<int> todo;
  for (int k = 0; k < p.tracks; ++k) {
    if (options.resume && fs::exists(out / "tracks" / TrackDirName(k) / "done")) {
      ++result.tracks_resumed;
      continue;
    }
    todo.push_back(k);
  }
  Progress track_progress(options.progress, p.tracks, result.tracks_resumed);

  StageCOptions c_opt;
  c_opt.window = p.bac_window;
  c_opt.bac.max_condition = p.max_condition;
  c_opt.criterion = p.criterion;
  c_opt.bac2_imus = Bac2Imus(p.bac2_imus, n_imus);
  c_opt.hold = HoldOf(p.rate_hold);
  const bool score_camera = p.score_against == "camera";

  std::atomic<size_t> next{0};
  std::atomic<int> excluded{0}, ran{0};
  std::mutex timing_mutex;
  std::vector<std::string> fatal(threads);
  const auto t_tracks = Clock::now();
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w)
    pool.emplace_back([&, w] {
      try {
        Worker worker(config, screen, board);
        double t_sim = 0, t_bc = 0;
        for (size_t q; (q = next.fetch_add(1)) < todo.size();) {
          if (options.interrupt && options.interrupt->load()) break;
          const int k = todo[q];
          TrackOutcome o;
          o.scores.track = k;
          std::map<std::string, std::string> failed_methods;
          const auto a0 = Clock::now();
          try {
            std::vector<fusion::Mat3> cov;
            // Scored against the camera (section VI): the open loop's frames are measured too.
            const double duration_s = p.aided_s + p.open_loop_s + kTrackMargin_s;
            const sim::Track t = worker.Simulate(config.motion, duration_s, static_cast<uint64_t>(k),
                                                 score_camera ? duration_s : p.aided_s, [](int) { return true; }, &cov);
            const auto a1 = Clock::now();
            const auto refs = ReferencesOf(t, cov, offset_s, p.aided_s);
            int frames_aided = 0;
            for (int j = 0; j < t.NumFrames(); ++j) frames_aided += t.t_cam_exposure_s[j] <= p.aided_s + 1e-9;
            if (refs.size() < kMinValidFrameShare * frames_aided) {
              std::ostringstream os;
              os << "camera lost the screen: " << refs.size() << " of " << frames_aided << " aided frames measured";
              throw std::runtime_error(os.str());
            }
            std::vector<fusion::OrientationReference> score_frames;
            if (score_camera) score_frames = ReferencesOf(t, cov, offset_s, duration_s);
            ScoredTrack st = ScoreTrack(t, refs, calibs, densities, c_opt, p.aided_s, p.open_loop_s, k,
                                        score_frames, 1.0 / config.camera.rate_hz);
            t_sim += Seconds(a0, a1);
            t_bc += Seconds(a1, Clock::now());
            o.scores = std::move(st.scores);
            failed_methods = st.stage_c.failed_methods;
            o.typical = std::move(st.rows);
          } catch (const std::exception& e) {
            o.scores.excluded = true;
            o.scores.exclusion_reason = e.what();
            ++excluded;
          }
          const fs::path dir = out / "tracks" / TrackDirName(k);
          fs::create_directories(dir);
          WriteResultFolder(dir.string(), {o.scores});
          WriteMethodFailures(dir.string(), failed_methods);
          if (!o.typical.empty()) WriteTypicalTrackCsv((dir / "typical_track.csv").string(), o.typical);
          WriteAtomically(dir / "done", "1\n");
          ++ran;
          track_progress.Step();
        }
        std::lock_guard<std::mutex> lock(timing_mutex);
        result.timings_s["tracks_simulate_render"] += t_sim;
        result.timings_s["tracks_stage_b_c"] += t_bc;
      } catch (const std::exception& e) {
        fatal[w] = e.what();
      }
    });
  for (auto& t : pool) t.join();
  for (const auto& e : fatal)
    if (!e.empty()) throw std::runtime_error("track worker: " + e);
  result.timings_s["tracks_wall"] = Seconds(t_tracks, Clock::now());
  result.tracks_run = ran.load();
  if (options.interrupt && options.interrupt->load() && result.tracks_run + result.tracks_resumed < p.tracks) {
    result.interrupted = true;
    return result;
  }

  // Merge the per-track files, summarise, report.
  const auto t_sum = Clock::now();
  std::vector<TrackScores> tracks;
  std::vector<std::string> track_dirs;
  for (int k = 0; k < p.tracks; ++k) {
    track_dirs.push_back((out / "tracks" / TrackDirName(k)).string());
    auto one = ReadResultFolder(track_dirs.back());
    for (auto& s : one) tracks.push_back(std::move(s));
  }
  for (const auto& [method, why] : DropFailedMethods(track_dirs, &tracks)) {
    std::fprintf(stderr, "[bacsim] estimator '%s' %s\n", method.c_str(), why.c_str());
    metadata["failed_method_" + method] = why;
  }
  for (const auto& t : tracks) result.tracks_excluded += t.excluded;
  WriteResultFolder(out.string(), tracks);
  SummaryOptions s_opt;
  s_opt.seed = config.seed;
  result.summary = ComputeSummary(tracks, s_opt);
  const ExperimentSummary& summary = result.summary;
  try {
    const int typical = ChooseTypicalTrack(tracks, "bac", "ave", 1.0);
    fs::copy_file(out / "tracks" / TrackDirName(typical) / "typical_track.csv", out / "typical_track.csv",
                  fs::copy_options::overwrite_existing);
    metadata["typical_track"] = std::to_string(typical);
  } catch (const std::exception& e) {
    metadata["typical_track"] = std::string("none: ") + e.what();
  }
  result.timings_s["summary"] = Seconds(t_sum, Clock::now());
  result.timings_s["total_wall"] = Seconds(t_start, Clock::now());
  metadata["scenario"] = config.name;
  metadata["description"] = config.description;
  metadata["seed"] = std::to_string(config.seed);
  metadata["version"] = BACSIM_VERSION;
  metadata["threads"] = std::to_string(threads);
  {
    std::ostringstream os;
    os << std::setprecision(4) << offset_s * 1e3 << " ms used (true " << config.camera.time_offset_s * 1e3 << " ms)";
    metadata["camera_imu_time_offset"] = os.str();
  }
  metadata["imus"] = std::to_string(n_imus);
  metadata["resolved_scenario"] = "scenario.resolved.yaml";
  metadata["tracks_resumed"] = std::to_string(result.tracks_resumed);
  metadata["score_against"] = p.score_against;
  for (const auto& [k, v] : result.timings_s) {
    std::ostringstream os;
    os << std::setprecision(4) << v;
    metadata["time_" + k + "_s"] = os.str();
  }
  WriteSummaryJson((out / "summary.json").string(), summary, metadata);

  if (options.report) {
    const std::string script = options.report_script.empty() ? BACSIM_REPORT_SCRIPT : options.report_script;
    const std::string cmd = std::string(BACSIM_PYTHON3) + " '" + script + "' '" + out.string() + "'";
    const int rc = std::system(cmd.c_str());
    if (rc != 0) throw std::runtime_error("report generator failed (" + cmd + "), exit status " + std::to_string(rc));
    result.report_path = (out / "report.html").string();
  }
  return result;
}

}  // namespace bacsim::experiments
