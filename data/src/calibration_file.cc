#include "bacsim/data/calibration_file.h"

#include <filesystem>

#include "bacsim/data/text_io.h"
#include "bacsim/fusion/calibration_io.h"

namespace bacsim::data {

void WriteCalibrationFiles(const fusion::StageAResult& result, const std::string& yaml_path) {
  const std::filesystem::path yaml(yaml_path);
  const std::string bias_file = yaml.stem().string() + "-bias.csv";  // the name ReadCalibrationYaml expects
  WriteAtomically((yaml.parent_path() / bias_file).string(), fusion::BiasCsv(result));
  WriteAtomically(yaml_path, fusion::CalibrationToYaml(result, bias_file));
}

}  // namespace bacsim::data
