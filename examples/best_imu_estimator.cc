// An estimator plug-in in one file: the single IMU whose window MSE summed over its three axes
// (eq. 18) is smallest, i.e. "use the best sensor" instead of BAC's best axes. Registered under
// the method name best_imu; `bacsim run`, `sweep` and `compare` then score it like the built-in
// methods. Build it into bacsim with
//   cmake -S . -B build -DBACSIM_PLUGINS=$PWD/examples/best_imu_estimator.cc
// (the build also makes build/examples/bacsim_with_examples with this file in).
#include "bacsim/fusion/estimator_registry.h"

namespace {

bacsim::fusion::LinearFusion BestImu(const bacsim::fusion::WindowEvidence& ev) {
  Eigen::Index best = 0;
  ev.mse.rowwise().sum().minCoeff(&best);
  return bacsim::fusion::MakeSingle(ev.calibs, ev.biases, static_cast<int>(best));
}

const bool kRegistered =
    bacsim::fusion::RegisterEstimator("best_imu", "the single IMU of lowest summed window MSE", BestImu);

}  // namespace
