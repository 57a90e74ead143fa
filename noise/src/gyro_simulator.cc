#include "bacsim/noise/gyro_simulator.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::noise {

namespace {
// Relative tolerance on a step to reuse the coefficients precomputed for 1 / rate_hz.
constexpr double kNominalStepTolerance = 1e-6;
}  // namespace

GyroSimulator::GyroSimulator(const ImuErrorParams& params, double rate_hz, const SeedStream& seeds)
    : p_(params), rate_hz_(rate_hz), dt_s_(0.0) {
  Validate(p_, "GyroSimulator(imu " + std::to_string(seeds.imu) + ")");
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) throw std::invalid_argument("GyroSimulator: rate_hz must be > 0");
  dt_s_ = 1.0 / rate_hz_;
  M0_ = p_.C.inverse();
  white_sigma_ = p_.WhiteSigma(rate_hz_);
  rw_step_sigma_ = p_.gyroscope_random_walk * std::sqrt(dt_s_);
  white_on_ = (p_.gyroscope_noise_density.array() > 0.0).any();
  rw_on_ = (p_.gyroscope_random_walk.array() > 0.0).any();

  white_.engine = seeds.Engine(NoiseTerm::kWhite);
  rw_stream_.engine = seeds.Engine(NoiseTerm::kRandomWalk);
  bias_gm_stream_.engine = seeds.Engine(NoiseTerm::kBiasGm);
  bias_drift_stream_.engine = seeds.Engine(NoiseTerm::kBiasDrift);
  scale_drift_stream_.engine = seeds.Engine(NoiseTerm::kScaleDrift);
  bias_regime_stream_.engine = seeds.Engine(NoiseTerm::kBiasRegime);
  scale_regime_stream_.engine = seeds.Engine(NoiseTerm::kScaleRegime);

  if ((p_.turn_on_bias.array() > 0.0).any()) {
    Stream turn_on{seeds.Engine(NoiseTerm::kTurnOn)};
    turn_on_ = p_.turn_on_bias.cwiseProduct(turn_on.Normal3());
  }
  InitGm(&bias_gm_, p_.bias_gm, &bias_gm_stream_);
  InitGm(&bias_drift_, p_.bias_drift, &bias_drift_stream_);
  InitGm(&scale_drift_, p_.scale_drift, &scale_drift_stream_);
  InitRegime(&bias_regime_, p_.bias_regime, &bias_regime_stream_);
  InitRegime(&scale_regime_, p_.scale_regime, &scale_regime_stream_);
  truth_.temperature_degc = p_.temperature.At(0.0);
  truth_.C = p_.C;
}

// Stationary start x(0) ~ N(0, sigma^2); phi = exp(-dt/tau), q = sigma sqrt(1 - phi^2).
void GyroSimulator::InitGm(Gm* g, const GaussMarkovParams& gp, Stream* s) {
  g->on = gp.Active();
  if (!g->on) return;
  g->x = gp.sigma.cwiseProduct(s->Normal3());
  for (int a = 0; a < 3; ++a) {
    g->phi[a] = GaussMarkovPhi(gp.tau_s[a], dt_s_);
    g->q[a] = GaussMarkovStepSigma(gp.sigma[a], gp.tau_s[a], dt_s_);
  }
}

void GyroSimulator::StepGm(Gm* g, const GaussMarkovParams& gp, double dt_s, bool nominal, Stream* s) {
  if (!g->on) return;
  const Vec3 n = s->Normal3();
  if (nominal) {
    g->x = g->phi.cwiseProduct(g->x) + g->q.cwiseProduct(n);
    return;
  }
  for (int a = 0; a < 3; ++a)
    g->x[a] = GaussMarkovPhi(gp.tau_s[a], dt_s) * g->x[a] + GaussMarkovStepSigma(gp.sigma[a], gp.tau_s[a], dt_s) * n[a];
}

// First levels drawn now; the first switch of each axis after an exponential dwell. Draws are of
// unit variates scaled by the axis' sigma and dwell, so magnitudes never change the draws.
void GyroSimulator::InitRegime(Regime* r, const RegimeParams& rp, Stream* s) {
  r->on = rp.Active();
  if (!r->on) return;
  for (int a = 0; a < 3; ++a) {
    r->level[a] = rp.sigma[a] * s->Normal();
    r->next_s[a] = rp.mean_dwell_s[a] * s->Exponential1();
  }
}

void GyroSimulator::StepRegime(Regime* r, const RegimeParams& rp, double t_rel_s, Stream* s) {
  if (!r->on) return;
  for (int a = 0; a < 3; ++a)
    while (t_rel_s >= r->next_s[a]) {
      r->level[a] = rp.sigma[a] * s->Normal();
      r->next_s[a] += rp.mean_dwell_s[a] * s->Exponential1();
    }
}

void GyroSimulator::Advance(double t_s) {
  if (!std::isfinite(t_s)) throw std::invalid_argument("GyroSimulator::Measure: t_s is not finite");
  if (!started_) {
    started_ = true;
    first_t_s_ = last_t_s_ = t_s;
    return;
  }
  const double dt_s = t_s - last_t_s_;
  if (!(dt_s > 0.0)) {
    std::ostringstream os;
    os.precision(17);
    os << "GyroSimulator::Measure: t_s must increase, got " << t_s << " after " << last_t_s_;
    throw std::invalid_argument(os.str());
  }
  const bool nominal = std::abs(dt_s - dt_s_) <= kNominalStepTolerance * dt_s_;
  if (rw_on_) {
    const Vec3 n = rw_stream_.Normal3();
    rw_ += (nominal ? rw_step_sigma_ : Vec3(p_.gyroscope_random_walk * std::sqrt(dt_s))).cwiseProduct(n);
  }
  StepGm(&bias_gm_, p_.bias_gm, dt_s, nominal, &bias_gm_stream_);
  StepGm(&bias_drift_, p_.bias_drift, dt_s, nominal, &bias_drift_stream_);
  StepGm(&scale_drift_, p_.scale_drift, dt_s, nominal, &scale_drift_stream_);
  StepRegime(&bias_regime_, p_.bias_regime, t_s - first_t_s_, &bias_regime_stream_);
  StepRegime(&scale_regime_, p_.scale_regime, t_s - first_t_s_, &scale_regime_stream_);
  last_t_s_ = t_s;
}

Vec3 GyroSimulator::Output(double t_s, const Vec3& w_true_i, const Vec3& f_i, double temperature_degc) {
  while (schedule_index_ < p_.schedule.size() && p_.schedule[schedule_index_].t_s <= t_s) ++schedule_index_;
  const double dT = temperature_degc - p_.temperature.reference_degc;

  // Total additive bias and scale error of this sample (imu_error_params.h).
  Vec3 b = p_.gyroscope_bias + turn_on_ + rw_ + bias_gm_.x + bias_drift_.x + bias_regime_.level +
           p_.bias_temp_coeff * dT + p_.g_sensitivity * f_i;
  Vec3 s = scale_drift_.x + scale_regime_.level + p_.scale_temp_coeff * dT;
  if (schedule_index_ > 0) {
    const ScheduleStep& step = p_.schedule[schedule_index_ - 1];
    b += step.bias;
    s += step.scale;
  }

  // w_meas = diag(1 + s) C0^-1 (w_I + b + n), eq. (3) solved for w_meas.
  Vec3 u = w_true_i + b;
  if (white_on_) u += white_sigma_.cwiseProduct(white_.Normal3());
  Vec3 y = (Vec3::Ones() + s).cwiseProduct(M0_ * u);
  y += p_.scale_nonlinearity.cwiseProduct(y.cwiseAbs2());

  // Output stage: saturation at the range, rounding to whole LSBs.
  const double lsb = p_.quantisation_lsb, range = p_.saturation_range;
  if (lsb > 0.0) {
    const double q_max = range > 0.0 ? std::floor(range / lsb) : HUGE_VAL;
    for (int a = 0; a < 3; ++a) y[a] = std::clamp(std::round(y[a] / lsb), -q_max, q_max) * lsb;
  } else if (range > 0.0) {
    for (int a = 0; a < 3; ++a) y[a] = std::clamp(y[a], -range, range);
  }

  truth_.b = b;
  truth_.scale = s;
  truth_.C = p_.C * (Vec3::Ones() + s).cwiseInverse().asDiagonal();
  truth_.temperature_degc = temperature_degc;
  return y;
}

Vec3 GyroSimulator::Measure(double t_s, const Vec3& w_true_i, const Vec3& f_i) {
  Advance(t_s);
  return Output(t_s, w_true_i, f_i, p_.temperature.At(t_s));
}

Vec3 GyroSimulator::Measure(double t_s, const Vec3& w_true_i, const Vec3& f_i, double temperature_degc) {
  Advance(t_s);
  return Output(t_s, w_true_i, f_i, temperature_degc);
}

// SimulateGyros: measure_track.cc, beside the noise stage whose gyro part it shares.

}  // namespace bacsim::noise
