// Result files: round trips, atomic writes, and clear errors on malformed input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <thread>
#include <vector>
#include <fstream>
#include <sstream>
#include <string>

#include "bacsim/results/results.h"
#include "bacsim/core/text_io.h"
#include "synthetic.h"
#include "common/temp_path.h"

namespace bacsim::results {
namespace {

namespace fs = std::filesystem;

class ResultsIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testutil::TempPath("bacsim_results_io_" +
                              std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  void Write(const std::string& name, const std::string& text) const { std::ofstream(Path(name)) << text; }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // The message of the exception fn throws (runtime_error on reading, invalid_argument on writing
  // what must not be written), or "" when it does not throw.
  template <typename Fn>
  static std::string ErrorOf(Fn fn) {
    try {
      fn();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(ResultsIoTest, RoundTripIsExactAndGivesTheSameSummary) {
  auto tracks = testing::MakeSyntheticTracks(12, 21, 2);
  tracks[1].bac_condition = std::numeric_limits<double>::infinity();
  tracks[13].exclusion_reason = "reason with \"quotes\", and a comma";
  WriteResultFolder(dir_.string(), tracks);
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().extension(), ".csv") << "left behind: " << entry.path();
  }
  const std::vector<TrackScores> back = ReadResultFolder(dir_.string());
  ASSERT_EQ(back.size(), tracks.size());
  for (size_t i = 0; i < tracks.size(); ++i) {
    EXPECT_EQ(back[i].track, tracks[i].track);
    EXPECT_EQ(back[i].excluded, tracks[i].excluded);
    EXPECT_EQ(back[i].exclusion_reason, tracks[i].exclusion_reason);
    EXPECT_EQ(back[i].horizons_s, tracks[i].horizons_s);
    EXPECT_EQ(back[i].angle_rad, tracks[i].angle_rad);  // bit-exact doubles
    EXPECT_EQ(back[i].bac_imu, tracks[i].bac_imu);
    EXPECT_EQ(back[i].oracle_imu, tracks[i].oracle_imu);
    EXPECT_EQ(back[i].bac_fallback, tracks[i].bac_fallback);
    if (!tracks[i].excluded) {
      EXPECT_EQ(back[i].bac_condition, tracks[i].bac_condition);
    }
  }
  SummaryOptions o;
  o.bootstrap = 300;
  const ExperimentSummary a = ComputeSummary(tracks, o), b = ComputeSummary(back, o);
  EXPECT_EQ(a.Find("bac")->horizons[10].improvement_ci.lo, b.Find("bac")->horizons[10].improvement_ci.lo);
  EXPECT_DOUBLE_EQ(a.Find("bac")->better_up_to_s, 1.5);
  EXPECT_EQ(a.Find("bac")->better_up_to_s, b.Find("bac")->better_up_to_s);
}

TEST_F(ResultsIoTest, TracksCsvLayout) {
  TrackScores t;
  t.track = 3;
  t.horizons_s = {0.0, 0.5};
  t.angle_rad["ave"] = {0.0, 0.001};
  WriteTracksCsv(Path("tracks.csv"), {t});
  EXPECT_EQ(Slurp(Path("tracks.csv")),
            "track,method,horizon_s,angle_rad,stage_b_chi2_dof\n3,ave,0,0,\n3,ave,0.5,0.001,\n");  // no chi2: empty
  t.stage_b_chi2_dof = 0.25;
  WriteTracksCsv(Path("tracks.csv"), {t});
  EXPECT_EQ(Slurp(Path("tracks.csv")),
            "track,method,horizon_s,angle_rad,stage_b_chi2_dof\n3,ave,0,0,0.25\n3,ave,0.5,0.001,0.25\n");
  WriteAxisChoiceCsv(Path("axis_choice.csv"), {t});
  EXPECT_EQ(Slurp(Path("axis_choice.csv")),
            "track,axis,bac_imu,oracle_imu,fallback,condition\n3,x,-1,-1,0,\n"
            "3,y,-1,-1,0,\n3,z,-1,-1,0,\n");  // no BAC choice: an empty condition, never "nan"
}

// Issue 23, point 3: no "nan" in any result file. A non-finite angle, horizon or value is refused
// by the writer naming file and place (a method that cannot be scored goes to
// method_failures.csv instead); the readers refuse one too; an empty condition (or "nan", as older
// folders wrote it) reads back as no choice.
TEST_F(ResultsIoTest, NoNanIsWrittenOrRead) {
  TrackScores t;
  t.track = 2;
  t.horizons_s = {0.0, 0.5};
  t.angle_rad["ave"] = {0.0, 0.001};
  t.angle_rad["bac"] = {0.0, std::numeric_limits<double>::quiet_NaN()};
  const std::string nan_angle = ErrorOf([&] { WriteTracksCsv(Path("tracks.csv"), {t}); });
  EXPECT_NE(nan_angle.find("tracks.csv: track 2, method 'bac', horizon 1: angle_rad is nan"), std::string::npos)
      << nan_angle;
  EXPECT_FALSE(fs::exists(Path("tracks.csv")));
  t.angle_rad["bac"] = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_NE(ErrorOf([&] { WriteTracksCsv(Path("tracks.csv"), {t}); }).find("angle_rad is inf"), std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              WriteTypicalTrackCsv(Path("typical.csv"),
                                   {{1.0, "open_loop", "bac_angle", std::numeric_limits<double>::quiet_NaN()}});
            }).find("typical.csv: series 'bac_angle' at 1 s: value is nan"),
            std::string::npos);

  Write("n.csv", "track,method,horizon_s,angle_rad\n0,ave,0,0\n0,ave,0.5,nan\n");
  EXPECT_NE(ErrorOf([&] { ReadTracksCsv(Path("n.csv")); }).find("n.csv:3: column angle_rad: 'nan' is not a finite"),
            std::string::npos);

  t.angle_rad.erase("bac");
  WriteAxisChoiceCsv(Path("axis_choice.csv"), {t});
  EXPECT_EQ(Slurp(Path("axis_choice.csv")).find("nan"), std::string::npos);
  std::vector<TrackScores> back = {t};
  back[0].bac_condition = 1.0;
  ReadAxisChoiceCsv(Path("axis_choice.csv"), &back);
  EXPECT_TRUE(std::isnan(back[0].bac_condition));
  Write("old.csv",
        "track,axis,bac_imu,oracle_imu,fallback,condition\n2,x,-1,-1,0,nan\n2,y,-1,-1,0,nan\n"
        "2,z,-1,-1,0,nan\n");
  back[0].bac_condition = 1.0;
  ReadAxisChoiceCsv(Path("old.csv"), &back);
  EXPECT_TRUE(std::isnan(back[0].bac_condition));
}

TEST_F(ResultsIoTest, MalformedFilesNameFileAndLine) {
  const std::string missing = ErrorOf([&] { ReadTracksCsv(Path("nope.csv")); });
  EXPECT_NE(missing.find("nope.csv"), std::string::npos) << missing;

  Write("h.csv", "track,method,horizon,angle_rad\n");
  const std::string header = ErrorOf([&] { ReadTracksCsv(Path("h.csv")); });
  EXPECT_NE(header.find("h.csv:1: header"), std::string::npos) << header;

  Write("n.csv", "track,method,horizon_s,angle_rad\n0,ave,0,0\n0,ave,0.5,abc\n");
  const std::string number = ErrorOf([&] { ReadTracksCsv(Path("n.csv")); });
  EXPECT_NE(number.find("n.csv:3: column angle_rad: 'abc' is not a number"), std::string::npos) << number;

  Write("f.csv", "track,method,horizon_s,angle_rad\n0,ave,0\n");
  EXPECT_NE(ErrorOf([&] { ReadTracksCsv(Path("f.csv")); }).find("f.csv:2: expected 4 columns, got 3"),
            std::string::npos);

  Write("o.csv", "track,method,horizon_s,angle_rad\n0,ave,0.5,0\n0,ave,0.5,0\n");
  EXPECT_NE(ErrorOf([&] { ReadTracksCsv(Path("o.csv")); }).find("not increasing"), std::string::npos);

  Write("g.csv", "track,method,horizon_s,angle_rad\n0,ave,0,0\n0,ave,1,0\n0,bac,0,0\n");
  EXPECT_NE(ErrorOf([&] { ReadTracksCsv(Path("g.csv")); }).find("different horizon grid"), std::string::npos);

  std::vector<TrackScores> tracks;
  Write("a.csv", "track,axis,bac_imu,oracle_imu,fallback,condition\n0,x,0,0,0,1\n0,w,0,0,0,1\n");
  EXPECT_NE(ErrorOf([&] { ReadAxisChoiceCsv(Path("a.csv"), &tracks); }).find("a.csv:3: column axis"),
            std::string::npos);
  Write("b.csv", "track,axis,bac_imu,oracle_imu,fallback,condition\n0,x,0,0,0,1\n0,y,0,0,0,1\n");
  EXPECT_NE(ErrorOf([&] { ReadAxisChoiceCsv(Path("b.csv"), &tracks); }).find("all of the axes"), std::string::npos);
  Write("q.csv", "track,reason\n1,\"unclosed\n");
  EXPECT_NE(ErrorOf([&] { ReadExclusionsCsv(Path("q.csv"), &tracks); }).find("q.csv:2: unclosed"), std::string::npos);
}

TEST_F(ResultsIoTest, SummaryJsonHasTheKeysAndNullForNonFinite) {
  const auto tracks = testing::MakeSyntheticTracks(10, 4, 1);
  SummaryOptions o;
  o.bootstrap = 200;
  WriteSummaryJson(Path("summary.json"), ComputeSummary(tracks, o),
                   {{"scenario", "synthetic \"test\""}, {"seed", "4"}});
  const std::string json = Slurp(Path("summary.json"));
  for (const char* key :
       {"\"format\": \"bacsim-summary\"", "\"metadata\"", "\"scenario\": \"synthetic \\\"test\\\"\"", "\"methods\"",
        "\"improvement_ci\"", "\"p_holm\"", "\"verdict\"", "\"axis_usage\"", "\"agreement\"", "\"excluded_list\"",
        "\"better_up_to_s\"", "\"improvement_pct\": null", "\"verdict_withheld\": []"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(json.find("nan"), std::string::npos);
  EXPECT_EQ(json.find("inf"), std::string::npos);
  EXPECT_FALSE(fs::exists(Path("summary.json.tmp")));
}

TEST_F(ResultsIoTest, UnwritablePathThrowsNamingIt) {
  Write("plain_file", "x");
  const std::string msg = ErrorOf([&] { WriteTracksCsv(Path("plain_file") + "/sub/tracks.csv", {}); });
  EXPECT_NE(msg.find("plain_file"), std::string::npos) << msg;
}

// Every writer used the same <file>.tmp: two resumes of one folder (or two threads) writing the
// same file collided (one renamed the other's half-written temporary, or found none).
TEST_F(ResultsIoTest, ConcurrentAtomicWritersNeverCollide) {
  const std::string target = Path("shared.txt");
  std::vector<std::string> texts;
  for (int w = 0; w < 8; ++w) texts.push_back(std::string(20000 + w, static_cast<char>('a' + w)));
  std::vector<std::string> errors(texts.size());
  std::vector<std::thread> pool;
  for (size_t w = 0; w < texts.size(); ++w)
    pool.emplace_back([&, w] {
      try {
        for (int k = 0; k < 40; ++k) core::WriteAtomically(target, texts[w]);
      } catch (const std::exception& e) {
        errors[w] = e.what();
      }
    });
  for (auto& t : pool) t.join();
  for (const auto& e : errors) EXPECT_EQ(e, "");
  const std::string got = core::ReadTextFile(target);
  EXPECT_NE(std::find(texts.begin(), texts.end(), got), texts.end()) << "torn file of " << got.size() << " bytes";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "shared.txt");
  }
  EXPECT_EQ(files, 1);  // no temporary left behind
}

TEST_F(ResultsIoTest, FailedAtomicWriteLeavesNoTemporary) {
  fs::create_directories(Path("a_folder/inside"));
  const std::string msg = ErrorOf([&] { core::WriteAtomically(Path("a_folder"), "text"); });
  // Refused before a temporary is made (it used to fail at the rename, the temporary removed).
  EXPECT_NE(msg.find(Path("a_folder") + ": not a regular file (a folder)"), std::string::npos) << msg;
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// Reading /dev/zero never ended; a folder gave "basic_filebuf::underflow" naming no file.
TEST_F(ResultsIoTest, ReadsAreBoundedAndNameTheFile) {
  EXPECT_EQ(ErrorOf([] { core::ReadTextFile("/dev/zero"); }), "/dev/zero: not a regular file (a character device)");
  EXPECT_EQ(ErrorOf([&] { core::ReadTextFile(dir_.string()); }), dir_.string() + ": not a regular file (a folder)");
  Write("ten", "0123456789");
  EXPECT_EQ(core::ReadTextFile(Path("ten"), 10), "0123456789");
  EXPECT_EQ(ErrorOf([&] { core::ReadTextFile(Path("ten"), 9); }),
            Path("ten") + ": 10 bytes, more than the 9 bytes this file may have");
  EXPECT_NE(ErrorOf([&] { core::ReadTextFile(Path("missing")); }).find(Path("missing") + ": cannot read: No such file"),
            std::string::npos);
}

}  // namespace
}  // namespace bacsim::results
