// The self-check of `bacsim fuse --online` (online_fuse.h, CheckOnline): evaluate's bound of what
// the IMUs can do (evaluate.h), applied to what a stream has.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "bacsim/core/so3.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/pipeline/online_fuse.h"
#include "evaluate_internal.h"

namespace bacsim::pipeline {
namespace {

using core::Mat3;
using core::Vec3;

using detail::MedianOf;
using detail::Num;

// The rows' fused rate integrated over [t_a, t_b] from the identity (the rate between two rows
// linear, each piece by its midpoint) and, with turned, the angle it turns, sum |w| dt.
Mat3 IntegrateRows(const std::vector<OnlineRow>& rows, double t_a, double t_b, double* turned = nullptr) {
  Mat3 R = Mat3::Identity();
  if (turned) *turned = 0.0;
  auto k = std::upper_bound(rows.begin(), rows.end(), t_a, [](double t, const OnlineRow& r) { return t < r.t_s; });
  if (k == rows.begin()) k = rows.begin() + 1;
  for (; k != rows.end(); ++k) {
    const OnlineRow& lo = *(k - 1);
    const OnlineRow& hi = *k;
    const double a = std::max(t_a, lo.t_s), b = std::min(t_b, hi.t_s);
    if (b > a && hi.t_s > lo.t_s) {
      const double u = (0.5 * (a + b) - lo.t_s) / (hi.t_s - lo.t_s);
      const Vec3 w = (1.0 - u) * lo.w_m + u * hi.w_m;
      R = fusion::IntegrateStep(R, w, b - a);
      if (turned) *turned += w.norm() * (b - a);
    }
    if (hi.t_s >= t_b) break;
  }
  return R;
}

// The residual RMS per axis of one span's errors e_k (anchored at its first reference, time
// tau_k from it) after a straight line per axis, e_k ~ e_0 + b tau_k: the line takes the anchor
// frame's error and a constant bias error.
double LineResidualRms(const std::vector<double>& tau, const std::vector<Vec3>& e) {
  const double n = static_cast<double>(tau.size());
  double st = 0.0, stt = 0.0;
  for (double t : tau) st += t, stt += t * t;
  const double det = n * stt - st * st;
  double ssr = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    double se = 0.0, ste = 0.0;
    for (size_t k = 0; k < tau.size(); ++k) se += e[k](axis), ste += tau[k] * e[k](axis);
    const double slope = det > 0.0 ? (n * ste - st * se) / det : 0.0, e0 = (se - slope * st) / n;
    for (size_t k = 0; k < tau.size(); ++k) ssr += std::pow(e[k](axis) - e0 - slope * tau[k], 2);
  }
  return std::sqrt(ssr / std::max(1.0, 3.0 * n - 6.0));
}

// Spans of the aided part from one reference to the first at least kOnlineCheckSpanS later: the
// calibrated rates integrated from the span's first reference, against each reference in it.
void CheckSpans(const OnlineResult& calibrated, const OnlineStream& s, double sigma, OnlineCheck* c) {
  std::vector<double> ratios, tau;
  std::vector<Vec3> e;
  const fusion::OrientationReference* a = nullptr;
  const fusion::OrientationReference* last = nullptr;
  Mat3 R = Mat3::Identity();  // R_a times the rotation integrated from t_a to the last reference
  for (const auto& ref : s.refs) {
    if (ref.t_s < calibrated.rows.front().t_s || ref.t_s > calibrated.t_last_ref_s) continue;
    if (a) {
      R = R * IntegrateRows(calibrated.rows, last->t_s, ref.t_s);
      tau.push_back(ref.t_s - a->t_s);
      e.push_back(core::Log(ref.R_w_m.transpose() * R));
    }
    last = &ref;
    if (!a || ref.t_s >= a->t_s + kOnlineCheckSpanS) {
      if (tau.size() >= 3) ratios.push_back(LineResidualRms(tau, e) / sigma);
      a = &ref;
      R = ref.R_w_m;
      tau.assign(1, 0.0);
      e.assign(1, Vec3::Zero());
    }
  }
  c->spans = static_cast<int>(ratios.size());
  c->span_ratio = MedianOf(ratios);
}

// The open loop's error at the last horizon it reaches, against the truth, else the reference
// nearest after that time.
void CheckOpenLoop(const OnlineResult& r, const OnlineStream& s, double sigma, double density, OnlineCheck* c) {
  const double t0 = r.t_last_ref_s, t_last = r.rows.back().t_s;
  double h = 0.0;
  for (double x : kOnlineCheckHorizonsS)
    if (t0 + x <= t_last) h = x;
  if (!(h > 0.0) || r.references_given == 0) return;
  double error = std::numeric_limits<double>::quiet_NaN(), t_at = t0 + h;
  if (r.has_truth) {
    for (const OnlineRow& row : r.rows)
      if (row.t_s >= t0 + h) {
        error = row.error_rad, t_at = row.t_s;
        break;
      }
  } else {
    const auto ref = std::find_if(s.refs.begin(), s.refs.end(), [&](const auto& x) { return x.t_s >= t0 + h; });
    const auto row = std::find_if(r.rows.begin(), r.rows.end(),
                                  [&](const OnlineRow& x) { return ref != s.refs.end() && x.t_s >= ref->t_s; });
    if (ref == s.refs.end() || row == r.rows.end()) return;
    // The row's orientation carried back to the reference's time by its rate.
    const Mat3 R = fusion::IntegrateStep(row->R_w_m, row->w_m, ref->t_s - row->t_s);
    error = core::Log(ref->R_w_m.transpose() * R).norm();
    t_at = ref->t_s;
  }
  if (!std::isfinite(error)) return;
  double turned = 0.0;
  IntegrateRows(r.rows, t0, t_at, &turned);
  const double sigma_ends = std::sqrt(sigma * sigma + (r.has_truth ? 0.0 : sigma * sigma));
  c->horizon_s = h;
  c->growth_ratio = error / GrowthBound(sigma_ends, density, t_at - t0, turned);
}

}  // namespace

OnlineCheck CheckOnline(const OnlineResult& r, const OnlineResult& calibrated, const OnlineStream& s,
                        double ref_sigma_rad, double max_noise_density) {
  OnlineCheck c;
  if (r.rows.size() < 2 || calibrated.rows.size() < 2 || !(ref_sigma_rad > 0.0)) return c;
  CheckSpans(calibrated, s, ref_sigma_rad, &c);
  CheckOpenLoop(r, s, ref_sigma_rad, max_noise_density, &c);
  const std::string source = r.has_truth ? s.truth_name : "reference";
  if (c.spans > 0 && c.span_ratio > kFitSigmas)
    c.reasons.push_back(
        "while aided, the calibrated IMUs' rates (" + calibrated.method +
        ", the calibration's biases) integrated from a reference disagree with the references that follow by " +
        Num(c.span_ratio) + " times their stated 1-sigma per axis, once a constant bias is allowed (median over " +
        std::to_string(c.spans) + " spans of >= " + Num(kOnlineCheckSpanS) + " s; limit " + Num(kFitSigmas) +
        "): the gyros do not follow the reference. Likely causes: a wrong clock offset of the reference (declared "
        "or estimated), a reference of another body or frame, rates or stamps in other units, a calibration of "
        "another rig (--calib), or a reference far noisier than stated (--ref-sigma-deg)");
  if (std::isfinite(c.growth_ratio) && c.growth_ratio > 1.0)
    c.reasons.push_back("the open-loop error against the " + source + " " + Num(c.horizon_s) +
                        " s after the last reference is " + Num(c.growth_ratio) +
                        " times what the IMUs can do (the same bound): the " + source +
                        " does not describe the motion the gyros measured. Likely causes: its clock (offset or "
                        "rate), its frame, or rates in other units");
  return c;
}

OnlineCheck CheckOnline(const OnlineResult& result, const OnlineStream& stream, const fusion::StreamContext& context,
                        const OnlineOptions& options, double ref_sigma_rad, double max_noise_density) {
  OnlineOptions fixed = options;
  fixed.method = kOnlineCheckRates;
  const OnlineResult calibrated = result.method == kOnlineCheckRates
                                      ? result
                                      : StreamFuse(FindStreamingEstimator(fixed.method), context, stream, fixed);
  return CheckOnline(result, calibrated, stream, ref_sigma_rad, max_noise_density);
}

}  // namespace bacsim::pipeline
