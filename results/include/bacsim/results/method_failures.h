// Registered estimators (hybrids, plug-ins) that fail on some tracks: each track folder lists its
// failures in method_failures.csv (method,reason); before the summary, a method that failed on any
// included track is left out of every track, so the run goes on without it and says so.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "bacsim/results/results.h"

namespace bacsim::results {

// Writes DIR/method_failures.csv atomically; nothing when `failed` is empty.
void WriteMethodFailures(const std::string& dir, const std::map<std::string, std::string>& failed);

// Reads TRACK_DIRS[k]/method_failures.csv where present and removes every failed method from all
// tracks' angle_rad (also a method missing on some included track). Returns method -> "failed on
// K of N tracks (first: track T: reason)".
std::map<std::string, std::string> DropFailedMethods(const std::vector<std::string>& track_dirs,
                                                     std::vector<TrackScores>* tracks);

}  // namespace bacsim::results
