// A sweep's grid without the simulator: --set parsing and its errors, the grid's order and strict
// validation, the systematic_scale factor, and the checks SummarizeSweep makes of a sweep folder
// before it reads a point (sweep_grid.h). The sweeps themselves run in tests/experiments.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "bacsim/core/text_io.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/results/sweep_grid.h"
#include "common/message_of.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace fs = std::filesystem;
using bacsim::testutil::MessageOf;

namespace {

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bacsim_test_sweep_grid_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(SweepGrid, ParsesKeyAndValues) {
  const brs::SweepAxis a = brs::ParseSweepAxis("protocol.bac_window=10, 30,90");
  EXPECT_EQ(a.key, "protocol.bac_window");
  EXPECT_EQ(a.values, (std::vector<std::string>{"10", "30", "90"}));
  EXPECT_EQ(brs::ParseSweepAxis("systematic_scale=0").values, std::vector<std::string>{"0"});

  std::string e = MessageOf([] { brs::ParseSweepAxis("protocol.bac_window"); });
  EXPECT_NE(e.find("'='"), std::string::npos) << e;
  e = MessageOf([] { brs::ParseSweepAxis("protocol.bac_window="); });
  EXPECT_NE(e.find("'protocol.bac_window' has no values"), std::string::npos) << e;
  e = MessageOf([] { brs::ParseSweepAxis("protocol.bac_window=10,,30"); });
  EXPECT_NE(e.find("empty value"), std::string::npos) << e;
  e = MessageOf([] { brs::ParseSweepAxis("=10"); });
  EXPECT_NE(e.find("the key before '=' is empty"), std::string::npos) << e;
  e = MessageOf([] { brs::ParseSweepAxis("protocol..x=1"); });
  EXPECT_NE(e.find("'protocol..x' is not a dotted path of names"), std::string::npos) << e;
  e = MessageOf([] { brs::ParseSweepAxis("imus.scale_error=1"); });
  EXPECT_NE(e.find("systematic_scale"), std::string::npos) << e;
}

TEST(SweepGrid, CartesianProductFirstKeySlowest) {
  const std::vector<brs::SweepAxis> axes = {{"a", {"1", "2"}}, {"b", {"x", "y", "z"}}};
  const auto rows = brs::CartesianProduct(axes);
  const std::vector<std::vector<std::string>> want = {{"1", "x"}, {"1", "y"}, {"1", "z"},
                                                      {"2", "x"}, {"2", "y"}, {"2", "z"}};
  EXPECT_EQ(rows, want);
  EXPECT_TRUE(brs::CartesianProduct({}).empty());
}

TEST(SweepGrid, GridAppliesEveryValueAndNamesItsPoints) {
  const std::string paper = bsc::FindScenarioFile("paper");
  const auto grid = brs::BuildSweepGrid(
      paper,
      {brs::ParseSweepAxis("camera.synthetic_noise_deg=0.01,0.2"), brs::ParseSweepAxis("protocol.bac_window=10,90"),
       brs::ParseSweepAxis("protocol.criterion=replay")},
      7, 5);
  ASSERT_EQ(grid.size(), 4u);
  EXPECT_EQ(grid[0].name, "00_camera.synthetic_noise_deg=0.01,protocol.bac_window=10,protocol.criterion=replay");
  const double noise[4] = {0.01, 0.01, 0.2, 0.2};
  const int window[4] = {10, 90, 10, 90};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(grid[i].index, i);
    EXPECT_DOUBLE_EQ(grid[i].scenario.camera.synthetic_noise_deg, noise[i]) << i;
    EXPECT_EQ(grid[i].scenario.protocol.bac_window, window[i]) << i;
    EXPECT_EQ(grid[i].scenario.protocol.criterion, bacsim::fusion::BacCriterion::kReplay) << i;
    EXPECT_EQ(grid[i].scenario.protocol.tracks, 7) << i;
    EXPECT_EQ(grid[i].scenario.seed, 5u) << i;
    EXPECT_EQ(grid[i].scenario.imus.size(), 3u) << i;  // from the base
  }
  EXPECT_TRUE(grid[0].scenario.camera.render);
  EXPECT_FALSE(brs::BuildSweepGrid(paper, {brs::ParseSweepAxis("camera.render=false")})[0].scenario.camera.render);
}

TEST(SweepGrid, StrictParserNamesAWrongKeyOrValueBeforeAnythingRuns) {
  const std::string paper = bsc::FindScenarioFile("paper");
  std::string e = MessageOf([&] { brs::BuildSweepGrid(paper, {brs::ParseSweepAxis("protocol.bac_windo=10")}); });
  EXPECT_NE(e.find("protocol.bac_windo"), std::string::npos) << e;
  EXPECT_NE(e.find("bac_window"), std::string::npos) << e;  // the nearest known key
  e = MessageOf([&] { brs::BuildSweepGrid(paper, {brs::ParseSweepAxis("protocol.bac_window=10,ten")}); });
  EXPECT_NE(e.find("protocol.bac_window"), std::string::npos) << e;
  EXPECT_NE(e.find("sweep point 1"), std::string::npos) << e;
  e = MessageOf([&] { brs::BuildSweepGrid(paper, {brs::ParseSweepAxis("systematic_scale=1,-2")}); });
  EXPECT_NE(e.find("systematic_scale"), std::string::npos) << e;
  e = MessageOf([&] {
    brs::BuildSweepGrid(paper, {brs::ParseSweepAxis("protocol.tracks=1"), brs::ParseSweepAxis("protocol.tracks=2")});
  });
  EXPECT_NE(e.find("twice"), std::string::npos) << e;
}

TEST(SweepGrid, SystematicScaleZeroRemovesEverySystematicTerm) {
  bsc::Scenario s = bsc::ParseScenario(
      "base: " + bsc::FindScenarioFile("paper") +
          "\nimus:\n  - {base_imu: imu1, schedule: [{t_s: 1.0, bias: 0.01, scale: 0.02}]}\n  - {base_imu: imu2}\n",
      "test.yaml");
  const bsc::Scenario original = s;
  ASSERT_TRUE(s.imus[0].errors.bias_drift.Active());
  ASSERT_EQ(s.imus[0].errors.schedule.size(), 1u);
  bsc::Scenario doubled = s;
  brs::ScaleSystematicErrors(&doubled, 2.0);
  EXPECT_DOUBLE_EQ(doubled.imus[1].errors.scale_regime.sigma.y(), 2.0 * original.imus[1].errors.scale_regime.sigma.y());
  EXPECT_DOUBLE_EQ(doubled.imus[0].errors.schedule[0].scale.z(), 0.04);
  brs::ScaleSystematicErrors(&s, 0.0);
  for (size_t i = 0; i < s.imus.size(); ++i) {
    const auto& e = s.imus[i].errors;
    EXPECT_FALSE(e.bias_drift.Active()) << i;
    EXPECT_FALSE(e.scale_drift.Active()) << i;
    EXPECT_FALSE(e.bias_regime.Active()) << i;
    EXPECT_FALSE(e.scale_regime.Active()) << i;
    for (const auto& step : e.schedule) {
      EXPECT_EQ(step.bias.norm(), 0.0) << i;
      EXPECT_EQ(step.scale.norm(), 0.0) << i;
    }
    // The stochastic noise and the rig constants stay.
    EXPECT_EQ(e.gyroscope_noise_density, original.imus[i].errors.gyroscope_noise_density) << i;
    EXPECT_EQ(e.C, original.imus[i].errors.C) << i;
    EXPECT_EQ(e.bias_drift.tau_s, original.imus[i].errors.bias_drift.tau_s) << i;
  }
  const std::string e = MessageOf([&] { brs::ScaleSystematicErrors(&s, -1.0); });
  EXPECT_NE(e.find("systematic_scale: factor -1 is not a finite number >= 0"), std::string::npos) << e;

  // Through the grid.
  const auto grid = brs::BuildSweepGrid(bsc::FindScenarioFile("paper"), {brs::ParseSweepAxis("systematic_scale=0,4")});
  EXPECT_FALSE(grid[0].scenario.imus[2].errors.scale_drift.Active());
  EXPECT_DOUBLE_EQ(grid[1].scenario.imus[2].errors.bias_drift.sigma.z(), 4 * 9.0e-4);
}

TEST(SweepGrid, SummarizeSweepNamesAMissingGridAChangedScenarioAndMissingPoints) {
  const fs::path dir = FreshDir("summarize");
  std::string e = MessageOf([&] { brs::SummarizeSweep(dir.string(), false, 1); });
  EXPECT_NE(e.find("sweep folder " + dir.string() + " has no sweep.grid.json"), std::string::npos) << e;

  std::ofstream(dir / "sweep.grid.json") << "{\"scenario\": [1, 2";
  e = MessageOf([&] { brs::SummarizeSweep(dir.string(), false, 1); });
  EXPECT_NE(e.find((dir / "sweep.grid.json").string() + ":1:19: "), std::string::npos) << e;  // its end, cut short

  // A grid as RunSweep writes it, of a scenario file that then changes.
  const fs::path scenario = dir / "short.yaml";
  std::ofstream(scenario) << "base: " << bsc::FindScenarioFile("paper") << "\nprotocol: {tracks: 2}\n";
  const std::vector<brs::SweepAxis> axes = {brs::ParseSweepAxis("protocol.bac_window=10,30")};
  bacsim::core::WriteAtomically((dir / "sweep.grid.json").string(),
                                brs::SweepGridJson(scenario.string(), axes, -1, -1));
  const auto grid = brs::BuildSweepGrid(scenario.string(), axes);
  const std::string identity = brs::SweepIdentity(grid);
  EXPECT_NE(identity.find(" 2 points\n"), std::string::npos) << identity;
  bacsim::core::WriteAtomically((dir / "sweep.id").string(), identity);
  // The grid matches, but no point folder holds a run yet.
  e = MessageOf([&] { brs::SummarizeSweep(dir.string(), false, 1); });
  EXPECT_NE(e.find("points/00_protocol.bac_window=10"), std::string::npos) << e;

  std::ofstream(scenario) << "base: " << bsc::FindScenarioFile("paper") << "\nprotocol: {tracks: 3}\n";
  EXPECT_NE(brs::SweepIdentity(brs::BuildSweepGrid(scenario.string(), axes)), identity);
  e = MessageOf([&] { brs::SummarizeSweep(dir.string(), false, 1); });
  EXPECT_NE(e.find("no longer matches sweep.id (the scenario file changed since the sweep ran)"), std::string::npos)
      << e;
  fs::remove_all(dir);
}
