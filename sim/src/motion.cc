#include "bacsim/sim/motion.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "bacsim/core/so3.h"

namespace bacsim::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

// Window value and derivative: 1 inside, sin^2 ramps of length ramp at both ends, 0 outside.
void Window(const MotionTerm& term, double t_s, double* w, double* w_dot) {
  *w = 1.0;
  *w_dot = 0.0;
  if (t_s <= term.t_begin_s || t_s >= term.t_end_s) {
    *w = 0.0;
    return;
  }
  if (term.ramp_s <= 0.0) return;
  const double k = 0.5 * M_PI / term.ramp_s;
  if (t_s < term.t_begin_s + term.ramp_s) {
    const double x = k * (t_s - term.t_begin_s);
    *w = std::sin(x) * std::sin(x);
    *w_dot = k * std::sin(2.0 * x);
  } else if (t_s > term.t_end_s - term.ramp_s) {
    const double x = k * (term.t_end_s - t_s);
    *w = std::sin(x) * std::sin(x);
    *w_dot = -k * std::sin(2.0 * x);
  }
}

// Sum of terms and its time derivative.
Eigen::Vector3d Sum(const std::vector<MotionTerm>& terms, double t_s, Eigen::Vector3d* dot, Eigen::Vector3d* ddot) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  if (dot) dot->setZero();
  if (ddot) ddot->setZero();
  for (const MotionTerm& term : terms) {
    double w, w_dot;
    Window(term, t_s, &w, &w_dot);
    if (w == 0.0 && w_dot == 0.0) continue;
    const double om = 2.0 * M_PI * term.freq_hz;
    const double s = std::sin(om * t_s + term.phase_rad);
    v += term.amplitude * (w * s);
    if (dot) *dot += term.amplitude * (w_dot * s + w * om * std::cos(om * t_s + term.phase_rad));
    if (ddot) {
      // Only used for translation terms, which are never windowed (w = 1, w_dot = 0).
      *ddot -= term.amplitude * (w * om * om * s);
    }
  }
  return v;
}

}  // namespace

Motion::Motion(const Eigen::Matrix3d& R_w_rest, const Eigen::Vector3d& p_w_rest, double max_angle_rad,
               std::vector<MotionTerm> rotation_terms, std::vector<MotionTerm> translation_terms, double pivot_m)
    : R_w_rest_(R_w_rest),
      p_w_rest_(p_w_rest),
      max_angle_rad_(max_angle_rad),
      rotation_terms_(std::move(rotation_terms)),
      translation_terms_(std::move(translation_terms)),
      pivot_m_(pivot_m) {
  if (!std::isfinite(pivot_m_)) throw std::invalid_argument("motion: pivot_m must be finite");
  if (!(max_angle_rad_ > 0.0 && max_angle_rad_ < M_PI)) {
    throw std::invalid_argument("motion: max angle must be in (0, pi) rad");
  }
  for (const MotionTerm& t : translation_terms_) {
    if (t.ramp_s != 0.0 || t.t_begin_s > -1e299 || t.t_end_s < 1e299) {
      throw std::invalid_argument("motion: translation terms cannot be windowed");
    }
  }
}

// phi = s(u) = u * L tanh(r / L) / r, and phi_dot = Ds(u) u_dot with
// Ds = g I + (sech^2(r/L) - g) / r^2 u u^T, g = L tanh(r/L) / r.
Eigen::Vector3d Motion::Phi(double t_s, Eigen::Vector3d* phi_dot) const {
  Eigen::Vector3d u_dot = Eigen::Vector3d::Zero();
  const Eigen::Vector3d u = Sum(rotation_terms_, t_s, phi_dot ? &u_dot : nullptr, nullptr);
  const double L = max_angle_rad_;
  const double r = u.norm();
  double g, h;  // h = (sech^2 - g) / r^2
  if (r < 1e-4 * L) {
    const double x2 = (r / L) * (r / L);
    g = 1.0 - x2 / 3.0;
    h = -2.0 / (3.0 * L * L);
  } else {
    const double th = std::tanh(r / L);
    g = L * th / r;
    h = ((1.0 - th * th) - g) / (r * r);
  }
  if (phi_dot) *phi_dot = g * u_dot + h * u * u.dot(u_dot);
  return g * u;
}

Eigen::Matrix3d Motion::R_w_m(double t_s) const { return R_w_rest_ * core::Exp(Phi(t_s, nullptr)); }

Eigen::Vector3d Motion::p_w_m(double t_s) const {
  const Eigen::Vector3d l_m(0.0, 0.0, pivot_m_);
  return p_w_rest_ + (R_w_rest_ - R_w_m(t_s)) * l_m + Sum(translation_terms_, t_s, nullptr, nullptr);
}

Eigen::Vector3d Motion::RateM(double t_s) const {
  Eigen::Vector3d phi_dot;
  const Eigen::Vector3d phi = Phi(t_s, &phi_dot);
  return core::RightJacobian(phi) * phi_dot;
}

Eigen::Vector3d Motion::AngularAccelM(double t_s) const {
  constexpr double kH = 1e-4;  // [s] central difference, error O(kH^2 * d^3w/dt^3) ~ 1e-7 rad/s^2
  return (RateM(t_s + kH) - RateM(t_s - kH)) / (2.0 * kH);
}

// The pivot term -R l e_z has velocity -R (w x l) and acceleration -R (alpha x l + w x (w x l)).
Eigen::Vector3d Motion::VelocityW(double t_s) const {
  Eigen::Vector3d v;
  Sum(translation_terms_, t_s, &v, nullptr);
  if (pivot_m_ != 0.0) {
    const Eigen::Vector3d l_m(0.0, 0.0, pivot_m_);
    v -= R_w_m(t_s) * RateM(t_s).cross(l_m);
  }
  return v;
}

Eigen::Vector3d Motion::AccelerationW(double t_s, const Eigen::Matrix3d& R, const Eigen::Vector3d& w,
                                      const Eigen::Vector3d& alpha) const {
  Eigen::Vector3d v, a;
  Sum(translation_terms_, t_s, &v, &a);
  if (pivot_m_ != 0.0) {
    const Eigen::Vector3d l_m(0.0, 0.0, pivot_m_);
    a -= R * (alpha.cross(l_m) + w.cross(w.cross(l_m)));
  }
  return a;
}

Eigen::Vector3d Motion::AccelerationW(double t_s) const {
  if (pivot_m_ == 0.0)
    return AccelerationW(t_s, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  return AccelerationW(t_s, R_w_m(t_s), RateM(t_s), AngularAccelM(t_s));
}

Eigen::Vector3d SpecificForceM(const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& w_m, const Eigen::Vector3d& alpha_m,
                               const Eigen::Vector3d& a_w, const Eigen::Vector3d& r_m) {
  return R_w_m.transpose() * (a_w + Eigen::Vector3d(0.0, 0.0, kGravity)) + alpha_m.cross(r_m) +
         w_m.cross(w_m.cross(r_m));
}

Eigen::Vector3d Motion::SpecificForceM(double t_s, const Eigen::Vector3d& r_m) const {
  return sim::SpecificForceM(R_w_m(t_s), RateM(t_s), AngularAccelM(t_s), AccelerationW(t_s), r_m);
}

void Motion::PoseAndRate(double t_s, Eigen::Matrix3d* R, Eigen::Vector3d* p, Eigen::Vector3d* w) const {
  Eigen::Vector3d phi_dot;
  const Eigen::Vector3d phi = Phi(t_s, &phi_dot);
  *R = R_w_rest_ * core::Exp(phi);
  *w = core::RightJacobian(phi) * phi_dot;
  const Eigen::Vector3d l_m(0.0, 0.0, pivot_m_);
  *p = p_w_rest_ + (R_w_rest_ - *R) * l_m + Sum(translation_terms_, t_s, nullptr, nullptr);
}

void Motion::ScaleRotation(double factor) {
  for (MotionTerm& t : rotation_terms_) t.amplitude *= factor;
}

Eigen::Matrix3d RestOrientation() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }

double RmsRatePerAxis(const Motion& motion, double duration_s, double sample_hz) {
  const int n = std::max(2, static_cast<int>(std::floor(duration_s * sample_hz)) + 1);
  double sum = 0.0;
  for (int k = 0; k < n; ++k) sum += motion.RateM(k / sample_hz).squaredNorm();
  return std::sqrt(sum / (3.0 * n));
}

namespace {

// The arguments MakeMotion refuses.
void CheckMotionParams(const MotionParams& params, double distance_m, double duration_s) {
  const auto bad = [](const std::string& field, const std::string& why) {
    return std::invalid_argument("motion: " + field + " " + why);
  };
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) throw bad("duration_s", "must be > 0");
  if (!(distance_m > 0.0)) throw bad("distance_m", "must be > 0");
  if (!(params.rate_rms_dps >= 0.0)) throw bad("rate_rms_dps", "must be >= 0");
  if (!(params.bandwidth_hz > 0.0)) throw bad("bandwidth_hz", "must be > 0");
  if (!(params.max_tilt_deg > 0.0 && params.max_tilt_deg < 90.0)) {
    throw bad("max_tilt_deg", "must be in (0, 90)");
  }
  if (!(params.translation_rms_m >= 0.0)) throw bad("translation_rms_m", "must be >= 0");
  if (!(params.pivot_fraction >= 0.0 && params.pivot_fraction <= 1.0)) {
    throw bad("pivot_fraction", "must be in [0, 1]");
  }
}

// Where a motion rests, how far it may tilt and its pivot; With: the motion of the given terms.
struct MotionRest {
  Eigen::Matrix3d R_w_rest;
  Eigen::Vector3d p_w_rest;
  double max_angle_rad;
  double pivot_m;
  Motion With(std::vector<MotionTerm> rot, std::vector<MotionTerm> trans) const {
    return Motion(R_w_rest, p_w_rest, max_angle_rad, std::move(rot), std::move(trans), pivot_m);
  }
};

// The random draws of a motion's sinusoids, in the order they are made: frequencies uniform in
// [f_lo, f_hi], phases uniform in [0, 2 pi).
struct TermDraws {
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> freq;
  std::uniform_real_distribution<double> phase;
  double Freq() { return freq(rng); }
  double Phase() { return phase(rng); }
};

// Small translation: 4 sinusoids per world axis, RMS rms_m per axis (none when 0).
std::vector<MotionTerm> TranslationTerms(double rms_m, TermDraws* draws) {
  std::vector<MotionTerm> trans;
  constexpr int kTransTerms = 4;
  const double b = rms_m / std::sqrt(0.5 * kTransTerms);
  for (int axis = 0; axis < 3 && b > 0.0; ++axis) {
    for (int k = 0; k < kTransTerms; ++k) {
      MotionTerm t;
      t.amplitude = b * Eigen::Vector3d::Unit(axis);
      t.freq_hz = draws->Freq();
      t.phase_rad = draws->Phase();
      trans.push_back(t);
    }
  }
  return trans;
}

// Hand-held rotation about rest: 8 sinusoids per axis scaled to an RMS rate of target_rad_s per
// axis over duration_s (the soft tilt limit included); none when target_rad_s is 0.
Motion HandheldMotion(const MotionRest& rest, const std::vector<MotionTerm>& trans, double target_rad_s,
                      double duration_s, TermDraws* draws) {
  // Equal rate amplitude a per sinusoid: unlimited RMS per axis = a sqrt(K/2).
  constexpr int kRotTerms = 8;
  std::vector<MotionTerm> rot;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < kRotTerms; ++k) {
      MotionTerm t;
      t.freq_hz = draws->Freq();
      t.phase_rad = draws->Phase();
      t.amplitude = Eigen::Vector3d::Unit(axis) / (2.0 * M_PI * t.freq_hz);
      rot.push_back(t);
    }
  }
  Motion motion = rest.With(rot, trans);
  if (target_rad_s == 0.0) return rest.With({}, trans);
  motion.ScaleRotation(target_rad_s / std::sqrt(0.5 * kRotTerms));
  // The soft limit lowers the rate near the cone's edge: rescale until the RMS matches.
  for (int iter = 0; iter < 30; ++iter) {
    const double rms = RmsRatePerAxis(motion, duration_s, 100.0);
    if (std::abs(rms / target_rad_s - 1.0) < 1e-3) break;
    motion.ScaleRotation(target_rad_s / rms);
  }
  return motion;
}

// Calibration rotation within the tilt limit max_angle_rad: rest, 7 excitation segments (x, y, z,
// xy, yz, zx, xyz) at an RMS rate of target_rad_s, rest; none when target_rad_s is 0.
std::vector<MotionTerm> CalibrationTerms(double max_angle_rad, double target_rad_s, double duration_s,
                                         TermDraws* draws) {
  std::vector<MotionTerm> rot;
  const double L = max_angle_rad;
  const double rest_s = std::min(1.0, 0.05 * duration_s);
  const double seg_s = (duration_s - 2.0 * rest_s) / 7.0;
  const double ramp_s = std::min(0.5, 0.2 * seg_s);
  const int masks[7] = {1, 2, 4, 3, 6, 5, 7};
  const double freq_ratio[3] = {1.0, 1.27, 1.61};  // incommensurate: combined axes decorrelate
  for (int s = 0; s < 7 && target_rad_s > 0.0; ++s) {
    const int active = __builtin_popcount(masks[s]);
    const double amp = 0.8 * L / std::sqrt(static_cast<double>(active));
    int n = 0;
    for (int axis = 0; axis < 3; ++axis) {
      if (!(masks[s] & (1 << axis))) continue;
      MotionTerm t;
      // RMS rate of a * sin(om t) is a * om / sqrt(2); the same on every active axis.
      const double ratio = freq_ratio[n++];
      t.amplitude = (amp / ratio) * Eigen::Vector3d::Unit(axis);
      t.freq_hz = ratio * target_rad_s * std::sqrt(2.0) / (2.0 * M_PI * amp);
      t.phase_rad = draws->Phase();
      t.t_begin_s = rest_s + s * seg_s;
      t.t_end_s = rest_s + (s + 1) * seg_s;
      t.ramp_s = ramp_s;
      rot.push_back(t);
    }
  }
  return rot;
}

}  // namespace

Motion MakeMotion(const MotionParams& params, double distance_m, double duration_s, uint64_t seed) {
  CheckMotionParams(params, distance_m, duration_s);
  const double pivot_m = params.pivot_fraction * distance_m;
  const MotionRest rest{RestOrientation(), Eigen::Vector3d(0.0, 0.0, distance_m), params.max_tilt_deg * kDeg, pivot_m};
  const double f_hi = params.bandwidth_hz;
  const double f_lo = 0.25 * f_hi;
  const double target_rad_s = params.rate_rms_dps * kDeg;
  TermDraws draws{std::mt19937_64(seed), std::uniform_real_distribution<double>(f_lo, f_hi),
                  std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)};

  if (params.kind == "static") return rest.With({}, {});
  if (params.kind != "handheld" && params.kind != "calibration") {
    throw std::invalid_argument("motion: kind '" + params.kind + "' is not handheld, calibration or static");
  }
  const std::vector<MotionTerm> trans = TranslationTerms(params.translation_rms_m, &draws);
  if (params.kind == "handheld") return HandheldMotion(rest, trans, target_rad_s, duration_s, &draws);
  return rest.With(CalibrationTerms(rest.max_angle_rad, target_rad_s, duration_s, &draws), trans);
}

}  // namespace bacsim::sim
