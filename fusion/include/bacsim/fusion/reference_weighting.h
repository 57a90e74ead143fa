// How stage B weighs the camera's reference frames (eq. 14, first term). The choice is the
// protocol's (scenario key protocol.reference_weighting, `fuse`/`evaluate --reference-weighting`);
// its default is kDefaultReferenceWeighting (protocol_defaults.h).
#pragma once

#include <array>

namespace bacsim::fusion {

enum class ReferenceWeighting {
  kFixed,     // "fixed": every frame sigma^2 I with one fixed per-axis sigma (the paper: 0.05 deg)
  kStated,    // "stated": each frame by the covariance it carries (the board pose's, attitude0's)
  kRescaled,  // "rescaled": the stated covariance times stage B's own chi2/dof (the median over the
              // IMUs of a first solve with the stated one), then stage B solved again
};
inline constexpr std::array<ReferenceWeighting, 3> kReferenceWeightings = {
    ReferenceWeighting::kFixed, ReferenceWeighting::kStated, ReferenceWeighting::kRescaled};
// The name scenario files, the command line and the outputs use: "fixed", "stated", "rescaled".
const char* ToString(ReferenceWeighting weighting);

}  // namespace bacsim::fusion
