// Writes a small synthetic result folder (the files `bacsim run` writes) for the report test:
// make_results_fixture OUT_DIR.
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "bacsim/results/results.h"
#include "synthetic.h"

using namespace bacsim::results;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_results_fixture OUT_DIR\n");
    return 2;
  }
  try {
    const std::string dir = argv[1];
    const auto tracks = testing::MakeSyntheticTracks(12, 17, 2);
    SummaryOptions o;
    o.bootstrap = 500;
    o.seed = 17;
    const ExperimentSummary s = ComputeSummary(tracks, o);
    WriteResultFolder(dir, tracks);
    WriteSummaryJson(dir + "/summary.json", s,
                     {{"scenario", "synthetic"},
                      {"scenario_description",
                       "Synthetic scores: BAC 20% better up to 1 s, "
                       "equal from 2 s (report test fixture)"},
                      {"seed", "17"},
                      {"version", "0.1.0"},
                      {"git_describe", "test"},
                      {"threads", "2"},
                      {"time_total_s", "1.5"},
                      {"resolved_scenario", dir + "/scenario.yaml"}});
    // A typical track: per-IMU per-axis stage-B errors over 10 s aided, then 5 s open loop.
    const int typical = ChooseTypicalTrack(tracks, "bac", "ave", 1.0);
    std::vector<TypicalTrackRow> rows;
    const char* axes = "xyz";
    for (int k = 0; k <= 100; ++k) {
      const double t_s = 0.1 * k;
      for (int i = 0; i < 3; ++i) {
        for (int a = 0; a < 3; ++a) {
          const double amp = 1e-3 * (1.0 + 0.5 * ((i + 2 * a) % 3));
          rows.push_back(
              {t_s, "aided", "e_imu" + std::to_string(i + 1) + "_" + axes[a], amp * std::sin(0.7 * t_s + i + a)});
        }
      }
    }
    for (int a = 0; a < 3; ++a) {
      rows.push_back(
          {10.0, "aided", std::string("bac_chosen_") + axes[a], static_cast<double>(tracks[typical].bac_imu[a])});
    }
    const TrackScores& t = tracks[typical];
    for (const auto& [method, angles] : t.angle_rad) {
      for (size_t k = 0; k < angles.size(); ++k) {
        rows.push_back({10.0 + t.horizons_s[k], "open_loop", method + "_angle", angles[k]});
      }
    }
    WriteTypicalTrackCsv(dir + "/typical_track.csv", rows);
    std::printf("fixture in %s (typical track %d)\n", dir.c_str(), typical);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_results_fixture: %s\n", e.what());
    return 1;
  }
  return 0;
}
