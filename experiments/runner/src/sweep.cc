#include "bacsim/runner/sweep.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "bacsim/core/text_io.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/runner/truth_cache.h"
#include "stopwatch.h"

namespace bacsim::runner {
namespace fs = std::filesystem;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

// An identity's text without its line end, for messages.
std::string Line(const std::string& s) { return s.substr(0, s.find_last_not_of('\n') + 1); }

}  // namespace

namespace {

// The sweep's folder holds this sweep's identity and grid (written when new) or refuses: another
// sweep there, or this one without --resume. Shards start together: one at a time checks and
// writes the identity.
void ClaimSweepFolder(const fs::path& out, const std::string& identity, const std::string& scenario_path,
                      const std::vector<results::SweepAxis>& axes, const SweepOptions& options) {
  std::optional<results::FileLock> lock;
  for (int i = 0; !(lock = results::FileLock::TryAcquire((out / "sweep.lock").string())); ++i) {
    if (i > 600) throw std::runtime_error((out / "sweep.lock").string() + ": held by another process for over 60 s");
    ::usleep(100000);
  }
  const fs::path id_file = out / "sweep.id";
  if (fs::exists(id_file)) {
    const std::string there = ReadTextFile(id_file);
    if (there != identity)
      throw std::invalid_argument("output folder " + out.string() + " holds a different sweep (" + Line(there) +
                                  "; this one " + Line(identity) + "): choose another --out or delete it");
    if (!options.resume && !options.shard.given)
      throw std::invalid_argument("output folder " + out.string() +
                                  " holds this sweep already: pass --resume to continue it, or choose another --out");
  } else {
    WriteAtomically((out / "sweep.grid.json").string(),
                    results::SweepGridJson(scenario_path, axes, options.tracks, options.seed), core::Parent::kCreate);
    WriteAtomically(id_file, identity, core::Parent::kCreate);
  }
}

RunOptions PointRunOptions(const results::SweepPoint& pt, const fs::path& out, const std::string& truth_dir,
                           const SweepOptions& options) {
  RunOptions ro;
  ro.out_dir = (out / "points" / pt.name).string();
  ro.truth_cache = truth_dir.empty() ? kTruthCacheOff : truth_dir;  // one truth for every point
  ro.threads = options.threads;
  ro.resume = options.resume;
  ro.progress = options.progress;
  ro.shard = options.shard;
  ro.stage_a_wait_s = options.stage_a_wait_s;
  ro.interrupt = options.interrupt;
  ro.accept_suspect = options.accept_suspect;
  return ro;
}

// Runs one point into *r; a point that fails is withheld with its reason and the sweep goes on.
// False when the sweep was interrupted.
bool RunPoint(const results::SweepPoint& pt, const RunOptions& ro, const SweepOptions& options, SweepPointResult* r) {
  const auto t0 = Clock::now();
  try {
    r->run = RunExperiment(pt.scenario, ro);
    results::ClearPointFailure(ro.out_dir);  // a point that failed before and now ran
  } catch (const std::exception& e) {
    if (options.interrupt && options.interrupt->load()) return false;
    r->failure = e.what();
    results::RecordPointFailure(ro.out_dir, r->failure);
    std::cerr << "sweep: point " << pt.name << " failed and is withheld: " << r->failure << "\n";
  }
  r->time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return !r->run.interrupted;
}

}  // namespace

SweepResult RunSweep(const std::string& scenario_path, const std::vector<results::SweepAxis>& axes,
                     const SweepOptions& options) {
  SweepResult result;
  result.axes = axes;
  result.points = results::BuildSweepGrid(scenario_path, axes, options.tracks, options.seed);
  if (options.out_dir.empty()) throw std::invalid_argument("sweep: no output folder given (--out)");
  const fs::path out(options.out_dir);
  const bool sharded = options.shard.given;
  const std::string truth_dir = TruthCacheFolder(options.truth_cache, out.string());  // checked before any work

  const std::string identity = results::SweepIdentity(result.points);
  core::MakeOutputFolder(out.string());  // sweep --out DIR is created; a file there is refused
  std::error_code ec;
  fs::create_directories(out / "points", ec);
  if (ec) throw std::runtime_error("cannot create output folder " + (out / "points").string() + ": " + ec.message());
  ClaimSweepFolder(out, identity, scenario_path, axes, options);

  const int n = static_cast<int>(result.points.size());
  for (const results::SweepPoint& pt : result.points) {
    if (options.interrupt && options.interrupt->load()) {
      result.interrupted = true;
      return result;
    }
    if (options.progress) std::cerr << "sweep: point " << pt.index + 1 << " of " << n << ": " << pt.name << "\n";
    SweepPointResult r;
    if (!RunPoint(pt, PointRunOptions(pt, out, truth_dir, options), options, &r)) {
      result.interrupted = true;
      return result;
    }
    result.results.push_back(std::move(r));
  }
  if (sharded) return result;
  for (const auto& r : result.results)
    if (r.failure.empty() && !r.run.summarized) return result;  // tracks left to another process
  std::vector<results::SweepPointSummary> tables;
  for (const SweepPointResult& p : result.results)
    tables.push_back({p.failure.empty() ? &p.run.summary : nullptr, p.time_s, p.failure});
  std::tie(result.csv_path, result.json_path) =
      results::WriteSweepTables(scenario_path, identity, axes, result.points, tables, out.string());
  result.summarized = true;
  return result;
}

}  // namespace bacsim::runner
