// Datasets in the EuRoC/ASL layout, with the simulator's truth beside the measurements, and a
// reader that needs no MuJoCo. Times are written as integer nanoseconds, numbers with 17
// significant digits (a double survives the round trip bit for bit).
//
// DIR/dataset.yaml                          rig: per IMU name, folder, R_m_i, C0, position; camera
//                                           intrinsics (fx, fy, cx, cy, size, fovy), rate and
//                                           time offset; IMU rate; seed; frames written or not
// DIR/<imu>/data.csv                        #timestamp [ns],w_RS_S_x [rad s^-1],... measured rates
// DIR/<imu>/true.csv                        true rate, specific force f [m s^-2], bias b [rad s^-1]
//                                           and C(t) (row-major) per sample
// DIR/cam0/data.csv                         #timestamp [ns],filename (camera clock); PNG frames in
//                                           cam0/data/ when written by the renderer
// DIR/cam0/poses.csv                        camera-derived R_w_m: timestamp, valid, q_w, q_x, q_y, q_z
// DIR/cam0/truth.csv                        stamp, exposure [ns] (IMU clock), true p_w_m, q_w_m
// DIR/state_groundtruth_estimate0/data.csv  true pose of {M} in {W} at IMU rate (q_w first)
// DIR/groundtruth.tum, DIR/camera.tum       TUM "t x y z qx qy qz qw" (s) for evo; camera.tum has
//                                           the valid camera-derived orientations at their stamps
//                                           with the true positions
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bacsim/data/track.h"

namespace bacsim::data {

struct DatasetCamera {
  int width_px = 0;
  int height_px = 0;
  double fovy_deg = 0.0;      // [deg]
  double fx_px = 0.0;         // [px] (H/2) / tan(fovy/2)
  double fy_px = 0.0;         // [px]
  double cx_px = 0.0;         // [px] W/2
  double cy_px = 0.0;         // [px] H/2
  double rate_hz = 0.0;       // [Hz]
  double time_offset_s = 0.0; // [s] camera clock minus IMU clock
  double pixel_noise_sigma = 0.0;  // [grey levels] written for the record, not read back
};

// One IMU as a dataset records it: name (= its folder), mounting R_m_i, nominal C0, position.
struct DatasetImu {
  std::string name;
  Eigen::Matrix3d R_m_i = Eigen::Matrix3d::Identity();  // IMU frame -> {M}
  Eigen::Matrix3d C0 = Eigen::Matrix3d::Identity();     // nominal scale-misalignment of eq. (3)
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero(); // [m] IMU origin in {M}
};

// The rig a dataset describes besides its measurements; the simulator fills it from its own rig.
struct DatasetRig {
  std::vector<DatasetImu> imus;  // in the order of the track's IMUs
  DatasetCamera camera;          // intrinsics, size, fovy, rate (time offset: the track's)
};

struct Dataset {
  Track track;
  std::vector<Eigen::Vector3d> imu_positions_m;  // [m] per IMU, in {M}
  DatasetCamera camera;
  double imu_rate_hz = 0.0;
  uint64_t seed = 0;
  bool frames = false;                 // cam0/data/ holds the PNG frames
  std::vector<std::string> frame_files;  // cam0/data.csv's filename column
};

struct DatasetWriteOptions {
  double imu_rate_hz = 342.0;
  uint64_t seed = 0;
  bool frames = false;  // true: the frames are (being) written to FramePath(dir, stamp)
};

// cam0/data/<stamp ns>.png: where the renderer writes frame j (stamp on the camera clock).
std::string FrameFileName(double t_stamp_s);
std::string FramePath(const std::string& dir, double t_stamp_s);

// Creates dir (and cam0/data/ when frames) before simulation starts, so an unwritable folder is
// reported before any work. Throws std::runtime_error naming the folder and the system's reason.
void PrepareDatasetDir(const std::string& dir, bool frames);
// Creates dir and checks that a file can be written in it (same errors).
void PrepareOutputDir(const std::string& dir);

// Writes every file above. Throws std::invalid_argument on an inconsistent track or rig (IMU count
// or names differ), and std::runtime_error naming the file that cannot be written.
void WriteDataset(const std::string& dir, const Track& track, const DatasetRig& rig,
                  const DatasetWriteOptions& options);

// Reads a dataset written by WriteDataset. Throws std::runtime_error naming a missing file, and
// "file:line: what" for a malformed row (column count, number, timestamps that disagree).
Dataset ReadDataset(const std::string& dir);

// Nanoseconds of a time in seconds (rounded), and back.
int64_t ToNs(double t_s);
inline double FromNs(int64_t t_ns) { return static_cast<double>(t_ns) / 1e9; }

}  // namespace bacsim::data
