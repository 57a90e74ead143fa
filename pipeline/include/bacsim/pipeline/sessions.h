// Real data in sessions: a calibration recording (or a stage-A file), then the recordings flown
// with it. One collection of sessions is evaluated into one folder and pooled over all its
// windows: the paired tests of `bacsim run` over every window of every recording, and the same
// per session.
//
// The collection file (strict: an unknown or missing key, a duplicate session name, a recording
// listed twice, a folder that is not there are errors naming the file, line and key):
//
//   sessions:
//     - name: morning                 # [A-Za-z0-9_.-], unique; its folder DIR/sessions/<name>/
//       calibration: cal_morning      # a calibration recording: stage A on all of it, or
//       # calib: morning_calib.yaml   # a stage-A file (bacsim calibrate); exactly one of the two
//       recordings: [flight1, flight2]
//
// Paths are relative to the collection file's folder. A recording's output folder is named after
// its own folder, so the recordings of one session need distinct folder names; a calibration
// recording is never also a scored recording (its windows would be in-sample).
//
// The folder:
//   DIR/sessions.json                 the identity: FNV-1a of the collection file's text, of each
//                                     stage-A file's text and of the evaluation options
//   DIR/sessions/<s>/calib.yaml       stage A of a `calibration:` session (+ calib-bias.csv), by
//                                     the first process that needs it (locks/stage_a_<s>.lock);
//                                     stage_a.txt beside it holds its source, warnings and the
//                                     self-check's findings
//   DIR/sessions/<s>/<rec>/           what EvaluateRecording writes (tracks.csv, axis_choice.csv,
//                                     exclusions.csv, summary.json), then `done`, written last:
//                                     identity, status ok|failed, windows, offsets, suspect
//   DIR/sessions/<s>/summary.json     ComputeSummary over the session's pooled windows
//   DIR/tracks.csv, axis_choice.csv, exclusions.csv, summary.json, sessions.csv   the pool
//   DIR/locks/                        flock files (released by the kernel when a process dies)
//
// Stage A of a `calibration:` session is CalibrateRecording on its calibration recording (the
// reader, clock model and noise policy of `bacsim evaluate`; what `bacsim calibrate CAL` writes),
// written once as calib.yaml (+ calib-bias.csv, calib-imu.yaml); every recording of the session is
// then evaluated with that file, so all of them share one calibration bit for bit.
//
// Trust. A recording whose evaluation threw is `failed` (its reason kept; delete its folder to
// retry it); one whose EvaluateResult::suspect is not empty is `suspect`, and so is every
// recording of a session whose stage-A evaluation was. Without accept_suspect every recording
// that has windows is pooled and the verdicts (pooled and of its session) are withheld naming
// each failed or suspect recording; with accept_suspect the failed and suspect recordings are left
// out of the pool, each named in left_out and in summary.json, and the verdicts over the others
// stand.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bacsim/pipeline/evaluate.h"
#include "bacsim/results/results.h"
#include "bacsim/results/run_folder.h"

namespace bacsim::pipeline {

struct CollectionRecording {
  std::string dir;         // the folder, absolute
  std::string as_written;  // as the collection file gives it
  std::string name;        // the folder's own name: DIR/sessions/<session>/<name>/
  int line = 0;            // 1-based line in the collection file
};

struct CollectionSession {
  std::string name;
  std::string calibration_dir;     // absolute; a calibration recording, or empty
  std::string calib_file;          // absolute; a stage-A file, or empty (exactly one of the two set)
  std::string calibration_source;  // "recording cal_morning" | "file morning_calib.yaml" (as written)
  std::vector<CollectionRecording> recordings;
  int line = 0;
};

struct Collection {
  std::string file;  // as given
  std::string text;  // its content
  std::vector<CollectionSession> sessions;
  int NumRecordings() const;
};

// Reads and checks a collection file. Throws std::invalid_argument "file:line: 'key': what".
Collection ReadCollection(const std::string& path);

struct SessionsOptions {
  // Every recording's window, clock and stage-C options; the calibration fields (calib_file,
  // calibration_dir, calibration_begin_s/end_s) must be unset: the collection gives them.
  EvaluateOptions evaluate;
  results::Shard shard;         // K of N: the recordings whose global index (session order, then recording
                                // order, from 0) mod N is K - 1
  bool resume = false;          // DIR must hold this collection already
  bool accept_suspect = false;  // see Trust above
  double stage_a_wait_s = results::kStageAWaitS;  // [s] for a stage A another process computes
  std::function<void(const std::string&)> log;    // a line per recording evaluated (may be empty)
  std::function<void(const std::string&)> warn;   // warnings, one sentence each (may be empty)
  // Called with DIR after the pool is written, still holding the pool's lock (the report).
  std::function<void(const std::string&)> after_pool;
};

// One session of the pool.
struct SessionBreakdown {
  std::string name;
  int recordings = 0;  // pooled
  int windows = 0;     // pooled, excluded ones included
  int windows_included = 0;
  bool summarized = false;             // false when none of its windows is included (summary empty)
  results::ExperimentSummary summary;  // ComputeSummary over its pooled windows, its verdicts withheld as above
};

struct SessionsResult {
  std::string identity;  // 16 hex digits
  int recordings_total = 0;
  int evaluated = 0;                 // by this process
  int resumed = 0;                   // of this process's share, complete already
  int busy = 0;                      // of this process's share, held by another process
  std::vector<std::string> missing;  // "session/recording" not complete: nothing pooled
  bool pooled = false;
  results::ExperimentSummary summary;      // over every pooled window
  std::vector<SessionBreakdown> sessions;  // in collection order
  std::vector<std::string> left_out;       // "session/recording: why" (accept_suspect)
};

// Evaluates this process's share of the collection into out_dir, skipping the recordings that are
// complete, and pools when every recording is. Throws std::invalid_argument for a bad collection
// or options, and for an out_dir holding another collection, another identity's recording, or
// anything else that is not empty.
SessionsResult RunSessions(const std::string& collection_file, const std::string& out_dir,
                           const SessionsOptions& options);

}  // namespace bacsim::pipeline
