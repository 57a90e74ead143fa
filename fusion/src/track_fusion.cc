#include "bacsim/fusion/track_fusion.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Mat3;

const char* ToString(ScoreAgainst score_against) {
  switch (score_against) {
    case ScoreAgainst::kTruth:
      return "truth";
    case ScoreAgainst::kCamera:
      return "camera";
  }
  return "?";
}

const char* ToString(ReferenceWeighting weighting) {
  switch (weighting) {
    case ReferenceWeighting::kFixed:
      return "fixed";
    case ReferenceWeighting::kStated:
      return "stated";
    case ReferenceWeighting::kRescaled:
      return "rescaled";
  }
  return "?";
}

namespace {

// The samples of imu up to aided_end_s: stage B's part of the track.
MultiImuSeries AidedPart(const MultiImuSeries& imu, double aided_end_s) {
  MultiImuSeries aided;
  int k_end = 0;
  while (k_end < imu.NumSamples() && imu.t_s[k_end] <= aided_end_s + 1e-12) ++k_end;
  aided.t_s.assign(imu.t_s.begin(), imu.t_s.begin() + k_end);
  aided.w = imu.w.leftCols(k_end);
  return aided;
}

// The references as stage B (and stage C's weighted MSE) weigh them: with the fixed covariance
// under kFixed, else as stated.
std::vector<OrientationReference> WeightedReferences(const std::vector<OrientationReference>& refs,
                                                     const ReferenceWeightingOptions& o) {
  std::vector<OrientationReference> weighted = refs;
  if (o.weighting == ReferenceWeighting::kFixed) {
    const double s = o.fixed_sigma_rad;
    if (!(s > 0.0) || !std::isfinite(s)) {
      std::ostringstream os;
      os << "reference weighting fixed: the fixed sigma must be > 0 rad, got " << s;
      throw std::invalid_argument(os.str());
    }
    for (auto& ref : weighted) ref.cov = Mat3::Identity() * s * s;
  }
  return weighted;
}

// Stage C's input: stage B's biases and references (with the covariance of each reference used,
// from weighted), the whole track, its truth, and the open loop's start and scoring frames.
StageCInput StageCInputOf(const MultiImuSeries& imu, const std::vector<Mat3>& R_w_m_true,
                          const std::vector<GyroCalibration>& calibs, const std::vector<ImuNoiseDensities>& densities,
                          const StageBResult& stage_b, const std::vector<OrientationReference>& weighted,
                          const std::vector<OrientationReference>& score_frames, double frame_period_s) {
  StageCInput in;
  in.calibs = calibs;
  in.biases = stage_b.FinalBiases();
  in.t_ref_s = stage_b.t_ref_s;
  in.R_w_m_ref = stage_b.R_w_m_ref;
  in.R_w_m_est = stage_b.EstimatedOrientations();
  for (size_t j = 0, q = 0; q < in.t_ref_s.size(); ++q) {  // the covariance of each reference used
    while (j < weighted.size() && weighted[j].t_s < in.t_ref_s[q] - 1e-12) ++j;
    if (j < weighted.size() && std::abs(weighted[j].t_s - in.t_ref_s[q]) <= 1e-12)
      in.cov_ref.push_back(weighted[j].cov);
  }
  if (in.cov_ref.size() != in.t_ref_s.size()) in.cov_ref.clear();
  in.densities = densities;
  in.imu = imu;
  in.R_w_m_true = R_w_m_true;
  in.t_open_s = stage_b.t_ref_s.back();
  if (score_frames.empty()) {
    in.R_w_m_open0 = InterpolateRotation(imu.t_s, R_w_m_true, in.t_open_s);
  } else {
    in.R_w_m_open0 = stage_b.R_w_m_ref.back();
    in.score_period_s = frame_period_s;
    for (const auto& f : score_frames)
      if (f.t_s >= in.t_open_s - 1e-9) {
        in.t_score_s.push_back(f.t_s);
        in.R_w_m_score.push_back(f.R_w_m);
      }
  }
  return in;
}

}  // namespace

TrackFusionResult FuseTrack(const MultiImuSeries& imu, const std::vector<Mat3>& R_w_m_true,
                            const std::vector<OrientationReference>& refs, const std::vector<GyroCalibration>& calibs,
                            const std::vector<ImuNoiseDensities>& densities, const TrackFusionOptions& options,
                            const std::vector<OrientationReference>& score_frames) {
  const int n = imu.NumImus();
  if (static_cast<int>(calibs.size()) != n) {
    std::ostringstream os;
    os << "the calibration has " << calibs.size() << " IMUs but the track " << n;
    throw std::invalid_argument(os.str());
  }
  const MultiImuSeries aided = AidedPart(imu, options.aided_end_s);

  TrackFusionResult r;
  StageBOptions b_opt;
  b_opt.solve.num_threads = 1;  // tracks run in parallel already
  b_opt.solve.rate_hold = options.stage_c.hold;
  b_opt.solve.max_abs_rate_rad_s = options.stage_c.max_abs_rate_rad_s;  // one limit for stages B and C
  std::vector<OrientationReference> weighted = WeightedReferences(refs, options.reference);
  {
    StageTimer timer(&r.stage_b_time);
    r.stage_b = TrackStageB(aided, weighted, calibs, densities, b_opt);
    if (options.reference.weighting == ReferenceWeighting::kRescaled) {
      // The usual rescaling of a least-squares covariance by its observed residual variance, once:
      // the stated covariance times the first solve's chi2/dof, then stage B again from scratch.
      const double scale = r.stage_b.MedianChi2PerDof();
      if (scale > 0.0 && std::isfinite(scale)) {
        for (auto& ref : weighted) ref.cov *= scale;
        r.stage_b = TrackStageB(aided, weighted, calibs, densities, b_opt);
        r.reference_scale = scale;
      }
    }
  }
  r.stage_b_chi2_dof = r.stage_b.MedianChi2PerDof();

  {
    StageTimer timer(&r.stage_c_time);
    const StageCInput in =
        StageCInputOf(imu, R_w_m_true, calibs, densities, r.stage_b, weighted, score_frames, options.frame_period_s);
    const double length = std::min(options.open_loop_s, imu.t_s.back() - in.t_open_s);
    if (!(length >= options.horizon_step_s)) {
      std::ostringstream os;
      os << "the track ends less than " << options.horizon_step_s << " s after its aided part";
      throw std::invalid_argument(os.str());
    }
    StageCOptions c_opt = options.stage_c;
    c_opt.horizons_s = HorizonGrid(length, options.horizon_step_s, StandardHorizons());
    r.stage_c = RunStageC(in, c_opt);
    r.t_open_s = in.t_open_s;
  }
  return r;
}

}  // namespace bacsim::fusion
