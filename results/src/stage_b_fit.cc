// Stage B's chi2/dof over a run's tracks (results.h: StageBFit), for the summary and the report.
#include <algorithm>
#include <cmath>
#include <string>

#include "bacsim/core/number_text.h"
#include "bacsim/results/results.h"

namespace bacsim::results {

std::string StageBFit::Text() const {
  if (tracks == 0) return "";
  const auto f = [](double v) { return core::ReadableNumber(v, 3); };
  return "median " + f(median) + " (IQR " + f(q25) + "-" + f(q75) + ") over " + std::to_string(tracks) +
         (tracks == 1 ? " track" : " tracks");
}

StageBFit StageBFitOf(const std::vector<TrackScores>& tracks, const std::string& weighting) {
  StageBFit fit;
  std::vector<double> v;
  for (const auto& t : tracks)
    if (!t.excluded && std::isfinite(t.stage_b_chi2_dof)) v.push_back(t.stage_b_chi2_dof);
  if (v.empty()) return fit;
  std::sort(v.begin(), v.end());
  // Linear interpolation between order statistics (type 7).
  const auto q = [&](double p) {
    const double x = p * static_cast<double>(v.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(x));
    const size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (x - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  fit.tracks = static_cast<int>(v.size());
  fit.median = q(0.5);
  fit.q25 = q(0.25);
  fit.q75 = q(0.75);
  if (fit.median < kStageBChi2Low && weighting == "fixed") {
    // The fixed sigma is a choice, not a claim about the frames: the paper's 0.05 deg lies above
    // the rendered board's error by design (docs/reference-weighting.md).
    fit.note = "below " + core::ReadableNumber(kStageBChi2Low, 3) +
               ": the fixed sigma is larger than the references' error, as the fixed weighting chooses";
  } else if (fit.median < kStageBChi2Low || fit.median > kStageBChi2High) {
    const bool high = fit.median > kStageBChi2High;
    fit.warning = "stage B's chi2/dof has " + fit.Text() + ", outside [" + core::ReadableNumber(kStageBChi2Low, 3) +
                  ", " + core::ReadableNumber(kStageBChi2High, 3) + "] with reference weighting '" + weighting + "': " +
                  (high ? "the residuals are larger than the references' covariance and the gyro densities say "
                          "(references noisier than weighted, or gyro errors the model cannot represent, which "
                          "stage B's biases then absorb)"
                        : "the residuals are smaller than the references' covariance and the gyro densities say "
                          "(references weighted as noisier than they are)") +
                  "; see protocol.reference_weighting";
  }
  return fit;
}

}  // namespace bacsim::results
