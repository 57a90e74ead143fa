#include "sim_worker.h"

#include <cmath>

#include "bacsim/experiments/runner.h"
#include "bacsim/data/references.h"

namespace bacsim::experiments {

namespace {

constexpr uint64_t kCameraStream = 0x63616dULL;  // "cam": pixel noise of a track

// The detector searches the whole frame: at the default geometry the screen fills most of it,
// and cropping to the predicted screen region was slower (bench_camera BM_Pipeline: 215 fps full
// frame vs 180 fps region, with pixel noise, one core).
sim::CameraReferenceParams CameraParamsOf() {
  sim::CameraReferenceParams p;
  p.roi = sim::RoiSource::kFullFrame;
  return p;
}

}  // namespace

Worker::Worker(const Scenario& c, const sim::ScreenModel& screen, const sim::TagBoard& board)
    : config_(c), rig_(RigOf(c)), sim_(rig_, screen), board_(board) {
  if (c.camera.render)
    camera_ = std::make_unique<sim::CameraReference>(sim_.mujoco().model(), c.camera, board_, 0, CameraParamsOf());
}

data::Track Worker::Simulate(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                            double reference_until_s, const std::function<bool(int)>& wanted,
                            std::vector<fusion::Mat3>* cov, const std::atomic<bool>* interrupt,
                            const std::function<void()>& measured) {
  sim::SimOptions opt;
  opt.duration_s = duration_s;
  opt.imu_rate_hz = config_.imu_rate_hz;
  const sim::Motion motion = sim::MakeMotion(motion_params, config_.screen.distance_m, duration_s,
                                             sim::TrackStreamSeed(config_.seed, track_id, sim::kMotionStream));
  cov->clear();
  const double synth_var = std::pow(config_.camera.synthetic_noise_deg * M_PI / 180.0, 2);
  if (!camera_) {
    data::Track t = sim_.Simulate(motion, opt, config_.seed, track_id);
    cov->assign(t.NumFrames(), fusion::Mat3::Identity() * synth_var);
    return t;
  }
  camera_->Reset(sim::TrackStreamSeed(config_.seed, track_id, kCameraStream));
  std::vector<fusion::Mat3> covs;
  sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    if (interrupt && interrupt->load()) throw Interrupted();
    sim::CameraReading r;
    if (static_cast<int>(covs.size()) <= f.index) covs.resize(f.index + 1, fusion::Mat3::Zero());
    if (f.t_exposure_s > reference_until_s + 1e-9 || !wanted(f.index)) return r;
    const auto pose = camera_->Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (measured) measured();
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    covs[f.index] = pose->cov_rot;
    return r;
  };
  data::Track t = sim_.Simulate(motion, opt, config_.seed, track_id, hook);
  covs.resize(t.NumFrames(), fusion::Mat3::Zero());
  *cov = std::move(covs);
  return t;
}

std::vector<fusion::OrientationReference> ReferencesOf(const data::Track& t, const std::vector<fusion::Mat3>& cov,
                                                       double time_offset_est_s, double until_s) {
  data::ReferenceOptions o;
  o.time_offset_s = time_offset_est_s;
  o.until_s = until_s;
  o.cov_floor_rad2 = 1e-8;  // a reference is never better than 1e-4 rad per axis
  return data::TrackReferences(t, cov, o);
}

}  // namespace bacsim::experiments
