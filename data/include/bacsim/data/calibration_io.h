// Stage A results as our own yaml file: one map imu<i> per IMU (0-based) with C, R_m_i, their
// 1-sigma uncertainties and joint covariance (order in covariance_order; R_m_i as a right
// perturbation in rad), the gyro densities used, the last bias, and the solve's final cost,
// iterations and time; the biases over time in a CSV beside it (key bias_file). Read back by
// `bacsim fuse`. Below: the same result as Kalibr's files.
#pragma once

#include <string>
#include <vector>

#include "bacsim/fusion/calibration.h"
#include "bacsim/core/so3.h"
#include "bacsim/core/text_io.h"

namespace bacsim::data {

// The yaml text of a result (full double precision); bias_file names the bias CSV (empty: none).
// The per-reference orientation states are not written.
std::string CalibrationToYaml(const fusion::StageAResult& result, const std::string& bias_file = "");
// Writes BiasCsv to <path stem>-bias.csv beside path, then CalibrationToYaml to path, each
// atomically (WriteAtomically), so that a calib.yaml on disk always has its bias file; throws
// std::runtime_error naming the path when it cannot. Every file of CalibrationOutputFiles is
// checked first (CheckCalibrationOutput), so that nothing is written beside a refused path.
void WriteCalibrationYaml(const fusion::StageAResult& result, const std::string& path,
                          core::Parent parent = core::Parent::kMustExist);
// The files a calibration at `path` is written to: path, <stem>-bias.csv, and the Kalibr-style
// <stem>-imu.yaml and <stem>-camchain-imucam.yaml that `calibrate` and `evaluate` write beside it.
std::vector<std::string> CalibrationOutputFiles(const std::string& path);
// CheckOutputFile of each of them (text_io.h: absent or a regular file, not a link; the folder must
// exist unless parent is kCreate); throws naming the first refused one.
void CheckCalibrationOutput(const std::string& path, core::Parent parent = core::Parent::kMustExist);

// Parses a file written by CalibrationToYaml (R_w_m, t_ref_s and the bias track stay empty).
// Throws std::runtime_error naming the file and key that is missing or malformed, and
// std::invalid_argument when a calibration read is not valid (ValidateCalibration).
fusion::StageAResult CalibrationFromYaml(const std::string& text, const std::string& source = "<string>");
// Reads a file written by WriteCalibrationYaml with its bias CSV (errors name file and line).
fusion::StageAResult ReadCalibrationYaml(const std::string& path);

// ---------------------------------------------------------------------------------------------
// Kalibr-style files beside our own: what Kalibr's multi-IMU calibration writes and reads.
//
// Directions: our correction is w = C w_meas - b (eq. 4); Kalibr's scale-misalignment model is
// w_meas = M w + b_k, so M = C^-1 and b_k = C^-1 b. Kalibr's T_i_b maps the reference IMU (imu0)
// into IMU i: T_i_b = T_m_i^-1 T_m_0. T_cam_imu maps imu0 into the camera. timeshift_cam_imu is
// t_imu = t_cam + timeshift, the opposite sign of our camera-minus-IMU offset.
//
// No "%YAML:1.0" first line (which OpenCV's FileStorage, and so OpenVINS, expects): it is not
// valid YAML, and Kalibr's own reader (a YAML parser) and yaml-cpp reject it. A reader through
// OpenCV prepends it.

struct KalibrImu {
  std::string rostopic = "/imu0";
  double update_rate_hz = 0.0;                          // [Hz]
  double gyroscope_noise_density = 0.0;                 // [rad/s/sqrt(Hz)]
  double gyroscope_random_walk = 0.0;                   // [rad/s^2/sqrt(Hz)]
  double accelerometer_noise_density = 0.0;             // [m/s^2/sqrt(Hz)]
  double accelerometer_random_walk = 0.0;               // [m/s^3/sqrt(Hz)]
  core::Mat3 C = core::Mat3::Identity();                // our correction matrix (eq. 4)
  core::Mat3 accelerometer_C = core::Mat3::Identity();  // f = C_a a_meas - b_a (nominal: I)
  core::Mat3 A = core::Mat3::Zero();                    // [rad/s per m/s^2] g-sensitivity (0: not modelled)
  core::Vec3 b = core::Vec3::Zero();                    // [rad/s] our bias b (eq. 4)
  core::Mat3 R_m_i = core::Mat3::Identity();            // mounting of the IMU in the body/camera {M}
  core::Vec3 p_m_i = core::Vec3::Zero();                // [m] IMU origin in {M}
  double time_offset_s = 0.0;                           // [s] this IMU's clock minus imu0's
};

struct KalibrCamera {
  std::string rostopic = "/cam0/image_raw";
  int width_px = 0;
  int height_px = 0;
  std::vector<double> intrinsics;                 // [px] fu, fv, cu, cv
  std::vector<double> distortion = {0, 0, 0, 0};  // radial-tangential k1, k2, p1, p2
  core::Mat3 R_m_c = core::Mat3::Identity();      // camera frame into {M}
  core::Vec3 p_m_c = core::Vec3::Zero();          // [m]
  double time_offset_s = 0.0;                     // [s] camera clock minus IMU clock
};

// Every number is written as a YAML float (fusion::FloatNumber: 320.0, 0.0, 1.0e-05), the
// resolution alone as integers: Kalibr's reader refuses integer-typed intrinsics and time shifts.
//
// <stem>-imu.yaml: Kalibr's results layout, top-level imu0, imu1, ... each with T_i_b,
// accelerometers {M = C_a^-1}, gyroscopes {A, C_gyro_i = I, M, bias}, model scale-misalignment,
// time_offset, and the input keys below. Throws std::invalid_argument on no IMUs or a singular
// C or accelerometer_C.
std::string KalibrImuYaml(const std::vector<KalibrImu>& imus);
// The input file Kalibr's --imu takes, one per IMU, at top level: rostopic, update_rate and the
// four noise densities.
std::string KalibrImuInputYaml(const KalibrImu& imu);
// Where IMU i's input file goes beside a results file: calib-imu.yaml -> calib-imu<i>.yaml.
std::string KalibrImuInputPath(const std::string& imu_path, size_t i);
// camchain: cam0 with T_cam_imu (imu0 into the camera), cam_overlaps (empty: one camera),
// camera_model, distortion, intrinsics, resolution, rostopic and timeshift_cam_imu.
std::string KalibrCamchainYaml(const KalibrCamera& camera, const std::vector<KalibrImu>& imus);
// Writes KalibrImuYaml to imu_path and each KalibrImuInputYaml to KalibrImuInputPath(imu_path, i),
// every path checked (CheckOutputFile) before the first is written.
void WriteKalibrImuFiles(const std::vector<KalibrImu>& imus, const std::string& imu_path);

// Bias time series of a result as CSV: "imu,t_begin [s],t_end [s],b_x [rad s^-1],b_y,b_z", one
// row per piece per IMU, 17 significant digits.
std::string BiasCsv(const fusion::StageAResult& result);

// WriteKalibrImuFiles(imus, imu_path) and KalibrCamchainYaml to camchain_path (std::runtime_error
// naming a path that cannot be written).
void WriteKalibrFiles(const std::vector<KalibrImu>& imus, const KalibrCamera& camera, const std::string& imu_path,
                      const std::string& camchain_path);

}  // namespace bacsim::data
