// Stage A as every front end runs it: `bacsim run` and `sweep` (the runner's calibration track),
// `bacsim calibrate` (a simulated dataset or a recording) and `bacsim evaluate` / `sessions` (a
// recording, a calibration recording or a segment). One noise-density precedence, one covariance
// policy and one check, so the three cannot drift apart:
//   - densities (ChooseDensities): per IMU the first available of an explicit option, the value
//     the IMU states (sensor.yaml; for a scenario its error model), the Allan estimate of a still
//     segment, the library default with a warning;
//   - covariance: the solve's (fusion::StageAOptions::model, the sandwich by default), then
//     fusion::ScaleStageACovariance: outside chi2/dof [0.5, 2] an information covariance is scaled
//     by chi2/dof, a sandwich is left as measured; either way a warning;
//   - check: fusion::CheckStageA against what the data supports (CalibrationTarget) where it is
//     known (a simulator's truth), else convergence and observability only.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bacsim/core/so3.h"
#include "bacsim/fusion/calibration.h"

namespace bacsim::pipeline {

// What is known of one IMU's gyro noise, for ChooseDensities. A value <= 0 is unknown.
struct DensityEvidence {
  std::string name;                // "imu0": named in the warnings
  double stated_noise = 0.0;       // [rad/s/sqrt(Hz)] sensor.yaml's gyroscope_noise_density
  double stated_random_walk = 0.0; // [rad/s^2/sqrt(Hz)] sensor.yaml's gyroscope_random_walk
  std::optional<core::Vec3> allan; // [rad/s/sqrt(Hz)] per axis, from a still segment
};
// The user's choice for every IMU (a value <= 0: none), and the still length the Allan estimate
// needs (named in the warning when none was found).
struct DensityOverride {
  double noise = -1.0;        // [rad/s/sqrt(Hz)]
  double random_walk = -1.0;  // [rad/s^2/sqrt(Hz)]
  double static_min_s = 0.0;  // [s]
};
// Per IMU the densities in the one precedence (above). source[i] says where the white-noise density
// came from: "option", "sensor.yaml", "allan" or "default"; a default taken is a warning.
std::vector<fusion::ImuNoiseDensities> ChooseDensities(const std::vector<DensityEvidence>& imus,
                                                       const DensityOverride& chosen, std::vector<std::string>* source,
                                                       std::vector<std::string>* warnings);

struct StageARun {
  fusion::StageAOptions solve;                      // threads, rate hold, covariance model
  std::vector<fusion::CalibrationTarget> targets;   // what the data supports, one per IMU, or none
};
struct StageAOutcome {
  fusion::StageAResult result;  // covariance after the policy; its warnings include the policy's
  fusion::StageACheck check;    // problems empty: it can be used
};
// Stage A on the IMUs' measured rates and the references. Throws as fusion::CalibrateStageA.
StageAOutcome RunStageA(const fusion::MultiImuSeries& imu, const std::vector<fusion::OrientationReference>& refs,
                        const std::vector<fusion::ImuNoiseDensities>& densities, const StageARun& run);

}  // namespace bacsim::pipeline
