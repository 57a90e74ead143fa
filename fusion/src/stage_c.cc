#include "bacsim/fusion/stage_c.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>
#include <sstream>
#include <stdexcept>

#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/hybrid.h"
#include "bacsim/fusion/open_loop.h"
#include "bacsim/fusion/streaming.h"

namespace bacsim::fusion {
using core::Exp;
using core::Log;
using core::Mat3;
using core::Vec3;
namespace {

std::vector<Vec3> Subset(const std::vector<Vec3>& v, const std::vector<int>& idx) {
  std::vector<Vec3> out;
  for (int i : idx) out.push_back(v[i]);
  return out;
}

std::vector<GyroCalibration> Subset(const std::vector<GyroCalibration>& v, const std::vector<int>& idx) {
  std::vector<GyroCalibration> out;
  for (int i : idx) out.push_back(v[i]);
  return out;
}

MultiImuSeries SubsetSeries(const MultiImuSeries& s, const std::vector<int>& idx) {
  MultiImuSeries out;
  out.t_s = s.t_s;
  out.w.resize(3 * static_cast<Eigen::Index>(idx.size()), s.w.cols());
  for (size_t j = 0; j < idx.size(); ++j) out.w.middleRows(3 * j, 3) = s.w.middleRows(3 * idx[j], 3);
  return out;
}

// Index of the IMU sample at or just before t.
int SampleAtOrBefore(const std::vector<double>& t_s, double t) {
  return std::max(0, static_cast<int>(std::upper_bound(t_s.begin(), t_s.end(), t) - t_s.begin()) - 1);
}

void CheckInput(const StageCInput& in, const StageCOptions& opt) {
  const int n = static_cast<int>(in.calibs.size());
  if (n < 1) throw std::invalid_argument("stage C: no IMU");
  if (static_cast<int>(in.biases.size()) != n || in.imu.NumImus() != n) {
    std::ostringstream os;
    os << "stage C: " << n << " calibrations, " << in.biases.size() << " biases and " << in.imu.NumImus()
       << " IMU streams";
    throw std::invalid_argument(os.str());
  }
  if (in.R_w_m_true.size() != in.imu.t_s.size())
    throw std::invalid_argument("stage C: truth and IMU samples differ in number");
  if (in.t_ref_s.size() != in.R_w_m_ref.size())
    throw std::invalid_argument("stage C: reference times and orientations differ in number");
  const std::string window_problem = BacWindowProblem(opt.bac_window, static_cast<int>(in.t_ref_s.size()));
  if (!window_problem.empty()) throw std::invalid_argument("stage C: " + window_problem);
  for (int i : opt.bac2_imus)
    if (i < 0 || i >= n) throw std::invalid_argument("stage C: BAC-2 IMU " + std::to_string(i) + " does not exist");
  if (in.t_score_s.size() != in.R_w_m_score.size())
    throw std::invalid_argument("stage C: score frame times and orientations differ in number");
  if (!in.t_score_s.empty()) {
    if (!(in.score_period_s > 0.0)) throw std::invalid_argument("stage C: score frames need a frame period > 0");
    for (size_t j = 1; j < in.t_score_s.size(); ++j)
      if (!(in.t_score_s[j] > in.t_score_s[j - 1]))
        throw std::invalid_argument("stage C: score frame " + std::to_string(j) + " is not after the previous one");
  }
}

std::string Fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// RunStageC's rule for implausible data: every sample in [k_first, k_last] of every IMU finite and
// within max_abs_rate_rad_s on each axis (the limit stage B applies to the aided part).
void CheckIntegratedRates(const MultiImuSeries& imu, int k_first, int k_last, double max_abs_rate_rad_s) {
  if (!(max_abs_rate_rad_s > 0.0)) throw std::invalid_argument("stage C: max_abs_rate_rad_s must be > 0");
  for (int k = std::max(k_first, 0); k <= std::min(k_last, imu.NumSamples() - 1); ++k)
    for (Eigen::Index r = 0; r < imu.w.rows(); ++r) {
      const double w = imu.w(r, k);
      if (std::isfinite(w) && std::abs(w) <= max_abs_rate_rad_s) continue;
      std::ostringstream os;
      os << "stage C: rate of IMU " << r / 3 << " axis "
         << "xyz"[r % 3] << " at sample " << k << " (t = " << Fmt(imu.t_s[k]) << " s) is " << Fmt(w) << " rad/s, "
         << (std::isfinite(w) ? "beyond " + Fmt(max_abs_rate_rad_s) +
                                    " rad/s: no gyroscope measures that (a "
                                    "corrupt sample, or not in rad/s?)"
                              : std::string("not a number"))
         << "; the open loops integrate it, so the track is not scored";
      throw std::invalid_argument(os.str());
    }
}

bool IsRotation(const Mat3& R) {
  return R.allFinite() && (R.transpose() * R - Mat3::Identity()).norm() <= 1e-6 && R.determinant() > 0.0;
}

// Replays each IMU alone from R_0 at t_0 and returns its orientation at the query times.
std::vector<std::vector<Mat3>> ReplayEach(const StageCInput& in, const Mat3& R_0, double t_0,
                                          const std::vector<double>& t_q, RateHold hold) {
  std::vector<std::vector<Mat3>> est;
  for (int i = 0; i < static_cast<int>(in.calibs.size()); ++i)
    est.push_back(IntegrateToTimes(MakeSingle(in.calibs, in.biases, i), R_0, t_0, in.imu, t_q, hold));
  return est;
}

}  // namespace

Eigen::MatrixXd CriterionMse(const StageCInput& in, const StageCOptions& opt) {
  CheckInput(in, opt);
  switch (opt.criterion) {
    case BacCriterion::kStageB:
      if (in.R_w_m_est.size() != in.calibs.size())
        throw std::invalid_argument("stage C: criterion stage_b needs the stage-B estimates of every IMU");
      return WindowAxisMse(in.R_w_m_ref, in.R_w_m_est, in.calibs, opt.bac_window);
    case BacCriterion::kReplay: {
      const std::vector<double> t_q(in.t_ref_s.end() - opt.bac_window, in.t_ref_s.end());
      const std::vector<Mat3> ref(in.R_w_m_ref.end() - opt.bac_window, in.R_w_m_ref.end());
      const auto est = ReplayEach(in, ref.front(), t_q.front(), t_q, opt.hold);
      return WindowAxisMse(ref, est, in.calibs, opt.bac_window);
    }
  }
  throw std::invalid_argument("stage C: unknown BAC criterion " + std::to_string(static_cast<int>(opt.criterion)));
}

Eigen::MatrixXd OracleMse(const StageCInput& in, const StageCOptions& opt) {
  CheckInput(in, opt);
  const double t_begin = in.t_ref_s[in.t_ref_s.size() - opt.bac_window];
  const int k0 = SampleAtOrBefore(in.imu.t_s, t_begin);
  const int k1 = SampleAtOrBefore(in.imu.t_s, in.t_open_s);
  if (k1 <= k0) throw std::invalid_argument("stage C: the BAC window holds no IMU samples");
  const std::vector<double> t_q(in.imu.t_s.begin() + k0, in.imu.t_s.begin() + k1 + 1);
  const std::vector<Mat3> truth(in.R_w_m_true.begin() + k0, in.R_w_m_true.begin() + k1 + 1);
  const auto est = ReplayEach(in, truth.front(), t_q.front(), t_q, opt.hold);
  return WindowAxisMse(truth, est, in.calibs, static_cast<int>(t_q.size()));
}

namespace {

// The reference at each horizon: the exact orientation interpolated on SO(3) between IMU samples,
// or the camera frame nearest to t_open + h (RunStageC's rule in stage_c.h). Fills *t_q with the
// times scored.
std::vector<Mat3> HorizonReferences(const StageCInput& in, const StageCOptions& opt, std::vector<double>* t_q) {
  std::vector<Mat3> ref;
  const bool camera = !in.t_score_s.empty();
  for (double h : opt.horizons_s) {
    if (in.t_open_s + h > in.imu.t_s.back() + 1e-9) {
      std::ostringstream os;
      os << "stage C: horizon " << h << " s runs past the end of the track";
      throw std::invalid_argument(os.str());
    }
    const double t = std::min(in.t_open_s + h, in.imu.t_s.back());
    if (!camera) {
      t_q->push_back(t);
      ref.push_back(InterpolateRotation(in.imu.t_s, in.R_w_m_true, t));
      continue;
    }
    const int j = NearestScoreFrame(in.t_score_s, in.score_period_s, t, in.t_open_s, in.imu.t_s.back());
    if (j < 0) {
      std::ostringstream os;
      os << "camera lost the screen in the open loop at h = " << h << " s (no measured frame within "
         << in.score_period_s << " s of it)";
      throw std::invalid_argument(os.str());
    }
    t_q->push_back(in.t_score_s[j]);
    ref.push_back(in.R_w_m_score[j]);
  }
  if (!IsRotation(in.R_w_m_open0))
    throw std::invalid_argument("stage C: the open loop's start orientation is not a rotation");
  for (size_t q = 0; q < t_q->size(); ++q)
    if (!IsRotation(ref[q]))
      throw std::invalid_argument("stage C: the " + std::string(camera ? "score frame" : "truth") + " at h = " +
                                  Fmt(opt.horizons_s[q]) + " s (t = " + Fmt((*t_q)[q]) + " s) is not a rotation");
  return ref;
}

// The methods to score, each a rate map and the series it maps; `series` owns the series that are
// not the input's (BAC-2's subset, the streamed rates; a deque keeps the pointers valid).
struct MethodSet {
  std::vector<std::pair<LinearFusion, const MultiImuSeries*>> methods;
  std::deque<MultiImuSeries> series;
  std::set<std::string> registered;  // the registered estimators' names (for their failure messages)
};

// Stage C's own methods: BAC and its oracle (N >= 2), AVE, each single IMU, BAC-2 on its subset.
void AddBuiltInMethods(const StageCInput& in, const StageCOptions& opt, const Eigen::MatrixXd& mse, StageCResult* out,
                       MethodSet* set) {
  const int n = static_cast<int>(in.calibs.size());
  auto& methods = set->methods;
  if (n >= 2) {
    out->bac = ChooseBestAxes(mse, in.calibs, opt.bac);
    out->oracle = ChooseBestAxes(OracleMse(in, opt), in.calibs, opt.bac);
    methods.push_back({MakeBac(out->bac, in.calibs, in.biases), &in.imu});
  }
  methods.push_back({MakeAve(in.calibs, in.biases), &in.imu});
  for (int i = 0; i < n; ++i) methods.push_back({MakeSingle(in.calibs, in.biases, i), &in.imu});
  if (n >= 2) {
    auto oracle = MakeBac(out->oracle, in.calibs, in.biases);
    oracle.name = "oracle";
    methods.push_back({oracle, &in.imu});
  }
  if (n >= 2 && !opt.bac2_imus.empty()) {
    const auto calibs2 = Subset(in.calibs, opt.bac2_imus);
    Eigen::MatrixXd mse2(opt.bac2_imus.size(), 3);
    for (size_t j = 0; j < opt.bac2_imus.size(); ++j) mse2.row(j) = mse.row(opt.bac2_imus[j]);
    out->bac2 = ChooseBestAxes(mse2, calibs2, opt.bac);
    set->series.push_back(SubsetSeries(in.imu, opt.bac2_imus));
    auto bac2 = MakeBac(out->bac2, calibs2, Subset(in.biases, opt.bac2_imus));
    bac2.name = "bac2";
    methods.push_back({bac2, &set->series.back()});
  }
}

// Registered affine estimators from the window's evidence; one that fails is named and left out.
void AddRegisteredMethods(const StageCInput& in, const WindowEvidence& evidence, StageCResult* out, MethodSet* set) {
  for (const auto& e : fusion::RegisteredEstimators()) {
    set->registered.insert(e.name);
    try {
      set->methods.push_back({fusion::MakeRegistered(e, evidence), &in.imu});
    } catch (const std::exception& x) {
      out->failed_methods[e.name] = x.what();
    }
  }
}

// Streaming estimators: the track sample by sample from the first reference on, the frames while
// aided; their fused rate over the open loop is integrated like the affine maps (identity map on
// the rate series, same hold and query times).
void AddStreamingMethods(const StageCInput& in, const StageCOptions& opt, const WindowEvidence& evidence, int k_first,
                         int k_last, StageCResult* out, MethodSet* set) {
  const auto streaming = fusion::RegisteredStreamingEstimators();
  if (streaming.empty()) return;
  StreamContext ctx;
  ctx.evidence = evidence;
  ctx.t_first_ref_s = in.t_ref_s.front();
  ctx.t_window_s = in.t_ref_s[in.t_ref_s.size() - opt.bac_window];
  ctx.t_open_s = in.t_open_s;
  ctx.hold = opt.hold;
  ctx.bac = opt.bac;
  const double s_ref = kDefaultRefSigmaDeg * M_PI / 180.0;
  const std::vector<Mat3> cov = in.cov_ref.size() == in.t_ref_s.size()
                                    ? in.cov_ref
                                    : std::vector<Mat3>(in.t_ref_s.size(), Mat3::Identity() * s_ref * s_ref);
  LinearFusion identity;
  identity.M = Mat3::Identity();
  for (const auto& e : streaming) {
    set->registered.insert(e.name);
    try {
      MultiImuSeries rates = StreamOpenLoopRates(e, ctx, in.imu, k_first, k_last, in.t_ref_s, in.R_w_m_ref, cov);
      if (rates.NumSamples() == 0) continue;  // not applicable to this rig
      set->series.push_back(std::move(rates));
      identity.name = e.name;
      set->methods.push_back({identity, &set->series.back()});
    } catch (const std::exception& x) {
      out->failed_methods[e.name] = x.what();
    }
  }
}

// Integrates every method over the open loop and scores it against the horizons' references; a
// method whose error is not finite fails, and failed methods leave the scores.
void ScoreMethods(const StageCInput& in, const StageCOptions& opt, const MethodSet& set, const std::vector<Mat3>& ref,
                  StageCResult* out) {
  const std::vector<double>& t_q = out->t_scored_s;
  for (const auto& [f, series] : set.methods) {
    const auto R = IntegrateToTimes(f, in.R_w_m_open0, in.t_open_s, *series, t_q, opt.hold);
    auto& ang = out->angle_rad[f.name];
    auto& err = out->error_m[f.name];
    for (size_t q = 0; q < R.size(); ++q) {
      err.push_back(Log(ref[q].transpose() * R[q]));
      ang.push_back(err.back().norm());
      if (!std::isfinite(ang.back()) && !out->failed_methods.count(f.name))
        out->failed_methods[f.name] = (set.registered.count(f.name) ? "estimator '" : "method '") + f.name +
                                      "': its orientation error is not finite at h = " + Fmt(opt.horizons_s[q]) + " s";
    }
  }
  for (const auto& [name, reason] : out->failed_methods) {
    out->angle_rad.erase(name);
    out->error_m.erase(name);
  }
}

}  // namespace

StageCResult RunStageC(const StageCInput& in, const StageCOptions& opt) {
  CheckInput(in, opt);
  if (in.t_open_s < in.imu.t_s.front() || in.t_open_s > in.imu.t_s.back())
    throw std::invalid_argument("stage C: the open loop starts outside the IMU data");
  StageCResult out;
  out.horizons_s = opt.horizons_s;
  out.bac2_imus = opt.bac2_imus;
  const int n = static_cast<int>(in.calibs.size());
  const std::vector<Mat3> ref = HorizonReferences(in, opt, &out.t_scored_s);
  const std::vector<double>& t_q = out.t_scored_s;
  // Every sample an open loop, the replay criterion or the oracle integrates: from BAC's window
  // (or the open loop's start) to the sample after the last scored time.
  // The streaming estimators are given the aided part from its first reference on.
  const double t_first =
      std::min(in.t_ref_s.front(), n >= 2 ? in.t_ref_s[in.t_ref_s.size() - opt.bac_window] : in.t_open_s);
  const double t_last = t_q.empty() ? in.t_open_s : *std::max_element(t_q.begin(), t_q.end());
  const int k_first = SampleAtOrBefore(in.imu.t_s, std::min(t_first, in.t_open_s));
  const int k_last = std::min(SampleAtOrBefore(in.imu.t_s, t_last) + 1, in.imu.NumSamples() - 1);
  CheckIntegratedRates(in.imu, k_first, k_last, opt.max_abs_rate_rad_s);

  // One IMU: BAC (and its oracle) does not apply; AVE and the single IMU remain.
  const Eigen::MatrixXd mse = n >= 2 ? CriterionMse(in, opt) : Eigen::MatrixXd();
  MethodSet set;
  AddBuiltInMethods(in, opt, mse, &out, &set);
  fusion::WindowEvidence evidence{in.calibs, in.biases, mse, {}, opt.bac_window, out.bac, in.densities};
  if (in.cov_ref.size() == in.t_ref_s.size())
    evidence.noise_se = fusion::WindowMseNoiseSe({in.cov_ref.end() - opt.bac_window, in.cov_ref.end()}, in.calibs);
  AddRegisteredMethods(in, evidence, &out, &set);
  AddStreamingMethods(in, opt, evidence, k_first, k_last, &out, &set);
  ScoreMethods(in, opt, set, ref, &out);
  return out;
}

int NearestScoreFrame(const std::vector<double>& t_frames_s, double period_s, double t_s, double t_min_s,
                      double t_max_s) {
  const auto first = std::lower_bound(t_frames_s.begin(), t_frames_s.end(), t_min_s - 1e-9);
  const auto last = std::upper_bound(first, t_frames_s.end(), t_max_s + 1e-9);
  const auto after = std::lower_bound(first, last, t_s);
  int best = -1;
  double best_dt = period_s + 1e-9;  // a dropped frame: its neighbour, up to one period away
  // The frame before t_s first, so that a tie (t_s halfway between frames) takes the earlier one.
  if (after != first) {
    const int j = static_cast<int>(after - t_frames_s.begin()) - 1;
    if (t_s - t_frames_s[j] <= best_dt) {
      best = j;
      best_dt = t_s - t_frames_s[j] - 1e-9;
    }
  }
  if (after != last && *after - t_s < best_dt) best = static_cast<int>(after - t_frames_s.begin());
  return best;
}

Mat3 InterpolateRotation(const std::vector<double>& t_samples_s, const std::vector<Mat3>& R, double t_s) {
  if (t_samples_s.size() != R.size() || t_samples_s.size() < 2 || t_s < t_samples_s.front() - 1e-12 ||
      t_s > t_samples_s.back() + 1e-12) {
    std::ostringstream os;
    os.precision(12);
    os << "InterpolateRotation: time " << t_s << " s is outside the samples";
    throw std::invalid_argument(os.str());
  }
  const int k = std::min(SampleAtOrBefore(t_samples_s, t_s), static_cast<int>(t_samples_s.size()) - 2);
  const double a = std::clamp((t_s - t_samples_s[k]) / (t_samples_s[k + 1] - t_samples_s[k]), 0.0, 1.0);
  return R[k] * Exp(a * Log(R[k].transpose() * R[k + 1]));
}

const char* ToString(BacCriterion criterion) {
  switch (criterion) {
    case BacCriterion::kStageB:
      return "stage_b";
    case BacCriterion::kReplay:
      return "replay";
  }
  return "?";
}

std::vector<int> ParseBac2Imus(const std::string& spec) {
  // The comma-separated fields, spaces trimmed, empty ones kept ("1," has two fields).
  std::vector<std::string> fields;
  for (size_t start = 0;;) {
    const size_t comma = spec.find(',', start);
    const std::string f = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const size_t b = f.find_first_not_of(" \t");
    fields.push_back(b == std::string::npos ? "" : f.substr(b, f.find_last_not_of(" \t") - b + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (fields.size() == 1 && fields[0].empty()) return {};
  if (fields.size() != 2)
    throw std::invalid_argument("BAC-2 takes exactly two IMUs \"i,j\" (or \"\" for none), got '" + spec + "'");
  std::vector<int> out;
  for (const std::string& f : fields) {
    bool digits = !f.empty() && f.size() <= 4;
    for (char c : f) digits = digits && c >= '0' && c <= '9';
    if (!digits) throw std::invalid_argument("'" + f + "' in '" + spec + "' is not an IMU number (0-based, imu0 = 0)");
    out.push_back(std::stoi(f));
  }
  if (out[0] == out[1])
    throw std::invalid_argument("the two IMUs of BAC-2 must differ, got '" + spec + "' (BAC-2 of one IMU is that IMU)");
  return out;
}

std::string Bac2ImusToString(const std::vector<int>& imus) {
  std::string s;
  for (int i : imus) s += (s.empty() ? "" : ",") + std::to_string(i);
  return s;
}

std::string BacWindowProblem(int p, int aided_references) {
  if (p >= 1 && p <= aided_references) return "";
  return "BAC window p = " + std::to_string(p) + " must be in [1, " + std::to_string(aided_references) +
         "], the aided reference frames (floor(aided_s x camera.rate_hz) in a scenario)";
}

int GuaranteedAidedReferences(double aided_s, double rate_hz) {
  const double frames = std::floor(aided_s * rate_hz);
  return frames >= 0.0 && frames < 1e9 ? static_cast<int>(frames) : 0;
}

const std::vector<double>& StandardHorizons() {
  static const std::vector<double> h = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};
  return h;
}

std::vector<double> HorizonGrid(double length_s, double step_s, const std::vector<double>& extra_s) {
  if (!(length_s > 0.0) || !(step_s > 0.0)) throw std::invalid_argument("HorizonGrid: length and step must be > 0");
  std::vector<double> h;
  const int n = static_cast<int>(std::floor(length_s / step_s + 1e-9));
  for (int i = 0; i <= n; ++i) h.push_back(i * step_s);
  for (double e : extra_s)
    if (e >= 0.0 && e <= length_s + 1e-12) h.push_back(e);
  std::sort(h.begin(), h.end());
  h.erase(std::unique(h.begin(), h.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), h.end());
  return h;
}

}  // namespace bacsim::fusion
