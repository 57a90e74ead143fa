// `bacsim fuse --online` (online_fuse.h): a streaming estimator over one stream, row by row.
#include "bacsim/pipeline/online_fuse.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>

#include "bacsim/data/references.h"
#include "bacsim/core/text_io.h"
#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/core/number_text.h"

namespace bacsim::pipeline {

namespace {

using core::ExactNumber;
using core::Mat3;
using core::Vec3;

constexpr double kStampTol = 1e-9;  // [s] a reference within this of aided_end is still given

Eigen::Quaterniond Quat(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

// IntegrateToTimes' step over [t_a, t_b] of one interval of the fused-rate series whose rates at
// its ends are w_a (at t_a) and w_b (at t_b): the midpoint of the linear segment, or w_a held.
Mat3 Step(const Mat3& R, double t_a, const Vec3& w_a, double t_b, const Vec3& w_b, fusion::RateHold hold) {
  if (!(t_b > t_a)) return R;
  if (hold == fusion::RateHold::kZeroOrder) return fusion::IntegrateStep(R, w_a, t_b - t_a);
  const double u = (0.5 * (t_a + t_b) - t_a) / (t_b - t_a);
  return fusion::IntegrateStep(R, (1.0 - u) * w_a + u * w_b, t_b - t_a);
}

bool IsBatchName(const std::string& name) {
  if (name == "bac" || name == "bac2" || name == "ave" || name == "oracle") return true;
  if (name.size() > 3 && name.compare(0, 3, "imu") == 0 && name.find_first_not_of("0123456789", 3) == std::string::npos)
    return true;
  for (const auto& e : fusion::RegisteredEstimators())
    if (e.name == name) return true;
  return false;
}

}  // namespace

const char* ToString(OnlinePhase phase) {
  switch (phase) {
    case OnlinePhase::kUnreferenced:
      return "unreferenced";
    case OnlinePhase::kAided:
      return "aided";
    case OnlinePhase::kOpenLoop:
      return "open_loop";
  }
  return "?";
}

std::string StreamingEstimatorNames() {
  std::string out;
  for (const auto& e : fusion::RegisteredStreamingEstimators()) out += (out.empty() ? "" : ", ") + e.name;
  return out;
}

fusion::RegisteredStreamingEstimator FindStreamingEstimator(const std::string& name) {
  for (const auto& e : fusion::RegisteredStreamingEstimators())
    if (e.name == name) return e;
  const std::string base =
      "must be one of " + StreamingEstimatorNames() + " (the streaming estimators), got '" + name + "'";
  if (IsBatchName(name))
    throw std::invalid_argument(base +
                                ": an affine method, fixed at the end of the aided part (a batch result, "
                                "scored by fuse without --online), is not a streaming estimator");
  throw std::invalid_argument(base);
}

OnlineStream StreamOfDataset(const data::Dataset& dataset, double ref_sigma_deg) {
  OnlineStream s;
  s.imu = dataset.track.w_meas;
  data::ReferenceOptions ref_opt;
  ref_opt.time_offset_s = dataset.camera.time_offset_s;
  s.refs = data::TrackReferences(dataset.track, data::FrameCovariances(dataset, ref_sigma_deg * M_PI / 180.0), ref_opt);
  s.truth = dataset.track.R_w_m;
  s.truth_name = "simulator truth";
  s.epoch_ns = dataset.epoch_ns;
  return s;
}

OnlineStream StreamOfRecording(const SyncedRecording& synced, int64_t epoch_ns) {
  OnlineStream s;
  s.imu = synced.track.w_meas;
  s.refs = synced.refs;
  if (synced.has_truth) {
    s.truth = synced.track.R_w_m;
    s.truth_name = "ground truth";
  }
  s.epoch_ns = epoch_ns;
  return s;
}

fusion::StreamContext OnlineContext(const fusion::StageAResult& calib, const OnlineStream& stream,
                                    const OnlineOptions& options) {
  fusion::StreamContext c;
  c.evidence.calibs = calib.calibs;
  c.evidence.biases = calib.FinalBiases();
  if (c.evidence.biases.size() != calib.calibs.size()) c.evidence.biases.assign(calib.calibs.size(), Vec3::Zero());
  c.evidence.bac_window = options.bac_window;
  for (const auto& imu : calib.imus) c.evidence.densities.push_back(imu.noise);
  if (c.evidence.densities.size() != calib.calibs.size())
    c.evidence.densities.assign(calib.calibs.size(), fusion::ImuNoiseDensities{});
  // Times known before the stream starts, none from its references: the stream's start (bac_online
  // then takes every reference) and the end of the aided part.
  const double t0 = stream.imu.t_s.empty() ? 0.0 : stream.imu.t_s.front();
  c.t_first_ref_s = t0;
  c.t_window_s = t0;
  c.t_open_s = t0 + options.aided_s;
  c.hold = options.hold;
  c.bac = options.bac;
  return c;
}

OnlineResult StreamFuse(const fusion::RegisteredStreamingEstimator& estimator, const fusion::StreamContext& context,
                        const OnlineStream& stream, const OnlineOptions& options) {
  const int K = stream.imu.NumSamples();
  const int n = stream.imu.NumImus();
  if (K < 2) throw std::invalid_argument("fuse --online: the stream has fewer than 2 IMU samples");
  if (static_cast<int>(context.evidence.calibs.size()) != n)
    throw std::invalid_argument("fuse --online: the calibration has " + std::to_string(context.evidence.calibs.size()) +
                                " IMUs, the data " + std::to_string(n));
  const bool has_truth = static_cast<int>(stream.truth.size()) == K;
  OnlineResult out;
  out.method = estimator.name;
  out.has_truth = has_truth;
  out.t_aided_end_s = stream.imu.t_s.front() + options.aided_s;
  out.rows.resize(static_cast<size_t>(K));
  const std::string who = "estimator '" + estimator.name + "': ";
  const auto start = std::chrono::steady_clock::now();
  try {
    const std::unique_ptr<fusion::StreamingEstimator> e = estimator.make(context);
    if (!e) throw std::invalid_argument("does not apply to this rig of " + std::to_string(n) + " IMUs");
    // References before the first IMU sample are not in the IMU stream and are not given.
    size_t j = 0;
    while (j < stream.refs.size() && stream.refs[j].t_s < stream.imu.t_s.front()) ++j;
    bool referenced = false;
    Mat3 R = Mat3::Identity();
    Vec3 w_prev = Vec3::Zero();
    double t_prev = 0.0;
    for (int k = 0; k < K; ++k) {
      const double t_k = stream.imu.t_s[k];
      e->AddImu(t_k, stream.imu.w.col(k));
      bool anchored = false;
      double t_a = t_prev;
      Mat3 R_a = R;
      for (; j < stream.refs.size() && stream.refs[j].t_s <= t_k && stream.refs[j].t_s <= out.t_aided_end_s + kStampTol;
           ++j) {
        const auto& ref = stream.refs[j];
        e->AddReference(ref.t_s, ref.R_w_m, ref.cov);
        anchored = true;
        t_a = ref.t_s;
        R_a = ref.R_w_m;
        ++out.references_given;
        out.t_last_ref_s = ref.t_s;
      }
      Vec3 w_a = w_prev;
      if (anchored) {
        w_a = e->Rate(t_a);  // the rate the integration leaves the reference with
        referenced = true;
      }
      const Vec3 w_k = e->Rate(t_k);
      if (!w_k.allFinite() || !w_a.allFinite())
        throw std::runtime_error("its rate is not finite at t = " + ExactNumber(t_k) + " s");
      if (k == 0 && !anchored)
        R = Mat3::Identity();
      else
        R = Step(R_a, t_a, w_a, t_k, w_k, options.hold);
      OnlineRow& row = out.rows[static_cast<size_t>(k)];
      row.t_s = t_k;
      row.R_w_m = R;
      row.w_m = w_k;
      row.phase = !referenced                            ? OnlinePhase::kUnreferenced
                  : t_k <= out.t_aided_end_s + kStampTol ? OnlinePhase::kAided
                                                         : OnlinePhase::kOpenLoop;
      w_prev = w_k;
      t_prev = t_k;
    }
  } catch (const std::exception& x) {
    throw std::runtime_error(who + x.what());
  }
  out.stream_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (has_truth)
    for (int k = 0; k < K; ++k) {
      OnlineRow& row = out.rows[static_cast<size_t>(k)];
      row.error_rad = core::Log(stream.truth[static_cast<size_t>(k)].transpose() * row.R_w_m).norm();
    }
  return out;
}

std::string OnlineCsv(const OnlineResult& r) {
  std::string text = "time_s,phase,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s";
  text += r.has_truth ? ",error_rad\n" : "\n";
  for (const OnlineRow& row : r.rows) {
    const Eigen::Quaterniond q = Quat(row.R_w_m);
    text += ExactNumber(row.t_s) + "," + ToString(row.phase) + "," + ExactNumber(q.w()) + "," + ExactNumber(q.x()) +
            "," + ExactNumber(q.y()) + "," + ExactNumber(q.z()) + "," + ExactNumber(row.w_m.x()) + "," +
            ExactNumber(row.w_m.y()) + "," + ExactNumber(row.w_m.z());
    text += r.has_truth ? "," + ExactNumber(row.error_rad) + "\n" : "\n";
  }
  return text;
}

std::string OnlineTum(const OnlineResult& r, int64_t epoch_ns) {
  std::string text = "# t x y z qx qy qz qw: fused orientation of {M} in {W} by " + r.method +
                     " (bacsim fuse --online), imu0 clock; position not estimated (0)\n";
  for (const OnlineRow& row : r.rows) {
    if (row.phase == OnlinePhase::kUnreferenced) continue;
    const int64_t t_ns = epoch_ns + static_cast<int64_t>(std::llround(row.t_s * 1e9));
    const int64_t sec = t_ns / 1000000000LL, frac = t_ns % 1000000000LL;
    std::string f = std::to_string(frac < 0 ? frac + 1000000000LL : frac);
    f = std::string(9 - f.size(), '0') + f;
    const Eigen::Quaterniond q = Quat(row.R_w_m);
    text += std::to_string(frac < 0 ? sec - 1 : sec) + "." + f + " 0 0 0 " + ExactNumber(q.x()) + " " +
            ExactNumber(q.y()) + " " + ExactNumber(q.z()) + " " + ExactNumber(q.w()) + "\n";
  }
  return text;
}

void WriteOnlineResult(const std::string& out_dir, const OnlineResult& result, int64_t epoch_ns) {
  const std::string csv = OnlineCsv(result), tum = OnlineTum(result, epoch_ns);
  core::MakeOutputFolder(out_dir);
  core::WriteAtomically(out_dir + "/fused_online.csv", csv);
  core::WriteAtomically(out_dir + "/fused_online.tum", tum);
}

}  // namespace bacsim::pipeline
