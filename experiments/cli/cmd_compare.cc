// bacsim compare RUN_A RUN_B [--alpha A] [--bootstrap B]: the paired comparison of two runs of one
// truth (compare.h); exit status 3 names each method significantly worse in B.
#include <iostream>

#include "bacsim/results/compare.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
struct CompareArgs {
  std::string run_a, run_b;
  results::CompareOptions options;
};
}  // namespace

void RegisterCompareCommand(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Paired comparison of two run folders of the same truth (rig, motion, IMU errors, reference, seeds, tracks): "
      "per method and horizon a Wilcoxon signed-rank test (Holm) and a bootstrap CI of the change of the mean "
      "error; exit status 3 when a method is significantly worse in RUN_B (a CI gate)");
  cmd->add_option("run_a", args->run_a, "the baseline run folder (e.g. last week's)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("run_b", args->run_b, "the run folder under test")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--alpha", args->options.alpha, "family-wise level per method")
      ->capture_default_str()
      ->check(Number(1e-6, 0.5, false, "a family-wise level"));
  cmd->add_option("--bootstrap", args->options.bootstrap, "bootstrap resamples")
      ->capture_default_str()
      ->check(WholeNumber(100, 100000, "bootstrap resamples"));
  cmd->callback([args] {
    const auto r = results::CompareRuns(args->run_a, args->run_b, args->options);
    std::cout << results::FormatCompare(r, args->run_a, args->run_b);
    if (!r.worse.empty()) {
      std::string names;
      for (const auto& m : r.worse) names += (names.empty() ? "" : ", ") + m;
      std::cerr << "bacsim compare: significantly worse in " << args->run_b << " than in " << args->run_a << ": "
                << names << "\n";
      SetExitCode(3);
    } else {
      std::cout << "no method is significantly worse in B\n";
    }
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(120, RegisterCompareCommand);
}  // namespace

}  // namespace bacsim::cli
