// Gyroscope simulator: turns the true rate of an IMU frame into what the sensor outputs, with every
// term of ImuErrorParams, and reports the instantaneous truth (bias, effective C) for tests and
// datasets. Conventions: see imu_error_params.h.
#pragma once

#include <Eigen/Core>
#include <random>
#include <vector>

#include "bacsim/fusion/integration.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/noise/seed.h"

namespace bacsim::noise {

// The error state behind one sample.
struct GyroTruth {
  Vec3 b = Vec3::Zero();           // [rad/s] total additive bias of eq. (3) (all bias terms)
  Vec3 scale = Vec3::Zero();       // [-] time-varying scale error s(t) of the output axes
  Mat3 C = Mat3::Identity();       // [-] effective C(t) = C0 diag(1 / (1 + s(t)))
  double temperature_degc = 25.0;  // [degC]
};

class GyroSimulator {
 public:
  // Validates params (throws std::invalid_argument). Constant per-track terms and the initial
  // states of the Gauss-Markov and regime processes are drawn here, each from its own stream.
  GyroSimulator(const ImuErrorParams& params, double rate_hz, const SeedStream& seeds);

  // One sample at t_s (strictly increasing between calls; the stochastic processes advance by
  // t_s - previous t_s, with exact discretisation for any step). w_true_i: true rate of the IMU
  // frame [rad/s]; f_i: specific force in the IMU frame [m/s^2] for the g-sensitivity.
  // The temperature comes from params.temperature, or from temperature_degc when given.
  Vec3 Measure(double t_s, const Vec3& w_true_i, const Vec3& f_i = Vec3::Zero());
  Vec3 Measure(double t_s, const Vec3& w_true_i, const Vec3& f_i, double temperature_degc);

  // Truth of the last sample (before the first sample: the initial state).
  const GyroTruth& Truth() const { return truth_; }
  const ImuErrorParams& Params() const { return p_; }
  double RateHz() const { return rate_hz_; }

 private:
  // One random stream: an engine and its own normal distribution (which caches a draw, so it
  // must never be shared between engines).
  struct Stream {
    std::mt19937_64 engine;
    std::normal_distribution<double> normal{0.0, 1.0};
    double Normal() { return normal(engine); }
    Vec3 Normal3() {
      const double x = Normal(), y = Normal(), z = Normal();
      return Vec3(x, y, z);
    }
    double Exponential1() { return std::exponential_distribution<double>(1.0)(engine); }
  };
  struct Gm {  // exact first-order Gauss-Markov per axis
    Vec3 x = Vec3::Zero(), phi = Vec3::Zero(), q = Vec3::Zero();
    bool on = false;
  };
  struct Regime {  // regime switching per axis; next_s is relative to the first sample
    Vec3 level = Vec3::Zero(), next_s = Vec3::Zero();
    bool on = false;
  };
  void InitGm(Gm* g, const GaussMarkovParams& gp, Stream* s);
  void StepGm(Gm* g, const GaussMarkovParams& gp, double dt_s, bool nominal, Stream* s);
  void InitRegime(Regime* r, const RegimeParams& rp, Stream* s);
  void StepRegime(Regime* r, const RegimeParams& rp, double t_rel_s, Stream* s);
  void Advance(double t_s);
  Vec3 Output(double t_s, const Vec3& w_true_i, const Vec3& f_i, double temperature_degc);

  ImuErrorParams p_;
  double rate_hz_;
  double dt_s_;
  Mat3 M0_;             // C0^-1
  Vec3 white_sigma_;    // [rad/s] discrete white sigma at rate_hz
  Vec3 rw_step_sigma_;  // [rad/s] random-walk step sigma at dt_s_
  Vec3 turn_on_ = Vec3::Zero();
  Vec3 rw_ = Vec3::Zero();
  Gm bias_gm_, bias_drift_, scale_drift_;
  Regime bias_regime_, scale_regime_;
  bool white_on_ = false, rw_on_ = false;
  Stream white_, rw_stream_, bias_gm_stream_, bias_drift_stream_, scale_drift_stream_, bias_regime_stream_,
      scale_regime_stream_;
  bool started_ = false;
  double first_t_s_ = 0.0;
  double last_t_s_ = 0.0;
  size_t schedule_index_ = 0;  // first schedule step not yet reached
  GyroTruth truth_;
};

// Truth of a whole series, one entry per sample.
struct GyroTruthSeries {
  std::vector<Vec3> b;  // [rad/s]
  std::vector<Mat3> C;  // [-]
};

// Measured rates of N IMUs for the true rates w_true (rows 3i..3i+2: IMU i in its own frame),
// IMU i seeded with SeedStream{base_seed, track, i}. f_i (3N x K, optional) holds the specific
// forces; truth (optional) receives one GyroTruthSeries per IMU. The gyroscope part of the noise
// stage (noise::MeasureTrack, measure_track.h) alone: the same numbers, no accelerometer.
fusion::MultiImuSeries SimulateGyros(const std::vector<ImuErrorParams>& params, double rate_hz, std::uint64_t base_seed,
                                     std::uint64_t track, const fusion::MultiImuSeries& w_true,
                                     const Eigen::MatrixXd* f_i = nullptr,
                                     std::vector<GyroTruthSeries>* truth = nullptr);

}  // namespace bacsim::noise
