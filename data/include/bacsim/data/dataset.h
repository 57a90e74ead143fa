// Datasets in the EuRoC/ASL layout that the field's tools load (every folder 0-based, every
// timestamp an absolute integer nanosecond count, numbers with 17 significant digits so a double
// survives the round trip bit for bit), with the simulator's truth beside the measurements, and a
// reader that needs no MuJoCo (nor the simulator: the caller describes the rig in a DatasetRig).
//
// DIR/mav0/body.yaml                  the body frame {M} (= the camera frame cam0)
// DIR/mav0/imuK/data.csv              #timestamp [ns],w_RS_S_x..z [rad s^-1],a_RS_S_x..z [m s^-2]
//                                     measured gyro then accelerometer (7 columns; 4 without one)
// DIR/mav0/imuK/sensor.yaml           sensor_type imu, T_BS (sensor to body, 4x4 row-major), rate_hz,
//                                     gyroscope_/accelerometer_ noise_density and random_walk
// DIR/mav0/imuK/truth.csv             simulator only: true rate, specific force, gyro bias b, C(t)
//                                     (row-major) and accelerometer bias per sample
// DIR/mav0/cam0/data.csv              #timestamp [ns],filename (camera clock); PNG frames in
//                                     cam0/data/ when written by the renderer
// DIR/mav0/cam0/sensor.yaml           sensor_type camera, T_BS, rate_hz, resolution, pinhole
//                                     intrinsics [fu, fv, cu, cv], radial-tangential distortion
// DIR/mav0/cam0/truth.csv             simulator only: stamp, exposure [ns] (IMU clock), true p_w_m, q_w_m
// DIR/mav0/attitude0/data.csv         the orientation reference R_w_m of {M} at the frames it measured
//                                     (camera clock): q_RS_w, q_RS_x, q_RS_y, q_RS_z, then its rotation
//                                     covariance cov_xx, xy, xz, yy, yz, zz [rad^2] (right
//                                     perturbation, {M} axes) when the source gives one
// DIR/mav0/attitude0/sensor.yaml      sensor_type attitude, source, rate_hz, optional sigma_rad (the
//                                     1-sigma per axis of rows without a covariance)
// DIR/mav0/state_groundtruth_estimate0/data.csv   true pose of {M} in {W} at IMU rate, EuRoC's 17
//                                     columns (q_w first; velocity by central differences; biases of imu0)
// DIR/mav0/bacsim_truth.yaml          simulator only: epoch, seed, track, per IMU R_m_i, C0,
//                                     the constant C a stage A can recover from the track and the
//                                     spread of C(t) about it (stage_a_target.h; omitted for a
//                                     motion that does not determine it), accelerometer C,
//                                     position; camera fovy, time offset, pixel noise
// DIR/groundtruth.tum, DIR/attitude0.tum  TUM "t x y z qx qy qz qw" (s) for evo; attitude0.tum holds
//                                     the reference's orientations at their stamps with the true positions
// DIR/truth-imu.yaml, DIR/truth-camchain-imucam.yaml  the true calibration as Kalibr writes it
//                                     (calibration_io.h)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bacsim/data/track.h"
#include "bacsim/fusion/calibration.h"

namespace bacsim::data {

// Default origin of the absolute timestamps: 1.7e18 ns (November 2023). Simulated times t_s are
// written as kDefaultEpochNs + t_s * 1e9, so tools that reject stamps under 1 s load them.
constexpr int64_t kDefaultEpochNs = 1700000000000000000LL;

struct DatasetCamera {
  int width_px = 0;
  int height_px = 0;
  double fovy_deg = 0.0;           // [deg]
  double fx_px = 0.0;              // [px] (H/2) / tan(fovy/2)
  double fy_px = 0.0;              // [px]
  double cx_px = 0.0;              // [px] W/2
  double cy_px = 0.0;              // [px] H/2
  double rate_hz = 0.0;            // [Hz]
  double time_offset_s = 0.0;      // [s] camera clock minus IMU clock
  double pixel_noise_sigma = 0.0;  // [grey levels] written for the record, not read back
};

// One IMU as a dataset records it: name, mounting R_m_i, nominal C0, position, and the figures
// of its sensor.yaml. Its folder is imu<index>.
struct DatasetImu {
  std::string name;
  Eigen::Matrix3d R_m_i = Eigen::Matrix3d::Identity();            // IMU frame -> {M}
  Eigen::Matrix3d C0 = Eigen::Matrix3d::Identity();               // nominal scale-misalignment of eq. (3)
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();           // [m] IMU origin in {M}
  Eigen::Matrix3d accelerometer_C = Eigen::Matrix3d::Identity();  // f = C_a a_meas - b_a
  Eigen::Matrix3d g_sensitivity = Eigen::Matrix3d::Zero();        // [rad/s / (m/s^2)] gyro bias += G f
  double gyroscope_noise_density = 0.0;                           // [rad/s/sqrt(Hz)]
  double gyroscope_random_walk = 0.0;                             // [rad/s^2/sqrt(Hz)]
  double accelerometer_noise_density = 0.0;                       // [m/s^2/sqrt(Hz)]
  double accelerometer_random_walk = 0.0;                         // [m/s^3/sqrt(Hz)]
};

// The rig a dataset describes besides its measurements; the simulator fills it from its own rig.
struct DatasetRig {
  std::vector<DatasetImu> imus;  // in the order of the track's IMUs
  DatasetCamera camera;          // intrinsics, size, fovy, rate (time offset: the track's)
};

// What an IMU's sensor.yaml says.
struct DatasetImuSensor {
  Eigen::Matrix3d R_b_s = Eigen::Matrix3d::Identity();  // T_BS rotation: sensor into body {M}
  Eigen::Vector3d p_b_s = Eigen::Vector3d::Zero();      // [m] T_BS translation
  double rate_hz = 0.0;                                 // [Hz] sensor.yaml's rate_hz
  double update_rate_hz = 0.0;               // [Hz] the stamps' (data::UpdateRateHz): what Kalibr files state
  double gyroscope_noise_density = 0.0;      // [rad/s/sqrt(Hz)]
  double gyroscope_random_walk = 0.0;        // [rad/s^2/sqrt(Hz)]
  double accelerometer_noise_density = 0.0;  // [m/s^2/sqrt(Hz)]
  double accelerometer_random_walk = 0.0;    // [m/s^3/sqrt(Hz)]
};

struct Dataset {
  Track track;                                   // times t_s relative to epoch_ns
  std::vector<Eigen::Vector3d> imu_positions_m;  // [m] per IMU, in {M} (from T_BS)
  std::vector<DatasetImuSensor> imu_sensors;     // per IMU, from its sensor.yaml
  DatasetCamera camera;
  double imu_rate_hz = 0.0;
  uint64_t seed = 0;
  uint64_t track_index = 0;
  int64_t epoch_ns = kDefaultEpochNs;    // absolute stamp of t_s = 0
  bool frames = false;                   // cam0/data/ holds the PNG frames
  std::vector<std::string> frame_files;  // cam0/data.csv's filename column
  Eigen::MatrixXd a_meas;                // [m/s^2] 3N x K measured specific force (0 for 4-column files)
  // Per camera frame: the reference's rotation covariance [rad^2] where attitude0 gives one.
  std::vector<Eigen::Matrix3d> ref_cov;
  std::vector<bool> ref_has_cov;
  double ref_sigma_rad = 0.0;  // [rad] attitude0/sensor.yaml sigma_rad, 0 = not given
  // Per IMU, what a constant-C stage A can recover from this track (stage_a_target.h), as
  // bacsim_truth.yaml states it (C_constant_fit, C_constant_fit_spread); empty when it does not.
  std::vector<fusion::CalibrationTarget> stage_a_targets;
};

struct DatasetWriteOptions {
  double imu_rate_hz = 342.0;
  uint64_t seed = 0;
  uint64_t track = 0;  // track index, for the record
  int64_t epoch_ns = kDefaultEpochNs;
  bool frames = false;  // true: the frames are (being) written to FramePath(dir, stamp)
  // [m/s^2] 3N x K measured specific force and the accelerometer bias behind it (empty: 4-column
  // gyro-only IMU files).
  Eigen::MatrixXd a_meas;
  Eigen::MatrixXd a_bias;
  // Per camera frame rotation covariance of the reference [rad^2] (empty: no covariance columns).
  std::vector<Eigen::Matrix3d> ref_cov;
  double ref_sigma_rad = 0.0;  // [rad] attitude0 sigma_rad default, 0 = not written
  std::string ref_source = "camera";
};

// mav0/cam0/data/<stamp ns>.png: where the renderer writes frame j (stamp on the camera clock,
// relative to epoch_ns).
std::string FrameFileName(double t_stamp_s, int64_t epoch_ns = kDefaultEpochNs);
std::string FramePath(const std::string& dir, double t_stamp_s, int64_t epoch_ns = kDefaultEpochNs);

// Creates dir (and mav0/cam0/data/ when frames) before simulation starts, so an unwritable folder
// is reported before any work. Throws std::runtime_error naming the folder and the system's reason.
void PrepareDatasetDir(const std::string& dir, bool frames);
// Creates dir and checks that a file can be written in it (same errors).
void PrepareOutputDir(const std::string& dir);

// Writes every file above. Throws std::invalid_argument on an inconsistent track, rig (IMU count
// or names differ) or options, and std::runtime_error naming the file that cannot be written.
void WriteDataset(const std::string& dir, const Track& track, const DatasetRig& rig,
                  const DatasetWriteOptions& options);

// Reads a dataset written by WriteDataset (IMU files of 4 or 7 columns). The measurements
// (imuK/data.csv and sensor.yaml, attitude0, state_groundtruth_estimate0) go through
// ReadRecording (recording.h), the one reader of the layout, and so through its checks (finite
// values, rad/s-looking rates, integer-ns stamps, monotonicity, unit quaternions, rigid T_BS,
// positive definite covariances); on top, a simulated dataset drops no row, has no IMU gaps and
// every IMU and truth file has the ground truth's stamps. Throws std::runtime_error naming a
// missing file, "file: key" for a malformed yaml, and "file:line: what" for a malformed row
// (column count, number, timestamps that disagree, a row the sample rule drops).
Dataset ReadDataset(const std::string& dir);

// The rotation covariance [rad^2] of every camera frame for TrackReferences (references.h): the
// dataset's own where attitude0 gives one, else its sigma_rad, else default_sigma_rad, per axis.
std::vector<Eigen::Matrix3d> FrameCovariances(const Dataset& data, double default_sigma_rad);

// Nanoseconds of a time in seconds (rounded), and back.
int64_t ToNs(double t_s);
inline double FromNs(int64_t t_ns) { return static_cast<double>(t_ns) / 1e9; }

}  // namespace bacsim::data
