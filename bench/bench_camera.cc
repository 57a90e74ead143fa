// Camera pipeline speed (render, noise, detection, pose, all together) at the default resolution,
// and board-orientation accuracy over a hand-held track against MuJoCo's exact camera pose.
//
//   bench_camera                       Google Benchmark timings; CPU = process CPU time over all
//                                      threads (llvmpipe rasterises in its own thread), so fps
//                                      counters are frames per core-second (LP_NUM_THREADS=1,
//                                      AprilTag threads 1); accuracy as counters of BM_Accuracy.
//   bench_camera --accuracy [--tag_size_m=X --distance_m=X --gap_m=X --margin_m=X --fovy_deg=X
//                --decimate=X --noise=X --seconds=X --seed=N]
//                                      median / p95 board-orientation error per solver, every
//                                      frame detected or tags tracked between detections.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bacsim/core/so3.h"
#include "bacsim/sim/board_pose.h"
#include "bacsim/sim/camera.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/motion.h"
#include "bacsim/sim/mujoco_model.h"
#include "bacsim/sim/render.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/sim/tag_tracking.h"

namespace bacsim::sim {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The sim helper's rig model with the generated board texture, and a hand-held track.
struct Setup {
  RigSpec rig = DefaultRigSpec();
  TagBoard board;
  std::unique_ptr<MujocoModel> model;
  Motion motion;

  Setup(const RigSpec& spec, double seconds, uint64_t seed)
      : rig(spec),
        board(MakeTagBoard(spec.screen)),
        motion(MakeMotion(MotionParams{}, spec.screen.distance_m, seconds, seed)) {
    const auto dir = std::filesystem::temp_directory_path() / "bacsim_bench_camera";
    std::filesystem::create_directories(dir);
    ScreenModel screen;
    screen.width_m = board.width_m;
    screen.height_m = board.height_m;
    screen.texture_png = (dir / ("board_" + std::to_string(seed) + ".png")).string();
    WriteTagBoardPng(board, 8, screen.texture_png);
    model = std::make_unique<MujocoModel>(LoadRigModel(rig, screen));
  }

  // Puts the rig at the track's pose at t_s (free joint: position, quaternion w first).
  void SetState(double t_s) {
    const Eigen::Quaterniond q(motion.R_w_m(t_s));
    const Eigen::Vector3d p = motion.p_w_m(t_s);
    const int qadr = model->model()->jnt_qposadr[model->Id(mjOBJ_JOINT, kRigJoint)];
    double* qpos = model->data()->qpos + qadr;
    qpos[0] = p.x(), qpos[1] = p.y(), qpos[2] = p.z();
    qpos[3] = q.w(), qpos[4] = q.x(), qpos[5] = q.y(), qpos[6] = q.z();
    mj_forward(model->model(), model->data());
  }
};

struct TrackStats {
  std::vector<double> err_deg;
  int frames = 0;
  int missing = 0;
  int tracked = 0;  // frames measured from tracked tags
  int lost = 0;     // frames where tracking did not fit and AprilTag detected afresh
  double seconds = 0.0;
  double Quantile(double q) const {
    if (err_deg.empty()) return 0.0;
    std::vector<double> v = err_deg;
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  }
};

TrackStats RunTrack(Setup& setup, const CameraParams& cam, const CameraReferenceParams& rp, double seconds,
                    uint64_t seed) {
  CameraReference ref(setup.model->model(), cam, setup.board, seed, rp);
  TrackStats s;
  const auto t0 = std::chrono::steady_clock::now();
  for (double t_s = 0.0; t_s < seconds; t_s += 1.0 / cam.rate_hz) {
    setup.SetState(t_s);
    const auto pose = ref.Measure(setup.model->data(), t_s);
    ++s.frames;
    if (!pose) {
      ++s.missing;
      continue;
    }
    s.err_deg.push_back(core::AngleBetween(pose->R_w_m, setup.motion.R_w_m(t_s)) * kRadToDeg);
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.tracked = static_cast<int>(ref.frames_tracked());
  s.lost = static_cast<int>(ref.tracking_lost());
  return s;
}

// ---------------------------------------------------------------- Google Benchmark timings

Setup& DefaultSetup() {
  static Setup setup(DefaultRigSpec(), 15.0, 1);
  return setup;
}

CameraParams Cam(bool noisy) {
  CameraParams c = DefaultSetup().rig.camera;
  if (!noisy) c.pixel_noise_sigma = 0.0;
  return c;
}

// A frame every 1/30 s along the track, wrapping around.
struct TrackCursor {
  int k = 0;
  double Next(Setup& s) {
    const double t_s = (k++ % 450) / 30.0;
    s.SetState(t_s);
    return t_s;
  }
};

// arg skip_depth: 1 = the depth buffer only where it can change a pixel (the default), 0 = always.
void BM_Render(benchmark::State& state) {
  Setup& s = DefaultSetup();
  Renderer r(s.model->model(), kCamera, s.rig.camera.width_px, s.rig.camera.height_px);
  r.SetSkipUnneededDepth(state.range(0) != 0);
  std::vector<uint8_t> grey(static_cast<size_t>(r.width_px()) * r.height_px());
  TrackCursor cur;
  for (auto _ : state) {
    state.PauseTiming();
    cur.Next(s);
    state.ResumeTiming();
    r.RenderGrey(s.model->data(), grey.data());
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  state.counters["without_depth"] =
      static_cast<double>(r.frames_without_depth()) / static_cast<double>(state.iterations());
}

void BM_RenderDrawOnly(benchmark::State& state) {
  Setup& s = DefaultSetup();
  Renderer r(s.model->model(), kCamera, s.rig.camera.width_px, s.rig.camera.height_px);
  std::vector<uint8_t> grey(static_cast<size_t>(r.width_px()) * r.height_px());
  TrackCursor cur;
  double read_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    cur.Next(s);
    state.ResumeTiming();
    r.Draw(s.model->data());
    state.PauseTiming();
    const auto t0 = std::chrono::steady_clock::now();
    r.Read(grey.data());
    read_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.ResumeTiming();
  }
  state.counters["read_ms"] = 1e3 * read_s / state.iterations();
}

void BM_Noise(benchmark::State& state) {
  GreyImage im;
  im.Resize(640, 480);
  std::fill(im.px.begin(), im.px.end(), 200);
  const PixelNoise noise(DefaultSetup().rig.camera.pixel_noise_sigma, 7);
  uint64_t k = 0;
  for (auto _ : state) noise.Apply(k++, &im);
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

// What PixelNoise::Apply replaced: one frame's 76,800 numbers drawn from std::mt19937_64 one at a
// time (seeded per frame the same way), without the table; compare with BM_Noise.
void BM_NoiseStdEngineDrawsOnly(benchmark::State& state) {
  uint64_t k = 0, sink = 0;
  for (auto _ : state) {
    std::seed_seq seq{7u, 0u, static_cast<uint32_t>(k), static_cast<uint32_t>(k >> 32)};
    std::mt19937_64 rng(seq);
    for (int i = 0; i < 640 * 480 / 4; ++i) sink += rng();
    ++k;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

// Detection alone on pre-rendered frames of the track; arg 0: noise, arg 1: 1 = ROI, 0 = full frame.
void BM_Detect(benchmark::State& state) {
  Setup& s = DefaultSetup();
  const CameraParams cam = Cam(state.range(0) != 0);
  Camera camera(s.model->model(), cam, 3);
  std::vector<GreyImage> frames;
  std::vector<PixelRect> rois;
  TrackCursor cur;
  for (int i = 0; i < 60; ++i) {
    cur.Next(s);
    frames.push_back(camera.Capture(s.model->data()));
    rois.push_back(state.range(1) ? PredictBoardRoi(s.board, camera.intrinsics(),
                                                    CameraRotationWM(s.model->data(), camera.camera_id()),
                                                    CameraPositionW(s.model->data(), camera.camera_id()),
                                                    CameraReferenceParams{}.roi_margin_px)
                                  : PixelRect{0, 0, cam.width_px, cam.height_px});
  }
  const TagDetector detector(CameraReferenceParams{}.detector);
  size_t i = 0, tags = 0;
  for (auto _ : state) {
    tags += detector.Detect(frames[i % frames.size()], &rois[i % frames.size()]).size();
    ++i;
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  state.counters["tags"] = static_cast<double>(tags) / state.iterations();
}

// Pose alone from the detections of pre-rendered frames; arg 0: 0 = joint, 1 = averaged.
void BM_Pose(benchmark::State& state) {
  Setup& s = DefaultSetup();
  const CameraParams cam = Cam(true);
  Camera camera(s.model->model(), cam, 3);
  const TagDetector detector(CameraReferenceParams{}.detector);
  const bool averaged = state.range(0) == 1;
  std::vector<std::vector<TagDetection>> dets;
  TrackCursor cur;
  for (int i = 0; i < 60; ++i) {
    cur.Next(s);
    dets.push_back(detector.Detect(camera.Capture(s.model->data()), nullptr, averaged ? &camera.intrinsics() : nullptr,
                                   s.board.params.tag_size_m));
  }
  BoardPoseParams bp;
  bp.solver = averaged ? BoardSolver::kAveraged : BoardSolver::kJoint;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SolveBoardPose(s.board, camera.intrinsics(), dets[i++ % dets.size()], bp));
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

// Tracking alone (the "track" stage): on 60 consecutive pre-rendered noisy frames of the track,
// each frame's tags found around the corners predicted from the two previous frames' detected
// poses (PredictPose, TrackTags); counter tracked: the share of frames whose tags all refined.
void BM_Track(benchmark::State& state) {
  Setup& s = DefaultSetup();
  const CameraParams cam = Cam(true);
  Camera camera(s.model->model(), cam, 3);
  const TagDetector detector(CameraReferenceParams{}.detector);
  std::vector<GreyImage> frames;
  std::vector<std::optional<BoardPose>> poses;
  TrackCursor cur;
  for (int i = 0; i < 60; ++i) {
    cur.Next(s);
    frames.push_back(camera.Capture(s.model->data()));
    poses.push_back(SolveBoardPose(s.board, camera.intrinsics(), detector.Detect(frames.back())));
  }
  const TrackingParams tp;
  std::vector<TagDetection> dets;
  size_t i = 0, tried = 0, tracked = 0;
  for (auto _ : state) {
    const size_t j = 2 + i++ % (frames.size() - 2);
    if (!poses[j - 1] || !poses[j - 2]) continue;
    Eigen::Matrix3d R_w_m;
    Eigen::Vector3d p_w_m;
    PredictPose(*poses[j - 1], &*poses[j - 2], &R_w_m, &p_w_m);
    ++tried;
    tracked += TrackTags(frames[j], s.board, camera.intrinsics(), R_w_m, p_w_m, s.board.ids, tp, &dets);
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  state.counters["tracked"] = static_cast<double>(tracked) / std::max<size_t>(1, tried);
}

// The whole pipeline, CameraReference::Measure; arg 0: noise, arg 1: RoiSource, arg 2: 1 = the
// defaults (only the screen region rendered and noised, no mipmaps where the screen is magnified),
// 0 = whole frames, always mipmapped (the same measurements, counter without_mipmaps: the
// fraction of frames rendered without).
void BM_Pipeline(benchmark::State& state) {
  Setup& s = DefaultSetup();
  CameraReferenceParams rp;
  rp.roi = static_cast<RoiSource>(state.range(1));
  rp.whole_frame = state.range(2) == 0;
  rp.skip_mipmaps_when_magnified = state.range(2) != 0;
  CameraReference ref(s.model->model(), Cam(state.range(0) != 0), s.board, 11, rp);
  TrackCursor cur;
  double region_px = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    const double t_s = cur.Next(s);
    state.ResumeTiming();
    benchmark::DoNotOptimize(ref.Measure(s.model->data(), t_s));
    region_px += static_cast<double>(ref.last_capture_region().Area());
  }
  const double frames = static_cast<double>(std::max<uint64_t>(1, ref.frames()));
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  // Each stage's CPU time a frame (the calling thread's, llvmpipe rasterising in it) and the
  // rendered share of the image.
  const CameraStageTimes& st = ref.stage_times();
  state.counters["render_ms"] = 1e3 * st.render.cpu_s / frames;
  state.counters["noise_ms"] = 1e3 * st.noise.cpu_s / frames;
  state.counters["track_ms"] = 1e3 * st.track.cpu_s / frames;
  state.counters["detect_ms"] = 1e3 * st.detect.cpu_s / frames;
  state.counters["region"] = region_px / frames / (640.0 * 480.0);
  state.counters["without_depth"] = static_cast<double>(ref.camera().renderer().frames_without_depth()) / frames;
  state.counters["missing"] = static_cast<double>(ref.missing_frames());
  state.counters["without_mipmaps"] =
      static_cast<double>(ref.frames_without_mipmaps()) / static_cast<double>(std::max<uint64_t>(1, ref.frames()));
}

// Accuracy over the 15 s track (450 frames); arg 0: noise, arg 1: 0 = joint, 1 = averaged.
void BM_Accuracy(benchmark::State& state) {
  Setup& s = DefaultSetup();
  CameraReferenceParams rp;
  rp.pose.solver = state.range(1) ? BoardSolver::kAveraged : BoardSolver::kJoint;
  TrackStats st;
  for (auto _ : state) st = RunTrack(s, Cam(state.range(0) != 0), rp, 15.0, 21);
  state.counters["median_deg"] = st.Quantile(0.5);
  state.counters["p95_deg"] = st.Quantile(0.95);
  state.counters["max_deg"] = st.Quantile(1.0);
  state.counters["missing"] = st.missing;
  state.counters["frames"] = st.frames;
}

BENCHMARK(BM_Render)->MeasureProcessCPUTime()->ArgNames({"skip_depth"})->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderDrawOnly)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Noise)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NoiseStdEngineDrawsOnly)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Detect)
    ->MeasureProcessCPUTime()
    ->ArgNames({"noise", "roi"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Track)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pose)->MeasureProcessCPUTime()->ArgNames({"averaged"})->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pipeline)
    ->MeasureProcessCPUTime()
    ->ArgNames({"noise", "roi", "fast"})
    ->Args({0, static_cast<int>(RoiSource::kRenderState), 1})
    ->Args({1, static_cast<int>(RoiSource::kRenderState), 1})
    ->Args({1, static_cast<int>(RoiSource::kTracking), 1})
    ->Args({1, static_cast<int>(RoiSource::kFullFrame), 1})
    ->Args({1, static_cast<int>(RoiSource::kRenderState), 0})
    ->Args({1, static_cast<int>(RoiSource::kFullFrame), 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Accuracy)
    ->ArgNames({"noise", "averaged"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// ---------------------------------------------------------------- --accuracy mode

bool Flag(const char* arg, const char* name, double* value) {
  const size_t n = std::strlen(name);
  if (std::strncmp(arg, name, n) != 0 || arg[n] != '=') return false;
  *value = std::atof(arg + n + 1);
  return true;
}

int AccuracyMain(int argc, char** argv) {
  RigSpec rig = DefaultRigSpec();
  CameraReferenceParams rp;
  double seconds = 15.0, seed = 21, noise = rig.camera.pixel_noise_sigma, fovy = rig.camera.fovy_deg;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--accuracy") == 0) continue;
    if (!(Flag(a, "--tag_size_m", &rig.screen.tag_size_m) || Flag(a, "--distance_m", &rig.screen.distance_m) ||
          Flag(a, "--gap_m", &rig.screen.gap_m) || Flag(a, "--margin_m", &rig.screen.margin_m) ||
          Flag(a, "--fovy_deg", &fovy) || Flag(a, "--decimate", &rp.detector.quad_decimate) ||
          Flag(a, "--noise", &noise) || Flag(a, "--seconds", &seconds) || Flag(a, "--seed", &seed))) {
      std::fprintf(stderr, "bench_camera: unknown argument '%s'\n", a);
      return 2;
    }
  }
  rig.camera.fovy_deg = fovy;
  Setup setup(rig, seconds, static_cast<uint64_t>(seed));
  std::printf("tag %.3f m, distance %.3f m, board %.3f x %.3f m, fovy %.1f deg, decimate %.1f\n", rig.screen.tag_size_m,
              rig.screen.distance_m, setup.board.width_m, setup.board.height_m, fovy, rp.detector.quad_decimate);
  std::printf("%-9s %-9s %-6s %7s %8s %8s %6s %8s %8s %8s %7s\n", "solver", "tags", "noise", "frames", "missing",
              "tracked", "lost", "median", "p95", "max", "fps");
  // The same frames for each row (a frame's pixels depend only on the state, seed and index).
  for (double sigma : {0.0, noise}) {
    for (int row = 0; row < 3; ++row) {
      CameraParams cam = rig.camera;
      cam.pixel_noise_sigma = sigma;
      cam.tracking = row == 1;
      rp.pose.solver = row == 2 ? BoardSolver::kAveraged : BoardSolver::kJoint;
      const TrackStats st = RunTrack(setup, cam, rp, seconds, static_cast<uint64_t>(seed) + 1);
      std::printf("%-9s %-9s %-6.1f %7d %8d %8d %6d %8.4f %8.4f %8.4f %7.1f\n", row == 2 ? "averaged" : "joint",
                  row == 1 ? "tracked" : "detected", sigma, st.frames, st.missing, st.tracked, st.lost,
                  st.Quantile(0.5), st.Quantile(0.95), st.Quantile(1.0), st.frames / st.seconds);
    }
  }
  return 0;
}

}  // namespace
}  // namespace bacsim::sim

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--accuracy") == 0) return bacsim::sim::AccuracyMain(argc, argv);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
