// One simulated track: the truth the simulator knows and the measurements it produced. Plain data,
// no MuJoCo needed; the experiment runner consumes it and dataset.h writes/reads it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bacsim/fusion/gyro_model.h"
#include "bacsim/fusion/integration.h"

namespace bacsim::data {

struct Track {
  std::vector<std::string> imu_names;  // one per IMU, the order of the 3N rows below

  // IMU clock (= true time), samples at imu_rate_hz from 0.
  std::vector<double> t_imu_s;                       // [s]
  std::vector<Eigen::Matrix3d> R_w_m;                // true camera orientation at t_imu_s
  std::vector<Eigen::Vector3d> p_w_m;                // [m] true camera position in {W} at t_imu_s
  fusion::MultiImuSeries w_true;                     // [rad/s] true rate of each IMU in its own frame
  fusion::MultiImuSeries w_meas;                     // [rad/s] measured rates (noise models applied)
  Eigen::MatrixXd f_true;                            // [m/s^2] 3N x K true specific force, IMU frames
  Eigen::MatrixXd bias_true;                         // [rad/s] 3N x K total bias b of eq. (3) per IMU
  std::vector<std::vector<Eigen::Matrix3d>> C_true;  // [IMU][sample] effective C(t) of eq. (3)
  std::vector<fusion::GyroCalibration> calib_true;   // nominal C0 and mounting R_m_i per IMU
  Eigen::MatrixXd a_meas;                            // [m/s^2] 3N x K measured specific force (accelerometer)
  Eigen::MatrixXd a_bias;                            // [m/s^2] 3N x K total accelerometer bias b_a per IMU

  // Camera: stamps on the camera clock, exposures on the IMU clock (stamp - time_offset_s).
  double time_offset_s = 0.0;              // [s] camera clock minus IMU clock
  std::vector<double> t_cam_s;             // [s] frame stamps, camera clock
  std::vector<double> t_cam_exposure_s;    // [s] exposure instants, IMU clock
  std::vector<Eigen::Matrix3d> R_w_m_cam;  // true camera orientation at the exposures
  std::vector<Eigen::Vector3d> p_w_m_cam;  // [m] true camera position at the exposures
  // Camera-derived reference (rendered + AprilTag, or synthetic truth + noise); invalid frames
  // are the ones the camera could not measure and carry the identity.
  std::vector<Eigen::Matrix3d> R_w_m_ref;
  std::vector<bool> ref_valid;

  int NumImus() const { return static_cast<int>(imu_names.size()); }
  int NumImuSamples() const { return static_cast<int>(t_imu_s.size()); }
  int NumFrames() const { return static_cast<int>(t_cam_s.size()); }
};

// Throws std::invalid_argument naming `who` and the field whose size disagrees with the others.
void ValidateTrack(const Track& track, const std::string& who);

}  // namespace bacsim::data
