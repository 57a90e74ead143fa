// The clock model of a recording (evaluate.h): one offset per stream to imu0's clock, declared or
// estimated, and the common series on imu0's stamps that every later step uses.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "bacsim/pipeline/evaluate.h"
#include "bacsim/core/number_text.h"
#include "evaluate_internal.h"

namespace bacsim::pipeline {

namespace detail {

std::string Num(double v) { return core::ReadableNumber(v, 6); }

std::string Ms(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << s * 1e3 << " ms";
  return os.str();
}

Eigen::Vector3d RateAt(const data::RateLog& log, double t) {
  const auto it = std::upper_bound(log.t_s.begin(), log.t_s.end(), t);
  size_t k = static_cast<size_t>(it - log.t_s.begin());
  k = std::clamp<size_t>(k, 1, log.t_s.size() - 1) - 1;
  const double a = std::clamp((t - log.t_s[k]) / (log.t_s[k + 1] - log.t_s[k]), 0.0, 1.0);
  return (1.0 - a) * log.w[k] + a * log.w[k + 1];
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double MedianSpacing(const std::vector<double>& t) {
  std::vector<double> d;
  for (size_t k = 0; k + 1 < t.size(); ++k) d.push_back(t[k + 1] - t[k]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

data::Track SliceTrack(const data::Track& t, double t0, double t1, bool covering) {
  size_t a = 0, b = 0;
  while (a < t.t_imu_s.size() && t.t_imu_s[a] < t0 - 1e-12) ++a;
  if (covering && a > 0 && (a == t.t_imu_s.size() || t.t_imu_s[a] > t0 + 1e-12)) --a;
  b = a;
  while (b < t.t_imu_s.size() && t.t_imu_s[b] <= t1 + 1e-12) ++b;
  if (covering && b < t.t_imu_s.size() && b > 0 && t.t_imu_s[b - 1] < t1 - 1e-12) ++b;
  data::Track s;
  s.imu_names = t.imu_names;
  s.t_imu_s.assign(t.t_imu_s.begin() + a, t.t_imu_s.begin() + b);
  if (!t.R_w_m.empty()) s.R_w_m.assign(t.R_w_m.begin() + a, t.R_w_m.begin() + b);
  s.w_meas.t_s = s.t_imu_s;
  s.w_meas.w = t.w_meas.w.middleCols(a, b - a);
  return s;
}

}  // namespace detail

using detail::Ms;
using detail::Num;

std::string StreamClock::Describe() const {
  if (how == "time base") return "0 (time base)";
  std::string s = Ms(offset_s) + " (" + how;
  if (estimated) {
    s += "; peak " + Num(estimate.peak_correlation) + ", second peak ratio " + Num(estimate.second_peak_ratio);
  }
  return s + ")";
}

namespace {

constexpr double kDeclaredMismatchS = 0.005;  // [s] a declared offset this far from the estimate is warned about

// The quaternion of R read as if its file had x, y, z, w order.
Eigen::Matrix3d AsXyzw(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);  // the file's columns 1..4 as (w, x, y, z)
  return Eigen::Quaterniond(q.z(), q.w(), q.x(), q.y()).normalized().toRotationMatrix();
}

// How well the reference's body-frame rotations between consecutive samples, Log(R_j^T R_(j+1)),
// match imu0's integrated rate over the same intervals up to one constant rotation (Kabsch):
// sum |v_ref - R v_gyro|^2 / sum |v_ref|^2, 0 = perfect. The speed correlation cannot see a
// wrong quaternion order or an inverted reference (both keep every relative angle); this can.
double DirectionMisfit(const std::vector<double>& t_ref, const std::vector<Eigen::Matrix3d>& R_ref,
                       const fusion::MultiImuSeries& imu) {
  std::vector<Eigen::Vector3d> vr, vg;
  for (size_t j = 0; j + 1 < t_ref.size(); ++j) {
    const double a = t_ref[j], b = t_ref[j + 1];
    if (a < imu.t_s.front() || b > imu.t_s.back()) continue;
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (size_t k = std::upper_bound(imu.t_s.begin(), imu.t_s.end(), a) - imu.t_s.begin();
         k < imu.t_s.size() && imu.t_s[k] <= b; ++k)
      g += imu.Rate(0, static_cast<int>(k)) * (imu.t_s[k] - imu.t_s[k - 1]);
    vr.push_back(core::Log(R_ref[j].transpose() * R_ref[j + 1]));
    vg.push_back(g);
  }
  if (vr.size() < 10) return 0.0;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double norm = 0.0;
  for (size_t j = 0; j < vr.size(); ++j) {
    H += vr[j] * vg[j].transpose();
    norm += vr[j].squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  double res = 0.0;
  for (size_t j = 0; j < vr.size(); ++j) res += (vr[j] - R * vg[j]).squaredNorm();
  return norm > 0.0 ? res / norm : 0.0;
}

// The wrong quaternion order or sense of an orientation source, found on its rotation axes. With a
// declared offset a misfit that neither explains is left to the self-check (the declaration may be
// what is wrong, and the self-check says so with the scores it affects).
void CheckDirections(const data::RecordedAttitude& ref, double offset_s, const fusion::MultiImuSeries& imu,
                     bool declared) {
  std::vector<double> tr;
  std::vector<Eigen::Matrix3d> swapped, inverted;
  for (size_t j = 0; j < ref.t_s.size(); ++j) {
    tr.push_back(ref.t_s[j] - offset_s);
    swapped.push_back(AsXyzw(ref.R_w_m[j]));
    inverted.push_back(ref.R_w_m[j].transpose());
  }
  const double as_read = DirectionMisfit(tr, ref.R_w_m, imu);
  constexpr double kMaxMisfit = 0.25;
  if (as_read <= kMaxMisfit) return;
  const double as_xyzw = DirectionMisfit(tr, swapped, imu);
  const double as_inverse = DirectionMisfit(tr, inverted, imu);
  std::string cause = "the reference is of another body, or the rates are not of this rig";
  const bool xyzw = as_xyzw < 0.5 * as_read && as_xyzw <= kMaxMisfit;
  const bool inverse = as_inverse < 0.5 * as_read && as_inverse <= kMaxMisfit;
  if (declared && !xyzw && !inverse) return;
  if (xyzw && inverse)
    cause =
        "the quaternions look like x, y, z, w order, or the orientations inverted (world to body): either "
        "fits (misfit " +
        Num(as_xyzw) + " / " + Num(as_inverse) + "); the layout wants q_w first, body to world";
  else if (xyzw)
    cause = "the quaternions look like x, y, z, w order (read so, the misfit is " + Num(as_xyzw) +
            "); the layout wants q_w first";
  else if (inverse)
    cause = "the orientations look inverted (world to body instead of body to world; inverted, the misfit is " +
            Num(as_inverse) + ")";
  throw std::invalid_argument(ref.file + ": the orientations' rotation axes do not fit imu0's rates (misfit " +
                              Num(as_read) + " of the rotation, limit " + Num(kMaxMisfit) + "): " + cause);
}

// A declared offset of `stream`: the option, else the sensor.yaml's; false when neither.
bool Declared(const ClockOptions& opt, const std::string& stream, double yaml_s, StreamClock* c) {
  const auto it = opt.declared_s.find(stream);
  if (it != opt.declared_s.end()) {
    c->offset_s = it->second;
    c->how = "declared (option)";
    return true;
  }
  if (std::isfinite(yaml_s)) {
    c->offset_s = yaml_s;
    c->how = "declared (sensor.yaml)";
    return true;
  }
  return false;
}

// A declared offset checked against the estimate where one can be made: a warning when they
// differ by more than kDeclaredMismatchS.
template <class Estimate>
void CrossCheck(const StreamClock& c, Estimate estimate, std::vector<std::string>* warnings) {
  try {
    const data::TimeOffsetEstimate e = estimate();
    if (std::abs(e.offset_s - c.offset_s) > kDeclaredMismatchS)
      warnings->push_back(c.file + ": the declared clock offset " + Ms(c.offset_s) + " (" + c.how +
                          ") differs from the estimate " + Ms(e.offset_s) + " (peak " + Num(e.peak_correlation) +
                          ") by " + Ms(std::abs(e.offset_s - c.offset_s)) + ": check the declaration");
  } catch (const std::invalid_argument&) {
    // No estimate to compare with: the declaration stands.
  }
}

// One IMU's clock against imu0: declared, else estimated; left out (false) when the estimate is
// refused or its peak is below the options' minimum.
bool ImuClock(const data::Recording& rec, int i, const ClockOptions& opt, StreamClock* c, LeftOutImu* out,
              std::vector<std::string>* warnings) {
  const data::RecordedImu& imu = rec.imus[i];
  c->stream = imu.name;
  c->file = imu.file;
  const auto estimate = [&] {
    data::TimeOffsetOptions relaxed = opt.sync;
    relaxed.min_peak_correlation = -1.0;  // the peak is judged below, with its value in the message
    return data::EstimateGyroOffset(imu.gyro, rec.imus[0].gyro, relaxed);
  };
  if (Declared(opt, imu.name, imu.time_offset_s, c)) {
    CrossCheck(*c, estimate, warnings);
    return true;
  }
  out->name = imu.name;
  out->peak_correlation = std::numeric_limits<double>::quiet_NaN();
  try {
    c->estimate = estimate();
  } catch (const std::invalid_argument& e) {
    out->reason = std::string("its clock offset to imu0 was refused: ") + e.what();
    return false;
  }
  c->offset_s = c->estimate.offset_s;
  c->estimated = true;
  c->how = "estimated";
  out->peak_correlation = c->estimate.peak_correlation;
  if (c->estimate.peak_correlation < opt.sync.min_peak_correlation) {
    out->reason = "its rates correlate with imu0's at a peak of only " + Num(c->estimate.peak_correlation) +
                  " (minimum " + Num(opt.sync.min_peak_correlation) +
                  ", --min-correlation): not the same rigid body, a failing sensor, or too little motion";
    return false;
  }
  return true;
}

// The IMUs' clocks and the common series on imu0's stamps over the span all evaluated IMUs cover.
void SyncImus(const data::Recording& rec, const ClockOptions& opt, SyncedRecording* out) {
  const int n = static_cast<int>(rec.imus.size());
  out->imu_offsets.assign(n, data::TimeOffsetEstimate{});
  out->imu_offsets[0].peak_correlation = 1.0;
  StreamClock base{rec.imus[0].name, rec.imus[0].file, "time base", 0.0, false, {}};
  const auto declared0 = opt.declared_s.find(rec.imus[0].name);
  const double d0 = declared0 != opt.declared_s.end() ? declared0->second : rec.imus[0].time_offset_s;
  if (std::isfinite(d0) && d0 != 0.0)
    throw std::invalid_argument(rec.imus[0].name + ": a clock offset of " + Num(d0) +
                                " s was declared, but imu0 is "
                                "the time base (its offset is 0 by definition): declare the others relative to it");
  out->clocks.push_back(base);
  out->imu_index.push_back(0);
  const data::RateLog& g0 = rec.imus[0].gyro;
  double lo = g0.t_s.front(), hi = g0.t_s.back();
  for (int i = 1; i < n; ++i) {
    StreamClock c;
    LeftOutImu left;
    const bool kept = ImuClock(rec, i, opt, &c, &left, &out->warnings);
    if (!kept) {
      const std::string what = rec.imus[i].file + ": " + rec.imus[i].name + " left out: " + left.reason;
      if (opt.require_all_imus) throw std::invalid_argument(what + " (--require-all-imus)");
      out->left_out.push_back(left);
      out->warnings.push_back(what);
      c.how = "left out";
      out->clocks.push_back(c);
      continue;
    }
    out->imu_offsets[i] = c.estimated ? c.estimate : data::TimeOffsetEstimate{};
    out->imu_offsets[i].offset_s = c.offset_s;
    out->clocks.push_back(c);
    out->imu_index.push_back(i);
    lo = std::max(lo, rec.imus[i].gyro.t_s.front() - c.offset_s);
    hi = std::min(hi, rec.imus[i].gyro.t_s.back() - c.offset_s);
  }
  data::Track& t = out->track;
  for (int i : out->imu_index) t.imu_names.push_back(rec.imus[i].name);
  for (double ts : g0.t_s)
    if (ts >= lo && ts <= hi) t.t_imu_s.push_back(ts);
  if (t.t_imu_s.size() < 3) throw std::invalid_argument(rec.dir + ": the IMUs share less than 3 samples of time");
  t.w_meas.t_s = t.t_imu_s;
  t.w_meas.w.resize(3 * static_cast<Eigen::Index>(out->imu_index.size()), static_cast<Eigen::Index>(t.t_imu_s.size()));
  for (size_t q = 0; q < out->imu_index.size(); ++q) {
    const int i = out->imu_index[q];
    for (size_t k = 0; k < t.t_imu_s.size(); ++k)
      t.w_meas.w.block<3, 1>(3 * static_cast<Eigen::Index>(q), static_cast<Eigen::Index>(k)) =
          detail::RateAt(rec.imus[i].gyro, t.t_imu_s[k] + out->imu_offsets[i].offset_s);
  }
}

// An orientation source's clock against the aligned IMUs: declared, else estimated (refused:
// thrown naming the file).
StreamClock OrientationClock(const data::RecordedAttitude& src, const std::string& stream, const ClockOptions& opt,
                             const fusion::MultiImuSeries& imus, std::vector<std::string>* warnings) {
  StreamClock c;
  c.stream = stream;
  c.file = src.file;
  const auto estimate = [&] {
    return data::EstimateTimeOffset(src.t_s, src.R_w_m, std::vector<bool>(src.t_s.size(), true), imus, opt.sync);
  };
  if (Declared(opt, stream, src.time_offset_s, &c)) {
    CrossCheck(c, estimate, warnings);
    return c;
  }
  try {
    c.estimate = estimate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(src.file + " against the IMUs: " + e.what() + " (declare it: --time-offset " + stream +
                                "=SECONDS, or time_offset_s in its sensor.yaml)");
  }
  c.offset_s = c.estimate.offset_s;
  c.estimated = true;
  c.how = "estimated";
  return c;
}

// The reference samples on imu0's clock with their covariance: the file's, else its sigma_rad,
// else the default.
void PlaceReferences(const data::RecordedAttitude& ref, double d_ref, double sigma_default_rad, SyncedRecording* out) {
  const data::Track& t = out->track;
  const double var = ref.sigma_rad > 0.0 ? ref.sigma_rad * ref.sigma_rad : sigma_default_rad * sigma_default_rad;
  for (size_t j = 0; j < ref.t_s.size(); ++j) {
    const double tj = ref.t_s[j] - d_ref;
    if (tj < t.t_imu_s.front() || tj > t.t_imu_s.back()) continue;
    const Eigen::Matrix3d cov = !ref.cov.empty() ? ref.cov[j] : Eigen::Matrix3d(Eigen::Matrix3d::Identity() * var);
    out->refs.push_back({tj, ref.R_w_m[j], cov});
  }
  if (out->refs.size() < 10)
    throw std::invalid_argument(ref.file + ": only " + std::to_string(out->refs.size()) +
                                " reference samples fall inside the IMU data after the offset");
  std::vector<double> t_ref;
  for (const auto& r : out->refs) t_ref.push_back(r.t_s);
  out->reference_period_s = detail::MedianSpacing(t_ref);
}

// The truth (ground truth on its own clock, else the reference) at every IMU sample over the span
// it covers; the references outside that span are dropped.
void PlaceTruth(const data::Recording& rec, double d_gt, SyncedRecording* out) {
  std::vector<double> tq;
  std::vector<Eigen::Matrix3d> Rq;
  if (out->has_truth) {
    for (size_t k = 0; k < rec.ground_truth.t_s.size(); ++k) tq.push_back(rec.ground_truth.t_s[k] - d_gt);
    Rq = rec.ground_truth.R_w_m;
  } else {
    for (const auto& r : out->refs) tq.push_back(r.t_s), Rq.push_back(r.R_w_m);
  }
  data::Track& t = out->track;
  t = detail::SliceTrack(data::Track(t), tq.front(), tq.back(), false);
  if (t.t_imu_s.size() < 3)
    throw std::invalid_argument((out->has_truth ? rec.ground_truth.file : rec.reference.file) +
                                ": does not overlap the IMUs after its clock offset " + Ms(d_gt));
  t.R_w_m.resize(t.t_imu_s.size());
  for (size_t k = 0; k < t.t_imu_s.size(); ++k) t.R_w_m[k] = fusion::InterpolateRotation(tq, Rq, t.t_imu_s[k]);
  std::vector<fusion::OrientationReference> inside;
  for (const auto& r : out->refs)
    if (r.t_s >= t.t_imu_s.front() && r.t_s <= t.t_imu_s.back()) inside.push_back(r);
  out->refs = inside;
}

}  // namespace

SyncedRecording SyncRecording(const data::Recording& rec, const ClockOptions& clocks_in, double sigma_default_rad) {
  ClockOptions opt = clocks_in;
  if (!std::isfinite(opt.sync.center_s)) opt.sync.center_s = 0.0;
  if (rec.reference.empty()) {
    throw std::invalid_argument(rec.dir +
                                ": no reference orientation (none of mav0/attitude0/data.csv, "
                                "mav0/vicon0/data.csv, mav0/state_groundtruth_estimate0/data.csv)");
  }
  for (const auto& [stream, v] : opt.declared_s) {
    bool known = stream == "reference" || (stream == "ground_truth" && !rec.ground_truth.empty());
    for (const auto& imu : rec.imus) known = known || stream == imu.name;
    if (!known)
      throw std::invalid_argument("--time-offset " + stream + ": no such stream in " + rec.dir + " (imu0..imu" +
                                  std::to_string(rec.imus.size() - 1) + ", reference" +
                                  (rec.ground_truth.empty() ? "" : ", ground_truth") + ")");
  }
  SyncedRecording out;
  SyncImus(rec, opt, &out);
  const data::RecordedAttitude& ref = rec.reference;
  const data::Track& t = out.track;
  if (ref.t_s.back() < t.t_imu_s.front() - opt.sync.max_offset_s ||
      ref.t_s.front() > t.t_imu_s.back() + opt.sync.max_offset_s) {
    throw std::invalid_argument(ref.file + ": the reference never overlaps the IMUs: it spans [" +
                                Num(ref.t_s.front()) + ", " + Num(ref.t_s.back()) + "] s, the IMUs [" +
                                Num(t.t_imu_s.front()) + ", " + Num(t.t_imu_s.back()) +
                                "] s (from imu0's first stamp), search +-" + Num(opt.sync.max_offset_s) +
                                " s: a different recording or a clock in other units");
  }
  StreamClock rc = OrientationClock(ref, "reference", opt, t.w_meas, &out.warnings);
  rc.stream = "reference";
  out.reference_offset = rc.estimate;
  out.reference_offset.offset_s = rc.offset_s;
  CheckDirections(ref, rc.offset_s, t.w_meas, !rc.estimated);
  out.clocks.push_back(rc);
  PlaceReferences(ref, rc.offset_s, sigma_default_rad, &out);

  out.has_truth = !rec.ground_truth.empty();
  out.truth_is_reference = out.has_truth && rec.ground_truth.file == ref.file;
  double d_gt = rc.offset_s;
  if (out.has_truth) {
    StreamClock gc = rc;
    gc.stream = "ground_truth";
    if (out.truth_is_reference) {
      if (opt.declared_s.count("ground_truth") && opt.declared_s.at("ground_truth") != rc.offset_s)
        throw std::invalid_argument("--time-offset ground_truth: " + rec.ground_truth.file +
                                    " is the only orientation source, the reference: it has one clock offset "
                                    "(declare it as --time-offset reference=SECONDS)");
      gc.how = "the reference's (one source)";
      gc.estimated = false;
    } else {
      gc = OrientationClock(rec.ground_truth, "ground_truth", opt, t.w_meas, &out.warnings);
      CheckDirections(rec.ground_truth, gc.offset_s, t.w_meas, !gc.estimated);
    }
    d_gt = gc.offset_s;
    out.ground_truth_offset = gc.estimate;
    out.ground_truth_offset.offset_s = d_gt;
    out.clocks.push_back(gc);
  }
  PlaceTruth(rec, d_gt, &out);
  return out;
}

}  // namespace bacsim::pipeline
