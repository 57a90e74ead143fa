#include "bacsim/data/kalibr_export.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "bacsim/data/calibration_io.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/core/text_io.h"
#include "bacsim/core/number_text.h"

namespace bacsim::data {
using core::MakeOutputFolder;
using core::WriteAtomically;
namespace {

namespace fs = std::filesystem;

std::string ImuCsv(const RecordedImu& imu) {
  if (imu.accel.size() != imu.t_ns.size())
    throw std::runtime_error(imu.file +
                             ": no accelerometer columns (4-column file); Kalibr's bag creator needs "
                             "the gyro and the accelerometer of every IMU");
  std::string out = "timestamp,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z\n";
  for (size_t k = 0; k < imu.t_ns.size(); ++k) {
    out += std::to_string(imu.t_ns[k]);
    for (int a = 0; a < 3; ++a) out += "," + core::ExactNumber(imu.gyro.w[k][a]);
    for (int a = 0; a < 3; ++a) out += "," + core::ExactNumber(imu.accel[k][a]);
    out += "\n";
  }
  return out;
}

bool IsStampPng(const std::string& name) {
  const size_t dot = name.size() >= 4 ? name.size() - 4 : 0;
  return dot > 0 && name.compare(dot, 4, ".png") == 0 &&
         std::all_of(name.begin(), name.begin() + static_cast<long>(dot), [](char c) { return c >= '0' && c <= '9'; });
}

// The PNG frames of mav0/camK/data/ copied to out/camK/; returns how many.
int CopyFrames(const fs::path& from, const fs::path& to) {
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(from)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name.size() < 4 || name.compare(name.size() - 4, 4, ".png") != 0) continue;
    if (!IsStampPng(name))
      throw std::runtime_error(e.path().string() +
                               ": a frame must be named <timestamp ns>.png for Kalibr's bag creator");
    frames.push_back(e.path());
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) return 0;
  MakeOutputFolder(to.string());
  for (const fs::path& f : frames) {
    std::error_code ec;
    fs::copy_file(f, to / f.filename(), fs::copy_options::overwrite_existing, ec);
    if (ec) throw std::runtime_error((to / f.filename()).string() + ": cannot be written: " + ec.message());
  }
  return static_cast<int>(frames.size());
}

}  // namespace

KalibrExportSummary ExportKalibrBagFolder(const std::string& dataset_dir, const std::string& out_dir,
                                          const std::string& format) {
  const Recording rec = ReadRecordingAs(dataset_dir, format);
  std::vector<std::string> csv;
  for (const RecordedImu& imu : rec.imus) csv.push_back(ImuCsv(imu));  // all refused before any is written
  MakeOutputFolder(out_dir);
  const fs::path out(out_dir);
  KalibrExportSummary s;
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    const RecordedImu& imu = rec.imus[i];
    const std::string name = "imu" + std::to_string(i);
    WriteAtomically((out / (name + ".csv")).string(), csv[i]);
    KalibrImu k;
    k.rostopic = "/" + name;
    k.update_rate_hz = UpdateRateHz(imu);
    k.gyroscope_noise_density = imu.gyroscope_noise_density;
    k.gyroscope_random_walk = imu.gyroscope_random_walk;
    k.accelerometer_noise_density = imu.accelerometer_noise_density;
    k.accelerometer_random_walk = imu.accelerometer_random_walk;
    WriteAtomically((out / (name + ".yaml")).string(), KalibrImuInputYaml(k));
    s.imu_files.push_back((out / (name + ".csv")).string());
    s.imu_rows.push_back(static_cast<int>(imu.t_ns.size()));
  }
  for (int c = 0;; ++c) {
    const std::string cam = "cam" + std::to_string(c);
    const fs::path frames = fs::path(dataset_dir) / "mav0" / cam / "data";
    if (!fs::is_directory(frames)) break;
    const int n = CopyFrames(frames, out / cam);
    if (n == 0) continue;
    s.cameras.push_back(cam);
    s.frames.push_back(n);
  }
  return s;
}

}  // namespace bacsim::data
