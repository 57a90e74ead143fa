// Calibration (stage A) and bias tracking (stage B) of the paper, section IV-A/B, solved as sparse
// nonlinear least squares (Ceres, used privately; this header is Eigen only).
//
// Per IMU i the unknowns are the Master orientations R_w_m at state times, piecewise-constant
// biases, and (stage A only) C_i and R_m_i. Residuals, each whitened by its density:
//   reference   Log(R_ref^T R_w_m(t_j))                                   eq. (14), first term
//   gyro        Log(dR_i(C, b)^T R_m_i^T R_w_m(t_a)^T R_w_m(t_b) R_m_i)    eqs. (4), (9)-(11)
//               with dR_i the product of Exp((C w_meas - b) dt) over the IMU samples in [t_a, t_b]
//   bias        b_(j+1) - (1 - gamma) b_j                                  eq. (5), (14) second term
// The costs decouple per IMU (eq. 15): each IMU is solved on its own, in parallel.
// Rotations are perturbed on the right: R <- R Exp(delta), delta in the rotated (local) frame.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "bacsim/fusion/gyro_model.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"

namespace bacsim::fusion {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

// A camera orientation reference. R_w_m = R_true Exp(delta), delta ~ N(0, cov).
struct OrientationReference {
  double t_s = 0.0;                                // [s] on the IMU clock
  core::Mat3 R_w_m = core::Mat3::Identity();       // Master -> World
  core::Mat3 cov = core::Mat3::Identity() * 1e-6;  // [rad^2] right-perturbation covariance
};

// Continuous-time gyro densities, Kalibr names. The bias follows eq. (2); tau = infinity is a
// random walk, bias_random_walk = 0 a constant bias. A Gauss-Markov bias given by its stationary
// sigma s (as noise/ does) has bias_random_walk = s sqrt(2 / tau). Isotropic: for per-axis
// densities pass the largest.
struct ImuNoiseDensities {
  double noise_density = 8.7e-5;                                // [rad/s/sqrt(Hz)]
  double bias_random_walk = 2.0e-5;                             // [rad/s^2/sqrt(Hz)]
  double bias_tau_s = std::numeric_limits<double>::infinity();  // [s] correlation time
  // [rad/s/sqrt(Hz)] white-noise density of each gyro axis where it is known (a scenario states
  // one per axis); 0 on an axis = noise_density there. The solves take noise_density; the
  // noise-weighted baselines (hybrid.h, baselines.h) weight each axis by this.
  core::Vec3 axis_noise_density = core::Vec3::Zero();
};

// The white-noise density of each gyro axis: axis_noise_density where > 0, else noise_density.
inline core::Vec3 AxisNoiseDensity(const ImuNoiseDensities& d) {
  core::Vec3 out;
  for (int a = 0; a < 3; ++a) out(a) = d.axis_noise_density(a) > 0.0 ? d.axis_noise_density(a) : d.noise_density;
  return out;
}

// Where orientation states sit.
enum class StateRate {
  kPerReference,  // one state per reference, gyro preintegrated between references (default)
  kPerImuSample,  // one state per IMU sample and per reference (much larger, same optimum)
};

// [-] The default SolveOptions::reference_loss_k (see there).
constexpr double kReferenceLossK = 10.0;

struct SolveOptions {
  RateHold rate_hold = kDefaultRateHold;
  StateRate state_rate = StateRate::kPerReference;
  int max_iterations = 50;             // [-] Levenberg-Marquardt iterations per IMU
  double function_tolerance = 1e-12;   // [-] relative cost change that ends the solve
  double gradient_tolerance = 1e-14;   // [-]
  double parameter_tolerance = 1e-12;  // [-]
  int num_threads = 0;                 // IMUs solved at once; 0 = min(hardware, N). No effect on results
  int min_references = 10;             // [-] fewer references inside the IMU data is an error
  double max_chi2_per_dof = 3.0;       // [-] above: warning, the noise model does not fit the data
  // [rad/s] a measured rate above this on any axis is refused before the solve (kMaxAbsRateRadS).
  double max_abs_rate_rad_s = kMaxAbsRateRadS;
  // [-] Robust loss of the reference term, eq. (14) first term, on the whitened residual
  // r_j = L_j^-1 Log(R_ref,j^T R_w_m(t_j)) (cov_j = L_j L_j^T), per IMU. The plain least-squares
  // solve comes first; s_hat = median_j |r_j| / 1.5382 (the median of a chi with 3 degrees of
  // freedom, so s_hat ~ 1 where the covariance describes the residuals) and the threshold
  // a = k max(1, s_hat). Only when some |r_j| > a is the IMU solved again, from the same start
  // values, with rho(s) = s up to a^2 and a^2 (1 + ln(s / a^2)) beyond (QuadraticLogTailLoss):
  // inliers stay exactly quadratic, so data without a wild frame give the least-squares numbers
  // bit for bit, and a wild frame (a random rotation, thousands of sigma off) pulls like a
  // residual of a^2 / |r_j| sigma instead of |r_j|. max(1, s_hat): where a gyro's model errors make
  // every residual larger than the covariance says (a bad axis, BAC's very signal), the
  // threshold grows with them instead of cutting into the fit. An inlier is beyond 10 sigma with
  // probability ~1e-21. 0 = plain least squares always. Stages A and B alike.
  double reference_loss_k = kReferenceLossK;
};

// How the covariance of (C, R_m_i) is computed. Both invert the Gauss-Newton information in the
// tangent space with the states marginalised.
enum class CovarianceMethod {
  kSchur,  // Schur complement of the states (fast; also names unobservable directions)
  kCeres,  // ceres::Covariance (sparse QR); falls back to kSchur when it reports rank deficiency
};

// What stage A's reported covariance of (C, R_m_i) stands for.
enum class CovarianceModel {
  // I^-1 = (J^T W J)^-1 with the states marginalised: right when the noise model (gyro densities,
  // the frames' covariance) describes the residuals, as white noise of unit whitened variance.
  kInformation,
  // I^-1 S I^-1, S the long-run covariance of the score per reference interval (Newey-West,
  // Bartlett kernel, bandwidth from the data: fusion/src/stage_a_sandwich.h): also right when the
  // residuals are larger than the model says or correlated in time, as a drifting scale or bias
  // that a constant C cannot follow makes them. docs/reference-weighting.md measures both.
  kSandwich,
};
// [reference intervals] The sandwich's smallest bandwidth: the orientation states smooth the
// residuals over neighbouring references (measured: docs/reference-weighting.md).
constexpr int kMinHacBandwidth = 10;

struct StageAOptions {
  SolveOptions solve;
  CovarianceMethod covariance = CovarianceMethod::kSchur;
  CovarianceModel model = CovarianceModel::kSandwich;
  // [reference intervals] the sandwich's bandwidth L; 0 = from the data (Andrews 1991's AR(1)
  // plug-in, at least kMinHacBandwidth, at most a quarter of the references).
  int hac_bandwidth = 0;
  // [-] / [rad]: a C element or R_m_i axis whose 1-sigma exceeds this is reported unobservable.
  double unobservable_sigma = 1e-2;
  // Under the linear rate hold, integrate each step's rate by the cubic through the four nearest
  // samples instead of the line between two (the trapezoid rule): the line shrinks the increments
  // of an oscillating rate by (Omega h)^2 / 12, which the fit takes into C (measured: C(2,2) +3.4e-5,
  // 1.3 sigma, on white's 60 s calibration track at 342 Hz, with exact references).
  bool cubic_rates = true;
};

struct StageBOptions {
  SolveOptions solve;
  std::vector<core::Vec3> initial_biases;  // [rad/s] per IMU start values; empty: least-squares constant
};

// Piecewise-constant bias: b[j] holds on [t_begin_s[j], t_end_s[j]).
struct BiasTrack {
  std::vector<double> t_begin_s;  // [s]
  std::vector<double> t_end_s;    // [s]
  std::vector<core::Vec3> b;      // [rad/s]
  // Bias at t_s (the first / last piece outside the covered span). Throws when empty.
  core::Vec3 At(double t_s) const;
};

// [-] A gyro's C (eq. 4) lies within this of the identity in every element (datasheets give scale
// errors and cross-axis sensitivities of a few percent), and its condition number is at most
// kMaxCCondition. A C outside is refused where it is estimated (stage A) and where it is read.
constexpr double kMaxCDeviation = 0.5;
constexpr double kMaxCCondition = 4.0;
// Throws std::invalid_argument "who: C(r,c) = ... is not within 0.5 of the identity ..." or
// "...condition number ..." for an implausible C.
void CheckPlausibleC(const core::Mat3& C, const std::string& who);

// Order of the calibration parameters in the joint covariance.
constexpr int kNumCalibParams = 9;
// "C(0,0)", "C(1,0)", "C(1,1)", "C(2,0)", "C(2,1)", "C(2,2)", "R_m_i(x)", "R_m_i(y)", "R_m_i(z)".
const char* CalibParamName(int index);

struct StageAImu {
  GyroCalibration calib;
  ImuNoiseDensities noise;  // the densities the solve used
  // Joint covariance of (C00, C10, C11, C20, C21, C22, delta_R_m_i) at the optimum; delta is the
  // right perturbation of R_m_i (IMU frame) [rad]. Gauss-Newton inverse, states marginalised.
  // The covariance of StageAOptions::model; sigma_C and sigma_R_m_i_rad are its diagonal.
  Mat9 cov = Mat9::Zero();
  Mat9 cov_information = Mat9::Zero();  // I^-1, whatever the model (observability is judged by it)
  // what cov is: kInformation also where the sandwich was asked for but the information is
  // (near) singular, as with unobservable parameters
  CovarianceModel model = CovarianceModel::kInformation;
  int hac_bandwidth = 0;                            // [reference intervals] the sandwich's L (0: not a sandwich)
  core::Mat3 sigma_C = core::Mat3::Zero();          // [-] 1-sigma of each element of C (0 above the diagonal)
  core::Vec3 sigma_R_m_i_rad = core::Vec3::Zero();  // [rad] 1-sigma of delta_R_m_i per IMU axis
  std::vector<std::string> unobservable;            // CalibParamName of parameters the motion does not fix
  BiasTrack bias;                                   // biases over time, one piece per reference interval
  std::vector<core::Mat3> R_w_m;                    // estimated Master orientation at each reference used
  double initial_cost = 0.0;                        // [-] 1/2 sum of squared whitened residuals
  double final_cost = 0.0;                          // [-]
  double chi2_per_dof = 0.0;                        // [-] 2 final_cost / (residuals - parameters), ~1 if fit
  int iterations = 0;
  double time_s = 0.0;  // [s] wall time of this IMU's solve incl. covariance
  bool converged = false;
  std::vector<std::string> warnings;
  Mat6 CovC() const { return cov.topLeftCorner<6, 6>(); }
  core::Mat3 CovR() const { return cov.bottomRightCorner<3, 3>(); }
};

struct StageAResult {
  std::vector<GyroCalibration> calibs;  // calibs[i] == imus[i].calib
  std::vector<StageAImu> imus;
  std::vector<double> t_ref_s;        // [s] times of the references used
  double time_s = 0.0;                // [s] wall time of the whole call
  std::vector<std::string> warnings;  // every IMU's warnings, prefixed "imu<i>: "
  std::vector<core::Vec3> FinalBiases() const;
};

// Stage A. noise holds one entry per IMU (or one for all). Throws std::invalid_argument on an
// invalid series (non-finite rate, a rate above options.solve.max_abs_rate_rad_s), references or
// densities, no time overlap, or fewer than options.solve.min_references references inside the
// IMU data. Throws std::runtime_error "stage A failed: imu<i>: ..." when a solve fails: Ceres
// reports a failure, the cost or its Jacobian cannot be evaluated, or the result is not finite
// or not plausible (CheckPlausibleC, non-finite covariance). Unobservable parameters, a solver
// that did not converge and a poor fit are reported in warnings (and unobservable); see
// StageAProblems.
StageAResult CalibrateStageA(const MultiImuSeries& imu, const std::vector<OrientationReference>& refs,
                             const std::vector<ImuNoiseDensities>& noise, const StageAOptions& options = {});

// Stage A's covariance where its fit says the noise model is off: for each IMU whose chi2/dof lies
// outside [lo, hi], cov is multiplied by chi2/dof (sigma_C and sigma_R_m_i_rad by its square root),
// the usual rescaling of a least-squares covariance by the observed residual variance. Returns one
// warning per rescaled IMU naming the likely causes (a residual time offset, rates or stamps in
// other units, noise densities or a reference covariance that do not describe the data); the
// same sentences are appended to result->warnings.
std::vector<std::string> ScaleStageACovariance(StageAResult* result, double lo = 0.5, double hi = 2.0);

// Why a stage-A result cannot be trusted, one sentence per problem ("imu1: did not converge ...",
// "imu0: R_m_i is 173 deg from the truth, more than 5 sigma ..."): an IMU whose solve did not
// converge, parameters the motion does not make observable, and, when the true calibrations are
// given (a simulation), an estimate farther from the truth than n_sigma of its own 1-sigma plus
// the model-error floor (kTruthFloorC in C, kTruthFloorRad in R_m_i: errors of the true sensor that
// the constant-C model does not represent, such as drifting scale). Empty when it can be trusted.
constexpr double kTruthFloorC = 0.01;
constexpr double kTruthFloorRad = 0.25 * 3.14159265358979323846 / 180.0;
std::vector<std::string> StageAProblems(const StageAResult& result, const std::vector<GyroCalibration>& truth = {},
                                        double n_sigma = 5.0);

// What a constant-C stage A can recover from a simulated calibration track whose true C(t)
// varies (data::ConstantCTargets): the constant C that explains its noise-free rates best, the
// true mounting, the nominal C0 for the record, and per element of C (lower triangle) the spread
// of C(t) about that constant that no constant C represents (0 where C(t) is constant).
struct CalibrationTarget {
  GyroCalibration calib;
  core::Mat3 C_nominal = core::Mat3::Identity();
  core::Mat3 C_spread = core::Mat3::Zero();  // [-]
  core::Mat3 C_drift =
      core::Mat3::Zero();  // [-] extra tolerance for a calibration from another track (TargetsOfAnotherTrack)
};
// [-] Floor of the C tolerance against a CalibrationTarget (the constant-C fit already takes the
// drifting scale out; what is left: the fit weighting rates a little differently from stage A).
constexpr double kTargetFloorC = 0.003;
// [-] Above this spread in any element the track's C(t) changes too much for any constant C (a
// scale jump, a regime switching faster than the track): stage A has nothing right to recover.
constexpr double kMaxCSpread = 0.05;

struct StageACheck {
  std::vector<std::string> problems;  // as StageAProblems
  double worst_ratio = 0.0;           // [-] largest |error| / allowed over the C elements and R_m_i axes
  std::string worst;                  // where: "imu1 C(0,0)"
};
// StageAProblems against targets (one per IMU, or none: only convergence and observability):
// C(r,c) within n_sigma sigma_C(r,c) + C_spread(r,c) + c_floor of the target, R_m_i per axis
// within n_sigma sigma + kTruthFloorRad, every spread at most kMaxCSpread. The one check of
// `bacsim run`'s and `bacsim calibrate`'s stage A.
StageACheck CheckStageA(const StageAResult& result, const std::vector<CalibrationTarget>& targets, double n_sigma = 5.0,
                        double c_floor = kTargetFloorC);
// The targets of a calibration made on another recording of the same IMUs (`bacsim fuse --calib`):
// a scenario's systematic errors move C(t) away from the nominal C0, differently on each track, so
// a calibration from the calibration track may differ from this track's constant fit by the
// drift of either. C_drift is this track's |C_fit - C0| per element, added to the tolerance (not
// to the spread, which stays what no constant C represents); the caller checks with the nominal
// floor kTruthFloorC, as a check against C0 would.
std::vector<CalibrationTarget> TargetsOfAnotherTrack(std::vector<CalibrationTarget> targets);

struct StageBImu {
  core::Vec3 bias_end = core::Vec3::Zero();  // [rad/s] bias of the last aided interval (for the open loop)
  BiasTrack bias;
  std::vector<core::Mat3> R_w_m;  // estimated Master orientation R_w_m^i at each reference used
  std::vector<core::Vec3> e_i;    // [rad] eq. (16) at each reference, IMU frame, per axis
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double chi2_per_dof = 0.0;
  int iterations = 0;
  double time_s = 0.0;
  bool converged = false;
  std::vector<std::string> warnings;
};

struct StageBResult {
  std::vector<double> t_ref_s;        // [s] times of the references used
  std::vector<core::Mat3> R_w_m_ref;  // the references used
  std::vector<StageBImu> imus;
  double time_s = 0.0;
  std::vector<std::string> warnings;
  std::vector<core::Vec3> FinalBiases() const;
  // [-] the median of the IMUs' chi2_per_dof (the mean of the middle two for an even count); 0
  // without IMUs. One number per track: a single IMU's bad axis (BAC's signal) does not move it.
  double MedianChi2PerDof() const;
  // R_w_m_est[i][k] for WindowAxisMse (estimators.h).
  std::vector<std::vector<core::Mat3>> EstimatedOrientations() const;
};

// Stage B: C_i and R_m_i fixed, biases and orientations estimated over the references' span.
StageBResult TrackStageB(const MultiImuSeries& imu, const std::vector<OrientationReference>& refs,
                         const std::vector<GyroCalibration>& calibs, const std::vector<ImuNoiseDensities>& noise,
                         const StageBOptions& options = {});

}  // namespace bacsim::fusion
