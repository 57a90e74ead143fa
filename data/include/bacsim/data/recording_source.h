// Recording formats behind one interface: one RecordingSource per format, each in its own .cc
// file that registers itself (as an estimator does, estimator_registry.h), and one lookup that
// every command reading a recording calls (`--format NAME`, default `auto`).
//
// Built in (docs/formats.md), in detection order:
//   bacsim  a dataset written by `bacsim simulate` (dataset.h): DIR/mav0/bacsim_truth.yaml exists;
//           refines euroc (its measurements are a EuRoC folder), and has the simulator's truth
//   euroc   a recording in the EuRoC/ASL layout (recording.h): DIR/mav0/ is a folder
// Detection (`auto`): every source is asked, in rank order; a source that refines another that
// also detects the path wins over it; one left is the format, none or more than one is an error
// naming the path and the formats tried. Detects() looks at names only (nothing is parsed), so
// a damaged recording is detected and its reader names the damage.
//
// A new format: one file that defines a RecordingSource and calls
//   namespace { const bool kRegistered = bacsim::data::RegisterRecordingSource(30, std::make_shared<MySource>()); }
// plus its test. A file outside the library (a test, a BACSIM_PLUGINS file) is linked whole and
// registers itself; a built-in format of the library is also named in BuiltInRecordingSources
// (recording_source.cc), since a static library drops an object file nothing refers to.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bacsim/data/dataset.h"
#include "bacsim/data/recording.h"

namespace bacsim::data {

// The format option's default: by detection.
inline constexpr const char* kAutoFormat = "auto";

class RecordingSource {
 public:
  virtual ~RecordingSource() = default;
  // The name `--format` takes: lower case, no spaces, not "auto".
  virtual std::string Name() const = 0;
  // One line: what the format is and what detection looks for.
  virtual std::string Description() const = 0;
  // Whether `path` looks like this format (file and folder names only; never throws).
  virtual bool Detects(const std::string& path) const = 0;
  // The measurements: IMUs, reference, ground truth. Throws std::runtime_error naming the file,
  // line or key (recording.h).
  virtual Recording Read(const std::string& path) const = 0;
  // The format this one is a special case of ("" = none): when both detect a path, this one wins.
  virtual std::string Refines() const { return ""; }
  // Whether Simulation() gives the simulator's truth (the bacsim format).
  virtual bool HasSimulation() const { return false; }
  // The dataset with the simulator's truth (dataset.h); the default throws std::invalid_argument
  // naming the format.
  virtual Dataset Simulation(const std::string& path) const;
};

// Adds a source; returns true so that it can initialise a static. `rank` orders detection and
// the lists (smaller first; the built-ins use 10 and 20). Throws std::invalid_argument for an
// empty, "auto" or already registered name.
bool RegisterRecordingSource(int rank, std::shared_ptr<const RecordingSource> source);

// Every registered source, by rank (then name).
std::vector<std::shared_ptr<const RecordingSource>> RecordingSources();

// "bacsim, euroc": the names, by rank.
std::string RecordingFormatNames();

// The source named `format`; throws std::invalid_argument listing the known ones
// ("--format 'x': unknown recording format; known: auto, bacsim, euroc").
const RecordingSource& FindRecordingSource(const std::string& format);

// The source that detects `path` (see above); throws std::invalid_argument naming the path and
// every format tried, with what each looks for.
const RecordingSource& DetectRecordingSource(const std::string& path);

// `format` == "auto": DetectRecordingSource(path), else FindRecordingSource(format).
const RecordingSource& RecordingSourceFor(const std::string& path, const std::string& format);

// RecordingSourceFor(path, format).Read(path).
Recording ReadRecordingAs(const std::string& path, const std::string& format = kAutoFormat);

}  // namespace bacsim::data
