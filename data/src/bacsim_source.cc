// The bacsim format (recording_source.h): a dataset written by `bacsim simulate` (dataset.h).
// Its measurements are a EuRoC folder, read by ReadRecording; the simulator's truth beside them
// by ReadDataset (Simulation). Detected by DIR/mav0/bacsim_truth.yaml (any kind of file: a
// FIFO or folder there is the reader's error, named); refines euroc.
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "recording_sources_builtin.h"

namespace bacsim::data::detail {
namespace {

class BacsimSource : public RecordingSource {
 public:
  std::string Name() const override { return "bacsim"; }
  std::string Description() const override {
    return "a dataset written by bacsim simulate: the EuRoC layout plus the simulator's truth (detected by "
           "DIR/mav0/bacsim_truth.yaml)";
  }
  bool Detects(const std::string& path) const override {
    std::error_code ec;
    return std::filesystem::exists(
        std::filesystem::symlink_status(std::filesystem::path(path) / "mav0" / "bacsim_truth.yaml", ec));
  }
  Recording Read(const std::string& path) const override {
    if (!Detects(path))
      throw std::runtime_error("'" + (std::filesystem::path(path) / "mav0" / "bacsim_truth.yaml").string() +
                               "' is missing: " + path + " is not a bacsim dataset (--format bacsim)");
    return ReadRecording(path);
  }
  std::string Refines() const override { return "euroc"; }
  bool HasSimulation() const override { return true; }
  Dataset Simulation(const std::string& path) const override { return ReadDataset(path); }
};

}  // namespace

std::shared_ptr<const RecordingSource> MakeBacsimSource() { return std::make_shared<BacsimSource>(); }

}  // namespace bacsim::data::detail
