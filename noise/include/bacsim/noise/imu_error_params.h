// Error model of one gyroscope triad: every term per axis, SI units, Kalibr names where one exists.
//
// Sign and direction conventions (the paper's eq. 3 read as a sensor model):
//   the fusion core corrects with   w_I = C * w_meas - b - n          (paper eqs. 3, 4)
//   so the sensor outputs           w_meas = C^-1 (w_I + b + n)
// with w_I the true rate of the IMU frame {I} in {I} [rad/s], b the total additive bias and n the
// white rate noise, both in the corrected ({I}) axes. A positive bias makes the sensor read high.
// Time-varying scale errors s(t) (drift, regime, schedule, temperature) multiply the sensor's
// output axes: C^-1(t) = diag(1 + s(t)) C0^-1, i.e. C(t) = C0 diag(1 / (1 + s(t))), which stays
// lower triangular when C0 is. After the linear part, the per-axis scale nonlinearity adds
// k * w_meas^2, then the output is saturated and quantised (neither is in the paper's model).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "bacsim/core/so3.h"

namespace bacsim::noise {

using core::Mat3;
using core::Vec3;

// First-order Gauss-Markov process per axis, paper eq. (2): stationary sigma and correlation time.
// Discretised exactly: x(k+1) = phi x(k) + sqrt(1 - phi^2) sigma w(k), phi = exp(-dt/tau), which
// is eq. (5) with gamma = 1 - phi and Var(n_b) = sigma^2 (1 - phi^2). Starts stationary.
struct GaussMarkovParams {
  Vec3 sigma = Vec3::Zero();           // [unit of the process] stationary standard deviation
  Vec3 tau_s = Vec3::Constant(100.0);  // [s] correlation time, > 0
  bool Active() const { return (sigma.array() > 0.0).any(); }
};

// phi = exp(-dt/tau) of the exact discretisation; the paper's gamma of eq. (5) is 1 - phi, the
// same as fusion::GammaFromTau. Throws unless tau > 0 and dt > 0.
double GaussMarkovPhi(double tau_s, double dt_s);
// Standard deviation of the driving noise n_b of eq. (5) that keeps a stationary sigma:
// sigma sqrt(1 - phi^2).
double GaussMarkovStepSigma(double sigma, double tau_s, double dt_s);

// Regime switching per axis: a piecewise-constant level that jumps at the events of a Poisson
// process with mean dwell time mean_dwell_s; each new level is drawn from N(0, sigma^2). The axes
// switch independently. The first level holds from the first sample.
struct RegimeParams {
  Vec3 sigma = Vec3::Zero();                 // [unit of the level] spread of the levels
  Vec3 mean_dwell_s = Vec3::Constant(10.0);  // [s] mean time between switches, > 0
  bool Active() const { return (sigma.array() > 0.0).any(); }
};

// Deterministic piecewise-constant systematic error: from t_s on (until the next step) the bias
// and scale error below are added. Steps sorted by time; before the first step nothing is added.
struct ScheduleStep {
  double t_s = 0.0;           // [s] start time on the caller's clock
  Vec3 bias = Vec3::Zero();   // [rad/s] added bias
  Vec3 scale = Vec3::Zero();  // [-] added scale error of the output axes
};

// Temperature of the sensor die against time: T(t) = t0 + ramp * t + amplitude sin(2 pi t / period
// + phase). Drives the temperature coefficients relative to reference_degc.
struct TemperatureProfile {
  double t0_degc = 25.0;         // [degC] temperature at t = 0
  double ramp_degc_per_s = 0.0;  // [degC/s] linear warm-up
  double amplitude_degc = 0.0;   // [degC] sinusoid amplitude
  double period_s = 600.0;       // [s] sinusoid period, > 0
  double phase_rad = 0.0;        // [rad] sinusoid phase
  double reference_degc = 25.0;  // [degC] temperature of zero temperature error
  double At(double t_s) const;   // [degC]
};

// Accelerometer triad, the same shape as the gyro's linear model (the fusion core does not use it;
// datasets carry it for the field's tools):
//   correction  f_I = C_a a_meas - b_a - n_a        sensor  a_meas = C_a^-1 (f_I + b_a + n_a)
// with b_a = bias + a turn-on constant drawn per track + a random walk starting at 0. Defaults:
// the InvenSense MPU-9150's accelerometer noise of 400 ug/sqrt(Hz). Its datasheet gives no bias
// random walk (4e-4 m/s^3/sqrt(Hz) is a typical figure for this class of part) and only
// tolerances for scale (+-3 %) and cross-axis (+-2 %) errors, so C_a is the identity unless a
// scenario sets it. Scenario keys: accelerometer_noise_density, accelerometer_random_walk,
// accelerometer_bias, accelerometer_turn_on_bias, accelerometer_C.
struct AccelErrorParams {
  Vec3 noise_density = Vec3::Constant(400e-6 * 9.80665);  // [m/s^2/sqrt(Hz)] 3.92e-3
  Vec3 random_walk = Vec3::Constant(4.0e-4);              // [m/s^3/sqrt(Hz)]
  Vec3 bias = Vec3::Zero();                               // [m/s^2] fixed bias
  Vec3 turn_on_bias = Vec3::Zero();                       // [m/s^2] sigma of a per-track constant
  Mat3 C = Mat3::Identity();                              // [-] lower triangular, non-singular
};

struct ImuErrorParams {
  // Stochastic terms (Kalibr names).
  Vec3 gyroscope_noise_density = Vec3::Zero();  // [rad/s/sqrt(Hz)] white noise; sigma_d = N sqrt(f)
  Vec3 gyroscope_random_walk = Vec3::Zero();    // [rad/s^2/sqrt(Hz)] bias random walk, starts at 0
  GaussMarkovParams bias_gm;                    // [rad/s] Gauss-Markov bias, eq. (2)

  // Constant biases.
  Vec3 gyroscope_bias = Vec3::Zero();  // [rad/s] fixed bias of the rig
  Vec3 turn_on_bias = Vec3::Zero();    // [rad/s] sigma of a constant bias drawn per track

  // Linear deterministic errors: the true C of eq. (3).
  Mat3 C = Mat3::Identity();  // [-] lower triangular unless allow_full_c
  bool allow_full_c = false;  // true: any non-singular C (see FullToLowerTriangular)

  // Further deterministic errors the paper's model does not contain.
  Vec3 scale_nonlinearity = Vec3::Zero();  // [1/(rad/s)] output += k w_meas^2 per axis
  Mat3 g_sensitivity = Mat3::Zero();       // [rad/s / (m/s^2)] bias += G f_I (specific force)
  Vec3 bias_temp_coeff = Vec3::Zero();     // [rad/s/degC] bias += k (T - T_ref)
  Vec3 scale_temp_coeff = Vec3::Zero();    // [1/degC] scale error += k (T - T_ref)
  TemperatureProfile temperature;

  // Output stage.
  double quantisation_lsb = 0.0;  // [rad/s] LSB size, 0 = not quantised
  double saturation_range = 0.0;  // [rad/s] |output| <= range, 0 = unlimited

  // Non-stationary per-axis systematic errors.
  GaussMarkovParams bias_drift;        // [rad/s] slowly drifting bias
  GaussMarkovParams scale_drift;       // [-] slowly drifting scale error
  RegimeParams bias_regime;            // [rad/s] regime-switching bias
  RegimeParams scale_regime;           // [-] regime-switching scale error
  std::vector<ScheduleStep> schedule;  // deterministic piecewise-constant errors

  AccelErrorParams accel;  // the accelerometer of the same IMU

  // Discrete white-noise sigma per axis at a sample rate [rad/s].
  Vec3 WhiteSigma(double rate_hz) const;
};

// Error of a parameter set: what() is "who: term message"; term() is the parameter's key path as
// scenario files spell it ("bias_gm.tau_s", "schedule[2].t_s", "C").
class ParamError : public std::invalid_argument {
 public:
  ParamError(const std::string& who, std::string term, const std::string& message)
      : std::invalid_argument(who + ": " + term + " " + message), term_(std::move(term)) {}
  const std::string& term() const { return term_; }

 private:
  std::string term_;
};

// Throws ParamError naming `who` and the term: a negative density or sigma, tau or dwell <= 0,
// a non-finite value, a singular C (|det| < 1e-6), a C that is not lower triangular without
// allow_full_c, a negative LSB or range, a non-positive temperature period, or schedule steps out
// of order.
void Validate(const ImuErrorParams& p, const std::string& who);
// The accelerometer terms (also checked by the above): ParamError naming accelerometer_* keys.
void Validate(const AccelErrorParams& p, const std::string& who);

// Lower-triangular C with the sensor-side scale errors s and cross-axis couplings m:
//   C^-1 = [[1+s_x, 0, 0], [m_yx, 1+s_y, 0], [m_zx, m_zy, 1+s_z]]
// (m_yx: fraction of the true x rate that the y axis reads). cross_axis = (m_yx, m_zx, m_zy).
Mat3 CFromScaleAndCrossAxis(const Vec3& scale_error, const Vec3& cross_axis);

// A full C written as the paper's model: C = Q L with Q a rotation and L lower triangular with a
// positive diagonal (QL decomposition). Then R_m_i (C w - b) = (R_m_i Q)(L w - Q^T b): a full C is
// indistinguishable from L with the mounting R_m_i Q and bias Q^T b. Throws if det C <= 0.
struct LowerTriangularForm {
  Mat3 L;
  Mat3 Q;
};
LowerTriangularForm FullToLowerTriangular(const Mat3& C);

// Named presets. "ideal": no errors. "mpu9150": InvenSense MPU-9150 figures (see the .cc).
ImuErrorParams Preset(const std::string& name);
std::vector<std::string> PresetNames();

}  // namespace bacsim::noise
