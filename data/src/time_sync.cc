#include "bacsim/data/time_sync.h"
#include "bacsim/core/number_text.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "bacsim/core/so3.h"

namespace bacsim::data {

namespace {

std::string Num(double v) { return core::ReadableNumber(v, 10); }

double MedianPeriod(const std::vector<double>& t_s) {
  std::vector<double> dt(t_s.size() - 1);
  for (size_t k = 0; k + 1 < t_s.size(); ++k) dt[k] = t_s[k + 1] - t_s[k];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

void CheckLog(const RateLog& log, const std::string& who) {
  if (log.t_s.size() != log.w.size())
    throw std::invalid_argument(who + ": " + std::to_string(log.t_s.size()) + " stamps but " +
                                std::to_string(log.w.size()) + " rates");
  if (log.t_s.size() < 3) throw std::invalid_argument(who + ": fewer than 3 samples");
  fusion::ValidateTimes(log.t_s, who);
  for (size_t k = 0; k < log.w.size(); ++k)
    if (!log.w[k].allFinite()) throw std::invalid_argument(who + ": rate " + std::to_string(k) + " not finite");
}

// Second-order Butterworth low-pass (bilinear transform), direct form II transposed, started in
// the steady state of the first input so that the ends do not ring.
void Butterworth2(std::vector<double>& x, double cutoff_hz, double rate_hz) {
  const double K = std::tan(M_PI * cutoff_hz / rate_hz);
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * K + K * K);
  const double b0 = K * K * norm, b1 = 2.0 * b0, b2 = b0;
  const double a1 = 2.0 * (K * K - 1.0) * norm, a2 = (1.0 - std::sqrt(2.0) * K + K * K) * norm;
  double z2 = (b2 - a2) * x[0];
  double z1 = (b1 - a1) * x[0] + z2;
  for (double& v : x) {
    const double in = v;
    const double y = b0 * in + z1;
    z1 = b1 * in - a1 * y + z2;
    z2 = b2 * in - a2 * y;
    v = y;
  }
}

// Speed integral S on a uniform grid t0 + k h of the speed v linear between samples (each sample
// stands for its instant; a zero-order hold would delay the gyro by half a sample), evaluated
// exactly at any time: S(t_k + tau) = S_k + v_k tau + (v_(k+1) - v_k) tau^2 / (2 h). S is smooth
// (C1), so the correlation is smooth in the lag and its maximum is not pulled toward samples.
class SpeedIntegral {
 public:
  SpeedIntegral(double t0_s, double h_s, const std::vector<double>& speed)
      : t0_(t0_s), h_(h_s), v_(speed), S_(speed.size(), 0.0) {
    for (size_t k = 0; k + 1 < speed.size(); ++k) S_[k + 1] = S_[k] + 0.5 * (speed[k] + speed[k + 1]) * h_;
  }
  double front() const { return t0_; }
  double back() const { return t0_ + h_ * static_cast<double>(S_.size() - 1); }
  double period() const { return h_; }
  double At(double t) const {
    const double u = (t - t0_) / h_;
    const long k = std::clamp<long>(static_cast<long>(std::floor(u)), 0, static_cast<long>(S_.size()) - 2);
    const double tau = (u - static_cast<double>(k)) * h_;
    return S_[k] + v_[k] * tau + 0.5 * (v_[k + 1] - v_[k]) * tau * tau / h_;
  }
  double Mean(double a, double b) const { return (At(b) - At(a)) / (b - a); }

 private:
  double t0_, h_;
  std::vector<double> v_;
  std::vector<double> S_;
};

RateLog RemoveStaticBias(const RateLog& log, double static_s) {
  if (!(static_s > 0.0)) return log;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t k = 0; k < log.t_s.size() && log.t_s[k] <= log.t_s.front() + static_s; ++k, ++n) mean += log.w[k];
  if (n < 2) throw std::invalid_argument("time offset: static_s " + Num(static_s) + " s holds fewer than 2 samples");
  mean /= n;
  RateLog out = log;
  for (auto& w : out.w) w -= mean;
  return out;
}

SpeedIntegral MakeSpeedIntegral(const std::vector<RateLog>& logs, const TimeOffsetOptions& opt) {
  std::vector<double> speed;
  double t0 = 0.0, h = 0.0;
  for (size_t i = 0; i < logs.size(); ++i) {
    const RateLog f = LowPassRates(RemoveStaticBias(logs[i], opt.static_s), opt.lowpass_hz);
    if (i == 0) {
      t0 = f.t_s.front();
      h = f.t_s.size() > 1 ? f.t_s[1] - f.t_s[0] : 1.0;
      speed.assign(f.t_s.size(), 0.0);
    }
    const size_t n = std::min(speed.size(), f.w.size());
    for (size_t k = 0; k < n; ++k) speed[k] += f.w[k].norm() / static_cast<double>(logs.size());
  }
  return SpeedIntegral(t0, h, speed);
}

double Correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0.0 || syy <= 0.0) return 0.0;
  return sxy / std::sqrt(sxx * syy);
}

// Intervals [a_j, b_j] of A (its clock) with mean speeds speed_A, against B's speed integral.
struct Intervals {
  std::vector<double> a_s, b_s, speed;
};

// Golden-section minimisation of f over [x0, x1] to a bracket of tol (at most max_iterations).
double GoldenMin(const std::function<double(double)>& f, double x0, double x1, double tol, int max_iterations = 80) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double xa = x1 - g * (x1 - x0), xb = x0 + g * (x1 - x0);
  double fa = f(xa), fb = f(xb);
  for (int it = 0; it < max_iterations && x1 - x0 > tol; ++it) {
    if (fa <= fb) {
      x1 = xb;
      xb = xa;
      fb = fa;
      xa = x1 - g * (x1 - x0);
      fa = f(xa);
    } else {
      x0 = xa;
      xa = xb;
      fa = fb;
      xb = x0 + g * (x1 - x0);
      fb = f(xb);
    }
  }
  return 0.5 * (x0 + x1);
}

// The search of the header on the lag grid center + l step, |l| <= L, then the refinement.
TimeOffsetEstimate Search(const Intervals& A, const SpeedIntegral& B, double center, double step, int L,
                          const TimeOffsetOptions& opt, const std::string& who) {
  if (A.speed.size() < 10) {
    throw std::invalid_argument(who + ": only " + std::to_string(A.speed.size()) +
                                " intervals overlap the other log at every lag of the search (center " + Num(center) +
                                " s +- " + Num(opt.max_offset_s) +
                                " s; need 10): the logs do not overlap in time, or the search range is wider than the "
                                "overlap");
  }
  std::vector<double> y(A.speed.size());
  const std::function<double(double)> c_at = [&](double d) {
    for (size_t j = 0; j < y.size(); ++j) y[j] = B.Mean(A.a_s[j] - d, A.b_s[j] - d);
    return Correlation(A.speed, y);
  };
  std::vector<double> c(2 * L + 1);
  for (int l = -L; l <= L; ++l) c[l + L] = c_at(center + l * step);
  const int best = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
  const auto lag = [&](int i) { return center + (i - L) * step; };
  if (best == 0 || best == 2 * L) {
    throw std::invalid_argument(who + ": correlation peak at the edge of the search (offset " + Num(lag(best)) +
                                " s, search " + Num(center) + " +- " + Num(opt.max_offset_s) +
                                " s): the offset is likely outside the range (widen max_offset_s, or set the "
                                "center), or the logs do not see the same motion");
  }
  // Main lobe: outward from the peak while the correlation keeps falling (1e-3 tolerance).
  constexpr double kTol = 1e-3;
  int lo = best, hi = best;
  while (lo > 0 && c[lo - 1] <= c[lo] + kTol) --lo;
  while (hi < 2 * L && c[hi + 1] <= c[hi] + kTol) ++hi;
  double second = -1.0;
  int second_i = -1;
  for (int i = 0; i <= 2 * L; ++i)
    if ((i < lo || i > hi) && c[i] > second) {
      second = c[i];
      second_i = i;
    }
  TimeOffsetEstimate est;
  est.center_s = center;
  est.max_offset_s = opt.max_offset_s;
  est.grid_step_s = step;
  est.lowpass_hz = opt.lowpass_hz > 0.0 ? opt.lowpass_hz : 0.0;
  est.intervals_used = static_cast<int>(A.speed.size());
  for (int i = 0; i <= 2 * L; ++i) est.lags_s.push_back(lag(i));
  est.correlation = c;
  est.second_peak_ratio = second_i >= 0 && c[best] > 0.0 ? std::max(0.0, second) / c[best] : 0.0;
  est.second_peak_offset_s = second_i >= 0 ? lag(second_i) : std::numeric_limits<double>::quiet_NaN();
  if (c[best] < opt.min_peak_correlation) {
    throw std::invalid_argument(who + ": peak correlation " + Num(c[best]) + " at offset " + Num(lag(best)) +
                                " s is below " + Num(opt.min_peak_correlation) +
                                ": the two logs do not fit (not the same rigid body, rates not in rad/s, a "
                                "reference of another body or frame sequence, too little motion, or an offset "
                                "outside the search: widen max_offset_s)");
  }
  if (est.second_peak_ratio > opt.max_second_peak_ratio) {
    throw std::invalid_argument(who + ": ambiguous correlation peak: a second peak at offset " +
                                Num(est.second_peak_offset_s) + " s reaches " + Num(est.second_peak_ratio) +
                                " of the peak at " + Num(lag(best)) + " s (limit " + Num(opt.max_second_peak_ratio) +
                                "): periodic or too little motion in the overlap; record varied motion or narrow "
                                "the search around the true offset");
  }
  // Golden-section maximisation of the continuous correlation between the neighbours.
  est.offset_s = GoldenMin([&](double x) { return -c_at(x); }, lag(best) - step, lag(best) + step, 1e-9 * step, 60);
  est.peak_correlation = std::max(c[best], c_at(est.offset_s));
  return est;
}

double GridStep(const TimeOffsetOptions& opt, double period_s) {
  if (opt.grid_step_s > 0.0) return opt.grid_step_s;
  return opt.lowpass_hz > 0.0 ? std::max(period_s, 0.1 / opt.lowpass_hz) : period_s;
}

void CheckOptions(const TimeOffsetOptions& opt, const std::string& who) {
  if (!(opt.max_offset_s > 0.0) || !std::isfinite(opt.max_offset_s))
    throw std::invalid_argument(who + ": max_offset_s must be > 0, got " + Num(opt.max_offset_s));
  if (!(opt.grid_step_s >= 0.0)) throw std::invalid_argument(who + ": grid_step_s must be >= 0");
  if (!(opt.max_second_peak_ratio > 0.0)) throw std::invalid_argument(who + ": max_second_peak_ratio must be > 0");
  if (!std::isfinite(opt.lowpass_hz)) throw std::invalid_argument(who + ": lowpass_hz not finite");
}

double AutoCenter(const TimeOffsetOptions& opt, double a_front, double a_back, double b_front, double b_back) {
  if (std::isfinite(opt.center_s)) return opt.center_s;
  const bool overlap = a_front < b_back && b_front < a_back;
  return overlap ? 0.0 : a_front - b_front;
}

// Rotation of a gyro log over [a, b] on its clock: product of Exp(w dt), rates linear between
// samples, each step integrated with the rate at its midpoint. a, b inside the log.
Eigen::Matrix3d GyroRotation(const RateLog& g, double a, double b) {
  size_t k = static_cast<size_t>(std::upper_bound(g.t_s.begin(), g.t_s.end(), a) - g.t_s.begin());
  k = std::clamp<size_t>(k, 1, g.t_s.size() - 1) - 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double t = a;
  while (t < b && k + 1 < g.t_s.size()) {
    const double next = std::min(b, g.t_s[k + 1]);
    if (next > t) {
      const double tm = 0.5 * (t + next);
      const double u = std::clamp((tm - g.t_s[k]) / (g.t_s[k + 1] - g.t_s[k]), 0.0, 1.0);
      R = R * core::Exp(((1.0 - u) * g.w[k] + u * g.w[k + 1]) * (next - t));
    }
    t = next;
    ++k;
  }
  return R;
}

// Kabsch misfit of the reference's body-frame rotation vectors against each gyro's over the
// same intervals shifted by d (one constant rotation per gyro): sum |v_ref - R v_gyro|^2 over
// the gyros and intervals / (gyros sum |v_ref|^2).
double AxisMisfit(const Intervals& A, const std::vector<Eigen::Vector3d>& v_ref, const std::vector<RateLog>& logs,
                  double d) {
  double res = 0.0, norm = 0.0;
  for (const RateLog& g : logs) {
    std::vector<Eigen::Vector3d> vg(v_ref.size());
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < v_ref.size(); ++j) {
      vg[j] = core::Log(GyroRotation(g, A.a_s[j] - d, A.b_s[j] - d));
      H += v_ref[j] * vg[j].transpose();
      norm += v_ref[j].squaredNorm();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
    for (size_t j = 0; j < v_ref.size(); ++j) res += (v_ref[j] - R * vg[j]).squaredNorm();
  }
  return norm > 0.0 ? res / norm : 0.0;
}

// Least-squares fit y_j ~ M x_j + c s_j (M 3x3, c 3x1; s_j a per-row scale of the constant, e.g.
// the interval length) and the residual sum |y - M x - c s|^2. M absorbs the unknown rotation and
// each gyro's scale and misalignment errors, c its bias, so that neither pulls the lag.
double AffineResidual(const std::vector<Eigen::Vector3d>& y, const std::vector<Eigen::Vector3d>& x,
                      const std::vector<double>& s) {
  Eigen::Matrix4d XtX = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> XtY = Eigen::Matrix<double, 4, 3>::Zero();
  double yy = 0.0;
  for (size_t j = 0; j < y.size(); ++j) {
    const Eigen::Vector4d r(x[j](0), x[j](1), x[j](2), s[j]);
    XtX += r * r.transpose();
    XtY += r * y[j].transpose();
    yy += y[j].squaredNorm();
  }
  const Eigen::Matrix<double, 4, 3> B = XtX.ldlt().solve(XtY);
  // |Y - X B|^2 = |Y|^2 - tr(B^T X^T Y) for the least-squares B.
  return std::max(0.0, yy - (B.transpose() * XtY).trace());
}

// The affine misfit of the reference's relative rotations against each gyro's over the intervals
// shifted by d: sum over gyros of AffineResidual(v_ref, v_gyro, interval length) / (gyros sum
// |v_ref|^2). Used to refine the lag; AxisMisfit (a rotation only) judges the fit.
double AffineAxisMisfit(const Intervals& A, const std::vector<Eigen::Vector3d>& v_ref, const std::vector<RateLog>& logs,
                        double d) {
  double res = 0.0, norm = 0.0;
  std::vector<double> len(v_ref.size());
  for (size_t j = 0; j < v_ref.size(); ++j) len[j] = A.b_s[j] - A.a_s[j];
  for (const RateLog& g : logs) {
    std::vector<Eigen::Vector3d> vg(v_ref.size());
    for (size_t j = 0; j < v_ref.size(); ++j) {
      vg[j] = core::Log(GyroRotation(g, A.a_s[j] - d, A.b_s[j] - d));
      norm += v_ref[j].squaredNorm();
    }
    res += AffineResidual(v_ref, vg, len);
  }
  return norm > 0.0 ? res / norm : 0.0;
}

TimeOffsetEstimate ReferenceAgainst(const std::vector<double>& t_ref_s, const std::vector<Eigen::Matrix3d>& R,
                                    const std::vector<bool>& valid, const SpeedIntegral& S,
                                    const TimeOffsetOptions& opt, const std::string& who,
                                    const std::vector<RateLog>& logs) {
  if (t_ref_s.size() != R.size() || t_ref_s.size() != valid.size()) {
    throw std::invalid_argument(who + ": reference times (" + std::to_string(t_ref_s.size()) + "), orientations (" +
                                std::to_string(R.size()) + ") and valid flags (" + std::to_string(valid.size()) +
                                ") differ in size");
  }
  if (t_ref_s.empty()) throw std::invalid_argument(who + ": empty reference");
  const double center = AutoCenter(opt, t_ref_s.front(), t_ref_s.back(), S.front(), S.back());
  const double step = GridStep(opt, S.period());
  const int L = static_cast<int>(std::ceil(opt.max_offset_s / step));
  const double d_max = L * step;
  Intervals A;
  for (size_t j = 0; j + 1 < t_ref_s.size(); ++j) {
    if (!valid[j] || !valid[j + 1]) continue;
    const double a = t_ref_s[j], b = t_ref_s[j + 1];
    if (!(b > a))
      throw std::invalid_argument(who + ": reference times not increasing at sample " + std::to_string(j + 1));
    if (a - center - d_max < S.front() || b - center + d_max > S.back()) continue;
    A.a_s.push_back(a);
    A.b_s.push_back(b);
    A.speed.push_back(core::AngleBetween(R[j], R[j + 1]) / (b - a));
  }
  TimeOffsetEstimate est = Search(A, S, center, step, L, opt, who);
  // Refinement on the rotation axes as well as the speed: minimise the Kabsch misfit of the
  // reference's relative rotations against each gyro's integrated rotation over the lag, by a
  // golden-section search within one grid step of the speed estimate (kept when the axes do not
  // fit, misfit > 0.25: then the reference's frame or order is wrong, which the caller reports).
  std::vector<Eigen::Vector3d> v_ref;
  for (size_t j = 0, q = 0; j + 1 < t_ref_s.size() && q < A.a_s.size(); ++j)
    if (valid[j] && valid[j + 1] && t_ref_s[j] == A.a_s[q]) {
      v_ref.push_back(core::Log(R[j].transpose() * R[j + 1]));
      ++q;
    }
  if (v_ref.size() != A.a_s.size() || logs.empty() || AxisMisfit(A, v_ref, logs, est.offset_s) > 0.25) return est;
  est.offset_s = GoldenMin([&](double d) { return AffineAxisMisfit(A, v_ref, logs, d); }, est.offset_s - step,
                           est.offset_s + step, 1e-7);
  return est;
}

}  // namespace

RateLog LowPassRates(const RateLog& log, double cutoff_hz) {
  CheckLog(log, "low-pass");
  const double h = MedianPeriod(log.t_s);
  const size_t n = static_cast<size_t>(std::floor((log.t_s.back() - log.t_s.front()) / h + 1e-9)) + 1;
  RateLog out;
  out.t_s.resize(n);
  out.w.resize(n);
  size_t k = 0;
  for (size_t q = 0; q < n; ++q) {
    const double t = log.t_s.front() + static_cast<double>(q) * h;
    while (k + 2 < log.t_s.size() && log.t_s[k + 1] <= t) ++k;
    const double a = std::clamp((t - log.t_s[k]) / (log.t_s[k + 1] - log.t_s[k]), 0.0, 1.0);
    out.t_s[q] = t;
    out.w[q] = (1.0 - a) * log.w[k] + a * log.w[k + 1];
  }
  if (cutoff_hz > 0.0 && cutoff_hz < 0.45 / h && n > 8) {
    std::vector<double> x(n);
    for (int axis = 0; axis < 3; ++axis) {
      for (size_t q = 0; q < n; ++q) x[q] = out.w[q](axis);
      Butterworth2(x, cutoff_hz, 1.0 / h);
      std::reverse(x.begin(), x.end());
      Butterworth2(x, cutoff_hz, 1.0 / h);
      std::reverse(x.begin(), x.end());
      for (size_t q = 0; q < n; ++q) out.w[q](axis) = x[q];
    }
  }
  return out;
}

TimeOffsetEstimate EstimateGyroOffset(const RateLog& a, const RateLog& b, const TimeOffsetOptions& opt) {
  const std::string who = "time offset (gyro vs gyro)";
  CheckOptions(opt, who);
  CheckLog(a, who + ", log A");
  CheckLog(b, who + ", log B");
  const SpeedIntegral SA = MakeSpeedIntegral({a}, opt);
  const SpeedIntegral SB = MakeSpeedIntegral({b}, opt);
  const double center = AutoCenter(opt, a.t_s.front(), a.t_s.back(), b.t_s.front(), b.t_s.back());
  const double step = GridStep(opt, std::max(SA.period(), SB.period()));
  const int L = static_cast<int>(std::ceil(opt.max_offset_s / step));
  const double d_max = L * step;
  Intervals A;
  for (double t = SA.front(); t + step <= SA.back(); t += step) {
    if (t - center - d_max < SB.front() || t + step - center + d_max > SB.back()) continue;
    A.a_s.push_back(t);
    A.b_s.push_back(t + step);
    A.speed.push_back(SA.Mean(t, t + step));
  }
  TimeOffsetEstimate est = Search(A, SB, center, step, L, opt, who);
  // Refinement on the rate vectors as well as the speed: minimise over the lag d the affine misfit
  // of A's low-passed rates against B's at t - d, w_A(t) ~ M w_B(t - d) + c (M: the rotation
  // between the gyros and their scale and misalignment differences, c: their bias difference),
  // by a golden-section search within one grid step of the speed estimate. The speed alone sees
  // no direction and is pulled by each gyro's biases and scale errors (~0.1-0.3 ms on the `paper`
  // IMUs; the vector fit ~0.01 ms). Kept as is when the vectors do not fit (relative misfit > 0.25).
  const RateLog FA = LowPassRates(RemoveStaticBias(a, opt.static_s), opt.lowpass_hz);
  const RateLog FB = LowPassRates(RemoveStaticBias(b, opt.static_s), opt.lowpass_hz);
  const double hb = FB.t_s.size() > 1 ? FB.t_s[1] - FB.t_s[0] : 1.0;
  const double edge = std::min(0.5, 0.05 * (FA.t_s.back() - FA.t_s.front()));  // filter start-up, both ends
  std::vector<Eigen::Vector3d> y;
  std::vector<double> ta;
  for (size_t k = 0; k < FA.t_s.size(); ++k) {
    const double t = FA.t_s[k];
    if (t < FA.t_s.front() + edge || t > FA.t_s.back() - edge) continue;
    if (t - est.offset_s - 2.0 * step < FB.t_s.front() + edge || t - est.offset_s + 2.0 * step > FB.t_s.back() - edge)
      continue;
    ta.push_back(t);
    y.push_back(FA.w[k]);
  }
  if (ta.size() < 30) return est;
  double yy = 0.0;
  Eigen::Vector3d ym = Eigen::Vector3d::Zero();
  for (const auto& v : y) ym += v / static_cast<double>(y.size());
  for (const auto& v : y) yy += (v - ym).squaredNorm();
  if (!(yy > 0.0)) return est;
  const std::vector<double> ones(ta.size(), 1.0);
  std::vector<Eigen::Vector3d> x(ta.size());
  const std::function<double(double)> misfit = [&](double d) {
    for (size_t k = 0; k < ta.size(); ++k) {
      const double u = (ta[k] - d - FB.t_s.front()) / hb;
      const size_t q = std::min(static_cast<size_t>(std::max(0.0, std::floor(u))), FB.t_s.size() - 2);
      const double f = u - static_cast<double>(q);
      x[k] = (1.0 - f) * FB.w[q] + f * FB.w[q + 1];
    }
    return AffineResidual(y, x, ones) / yy;
  };
  if (misfit(est.offset_s) > 0.25) return est;
  est.offset_s = GoldenMin(misfit, est.offset_s - step, est.offset_s + step, 1e-8);
  return est;
}

TimeOffsetEstimate EstimateReferenceOffset(const std::vector<double>& t_ref_s,
                                           const std::vector<Eigen::Matrix3d>& R_w_m_ref,
                                           const std::vector<bool>& valid, const RateLog& gyro,
                                           const TimeOffsetOptions& opt) {
  const std::string who = "time offset (reference vs gyro)";
  CheckOptions(opt, who);
  CheckLog(gyro, who + ", gyro");
  return ReferenceAgainst(t_ref_s, R_w_m_ref, valid, MakeSpeedIntegral({gyro}, opt), opt, who, {gyro});
}

TimeOffsetEstimate EstimateTimeOffset(const std::vector<double>& t_cam_s, const std::vector<Eigen::Matrix3d>& R_w_m_cam,
                                      const std::vector<bool>& valid, const fusion::MultiImuSeries& gyro,
                                      const TimeOffsetOptions& opt) {
  const std::string who = "time offset";
  CheckOptions(opt, who);
  fusion::ValidateSeries(gyro, who + ": gyro series");
  if (gyro.NumSamples() < 3 || gyro.NumImus() < 1) throw std::invalid_argument(who + ": gyro series too short");
  std::vector<RateLog> logs(gyro.NumImus());
  for (int i = 0; i < gyro.NumImus(); ++i) {
    logs[i].t_s = gyro.t_s;
    for (int k = 0; k < gyro.NumSamples(); ++k) logs[i].w.push_back(gyro.Rate(i, k));
  }
  return ReferenceAgainst(t_cam_s, R_w_m_cam, valid, MakeSpeedIntegral(logs, opt), opt, who, logs);
}

}  // namespace bacsim::data
