// Accelerometer simulator: the true specific force of an IMU frame to what the sensor outputs,
// with the model of AccelErrorParams (imu_error_params.h):
//   a_meas = C_a^-1 (f_I + b_a + n_a),   b_a = turn-on constant + random walk
// Its random streams are its own (NoiseTerm kAccel*), so adding accelerometers never changes a
// gyro draw. The bias random walk is discretised exactly: b(k+1) = b(k) + N_rw sqrt(dt) w(k).
#pragma once

#include <random>

#include "bacsim/noise/imu_error_params.h"
#include "bacsim/noise/seed.h"

namespace bacsim::noise {

class AccelSimulator {
 public:
  // Validates params (throws ParamError naming `who` and the accelerometer_* key). The turn-on
  // bias is drawn here.
  AccelSimulator(const AccelErrorParams& params, double rate_hz, const SeedStream& seeds,
                 const std::string& who = "accelerometer");

  // One sample at t_s (strictly increasing between calls). f_i: true specific force in the IMU
  // frame [m/s^2]. Returns a_meas [m/s^2].
  Vec3 Measure(double t_s, const Vec3& f_i);
  // [m/s^2] total additive bias b_a of the last sample (before the first: the turn-on bias).
  const Vec3& Bias() const { return bias_; }

 private:
  AccelErrorParams p_;
  double dt_s_;
  Mat3 M_;            // C_a^-1
  Vec3 white_sigma_;  // [m/s^2] discrete white sigma at the nominal rate
  Vec3 turn_on_ = Vec3::Zero();
  Vec3 rw_ = Vec3::Zero();
  Vec3 bias_ = Vec3::Zero();
  double t_last_s_ = 0.0;
  bool started_ = false;
  std::mt19937_64 white_, walk_;
  std::normal_distribution<double> white_normal_{0.0, 1.0}, walk_normal_{0.0, 1.0};
};

}  // namespace bacsim::noise
