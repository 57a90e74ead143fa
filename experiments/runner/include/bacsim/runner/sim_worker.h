// The runner's track simulator: one thread's simulator and camera (MuJoCo model, OSMesa context,
// AprilTag detector). A track is the truth (physics, camera references: rendered + AprilTag, or
// synthetic) then the noise stage (noise::MeasureTrack through sim::ApplyImuErrors: gyro and
// accelerometer). The calibration stage, the track stage and `bacsim simulate` all call
// Worker::Simulate, so a track of a run and of a dataset come from one loop.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bacsim/data/track.h"
#include "bacsim/fusion/stage_clock.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/motion.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::runner {

// Thrown out of a simulation when the user interrupts (Ctrl-C).
struct Interrupted : std::exception {
  const char* what() const noexcept override { return "interrupted"; }
};

// Called after the camera measured a frame (rendered it and looked for the board), whatever it
// found; camera.WriteFramePng writes that frame when the worker renders whole frames.
using FrameMeasured = std::function<void(const sim::CameraFrame& frame, const sim::CameraReference& camera)>;

// With a truth folder, the truth motion and the camera references of a track are simulated once
// and cached there (truth_cache.h); the IMU errors are applied afterwards, every time.
class Worker {
 public:
  // whole_frame: render whole frames (CameraReferenceParams::whole_frame), to write them; the
  // measurements are the same either way.
  Worker(const scenario::Scenario& c, const sim::ScreenModel& screen, const sim::TagBoard& board,
         const std::filesystem::path& truth_dir, bool whole_frame = false);

  // Simulates a track of duration_s; the camera measures the frames exposed up to
  // reference_until_s whose index j is in part frame_offset of frame_stride (FrameInPart); `measured` is called
  // after each measured frame. The truth and references come from the cache when it holds them
  // for this key, else are simulated and cached. Returns the track with R_w_m_ref/ref_valid filled
  // and the references' covariances in *cov (rendered: the board pose's, 0 for a frame without
  // one; synthetic: synthetic_noise_deg^2 per axis). Throws Interrupted as soon as *interrupt is set.
  data::Track Simulate(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                       double reference_until_s, int frame_stride, int frame_offset, std::vector<core::Mat3>* cov,
                       const std::atomic<bool>* interrupt = nullptr, const FrameMeasured& measured = {});

  // Adds this worker's time so far, summed over its calls (wall time of its thread; "_cpu": the
  // thread's CPU time), to timings under prefix + stage: the camera's stages render, noise,
  // detect, track, pose, and simulate (the rest of Simulate: physics, IMU sampling, the cache).
  void AddTimes(const std::string& prefix, std::map<std::string, double>* timings) const;

  const sim::RigSpec& rig() const { return rig_; }

 private:
  void SimulateTruth(const sim::MotionParams& motion_params, double duration_s, uint64_t track_id,
                     double reference_until_s, int frame_stride, int frame_offset, data::Track* track,
                     std::vector<core::Mat3>* cov, const std::atomic<bool>* interrupt, const FrameMeasured& measured);

  const scenario::Scenario& config_;
  sim::RigSpec rig_;
  sim::RigSimulator sim_;
  sim::TagBoard board_;
  std::filesystem::path truth_dir_;
  sim::CameraReferenceParams camera_params_;
  std::string model_bytes_, texture_bytes_;
  std::unique_ptr<sim::CameraReference> camera_;
  sim::StageClock simulate_;  // whole Simulate calls
};

}  // namespace bacsim::runner
