#include "bacsim/experiments/evaluate.h"
#include "bacsim/fusion/number_text.h"


#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "bacsim/data/text_io.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/noise/allan.h"


namespace bacsim::experiments {

namespace fs = std::filesystem;

namespace {

std::string Ms(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << s * 1e3 << " ms";
  return os.str();
}

std::string Num(double v) { return fusion::ReadableNumber(v, 6); }

// Linear interpolation of a rate log at t (t inside its span).
Eigen::Vector3d RateAt(const data::RateLog& log, double t) {
  const auto it = std::upper_bound(log.t_s.begin(), log.t_s.end(), t);
  size_t k = static_cast<size_t>(it - log.t_s.begin());
  k = std::clamp<size_t>(k, 1, log.t_s.size() - 1) - 1;
  const double a = std::clamp((t - log.t_s[k]) / (log.t_s[k + 1] - log.t_s[k]), 0.0, 1.0);
  return (1.0 - a) * log.w[k] + a * log.w[k + 1];
}

double MedianSpacing(const std::vector<double>& t) {
  std::vector<double> d;
  for (size_t k = 0; k + 1 < t.size(); ++k) d.push_back(t[k + 1] - t[k]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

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
    vr.push_back(fusion::Log(R_ref[j].transpose() * R_ref[j + 1]));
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

// The samples inside [t0, t1]; covering: from the last at or before t0 to the first at or after
// t1 instead, so that a reference at t0 or t1 (whose stamp rarely falls on an IMU sample) lies
// inside the slice's span and is not dropped by stage B.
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

// Per IMU, the first available of: the options, sensor.yaml, the Allan estimate (white noise;
// the RMS over the axes, as stage A takes one density per IMU), the defaults with a warning.
std::vector<fusion::ImuNoiseDensities> DensitiesOf(const data::Recording& rec, const EvaluateOptions& opt,
                                                   const StaticNoiseEstimate& still, std::vector<std::string>* source,
                                                   std::vector<std::string>* warnings) {
  std::vector<fusion::ImuNoiseDensities> d(rec.imus.size());
  source->assign(rec.imus.size(), "");
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    const auto& imu = rec.imus[i];
    std::string& src = (*source)[i];
    if (opt.gyro_noise_density > 0.0) {
      d[i].noise_density = opt.gyro_noise_density;
      src = "option";
    } else if (imu.gyroscope_noise_density > 0.0) {
      d[i].noise_density = imu.gyroscope_noise_density;
      src = "sensor.yaml";
    } else if (still.found && i < still.density.size()) {
      d[i].noise_density = std::sqrt(still.density[i].squaredNorm() / 3.0);
      src = "allan";
    } else {
      src = "default";
      warnings->push_back(imu.name + ": no gyroscope_noise_density (option, sensor.yaml, or a still segment of >= " +
                          Num(opt.static_min_s) + " s for an Allan estimate); using the default " +
                          Num(d[i].noise_density) + " rad/s/sqrt(Hz)");
    }
    if (opt.gyro_random_walk > 0.0) {
      d[i].bias_random_walk = opt.gyro_random_walk;
    } else if (imu.gyroscope_random_walk > 0.0) {
      d[i].bias_random_walk = imu.gyroscope_random_walk;
    } else {
      warnings->push_back(imu.name + ": no gyroscope_random_walk (option or sensor.yaml); using the default " +
                          Num(d[i].bias_random_walk) + " rad/s^2/sqrt(Hz)");
    }
  }
  return d;
}

}  // namespace

StaticNoiseEstimate EstimateStaticNoise(const data::Recording& rec, const std::vector<double>& imu_offsets_s,
                                        double min_static_s) {
  constexpr double kBlockS = 1.0, kMaxStd = 0.01, kMaxMean = 0.1;  // [s], [rad/s], [rad/s]
  StaticNoiseEstimate out;
  if (rec.imus.empty() || imu_offsets_s.size() != rec.imus.size()) return out;
  const data::RateLog& g0 = rec.imus[0].gyro;
  // Still blocks of imu0, then the longest run of them.
  double best0 = 0.0, best1 = 0.0, run0 = 0.0;
  bool in_run = false;
  size_t k = 0;
  for (double b0 = g0.t_s.front(); b0 + kBlockS <= g0.t_s.back(); b0 += kBlockS) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    int cnt = 0;
    while (k < g0.t_s.size() && g0.t_s[k] < b0) ++k;
    for (size_t q = k; q < g0.t_s.size() && g0.t_s[q] < b0 + kBlockS; ++q, ++cnt) {
      sum += g0.w[q];
      sq += g0.w[q].cwiseProduct(g0.w[q]);
    }
    bool still = cnt >= 10;
    if (still) {
      const Eigen::Vector3d mean = sum / cnt;
      const Eigen::Vector3d var = (sq / cnt - mean.cwiseProduct(mean)).cwiseMax(0.0);
      still = var.cwiseSqrt().maxCoeff() < kMaxStd && mean.norm() < kMaxMean;
    }
    if (still && !in_run) run0 = b0, in_run = true;
    if (!still) in_run = false;
    if (in_run && b0 + kBlockS - run0 > best1 - best0) best0 = run0, best1 = b0 + kBlockS;
  }
  if (!(best1 - best0 >= min_static_s)) return out;
  out.t0_s = best0;
  out.t1_s = best1;
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    const data::RateLog& g = rec.imus[i].gyro;
    std::array<std::vector<double>, 3> y;
    for (size_t q = 0; q < g.t_s.size(); ++q) {
      const double t0 = g.t_s[q] - imu_offsets_s[i];  // on imu0's clock
      if (t0 >= best0 && t0 < best1)
        for (int a = 0; a < 3; ++a) y[a].push_back(g.w[q](a));
    }
    if (y[0].size() < 100) return StaticNoiseEstimate{};
    const double rate_hz = static_cast<double>(y[0].size() - 1) / (best1 - best0);
    Eigen::Vector3d n;
    for (int a = 0; a < 3; ++a) n(a) = noise::WhiteNoiseDensity(y[a], rate_hz);
    out.density.push_back(n);
  }
  out.found = true;
  return out;
}

SyncedRecording SyncRecording(const data::Recording& rec, const data::TimeOffsetOptions& sync_in,
                              double sigma_default_rad) {
  data::TimeOffsetOptions sync = sync_in;
  if (!std::isfinite(sync.center_s)) sync.center_s = 0.0;
  if (rec.reference.empty()) {
    throw std::invalid_argument(rec.dir + ": no reference orientation (none of mav0/attitude0/data.csv, "
                                          "mav0/vicon0/data.csv, mav0/state_groundtruth_estimate0/data.csv)");
  }
  SyncedRecording out;
  const int n = static_cast<int>(rec.imus.size());
  const data::RateLog& base = rec.imus[0].gyro;
  out.imu_offsets.resize(n);
  out.imu_offsets[0].peak_correlation = 1.0;
  double lo = base.t_s.front(), hi = base.t_s.back();
  for (int i = 1; i < n; ++i) {
    try {
      out.imu_offsets[i] = data::EstimateGyroOffset(rec.imus[i].gyro, base, sync);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(rec.imus[i].file + " against " + rec.imus[0].file + ": " + e.what());
    }
    lo = std::max(lo, rec.imus[i].gyro.t_s.front() - out.imu_offsets[i].offset_s);
    hi = std::min(hi, rec.imus[i].gyro.t_s.back() - out.imu_offsets[i].offset_s);
  }
  data::Track& t = out.track;
  for (const auto& imu : rec.imus) t.imu_names.push_back(imu.name);
  for (double ts : base.t_s)
    if (ts >= lo && ts <= hi) t.t_imu_s.push_back(ts);
  if (t.t_imu_s.size() < 3) throw std::invalid_argument(rec.dir + ": the IMUs share less than 3 samples of time");
  t.w_meas.t_s = t.t_imu_s;
  t.w_meas.w.resize(3 * n, static_cast<Eigen::Index>(t.t_imu_s.size()));
  for (int i = 0; i < n; ++i)
    for (size_t k = 0; k < t.t_imu_s.size(); ++k)
      t.w_meas.w.block<3, 1>(3 * i, static_cast<Eigen::Index>(k)) =
          RateAt(rec.imus[i].gyro, t.t_imu_s[k] + out.imu_offsets[i].offset_s);

  // Reference: overlap, offset, order check.
  const data::RecordedAttitude& ref = rec.reference;
  if (ref.t_s.back() < lo - sync.max_offset_s || ref.t_s.front() > hi + sync.max_offset_s) {
    throw std::invalid_argument(ref.file + ": the reference never overlaps the IMUs: it spans [" + Num(ref.t_s.front()) +
                                ", " + Num(ref.t_s.back()) + "] s, the IMUs [" + Num(lo) + ", " + Num(hi) +
                                "] s (from imu0's first stamp), search +-" + Num(sync.max_offset_s) +
                                " s: a different recording or a clock in other units");
  }
  const std::vector<bool> valid(ref.t_s.size(), true);
  try {
    out.reference_offset = data::EstimateTimeOffset(ref.t_s, ref.R_w_m, valid, t.w_meas, sync);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(ref.file + " against the IMUs: " + e.what());
  }
  {
    // Directions: the order of the quaternion columns and the sense of the reference.
    std::vector<double> tr;
    std::vector<Eigen::Matrix3d> swapped, inverted;
    for (size_t j = 0; j < ref.t_s.size(); ++j) {
      tr.push_back(ref.t_s[j] - out.reference_offset.offset_s);
      swapped.push_back(AsXyzw(ref.R_w_m[j]));
      inverted.push_back(ref.R_w_m[j].transpose());
    }
    const double as_read = DirectionMisfit(tr, ref.R_w_m, t.w_meas);
    const double as_xyzw = DirectionMisfit(tr, swapped, t.w_meas);
    const double as_inverse = DirectionMisfit(tr, inverted, t.w_meas);
    constexpr double kMaxMisfit = 0.25;
    if (as_read > kMaxMisfit) {
      std::string cause = "the reference is of another body, or the rates are not of this rig";
      const bool xyzw = as_xyzw < 0.5 * as_read && as_xyzw <= kMaxMisfit;
      const bool inverse = as_inverse < 0.5 * as_read && as_inverse <= kMaxMisfit;
      if (xyzw && inverse)
        cause = "the quaternions look like x, y, z, w order, or the orientations inverted (world to body): either "
                "fits (misfit " + Num(as_xyzw) + " / " + Num(as_inverse) + "); the layout wants q_w first, body to world";
      else if (xyzw)
        cause = "the quaternions look like x, y, z, w order (read so, the misfit is " + Num(as_xyzw) +
                "); the layout wants q_w first";
      else if (inverse)
        cause = "the orientations look inverted (world to body instead of body to world; inverted, the misfit is " +
                Num(as_inverse) + ")";
      throw std::invalid_argument(ref.file + ": the reference's rotation axes do not fit imu0's rates (misfit " +
                                  Num(as_read) + " of the rotation, limit " + Num(kMaxMisfit) + "): " + cause);
    }
  }
  const double d_ref = out.reference_offset.offset_s;
  const double var_default = sigma_default_rad * sigma_default_rad;
  const double var_file = ref.sigma_rad * ref.sigma_rad;
  std::vector<double> t_ref;
  std::vector<Eigen::Matrix3d> R_ref;
  for (size_t j = 0; j < ref.t_s.size(); ++j) {
    const double tj = ref.t_s[j] - d_ref;
    if (tj < t.t_imu_s.front() || tj > t.t_imu_s.back()) continue;
    const Eigen::Matrix3d cov = !ref.cov.empty() ? ref.cov[j]
                                : var_file > 0.0 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * var_file)
                                                 : Eigen::Matrix3d(Eigen::Matrix3d::Identity() * var_default);
    out.refs.push_back({tj, ref.R_w_m[j], cov});
    t_ref.push_back(tj);
    R_ref.push_back(ref.R_w_m[j]);
  }
  if (out.refs.size() < 10)
    throw std::invalid_argument(ref.file + ": only " + std::to_string(out.refs.size()) +
                                " reference samples fall inside the IMU data after the offset");
  out.reference_period_s = MedianSpacing(t_ref);

  // Truth (imu0's clock) or the reference, at every IMU sample, over the span it covers.
  out.has_truth = !rec.ground_truth.empty();
  const std::vector<double>& tq = out.has_truth ? rec.ground_truth.t_s : t_ref;
  const std::vector<Eigen::Matrix3d>& Rq = out.has_truth ? rec.ground_truth.R_w_m : R_ref;
  t = SliceTrack(data::Track(t), tq.front(), tq.back(), false);
  if (t.t_imu_s.size() < 3) throw std::invalid_argument(rec.dir + ": the ground truth does not overlap the IMUs");
  t.R_w_m.resize(t.t_imu_s.size());
  for (size_t k = 0; k < t.t_imu_s.size(); ++k) t.R_w_m[k] = fusion::InterpolateRotation(tq, Rq, t.t_imu_s[k]);
  std::vector<fusion::OrientationReference> inside;
  for (const auto& r : out.refs)
    if (r.t_s >= t.t_imu_s.front() && r.t_s <= t.t_imu_s.back()) inside.push_back(r);
  out.refs = inside;
  return out;
}

EvaluateResult EvaluateRecording(const std::string& dataset_dir, const std::string& out_dir,
                                 const EvaluateOptions& opt) {
  if (!(opt.aided_s > 0.0) || !(opt.open_loop_s >= 0.05) || !(opt.stride_s >= 0.0))
    throw std::invalid_argument("evaluate: aided_s must be > 0, open_loop_s >= 0.05 s and stride_s >= 0");
  EvaluateResult res;
  const data::Recording rec = data::ReadRecording(dataset_dir);
  const double sigma_default = opt.ref_sigma_deg * M_PI / 180.0;
  res.synced = SyncRecording(rec, opt.sync, sigma_default);
  const SyncedRecording& s = res.synced;
  const int n = s.track.NumImus();
  std::vector<double> offsets;
  for (const auto& e : s.imu_offsets) offsets.push_back(e.offset_s);
  res.static_noise = EstimateStaticNoise(rec, offsets, opt.static_min_s);
  std::vector<fusion::ImuNoiseDensities> densities =
      DensitiesOf(rec, opt, res.static_noise, &res.density_source, &res.warnings);
  res.densities = densities;

  // Stage A.
  fusion::StageAResult calib;
  std::string stage_a_source;
  const double t_start = s.track.t_imu_s.front();
  double seg0 = std::numeric_limits<double>::quiet_NaN(), seg1 = seg0;
  if (!opt.calib_file.empty()) {
    calib = data::ReadCalibrationYaml(opt.calib_file);
    stage_a_source = "file " + opt.calib_file;
  } else {
    fusion::MultiImuSeries series;
    std::vector<fusion::OrientationReference> refs;
    fusion::StageAOptions a_opt;
    a_opt.solve.rate_hold = opt.stage_c.hold;
    if (!opt.calibration_dir.empty()) {
      const data::Recording crec = data::ReadRecording(opt.calibration_dir);
      if (crec.imus.size() != rec.imus.size())
        throw std::invalid_argument("evaluate: the calibration recording " + opt.calibration_dir + " has " +
                                    std::to_string(crec.imus.size()) + " IMUs, the recording " + std::to_string(n));
      const SyncedRecording cs = SyncRecording(crec, opt.sync, sigma_default);
      series = cs.track.w_meas;
      refs = cs.refs;
      stage_a_source = "recording " + opt.calibration_dir;
    } else {
      if (std::isfinite(opt.calibration_begin_s) && std::isfinite(opt.calibration_end_s)) {
        seg0 = t_start + opt.calibration_begin_s;
        seg1 = t_start + opt.calibration_end_s;
        if (!(seg1 > seg0)) throw std::invalid_argument("evaluate: --calibration-segment end must be after its begin");
        stage_a_source = "segment [" + Num(opt.calibration_begin_s) + ", " + Num(opt.calibration_end_s) + ") s";
      } else {
        seg0 = s.track.t_imu_s.front();
        seg1 = s.track.t_imu_s.back();
        stage_a_source = "the whole recording";
        res.warnings.push_back("stage A calibrated on the evaluated recording itself (optimistic): give --calib, "
                               "--calibration or --calibration-segment");
      }
      const data::Track seg = SliceTrack(s.track, seg0, seg1, true);
      series = seg.w_meas;
      for (const auto& r : s.refs)
        if (r.t_s >= seg0 && r.t_s <= seg1) refs.push_back(r);
      if (stage_a_source == "the whole recording") seg0 = seg1 = std::numeric_limits<double>::quiet_NaN();
    }
    calib = fusion::CalibrateStageA(series, refs, densities, a_opt);
    fusion::ScaleStageACovariance(&calib);
    for (const auto& w : calib.warnings) res.warnings.push_back("stage A: " + w);
  }
  if (static_cast<int>(calib.calibs.size()) != n)
    throw std::invalid_argument("evaluate: the calibration has " + std::to_string(calib.calibs.size()) +
                                " IMUs, the recording " + std::to_string(n));
  std::vector<fusion::ImuNoiseDensities> dens_b;
  for (const auto& imu : calib.imus) dens_b.push_back(imu.noise);
  if (dens_b.size() != static_cast<size_t>(n)) dens_b = densities;

  // Windows.
  fusion::StageCOptions c_opt = opt.stage_c;
  if (!opt.bac2_given) c_opt.bac2_imus = n >= 3 ? std::vector<int>{1, 2} : std::vector<int>{};
  const double length = opt.aided_s + opt.open_loop_s;
  const double stride = opt.stride_s > 0.0 ? opt.stride_s : length;
  const double t0 = std::max(s.track.t_imu_s.front(), s.refs.front().t_s);
  const double t1 = std::min(s.track.t_imu_s.back(), s.refs.back().t_s + (s.has_truth ? opt.open_loop_s : 0.0));
  const double span = std::min(t1, s.track.t_imu_s.back()) - t0;
  if (span < length) {
    throw std::invalid_argument("evaluate: the recording is shorter than one window: " + Num(span) +
                                " s of IMU data with a reference < aided " + Num(opt.aided_s) + " s + open loop " +
                                Num(opt.open_loop_s) + " s");
  }
  std::vector<fusion::OrientationReference> score_frames;
  if (!s.has_truth) score_frames = s.refs;
  int index = 0;
  for (double w0 = t0; w0 + length <= t0 + span + 1e-9; w0 += stride) {
    if (std::isfinite(seg0) && w0 < seg1 && w0 + length > seg0) continue;  // overlaps stage A's data
    const data::Track win = SliceTrack(s.track, w0, w0 + length, true);
    std::vector<fusion::OrientationReference> refs, frames;
    // Window bounds to within kStampTol: stamps are integer ns, so a reference on a bound (the
    // recording's period dividing aided_s) stays in whatever the rounding of t - offset.
    constexpr double kStampTol = 1e-9;  // [s]
    for (const auto& r : s.refs)
      if (r.t_s >= w0 - kStampTol && r.t_s <= w0 + opt.aided_s + kStampTol) refs.push_back(r);
    for (const auto& r : score_frames)
      if (r.t_s >= w0 - kStampTol && r.t_s <= w0 + length + kStampTol) frames.push_back(r);
    // The aided part ends at the first IMU sample at or after its last reference, so that this
    // reference (whose stamp rarely falls on an IMU sample) is inside it and opens the open loop.
    double aided_end = w0 + opt.aided_s;
    if (!refs.empty()) {
      const auto it = std::lower_bound(win.t_imu_s.begin(), win.t_imu_s.end(), refs.back().t_s - 1e-12);
      if (it != win.t_imu_s.end()) aided_end = *it;
    }
    TrackScores sc;
    try {
      ScoredTrack st = ScoreTrack(win, refs, calib.calibs, dens_b, c_opt, aided_end, opt.open_loop_s, index,
                                  frames, s.has_truth ? 0.0 : s.reference_period_s);
      sc = st.scores;
    } catch (const std::invalid_argument& e) {
      sc.track = index;
      sc.excluded = true;
      sc.exclusion_reason = e.what();
    }
    if (!s.has_truth) sc.angle_rad.erase("oracle"), sc.oracle_imu = {-1, -1, -1};
    if (n == 1) {
      for (const char* m : {"bac", "bac2", "oracle"}) sc.angle_rad.erase(m);
      sc.bac_imu = sc.oracle_imu = {-1, -1, -1};
      sc.bac_fallback = false;
    }
    res.windows.push_back(sc);
    ++index;
  }
  if (res.windows.empty())
    throw std::invalid_argument("evaluate: no window outside the calibration segment fits the recording");
  SummaryOptions s_opt;
  s_opt.seed = opt.seed;
  int included = 0;
  for (const auto& w : res.windows) included += !w.excluded;
  if (included == 0)
    throw std::invalid_argument("evaluate: every window failed; the first: " + res.windows.front().exclusion_reason);
  res.summary = ComputeSummary(res.windows, s_opt);

  auto& md = res.metadata;
  md["scenario"] = "recording " + dataset_dir;
  md["version"] = BACSIM_VERSION;
  md["imus"] = std::to_string(n);
  md["score_against"] = s.has_truth ? "truth (state_groundtruth_estimate0)" : "reference (" + rec.reference.source + ")";
  md["reference_source"] = rec.reference.source;
  md["stage_a"] = stage_a_source;
  md["windows"] = std::to_string(res.windows.size()) + " of " + Num(opt.aided_s) + " s aided + " +
                  Num(opt.open_loop_s) + " s open loop, stride " + Num(stride) + " s";
  md["seed"] = std::to_string(opt.seed);
  if (n == 1) md["bac"] = "not applicable (single IMU)";
  for (int i = 0; i < n; ++i) {
    const auto& e = s.imu_offsets[i];
    md["time_offset_" + rec.imus[i].name] =
        i == 0 ? std::string("0 (time base)")
               : Ms(e.offset_s) + " (t_" + rec.imus[i].name + " = t_imu0 + offset; peak " + Num(e.peak_correlation) +
                     ", second peak ratio " + Num(e.second_peak_ratio) + ")";
    md["samples_" + rec.imus[i].name] = data::Describe(rec.imus[i].counts);
  }
  md["time_offset_reference"] = Ms(s.reference_offset.offset_s) + " (t_ref = t_imu0 + offset; peak " +
                                Num(s.reference_offset.peak_correlation) + ", second peak ratio " +
                                Num(s.reference_offset.second_peak_ratio) + ")";
  md["samples_reference"] = data::Describe(rec.reference.counts);
  if (res.static_noise.found)
    md["still_segment"] = "[" + Num(res.static_noise.t0_s) + ", " + Num(res.static_noise.t1_s) + "] s (imu0 clock)";
  for (int i = 0; i < n; ++i) {
    std::string v = Num(res.densities[i].noise_density) + " rad/s/sqrt(Hz) (" + res.density_source[i] + ")";
    if (res.static_noise.found) {
      const Eigen::Vector3d& a = res.static_noise.density[i];
      v += "; Allan over the still segment x " + Num(a(0)) + ", y " + Num(a(1)) + ", z " + Num(a(2));
    }
    md["gyro_noise_" + rec.imus[i].name] = v;
    if (i < static_cast<int>(calib.imus.size()) && opt.calib_file.empty()) {
      const auto& m = calib.imus[i];
      md["stage_a_" + rec.imus[i].name] = "chi2/dof " + Num(m.chi2_per_dof) + ", sigma R_m_i [deg] " +
                                          Num(m.sigma_R_m_i_rad(0) * 180.0 / M_PI) + " " +
                                          Num(m.sigma_R_m_i_rad(1) * 180.0 / M_PI) + " " +
                                          Num(m.sigma_R_m_i_rad(2) * 180.0 / M_PI);
    }
  }
  for (size_t k = 0; k < res.warnings.size(); ++k) md["warning_" + std::to_string(k + 1)] = res.warnings[k];

  res.stage_a = calib;
  // Everything computed: write.
  fs::create_directories(out_dir);
  WriteResultFolder(out_dir, res.windows);
  WriteSummaryJson((fs::path(out_dir) / "summary.json").string(), res.summary, md);
  return res;
}

}  // namespace bacsim::experiments
