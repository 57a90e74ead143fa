// Scenario files: the rig's IMUs (mountings, positions, error models), the motion, the camera, the
// screen and the experiment protocol, read strictly from YAML (experiments/scenarios/README.md
// lists every key). Every section but `imus` is optional; defaults are the paper's set-up.
// A scenario may start from another (`base: paper.yaml`) and override any key.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bacsim/scenario/protocol.h"
#include "bacsim/fusion/gyro_model.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/sim/params.h"

namespace bacsim::scenario {

struct ScenarioImu {
  std::string name;                                            // unique, e.g. "imu0"
  Eigen::Vector3d mounting_rpy_deg = Eigen::Vector3d::Zero();  // [deg] roll, pitch, yaw of R_m_i
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        // [m] IMU site in the Master (camera) frame
  noise::ImuErrorParams errors;                                // error model of the gyroscope triad

  // R_m_i = Rz(yaw) Ry(pitch) Rx(roll): IMU frame -> Master frame.
  core::Mat3 R_m_i() const;
  // The calibration the fusion core would ideally estimate: the true C and mounting.
  fusion::GyroCalibration TrueCalibration() const;
};

struct Scenario {
  std::string name = "paper";
  std::string description;
  std::uint64_t seed = 1;                                             // base seed of every random stream
  double imu_rate_hz = 342.0;                                         // [Hz] IMU sample rate (the paper's rig)
  std::vector<ScenarioImu> imus;                                      // N >= 1
  sim::MotionParams motion;                                           // Monte Carlo tracks
  sim::MotionParams calibration_motion = DefaultCalibrationMotion();  // the stage-A track
  sim::CameraParams camera;
  sim::ScreenParams screen;
  Protocol protocol;
  std::string source_file;  // the file it was read from (not written out)

  static sim::MotionParams DefaultCalibrationMotion();
};

// Reads a scenario file. Throws std::invalid_argument "file:line: 'key.path': what is wrong" for
// an unknown key (with the nearest known key), a wrong type, a value out of range (negative
// density, tau <= 0, singular C, ...), a missing `imus` section or a base file that cannot be read.
Scenario LoadScenario(const std::string& path);
// The same from text; `file` names it in errors and relative `base:` paths start at base_dir.
Scenario ParseScenario(const std::string& yaml_text, const std::string& file, const std::string& base_dir = ".");

// The resolved scenario (every default filled in, no base, presets or imu_defaults) as YAML;
// ParseScenario of it gives the same scenario.
std::string ResolvedScenarioYaml(const Scenario& scenario);
// Writes ResolvedScenarioYaml to path; throws std::runtime_error naming the file on failure.
void WriteResolvedScenario(const Scenario& scenario, const std::string& path);

// The directory of the shipped scenarios: scenarios/ of the data folder (data::FindDataDir:
// $BACSIM_DATA_DIR, or share/bacsim of the install or build tree); "" when there is none.
std::string ScenarioDir();
// A path as given when it names a file; else ScenarioDir()/<name>.yaml when that exists (so
// `paper` finds the shipped paper.yaml); else throws std::invalid_argument listing what was tried.
std::string FindScenarioFile(const std::string& name_or_path);

}  // namespace bacsim::scenario
