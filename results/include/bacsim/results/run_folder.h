// The run folder: one experiment's output folder, its identity, its locks and its finished tracks.
//
//   DIR/run.json               the run's identity (hash of the resolved scenario and seed) and
//                              what a summary needs to know of the scenario
//   DIR/scenario.resolved.yaml the scenario as run
//   DIR/stage_a.json, calib.yaml  stage A's result (its presence means stage A is done)
//   DIR/tracks/track_NNNN/     one finished track; its `done` file holds the run identity
//   DIR/locks/                 lock files (see below)
//
// Locks are advisory file locks (flock) on files in DIR/locks/, released by the operating system
// when the process holding them dies, so a killed run never leaves a stale lock:
//   run.lock       held while the identity is checked and run.json written
//   stage_a.lock   held by the one process computing stage A; the others wait for stage_a.json
//   track_NNNN.lock  held by the process running that track. Locks are per track, not per shard
//                  or folder: any number of processes (shards of one array, a resubmitted array,
//                  a `--resume`) may work in one folder at once and no track is ever run twice;
//                  a process skips a track another one holds.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace bacsim::scenario {
struct Scenario;
}  // namespace bacsim::scenario

namespace bacsim::results {

// An exclusive advisory lock on a file (created if missing); released on destruction.
class FileLock {
 public:
  // Takes the lock without waiting; nullopt when another process (or another FileLock) holds it.
  // Throws std::runtime_error naming the file when it cannot be opened.
  static std::optional<FileLock> TryAcquire(const std::string& path);
  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

// [s] How long a shard waits, by default, for stage A that another process computes in the same
// run folder (`--wait-stage-a`).
inline constexpr double kStageAWaitS = 1800.0;

// Shard K of N (1-based) takes the tracks k with k mod N == K - 1.
struct Shard {
  int index = 1;       // K, 1..count
  int count = 1;       // N
  bool given = false;  // set by ParseShard: the process joins a shared run (no summary of its own)
  bool IsWhole() const { return count == 1; }
  bool Owns(int track) const { return track % count == index - 1; }
  std::string Label() const { return std::to_string(index) + "/" + std::to_string(count); }
};

// Parses "K/N" (1 <= K <= N). Throws std::invalid_argument naming `option` and what is wrong.
Shard ParseShard(const std::string& spec, const std::string& option = "--shard");

// What run.json records.
struct RunInfo {
  std::string identity;  // 16 hex digits
  std::string scenario;  // name
  std::string description;
  uint64_t seed = 0;
  int tracks = 0;
  int imus = 0;
  std::string score_against;
  std::string reference_weighting;  // protocol.reference_weighting (fusion::ToString)
  double true_time_offset_s = 0.0;
};

// The identity of a run of `scenario`: FNV-1a of its resolved yaml and seed.
RunInfo RunInfoOf(const scenario::Scenario& scenario);

// Reads DIR/run.json; throws std::invalid_argument naming the folder when it holds no run.
RunInfo ReadRunInfo(const std::string& dir);

enum class FolderMode {
  kFresh,   // the folder must not hold a run yet
  kResume,  // it may hold this run (kept), never another
  kJoin,    // a shard: other shards may have started this run here already, never another
};

class RunFolder {
 public:
  // Creates DIR (and tracks/, locks/), checks the identity in run.json under run.lock, and writes
  // run.json and scenario.resolved.yaml when absent. Throws std::invalid_argument naming the
  // folder for a different run, for this run with kFresh (pointing at --resume), or for a folder
  // that is not empty and holds no run (nothing is written into it then).
  static RunFolder Open(const std::string& dir, const scenario::Scenario& scenario, FolderMode mode);
  // An existing run folder, for summarising it; throws std::invalid_argument if it holds no run.
  static RunFolder Existing(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const RunInfo& info() const { return info_; }
  std::string Path(const std::string& name) const;      // DIR/name
  std::string TrackDir(int track) const;                // DIR/tracks/track_NNNN
  std::string LockPath(const std::string& name) const;  // DIR/locks/name.lock

  // True when track's `done` file holds this run's identity; false when the track is not
  // finished. A `done` of another identity (a foreign track) is std::invalid_argument naming it.
  bool TrackDone(int track) const;
  // Marks a track finished (atomically, after its files are written).
  void MarkTrackDone(int track, const Shard& by) const;
  // The track's lock, or nullopt when another process holds it.
  std::optional<FileLock> ClaimTrack(int track) const;
  // Tracks 0..tracks-1 not finished.
  std::vector<int> MissingTracks() const;

 private:
  std::string dir_;
  RunInfo info_;
};

std::string TrackDirName(int track);

// True when dir holds a sweep (sweep.id, its layout in sweep_grid.h): a folder of run folders
// under points/, summarised by SummarizeSweep instead of SummarizeRun.
bool IsSweepFolder(const std::string& dir);

}  // namespace bacsim::results
