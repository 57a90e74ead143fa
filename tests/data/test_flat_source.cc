// The extension point of the recording formats (recording_source.h): a format defined in this
// file alone registers itself and is found by name and by detection beside the built-ins, and a
// path that it and a built-in both detect is ambiguous, naming both.
//
// The `flat` format: a folder of gyro logs imu0.csv, imu1.csv, ... (any CSV ReadGyroCsv reads) and
// an orientation log attitude.csv (any layout ReadAttitudeCsv reads); detected by DIR/imu0.csv.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "bacsim/data/recording_source.h"
#include "recording_source_fixture.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

class FlatSource : public RecordingSource {
 public:
  std::string Name() const override { return "flat"; }
  std::string Description() const override {
    return "gyro logs DIR/imuK.csv and DIR/attitude.csv (detected by DIR/imu0.csv)";
  }
  bool Detects(const std::string& path) const override {
    std::error_code ec;
    return fs::is_regular_file(fs::path(path) / "imu0.csv", ec);
  }
  Recording Read(const std::string& path) const override {
    Recording rec;
    rec.dir = path;
    double t0 = 0.0;
    for (int k = 0; fs::exists(fs::path(path) / ("imu" + std::to_string(k) + ".csv")); ++k) {
      RecordedImu imu;
      imu.name = "imu" + std::to_string(k);
      imu.file = (fs::path(path) / (imu.name + ".csv")).string();
      imu.gyro = ReadGyroCsv(imu.file, &imu.counts);
      if (k == 0) {
        t0 = imu.gyro.t_s.front();
        rec.epoch_ns = std::llround(t0 * 1e9);
      }
      for (double& t : imu.gyro.t_s) t -= t0;
      rec.imus.push_back(std::move(imu));
    }
    rec.reference = ReadAttitudeCsv((fs::path(path) / "attitude.csv").string());
    for (double& t : rec.reference.t_s) t -= t0;
    return rec;
  }
};

const bool kRegistered = RegisterRecordingSource(30, std::make_shared<FlatSource>());

// A flat folder holding the logs of a simulated dataset.
fs::path WriteFlat(const fs::path& euroc, const fs::path& flat) {
  fs::create_directories(flat);
  for (int k = 0; k < 3; ++k)
    fs::copy_file(euroc / "mav0" / ("imu" + std::to_string(k)) / "data.csv",
                  flat / ("imu" + std::to_string(k) + ".csv"));
  fs::copy_file(euroc / "mav0" / "attitude0" / "data.csv", flat / "attitude.csv");
  return flat;
}

TEST(FlatRecordingSource, RegistersFromItsOwnFileAndIsDetected) {
  ASSERT_TRUE(kRegistered);
  EXPECT_EQ(FindRecordingSource("flat").Name(), "flat");
  EXPECT_EQ(RecordingFormatNames(), "bacsim, euroc, flat");  // rank 30: after the built-ins
  const fs::path dir = testing::FreshFolder("flat");
  testing::WriteSimulatedDataset(dir / "sim");
  const fs::path flat = WriteFlat(dir / "sim", dir / "flat");
  EXPECT_EQ(DetectRecordingSource(flat.string()).Name(), "flat");
  EXPECT_EQ(DetectRecordingSource((dir / "sim").string()).Name(), "bacsim");  // the built-ins still win theirs
  // Read through the lookup, the same rates and stamps as the EuRoC reader's of the same files.
  const Recording f = ReadRecordingAs(flat.string());
  const Recording e = ReadRecordingAs((dir / "sim").string(), "euroc");
  ASSERT_EQ(f.imus.size(), e.imus.size());
  for (size_t i = 0; i < f.imus.size(); ++i) {
    ASSERT_EQ(f.imus[i].gyro.w.size(), e.imus[i].gyro.w.size());
    for (size_t k = 0; k < f.imus[i].gyro.w.size(); ++k) {
      ASSERT_EQ(f.imus[i].gyro.w[k], e.imus[i].gyro.w[k]);
      ASSERT_NEAR(f.imus[i].gyro.t_s[k], e.imus[i].gyro.t_s[k], 1e-6);  // seconds near 1.7e9 s: ~0.2 us steps
    }
  }
  ASSERT_EQ(f.reference.R_w_m.size(), e.reference.R_w_m.size());
  EXPECT_EQ(f.reference.layout, "attitude");  // t, q_w, q_x, q_y, q_z: the fixture writes no covariance
  for (size_t j = 0; j < f.reference.R_w_m.size(); ++j) ASSERT_EQ(f.reference.R_w_m[j], e.reference.R_w_m[j]);
  fs::remove_all(dir);
}

TEST(FlatRecordingSource, AFolderTwoFormatsDetectIsAmbiguous) {
  const fs::path dir = testing::FreshFolder("flat_ambiguous");
  testing::WriteSimulatedDataset(dir);
  fs::remove(dir / "mav0" / "bacsim_truth.yaml");  // a plain EuRoC folder ...
  WriteFlat(dir, dir / "tmp");                     // ... that also holds imu0.csv
  fs::rename(dir / "tmp" / "imu0.csv", dir / "imu0.csv");
  std::string m;
  try {
    DetectRecordingSource(dir.string());
  } catch (const std::invalid_argument& e) {
    m = e.what();
  }
  EXPECT_NE(m.find(dir.string() + ": ambiguous recording format: euroc, flat all detect it (pass --format NAME)"),
            std::string::npos)
      << m;
  // Named, either reads.
  EXPECT_EQ(ReadRecordingAs(dir.string(), "euroc").imus.size(), 3u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace bacsim::data
