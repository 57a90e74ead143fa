// Streaming estimators: the interface beside the batch one (estimator_registry.h) for estimators
// that are not an affine map fixed at the end of the aided part (a Kalman filter, a median, online
// BAC). One consumes the track one IMU sample at a time, with the reference frames while aided,
// and gives its fused Master rate on demand; stage C integrates that rate over the open loop with
// the same hold, integration and scoring as the affine methods (RunStageC, StreamOpenLoopRates).
//
// A plug-in registers one like an affine estimator (same name space, method name = name):
//   static const bool kRegistered = bacsim::fusion::RegisterStreamingEstimator(
//       "my_filter", "what it does",
//       [](const bacsim::fusion::StreamContext& ctx) { return std::make_unique<MyFilter>(ctx); });
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::fusion {

// What a streaming estimator is made from: the batch estimators' evidence (stage A's calibrations
// and densities, stage B's last biases, BAC's window and choice) and the protocol's times.
struct StreamContext {
  WindowEvidence evidence;
  double t_first_ref_s = 0.0;  // [s] the first reference the stream gives (start of the aided references)
  double t_window_s = 0.0;     // [s] the first reference of BAC's window (eq. 18)
  double t_open_s = 0.0;       // [s] the last reference: the open loop starts here
  RateHold hold = kDefaultRateHold;
  BacOptions bac;  // the condition-number limit BAC uses
};

// Order of the calls (what StreamOpenLoopRates does): IMU samples in strictly increasing time;
// each reference frame once the first IMU sample at or after its time has been given, frames in
// increasing time, none after t_open_s (the open loop has none). Rate may be asked at any point.
class StreamingEstimator {
 public:
  virtual ~StreamingEstimator() = default;
  // One synchronised sample of the N IMUs: w_stack = [w~_1; ...; w~_N] [rad/s] at t_s [s].
  virtual void AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) = 0;
  // A reference frame: R_w_m at t_s [s] on the IMU clock, its right-perturbation covariance [rad^2].
  virtual void AddReference(double t_s, const core::Mat3& R_w_m, const core::Mat3& cov) = 0;
  // The fused Master rate [rad/s] at t_s, which lies in the last interval given
  // [previous IMU sample, last IMU sample] (or at the only sample), from everything given so far,
  // the rate between samples as the context's hold says (linear: interpolated; zero order: the
  // sample at or before t_s).
  virtual core::Vec3 Rate(double t_s) const = 0;
};

// A factory may return nullptr: the estimator does not apply to this rig (online BAC with one IMU);
// the method is then left out of the track without a failure.
using StreamingFactory = std::function<std::unique_ptr<StreamingEstimator>(const StreamContext&)>;

struct RegisteredStreamingEstimator {
  std::string name;         // method name in results: [a-z0-9_]+, unique among all estimators
  std::string description;  // one line for --help and the report
  StreamingFactory make;
};

// Adds a streaming estimator; returns true so that it can initialise a static. Throws
// std::invalid_argument as RegisterEstimator does (the two share one name space).
bool RegisterStreamingEstimator(const std::string& name, const std::string& description, StreamingFactory make);

// Every registered streaming estimator in name order: the built-in bac_online, kf_virtual_gyro,
// median_axes (baselines.h) and the plug-ins.
std::vector<RegisteredStreamingEstimator> RegisteredStreamingEstimators();

// A memoryless estimator w_M = g(w_stack) as a streaming one: Rate(t) is g of the stacked rates
// at t under the hold (linear: interpolated between the last two samples). References are ignored.
class PerSampleStream : public StreamingEstimator {
 public:
  PerSampleStream(int num_imus, RateHold hold, std::function<core::Vec3(const Eigen::VectorXd&)> g);
  void AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) override;
  void AddReference(double, const core::Mat3&, const core::Mat3&) override {}
  core::Vec3 Rate(double t_s) const override;

 private:
  int rows_;
  RateHold hold_;
  std::function<core::Vec3(const Eigen::VectorXd&)> g_;
  int samples_ = 0;
  double t_prev_ = 0.0, t_last_ = 0.0;
  Eigen::VectorXd w_prev_, w_last_;
};

// The stacked rates at t_s in [t_a, t_b] under the hold: linear interpolation of w_a, w_b, or
// w_a (w_b at t_s = t_b) for the zero-order hold.
Eigen::VectorXd StackAtTime(double t_s, double t_a, const Eigen::VectorXd& w_a, double t_b, const Eigen::VectorXd& w_b,
                            RateHold hold);

// One streaming estimator over a track: IMU samples k_first..k_last of `imu` and the reference
// frames (t_ref_s, R_ref, cov_ref; all at or before t_open_s) in the order above. Returns the fused
// rate series of the open loop as a one-IMU series: the rate at t_open_s (asked once every frame
// is in), then at each later sample up to k_last. Integrating it with the identity map
// (IntegrateToTimes) under the same hold is how stage C scores the estimator; for an affine
// estimator this equals integrating its map over `imu` (to rounding). An empty series when the
// factory returns nullptr (not applicable). Throws std::runtime_error
// "estimator 'NAME': ..." when the factory or the estimator throws or a rate is not finite.
MultiImuSeries StreamOpenLoopRates(const RegisteredStreamingEstimator& estimator, const StreamContext& context,
                                   const MultiImuSeries& imu, int k_first, int k_last,
                                   const std::vector<double>& t_ref_s, const std::vector<core::Mat3>& R_ref,
                                   const std::vector<core::Mat3>& cov_ref);

}  // namespace bacsim::fusion
