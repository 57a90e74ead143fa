// Real (and simulated) multi-IMU recordings in the EuRoC/ASL layout, read without MuJoCo: the one
// reader of the layout, whoever wrote the folder.
//
// DIR/mav0/imuK/data.csv      #timestamp [ns], w_x, w_y, w_z [rad s^-1] (4 columns), optionally
//                             followed by a_x, a_y, a_z [m s^-2] (7 columns); K = 0, 1, ...
// DIR/mav0/imuK/sensor.yaml   optional: T_BS {cols: 4, rows: 4, data: [16 row-major]} (sensor to
//                             body; must be a rigid transform), rate_hz, gyroscope_noise_density,
//                             gyroscope_random_walk, accelerometer_noise_density,
//                             accelerometer_random_walk, time_offset_s (a leading "%YAML:1.0" line is
//                             accepted)
// Reference orientation of the body, the first present of:
//   DIR/mav0/attitude0/data.csv                 #timestamp [ns], q_w, q_x, q_y, q_z, optionally
//                                               cov_xx, cov_xy, cov_xz, cov_yy, cov_yz, cov_zz
//                                               [rad^2] (tangent space, right perturbation)
//   DIR/mav0/vicon0/data.csv                    #timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z
//   DIR/mav0/state_groundtruth_estimate0/data.csv (EuRoC, 17 columns, q_w first, or its first 8)
// each with an optional sensor.yaml beside it: source, rate_hz, sigma_rad, time_offset_s.
// Ground truth (optional): state_groundtruth_estimate0 (its own sensor.yaml, its own counts).
// Every source is read by ReadAttitudeCsv below, the one reader of orientation logs.
// Anything else (cameras, simulator truth files) is ignored by this reader.
//
// Clock offsets: a stream's sensor.yaml may declare time_offset_s [s], its clock minus imu0's:
// t_stream = t_imu0 + time_offset_s. imu0 is the time base: its own must be 0 or absent. The
// reader stores the declared value (NaN = not declared) and applies none: every t_s stays on the
// stream's own clock. Refused: a non-finite value, |value| > 1e6 s, a non-zero value for imu0.
//
// Sample rule, per file: every row has the column count of the first; a row with a non-finite
// value is dropped; a row whose stamp equals the previous kept stamp is dropped (duplicate); a
// row whose stamp is before it is dropped (non-monotonic), except a wrapped clock (below). The
// nominal period is 1 / rate_hz of the stream's sensor.yaml when given, else the median spacing;
// an interval longer than 1.5 nominal periods is a gap (kept; IMU rates are linearly interpolated
// across it), missing round(interval / period) - 1 samples (one dropped sample: one gap, one
// missing). Each count is in the file's SampleCounts.
// Wrapped clock: a 32-bit microsecond counter wraps at 2^32 us = 4294.967296 s. A backward jump
// of that size (2^32 * 1000 ns in an integer-ns file, 4294.967296 s in a seconds file), give or
// take 4 nominal periods + 1 % of it, is a wrap, not a non-monotonic row: 2^32 us is added to
// that row and every later one (again at each further wrap), the rows are kept,
// SampleCounts::wraps counts it and a warning names the first wrapped row.
// Errors ("file:line: what", or "file: key K: what"): wrong column count or a number that does not
// parse; stamps whose median spacing looks like microseconds or seconds instead of ns; rates that
// look like deg/s (95th percentile of |w| above 10 rad/s while the same divided by 57.3 is a
// plausible body motion); a quaternion column set whose norm is not 1 (Euler angles, positions);
// a non-rigid T_BS; a covariance that is not positive definite; a bad time_offset_s; no imu0.
//
// Simulated datasets (dataset.h) are read through this reader too, so the same checks apply to
// them; ReadDataset adds the simulator's truth and the camera on top.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/data/time_sync.h"

namespace bacsim::data {

// The wrap of a 32-bit microsecond counter: 2^32 us.
inline constexpr int64_t kClockWrapNs = 4294967296000;  // [ns]
inline constexpr double kClockWrapS = 4294.967296;      // [s]

struct SampleCounts {
  int rows = 0;  // data rows in the file
  int kept = 0;
  int nan_rows = 0;                  // dropped: a value not finite
  int duplicates = 0;                // dropped: stamp equal to the previous kept one
  int non_monotonic = 0;             // dropped: stamp before the previous kept one (not a wrap)
  int wraps = 0;                     // wraps of a 32-bit microsecond clock, unwrapped (rows kept)
  int first_wrap_line = 0;           // 1-based file line of the first wrapped row, 0 = none
  double period_s = 0.0;             // [s] the nominal period the gaps are counted in
  bool period_from_rate_hz = false;  // period_s is 1 / rate_hz of sensor.yaml (else the median spacing)
  double median_interval_s = 0.0;    // [s] the median spacing of the stamps, whatever rate_hz says
  int gaps = 0;                      // intervals > 1.5 nominal periods (kept)
  int64_t missing = 0;               // samples missing in the gaps: sum of round(interval / period_s) - 1
  double max_interval_s = 0.0;       // [s] the longest interval between kept rows, a gap or not
  int first_dropped_line = 0;        // 1-based file line of the first dropped row, 0 = none
  // "file:line: what" for what the reader repaired or found doubtful but kept (a wrapped clock;
  // a median spacing far from the nominal period).
  std::vector<std::string> warnings;
};

struct RecordedImu {
  std::string name;                    // folder name, e.g. imu0
  std::string file;                    // its data.csv
  RateLog gyro;                        // [s] on this IMU's clock, relative to Recording::epoch_ns; [rad/s]
  std::vector<int64_t> t_ns;           // [ns] the kept rows' absolute stamps, as in the file (unwrapped)
  std::vector<int> line;               // 1-based file line of each kept row
  std::vector<Eigen::Vector3d> accel;  // [m/s^2] per sample, empty for 4-column files
  Eigen::Matrix4d T_BS = Eigen::Matrix4d::Identity();  // sensor to body (identity when absent)
  bool has_sensor_yaml = false;
  double rate_hz = 0.0;                  // [Hz] sensor.yaml, else from the median period
  double gyroscope_noise_density = 0.0;  // [rad/s/sqrt(Hz)], 0 = not given
  double gyroscope_random_walk = 0.0;    // [rad/s^2/sqrt(Hz)], 0 = not given
  double accelerometer_noise_density = 0.0;
  double accelerometer_random_walk = 0.0;
  // [s] sensor.yaml time_offset_s: t_this_imu = t_imu0 + time_offset_s; NaN = not declared.
  double time_offset_s = std::numeric_limits<double>::quiet_NaN();
  bool has_time_offset() const { return !std::isnan(time_offset_s); }
  SampleCounts counts;
};

// [Hz] the rate an IMU's stamps run at, as the Kalibr files written for it state it (update_rate):
// sensor.yaml's rate_hz when the median stamp spacing agrees with it within 25 % (the reader's
// rule), else 1 / the median spacing. A rate_hz far from the stamps (1e7 for stamps at 342 Hz) is
// warned of by the reader and not copied into a Kalibr file.
inline double UpdateRateHz(const RecordedImu& imu) {
  const double med = imu.counts.median_interval_s;
  if (!(med > 0.0)) return imu.rate_hz;
  if (imu.rate_hz > 0.0 && std::abs(med * imu.rate_hz - 1.0) <= 0.25) return imu.rate_hz;
  return 1.0 / med;
}

struct RecordedAttitude {
  std::string source;  // the folder's name (attitude0 | vicon0 | state_groundtruth_estimate0)
                       // for DIR/data.csv, else the file's name
  std::string layout;  // how the file was read: attitude, attitude_cov, pose, euroc_groundtruth, tum
  std::string file;
  std::vector<double> t_s;  // [s] on the source's clock, relative to Recording::epoch_ns
                            // (ReadAttitudeCsv without an epoch: absolute)
  std::vector<Eigen::Matrix3d> R_w_m;
  std::vector<Eigen::Vector3d> p_w_m;  // [m] positions where the file has them (pose, ground truth, TUM)
  std::vector<int64_t> t_ns;           // [ns] absolute stamps when the file's are integer ns, else empty
  std::vector<int> line;               // 1-based file line of each kept row
  std::vector<Eigen::Matrix3d> cov;    // [rad^2] per sample when the file has them, else empty
  bool has_sensor_yaml = false;        // the sensor.yaml beside DIR/data.csv was read
  double rate_hz = 0.0;                // [Hz] sensor.yaml rate_hz, 0 = not given
  double sigma_rad = 0.0;              // [rad] sensor.yaml sigma_rad, 0 = not given
  // [s] sensor.yaml time_offset_s: t_source = t_imu0 + time_offset_s; NaN = not declared.
  double time_offset_s = std::numeric_limits<double>::quiet_NaN();
  bool has_time_offset() const { return !std::isnan(time_offset_s); }
  SampleCounts counts;  // counts.warnings: this source's warnings
  bool empty() const { return t_s.empty(); }
};

struct Recording {
  std::string dir;
  int64_t epoch_ns = 0;           // first stamp of imu0; every t_s is relative to it
  std::vector<RecordedImu> imus;  // imu0, imu1, ... in order
  RecordedAttitude reference;     // empty when no source exists
  RecordedAttitude ground_truth;  // empty when absent
  // Every stream's counts.warnings: the IMUs in order, the reference, the ground truth (when it is
  // another file than the reference).
  std::vector<std::string> warnings;
};

// Throws std::runtime_error with the file, line or key (see above).
Recording ReadRecording(const std::string& dir);

// A gyro log in any CSV: a header line is detected (a first line that is not all numbers), then a
// time column and three rate columns [rad/s] (further columns ignored). Time in s or ns: "[ns]" or
// "[s]" in the header's first field decides, otherwise the median spacing (< 1: s, >= 1e5: ns).
// Same sample rule (the median spacing as the nominal period), wrap rule and unit checks as
// above; stamps in absolute s. The counts (with their warnings) go to `counts` when given.
RateLog ReadGyroCsv(const std::string& path, SampleCounts* counts = nullptr);

// How ReadAttitudeCsv reads: ReadRecording passes its epoch and each source folder's columns.
struct AttitudeReadOptions {
  // [ns] when set: the stamps must be integer ns and t_s is relative to it; otherwise t_s is
  // absolute [s] and the time unit is detected as for ReadGyroCsv (TUM: seconds).
  std::optional<int64_t> epoch_ns;
  // The CSV column counts accepted (a source folder's layouts); empty: every layout below.
  std::vector<size_t> columns;
};

// The one reader of orientation logs: every layout a recording's source may have, and TUM.
// `path` is a file, or a source folder DIR (then DIR/data.csv is read); for DIR or a file named
// data.csv the sensor.yaml beside it is read when present (rate_hz, sigma_rad, time_offset_s).
// The layout:
//   - Whitespace-separated (the first line that is not a '#' comment has no comma): TUM,
//     t x y z qx qy qz qw (w last), t in seconds, '#' lines are comments (layout tum).
//   - Otherwise CSV, and the column count decides: 5 = attitude0 t, q_w, q_x, q_y, q_z
//     (attitude); 11 = the same and cov_xx, cov_xy, cov_xz, cov_yy, cov_yz, cov_zz [rad^2]
//     (attitude_cov); 8 = t, p_x, p_y, p_z, q_w, q_x, q_y, q_z (pose: vicon0, or the first 8
//     columns of the ground truth); 17 = EuRoC ground truth t, p xyz, q wxyz, v xyz, gyro bias
//     xyz, accel bias xyz (euroc_groundtruth).
//   - A CSV header naming the quaternion (q_w, q_RS_w, qw and the x, y, z alike; units in [...]
//     ignored) must name it at the layout's columns; named x, y, z, w there, it is read w last
//     (a TUM trajectory written with commas). Named elsewhere or in another order: refused.
// Stamps and sample rule as above (the nominal period from sensor.yaml's rate_hz when given).
RecordedAttitude ReadAttitudeCsv(const std::string& path, const AttitudeReadOptions& options = {});

// The deg/s check above on a log; throws std::runtime_error naming `file`.
void CheckRateUnits(const RateLog& log, const std::string& file);

// A one-line account of the sample rule's counts, e.g. "4883 rows, 2 duplicate stamps dropped, 3
// gaps (5 samples missing, longest 0.0088 s)" or "4883 rows, no gap (longest interval 0.00293 s)".
std::string Describe(const SampleCounts& c);

}  // namespace bacsim::data
