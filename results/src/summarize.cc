#include "bacsim/results/summarize.h"

#include <algorithm>
#include <map>

#include "bacsim/results/method_failures.h"

#include <cstdio>

#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

#include "bacsim/results/run_folder.h"
#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"

namespace bacsim::results {
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::Json;
using core::ReadTextFile;
using core::WriteAtomically;

std::string TrackList(const std::vector<int>& tracks) {
  constexpr size_t kShown = 10;
  std::string s;
  for (size_t i = 0; i < tracks.size() && i < kShown; ++i) s += (i ? ", " : "") + TrackDirName(tracks[i]);
  if (tracks.size() > kShown) s += ", ... (" + std::to_string(tracks.size() - kShown) + " more)";
  return s;
}

namespace {

// The tracks of dir's first limit that are not done; refused when some are missing without
// allow_missing, or all are.
std::vector<int> MissingOfFirst(const RunFolder& folder, const std::string& dir, int limit, bool allow_missing) {
  std::vector<int> missing;
  for (int k : folder.MissingTracks())
    if (k < limit) missing.push_back(k);
  if (!missing.empty() && !allow_missing)
    throw std::invalid_argument("run folder " + dir + ": " + std::to_string(missing.size()) + " of " +
                                std::to_string(limit) + " tracks missing: " + TrackList(missing) +
                                "; finish them (rerun the missing shards, or `bacsim run ... --resume`) or pass "
                                "--allow-missing to summarise the " +
                                std::to_string(limit - static_cast<int>(missing.size())) + " finished ones");
  if (static_cast<int>(missing.size()) == limit)
    throw std::invalid_argument("run folder " + dir + ": no finished track to summarise");
  return missing;
}

// The finished tracks among the first limit (all but missing): their scores and folders.
struct FinishedTracks {
  std::vector<TrackScores> tracks;
  std::vector<std::string> dirs;
};

FinishedTracks ReadFinishedTracks(const RunFolder& folder, int limit, const std::vector<int>& missing_tracks) {
  FinishedTracks f;
  std::vector<bool> missing(limit, false);
  for (int k : missing_tracks) missing[k] = true;
  for (int k = 0; k < limit; ++k) {
    if (missing[k]) continue;
    f.dirs.push_back(folder.TrackDir(k));
    for (auto& s : ReadResultFolder(f.dirs.back())) f.tracks.push_back(std::move(s));
  }
  return f;
}

// The metadata of stage_a.json (description, warnings, the time offset used against the true
// true_time_offset_s); a failed stage A withholds summary's verdict.
std::map<std::string, std::string> StageAMetadata(const std::string& stage_a_file, double true_time_offset_s,
                                                  ExperimentSummary* summary) {
  std::map<std::string, std::string> metadata;
  const Json doc = core::ReadJsonFile(stage_a_file);
  const core::JsonFields a(doc, stage_a_file);
  metadata["stage_a"] = a.String("description");
  const std::string warnings = a.String("warnings");
  if (!warnings.empty()) metadata["stage_a_warnings"] = warnings;
  if (a.Has("failure") && !a.String("failure").empty()) WithholdVerdict(summary, a.String("failure"));
  std::ostringstream os;
  os << std::setprecision(4) << a.Number("time_offset_s") * 1e3 << " ms used (true " << true_time_offset_s * 1e3
     << " ms)";
  metadata["camera_imu_time_offset"] = os.str();
  return metadata;
}

// The typical track's typical_track.csv copied to dir; the metadata value naming it (or why
// there is none).
std::string CopyTypicalTrack(const RunFolder& folder, const std::string& dir, const std::vector<TrackScores>& tracks) {
  const fs::path typical_out = fs::path(dir) / "typical_track.csv";
  try {
    const int typical = ChooseTypicalTrack(tracks, "bac", "ave", 1.0);
    WriteAtomically(typical_out.string(),
                    ReadTextFile((fs::path(folder.TrackDir(typical)) / "typical_track.csv").string()),
                    core::Parent::kCreate);
    return std::to_string(typical);
  } catch (const std::exception& e) {
    return std::string("none: ") + e.what();
  }
}

// The run's facts from its folder info (no timings, thread counts or host names) and the stage B
// fit of tracks into metadata; the fit's warning on stderr.
void AddRunMetadata(const RunInfo& info, const std::vector<TrackScores>& tracks,
                    std::map<std::string, std::string>* metadata_out) {
  std::map<std::string, std::string>& metadata = *metadata_out;
  metadata["scenario"] = info.scenario;
  metadata["description"] = info.description;
  metadata["seed"] = std::to_string(info.seed);
  metadata["version"] = BACSIM_VERSION;
  metadata["imus"] = std::to_string(info.imus);
  metadata["resolved_scenario"] = "scenario.resolved.yaml";
  metadata["score_against"] = info.score_against;
  metadata["reference_weighting"] = info.reference_weighting;
  const StageBFit fit = StageBFitOf(tracks, info.reference_weighting);
  if (fit.tracks > 0) metadata["stage_b_chi2_dof"] = fit.Text() + (fit.note.empty() ? "" : "; " + fit.note);
  if (!fit.warning.empty()) {
    metadata["stage_b_fit_warning"] = fit.warning;
    std::fprintf(stderr, "bacsim: warning: %s\n", fit.warning.c_str());
  }
}

}  // namespace

SummarizeResult SummarizeRun(const std::string& dir, const SummarizeOptions& options) {
  const RunFolder folder = RunFolder::Existing(dir);
  const RunInfo& info = folder.info();
  const std::string stage_a_file = folder.Path("stage_a.json");
  if (!fs::exists(stage_a_file))
    throw std::invalid_argument("run folder " + dir +
                                ": stage A is not done (no stage_a.json): run `bacsim run` "
                                "or its shards first");
  SummarizeResult r;
  const int limit = options.track_limit > 0 ? std::min(options.track_limit, info.tracks) : info.tracks;
  r.tracks_total = limit;
  r.missing = MissingOfFirst(folder, dir, limit, options.allow_missing);
  FinishedTracks finished = ReadFinishedTracks(folder, limit, r.missing);
  std::vector<TrackScores>& tracks = finished.tracks;
  // A registered estimator (hybrid, plug-in) that failed on any track is left out, and named.
  const std::map<std::string, std::string> failed = DropFailedMethods(finished.dirs, &tracks);
  for (const auto& [method, why] : failed)
    std::fprintf(stderr, "[bacsim] estimator '%s' %s\n", method.c_str(), why.c_str());
  for (const auto& t : tracks) r.tracks_excluded += t.excluded;
  WriteResultFolder(dir, tracks);
  SummaryOptions s_opt;
  s_opt.seed = info.seed;
  s_opt.alpha = options.alpha;
  s_opt.sequential = options.sequential;
  r.summary = ComputeSummary(tracks, s_opt);

  // Metadata: from the folder only (no timings, thread counts or host names), so that it does
  // not depend on how the tracks were run.
  std::map<std::string, std::string> metadata = StageAMetadata(stage_a_file, info.true_time_offset_s, &r.summary);
  metadata["typical_track"] = CopyTypicalTrack(folder, dir, tracks);
  for (const auto& [method, why] : failed) metadata["failed_method_" + method] = why;
  AddRunMetadata(info, tracks, &metadata);
  if (!r.missing.empty())
    metadata["tracks_missing"] = std::to_string(r.missing.size()) + " (" + TrackList(r.missing) + ")";
  for (const auto& w : r.summary.verdict_withheld) std::fprintf(stderr, "bacsim: no verdict: %s\n", w.c_str());
  WriteSummaryJson((fs::path(dir) / "summary.json").string(), r.summary, metadata);
  return r;
}

}  // namespace bacsim::results
