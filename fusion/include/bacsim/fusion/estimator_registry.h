// Estimators beyond the built-in single IMU / AVE / BAC / oracle, looked up by name: the hybrids of
// hybrid.h and any plug-in a user adds in one C++ file. An estimator is a factory that turns the
// evidence of the aided window into an affine rate map (estimators.h); stage C runs and scores
// every registered estimator like the built-in ones (method name = registered name).
//
// A plug-in (see examples/best_imu_estimator.cc) is one .cc file compiled into the program:
//   static const bool kRegistered = bacsim::fusion::RegisterEstimator(
//       "my_method", "what it does", [](const bacsim::fusion::WindowEvidence& ev) { ... });
// and built with `cmake -DBACSIM_PLUGINS=/path/my_method.cc`.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/estimators.h"

namespace bacsim::fusion {

// What an estimator may use, all from the aided part of one track.
struct WindowEvidence {
  std::vector<GyroCalibration> calibs;  // stage A (or true) calibrations, N of them
  std::vector<core::Vec3> biases;       // [rad/s] stage B's last bias of each IMU
  Eigen::MatrixXd mse;                  // [rad^2] N x 3 per-axis window MSE, eq. (18)
  Eigen::MatrixXd noise_se;             // [rad^2] N x 3 SE of that MSE from the reference noise
                                        // alone (WindowMseNoiseSe); empty when unknown
  int bac_window = 0;                   // p, reference frames
  BacChoice bac;                        // BAC's choice on mse (eqs. 18-19)
  // Each IMU's gyro noise densities as stage A used them (per axis where the scenario states
  // them, ImuNoiseDensities::axis_noise_density); empty when unknown (noise_weighted then fails).
  std::vector<ImuNoiseDensities> densities;
};

using EstimatorFactory = std::function<LinearFusion(const WindowEvidence&)>;

struct RegisteredEstimator {
  std::string name;         // method name in results: [a-z0-9_]+, not a built-in name
  std::string description;  // one line for --help and the report
  EstimatorFactory make;
};

// Adds an estimator; returns true so that it can initialise a static. Throws
// std::invalid_argument when the name is malformed, a built-in name (bac, bac2, ave, oracle,
// imuK) or already registered.
bool RegisterEstimator(const std::string& name, const std::string& description, EstimatorFactory make);

// Every registered estimator in name order: the built-in hybrids (mse_weighted, pruned_ave), the
// affine baseline noise_weighted (baselines.h) and the plug-ins.
std::vector<RegisteredEstimator> RegisteredEstimators();

// Stage C's own methods for a rig of n IMUs, in results' order: ave, then bac and oracle (n >= 2),
// bac2 (n >= 3), imu0..imu<n-1>. These names are reserved for registered estimators.
std::vector<std::string> BuiltInMethodNames(int n_imus);
// Every method a run of n IMUs scores: the built-in ones, then the registered affine estimators,
// then the registered streaming ones (streaming.h), each in name order. The one list the CLI,
// the Python module and the docs take method names from.
std::vector<std::string> MethodNames(int n_imus);

// Runs one estimator's factory and checks its map: 3 x 3N, finite. Throws std::runtime_error
// "estimator 'NAME': ..." naming the estimator when the factory throws or the map is not usable.
LinearFusion MakeRegistered(const RegisteredEstimator& estimator, const WindowEvidence& evidence);

}  // namespace bacsim::fusion
