#include "bacsim/noise/accel_simulator.h"

#include <cmath>
#include <stdexcept>

namespace bacsim::noise {

AccelSimulator::AccelSimulator(const AccelErrorParams& params, double rate_hz, const SeedStream& seeds,
                               const std::string& who)
    : p_(params), white_(seeds.Engine(NoiseTerm::kAccelWhite)), walk_(seeds.Engine(NoiseTerm::kAccelRandomWalk)) {
  Validate(p_, who);
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) throw std::invalid_argument(who + ": rate must be > 0 Hz");
  dt_s_ = 1.0 / rate_hz;
  M_ = p_.C.inverse();
  white_sigma_ = p_.noise_density * std::sqrt(rate_hz);
  std::mt19937_64 turn_on = seeds.Engine(NoiseTerm::kAccelTurnOn);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int a = 0; a < 3; ++a) turn_on_[a] = p_.turn_on_bias[a] * n(turn_on);
  bias_ = p_.bias + turn_on_;
}

Vec3 AccelSimulator::Measure(double t_s, const Vec3& f_i) {
  if (started_) {
    const double dt = t_s - t_last_s_;
    if (!(dt > 0.0)) throw std::invalid_argument("AccelSimulator: sample times must increase");
    for (int a = 0; a < 3; ++a) rw_[a] += p_.random_walk[a] * std::sqrt(dt) * walk_normal_(walk_);
  }
  started_ = true;
  t_last_s_ = t_s;
  bias_ = p_.bias + turn_on_ + rw_;
  Vec3 n;
  for (int a = 0; a < 3; ++a) n[a] = white_sigma_[a] * white_normal_(white_);
  return M_ * (f_i + bias_ + n);
}

}  // namespace bacsim::noise
