// The recording formats behind one interface (recording_source.h): each built-in format read
// through the lookup and detection from a folder written in its shape, the detection order and
// its errors (none detected, an unknown --format name), and the registry's refusals.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bacsim/data/recording_source.h"
#include "recording_source_fixture.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Every IMU sample and reference row the same, bit for bit.
void ExpectSameMeasurements(const Recording& a, const Recording& b) {
  ASSERT_EQ(a.imus.size(), b.imus.size());
  EXPECT_EQ(a.epoch_ns, b.epoch_ns);
  for (size_t i = 0; i < a.imus.size(); ++i) {
    EXPECT_EQ(a.imus[i].t_ns, b.imus[i].t_ns);
    ASSERT_EQ(a.imus[i].gyro.w.size(), b.imus[i].gyro.w.size());
    for (size_t k = 0; k < a.imus[i].gyro.w.size(); ++k) ASSERT_EQ(a.imus[i].gyro.w[k], b.imus[i].gyro.w[k]);
  }
  EXPECT_EQ(a.reference.source, b.reference.source);
  EXPECT_EQ(a.reference.t_s, b.reference.t_s);
  EXPECT_EQ(a.ground_truth.t_s, b.ground_truth.t_s);
}

class RecordingSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshFolder(::testing::UnitTest::GetInstance()->current_test_info()->name());
    track_ = testing::WriteSimulatedDataset(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  Track track_;
};

TEST_F(RecordingSourceTest, BacsimDatasetIsDetectedAsBacsimWithItsTruth) {
  const RecordingSource& s = DetectRecordingSource(dir_.string());
  EXPECT_EQ(s.Name(), "bacsim");
  EXPECT_EQ(&RecordingSourceFor(dir_.string(), kAutoFormat), &s);
  ASSERT_TRUE(s.HasSimulation());
  // The measurements are what the EuRoC reader reads; the truth is what ReadDataset reads.
  ExpectSameMeasurements(s.Read(dir_.string()), ReadRecording(dir_.string()));
  const Dataset d = s.Simulation(dir_.string());
  EXPECT_EQ(d.seed, 7u);
  ASSERT_EQ(d.track.NumImus(), track_.NumImus());
  ASSERT_EQ(d.track.NumImuSamples(), track_.NumImuSamples());
  EXPECT_EQ(d.track.w_meas.w, ReadDataset(dir_.string()).track.w_meas.w);
  EXPECT_NEAR((d.track.w_meas.w - track_.w_meas.w).cwiseAbs().maxCoeff(), 0.0, 1e-15);
  // Named, the euroc format reads the same folder as a plain recording, without the truth.
  const RecordingSource& e = FindRecordingSource("euroc");
  EXPECT_TRUE(e.Detects(dir_.string()));
  EXPECT_FALSE(e.HasSimulation());
  ExpectSameMeasurements(ReadRecordingAs(dir_.string(), "euroc"), ReadRecordingAs(dir_.string()));
  const std::string m = ErrorOf([&] { e.Simulation(dir_.string()); });
  EXPECT_NE(m.find("the euroc format holds no simulator truth"), std::string::npos) << m;
}

TEST_F(RecordingSourceTest, PlainRecordingIsDetectedAsEuroc) {
  fs::remove(dir_ / "mav0" / "bacsim_truth.yaml");
  const RecordingSource& s = DetectRecordingSource(dir_.string());
  EXPECT_EQ(s.Name(), "euroc");
  EXPECT_FALSE(s.HasSimulation());
  const Recording r = ReadRecordingAs(dir_.string());
  ExpectSameMeasurements(r, ReadRecording(dir_.string()));
  EXPECT_EQ(r.imus.size(), 3u);
  EXPECT_EQ(r.reference.source, "attitude0");
  // Forced, the bacsim format's reader names what is missing.
  const std::string m = ErrorOf([&] { FindRecordingSource("bacsim").Simulation(dir_.string()); });
  EXPECT_NE(m.find("bacsim_truth.yaml' is missing"), std::string::npos) << m;
}

TEST_F(RecordingSourceTest, ATruthFileThatIsAFolderIsDetectedAndTheReaderNamesIt) {
  fs::remove(dir_ / "mav0" / "bacsim_truth.yaml");
  fs::create_directory(dir_ / "mav0" / "bacsim_truth.yaml");
  EXPECT_EQ(DetectRecordingSource(dir_.string()).Name(), "bacsim");
  const std::string m = ErrorOf([&] { DetectRecordingSource(dir_.string()).Simulation(dir_.string()); });
  EXPECT_NE(m.find("not a regular file (a folder)"), std::string::npos) << m;
}

TEST(RecordingSource, NoFormatDetectedNamesThePathAndEveryFormatTried) {
  const fs::path dir = testing::FreshFolder("none");
  fs::create_directories(dir / "cam0");
  const std::string m = ErrorOf([&] { ReadRecordingAs(dir.string()); });
  EXPECT_NE(m.find(dir.string() + ": no recording format detects it"), std::string::npos) << m;
  EXPECT_NE(m.find("\n  bacsim: "), std::string::npos) << m;
  EXPECT_NE(m.find("\n  euroc: "), std::string::npos) << m;
  EXPECT_LT(m.find("\n  bacsim: "), m.find("\n  euroc: ")) << m;  // in detection order
  EXPECT_NE(m.find("DIR/mav0/"), std::string::npos) << m;         // what each looks for
  fs::remove_all(dir);
  // A path that does not exist: the same error, no exception from the file system.
  EXPECT_NE(ErrorOf([] { DetectRecordingSource("/nonexistent/bacsim_format"); }).find("no recording format detects"),
            std::string::npos);
}

TEST(RecordingSource, UnknownFormatListsTheKnownOnes) {
  const std::string m = ErrorOf([] { RecordingSourceFor("/tmp", "tum"); });
  EXPECT_NE(m.find("--format 'tum': unknown recording format; known: auto (by detection), bacsim, euroc"),
            std::string::npos)
      << m;
  EXPECT_EQ(FindRecordingSource("bacsim").Refines(), "euroc");
  EXPECT_EQ(FindRecordingSource("euroc").Refines(), "");
}

TEST(RecordingSource, BuiltInsComeFirstInDetectionOrder) {
  const auto all = RecordingSources();
  ASSERT_GE(all.size(), 2u);
  EXPECT_EQ(all[0]->Name(), "bacsim");
  EXPECT_EQ(all[1]->Name(), "euroc");
  EXPECT_EQ(RecordingFormatNames().rfind("bacsim, euroc", 0), 0u) << RecordingFormatNames();
}

// A source registered twice, as "auto" or without a name is refused.
class NamedSource : public RecordingSource {
 public:
  explicit NamedSource(std::string name) : name_(std::move(name)) {}
  std::string Name() const override { return name_; }
  std::string Description() const override { return "a name only"; }
  bool Detects(const std::string&) const override { return false; }
  Recording Read(const std::string&) const override { return {}; }

 private:
  std::string name_;
};

TEST(RecordingSource, RegistryRefusesBadAndDuplicateNames) {
  for (const char* bad : {"euroc", "auto", "", "two words"}) {
    const std::string m = ErrorOf([&] { RegisterRecordingSource(99, std::make_shared<NamedSource>(bad)); });
    EXPECT_NE(m.find("RegisterRecordingSource"), std::string::npos) << bad << ": " << m;
  }
  EXPECT_EQ(ErrorOf([] { RegisterRecordingSource(99, nullptr); }), "RegisterRecordingSource: no source given");
}

}  // namespace
}  // namespace bacsim::data
