// Where the shipped data is found (data_dir.h): from the test program's own place in the build
// tree, from $BACSIM_DATA_DIR, and the places listed when it is nowhere.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

#include "bacsim/data/data_dir.h"

namespace bacsim::data {
namespace {
namespace fs = std::filesystem;

// Unsets BACSIM_DATA_DIR for a test and restores it after.
class DataDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* v = std::getenv("BACSIM_DATA_DIR")) saved_ = v, had_ = true;
    unsetenv("BACSIM_DATA_DIR");
  }
  void TearDown() override {
    if (had_)
      setenv("BACSIM_DATA_DIR", saved_.c_str(), 1);
    else
      unsetenv("BACSIM_DATA_DIR");
  }
  std::string saved_;
  bool had_ = false;
};

TEST_F(DataDirTest, TheBuildTreesShareFolderTwoLevelsAboveATestProgram) {
  // This program is <build>/tests/data/test_data_dir: the data folder is <build>/share/bacsim.
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  const fs::path expected = exe.parent_path().parent_path().parent_path() / "share" / "bacsim";
  std::string looked;
  const std::string dir = FindDataDir("scenarios/paper.yaml", &looked);
  EXPECT_EQ(fs::path(dir), expected) << looked;
  EXPECT_TRUE(fs::exists(fs::path(dir) / "models" / "bacsim_rig.xml"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "report" / "make_report.py"));
  // The first place tried is next to the program's own folder.
  EXPECT_EQ(looked.find((exe.parent_path().parent_path() / "share" / "bacsim" / "scenarios/paper.yaml").string()), 0u)
      << looked;
}

TEST_F(DataDirTest, NowhereListsTheThreePlacesTried) {
  std::string looked;
  EXPECT_EQ(FindDataDir("no_such_file.yaml", &looked), "");
  size_t n = 0;
  for (size_t at = looked.find("no_such_file.yaml"); at != std::string::npos;
       at = looked.find("no_such_file.yaml", at + 1))
    ++n;
  EXPECT_EQ(n, 3u) << looked;
}

TEST_F(DataDirTest, TheEnvironmentOverridesEvenWhenItLacksTheFile) {
  setenv("BACSIM_DATA_DIR", "/somewhere/else", 1);
  std::string looked;
  EXPECT_EQ(FindDataDir("scenarios", &looked), "/somewhere/else");
  EXPECT_NE(looked.find("$BACSIM_DATA_DIR = /somewhere/else"), std::string::npos) << looked;
}

}  // namespace
}  // namespace bacsim::data
