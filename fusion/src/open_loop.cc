#include "bacsim/fusion/open_loop.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Log;
using core::Mat3;
using core::Vec3;
namespace {
void CheckFusion(const LinearFusion& fusion, const MultiImuSeries& series, const char* who) {
  ValidateSeries(series, who);
  if (fusion.M.cols() != series.w.rows()) {
    std::ostringstream os;
    os << who << ": estimator '" << fusion.name << "' takes " << fusion.M.cols() / 3 << " IMUs but the series has "
       << series.NumImus();
    throw std::invalid_argument(os.str());
  }
}
// The fused rate over [t_k, t_(k+1)] for a whole step.
Vec3 StepRate(const LinearFusion& f, const MultiImuSeries& s, int k, RateHold hold) {
  if (hold == RateHold::kZeroOrder || k + 1 >= s.NumSamples()) return f.Apply(s.w.col(k));
  return f.Apply(0.5 * (s.w.col(k) + s.w.col(k + 1)));  // midpoint of the linear segment
}

// The fused rate over the part [t_a, t_b] of interval k (midpoint of the linear segment).
Vec3 PartRate(const LinearFusion& f, const MultiImuSeries& s, int k, double t_a, double t_b, RateHold hold) {
  if (hold == RateHold::kZeroOrder || k + 1 >= s.NumSamples()) return f.Apply(s.w.col(k));
  const double u = (0.5 * (t_a + t_b) - s.t_s[k]) / (s.t_s[k + 1] - s.t_s[k]);
  return f.Apply((1.0 - u) * s.w.col(k) + u * s.w.col(k + 1));
}

}  // namespace

std::vector<Mat3> IntegrateFusion(const LinearFusion& fusion, const Mat3& R_w_m_0, const MultiImuSeries& series,
                                  RateHold hold) {
  CheckFusion(fusion, series, "IntegrateFusion");
  const int K = series.NumSamples();
  std::vector<Mat3> R(K);
  if (K == 0) return R;
  R[0] = R_w_m_0;
  for (int k = 0; k + 1 < K; ++k)
    R[k + 1] = IntegrateStep(R[k], StepRate(fusion, series, k, hold), series.t_s[k + 1] - series.t_s[k]);
  return R;
}

OpenLoopErrors EvaluateOpenLoop(const LinearFusion& fusion, const Mat3& R_w_m_0, const MultiImuSeries& series,
                                const std::vector<Mat3>& R_w_m_true, RateHold hold) {
  CheckFusion(fusion, series, "EvaluateOpenLoop");
  const int K = series.NumSamples();
  if (static_cast<int>(R_w_m_true.size()) != K) {
    std::ostringstream os;
    os << "EvaluateOpenLoop: " << R_w_m_true.size() << " true orientations for " << K << " samples";
    throw std::invalid_argument(os.str());
  }
  OpenLoopErrors out;
  out.horizon_s.resize(K);
  out.error_m.resize(K);
  out.angle_rad.resize(K);
  Mat3 R = R_w_m_0;
  for (int k = 0; k < K; ++k) {
    if (k > 0) R = IntegrateStep(R, StepRate(fusion, series, k - 1, hold), series.t_s[k] - series.t_s[k - 1]);
    out.horizon_s[k] = series.t_s[k] - series.t_s[0];
    out.error_m[k] = Log(R_w_m_true[k].transpose() * R);
    out.angle_rad[k] = out.error_m[k].norm();
  }
  return out;
}

std::vector<Mat3> IntegrateToTimes(const LinearFusion& fusion, const Mat3& R_w_m_0, double t_0_s,
                                   const MultiImuSeries& series, const std::vector<double>& t_query_s, RateHold hold) {
  CheckFusion(fusion, series, "IntegrateToTimes");
  const int K = series.NumSamples();
  std::vector<Mat3> out;
  out.reserve(t_query_s.size());
  if (t_query_s.empty()) return out;
  if (K == 0 || t_0_s < series.t_s.front() || t_0_s > series.t_s.back()) {
    std::ostringstream os;
    os.precision(12);
    os << "IntegrateToTimes: start time " << t_0_s << " s is outside the IMU series";
    throw std::invalid_argument(os.str());
  }
  // The trajectory steps from t_0 to the next sample, then sample to sample; each query time
  // branches off it with a partial step that is never carried forward, so the query times do not
  // change the trajectory (nor the other queries' results). Sample k holds interval [t_k, t_(k+1)).
  int k = static_cast<int>(std::upper_bound(series.t_s.begin(), series.t_s.end(), t_0_s) - series.t_s.begin()) - 1;
  Mat3 R = R_w_m_0;  // on the trajectory at time t
  double t = t_0_s;
  double t_prev = t_0_s;
  for (size_t q = 0; q < t_query_s.size(); ++q) {
    const double t_q = t_query_s[q];
    if (t_q < t_prev || t_q > series.t_s.back()) {
      std::ostringstream os;
      os.precision(12);
      os << "IntegrateToTimes: query time " << q << " (" << t_q << " s) is "
         << (t_q < t_prev ? "before the previous one or the start" : "after the last IMU sample");
      throw std::invalid_argument(os.str());
    }
    t_prev = t_q;
    while (k + 1 < K && series.t_s[k + 1] <= t_q) {
      R = IntegrateStep(R, PartRate(fusion, series, k, t, series.t_s[k + 1], hold), series.t_s[k + 1] - t);
      t = series.t_s[++k];
    }
    out.push_back(t_q > t ? IntegrateStep(R, PartRate(fusion, series, k, t, t_q, hold), t_q - t) : R);
  }
  return out;
}

}  // namespace bacsim::fusion
