#include "bacsim/noise/imu_error_params.h"

#include <Eigen/QR>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::noise {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kStandardGravity = 9.80665;  // [m/s^2]

[[noreturn]] void Fail(const std::string& who, const std::string& term, const std::string& what) {
  throw ParamError(who, term, what);
}

void CheckNonNegative(const Vec3& v, const std::string& who, const std::string& term) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(v[a])) Fail(who, term, "is not finite");
    if (v[a] < 0.0) {
      std::ostringstream os;
      os << "must be >= 0, axis "
         << "xyz"[a] << " is " << v[a];
      Fail(who, term, os.str());
    }
  }
}

void CheckPositive(const Vec3& v, const std::string& who, const std::string& term) {
  for (int a = 0; a < 3; ++a) {
    if (!(v[a] > 0.0) || std::isnan(v[a])) {
      std::ostringstream os;
      os << "must be > 0, axis "
         << "xyz"[a] << " is " << v[a];
      Fail(who, term, os.str());
    }
  }
}

void CheckFinite(const Vec3& v, const std::string& who, const std::string& term) {
  if (!v.allFinite()) Fail(who, term, "is not finite");
}

}  // namespace

double TemperatureProfile::At(double t_s) const {
  return t0_degc + ramp_degc_per_s * t_s + amplitude_degc * std::sin(2.0 * kPi * t_s / period_s + phase_rad);
}

double GaussMarkovPhi(double tau_s, double dt_s) {
  if (!(tau_s > 0.0) || !(dt_s > 0.0)) throw std::invalid_argument("GaussMarkovPhi: tau and dt must be > 0 s");
  return std::exp(-dt_s / tau_s);
}

double GaussMarkovStepSigma(double sigma, double tau_s, double dt_s) {
  if (!(tau_s > 0.0) || !(dt_s > 0.0)) throw std::invalid_argument("GaussMarkovStepSigma: tau and dt must be > 0 s");
  return sigma * std::sqrt(-std::expm1(-2.0 * dt_s / tau_s));  // 1 - phi^2 without cancellation
}

Vec3 ImuErrorParams::WhiteSigma(double rate_hz) const { return gyroscope_noise_density * std::sqrt(rate_hz); }

void Validate(const AccelErrorParams& p, const std::string& who) {
  CheckNonNegative(p.noise_density, who, "accelerometer_noise_density");
  CheckNonNegative(p.random_walk, who, "accelerometer_random_walk");
  CheckFinite(p.bias, who, "accelerometer_bias");
  CheckNonNegative(p.turn_on_bias, who, "accelerometer_turn_on_bias");
  if (!p.C.allFinite()) Fail(who, "accelerometer_C", "has a non-finite element");
  if (std::abs(p.C.determinant()) < 1e-6) Fail(who, "accelerometer_C", "is singular");
  for (int r = 0; r < 3; ++r)
    for (int k = r + 1; k < 3; ++k)
      if (p.C(r, k) != 0.0) Fail(who, "accelerometer_C", "must be lower triangular");
}

void Validate(const ImuErrorParams& p, const std::string& who) {
  Validate(p.accel, who);
  CheckNonNegative(p.gyroscope_noise_density, who, "gyroscope_noise_density");
  CheckNonNegative(p.gyroscope_random_walk, who, "gyroscope_random_walk");
  CheckNonNegative(p.bias_gm.sigma, who, "bias_gm.sigma");
  CheckPositive(p.bias_gm.tau_s, who, "bias_gm.tau_s");
  CheckFinite(p.gyroscope_bias, who, "gyroscope_bias");
  CheckNonNegative(p.turn_on_bias, who, "turn_on_bias");

  if (!p.C.allFinite()) Fail(who, "C", "has a non-finite element");
  const double det = p.C.determinant();
  if (std::abs(det) < 1e-6) {
    std::ostringstream os;
    os << "is singular (det = " << det << ")";
    Fail(who, "C", os.str());
  }
  if (!p.allow_full_c) {
    for (int r = 0; r < 3; ++r)
      for (int c = r + 1; c < 3; ++c)
        if (p.C(r, c) != 0.0) {
          std::ostringstream os;
          os << "must be lower triangular (or set allow_full_c), but C(" << r << "," << c << ") = " << p.C(r, c);
          Fail(who, "C", os.str());
        }
  }

  CheckFinite(p.scale_nonlinearity, who, "scale_nonlinearity");
  if (!p.g_sensitivity.allFinite()) Fail(who, "g_sensitivity", "has a non-finite element");
  CheckFinite(p.bias_temp_coeff, who, "bias_temp_coeff");
  CheckFinite(p.scale_temp_coeff, who, "scale_temp_coeff");
  const TemperatureProfile& T = p.temperature;
  if (!std::isfinite(T.t0_degc) || !std::isfinite(T.ramp_degc_per_s) || !std::isfinite(T.amplitude_degc) ||
      !std::isfinite(T.phase_rad) || !std::isfinite(T.reference_degc))
    Fail(who, "temperature", "has a non-finite value");
  if (!(T.period_s > 0.0) || !std::isfinite(T.period_s)) Fail(who, "temperature.period_s", "must be > 0");

  if (!(p.quantisation_lsb >= 0.0) || !std::isfinite(p.quantisation_lsb))
    Fail(who, "quantisation_lsb", "must be >= 0 (0 = not quantised)");
  if (!(p.saturation_range >= 0.0) || !std::isfinite(p.saturation_range))
    Fail(who, "saturation_range", "must be >= 0 (0 = unlimited)");
  if (p.saturation_range > 0.0 && p.quantisation_lsb > p.saturation_range)
    Fail(who, "quantisation_lsb", "is larger than saturation_range");

  CheckNonNegative(p.bias_drift.sigma, who, "bias_drift.sigma");
  CheckPositive(p.bias_drift.tau_s, who, "bias_drift.tau_s");
  CheckNonNegative(p.scale_drift.sigma, who, "scale_drift.sigma");
  CheckPositive(p.scale_drift.tau_s, who, "scale_drift.tau_s");
  CheckNonNegative(p.bias_regime.sigma, who, "bias_regime.sigma");
  CheckPositive(p.bias_regime.mean_dwell_s, who, "bias_regime.mean_dwell_s");
  CheckNonNegative(p.scale_regime.sigma, who, "scale_regime.sigma");
  CheckPositive(p.scale_regime.mean_dwell_s, who, "scale_regime.mean_dwell_s");
  for (size_t k = 0; k < p.schedule.size(); ++k) {
    const std::string term = "schedule[" + std::to_string(k) + "]";
    if (!std::isfinite(p.schedule[k].t_s)) Fail(who, term + ".t_s", "is not finite");
    if (k > 0 && !(p.schedule[k].t_s > p.schedule[k - 1].t_s))
      Fail(who, term + ".t_s", "must be later than the previous step's");
    CheckFinite(p.schedule[k].bias, who, term + ".bias");
    CheckFinite(p.schedule[k].scale, who, term + ".scale");
  }
}

Mat3 CFromScaleAndCrossAxis(const Vec3& scale_error, const Vec3& cross_axis) {
  Mat3 M = Mat3::Zero();
  M(0, 0) = 1.0 + scale_error.x();
  M(1, 1) = 1.0 + scale_error.y();
  M(2, 2) = 1.0 + scale_error.z();
  M(1, 0) = cross_axis[0];
  M(2, 0) = cross_axis[1];
  M(2, 1) = cross_axis[2];
  Mat3 C = M.inverse();
  // The inverse of a lower-triangular matrix is lower triangular; clear round-off above.
  C(0, 1) = C(0, 2) = C(1, 2) = 0.0;
  return C;
}

LowerTriangularForm FullToLowerTriangular(const Mat3& C) {
  if (!(C.determinant() > 0.0)) throw std::invalid_argument("FullToLowerTriangular: det C must be > 0");
  // With the exchange matrix P (P^2 = I): P C P = Q' R' (QR), so C = (P Q' P)(P R' P) with
  // P R' P lower triangular.
  Mat3 P = Mat3::Zero();
  P(0, 2) = P(1, 1) = P(2, 0) = 1.0;
  Eigen::HouseholderQR<Mat3> qr(P * C * P);
  const Mat3 Qp = qr.householderQ();
  const Mat3 Rp = qr.matrixQR().triangularView<Eigen::Upper>();
  Mat3 Q = P * Qp * P;
  Mat3 L = P * Rp * P;
  // Make the diagonal of L positive: C = (Q D)(D L) with D = sign(diag L).
  for (int a = 0; a < 3; ++a)
    if (L(a, a) < 0.0) {
      L.row(a) *= -1.0;
      Q.col(a) *= -1.0;
    }
  L(0, 1) = L(0, 2) = L(1, 2) = 0.0;
  return {L, Q};
}

// MPU-9150 gyroscope, InvenSense "MPU-9150 Product Specification" PS-MPU-9150A-00 rev. 4.3,
// gyroscope specifications (FS_SEL = 0, 25 degC):
//   full-scale range +-250 deg/s; sensitivity 131 LSB/(deg/s); scale factor tolerance +-3 %;
//   scale factor variation over temperature +-2 % (-40..85 degC); nonlinearity 0.2 % (best-fit
//   straight line); cross-axis sensitivity +-2 %; initial ZRO tolerance +-20 deg/s; ZRO variation
//   over temperature +-20 deg/s (-40..85 degC); linear acceleration sensitivity 0.1 deg/s/g;
//   rate noise spectral density 0.005 deg/s/sqrt(Hz) at 10 Hz.
// Chosen here (not datasheet figures): the +-20 deg/s initial ZRO and the +-3 % / +-2 % scale and
// cross-axis tolerances are removed by a factory or stage-A calibration, so the preset keeps C = I
// and no fixed bias (scenarios set the rig's C); what remains per power-up is a turn-on residual
// of 0.05 deg/s. Temperature coefficients are a quarter of the datasheet's worst-case slopes
// (20 deg/s and 2 % over 125 degC). Random walk and bias instability are not in the datasheet;
// the values are typical of Allan analyses of this gyro family (bias instability ~10 deg/h).
ImuErrorParams Preset(const std::string& name) {
  ImuErrorParams p;
  if (name == "ideal") {
    p.accel.noise_density = Vec3::Zero();
    p.accel.random_walk = Vec3::Zero();
    return p;
  }
  if (name == "mpu9150") {
    const double fs = 250.0 * kDegToRad;                            // [rad/s]
    p.gyroscope_noise_density = Vec3::Constant(0.005 * kDegToRad);  // 8.73e-5
    p.gyroscope_random_walk = Vec3::Constant(3.0e-6);               // [rad/s^2/sqrt(Hz)]
    p.bias_gm.sigma = Vec3::Constant(7.0e-5);                       // ~10 deg/h / 0.664
    p.bias_gm.tau_s = Vec3::Constant(100.0);
    p.turn_on_bias = Vec3::Constant(0.05 * kDegToRad);
    // 0.2 % of full scale from the best-fit line: a k w^2 term deviates from its best line on
    // [-fs, fs] by at most (2/3) k fs^2, so k = 0.003 / fs.
    p.scale_nonlinearity = Vec3::Constant(0.003 / fs);
    p.g_sensitivity = Mat3::Identity() * (0.1 * kDegToRad / kStandardGravity);
    p.bias_temp_coeff = Vec3::Constant(0.25 * 20.0 * kDegToRad / 125.0);  // 7.0e-4 rad/s/degC
    p.scale_temp_coeff = Vec3::Constant(0.25 * 0.02 / 125.0);             // 4.0e-5 1/degC
    p.quantisation_lsb = kDegToRad / 131.0;                               // 1.33e-4 rad/s
    p.saturation_range = fs;
    return p;
  }
  std::string known;
  for (const auto& n : PresetNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown IMU preset '" + name + "' (known: " + known + ")");
}

std::vector<std::string> PresetNames() { return {"ideal", "mpu9150"}; }

}  // namespace bacsim::noise
