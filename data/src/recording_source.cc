// The registry of recording formats and the one lookup (recording_source.h).
#include "bacsim/data/recording_source.h"

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <tuple>

#include "recording_sources_builtin.h"

namespace bacsim::data {
namespace {

struct Entry {
  int rank = 0;
  std::shared_ptr<const RecordingSource> source;
};

// The sources, the built-ins first (added on first use, so that a source registered from another
// file's static initialiser finds them there).
class Registry {
 public:
  static Registry& Get() {
    static Registry r;
    return r;
  }
  void Add(int rank, std::shared_ptr<const RecordingSource> source) {
    if (!source) throw std::invalid_argument("RegisterRecordingSource: no source given");
    const std::string name = source->Name();
    if (name.empty() || name == kAutoFormat || name.find_first_of(" \t,") != std::string::npos)
      throw std::invalid_argument("RegisterRecordingSource: bad format name '" + name +
                                  "' (lower case, no spaces or commas, not 'auto')");
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& e : entries_)
      if (e.source->Name() == name)
        throw std::invalid_argument("RegisterRecordingSource: the format '" + name + "' is registered already");
    entries_.push_back({rank, std::move(source)});
    std::stable_sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
      return std::make_tuple(a.rank, a.source->Name()) < std::make_tuple(b.rank, b.source->Name());
    });
  }
  std::vector<std::shared_ptr<const RecordingSource>> All() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::shared_ptr<const RecordingSource>> out;
    for (const Entry& e : entries_) out.push_back(e.source);
    return out;
  }

 private:
  Registry() {
    Add(detail::kBacsimSourceRank, detail::MakeBacsimSource());
    Add(detail::kEurocSourceRank, detail::MakeEurocSource());
  }
  std::mutex mutex_;
  std::vector<Entry> entries_;
};

}  // namespace

Dataset RecordingSource::Simulation(const std::string& path) const {
  throw std::invalid_argument(path + ": the " + Name() + " format holds no simulator truth (only bacsim datasets do)");
}

bool RegisterRecordingSource(int rank, std::shared_ptr<const RecordingSource> source) {
  Registry::Get().Add(rank, std::move(source));
  return true;
}

std::vector<std::shared_ptr<const RecordingSource>> RecordingSources() { return Registry::Get().All(); }

std::string RecordingFormatNames() {
  std::string list;
  for (const auto& s : RecordingSources()) list += (list.empty() ? "" : ", ") + s->Name();
  return list;
}

const RecordingSource& FindRecordingSource(const std::string& format) {
  for (const auto& s : RecordingSources())
    if (s->Name() == format) return *s;  // the registry keeps every source alive
  throw std::invalid_argument("--format '" + format + "': unknown recording format; known: " +
                              std::string(kAutoFormat) + " (by detection), " + RecordingFormatNames());
}

const RecordingSource& DetectRecordingSource(const std::string& path) {
  const auto all = RecordingSources();
  std::vector<const RecordingSource*> found;
  for (const auto& s : all)
    if (s->Detects(path)) found.push_back(s.get());
  // A source refined by another that detects the path gives way to it.
  std::vector<const RecordingSource*> left;
  for (const RecordingSource* s : found) {
    const bool refined =
        std::any_of(found.begin(), found.end(), [&](const RecordingSource* o) { return o->Refines() == s->Name(); });
    if (!refined) left.push_back(s);
  }
  if (left.size() == 1) return *left.front();
  std::string tried;
  for (const auto& s : all) tried += "\n  " + s->Name() + ": " + s->Description();
  if (left.empty())
    throw std::invalid_argument(path +
                                ": no recording format detects it (pass --format NAME); tried, in order:" + tried);
  std::string names;
  for (const RecordingSource* s : left) names += (names.empty() ? "" : ", ") + s->Name();
  throw std::invalid_argument(path + ": ambiguous recording format: " + names +
                              " all detect it (pass --format NAME); tried, in order:" + tried);
}

const RecordingSource& RecordingSourceFor(const std::string& path, const std::string& format) {
  return format == kAutoFormat ? DetectRecordingSource(path) : FindRecordingSource(format);
}

Recording ReadRecordingAs(const std::string& path, const std::string& format) {
  return RecordingSourceFor(path, format).Read(path);
}

}  // namespace bacsim::data
