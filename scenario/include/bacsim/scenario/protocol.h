// The experiment protocol of the paper's section VI, as a scenario section. The choices are parsed
// once, by the scenario reader (scenario.h); the YAML names are those ToString gives.
#pragma once

#include <array>
#include <vector>

#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/track_fusion.h"

namespace bacsim::scenario {

// Where stage A's calibration comes from.
enum class StageA {
  kEstimate,  // "estimate": Ceres stage A on the rendered calibration track
  kTruth,     // "truth": the true C and R_m_i of the scenario
};
inline constexpr std::array<StageA, 2> kStageAs = {StageA::kEstimate, StageA::kTruth};
inline const char* ToString(StageA stage_a) { return stage_a == StageA::kTruth ? "truth" : "estimate"; }

struct Protocol {
  int tracks = 44;                                 // Monte Carlo tracks
  double aided_s = fusion::kDefaultAidedS;         // [s] camera-aided part of a track (stage B)
  double open_loop_s = fusion::kDefaultOpenLoopS;  // [s] open-loop part (stage C)
  double calibration_s = 60.0;                     // [s] stage-A calibration track, once per rig
  int bac_window = fusion::kDefaultBacWindow;      // BAC window p, in aided reference samples (eq. 18)
  double max_condition = 5.0;                      // [-] BAC condition-number limit
  // stage_b (the paper) | replay (each IMU open loop over the window)
  fusion::BacCriterion criterion = fusion::BacCriterion::kStageB;
  fusion::ScoreAgainst score_against = fusion::ScoreAgainst::kTruth;  // truth | camera
  std::vector<int> bac2_imus = {1, 2};  // the two IMUs of BAC-2 (0-based); in the file "1,2", "" = none
  StageA stage_a = StageA::kEstimate;   // estimate | truth
  // How a gyro sample stands for the rate until the next one, in every integration (stages A-C):
  // linear (instantaneous samples, as MEMS gyros and MuJoCo give them) or zero_order (the
  // paper's Assumption 1; on instantaneous samples it lags by half a sample).
  fusion::RateHold rate_hold = fusion::kDefaultRateHold;
  // How stage B weighs the camera's frames: fixed (every frame fusion::kDefaultRefSigmaDeg, the
  // paper), stated (each frame's board-pose covariance) or rescaled (that times stage B's chi2/dof).
  fusion::ReferenceWeighting reference_weighting = fusion::kDefaultReferenceWeighting;
};

}  // namespace bacsim::scenario
