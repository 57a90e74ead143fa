// The paper's protocol on a recording (evaluate.h): read, clocks, stage A, windows, the
// self-check, the summary and the files.
#include "bacsim/pipeline/evaluate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "bacsim/data/calibration_io.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/noise/allan.h"
#include "bacsim/pipeline/stage_a.h"
#include "evaluate_internal.h"

namespace bacsim::pipeline {

using results::ComputeSummary;
using results::StageBFit;
using results::StageBFitOf;
using results::SummaryOptions;
using results::TrackScores;
using results::WithholdVerdict;
using results::WriteResultFolder;
using results::WriteSummaryJson;

namespace fs = std::filesystem;
using detail::MedianOf;
using detail::Ms;
using detail::Num;
using detail::SliceTrack;

namespace {

constexpr double kStampTol = 1e-9;  // [s] stamps are integer ns: a reference within this of a bound is on it

void Say(const EvaluateOptions& opt, const std::string& line) {
  if (opt.progress) opt.progress(line);
}

// The recording in its format (opt.format, data/recording_source.h), and at once what it holds and
// its damage, so that it is seen whatever comes next.
data::Recording ReadReported(const std::string& dir, const std::string& role, const EvaluateOptions& opt) {
  data::Recording rec = data::ReadRecordingAs(dir, opt.format);
  Say(opt, role + " " + dir + ":");
  for (const auto& imu : rec.imus) Say(opt, "  " + imu.name + " samples: " + data::Describe(imu.counts));
  Say(opt, "  reference (" + rec.reference.source + ") samples: " + data::Describe(rec.reference.counts));
  if (!rec.ground_truth.empty() && rec.ground_truth.file != rec.reference.file)
    Say(opt, "  ground truth samples: " + data::Describe(rec.ground_truth.counts));
  for (const auto& w : rec.warnings) Say(opt, "  warning: " + w);
  return rec;
}

void SayClocks(const SyncedRecording& s, const std::string& role, const EvaluateOptions& opt) {
  Say(opt, role + " clock offsets (t_X = t_imu0 + offset):");
  for (const StreamClock& c : s.clocks)
    Say(opt, "  " + c.stream + ": " + (c.how == "left out" ? std::string("left out") : c.Describe()));
}

// Per IMU of the recording, its densities in stage A's one precedence (stage_a.h): the options,
// sensor.yaml, the Allan estimate of a still segment, the defaults with a warning.
std::vector<fusion::ImuNoiseDensities> DensitiesOf(const data::Recording& rec, const EvaluateOptions& opt,
                                                   const StaticNoiseEstimate& still, std::vector<std::string>* source,
                                                   std::vector<std::string>* warnings) {
  std::vector<DensityEvidence> evidence(rec.imus.size());
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    evidence[i].name = rec.imus[i].name;
    evidence[i].stated_noise = rec.imus[i].gyroscope_noise_density;
    evidence[i].stated_random_walk = rec.imus[i].gyroscope_random_walk;
    if (still.found && i < still.density.size()) evidence[i].allan = still.density[i];
  }
  DensityOverride chosen;
  chosen.noise = opt.gyro_noise_density;
  chosen.random_walk = opt.gyro_random_walk;
  chosen.static_min_s = opt.static_min_s;
  return ChooseDensities(evidence, chosen, source, warnings);
}

template <class T>
std::vector<T> Pick(const std::vector<T>& all, const std::vector<int>& index) {
  std::vector<T> out;
  for (int i : index) out.push_back(all[static_cast<size_t>(i)]);
  return out;
}

fusion::StageAResult PickImus(const fusion::StageAResult& r, const std::vector<int>& index) {
  fusion::StageAResult out = r;
  out.calibs = Pick(r.calibs, index);
  out.imus = Pick(r.imus, index);
  return out;
}

// Leaves out of s every evaluated IMU not in `keep` (recording indices), for `reason`.
void KeepOnly(SyncedRecording* s, const std::vector<int>& keep, const std::string& reason) {
  std::vector<int> rows, index;
  std::vector<std::string> names;
  for (size_t q = 0; q < s->imu_index.size(); ++q) {
    const int i = s->imu_index[q];
    if (std::find(keep.begin(), keep.end(), i) != keep.end()) {
      rows.push_back(static_cast<int>(q));
      index.push_back(i);
      names.push_back(s->track.imu_names[q]);
      continue;
    }
    s->left_out.push_back({s->track.imu_names[q], s->imu_offsets[static_cast<size_t>(i)].peak_correlation, reason});
    s->warnings.push_back(s->track.imu_names[q] + " left out: " + reason);
    for (StreamClock& c : s->clocks)
      if (c.stream == s->track.imu_names[q]) c.how = "left out";
  }
  if (rows.size() == s->imu_index.size()) return;
  Eigen::MatrixXd w(3 * static_cast<Eigen::Index>(rows.size()), s->track.w_meas.w.cols());
  for (size_t q = 0; q < rows.size(); ++q) w.middleRows(3 * q, 3) = s->track.w_meas.w.middleRows(3 * rows[q], 3);
  s->track.w_meas.w = w;
  s->track.imu_names = names;
  s->imu_index = index;
}

struct StageA {
  fusion::StageAResult calib;  // for the evaluated IMUs, in track order
  std::string source;
  double seg0 = std::numeric_limits<double>::quiet_NaN(), seg1 = seg0;  // [s] imu0 clock, NaN = none
  bool solved = false;                                                  // here (not read from a file)
};

// A calibration file: one entry per IMU of the recording, or per evaluated IMU.
StageA StageAFromFile(const std::string& path, const data::Recording& rec, const SyncedRecording& s) {
  StageA a;
  const fusion::StageAResult all = data::ReadCalibrationYaml(path);
  a.source = "file " + path;
  if (all.calibs.size() == rec.imus.size())
    a.calib = PickImus(all, s.imu_index);
  else if (all.calibs.size() == s.imu_index.size())
    a.calib = all;
  else
    throw std::invalid_argument("evaluate: the calibration " + path + " has " + std::to_string(all.calibs.size()) +
                                " IMUs, the recording " + std::to_string(rec.imus.size()) + " (" +
                                std::to_string(s.imu_index.size()) + " evaluated)");
  return a;
}

// Stage A on a calibration recording (its own clocks: the recording's declared offsets are not
// applied to it) over the IMUs both recordings can evaluate.
StageA StageAOnRecording(const data::Recording& rec, SyncedRecording* s, const EvaluateOptions& opt,
                         const std::vector<fusion::ImuNoiseDensities>& densities, double sigma_default,
                         std::vector<std::string>* warnings) {
  StageA a;
  const data::Recording crec = ReadReported(opt.calibration_dir, "calibration recording", opt);
  if (crec.imus.size() != rec.imus.size())
    throw std::invalid_argument("evaluate: the calibration recording " + opt.calibration_dir + " has " +
                                std::to_string(crec.imus.size()) + " IMUs, the recording " +
                                std::to_string(rec.imus.size()));
  ClockOptions c_opt = opt.clocks;
  c_opt.declared_s.clear();
  SyncedRecording cs = SyncRecording(crec, c_opt, sigma_default);
  SayClocks(cs, "calibration recording", opt);
  for (const auto& w : cs.warnings) warnings->push_back("calibration recording: " + w);
  KeepOnly(s, cs.imu_index, "left out of the calibration recording, so stage A cannot calibrate it");
  KeepOnly(&cs, s->imu_index, "left out of the evaluated recording");
  StageARun run;
  run.solve.solve.rate_hold = opt.stage_c.hold;
  a.calib = RunStageA(cs.track.w_meas, cs.refs, Pick(densities, s->imu_index), run).result;
  a.source = "recording " + opt.calibration_dir;
  a.solved = true;
  return a;
}

// Stage A on [seg0, seg1) of this recording, or on all of it (reported as optimistic).
StageA StageAOnSegment(const SyncedRecording& s, const EvaluateOptions& opt,
                       const std::vector<fusion::ImuNoiseDensities>& densities, std::vector<std::string>* warnings) {
  StageA a;
  const double t_start = s.track.t_imu_s.front();
  double seg0 = s.track.t_imu_s.front(), seg1 = s.track.t_imu_s.back() + kStampTol;
  if (std::isfinite(opt.calibration_begin_s) && std::isfinite(opt.calibration_end_s)) {
    seg0 = t_start + opt.calibration_begin_s;
    seg1 = t_start + opt.calibration_end_s;
    if (!(seg1 > seg0)) throw std::invalid_argument("evaluate: --calibration-segment end must be after its begin");
    a.source = "segment [" + Num(opt.calibration_begin_s) + ", " + Num(opt.calibration_end_s) + ") s";
    a.seg0 = seg0;
    a.seg1 = seg1;
  } else {
    a.source = "the whole recording";
    warnings->push_back(
        "stage A calibrated on the evaluated recording itself (optimistic): give --calib, "
        "--calibration or --calibration-segment");
  }
  const data::Track seg = SliceTrack(s.track, seg0, seg1, true);
  std::vector<fusion::OrientationReference> refs;
  for (const auto& r : s.refs)
    if (r.t_s >= seg0 - kStampTol && r.t_s < seg1 - kStampTol) refs.push_back(r);
  StageARun run;
  run.solve.solve.rate_hold = opt.stage_c.hold;
  a.calib = RunStageA(seg.w_meas, refs, Pick(densities, s.imu_index), run).result;
  a.solved = true;
  return a;
}

StageA StageAOfEvaluation(const data::Recording& rec, SyncedRecording* s, const EvaluateOptions& opt,
                          const std::vector<fusion::ImuNoiseDensities>& densities, double sigma_default,
                          std::vector<std::string>* warnings) {
  StageA a = !opt.calib_file.empty()        ? StageAFromFile(opt.calib_file, rec, *s)
             : !opt.calibration_dir.empty() ? StageAOnRecording(rec, s, opt, densities, sigma_default, warnings)
                                            : StageAOnSegment(*s, opt, densities, warnings);
  // Solved here: its covariance policy applied by pipeline::RunStageA.
  if (a.solved)
    for (const auto& w : a.calib.warnings) warnings->push_back("stage A: " + w);
  return a;
}

// Window starts: from the start of the data, and with a calibration segment before it (where a
// window fits) and from its end on, stride apart.
std::vector<double> WindowStarts(double t0, double t_end, double length, double stride, const StageA& a) {
  std::vector<std::pair<double, double>> regions;
  if (std::isfinite(a.seg0)) {
    regions.push_back({t0, std::min(a.seg0, t_end)});
    regions.push_back({std::max(a.seg1, t0), t_end});
  } else {
    regions.push_back({t0, t_end});
  }
  std::vector<double> starts;
  for (const auto& [lo, hi] : regions)
    for (double w0 = lo; w0 + length <= hi + kStampTol; w0 += stride) starts.push_back(w0);
  return starts;
}

// The method names and IMU indices of a window scored on the evaluated IMUs, in the recording's
// numbering (imu3 stays imu3 when imu2 is left out).
void Renumber(TrackScores* sc, const std::vector<int>& index) {
  std::map<std::string, std::vector<double>> renamed;
  for (auto& [m, v] : sc->angle_rad) {
    std::string name = m;
    if (m.size() > 3 && m.compare(0, 3, "imu") == 0 && m.find_first_not_of("0123456789", 3) == std::string::npos) {
      const size_t q = std::stoul(m.substr(3));
      if (q < index.size()) name = "imu" + std::to_string(index[q]);
    }
    renamed[name] = std::move(v);
  }
  sc->angle_rad = std::move(renamed);
  for (auto* a : {&sc->bac_imu, &sc->oracle_imu})
    for (int& i : *a)
      if (i >= 0 && i < static_cast<int>(index.size())) i = index[static_cast<size_t>(i)];
}

// [rad] the angle turned over [t0, t0 + h] by imu0's measured rate.
double AngleTurned(const data::Track& t, double t0, double h) {
  double a = 0.0;
  for (size_t k = 1; k < t.t_imu_s.size(); ++k) {
    const double lo = std::max(t.t_imu_s[k - 1], t0), hi = std::min(t.t_imu_s[k], t0 + h);
    if (hi > lo) a += t.w_meas.Rate(0, static_cast<int>(k - 1)).norm() * (hi - lo);
  }
  return a;
}

struct Scored {
  std::vector<TrackScores> windows;
  std::vector<WindowCheck> checks;
};

// Every window scored: stage B on its aided references, stage C, scores, the self-check's input.
Scored ScoreWindows(const SyncedRecording& s, const StageA& a, const std::vector<fusion::ImuNoiseDensities>& dens_b,
                    const EvaluateOptions& opt, const CheckContext& check,
                    const fusion::ReferenceWeightingOptions& reference) {
  const int n = s.track.NumImus();
  fusion::StageCOptions c_opt = opt.stage_c;
  if (!opt.bac2_given) {
    // BAC-2 of the recording's imu1 and imu2 when both are evaluated and there are >= 3.
    std::vector<int> pair;
    for (int want : {1, 2})
      for (size_t q = 0; q < s.imu_index.size(); ++q)
        if (s.imu_index[q] == want) pair.push_back(static_cast<int>(q));
    c_opt.bac2_imus = n >= 3 && pair.size() == 2 ? pair : std::vector<int>{};
  }
  const double length = opt.aided_s + opt.open_loop_s;
  const double stride = opt.stride_s > 0.0 ? opt.stride_s : length;
  const double t0 = std::max(s.track.t_imu_s.front(), s.refs.front().t_s);
  const double t_end = std::min(s.track.t_imu_s.back(), s.refs.back().t_s + (s.has_truth ? opt.open_loop_s : 0.0));
  if (t_end - t0 < length) {
    throw std::invalid_argument("evaluate: the recording is shorter than one window: " + Num(t_end - t0) +
                                " s of IMU data with a reference < aided " + Num(opt.aided_s) + " s + open loop " +
                                Num(opt.open_loop_s) + " s");
  }
  std::vector<fusion::OrientationReference> score_frames;
  if (!s.has_truth) score_frames = s.refs;
  Scored out;
  int index = 0;
  for (double w0 : WindowStarts(t0, t_end, length, stride, a)) {
    const data::Track win = SliceTrack(s.track, w0, w0 + length, true);
    std::vector<fusion::OrientationReference> refs, frames;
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
      const ScoredTrack st = ScoreTrack(win, refs, a.calib.calibs, dens_b, c_opt, aided_end, opt.open_loop_s, index,
                                        frames, s.has_truth ? 0.0 : s.reference_period_s, reference);
      sc = st.scores;
      CheckContext c = check;
      // Stage B's residuals are judged against the sigma it weighed the frames by: under `fixed`
      // the fixed sigma (the fit only had to come that close; the frames' own, smaller sigma would
      // judge the gyro model's drift, which stage A's and B's models leave to the weighting),
      // else the frames' stated one.
      c.ref_sigma_rad =
          reference.weighting == fusion::ReferenceWeighting::kFixed ? reference.fixed_sigma_rad : StatedSigma(refs);
      out.checks.push_back(CheckFusedTrack(st, win, c));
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
    Renumber(&sc, s.imu_index);
    out.windows.push_back(sc);
    ++index;
  }
  if (out.windows.empty())
    throw std::invalid_argument("evaluate: no window outside the calibration segment fits the recording");
  return out;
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

double StatedSigma(const std::vector<fusion::OrientationReference>& refs) {
  std::vector<double> stated;
  for (const auto& r : refs) stated.push_back(std::sqrt(r.cov.trace() / 3.0));
  return MedianOf(stated);
}

double GrowthBound(double start_sigma_rad, double max_noise_density, double h_s, double turned_rad) {
  return kStartSigmas * std::sqrt(3.0) * start_sigma_rad +
         std::sqrt(3.0) * (kGrowthSigmas * max_noise_density * std::sqrt(h_s) + kGrowthBiasRadS * h_s) +
         kGrowthScale * turned_rad;
}

WindowCheck CheckFusedTrack(const ScoredTrack& st, const data::Track& track, const CheckContext& in) {
  WindowCheck c;
  const fusion::StageBResult& b = st.stage_b;
  if (b.t_ref_s.size() < 2 || !(in.ref_sigma_rad > 0.0)) return c;
  const double ta = b.t_ref_s.front(), tb = b.t_ref_s.back();
  Eigen::Matrix3d src = b.R_w_m_ref.front().transpose() * b.R_w_m_ref.back();
  if (in.has_truth)
    src = fusion::InterpolateRotation(track.t_imu_s, track.R_w_m, ta).transpose() *
          fusion::InterpolateRotation(track.t_imu_s, track.R_w_m, tb);
  std::vector<double> start, fit;
  double rms_all = 0.0;
  for (const fusion::StageBImu& imu : b.imus) {
    if (imu.R_w_m.size() < 2) continue;
    start.push_back(core::Log(src.transpose() * imu.R_w_m.front().transpose() * imu.R_w_m.back()).norm());
    double sq = 0.0;
    for (const auto& e : imu.e_i) sq += e.squaredNorm();
    const double rms = std::sqrt(sq / (3.0 * static_cast<double>(std::max<size_t>(1, imu.e_i.size()))));
    fit.push_back(rms / in.ref_sigma_rad);
    rms_all = std::max(rms_all, rms);
  }
  c.start_rad = MedianOf(start);
  const double sigma_b = std::max(in.ref_sigma_rad, rms_all);
  c.start_sigma_rad = std::sqrt(2.0 * (sigma_b * sigma_b + in.truth_sigma_rad * in.truth_sigma_rad));
  c.fit_ratio = MedianOf(fit);
  // Growth at the last horizon every method has.
  const auto& scores = st.scores;
  if (scores.horizons_s.empty()) return c;
  const size_t q = scores.horizons_s.size() - 1;
  const double h = scores.horizons_s[q];
  c.growth_rad = std::numeric_limits<double>::infinity();
  for (const auto& [m, v] : scores.angle_rad)
    if (q < v.size() && std::isfinite(v[q])) c.growth_rad = std::min(c.growth_rad, v[q]);
  c.growth_bound_rad = GrowthBound(c.start_sigma_rad, in.max_noise_density, h, AngleTurned(track, tb, h));
  return c;
}

RecordingCalibration CalibrateRecording(const std::string& dataset_dir, const EvaluateOptions& opt) {
  RecordingCalibration out;
  out.recording = ReadReported(dataset_dir, "recording", opt);
  const data::Recording& rec = out.recording;
  const double sigma_default = opt.ref_sigma_deg * M_PI / 180.0;
  out.synced = SyncRecording(rec, opt.clocks, sigma_default);
  SayClocks(out.synced, "recording", opt);
  std::vector<double> offsets;
  for (const auto& e : out.synced.imu_offsets) offsets.push_back(e.offset_s);
  std::vector<std::string> sources;
  const auto densities =
      DensitiesOf(rec, opt, EstimateStaticNoise(rec, offsets, opt.static_min_s), &sources, &out.warnings);
  EvaluateOptions whole = opt;
  whole.calibration_begin_s = whole.calibration_end_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> ignored;  // the "optimistic" warning is evaluate's, not calibrate's
  StageA a = StageAOnSegment(out.synced, whole, densities, &ignored);
  for (const auto& w : a.calib.warnings) out.warnings.push_back("stage A: " + w);
  out.warnings.insert(out.warnings.begin(), out.synced.warnings.begin(), out.synced.warnings.end());
  out.warnings.insert(out.warnings.begin(), rec.warnings.begin(), rec.warnings.end());
  out.problems = fusion::StageAProblems(a.calib);
  out.stage_a = a.calib;
  return out;
}

std::vector<std::string> CheckScores(const std::vector<WindowCheck>& windows, const std::string& score_source) {
  std::vector<double> start, fit, growth;
  double start_sigma = 0.0;
  for (const auto& w : windows) {
    if (!(w.start_sigma_rad > 0.0)) continue;
    start.push_back(w.start_rad / (std::sqrt(3.0) * w.start_sigma_rad));
    fit.push_back(w.fit_ratio);
    if (w.growth_bound_rad > 0.0 && std::isfinite(w.growth_rad)) growth.push_back(w.growth_rad / w.growth_bound_rad);
    start_sigma += w.start_sigma_rad / static_cast<double>(windows.size());
  }
  std::vector<std::string> out;
  if (start.empty()) return out;
  const double s = MedianOf(start), f = MedianOf(fit), g = MedianOf(growth);
  if (s > kStartSigmas)
    out.push_back(
        "at the start of the open loops, where stage B has just aligned to the reference, its rotation over "
        "the aided part differs from the " +
        score_source + "'s by " + Num(s) + " sigma (median over " + std::to_string(start.size()) + " windows; limit " +
        Num(kStartSigmas) + ", sigma " + Num(start_sigma * 180.0 / M_PI) + " deg): the " + score_source +
        " and the reference disagree. Likely causes: a clock offset not applied or wrong (declared "
        "time_offset_s, --time-offset), a body frame of the " +
        score_source + " other than the reference's, or orientations in other units or order");
  if (f > kFitSigmas)
    out.push_back("while aided, stage B's residuals against the reference are " + Num(f) +
                  " times the 1-sigma per axis stage B weighed it by (median over windows; limit " + Num(kFitSigmas) +
                  "): the gyros do not follow the reference. Likely causes: a wrong clock offset of the reference "
                  "(declared or estimated), rates or stamps in other units, a reference of another body or frame, "
                  "or a reference far noisier than stated (--ref-sigma-deg)");
  if (std::isfinite(g) && g > 1.0)
    out.push_back("the best method's open-loop error at the last horizon is " + Num(g) +
                  " times what the IMUs can do (median over windows; the bound: " + Num(kGrowthSigmas) +
                  " sigma of angle random walk, a bias error of " + Num(kGrowthBiasRadS) + " rad/s and " +
                  Num(100.0 * kGrowthScale) + " % of the angle turned): the " + score_source +
                  " does not describe the motion the gyros measured. Likely causes: its clock (offset or rate), "
                  "its frame, or rates in other units");
  return out;
}

EvaluateResult EvaluateRecording(const std::string& dataset_dir, const std::string& out_dir,
                                 const EvaluateOptions& opt) {
  if (!(opt.aided_s > 0.0) || !(opt.open_loop_s >= 0.05) || !(opt.stride_s >= 0.0))
    throw std::invalid_argument("evaluate: aided_s must be > 0, open_loop_s >= 0.05 s and stride_s >= 0");
  EvaluateResult res;
  const data::Recording rec = ReadReported(dataset_dir, "recording", opt);
  const double sigma_default = opt.ref_sigma_deg * M_PI / 180.0;
  res.synced = SyncRecording(rec, opt.clocks, sigma_default);
  SyncedRecording& s = res.synced;
  SayClocks(s, "recording", opt);
  std::vector<double> offsets;
  for (const auto& e : s.imu_offsets) offsets.push_back(e.offset_s);
  res.static_noise = EstimateStaticNoise(rec, offsets, opt.static_min_s);
  const std::vector<fusion::ImuNoiseDensities> densities =
      DensitiesOf(rec, opt, res.static_noise, &res.density_source, &res.warnings);
  res.densities = densities;
  StageA a = StageAOfEvaluation(rec, &s, opt, densities, sigma_default, &res.warnings);
  res.warnings.insert(res.warnings.begin(), s.warnings.begin(), s.warnings.end());
  res.warnings.insert(res.warnings.begin(), rec.warnings.begin(), rec.warnings.end());
  for (const auto& q : fusion::StageAProblems(a.calib)) res.suspect.push_back("stage A (" + a.source + "): " + q);
  std::vector<fusion::ImuNoiseDensities> dens_b;
  for (const auto& imu : a.calib.imus) dens_b.push_back(imu.noise);
  if (dens_b.size() != s.imu_index.size()) dens_b = Pick(densities, s.imu_index);

  CheckContext check;
  check.has_truth = s.has_truth;
  check.truth_sigma_rad = s.has_truth && !s.truth_is_reference && rec.ground_truth.sigma_rad > 0.0
                              ? rec.ground_truth.sigma_rad
                              : (rec.reference.sigma_rad > 0.0 ? rec.reference.sigma_rad : sigma_default);
  for (const auto& d : dens_b) check.max_noise_density = std::max(check.max_noise_density, d.noise_density);
  fusion::ReferenceWeightingOptions reference;
  reference.weighting = opt.reference_weighting;
  reference.fixed_sigma_rad = rec.reference.sigma_rad > 0.0 ? rec.reference.sigma_rad : sigma_default;
  Scored scored = ScoreWindows(s, a, dens_b, opt, check, reference);
  res.windows = std::move(scored.windows);
  res.checks = std::move(scored.checks);
  int included = 0;
  for (const auto& w : res.windows) included += !w.excluded;
  if (included == 0)
    throw std::invalid_argument("evaluate: every window failed; the first: " + res.windows.front().exclusion_reason);
  const StageBFit fit = StageBFitOf(res.windows, fusion::ToString(opt.reference_weighting));
  if (!fit.warning.empty()) res.warnings.push_back(fit.warning);
  const std::string score_source = s.has_truth ? "ground truth" : "reference";
  for (const auto& q : CheckScores(res.checks, score_source)) res.suspect.push_back(q);
  SummaryOptions s_opt;
  s_opt.seed = opt.seed;
  res.summary = ComputeSummary(res.windows, s_opt);
  for (const auto& q : res.suspect) WithholdVerdict(&res.summary, "suspect scores: " + q);
  res.stage_a = a.calib;
  res.description = detail::DescribeEvaluation(rec, res, a.source, opt);
  res.metadata = detail::EvaluateMetadata(rec, res, opt);

  // Everything computed: write.
  core::MakeOutputFolder(out_dir);  // evaluate --out DIR is created
  WriteResultFolder(out_dir, res.windows);
  WriteSummaryJson((fs::path(out_dir) / "summary.json").string(), res.summary, res.metadata);
  detail::WriteUsedCalibration(rec, res, out_dir);
  return res;
}

}  // namespace bacsim::pipeline
