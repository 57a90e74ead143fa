// Baselines from the literature, scored beside AVE and BAC in every run (docs/baselines.md derives
// each and names its source):
//  - noise_weighted: the inverse-variance weighted least-squares combination of all 3N gyro axes,
//    weights from each IMU's gyro noise density (the Gauss-Markov / Aitken best linear unbiased
//    estimate of the Master rate from the array). Affine: a registered estimator.
//  - median_axes: per Master axis the median over the IMUs of their corrected rates in the Master
//    frame, robust to one failing axis. Not affine: a streaming estimator (streaming.h).
//  - kf_virtual_gyro: a Kalman-filter virtual gyroscope: state the Master rate, each IMU's bias
//    and (while aided) the orientation; every gyro axis a measurement, the reference frames too
//    while aided, gyro axes only in the open loop. A streaming estimator.
//  - bac_online: OnlineBac (online_bac.h) through the streaming interface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/fusion/streaming.h"

namespace bacsim::fusion {

// The method names of the literature's baselines above (not bac_online, which is BAC): a summary
// compares every BAC-family method with the best of them beside AVE (ComputeSummary).
inline const std::vector<std::string>& LiteratureBaselines() {
  static const std::vector<std::string> names = {"noise_weighted", "median_axes", "kf_virtual_gyro"};
  return names;
}

// The variance of one sample of IMU i's corrected axis alpha, y_ia = (C_i w~_i - b_i)_alpha, per
// unit bandwidth: sum_beta C_i(alpha, beta)^2 N_i,beta^2 with N_i = AxisNoiseDensity(densities[i])
// [rad^2/s^2/Hz], N x 3. Throws when the sizes differ or a density is not finite and > 0.
Eigen::MatrixXd CorrectedAxisNoiseVariance(const std::vector<ImuNoiseDensities>& densities,
                                           const std::vector<GyroCalibration>& calibs);

// noise_weighted: MakeWeightedAxes (hybrid.h) with w_ia = 1 / CorrectedAxisNoiseVariance_ia.
// Equal densities and C_i = I give AVE exactly. Throws (naming what is missing) when the
// densities are not one per IMU.
LinearFusion MakeNoiseWeighted(const std::vector<ImuNoiseDensities>& densities,
                               const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases);

// median_axes on one sample: component alpha is the median over i of (R_m_i (C_i w~_i - b_i))_alpha
// (the mean of the two middle values for an even N).
core::Vec3 MedianAxesRate(const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases,
                          const Eigen::Ref<const Eigen::VectorXd>& w_stack);

struct KfVirtualGyroOptions {
  double bias_prior_sigma_rad_s = kDefaultKfBiasPriorSigmaRadS;  // [rad/s] prior 1-sigma per bias axis
  double rate_prior_sigma_rad_s = 1.0;  // [rad/s] prior 1-sigma of the rate (the first sample fixes it)
  // [rad^2/s^3] the rate's random-walk density before it is estimated from the data (below).
  double initial_rate_psd = 100.0;
  double min_rate_psd = 1e-6;  // [rad^2/s^3] floor of the estimated density
};

// The filter of docs/baselines.md. State x = [theta (3), w (3), b_1 .. b_N (3 each)]: theta the
// orientation error (R_w_m = R^ Exp(theta), right perturbation, Master frame), w the Master rate,
// b_i IMU i's bias in stage A's convention (C_i w~_i = R_i_m w + b_i + C_i n_i).
//  - propagation over dt: R^ <- R^ Exp(w^ dt); w and each b_i random walks, densities q_w and
//    q_b,i = bias_random_walk_i^2; theta' = Exp(-w^ dt) theta + dt (w - w^);
//  - each IMU sample: 3N scalar measurements w~_i,alpha = (C_i^-1 (R_i_m w + b_i))_alpha + n, with
//    var(n) = N_i,alpha^2 / dt (the axis noise density, discretised at the sample interval);
//  - each reference frame R_ref at t_r (given at the first sample t_k >= t_r): the first anchors
//    R^ = R_ref with covariance cov_ref; later ones measure
//    z = Log(R^^T R_ref Exp(w^ (t_k - t_r))) = theta - (t_k - t_r)(w - w^) + v, cov(v) = cov_ref;
//  - q_w, the rate's random-walk density, from the motion: the running method-of-moments estimate
//    q_w = max(min_rate_psd, (mean |Delta a|^2 / 3 - 2 s_a^2) / dt) over the increments of the
//    noise-weighted rate a between samples, s_a^2 its white-noise variance (covariance matching).
// Rate() is the filtered w^. Throws when the densities are not one per IMU or not positive.
class KfVirtualGyro : public StreamingEstimator {
 public:
  KfVirtualGyro(const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases,
                const std::vector<ImuNoiseDensities>& densities, KfVirtualGyroOptions options = {});
  void AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) override;
  void AddReference(double t_s, const core::Mat3& R_w_m, const core::Mat3& cov) override;
  core::Vec3 Rate(double) const override { return w_; }
  const std::vector<core::Vec3>& Biases() const { return b_; }
  const Eigen::MatrixXd& Covariance() const { return P_; }
  double RatePsd() const { return q_w_; }

 private:
  void Propagate(double dt);
  int n_;
  KfVirtualGyroOptions options_;
  std::vector<core::Mat3> C_inv_, C_inv_R_i_m_;  // C_i^-1, C_i^-1 R_i_m
  Eigen::MatrixXd var_axis_;                     // N x 3 axis noise densities squared
  std::vector<double> q_b_;                      // bias random-walk densities squared
  LinearFusion weighted_;                        // noise_weighted's map (the q_w estimate, the first rate)
  double s_a2_ = 0.0;                            // per-axis variance density of that map's noise [rad^2/s]
  core::Mat3 R_ = core::Mat3::Identity();
  core::Vec3 w_ = core::Vec3::Zero();
  std::vector<core::Vec3> b_;
  Eigen::MatrixXd P_;
  bool anchored_ = false;
  int samples_ = 0;
  double t_last_ = 0.0, q_w_ = 0.0;
  core::Vec3 a_last_ = core::Vec3::Zero();
  double inc_sum_ = 0.0, dt_sum_ = 0.0, noise_sum_ = 0.0;
  int inc_n_ = 0;
};

// The streaming factories of the built-in baselines (registered in estimator_registry.cc).
// median_axes: MedianAxesRate per sample (PerSampleStream) with stage B's biases.
std::unique_ptr<StreamingEstimator> MakeMedianAxesStream(const StreamContext& context);
// kf_virtual_gyro: KfVirtualGyro with stage B's biases as prior means, the evidence's densities.
std::unique_ptr<StreamingEstimator> MakeKfVirtualGyroStream(const StreamContext& context);
// bac_online: OnlineBac with BAC's window p, the run's hold and condition limit and tracking gain 0,
// given the frames from BAC's window on (t_window_s): its trackers start at the window's first
// frame and integrate each IMU alone, which is BAC's replay criterion (stage_c.h); with that
// criterion bac_online equals bac (same choice, same map eq. 24). nullptr for one IMU.
std::unique_ptr<StreamingEstimator> MakeOnlineBacStream(const StreamContext& context);

}  // namespace bacsim::fusion
