// bacsim power RUN_FOLDER --effect E [--power P] [--method M] [--resamples R] [--max-tracks N]
// [--no-report]: how many tracks detect an improvement of E % per horizon, from a pilot run's paired
// differences (power.h); writes RUN_FOLDER/power.json, which the report states.
#include <iostream>
#include <memory>

#include "bacsim/results/power.h"
#include "bacsim/core/number_text.h"
#include "commands.h"
#include "programs.h"

namespace bacsim::cli {
namespace {
struct PowerArgs {
  std::string dir;
  results::PowerOptions opt;
  bool no_report = false;
};
}  // namespace

void RegisterPowerCommand(CLI::App& app) {
  auto args = std::make_shared<PowerArgs>();
  CLI::App* cmd = app.add_subcommand(
      "power",
      "How many tracks a run needs: from a pilot run folder, the tracks giving the target power to detect "
      "an improvement of --effect percent over AVE at each tested horizon, by resampling the pilot's paired "
      "differences through the summary's tests (Wilcoxon, Holm); writes power.json, stated in the report");
  cmd->add_option("dir", args->dir, "a summarised run folder (holding tracks.csv): the pilot")->required();
  cmd->add_option("--effect", args->opt.effect_pct,
                  "the improvement to detect, percent of AVE's mean error (the summary's improvement)")
      ->required()
      ->check(Number(0.0, 100.0, true, "percent"));
  cmd->add_option("--power", args->opt.power, "the target power")
      ->capture_default_str()
      ->check(Number(0.0, 0.999, true, "a probability"));
  cmd->add_option("--method", args->opt.method, "the method compared with AVE")->capture_default_str();
  cmd->add_option("--resamples", args->opt.resamples, "resamples per number of tracks")
      ->capture_default_str()
      ->check(WholeNumber(10, 1000000, "resamples"));
  cmd->add_option("--max-tracks", args->opt.max_tracks, "the most tracks the search tries")
      ->capture_default_str()
      ->check(WholeNumber(2, scenario::limits::kMaxTracks, "tracks"));
  cmd->add_flag("--no-report", args->no_report, "do not redraw the folder's report");
  cmd->callback([args] {
    const auto r = results::PowerOfRun(args->dir, args->opt);
    const auto& o = r.options;
    std::cout << "power " << core::ReadableNumber(o.power, 3) << " of " << o.method << " against " << o.summary.baseline
              << " (Holm-adjusted Wilcoxon, alpha " << core::ReadableNumber(o.summary.alpha, 3) << "), from a pilot of "
              << r.pilot_tracks << " tracks, " << o.resamples << " resamples per size:\n";
    for (const auto& h : r.horizons) {
      std::cout << "  to detect +" << core::ReadableNumber(o.effect_pct, 3) << " % at "
                << core::ReadableNumber(h.horizon_s) << " s: ";
      if (h.tracks > 0)
        std::cout << "about " << h.tracks << " tracks (power " << core::ReadableNumber(h.power_at, 3) << " +- "
                  << core::ReadableNumber(h.power_se, 2) << ")";
      else
        std::cout << "more than " << o.max_tracks << " tracks (power " << core::ReadableNumber(h.power_at, 3) << " at "
                  << o.max_tracks << ")";
      if (h.walsh_below_zero <= 0.5)
        std::cout << " [under this effect most tracks' differences are not below 0 (a few tracks carry the mean): "
                     "the rank test does not detect it at any size]";
      std::cout << "; the pilot's improvement " << core::ReadableNumber(h.pilot_improvement_pct, 3) << " %\n";
    }
    std::cout << "written: " << args->dir << "/power.json\n";
    if (!args->no_report) DrawReport("make_report.py", args->dir);
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(40, RegisterPowerCommand);
}  // namespace

}  // namespace bacsim::cli
