// The reference weighting's protocol key (scenario), and stage B's chi2/dof per track: its column
// of tracks.csv (written, read back, older files of four columns still read) and the run's median
// with its warning outside [0.5, 2] (StageBFitOf).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "bacsim/results/results.h"
#include "bacsim/scenario/scenario.h"
#include "common/temp_path.h"

namespace bacsim::results {
namespace {

namespace fs = std::filesystem;

std::string Temp(const std::string& name) {
  const fs::path dir = testutil::TempPath("bacsim_test_stage_b_fit");
  fs::create_directories(dir);
  return (dir / name).string();
}

TrackScores Track(int k, double chi2, bool excluded = false) {
  TrackScores t;
  t.track = k;
  t.horizons_s = {0.0, 0.5};
  t.angle_rad["ave"] = {0.0, 0.002};
  t.angle_rad["bac"] = {0.0, 0.001};
  t.stage_b_chi2_dof = chi2;
  t.excluded = excluded;
  return t;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

const char* const kRig = "name: t\nimus:\n  - {name: a}\n  - {name: b}\n";

std::string LoadError(const std::string& name, const std::string& text) {
  const std::string path = Temp(name);
  std::ofstream(path) << text;
  try {
    scenario::LoadScenario(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ReferenceWeightingKey, ParsedWrittenBackAndCheckedAtItsLine) {
  for (auto w : fusion::kReferenceWeightings) {
    const std::string path = Temp(std::string("w_") + fusion::ToString(w) + ".yaml");
    std::ofstream(path) << kRig << "protocol:\n  reference_weighting: " << fusion::ToString(w) << "\n";
    const scenario::Scenario sc = scenario::LoadScenario(path);
    EXPECT_EQ(sc.protocol.reference_weighting, w);
    EXPECT_NE(
        scenario::ResolvedScenarioYaml(sc).find(std::string("reference_weighting: \"") + fusion::ToString(w) + "\""),
        std::string::npos);
  }
  const std::string path = Temp("w_default.yaml");
  std::ofstream(path) << kRig;
  EXPECT_EQ(scenario::LoadScenario(path).protocol.reference_weighting, fusion::kDefaultReferenceWeighting);
  const std::string m = LoadError("w_bad.yaml", std::string(kRig) + "protocol:\n  reference_weighting: covariance\n");
  EXPECT_NE(m.find("w_bad.yaml:6: 'protocol.reference_weighting': must be one of fixed, stated, rescaled, got "
                   "'covariance'"),
            std::string::npos)
      << m;
}

TEST(StageBFit, TracksCsvColumnRoundTrips) {
  const std::string path = Temp("tracks.csv");
  WriteTracksCsv(path, {Track(0, 0.4123456789), Track(1, std::nan("")), Track(2, 3.5)});
  const auto back = ReadTracksCsv(path);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].stage_b_chi2_dof, 0.4123456789);  // exact
  EXPECT_TRUE(std::isnan(back[1].stage_b_chi2_dof));  // unknown stays unknown
  EXPECT_EQ(back[2].stage_b_chi2_dof, 3.5);
}

TEST(StageBFit, OlderTracksCsvWithoutTheColumnIsRead) {
  const std::string path = Temp("old_tracks.csv");
  std::ofstream(path) << "track,method,horizon_s,angle_rad\n0,ave,0,0\n0,ave,0.5,0.001\n";
  const auto back = ReadTracksCsv(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].angle_rad.at("ave")[1], 0.001);
  EXPECT_TRUE(std::isnan(back[0].stage_b_chi2_dof));
}

TEST(StageBFit, BadColumnValuesAreRefusedNamingTheLine) {
  const std::string path = Temp("bad_tracks.csv");
  std::ofstream(path) << "track,method,horizon_s,angle_rad,stage_b_chi2_dof\n0,ave,0,0,1.5\n0,ave,0.5,0.001,abc\n";
  std::string m = ErrorOf([&] { ReadTracksCsv(path); });
  EXPECT_NE(m.find("bad_tracks.csv:3: column stage_b_chi2_dof: 'abc'"), std::string::npos) << m;
  std::ofstream(path) << "track,method,horizon_s,angle_rad,stage_b_chi2_dof\n0,ave,0,0,1.5\n0,ave,0.5,0.001,1.75\n";
  m = ErrorOf([&] { ReadTracksCsv(path); });
  EXPECT_NE(m.find("bad_tracks.csv:3: column stage_b_chi2_dof"), std::string::npos) << m;
  EXPECT_NE(m.find("track 0 has two values (1.5 and 1.75)"), std::string::npos) << m;
  std::ofstream(path) << "track,method,horizon_s,angle_rad,chi2\n0,ave,0,0,1.5\n";
  EXPECT_NE(ErrorOf([&] { ReadTracksCsv(path); }).find("header"), std::string::npos);
}

TEST(StageBFit, MedianOverIncludedTracksAndItsWarning) {
  // Median of 0.4, 0.6, 0.8, 1.0 (the excluded 50 and the unknown left out) = 0.7: no warning.
  StageBFit fit = StageBFitOf(
      {Track(0, 0.4), Track(1, 0.6), Track(2, 0.8), Track(3, 1.0), Track(4, 50.0, true), Track(5, std::nan(""))},
      "stated");
  EXPECT_EQ(fit.tracks, 4);
  EXPECT_DOUBLE_EQ(fit.median, 0.7);
  EXPECT_DOUBLE_EQ(fit.q25, 0.55);
  EXPECT_DOUBLE_EQ(fit.q75, 0.85);
  EXPECT_EQ(fit.Text(), "median 0.7 (IQR 0.55-0.85) over 4 tracks");
  EXPECT_EQ(fit.warning, "");
  // Above the band.
  fit = StageBFitOf({Track(0, 3.0), Track(1, 3.5), Track(2, 4.0)}, "stated");
  EXPECT_DOUBLE_EQ(fit.median, 3.5);
  EXPECT_NE(fit.warning.find("stage B's chi2/dof has median 3.5 (IQR 3.25-3.75) over 3 tracks, outside [0.5, 2] "
                             "with reference weighting 'stated'"),
            std::string::npos)
      << fit.warning;
  EXPECT_NE(fit.warning.find("larger than"), std::string::npos);
  // Below it.
  fit = StageBFitOf({Track(0, 0.1), Track(1, 0.2)}, "stated");
  EXPECT_NE(fit.warning.find("outside [0.5, 2] with reference weighting 'stated'"), std::string::npos);
  EXPECT_NE(fit.warning.find("smaller than"), std::string::npos);
  EXPECT_EQ(fit.note, "");
  // Below it with the fixed weighting: its sigma is a choice, a note and no warning; above, a warning.
  fit = StageBFitOf({Track(0, 0.1), Track(1, 0.2)}, "fixed");
  EXPECT_EQ(fit.warning, "");
  EXPECT_NE(fit.note.find("the fixed sigma is larger than the references' error"), std::string::npos);
  EXPECT_NE(StageBFitOf({Track(0, 3.0)}, "fixed").warning.find("with reference weighting 'fixed'"), std::string::npos);
  // The band's edges are inside.
  EXPECT_EQ(StageBFitOf({Track(0, kStageBChi2Low)}, "x").warning, "");
  EXPECT_EQ(StageBFitOf({Track(0, kStageBChi2High)}, "x").warning, "");
  // No value: nothing said.
  fit = StageBFitOf({Track(0, std::nan(""))}, "x");
  EXPECT_EQ(fit.tracks, 0);
  EXPECT_EQ(fit.Text(), "");
  EXPECT_EQ(fit.warning, "");
}

}  // namespace
}  // namespace bacsim::results
