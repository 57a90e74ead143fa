// The euroc format (recording_source.h): a recording in the EuRoC/ASL layout, read by
// ReadRecording (recording.h). Detected by a DIR/mav0/ folder.
#include <filesystem>
#include <system_error>

#include "recording_sources_builtin.h"

namespace bacsim::data::detail {
namespace {

class EurocSource : public RecordingSource {
 public:
  std::string Name() const override { return "euroc"; }
  std::string Description() const override {
    return "a recording in the EuRoC/ASL layout: DIR/mav0/imuK/data.csv, a reference in attitude0, vicon0 or "
           "state_groundtruth_estimate0 (detected by the folder DIR/mav0/)";
  }
  bool Detects(const std::string& path) const override {
    std::error_code ec;
    return std::filesystem::is_directory(std::filesystem::path(path) / "mav0", ec);
  }
  Recording Read(const std::string& path) const override { return ReadRecording(path); }
};

}  // namespace

std::shared_ptr<const RecordingSource> MakeEurocSource() { return std::make_shared<EurocSource>(); }

}  // namespace bacsim::data::detail
