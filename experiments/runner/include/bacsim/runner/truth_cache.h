// The truth of a track simulated once and kept in the run folder: poses, true rates and specific
// forces, camera exposures, and the camera references with their covariances (rendered + AprilTag,
// or synthetic). IMU errors are applied afterwards (sim::ApplyImuErrors), so runs that differ only
// in IMU error models or in protocol keys that do not change the truth (a sweep over them) reuse
// the same files instead of simulating and rendering again.
//
// A cache file holds its key: the text of everything the truth depends on (TruthKey). A file with
// another key (scenario, seed or code changed) or a damaged one is stale: it is never used, the
// caller simulates again and overwrites it.
//
// The cache is on by default (OUT/truth of the run or sweep folder) and may be moved or turned off
// (RunOptions/SweepOptions::truth_cache, `--truth-cache DIR|off`). Off, every track is simulated
// and rendered in memory and nothing is written: the numbers are the same (the IMU errors are
// applied to the same truth either way), a sweep then simulates every point again.
//
// File (one reader and one writer, both here): the line "bacsim-truth-cache 1", the line
// "key <bytes>" and the key text, the line "payload <bytes> <FNV-1a 64 of the payload, hex>" and
// the payload: int64 counts K (IMU samples), N (IMUs), F (camera frames), then doubles in this
// machine's byte order: time_offset_s, t_imu_s[K], R_w_m[K][9 row-major], p_w_m[K][3],
// w_true[K][3N], f_true[K][3N], t_cam_s[F], t_cam_exposure_s[F], R_w_m_cam[F][9], p_w_m_cam[F][3],
// R_w_m_ref[F][9], ref_valid[F] (0/1), cov[F][9].
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/data/track.h"

namespace bacsim::runner {

struct CachedTruth {
  data::Track track;            // the fields SimulateTruth fills
  std::vector<core::Mat3> cov;  // [rad^2] reference covariance per camera frame
};

// What one track's truth is simulated from, besides the scenario.
struct TruthRequest {
  sim::MotionParams motion;
  double duration_s = 0.0;         // [s]
  uint64_t track_id = 0;           // the track's stream id
  double reference_until_s = 0.0;  // [s] frames exposed up to here are measured
  int frame_stride = 1;            // and of those the frames j with j % stride == offset
  int frame_offset = 0;
  int substeps = 4;  // MuJoCo steps per IMU period
};

// The value of the truth cache option that turns it off.
inline constexpr const char* kTruthCacheOff = "off";

// What is wrong with a truth cache option given explicitly ("" when nothing): it is empty, a
// spelling of off other than "off" (OFF, none, no, false, 0, ...; a folder of that name is
// ./NAME), or names something that exists and is not a folder.
std::string TruthCacheProblem(const std::string& value);

// The truth cache folder of option value for the run or sweep folder out_dir: out_dir/truth for
// "" (the default), "" (no cache) for "off", else value. Throws std::invalid_argument
// "truth cache: ..." for a bad value (TruthCacheProblem).
std::string TruthCacheFolder(const std::string& value, const std::string& out_dir);

// The key text: format version, seed, the request, the IMU rate, each IMU's mounting and position
// (not its error model), motion, camera, screen, the camera pipeline's detector and pose settings,
// and FNV-1a hashes of the rig's model file and of the board image. One "name value" per line,
// numbers with 17 significant digits.
std::string TruthKey(const scenario::Scenario& scenario, const TruthRequest& request,
                     const sim::CameraReferenceParams& camera, const std::string& model_file_bytes,
                     const std::string& texture_bytes);

// The cached truth at path when it holds `key`; nullopt when the file is missing, holds another key
// or is damaged, with the reason in *why_not (when given).
std::optional<CachedTruth> ReadCachedTruth(const std::string& path, const std::string& key,
                                           std::string* why_not = nullptr);

// Writes truth under key atomically (creates the folder). Throws std::runtime_error naming the file.
void WriteCachedTruth(const std::string& path, const std::string& key, const CachedTruth& truth);

}  // namespace bacsim::runner
