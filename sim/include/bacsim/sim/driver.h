// Runs MuJoCo: the free-jointed rig follows a Motion kinematically, the gyro sensors of the IMU
// sites are sampled at the IMU rate, the camera's exposures are hit exactly, noise/'s noise stage
// (measure_track.h) turns the true rates and specific forces into gyro and accelerometer output.
// One clock: IMU times k / imu_rate_hz from 0 are true time; camera frame j has the stamp
// j / camera_rate on the camera clock and its exposure at stamp - time_offset_s.
//
// Stepping: MuJoCo steps of period / substeps, centred on the IMU samples (step s of sample k
// spans t_k + (s -+ 1/2) h). Over each step the rig moves with the constant body rate and world
// velocity that take MuJoCo's pose exactly onto the Motion's pose at the step's end (secant
// rates: the pose never drifts from the Motion, and the rate of the step around a sample is the
// instantaneous rate to O(h^2)), set in qvel; MuJoCo integrates the free joint
// (mj_integratePos, the position update of mj_step: the rig is kinematic, so its dynamics, qacc
// and gravity play no part). At each sample instant inside a step (the IMU sample, any camera
// exposure) MuJoCo integrates up to it and mj_forward makes sensors, xmat and cam_xmat
// consistent with qpos/qvel there (after a plain mj_step those are still from the start of the step,
// qpos/qvel from its end; that pitfall does not arise). The gyro reading is exactly R_site^T cvel[0:3].
// Specific forces come from the Motion's analytic accelerations (MuJoCo's accelerometer would
// see the kinematic drive's step changes in velocity, not the hand's motion).
#pragma once

#include "bacsim/noise/seed.h"

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>

#include "bacsim/sim/motion.h"
#include "bacsim/sim/mujoco_model.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/rig_spec.h"
#include "bacsim/data/track.h"

namespace bacsim::sim {

struct SimOptions {
  double duration_s = 15.0;    // [s] last IMU sample at or before this time
  double imu_rate_hz = 342.0;  // [Hz]
  int substeps = 4;            // MuJoCo steps per IMU period (timestep = period / substeps)
};

// What the camera hook sees at one exposure; mujoco.data() is at exactly t_exposure_s
// (mj_forward done) and must not be changed by the hook.
class RigSimulator;
struct CameraFrame {
  int index = 0;              // frame index within the track
  double t_stamp_s = 0.0;     // [s] camera clock
  double t_exposure_s = 0.0;  // [s] IMU clock
  Eigen::Matrix3d R_w_m;      // true orientation
  Eigen::Vector3d p_w_m;      // [m] true position
  const mjModel* model = nullptr;
  const mjData* data = nullptr;
  RigSimulator* simulator = nullptr;  // for StateAt (motion blur over the exposure)
};

// The camera's measurement of one frame (CameraParams::render: rendered + AprilTag board pose).
struct CameraReading {
  bool valid = false;  // false: too few tags, frame missing
  Eigen::Matrix3d R_w_m = Eigen::Matrix3d::Identity();
};
using CameraHook = std::function<CameraReading(const CameraFrame&)>;

class RigSimulator {
 public:
  // Loads the rig's model file and applies rig and screen to it (LoadRigModel). Throws naming the
  // file and what is wrong.
  explicit RigSimulator(const RigSpec& rig, const ScreenModel& screen = {});

  const RigSpec& rig() const { return rig_; }
  MujocoModel& mujoco() { return mujoco_; }

  // Simulates one track: SimulateTruth, then ApplyImuErrors.
  data::Track Simulate(const Motion& motion, const SimOptions& options, uint64_t base_seed, uint64_t track,
                       const CameraHook& hook = {});
  // The truth of one track without the IMU measurements: poses, true rates and specific forces,
  // camera exposures and references (w_meas, bias_true, C_true, imu_names and calib_true stay
  // empty). Without a hook the reference is synthetic: truth * Exp(n), n ~ N(0,
  // synthetic_noise_deg^2) per axis of {M}, every frame valid. Nothing here depends on the IMU
  // error models, so the truth can be cached and measured again under other errors.
  // Throws std::invalid_argument on bad options.
  data::Track SimulateTruth(const Motion& motion, const SimOptions& options, uint64_t base_seed, uint64_t track,
                            const CameraHook& hook = {});

  // A scratch mjData (not the simulation's) set to the Motion's pose and rate at t_s, forwarded:
  // for rendering sub-exposures. Valid during Simulate only, until the next call.
  const mjData* StateAt(double t_s);

 private:
  RigSpec rig_;
  MujocoModel mujoco_;
  std::shared_ptr<mjData> scratch_;
  const Motion* motion_ = nullptr;
  int rig_body_ = -1;
  int qpos_adr_ = 0;
  int qvel_adr_ = 0;
  std::vector<int> gyro_adr_;
};

// The IMU measurements of a track's truth under the rig's error models, by the noise stage
// (noise::MeasureTrack): w_meas, bias_true, C_true, a_meas, a_bias, imu_names and calib_true. IMU
// k's noise is seeded with noise::SeedStream{base_seed, track, k}.
// Throws std::invalid_argument when the truth does not hold the rig's IMUs.
void ApplyImuErrors(const RigSpec& rig, double imu_rate_hz, uint64_t base_seed, uint64_t track, data::Track* tr);

// A track's streams (motion, synthetic reference, camera) are seeded by noise::TrackStreamSeed
// with the ids registered in noise/seed.h.
using noise::kMotionStream;
using noise::kReferenceStream;
using noise::TrackStreamSeed;

// One call: builds the rig, the Motion (MakeMotion seeded by TrackStreamSeed(.., kMotionStream))
// and simulates it with the synthetic reference.
data::Track SimulateTrack(const RigSpec& rig, const MotionParams& motion, const SimOptions& options, uint64_t base_seed,
                          uint64_t track);

}  // namespace bacsim::sim
