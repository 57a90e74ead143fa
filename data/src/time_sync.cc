#include "bacsim/data/time_sync.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "bacsim/fusion/so3.h"

namespace bacsim::data {

namespace {

// Cumulative integral S of the speed, trapezoidal (each sample stands for its own instant; a
// zero-order hold would delay the gyros by half a sample and bias the offset by as much), and its
// value at any time by linear interpolation.
class CumulativeSpeed {
 public:
  explicit CumulativeSpeed(const fusion::MultiImuSeries& gyro) : t_s_(gyro.t_s), S_(gyro.t_s.size()) {
    const int n = gyro.NumImus();
    std::vector<double> speed(t_s_.size(), 0.0);
    for (size_t k = 0; k < t_s_.size(); ++k) {
      for (int i = 0; i < n; ++i) speed[k] += gyro.Rate(i, static_cast<int>(k)).norm() / n;
    }
    S_[0] = 0.0;
    for (size_t k = 0; k + 1 < t_s_.size(); ++k) {
      S_[k + 1] = S_[k] + 0.5 * (speed[k] + speed[k + 1]) * (t_s_[k + 1] - t_s_[k]);
    }
  }
  double front() const { return t_s_.front(); }
  double back() const { return t_s_.back(); }
  double At(double t) const {
    const auto it = std::upper_bound(t_s_.begin(), t_s_.end(), t);
    size_t k = static_cast<size_t>(it - t_s_.begin());
    k = std::clamp<size_t>(k, 1, t_s_.size() - 1) - 1;
    const double a = (t - t_s_[k]) / (t_s_[k + 1] - t_s_[k]);
    return S_[k] + a * (S_[k + 1] - S_[k]);
  }

 private:
  std::vector<double> t_s_;
  std::vector<double> S_;
};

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

}  // namespace

TimeOffsetEstimate EstimateTimeOffset(const std::vector<double>& t_cam_s,
                                      const std::vector<Eigen::Matrix3d>& R_w_m_cam,
                                      const std::vector<bool>& valid,
                                      const fusion::MultiImuSeries& gyro,
                                      const TimeOffsetOptions& options) {
  if (t_cam_s.size() != R_w_m_cam.size() || t_cam_s.size() != valid.size()) {
    throw std::invalid_argument("time offset: camera times (" + std::to_string(t_cam_s.size()) +
                                "), orientations (" + std::to_string(R_w_m_cam.size()) +
                                ") and valid flags (" + std::to_string(valid.size()) +
                                ") differ in size");
  }
  fusion::ValidateSeries(gyro, "time offset: gyro series");
  if (gyro.NumSamples() < 3 || gyro.NumImus() < 1) {
    throw std::invalid_argument("time offset: gyro series too short");
  }
  if (!(options.max_offset_s > 0.0)) throw std::invalid_argument("time offset: max_offset_s <= 0");
  const double step =
      options.grid_step_s > 0.0 ? options.grid_step_s : (gyro.t_s.back() - gyro.t_s.front()) /
                                                              (gyro.NumSamples() - 1);
  const int L = static_cast<int>(std::ceil(options.max_offset_s / step));
  const double d_max = L * step;
  const CumulativeSpeed S(gyro);

  // Camera intervals between consecutive valid frames that stay inside the gyro span at every lag.
  std::vector<double> a_s, b_s, cam_speed;
  for (size_t j = 0; j + 1 < t_cam_s.size(); ++j) {
    if (!valid[j] || !valid[j + 1]) continue;
    const double a = t_cam_s[j], b = t_cam_s[j + 1];
    if (!(b > a)) throw std::invalid_argument("time offset: camera times not increasing at frame " +
                                              std::to_string(j + 1));
    if (a - d_max < S.front() || b + d_max > S.back()) continue;
    a_s.push_back(a);
    b_s.push_back(b);
    cam_speed.push_back(fusion::AngleBetween(R_w_m_cam[j], R_w_m_cam[j + 1]) / (b - a));
  }
  if (cam_speed.size() < 10) {
    throw std::invalid_argument("time offset: only " + std::to_string(cam_speed.size()) +
                                " valid camera intervals overlap the gyro span (need 10)");
  }
  std::vector<double> c(2 * L + 1), gyro_speed(cam_speed.size());
  for (int l = -L; l <= L; ++l) {
    const double d = l * step;
    for (size_t j = 0; j < cam_speed.size(); ++j) {
      gyro_speed[j] = (S.At(b_s[j] - d) - S.At(a_s[j] - d)) / (b_s[j] - a_s[j]);
    }
    c[l + L] = Correlation(cam_speed, gyro_speed);
  }
  const int best = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
  if (best == 0 || best == 2 * L) {
    throw std::invalid_argument("time offset: correlation peak at the edge of +-" +
                                std::to_string(options.max_offset_s) + " s; widen max_offset_s");
  }
  // Parabola through (-1, c0), (0, c1), (1, c2): vertex at (c0 - c2) / (2 (c0 - 2 c1 + c2)).
  const double c0 = c[best - 1], c1 = c[best], c2 = c[best + 1];
  const double den = c0 - 2.0 * c1 + c2;
  const double frac = den < 0.0 ? 0.5 * (c0 - c2) / den : 0.0;
  TimeOffsetEstimate est;
  est.offset_s = ((best - L) + frac) * step;
  est.peak_correlation = c1;
  est.intervals_used = static_cast<int>(cam_speed.size());
  return est;
}

}  // namespace bacsim::data
