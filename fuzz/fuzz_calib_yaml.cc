// libFuzzer target: the calib.yaml reader (CalibrationFromYaml) on arbitrary text; a bad file
// must end in std::runtime_error or std::invalid_argument naming it.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "bacsim/data/calibration_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    bacsim::data::CalibrationFromYaml(text, "fuzz.yaml");
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
