// The bacsim command line: thin; each subcommand registers itself (commands.h) and calls library
// code. Exit status: 0 done, 1 failed, 2 bad usage, 3 a result that cannot be trusted (a failed or
// suspect stage A, most tracks excluded) without --accept-suspect, 130 interrupted. Every error is
// one line on stderr: "bacsim SUBCOMMAND: error: ...", with "did you mean" for a mistyped
// subcommand or option (usage.h). Bare `bacsim` prints the help and exits 0.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "bacsim/results/results.h"
#include "commands.h"
#include "usage.h"

int main(int argc, char** argv) {
  CLI::App app{
      "bacsim: simulation-based validation of multi-gyroscope orientation fusion "
      "(Best Axes Composition vs averaging)",
      "bacsim"};
  app.require_subcommand(1);
  app.set_version_flag("--version", BACSIM_VERSION);
  app.formatter(bacsim::cli::WrappingFormatter());  // before the subcommands, which take it
  bacsim::cli::RegisterAllCommands(app);
  bacsim::cli::AddExamples(app);
  if (argc == 1) {
    std::cout << app.help();
    return 0;
  }

  // The subcommand named on the command line, for the error prefix; an unknown one is named.
  std::string who = "bacsim";
  std::string names;
  std::vector<std::string> subs;
  const CLI::App* known = nullptr;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    subs.push_back(sub->get_name());
    if (sub->get_name() == argv[1]) {
      who += " " + sub->get_name();
      known = sub;
    }
  }
  if (!known && argv[1][0] != '-') {
    const std::string near = bacsim::cli::Closest(argv[1], subs);
    std::cerr << "bacsim: error: unknown subcommand '" << argv[1] << "'"
              << (near.empty() ? "" : "; did you mean '" + near + "'?") << " (one of: " << names
              << "; bacsim --help lists them)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    const std::string hint =
        known ? bacsim::cli::UnknownOptionHint(*known, std::vector<std::string>(argv + 2, argv + argc)) : "";
    std::cerr << who << ": error: " << e.what() << (hint.empty() ? "" : "; " + hint) << " (" << who
              << " --help lists the options)\n";
    return 2;
  } catch (const bacsim::results::SuspectResultError& e) {
    std::cerr << who << ": error: " << e.what() << "\n";
    return bacsim::results::kExitSuspect;
  } catch (const std::exception& e) {
    std::cerr << who << ": error: " << e.what() << "\n";
    return 1;
  }
  return bacsim::cli::ExitCode();
}
