// Stage A's calibration file written atomically: calib.yaml (fusion/calibration_io.h) and its
// bias CSV <stem>-bias.csv beside it, each through WriteAtomically, the CSV first so that a
// calib.yaml on disk always has its bias file.
#pragma once

#include <string>

#include "bacsim/fusion/calibration.h"

namespace bacsim::data {

// Throws std::runtime_error naming the file that cannot be written.
void WriteCalibrationFiles(const fusion::StageAResult& result, const std::string& yaml_path);

}  // namespace bacsim::data
