// The experiment protocol of the paper's section VI, as a scenario section.
#pragma once

#include <string>

namespace bacsim::experiments {

struct Protocol {
  int tracks = 44;                    // Monte Carlo tracks
  double aided_s = 10.0;              // [s] camera-aided part of a track (stage B)
  double open_loop_s = 5.0;           // [s] open-loop part (stage C)
  double calibration_s = 60.0;        // [s] stage-A calibration track, once per rig
  int bac_window = 30;                // BAC window p, in aided reference samples (eq. 18)
  double max_condition = 5.0;         // [-] BAC condition-number limit
  std::string criterion = "stage_b";  // "stage_b" (paper) | "replay" (each IMU open loop over window)
  std::string score_against = "truth";// "truth" | "camera"
  std::string bac2_imus = "1,2";      // the two IMUs of BAC-2 (0-based), "" = none
  std::string stage_a = "estimate";   // "estimate" (Ceres stage A) | "truth" (true C, R_m_i)
  // How a gyro sample stands for the rate until the next one, in every integration (stages A-C):
  // "linear" (instantaneous samples, as MEMS gyros and MuJoCo give them) or "zero_order" (the
  // paper's Assumption 1; on instantaneous samples it lags by half a sample).
  std::string rate_hold = "linear";
};

}  // namespace bacsim::experiments
