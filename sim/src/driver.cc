#include "bacsim/sim/driver.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "bacsim/core/so3.h"
#include "bacsim/noise/measure_track.h"
#include "bacsim/noise/seed.h"

namespace bacsim::sim {

namespace {

constexpr double kSameTime_s = 1e-9;  // events closer than this are one instant

Eigen::Matrix3d BodyRotation(const mjData* d, int body) {
  // xmat is row-major.
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
}

Eigen::Matrix3d QposRotation(const mjtNum* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

void SetQpos(mjtNum* qpos, const Eigen::Vector3d& p_w, const Eigen::Matrix3d& R_w_m) {
  const Eigen::Quaterniond q(R_w_m);
  qpos[0] = p_w.x();
  qpos[1] = p_w.y();
  qpos[2] = p_w.z();
  qpos[3] = q.w();
  qpos[4] = q.x();
  qpos[5] = q.y();
  qpos[6] = q.z();
}

struct Boundary {
  double t_s;
  bool imu;
  int frame;  // -1: none
};

}  // namespace

RigSimulator::RigSimulator(const RigSpec& rig, const ScreenModel& screen)
    : rig_(rig), mujoco_(LoadRigModel(rig, screen)) {
  const mjModel* m = mujoco_.model();
  rig_body_ = mujoco_.Id(mjOBJ_BODY, kRigBody);
  const int joint = mujoco_.Id(mjOBJ_JOINT, kRigJoint);
  qpos_adr_ = m->jnt_qposadr[joint];
  qvel_adr_ = m->jnt_dofadr[joint];
  for (int k = 0; k < static_cast<int>(rig_.imus.size()); ++k) {
    const int sensor = mujoco_.Id(mjOBJ_SENSOR, GyroSensorName(ImuSiteName(k)));
    gyro_adr_.push_back(m->sensor_adr[sensor]);
  }
  scratch_.reset(mj_makeData(m), [](mjData* d) { mj_deleteData(d); });
}

const mjData* RigSimulator::StateAt(double t_s) {
  if (!motion_) throw std::logic_error("RigSimulator::StateAt called outside Simulate");
  const mjModel* m = mujoco_.model();
  mjData* d = scratch_.get();
  SetQpos(d->qpos + qpos_adr_, motion_->p_w_m(t_s), motion_->R_w_m(t_s));
  const Eigen::Vector3d v = motion_->VelocityW(t_s);
  const Eigen::Vector3d w = motion_->RateM(t_s);
  for (int a = 0; a < 3; ++a) {
    d->qvel[qvel_adr_ + a] = v[a];
    d->qvel[qvel_adr_ + 3 + a] = w[a];
  }
  d->time = t_s;
  mj_forward(m, d);
  return d;
}

data::Track RigSimulator::Simulate(const Motion& motion, const SimOptions& options, uint64_t base_seed,
                                   uint64_t track_index, const CameraHook& hook) {
  data::Track tr = SimulateTruth(motion, options, base_seed, track_index, hook);
  ApplyImuErrors(rig_, options.imu_rate_hz, base_seed, track_index, &tr);
  return tr;
}

namespace {

// The options SimulateTruth refuses.
void CheckSimOptions(const SimOptions& options) {
  if (!(options.duration_s > 0.0) || !std::isfinite(options.duration_s)) {
    throw std::invalid_argument("simulate: duration_s must be > 0");
  }
  if (!(options.imu_rate_hz > 0.0) || !std::isfinite(options.imu_rate_hz)) {
    throw std::invalid_argument("simulate: imu_rate_hz must be > 0");
  }
  if (options.substeps < 1) throw std::invalid_argument("simulate: substeps must be >= 1");
}

// A track of K IMU samples dt_imu apart for n_imu IMUs and the frames of a camera at cam_rate
// (clock offset) with their exposure inside [0, t_last]: the times set, the truth sized, no
// reference valid yet.
data::Track TrackOfTimes(int K, double dt_imu, int n_imu, double cam_rate, double offset) {
  const double t_last = (K - 1) * dt_imu;
  const int j_first = std::max(0, static_cast<int>(std::ceil(offset * cam_rate - 1e-9)));
  const int j_last = static_cast<int>(std::floor((t_last + offset) * cam_rate + 1e-9));
  data::Track tr;
  tr.time_offset_s = offset;
  tr.t_imu_s.resize(K);
  for (int k = 0; k < K; ++k) tr.t_imu_s[k] = k * dt_imu;
  tr.w_true.t_s = tr.t_imu_s;
  tr.w_true.w.resize(3 * n_imu, K);
  tr.f_true.resize(3 * n_imu, K);
  tr.R_w_m.resize(K);
  tr.p_w_m.resize(K);
  const int n_frames = std::max(0, j_last - j_first + 1);
  for (int j = 0; j < n_frames; ++j) {
    tr.t_cam_s.push_back((j_first + j) / cam_rate);
    tr.t_cam_exposure_s.push_back(tr.t_cam_s.back() - offset);
  }
  tr.R_w_m_cam.resize(n_frames);
  tr.p_w_m_cam.resize(n_frames);
  tr.R_w_m_ref.assign(n_frames, Eigen::Matrix3d::Identity());
  tr.ref_valid.assign(n_frames, false);
  return tr;
}

// Sample instants inside step s (ending at tb) of substeps per IMU sample: the IMU sample (if the
// step is centred on one) and the camera exposures of tr from *next_frame on (advanced past
// them), in time order.
std::vector<Boundary> StepBoundaries(int s, int substeps, double tb, const data::Track& tr, int* next_frame) {
  std::vector<Boundary> bounds;
  const int n_frames = static_cast<int>(tr.t_cam_exposure_s.size());
  if (s % substeps == 0) bounds.push_back({tr.t_imu_s[s / substeps], true, -1});
  while (*next_frame < n_frames && tr.t_cam_exposure_s[*next_frame] < tb - kSameTime_s) {
    const double te = tr.t_cam_exposure_s[*next_frame];
    if (!bounds.empty() && std::abs(bounds[0].t_s - te) <= kSameTime_s) {
      bounds[0].frame = *next_frame;
    } else {
      bounds.push_back({te, false, *next_frame});
    }
    ++*next_frame;
  }
  std::sort(bounds.begin(), bounds.end(), [](const Boundary& x, const Boundary& y) { return x.t_s < y.t_s; });
  return bounds;
}

// A body's pose in a forwarded mjData.
struct BodyPose {
  Eigen::Matrix3d R_w_m;
  Eigen::Vector3d p_w_m;
};

BodyPose PoseOf(const mjData* d, int body) {
  return {BodyRotation(d, body), Eigen::Vector3d(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2])};
}

// IMU sample k of tr at the forwarded state d: the pose, every IMU's gyro sensor reading (at
// gyro_adr) and its specific force from the orientation, rate w_m, angular acceleration alpha_m
// and linear acceleration a_w.
void RecordImuSample(const mjData* d, int k, const BodyPose& pose, const RigSpec& rig, const std::vector<int>& gyro_adr,
                     const Eigen::Vector3d& w_m, const Eigen::Vector3d& alpha_m, const Eigen::Vector3d& a_w,
                     data::Track* tr) {
  tr->R_w_m[k] = pose.R_w_m;
  tr->p_w_m[k] = pose.p_w_m;
  for (int i = 0; i < static_cast<int>(rig.imus.size()); ++i) {
    const ImuSpec& imu = rig.imus[i];
    const Eigen::Vector3d w_i(d->sensordata[gyro_adr[i]], d->sensordata[gyro_adr[i] + 1],
                              d->sensordata[gyro_adr[i] + 2]);
    const Eigen::Vector3d f_i = imu.R_m_i.transpose() * SpecificForceM(pose.R_w_m, w_m, alpha_m, a_w, imu.position_m);
    tr->w_true.w.block<3, 1>(3 * i, k) = w_i;
    tr->f_true.block<3, 1>(3 * i, k) = f_i;
  }
}

// The synthetic reference without a camera hook: truth * Exp(n), n ~ N(0, sigma_rad^2) per axis.
struct SyntheticReference {
  std::mt19937_64 rng;
  std::normal_distribution<double> normal;
  double sigma_rad;
  Eigen::Matrix3d Draw(const Eigen::Matrix3d& R_w_m) {
    Eigen::Vector3d n;
    for (int a = 0; a < 3; ++a) n[a] = sigma_rad * normal(rng);
    return R_w_m * core::Exp(n);
  }
};

// Sets the free joint's velocity (qvel_adr in d) to the secant body rate and world velocity from
// its pose in d (qpos_adr) onto R_b, p_b dt later, constant over the step; returns the rate.
Eigen::Vector3d SetSecantVelocity(mjData* d, int qpos_adr, int qvel_adr, const Eigen::Matrix3d& R_b,
                                  const Eigen::Vector3d& p_b, double dt) {
  mjtNum* qpos = d->qpos + qpos_adr;
  const Eigen::Matrix3d R_a = QposRotation(qpos + 3);
  const Eigen::Vector3d p_a(qpos[0], qpos[1], qpos[2]);
  const Eigen::Vector3d w_m = core::Log(R_a.transpose() * R_b) / dt;
  const Eigen::Vector3d v_w = (p_b - p_a) / dt;
  for (int a = 0; a < 3; ++a) {
    d->qvel[qvel_adr + a] = v_w[a];
    d->qvel[qvel_adr + 3 + a] = w_m[a];
  }
  return w_m;
}

// Frame j of tr at the forwarded state d (model m) of simulator: its true pose, and its reference
// from the camera hook, or synthetic without one.
void RecordFrame(int j, const BodyPose& pose, const CameraHook& hook, const mjModel* m, const mjData* d,
                 RigSimulator* simulator, SyntheticReference* synthetic, data::Track* tr) {
  tr->R_w_m_cam[j] = pose.R_w_m;
  tr->p_w_m_cam[j] = pose.p_w_m;
  if (hook) {
    CameraFrame frame;
    frame.index = j;
    frame.t_stamp_s = tr->t_cam_s[j];
    frame.t_exposure_s = tr->t_cam_exposure_s[j];
    frame.R_w_m = pose.R_w_m;
    frame.p_w_m = pose.p_w_m;
    frame.model = m;
    frame.data = d;
    frame.simulator = simulator;
    const CameraReading reading = hook(frame);
    tr->ref_valid[j] = reading.valid;
    tr->R_w_m_ref[j] = reading.valid ? reading.R_w_m : Eigen::Matrix3d::Identity();
  } else {
    tr->R_w_m_ref[j] = synthetic->Draw(pose.R_w_m);
    tr->ref_valid[j] = true;
  }
}

}  // namespace

data::Track RigSimulator::SimulateTruth(const Motion& motion, const SimOptions& options, uint64_t base_seed,
                                        uint64_t track_index, const CameraHook& hook) {
  CheckSimOptions(options);
  const mjModel* m = mujoco_.model();
  mjData* d = mujoco_.data();
  const int n_imu = static_cast<int>(rig_.imus.size());
  const double dt_imu = 1.0 / options.imu_rate_hz;
  const int K = static_cast<int>(std::floor(options.duration_s * options.imu_rate_hz + 1e-9)) + 1;
  data::Track tr = TrackOfTimes(K, dt_imu, n_imu, rig_.camera.rate_hz, rig_.camera.time_offset_s);
  SyntheticReference synthetic{std::mt19937_64(TrackStreamSeed(base_seed, track_index, kReferenceStream)),
                               std::normal_distribution<double>(0.0, 1.0),
                               rig_.camera.synthetic_noise_deg * M_PI / 180.0};
  motion_ = &motion;
  mujoco_.Reset();

  // MuJoCo steps of length h centred on the IMU samples: step s of sample k spans
  // t_k + (s - 1/2) h .. t_k + (s + 1/2) h, so each gyro sample reads the secant rate of the step
  // around it (the instantaneous rate to O(h^2)), not of the step after it.
  const double h = dt_imu / options.substeps;
  const int n_steps = K * options.substeps;
  const auto step_begin = [&](int s) { return (s - 0.5) * h; };
  d->time = step_begin(0);
  Eigen::Matrix3d R_b;
  Eigen::Vector3d p_b, w_b, w_a;
  motion.PoseAndRate(d->time, &R_b, &p_b, &w_b);
  SetQpos(d->qpos + qpos_adr_, p_b, R_b);

  int next_frame = 0;
  for (int s = 0; s < n_steps; ++s) {
    const double ta = step_begin(s);
    const double tb = step_begin(s + 1);
    // Secant body rate and world velocity onto the Motion's pose at tb, constant over the step.
    w_a = w_b;
    motion.PoseAndRate(tb, &R_b, &p_b, &w_b);
    const Eigen::Vector3d w_m = SetSecantVelocity(d, qpos_adr_, qvel_adr_, R_b, p_b, tb - ta);
    // MuJoCo integrates the free joint up to each sample instant of the step.
    for (const Boundary& e : StepBoundaries(s, options.substeps, tb, tr, &next_frame)) {
      if (e.t_s > d->time) {
        mj_integratePos(m, d->qpos, d->qvel, e.t_s - d->time);
        d->time = e.t_s;
      }
      mj_forward(m, d);
      const BodyPose pose = PoseOf(d, rig_body_);
      if (e.imu) {
        // Specific force of the sample: MuJoCo's orientation and rate, the Motion's angular
        // acceleration (central difference of its rates at the step ends t_k -+ h/2) and
        // linear acceleration.
        const Eigen::Vector3d alpha_m = (w_b - w_a) / h;
        const Eigen::Vector3d a_w = motion.AccelerationW(e.t_s, pose.R_w_m, w_m, alpha_m);
        RecordImuSample(d, s / options.substeps, pose, rig_, gyro_adr_, w_m, alpha_m, a_w, &tr);
      }
      if (e.frame >= 0) RecordFrame(e.frame, pose, hook, m, d, this, &synthetic, &tr);
    }
    mj_integratePos(m, d->qpos, d->qvel, tb - d->time);
    d->time = tb;
  }
  motion_ = nullptr;
  return tr;
}

void ApplyImuErrors(const RigSpec& rig, double imu_rate_hz, uint64_t base_seed, uint64_t track_index, data::Track* tr) {
  const int n_imu = static_cast<int>(rig.imus.size());
  const int K = tr->NumImuSamples();
  if (tr->w_true.w.rows() != 3 * n_imu || tr->w_true.w.cols() != K || tr->f_true.rows() != 3 * n_imu ||
      tr->f_true.cols() != K) {
    throw std::invalid_argument("ApplyImuErrors: the track's true rates are not " + std::to_string(n_imu) + " IMUs x " +
                                std::to_string(K) + " samples");
  }
  tr->imu_names.clear();
  tr->calib_true.clear();
  std::vector<noise::ImuErrorParams> errors;
  for (const ImuSpec& imu : rig.imus) {
    tr->imu_names.push_back(imu.name);
    fusion::GyroCalibration c;
    c.C = imu.errors.C;
    c.R_m_i = imu.R_m_i;
    tr->calib_true.push_back(c);
    errors.push_back(imu.errors);
  }
  // The noise stage: each IMU's gyro and accelerometer over its own samples, from its own streams.
  noise::ImuMeasurements m =
      noise::MeasureTrack(errors, imu_rate_hz, base_seed, track_index, tr->w_true, tr->f_true, tr->imu_names);
  tr->w_meas = std::move(m.w_meas);
  tr->bias_true = std::move(m.gyro_bias);
  tr->C_true = std::move(m.gyro_C);
  tr->a_meas = std::move(m.a_meas);
  tr->a_bias = std::move(m.a_bias);
}

data::Track SimulateTrack(const RigSpec& rig, const MotionParams& motion, const SimOptions& options, uint64_t base_seed,
                          uint64_t track) {
  RigSimulator sim(rig);
  const Motion mo =
      MakeMotion(motion, rig.screen.distance_m, options.duration_s, TrackStreamSeed(base_seed, track, kMotionStream));
  return sim.Simulate(mo, options, base_seed, track);
}

}  // namespace bacsim::sim
