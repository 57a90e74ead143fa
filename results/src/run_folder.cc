#include "bacsim/results/run_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "bacsim/scenario/scenario.h"
#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"
#include "bacsim/core/number_text.h"

namespace bacsim::results {
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Hex64;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

std::string RunJson(const RunInfo& r) {
  core::Json j;
  j["format"] = "bacsim-run";
  j["identity"] = r.identity;
  j["scenario"] = r.scenario;
  j["description"] = r.description;
  j["seed"] = r.seed;
  j["tracks"] = r.tracks;
  j["imus"] = r.imus;
  j["score_against"] = r.score_against;
  j["reference_weighting"] = r.reference_weighting;
  j["true_time_offset_s"] = r.true_time_offset_s;
  return core::JsonText(j);
}

std::string Describe(const RunInfo& r) {
  return "scenario '" + r.scenario + "', seed " + std::to_string(r.seed) + ", " + std::to_string(r.tracks) +
         " tracks, identity " + r.identity;
}

// A folder that is not empty and holds no run.json (a `simulate` output, a person's files) is
// refused before anything is written into it. What a run starting at the same moment in another
// process creates before its run.json (tracks/, locks/, run.json's temporary file) is not refused.
void RefuseForeignFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec) || fs::exists(fs::path(dir) / "run.json", ec)) return;
  std::vector<std::string> foreign;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name != "tracks" && name != "locks" && name.rfind("run.json", 0) != 0) foreign.push_back(name);
  }
  if (foreign.empty()) return;
  std::sort(foreign.begin(), foreign.end());
  std::string shown;
  for (size_t i = 0; i < foreign.size() && i < 3; ++i) shown += (i ? ", " : "") + foreign[i];
  if (foreign.size() > 3) shown += " and " + std::to_string(foreign.size() - 3) + " more";
  throw std::invalid_argument("output folder " + dir +
                              " is not empty and is not a bacsim run folder (no run.json; "
                              "it holds " +
                              shown + "): choose another --out or empty it");
}

}  // namespace

std::optional<FileLock> FileLock::TryAcquire(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot open lock file: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) return std::nullopt;
    throw std::runtime_error(path + ": cannot lock: " + std::strerror(err));
  }
  return FileLock(fd);
}

FileLock::FileLock(FileLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}
FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

Shard ParseShard(const std::string& spec, const std::string& option) {
  const auto bad = [&](const std::string& why) { return std::invalid_argument(option + " '" + spec + "': " + why); };
  const size_t slash = spec.find('/');
  if (slash == std::string::npos) throw bad("expected K/N (shard K of N, 1 <= K <= N), e.g. 1/4");
  const auto parse = [&](const std::string& s, const char* what) {
    int v = 0;
    const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size())
      throw bad(std::string(what) + " '" + s + "' is not a whole number");
    return v;
  };
  Shard sh;
  sh.index = parse(spec.substr(0, slash), "K");
  sh.count = parse(spec.substr(slash + 1), "N");
  if (sh.count < 1) throw bad("N must be >= 1");
  if (sh.index < 1 || sh.index > sh.count)
    throw bad("K must be in 1.." + std::to_string(sh.count) + " (shards are numbered from 1)");
  sh.given = true;
  return sh;
}

RunInfo RunInfoOf(const scenario::Scenario& c) {
  RunInfo r;
  r.identity = Hex64(Fnv1a64(scenario::ResolvedScenarioYaml(c) + "\nseed=" + std::to_string(c.seed)));
  r.scenario = c.name;
  r.description = c.description;
  r.seed = c.seed;
  r.tracks = c.protocol.tracks;
  r.imus = static_cast<int>(c.imus.size());
  r.score_against = fusion::ToString(c.protocol.score_against);
  r.reference_weighting = fusion::ToString(c.protocol.reference_weighting);
  r.true_time_offset_s = c.camera.time_offset_s;
  return r;
}

RunInfo ReadRunInfo(const std::string& dir) {
  const fs::path file = fs::path(dir) / "run.json";
  if (!fs::is_regular_file(file)) throw std::invalid_argument("folder " + dir + " holds no bacsim run (no run.json)");
  const core::Json doc = core::ReadJsonFile(file.string());
  const core::JsonFields n(doc, file.string());
  if (!n.Has("format") || !n.At("format").is_string() || n.String("format") != "bacsim-run")
    throw std::invalid_argument(file.string() + ": not a bacsim run (format is not bacsim-run)");
  RunInfo r;
  r.identity = n.String("identity");
  r.scenario = n.String("scenario");
  r.description = n.Has("description") ? n.String("description") : "";
  r.seed = n.Unsigned("seed");
  r.tracks = static_cast<int>(n.Integer("tracks"));
  r.imus = n.Has("imus") ? static_cast<int>(n.Integer("imus")) : 0;
  r.score_against = n.Has("score_against") ? n.String("score_against") : "truth";
  // Older run folders weighed each frame by its stated covariance.
  r.reference_weighting = n.Has("reference_weighting") ? n.String("reference_weighting") : "stated";
  r.true_time_offset_s = n.Has("true_time_offset_s") ? n.Number("true_time_offset_s") : 0.0;
  if (r.identity.size() != 16 || r.tracks < 1)
    throw std::invalid_argument(file.string() + ": bad identity or track count");
  return r;
}

RunFolder RunFolder::Open(const std::string& dir, const scenario::Scenario& scenario, FolderMode mode) {
  if (dir.empty()) throw std::invalid_argument("no output folder given (--out)");
  RunFolder f;
  f.dir_ = dir;
  f.info_ = RunInfoOf(scenario);
  RefuseForeignFolder(dir);
  core::MakeOutputFolder(dir);  // run --out DIR is created with its parents; a file there is refused
  std::error_code ec;
  for (const char* sub : {"tracks", "locks"}) {
    fs::create_directories(fs::path(dir) / sub, ec);
    if (ec)
      throw std::runtime_error("cannot create output folder " + (fs::path(dir) / sub).string() + ": " + ec.message());
  }
  // Several shards start at once: one at a time checks and writes the identity.
  std::optional<FileLock> lock;
  for (int i = 0; !(lock = FileLock::TryAcquire(f.LockPath("run"))); ++i) {
    if (i > 600) throw std::runtime_error(f.LockPath("run") + ": held by another process for over 60 s");
    ::usleep(100000);
  }
  const fs::path run_json = fs::path(dir) / "run.json";
  if (fs::exists(run_json)) {
    const RunInfo there = ReadRunInfo(dir);
    if (there.identity != f.info_.identity)
      throw std::invalid_argument("output folder " + dir + " holds a different run (" + Describe(there) +
                                  "; this one: " + Describe(f.info_) +
                                  "): every shard of a run needs the same scenario, seed and track count; "
                                  "choose another --out or delete it");
    if (mode == FolderMode::kFresh)
      throw std::invalid_argument("output folder " + dir +
                                  " holds this run already: pass --resume to continue it, or choose another --out");
  } else {
    WriteAtomically(run_json.string(), RunJson(f.info_), core::Parent::kCreate);
  }
  const fs::path resolved = fs::path(dir) / "scenario.resolved.yaml";
  if (!fs::exists(resolved))
    WriteAtomically(resolved.string(), scenario::ResolvedScenarioYaml(scenario), core::Parent::kCreate);
  return f;
}

RunFolder RunFolder::Existing(const std::string& dir) {
  RunFolder f;
  f.dir_ = dir;
  f.info_ = ReadRunInfo(dir);
  return f;
}

std::string RunFolder::Path(const std::string& name) const { return (fs::path(dir_) / name).string(); }

std::string TrackDirName(int track) {
  std::ostringstream os;
  os << "track_" << std::setw(4) << std::setfill('0') << track;
  return os.str();
}

std::string RunFolder::TrackDir(int track) const { return (fs::path(dir_) / "tracks" / TrackDirName(track)).string(); }

std::string RunFolder::LockPath(const std::string& name) const {
  return (fs::path(dir_) / "locks" / (name + ".lock")).string();
}

bool RunFolder::TrackDone(int track) const {
  const fs::path done = fs::path(TrackDir(track)) / "done";
  if (!fs::exists(done)) return false;
  const std::string text = ReadTextFile(done.string());
  const std::string want = "identity=" + info_.identity + "\n";
  if (text.rfind(want, 0) != 0)
    throw std::invalid_argument("track folder " + TrackDir(track) + " belongs to another run (its done file: '" +
                                text.substr(0, text.find('\n')) + "', this run: identity=" + info_.identity +
                                "): delete that track folder or choose another --out");
  return true;
}

void RunFolder::MarkTrackDone(int track, const Shard& by) const {
  WriteAtomically((fs::path(TrackDir(track)) / "done").string(),
                  "identity=" + info_.identity + "\nshard=" + by.Label() + "\n", core::Parent::kCreate);
}

std::optional<FileLock> RunFolder::ClaimTrack(int track) const {
  return FileLock::TryAcquire(LockPath(TrackDirName(track)));
}

std::vector<int> RunFolder::MissingTracks() const {
  std::vector<int> missing;
  for (int k = 0; k < info_.tracks; ++k)
    if (!TrackDone(k)) missing.push_back(k);
  return missing;
}

bool IsSweepFolder(const std::string& dir) { return fs::exists(fs::path(dir) / "sweep.id"); }

}  // namespace bacsim::results
