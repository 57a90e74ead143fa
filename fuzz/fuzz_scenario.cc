// libFuzzer target: the scenario parser on arbitrary text. A bad scenario must end in
// std::invalid_argument or std::runtime_error (with file:line:key); anything else (a crash, a
// sanitizer finding, another exception type, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "bacsim/scenario/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // base: paths resolve under a folder that does not exist, so no file outside is read.
    bacsim::scenario::ParseScenario(text, "fuzz.yaml", "/nonexistent-bacsim-fuzz");
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
  return 0;
}
