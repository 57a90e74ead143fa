// libFuzzer target: the shared text-file reading (data::ReadTextFile) and the CSV readers of the
// result files (tracks.csv, axis_choice.csv, exclusions.csv) on arbitrary bytes written to a
// file. Bad input must end in std::runtime_error or std::invalid_argument naming the file.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "bacsim/core/text_io.h"
#include "bacsim/results/results.h"

namespace {
const std::string& Path() {
  static const std::string p = "/tmp/bacsim_fuzz_text_" + std::to_string(::getpid()) + ".csv";
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    FILE* f = std::fopen(Path().c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  namespace brs = bacsim::results;
  try {
    const std::string text = bacsim::core::ReadTextFile(Path(), 1 << 20);
    if (text.size() != size) __builtin_trap();  // the read must give back exactly what was written
  } catch (const std::runtime_error&) {
  }
  try {
    std::vector<brs::TrackScores> tracks = brs::ReadTracksCsv(Path());
    brs::ReadAxisChoiceCsv(Path(), &tracks);
    brs::ReadExclusionsCsv(Path(), &tracks);
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  try {
    std::vector<brs::TrackScores> tracks;
    brs::ReadAxisChoiceCsv(Path(), &tracks);
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  try {
    std::vector<brs::TrackScores> tracks;
    brs::ReadExclusionsCsv(Path(), &tracks);
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
