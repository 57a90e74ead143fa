#include "bacsim/results/method_failures.h"

#include <filesystem>
#include <set>

#include "bacsim/core/csv.h"
#include "bacsim/core/text_io.h"

namespace bacsim::results {
using core::Fnv1a64;
using core::WriteAtomically;
namespace fs = std::filesystem;

void WriteMethodFailures(const std::string& dir, const std::map<std::string, std::string>& failed) {
  if (failed.empty()) return;
  std::string text = "method,reason\n";
  for (const auto& [method, reason] : failed) {
    std::string r = reason;
    for (char& c : r)
      if (c == '\n' || c == '\r' || c == ',') c = ';';
    text += method + "," + r + "\n";
  }
  WriteAtomically((fs::path(dir) / "method_failures.csv").string(), text, core::Parent::kCreate);
}

std::map<std::string, std::string> DropFailedMethods(const std::vector<std::string>& track_dirs,
                                                     std::vector<TrackScores>* tracks) {
  struct Failure {
    int count = 0;
    std::string first;
  };
  std::map<std::string, Failure> failed;
  for (const auto& dir : track_dirs) {
    const fs::path file = fs::path(dir) / "method_failures.csv";
    if (!fs::exists(file)) continue;
    core::CsvOptions opt;
    opt.header = core::CsvHeader::kRequired;
    opt.expected_header = "method,reason";
    for (const core::CsvRow& row : core::ReadCsv(file.string(), opt).rows) {
      Failure& f = failed[row.cells[0]];
      if (f.count++ == 0) f.first = fs::path(dir).filename().string() + ": " + row.cells[1];
    }
  }
  // A method present on some included tracks but not on all cannot be summarised either.
  std::map<std::string, int> present;
  int included = 0;
  for (const auto& t : *tracks) {
    if (t.excluded) continue;
    ++included;
    for (const auto& [m, v] : t.angle_rad) ++present[m];
  }
  for (const auto& [m, k] : present)
    if (k < included && !failed.count(m)) failed[m] = {included - k, "missing on some tracks"};
  std::map<std::string, std::string> out;
  for (const auto& [m, f] : failed) {
    for (auto& t : *tracks) t.angle_rad.erase(m);
    out[m] = "failed on " + std::to_string(f.count) + " of " + std::to_string(track_dirs.size()) +
             " tracks (first: " + f.first + "); left out of the summary";
  }
  return out;
}

}  // namespace bacsim::results
