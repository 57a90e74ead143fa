// Online BAC: the Best Axes Composition of section IV-C run as a streaming estimator. IMU samples
// and reference frames (the Master's orientation from a camera, mocap, ...) arrive as they are
// measured; the estimator keeps
//  - one orientation tracker per IMU, propagated with that IMU's corrected rate alone,
//    R_w_m^i <- R_w_m^i Exp(R_m_i (C_i w~_i - b_i) dt)   (eqs. 9-11), and pulled towards each
//    reference frame by R_w_m^i <- R_w_m^i Exp(g Log(R_w_m^i^T R_w_m^ref)), g = tracking_gain
//    (g = 1: reset to the reference, so each error is the drift over one frame interval);
//  - the sliding window of the last p per-axis errors of every IMU, eq. (16)-(17), taken at each
//    reference frame before the pull, as running sums of e_i^alpha^2;
//  - BAC's choice, eqs. (18)-(19), re-made at every reference frame from the window, and the
//    composed estimator of eq. (24); it stays as it is when references stop;
//  - the fused Master orientation, anchored at the last reference and integrated with the
//    current estimator's rate (the open loop of section IV-D once references stop).
//
// Order of arrival: IMU samples in strictly increasing time; reference frames in strictly
// increasing time, each no later than the last IMU sample already given (a frame from the future
// of the IMU stream is an error) and no earlier than max_reference_delay_s before it (the IMU
// samples kept for late frames). Any interleaving that obeys this is accepted, and gives the same
// result as any other: the trackers integrate exactly up to each frame's time.
//
// Window shorter than p: until p errors are in the window (the first frame only anchors the
// trackers, so p + 1 frames), the choice is made on the errors seen so far (WindowFull() says
// whether the window is full); before the second frame there is no choice and the estimator is
// AVE (eq. 12).
//
// Cost: O(N) per IMU sample (each sample is integrated once by each tracker; the fused
// orientation is integrated when asked for, or when samples are dropped, from the last frame on),
// O(N) per frame for the running sums (recomputed exactly every p frames so rounding does
// not accumulate), plus one ChooseBestAxes per frame.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::fusion {

struct OnlineBacOptions {
  int bac_window = kDefaultBacWindow;  // p, in reference frames (eq. 18)
  BacOptions bac;                      // condition-number limit of eq. (24)
  RateHold hold = kDefaultRateHold;    // rate between samples, as in IntegrateToTimes
  double tracking_gain = 1.0;          // g in [0, 1]
  double max_reference_delay_s = 1.0;  // [s] how late a reference frame may arrive
};

class OnlineBac {
 public:
  // Throws std::invalid_argument for invalid calibrations or biases, N < 2, p < 1, g outside
  // [0, 1] or a negative delay.
  OnlineBac(std::vector<GyroCalibration> calibs, std::vector<core::Vec3> biases, OnlineBacOptions options = {});

  // One synchronised sample of the N IMUs: w_stack = [w~_1; ...; w~_N] [rad/s] at t_s [s].
  // Throws when t_s is not after the previous sample or a value is not finite.
  void AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack);

  // A reference frame R_w_m at t_s [s] on the IMU clock. Throws (naming both times) when t_s is
  // not after the previous frame, after the last IMU sample, or older than the kept samples.
  void AddReference(double t_s, const core::Mat3& R_w_m_ref);

  int NumImus() const { return static_cast<int>(calibs_.size()); }
  int FramesSeen() const { return frames_; }
  int ErrorsInWindow() const { return count_; }
  bool WindowFull() const { return count_ == options_.bac_window; }
  bool HasChoice() const { return has_choice_; }
  // BAC's current choice; throws before the second reference frame.
  const BacChoice& Choice() const;
  // The current estimator: AVE before the first choice, then BAC's eq. (24).
  const LinearFusion& Fusion() const { return fusion_; }
  // The window's per-axis MSE, N x 3, eq. (18) divided by the errors in the window (zeros when
  // the window is empty).
  Eigen::MatrixXd WindowMse() const;
  // The fused Master rate at the last IMU sample [rad/s]; throws before the first sample.
  core::Vec3 Rate() const;
  // The fused Master rate at t_s in the last interval [previous sample, last sample] under the
  // hold (linear: the stacked rates interpolated, as IntegrateToTimes reads them) [rad/s]; throws
  // before the first sample or when t_s lies outside that interval.
  core::Vec3 RateAt(double t_s) const;
  // The fused orientation at the last IMU sample; throws before the first reference frame.
  core::Mat3 Orientation() const;
  double LastImuTime() const;

 private:
  // Rate over [t_a, t_b] inside buffered interval j (buffer index), as IntegrateToTimes does.
  const Eigen::VectorXd& StackAt(int j, double t_a, double t_b) const;
  // Advances the trackers from t_track_ to t_s (<= last sample time).
  void AdvanceTrackers(double t_s);
  // Anchors the fused orientation at a frame; AdvanceFused integrates it up to t_s (lazily).
  void ReanchorFused(double t_s, const core::Mat3& R_w_m);
  void AdvanceFused(double t_s) const;
  // u of the midpoint of [t_a, t_b] in buffered interval j (0 for the zero-order hold).
  double MidpointShare(int j, double t_a, double t_b) const;
  int BufferIndexAtOrBefore(double t_s) const;  // buffer index, head_ <= j
  int BufferSize() const { return static_cast<int>(t_buf_.size()) - head_; }
  double BufT(int j) const { return t_buf_[head_ + j]; }
  Eigen::Map<const Eigen::VectorXd> BufW(int j) const;
  void Trim();

  std::vector<GyroCalibration> calibs_;
  std::vector<core::Vec3> biases_;
  OnlineBacOptions options_;
  std::vector<core::Mat3> single_M_;  // R_m_i C_i
  std::vector<core::Vec3> single_c_;  // -R_m_i b_i

  // IMU samples kept for late frames: times and stacked rates, from head_ on.
  std::vector<double> t_buf_, w_buf_;
  std::vector<double> m_buf_;  // [rad/s] each IMU's Master-frame rate R_m_i (C_i w~_i - b_i), 3N per sample
  int head_ = 0;
  mutable Eigen::VectorXd scratch_;  // 3N, the stacked rate of one step

  // Trackers (valid after the first frame) at time t_track_, whose buffer interval is j_track_.
  bool anchored_ = false;
  std::vector<core::Mat3> R_track_;
  double t_track_ = 0.0;
  double t_last_ref_ = 0.0;

  // Window of errors: ring of p x N x 3 squared errors and their running sum.
  std::vector<double> ring_;
  Eigen::MatrixXd sum_, mse_;  // running sums of e^2; their mean, eq. (18)
  int count_ = 0, next_ = 0, since_exact_ = 0, frames_ = 0;

  bool has_choice_ = false;
  BacChoice choice_;
  LinearFusion fusion_;

  // Fused orientation at t_fused_, integrated on demand up to the last sample.
  mutable core::Mat3 R_fused_ = core::Mat3::Identity();
  mutable double t_fused_ = 0.0;
};

}  // namespace bacsim::fusion
