#include "bacsim/pipeline/sessions.h"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bacsim/data/calibration_io.h"
#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"
#include "bacsim/scenario/strict_yaml.h"
#include "bacsim/core/number_text.h"
#include "bacsim/fusion/stage_c.h"

namespace bacsim::pipeline {

using results::ComputeSummary;
using results::FileLock;
using results::HorizonStats;
using results::ReadResultFolder;
using results::Shard;
using results::SummaryOptions;
using results::TrackScores;
using results::WithholdVerdict;
using results::WriteResultFolder;
using results::WriteSummaryJson;

namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

constexpr long long kMaxCollectionFileBytes = 1 << 20;  // far above any list of sessions
// Stage A's evaluation scores the first window only: stage A does not depend on the windows.
constexpr const char* kDone = "done";

std::string Num(double v) { return core::ReadableNumber(v, 6); }

std::string OneLine(std::string s) {
  for (char& ch : s)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return s;
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

[[noreturn]] void FailAt(const std::string& file, int line, const std::string& path, const std::string& what) {
  std::ostringstream os;
  os << file << ":" << line << ": '" << path << "': " << what;
  throw std::invalid_argument(os.str());
}

bool ValidSessionName(const std::string& n) {
  if (n.empty() || n[0] == '.') return false;
  for (char ch : n)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.')) return false;
  return true;
}

// Where a resolved folder was listed, for messages.
struct Listed {
  std::string path;  // key path, e.g. sessions[0].recordings[1]
  int line = 0;
};

// ---------------------------------------------------------------------------------------------
// Identity.

std::string OptionsText(const EvaluateOptions& o) {
  std::ostringstream os;
  const auto num = [&](const char* k, double v) { os << k << "=" << core::ExactNumber(v) << "\n"; };
  num("aided_s", o.aided_s);
  num("open_loop_s", o.open_loop_s);
  num("stride_s", o.stride_s);
  num("ref_sigma_deg", o.ref_sigma_deg);
  os << "reference_weighting=" << fusion::ToString(o.reference_weighting) << "\n";
  num("gyro_noise_density", o.gyro_noise_density);
  num("gyro_random_walk", o.gyro_random_walk);
  num("static_min_s", o.static_min_s);
  num("sync.max_offset_s", o.clocks.sync.max_offset_s);
  num("sync.center_s", o.clocks.sync.center_s);
  num("sync.grid_step_s", o.clocks.sync.grid_step_s);
  num("sync.lowpass_hz", o.clocks.sync.lowpass_hz);
  num("sync.static_s", o.clocks.sync.static_s);
  num("sync.max_second_peak_ratio", o.clocks.sync.max_second_peak_ratio);
  num("sync.min_peak_correlation", o.clocks.sync.min_peak_correlation);
  os << "clocks.require_all_imus=" << (o.clocks.require_all_imus ? 1 : 0) << "\n";
  for (const auto& [stream, v] : o.clocks.declared_s) num(("clocks.declared." + stream).c_str(), v);
  os << "stage_c.window=" << o.stage_c.bac_window << "\n";
  num("stage_c.bac.max_condition", o.stage_c.bac.max_condition);
  os << "stage_c.criterion=" << fusion::ToString(o.stage_c.criterion) << "\n";
  os << "stage_c.bac2_imus=" << fusion::Bac2ImusToString(o.stage_c.bac2_imus) << "\n";
  os << "stage_c.horizons_s=";
  for (size_t i = 0; i < o.stage_c.horizons_s.size(); ++i)
    os << (i ? "," : "") << core::ExactNumber(o.stage_c.horizons_s[i]);
  os << "\nstage_c.hold=" << fusion::ToString(o.stage_c.hold) << "\n";
  os << "bac2_given=" << (o.bac2_given ? 1 : 0) << "\n";
  os << "seed=" << o.seed << "\n";
  // Only a format given by name: a folder run with the default keeps its identity.
  if (o.format != data::kAutoFormat) os << "format=" << o.format << "\n";
  return os.str();
}

struct FolderInfo {
  std::string identity;
  std::string collection;  // the file's name
  std::string options;     // OptionsText
  int sessions = 0, recordings = 0;
};

FolderInfo InfoOf(const Collection& c, const EvaluateOptions& o) {
  FolderInfo f;
  f.collection = fs::path(c.file).filename().string();
  f.options = OptionsText(o);
  f.sessions = static_cast<int>(c.sessions.size());
  f.recordings = c.NumRecordings();
  std::string text = "bacsim-sessions 1\ncollection:\n" + c.text + "\nstage-A files:\n";
  for (const auto& s : c.sessions)
    if (!s.calib_file.empty()) text += s.name + "=" + Hex64(Fnv1a64(ReadTextFile(s.calib_file))) + "\n";
  text += "options:\n" + f.options;
  f.identity = Hex64(Fnv1a64(text));
  return f;
}

std::string SessionsJson(const FolderInfo& f) {
  core::Json j;
  j["format"] = "bacsim-sessions";
  j["identity"] = f.identity;
  j["collection"] = f.collection;
  j["sessions"] = f.sessions;
  j["recordings"] = f.recordings;
  j["options"] = f.options;
  return core::JsonText(j);
}

FolderInfo ReadSessionsJson(const std::string& path) {
  const core::Json doc = core::ReadJsonFile(path);
  const core::JsonFields n(doc, path);
  if (!n.Has("format") || !n.At("format").is_string() || n.String("format") != "bacsim-sessions")
    throw std::invalid_argument(path + ": not a bacsim sessions folder (format is not bacsim-sessions)");
  FolderInfo f;
  f.identity = n.String("identity");
  f.collection = n.String("collection");
  f.options = n.String("options");
  f.sessions = static_cast<int>(n.Integer("sessions"));
  f.recordings = static_cast<int>(n.Integer("recordings"));
  return f;
}

// The option lines that differ, for the message refusing a folder.
std::string OptionsDiff(const std::string& there, const std::string& here) {
  std::map<std::string, std::string> a, b;
  const auto split = [](const std::string& text, std::map<std::string, std::string>* m) {
    std::istringstream is(text);
    std::string line;
    while (std::getline(is, line)) {
      const size_t eq = line.find('=');
      if (eq != std::string::npos) (*m)[line.substr(0, eq)] = line.substr(eq + 1);
    }
  };
  split(there, &a);
  split(here, &b);
  std::vector<std::string> diff;
  for (const auto& [k, v] : b)
    if (!a.count(k) || a[k] != v) diff.push_back(k + " " + (a.count(k) ? a[k] : "(none)") + " there, " + v + " here");
  return Join(diff, ", ");
}

std::optional<FileLock> WaitForLock(const std::string& path, double wait_s) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    if (auto lock = FileLock::TryAcquire(path)) return lock;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > wait_s) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

void OpenFolder(const std::string& dir, const FolderInfo& me, bool resume) {
  if (dir.empty()) throw std::invalid_argument("no output folder given (--out)");
  const fs::path d(dir), json = d / "sessions.json";
  std::error_code ec;
  const auto holds_other = [&] {
    if (!fs::exists(d, ec) || fs::exists(json, ec)) return false;
    if (!fs::is_directory(d, ec)) return true;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().filename() != "locks") return true;  // locks/ alone: another shard is opening it
    return false;
  };
  if (holds_other())
    throw std::invalid_argument("output folder " + dir +
                                " is not empty and holds no collection (no sessions.json): "
                                "choose an empty or new --out");
  if (resume && !fs::exists(json, ec))
    throw std::invalid_argument("--resume: output folder " + dir +
                                " holds no collection run yet (no sessions.json); "
                                "drop --resume to start one");
  core::MakeOutputFolder(dir);  // sessions --out DIR is created; a file there is refused
  fs::create_directories(d / "locks", ec);
  if (ec) throw std::runtime_error("cannot create output folder " + (d / "locks").string() + ": " + ec.message());
  // Several shards start at once: one at a time checks and writes the identity.
  const std::string lock_path = (d / "locks" / "sessions.lock").string();
  const auto lock = WaitForLock(lock_path, 60.0);
  if (!lock) throw std::runtime_error(lock_path + ": held by another process for over 60 s");
  if (fs::exists(json, ec)) {
    const FolderInfo there = ReadSessionsJson(json.string());
    if (there.identity != me.identity) {
      const std::string diff = OptionsDiff(there.options, me.options);
      throw std::invalid_argument(
          "output folder " + dir + " holds a different collection run (collection " + there.collection + ", " +
          std::to_string(there.sessions) + " sessions, " + std::to_string(there.recordings) + " recordings, identity " +
          there.identity + "; this one: " + me.collection + ", " + std::to_string(me.sessions) + " sessions, " +
          std::to_string(me.recordings) + " recordings, identity " + me.identity + "; " +
          (diff.empty() ? std::string("the collection file's text or a stage-A file differs")
                        : "options differ: " + diff) +
          "): every shard and rerun needs the same collection and options; choose another --out or delete it");
    }
  } else if (holds_other()) {
    throw std::invalid_argument("output folder " + dir + " is not empty and holds no collection (no sessions.json)");
  } else {
    WriteAtomically(json.string(), SessionsJson(me));
  }
}

// ---------------------------------------------------------------------------------------------
// A recording's completion marker: key=value lines, identity first, written last.

struct Marker {
  bool present = false;
  bool ok = false;      // status=ok; else failed
  std::string failure;  // status=failed: why
  int windows = 0, included = 0;
  std::string imus, score_against, offsets;
  std::vector<std::string> suspect;
  int warnings = 0;
};

std::string MarkerText(const std::string& identity, const Shard& by, const Marker& m) {
  std::ostringstream os;
  os << "identity=" << identity << "\nshard=" << by.Label() << "\nstatus=" << (m.ok ? "ok" : "failed") << "\n";
  if (!m.ok) os << "failure=" << OneLine(m.failure) << "\n";
  os << "windows=" << m.windows << "\nincluded=" << m.included << "\nimus=" << OneLine(m.imus)
     << "\nscore_against=" << OneLine(m.score_against) << "\noffsets=" << OneLine(m.offsets)
     << "\nwarnings=" << m.warnings << "\n";
  for (const auto& s : m.suspect) os << "suspect=" << OneLine(s) << "\n";
  return os.str();
}

// The marker of a recording folder; a marker of another identity is refused.
Marker ReadMarker(const fs::path& rec_dir, const std::string& identity) {
  Marker m;
  const fs::path file = rec_dir / kDone;
  std::error_code ec;
  if (!fs::exists(file, ec)) return m;
  const std::string text = ReadTextFile(file.string());
  const std::string want = "identity=" + identity + "\n";
  if (text.rfind(want, 0) != 0)
    throw std::invalid_argument("recording folder " + rec_dir.string() + " belongs to another collection run (its " +
                                kDone + " file: '" + text.substr(0, text.find('\n')) +
                                "', this run: identity=" + identity + "): delete that folder or choose another --out");
  m.present = true;
  std::istringstream is(text);
  std::string line;
  while (std::getline(is, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    try {
      if (k == "status")
        m.ok = v == "ok";
      else if (k == "failure")
        m.failure = v;
      else if (k == "windows")
        m.windows = std::stoi(v);
      else if (k == "included")
        m.included = std::stoi(v);
      else if (k == "imus")
        m.imus = v;
      else if (k == "score_against")
        m.score_against = v;
      else if (k == "offsets")
        m.offsets = v;
      else if (k == "warnings")
        m.warnings = std::stoi(v);
      else if (k == "suspect")
        m.suspect.push_back(v);
    } catch (const std::exception&) {
      throw std::runtime_error(file.string() + ": malformed line '" + line + "'");
    }
  }
  return m;
}

// What stage_a.txt beside a session's calib.yaml says.
struct StageAInfo {
  std::string source;
  std::vector<std::string> warnings, suspect;
};

StageAInfo ReadStageAInfo(const fs::path& file) {
  StageAInfo s;
  std::error_code ec;
  if (!fs::exists(file, ec)) return s;
  std::istringstream is(ReadTextFile(file.string()));
  std::string line;
  while (std::getline(is, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    if (k == "source")
      s.source = v;
    else if (k == "warning")
      s.warnings.push_back(v);
    else if (k == "suspect")
      s.suspect.push_back(v);
  }
  return s;
}

// ---------------------------------------------------------------------------------------------

// Stage A of a session could not be computed: its recordings fail with this reason. (Waiting too
// long for another process's stage A is not this: it is thrown on, nothing is marked.)
class StageAFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Item {
  int global = 0;
  size_t session = 0, recording = 0;
  fs::path dir;      // DIR/sessions/<s>/<rec>
  std::string name;  // "<s>/<rec>"
};

class Runner {
 public:
  Runner(const Collection& c, const std::string& dir, const SessionsOptions& o, const FolderInfo& info)
      : c_(c), dir_(dir), o_(o), info_(info) {
    for (size_t s = 0; s < c.sessions.size(); ++s)
      for (size_t r = 0; r < c.sessions[s].recordings.size(); ++r) {
        Item it;
        it.global = static_cast<int>(items_.size());
        it.session = s;
        it.recording = r;
        it.dir = SessionDir(s) / c.sessions[s].recordings[r].name;
        it.name = c.sessions[s].name + "/" + c.sessions[s].recordings[r].name;
        items_.push_back(it);
      }
  }

  SessionsResult Run() {
    SessionsResult res;
    res.identity = info_.identity;
    res.recordings_total = static_cast<int>(items_.size());
    for (const Item& it : items_) ReadMarker(it.dir, info_.identity);  // refuse foreign folders first
    for (const Item& it : items_) {
      if (!o_.shard.Owns(it.global)) continue;
      if (ReadMarker(it.dir, info_.identity).present) {
        ++res.resumed;
        continue;
      }
      const auto lock = FileLock::TryAcquire(LockPath("recording_" + std::to_string(it.global)));
      if (!lock) {
        ++res.busy;
        continue;
      }
      if (ReadMarker(it.dir, info_.identity).present) {  // finished meanwhile by another process
        ++res.resumed;
        continue;
      }
      Evaluate(it);
      ++res.evaluated;
    }
    for (const Item& it : items_)
      if (!ReadMarker(it.dir, info_.identity).present) res.missing.push_back(it.name);
    if (!res.missing.empty()) return res;
    const std::string pool_lock = LockPath("pool");
    const auto lock = WaitForLock(pool_lock, o_.stage_a_wait_s);
    if (!lock) throw std::runtime_error(pool_lock + ": held by another process pooling for too long");
    Pool(&res);
    if (o_.after_pool) o_.after_pool(dir_);
    return res;
  }

 private:
  fs::path SessionDir(size_t s) const { return fs::path(dir_) / "sessions" / c_.sessions[s].name; }
  std::string LockPath(const std::string& name) const { return (fs::path(dir_) / "locks" / (name + ".lock")).string(); }
  void Log(const std::string& s) const {
    if (o_.log) o_.log(s);
  }
  void Warn(const std::string& s) const {
    if (o_.warn) o_.warn(s);
  }
  std::string StageADescription(size_t s) const {
    const CollectionSession& ss = c_.sessions[s];
    return "evaluate " + ss.recordings.front().as_written + " --calibration " +
           ss.calibration_source.substr(ss.calibration_source.find(' ') + 1);
  }

  // The stage-A file of session s: the collection's, or DIR/sessions/<s>/calib.yaml, computed by
  // the first process that needs it. Throws with the reason when stage A fails.
  std::string StageAFile(size_t s) {
    const CollectionSession& ss = c_.sessions[s];
    if (!ss.calib_file.empty()) return ss.calib_file;
    if (stage_a_failed_.count(s)) throw StageAFailed(stage_a_failed_.at(s));
    const fs::path calib = SessionDir(s) / "calib.yaml";
    const auto t0 = std::chrono::steady_clock::now();
    std::error_code ec;
    for (;;) {
      if (fs::exists(calib, ec)) return calib.string();
      if (const auto lock = FileLock::TryAcquire(LockPath("stage_a_" + ss.name))) {
        if (fs::exists(calib, ec)) return calib.string();
        try {
          ComputeStageA(s, calib);
        } catch (const std::exception& e) {
          stage_a_failed_[s] = "stage A of session " + ss.name + " (" + StageADescription(s) + ") failed: " + e.what();
          throw StageAFailed(stage_a_failed_[s]);
        }
        return calib.string();
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o_.stage_a_wait_s)
        throw std::runtime_error("waited " + Num(o_.stage_a_wait_s) + " s for stage A of session " + ss.name +
                                 ", computed by another process (" + LockPath("stage_a_" + ss.name) + ")");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }

  // Stage A on all of the session's calibration recording (CalibrateRecording: evaluate's reader,
  // clocks and noise policy), written with its findings.
  void ComputeStageA(size_t s, const fs::path& calib) {
    const CollectionSession& ss = c_.sessions[s];
    Log(ss.name + ": stage A (" + StageADescription(s) + ") ...");
    const RecordingCalibration r = CalibrateRecording(ss.calibration_dir, o_.evaluate);
    std::ostringstream os;
    os << "source=" << OneLine(StageADescription(s)) << "\n";
    for (const auto& w : r.warnings) os << "warning=" << OneLine(w) << "\n";
    for (const auto& w : r.problems) os << "suspect=" << OneLine(w) << "\n";
    for (const auto& w : r.warnings) Warn(ss.name + ": stage A: " + w);
    for (const auto& w : r.problems) Warn(ss.name + ": stage A is suspect: " + w);
    // stage_a.txt first: a calib.yaml on disk always has it.
    WriteAtomically((calib.parent_path() / "stage_a.txt").string(), os.str(), core::Parent::kCreate);
    WriteRecordingCalibration(r.recording, r.synced, r.stage_a, calib.string());
    Log(ss.name + ": stage A written to " + calib.string());
  }

  void Evaluate(const Item& it) {
    const CollectionRecording& rec = c_.sessions[it.session].recordings[it.recording];
    Marker m;
    m.present = true;
    EvaluateOptions eo = o_.evaluate;
    try {
      eo.calib_file = StageAFile(it.session);  // waiting too long for it is thrown on
    } catch (const StageAFailed& e) {
      Fail(it, &m, e.what());
      return;
    }
    try {
      const EvaluateResult r = EvaluateRecording(rec.dir, it.dir.string(), eo);
      m.ok = true;
      m.windows = static_cast<int>(r.windows.size());
      for (const auto& w : r.windows) m.included += !w.excluded;
      m.suspect = r.suspect;
      m.warnings = static_cast<int>(r.warnings.size());
      m.imus = r.description.imus;
      m.score_against = r.description.score_against;
      std::vector<std::string> offsets;
      for (const StreamClock& c : r.synced.clocks)
        if (c.how != "time base") offsets.push_back(c.stream + " " + (c.how == "left out" ? c.how : c.Describe()));
      m.offsets = Join(offsets, "; ");
      for (const auto& w : r.warnings) Warn(it.name + ": " + w);
      for (const auto& w : r.suspect) Warn(it.name + ": suspect: " + w);
      Log(it.name + ": " + std::to_string(m.windows) + " windows (" + std::to_string(m.included) + " included)" +
          (m.suspect.empty() ? "" : ", suspect"));
    } catch (const std::exception& e) {  // bad input (std::invalid_argument, std::runtime_error): kept
      Fail(it, &m, e.what());
      return;
    }
    WriteAtomically((it.dir / kDone).string(), MarkerText(info_.identity, o_.shard, m), core::Parent::kCreate);
  }

  void Fail(const Item& it, Marker* m, const std::string& why) {
    m->ok = false;
    m->failure = why;
    Warn(it.name + ": failed: " + why);
    WriteAtomically((it.dir / kDone).string(), MarkerText(info_.identity, o_.shard, *m), core::Parent::kCreate);
  }

  // What pooling gathers from the recordings' folders, session by session.
  struct PoolState {
    std::vector<TrackScores> pooled;
    std::vector<std::vector<TrackScores>> per_session;
    std::vector<std::vector<std::string>> problems;
    std::vector<int> session_recordings;
    std::map<std::string, std::string> md;                 // summary.json's metadata
    std::map<std::string, std::string> imus_of, score_of;  // value -> first recording with it
    int track = 0;
  };

  // One recording's windows into the pool (renumbered), or its reason to be left out.
  void GatherRecording(const Item& it, size_t s, const std::string& stage_a_suspect, PoolState* st, SessionsResult* res,
                       std::vector<std::string>* names) {
    const Marker m = ReadMarker(it.dir, info_.identity);
    std::string why;
    if (!m.ok)
      why = "failed: " + m.failure + " (delete sessions/" + it.name + "/" + kDone + " to retry it)";
    else if (!m.suspect.empty())
      why = "suspect: " + Join(m.suspect, "; ");
    else if (!stage_a_suspect.empty() && o_.accept_suspect)
      why = stage_a_suspect;
    if (!why.empty()) {
      if (o_.accept_suspect) {
        res->left_out.push_back(it.name + ": " + why);
        st->md["left_out_" + it.name] = why;
        return;
      }
      st->problems[s].push_back("recording " + it.name + " " + why);
      if (!m.ok) return;
    }
    std::vector<TrackScores> windows = ReadResultFolder(it.dir.string());
    if (static_cast<int>(windows.size()) != m.windows)
      throw std::runtime_error(it.dir.string() + ": holds " + std::to_string(windows.size()) +
                               " windows, its done file says " + std::to_string(m.windows) +
                               ": delete that folder to evaluate it again");
    const int first = st->track;
    for (auto& w : windows) {
      w.track = st->track++;
      st->pooled.push_back(w);
      st->per_session[s].push_back(w);
    }
    names->push_back(c_.sessions[s].recordings[it.recording].name);
    ++st->session_recordings[s];
    if (!st->imus_of.count(m.imus)) st->imus_of[m.imus] = it.name;
    if (!st->score_of.count(m.score_against)) st->score_of[m.score_against] = it.name;
    std::string line =
        (m.windows ? "tracks " + std::to_string(first) + ".." + std::to_string(st->track - 1) + ": " : std::string()) +
        std::to_string(m.windows) + " windows (" + std::to_string(m.included) + " included)";
    if (!m.offsets.empty()) line += "; offsets: " + m.offsets;
    if (m.warnings > 0) line += "; " + std::to_string(m.warnings) + " warnings (sessions/" + it.name + "/summary.json)";
    if (!m.suspect.empty()) line += "; suspect: " + Join(m.suspect, "; ");
    st->md["recording_" + it.name] = line;
  }

  // A session's stage A and recordings into the pool.
  void GatherSession(size_t s, PoolState* st, SessionsResult* res) {
    const CollectionSession& ss = c_.sessions[s];
    StageAInfo a;
    if (ss.calib_file.empty()) {
      a = ReadStageAInfo(SessionDir(s) / "stage_a.txt");
      if (!a.warnings.empty()) st->md["session_" + ss.name + "_stage_a_warnings"] = Join(a.warnings, "; ");
    }
    const std::string stage_a_suspect =
        a.suspect.empty() ? ""
                          : "its session's stage A (" + StageADescription(s) + ") is suspect: " + Join(a.suspect, "; ");
    if (!stage_a_suspect.empty() && !o_.accept_suspect)
      st->problems[s].push_back("session " + ss.name + ": stage A (" + StageADescription(s) +
                                ") is suspect: " + Join(a.suspect, "; "));
    std::vector<std::string> names;
    for (const Item& it : items_)
      if (it.session == s) GatherRecording(it, s, stage_a_suspect, st, res, &names);
    st->md["session_" + ss.name] = "calibration: " + ss.calibration_source +
                                   "; recordings: " + (names.empty() ? std::string("none pooled") : Join(names, ", ")) +
                                   "; windows " + std::to_string(st->per_session[s].size());
  }

  // The pool's own metadata: the collection, the IMUs, what it is scored against, its windows.
  void PoolMetadata(PoolState* st) {
    const EvaluateOptions& eo = o_.evaluate;
    auto& md = st->md;
    const std::string stride = Num(eo.stride_s > 0.0 ? eo.stride_s : eo.aided_s + eo.open_loop_s);
    md["scenario"] = "collection " + info_.collection;
    md["collection"] = info_.collection;
    md["collection_identity"] = info_.identity;
    md["version"] = BACSIM_VERSION;
    md["seed"] = std::to_string(eo.seed);
    md["imus"] = st->imus_of.empty() ? std::string() : st->imus_of.begin()->first;
    if (st->score_of.size() == 1) {
      md["score_against"] = st->score_of.begin()->first;
    } else {
      std::vector<std::string> v;
      for (const auto& [n, who] : st->score_of) v.push_back(n + " (" + who + ", ...)");
      md["score_against"] = "mixed: " + Join(v, "; ");
      Warn("the pool mixes windows scored against different references: " + md["score_against"]);
    }
    int recordings_pooled = 0;
    for (int n : st->session_recordings) recordings_pooled += n;
    md["windows"] = std::to_string(st->pooled.size()) + " of " + Num(eo.aided_s) + " s aided + " + Num(eo.open_loop_s) +
                    " s open loop, stride " + stride + " s, from " + std::to_string(recordings_pooled) + " of " +
                    std::to_string(c_.NumRecordings()) + " recordings in " + std::to_string(c_.sessions.size()) +
                    " sessions";
  }

  // One session's summary.json (its share of the pool's metadata) and its rows of sessions.csv.
  void WriteSessionBreakdown(size_t s, const PoolState& st, const SummaryOptions& s_opt, std::ostringstream* csv,
                             SessionsResult* res) {
    SessionBreakdown b;
    b.name = c_.sessions[s].name;
    b.recordings = st.session_recordings[s];
    b.windows = static_cast<int>(st.per_session[s].size());
    for (const auto& w : st.per_session[s]) b.windows_included += !w.excluded;
    if (b.windows_included == 0) {
      *csv << b.name << "," << b.recordings << ",0,,,,,no window included\n";
      res->sessions.push_back(std::move(b));
      return;
    }
    b.summary = ComputeSummary(st.per_session[s], s_opt);
    for (const auto& p : st.problems[s]) WithholdVerdict(&b.summary, p);
    b.summarized = true;
    std::map<std::string, std::string> smd;
    for (const auto& [k, v] : st.md)
      if (k == "session_" + b.name || k.rfind("session_" + b.name + "_", 0) == 0 ||
          k.rfind("recording_" + b.name + "/", 0) == 0 || k.rfind("left_out_" + b.name + "/", 0) == 0 ||
          k == "collection" || k == "collection_identity" || k == "version" || k == "seed" || k == "imus" ||
          k == "score_against")
        smd[k] = v;
    smd["scenario"] = "session " + b.name + " of collection " + info_.collection;
    WriteSummaryJson((SessionDir(s) / "summary.json").string(), b.summary, smd);
    for (const auto& m : b.summary.methods)
      for (double h : b.summary.report_horizons_s)
        for (size_t q = 0; q < b.summary.horizons_s.size() && q < m.horizons.size(); ++q) {
          if (std::abs(b.summary.horizons_s[q] - h) > 1e-9) continue;
          const HorizonStats& hs = m.horizons[q];
          *csv << b.name << "," << b.recordings << "," << b.windows_included << "," << m.method << ","
               << core::ExactNumber(h) << "," << core::ExactNumber(hs.mean_rad) << ","
               << (m.is_baseline ? std::string() : core::ExactNumber(hs.improvement_pct)) << "," << hs.verdict << "\n";
        }
    res->sessions.push_back(std::move(b));
  }

  void Pool(SessionsResult* res) {
    PoolState st;
    st.per_session.resize(c_.sessions.size());
    st.problems.resize(c_.sessions.size());
    st.session_recordings.assign(c_.sessions.size(), 0);
    for (size_t s = 0; s < c_.sessions.size(); ++s) GatherSession(s, &st, res);
    if (st.imus_of.size() > 1) {
      std::vector<std::string> v;
      for (const auto& [n, who] : st.imus_of) v.push_back(who + " has " + n);
      throw std::invalid_argument("cannot pool recordings of different IMU counts: " + Join(v, ", "));
    }
    std::vector<std::string> all_problems;
    for (const auto& p : st.problems) all_problems.insert(all_problems.end(), p.begin(), p.end());
    int included = 0;
    for (const auto& w : st.pooled) included += !w.excluded;
    if (included == 0)
      throw std::invalid_argument("no window to pool: " +
                                  (all_problems.empty() && res->left_out.empty()
                                       ? std::string("every window of every recording is excluded")
                                       : Join(all_problems.empty() ? res->left_out : all_problems, "; ")));
    SummaryOptions s_opt;
    s_opt.seed = o_.evaluate.seed;
    try {
      res->summary = ComputeSummary(st.pooled, s_opt);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("pooling the windows of every recording: ") + e.what());
    }
    for (const auto& p : all_problems) WithholdVerdict(&res->summary, p);
    PoolMetadata(&st);
    WriteResultFolder(dir_, st.pooled);
    WriteSummaryJson((fs::path(dir_) / "summary.json").string(), res->summary, st.md);
    std::ostringstream csv;
    csv << "session,recordings,windows_included,method,horizon_s,mean_rad,improvement_pct,verdict\n";
    for (size_t s = 0; s < c_.sessions.size(); ++s) WriteSessionBreakdown(s, st, s_opt, &csv, res);
    WriteAtomically((fs::path(dir_) / "sessions.csv").string(), csv.str());
    res->pooled = true;
  }

  const Collection& c_;
  const std::string dir_;
  const SessionsOptions& o_;
  const FolderInfo info_;
  std::vector<Item> items_;
  std::map<size_t, std::string> stage_a_failed_;  // this process's failed stage A, per session
};

}  // namespace

int Collection::NumRecordings() const {
  int n = 0;
  for (const auto& s : sessions) n += static_cast<int>(s.recordings.size());
  return n;
}

namespace {

// The collection file's top level: its 'sessions' list, each a map (strict: unknown keys named).
std::vector<scenario::StrictMap> SessionMaps(const std::string& path, const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    FailAt(path, e.mark.line + 1, "(top level)", "YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull())
    throw std::invalid_argument(path + ": empty collection file (expected 'sessions:', a list)");
  scenario::StrictMap top(root, path, "");
  if (!top.Has("sessions")) {
    top.Finish();  // a misspelt 'sessions' is named as such
    top.Fail("sessions", "missing: the list of sessions");
  }
  std::vector<scenario::StrictMap> list = top.MapList("sessions");
  top.Finish();
  if (list.empty()) top.Fail("sessions", "no session listed");
  return list;
}

// Folders as the collection file names them: relative ones from the file's folder.
class CollectionPaths {
 public:
  explicit CollectionPaths(const std::string& path) {
    std::error_code ec;
    base_ = fs::absolute(fs::path(path), ec).parent_path();
  }
  fs::path Resolve(const std::string& v) const {
    fs::path p(v);
    if (p.is_relative()) p = base_ / p;
    return p.lexically_normal();
  }
  // The folder's canonical path where it resolves, else p itself: the key of the duplicate checks.
  static std::string Canonical(const fs::path& p) {
    std::error_code e;
    const fs::path q = fs::weakly_canonical(p, e);
    return (e ? p : q).string();
  }

 private:
  fs::path base_;
};

// Where the sessions read so far listed their names and folders, for the duplicate checks.
struct CollectionListings {
  std::map<std::string, Listed> names;                     // session name -> where
  std::map<std::string, Listed> recordings, calibrations;  // canonical folder -> where
};

// Session m's calibration into s: the recording folder cal when has_cal (listed in
// *calibrations), else the stage-A file calib.
void ReadSessionCalibration(const scenario::StrictMap& m, bool has_cal, const std::string& cal,
                            const std::string& calib, const CollectionPaths& paths, CollectionSession* s,
                            std::map<std::string, Listed>* calibrations) {
  std::error_code ec;
  if (has_cal) {
    if (cal.empty()) m.Fail("calibration", "empty: expected a calibration recording folder");
    const fs::path p = paths.Resolve(cal);
    if (!fs::is_directory(p, ec)) m.Fail("calibration", p.string() + ": no such folder");
    if (!fs::is_directory(p / "mav0", ec))
      m.Fail("calibration", p.string() + ": not a recording in the EuRoC layout (no mav0/ in it)");
    s->calibration_dir = p.string();
    s->calibration_source = "recording " + cal;
    const std::string key = CollectionPaths::Canonical(p);
    if (!calibrations->count(key)) (*calibrations)[key] = {m.Path("calibration"), m.Line("calibration")};
  } else {
    if (calib.empty()) m.Fail("calib", "empty: expected a stage-A file (bacsim calibrate)");
    const fs::path p = paths.Resolve(calib);
    if (!fs::is_regular_file(p, ec)) m.Fail("calib", p.string() + ": no such file");
    try {
      data::ReadCalibrationYaml(p.string());
    } catch (const std::exception& e) {
      m.Fail("calib", std::string("not a stage-A file: ") + e.what());
    }
    s->calib_file = p.string();
    s->calibration_source = "file " + calib;
  }
}

// Entry v (key path where) of session_name's recordings in the collection file path: a recording
// folder listed once in the whole collection (*recordings) whose name is its own in the session
// (*own_names) and no file of the session's.
CollectionRecording ReadListedRecording(const std::string& path, const YAML::Node& v, const std::string& where,
                                        const std::string& session_name, const CollectionPaths& paths,
                                        std::map<std::string, Listed>* recordings,
                                        std::map<std::string, Listed>* own_names) {
  std::error_code ec;
  const int line = v.Mark().line + 1;
  if (!v.IsScalar() || v.Scalar().empty()) FailAt(path, line, where, "expected a recording folder");
  CollectionRecording r;
  r.as_written = v.Scalar();
  r.line = line;
  const fs::path p = paths.Resolve(r.as_written);
  if (!fs::is_directory(p, ec)) FailAt(path, line, where, p.string() + ": no such folder");
  if (!fs::is_directory(p / "mav0", ec))
    FailAt(path, line, where, p.string() + ": not a recording in the EuRoC layout (no mav0/ in it)");
  r.dir = p.string();
  const std::string key = CollectionPaths::Canonical(p);
  if (recordings->count(key))
    FailAt(path, line, where,
           "'" + r.as_written + "' is listed twice (also " + (*recordings)[key].path + " at line " +
               std::to_string((*recordings)[key].line) + ")");
  (*recordings)[key] = {where, line};
  r.name = fs::path(key).filename().string();
  if (r.name.empty() || r.name == "." || r.name == "..")
    FailAt(path, line, where, "'" + r.as_written + "': a recording folder needs a name");
  for (const char* reserved : {"calib.yaml", "calib-bias.csv", "stage_a.txt", "summary.json"})
    if (r.name == reserved)
      FailAt(path, line, where, "a recording folder may not be named " + r.name + " (a file of its session)");
  if (own_names->count(r.name))
    FailAt(path, line, where,
           "two recordings of session '" + session_name + "' share the folder name '" + r.name + "' (also " +
               (*own_names)[r.name].path + " at line " + std::to_string((*own_names)[r.name].line) +
               "): their output folders would collide; rename one");
  (*own_names)[r.name] = {where, line};
  return r;
}

// Session m of the collection file path: a name of its own, a calibration, its recordings; its
// name and folders added to *seen.
CollectionSession ReadSession(scenario::StrictMap& m, const std::string& path, const CollectionPaths& paths,
                              CollectionListings* seen) {
  CollectionSession s;
  s.line = m.Line();
  std::string cal, calib;
  const bool has_name = m.Read("name", &s.name);
  const bool has_cal = m.Read("calibration", &cal);
  const bool has_calib = m.Read("calib", &calib);
  const bool has_recs = m.Has("recordings");
  const YAML::Node recs = m.Node("recordings");
  m.Finish();
  std::map<std::string, Listed>& names = seen->names;
  if (!has_name) m.Fail("name", "missing: every session needs a name");
  if (!ValidSessionName(s.name))
    m.Fail("name", "'" + s.name + "' is not a folder name: letters, digits, '_', '-', '.' only, not starting with '.'");
  if (names.count(s.name))
    m.Fail("name", "duplicate session name '" + s.name + "' (also " + names[s.name].path + " at line " +
                       std::to_string(names[s.name].line) + ")");
  names[s.name] = {m.Path("name"), m.Line("name")};
  if (has_cal && has_calib)
    m.Fail("calib", "give either 'calibration' (a calibration recording) or 'calib' (a stage-A file), not both");
  if (!has_cal && !has_calib)
    m.Fail("calibration",
           "missing: a calibration recording ('calibration: FOLDER') or a stage-A file "
           "('calib: FILE')");
  ReadSessionCalibration(m, has_cal, cal, calib, paths, &s, &seen->calibrations);
  if (!has_recs) m.Fail("recordings", "missing: the list of recording folders flown with this calibration");
  if (!recs.IsSequence() || recs.size() == 0)
    m.Fail("recordings", "expected a non-empty list of recording folders, e.g. [flight1, flight2]");
  std::map<std::string, Listed> own_names;
  for (size_t k = 0; k < recs.size(); ++k) {
    const std::string where = m.Path("recordings") + "[" + std::to_string(k) + "]";
    s.recordings.push_back(ReadListedRecording(path, recs[k], where, s.name, paths, &seen->recordings, &own_names));
  }
  return s;
}

}  // namespace

Collection ReadCollection(const std::string& path) {
  Collection c;
  c.file = path;
  try {
    c.text = ReadTextFile(path, kMaxCollectionFileBytes);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(std::string("collection file: ") + e.what());
  }
  std::vector<scenario::StrictMap> list = SessionMaps(path, c.text);
  const CollectionPaths paths(path);
  CollectionListings seen;
  for (size_t i = 0; i < list.size(); ++i) c.sessions.push_back(ReadSession(list[i], path, paths, &seen));
  // A calibration recording is never scored: its windows would be in-sample.
  for (const auto& [key, where] : seen.recordings)
    if (seen.calibrations.count(key))
      FailAt(path, where.line, where.path,
             "is also a calibration recording (" + seen.calibrations[key].path + " at line " +
                 std::to_string(seen.calibrations[key].line) + "): its scores would be in-sample");
  return c;
}

SessionsResult RunSessions(const std::string& collection_file, const std::string& out_dir,
                           const SessionsOptions& options) {
  const EvaluateOptions& e = options.evaluate;
  if (!e.calib_file.empty() || !e.calibration_dir.empty() || std::isfinite(e.calibration_begin_s) ||
      std::isfinite(e.calibration_end_s))
    throw std::invalid_argument(
        "sessions: the calibration of each session comes from the collection file, not the "
        "options (calib_file, calibration_dir, calibration segment must be unset)");
  if (options.shard.count < 1 || options.shard.index < 1 || options.shard.index > options.shard.count)
    throw std::invalid_argument("sessions: shard " + options.shard.Label() + ": expected K/N with 1 <= K <= N");
  if (!(e.aided_s > 0.0) || !(e.open_loop_s > 0.0) || !(e.stride_s >= 0.0))
    throw std::invalid_argument("sessions: aided_s and open_loop_s must be > 0 and stride_s >= 0");
  const Collection c = ReadCollection(collection_file);
  const FolderInfo info = InfoOf(c, e);
  OpenFolder(out_dir, info, options.resume);
  Runner runner(c, out_dir, options, info);
  return runner.Run();
}

}  // namespace bacsim::pipeline
