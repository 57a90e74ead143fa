// Real (and simulated) multi-IMU recordings in the EuRoC/ASL layout, read without MuJoCo: the one
// reader of the layout, whoever wrote the folder.
//
// DIR/mav0/imuK/data.csv      #timestamp [ns], w_x, w_y, w_z [rad s^-1] (4 columns), optionally
//                             followed by a_x, a_y, a_z [m s^-2] (7 columns); K = 0, 1, ...
// DIR/mav0/imuK/sensor.yaml   optional: T_BS {cols: 4, rows: 4, data: [16 row-major]} (sensor to
//                             body; must be a rigid transform), rate_hz, gyroscope_noise_density,
//                             gyroscope_random_walk, accelerometer_noise_density,
//                             accelerometer_random_walk (a leading "%YAML:1.0" line is accepted)
// Reference orientation of the body, the first present of:
//   DIR/mav0/attitude0/data.csv                 #timestamp [ns], q_w, q_x, q_y, q_z, optionally
//                                               cov_xx, cov_xy, cov_xz, cov_yy, cov_yz, cov_zz
//                                               [rad^2] (tangent space, right perturbation);
//                                               attitude0/sensor.yaml: source, rate_hz, sigma_rad
//   DIR/mav0/vicon0/data.csv                    #timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z
//   DIR/mav0/state_groundtruth_estimate0/data.csv (EuRoC, 17 columns, q_w first)
// Ground truth (optional): state_groundtruth_estimate0, on the clock of imu0.
// Anything else (cameras, simulator truth files) is ignored by this reader.
//
// Sample rule, per file: every row has the column count of the first; a row with a non-finite
// value is dropped; a row whose stamp equals the
// previous kept stamp is dropped (duplicate); a row whose stamp is before it is dropped (non-
// monotonic); an interval longer than 2.5 median periods is a gap (kept; IMU rates are linearly
// interpolated across it). Each count is in the file's SampleCounts.
// Errors ("file:line: what", or "file: key K: what"): wrong column count or a number that does not
// parse; stamps whose median spacing looks like microseconds or seconds instead of ns; rates that
// look like deg/s (95th percentile of |w| above 10 rad/s while the same divided by 57.3 is a
// plausible body motion); a quaternion column set whose norm is not 1 (Euler angles, positions);
// a non-rigid T_BS; a covariance that is not positive definite; no imu0.
//
// Simulated datasets (dataset.h) are read through this reader too, so the same checks apply to
// them; ReadDataset adds the simulator's truth and the camera on top.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "bacsim/data/time_sync.h"

namespace bacsim::data {

struct SampleCounts {
  int rows = 0;           // data rows in the file
  int kept = 0;
  int nan_rows = 0;       // dropped: a value not finite
  int duplicates = 0;     // dropped: stamp equal to the previous kept one
  int non_monotonic = 0;  // dropped: stamp before the previous kept one
  int gaps = 0;           // intervals > 2.5 median periods (kept)
  double max_gap_s = 0.0; // [s] the longest interval
  int first_dropped_line = 0;  // 1-based file line of the first dropped row, 0 = none
};

struct RecordedImu {
  std::string name;           // folder name, e.g. imu0
  std::string file;           // its data.csv
  RateLog gyro;               // [s] on this IMU's clock, relative to Recording::epoch_ns; [rad/s]
  std::vector<int64_t> t_ns;  // [ns] the kept rows' absolute stamps, as in the file
  std::vector<int> line;      // 1-based file line of each kept row
  std::vector<Eigen::Vector3d> accel;  // [m/s^2] per sample, empty for 4-column files
  Eigen::Matrix4d T_BS = Eigen::Matrix4d::Identity();  // sensor to body (identity when absent)
  bool has_sensor_yaml = false;
  double rate_hz = 0.0;                    // [Hz] sensor.yaml, else from the median period
  double gyroscope_noise_density = 0.0;    // [rad/s/sqrt(Hz)], 0 = not given
  double gyroscope_random_walk = 0.0;      // [rad/s^2/sqrt(Hz)], 0 = not given
  double accelerometer_noise_density = 0.0;
  double accelerometer_random_walk = 0.0;
  // [s] sensor.yaml time_offset_s: t_imuK = t_imu0 + time_offset_s; NaN = not declared
  double time_offset_s = std::numeric_limits<double>::quiet_NaN();
  SampleCounts counts;
};

struct RecordedAttitude {
  std::string source;         // attitude0 | vicon0 | state_groundtruth_estimate0
  std::string file;
  std::vector<double> t_s;    // [s] on the source's clock, relative to Recording::epoch_ns
  std::vector<Eigen::Matrix3d> R_w_m;
  std::vector<Eigen::Vector3d> p_w_m;  // [m] positions where the file has them (vicon0, ground truth)
  std::vector<int64_t> t_ns;         // [ns] absolute stamps when the file's are integer ns, else empty
  std::vector<int> line;             // 1-based file line of each kept row
  std::vector<Eigen::Matrix3d> cov;  // [rad^2] per sample when the file has them, else empty
  double sigma_rad = 0.0;            // [rad] sensor.yaml sigma_rad, 0 = not given
  // [s] sensor.yaml time_offset_s: t_source = t_imu0 + time_offset_s; NaN = not declared
  double time_offset_s = std::numeric_limits<double>::quiet_NaN();
  SampleCounts counts;
  bool empty() const { return t_s.empty(); }
};

struct Recording {
  std::string dir;
  int64_t epoch_ns = 0;              // first stamp of imu0; every t_s is relative to it
  std::vector<RecordedImu> imus;     // imu0, imu1, ... in order
  RecordedAttitude reference;        // empty when no source exists
  RecordedAttitude ground_truth;     // empty when absent
};

// Throws std::runtime_error with the file, line or key (see above).
Recording ReadRecording(const std::string& dir);

// A gyro log in any CSV: a header line is detected (a first line that is not all numbers), then a
// time column and three rate columns [rad/s] (further columns ignored). Time in s or ns: "[ns]" or
// "[s]" in the header's first field decides, otherwise the median spacing (< 1: s, >= 1e5: ns).
// Same sample rule and unit checks as above; stamps in absolute s.
RateLog ReadGyroCsv(const std::string& path, SampleCounts* counts = nullptr);

// An orientation log in a CSV: time (as above), q_w, q_x, q_y, q_z [, 6 covariance columns].
RecordedAttitude ReadAttitudeCsv(const std::string& path);

// The deg/s check above on a log; throws std::runtime_error naming `file`.
void CheckRateUnits(const RateLog& log, const std::string& file);

// A one-line account of the sample rule's counts, e.g. "4883 rows, 2 duplicates dropped, 1 gap
// (max 0.05 s)".
std::string Describe(const SampleCounts& c);

}  // namespace bacsim::data
