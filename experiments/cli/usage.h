// How the command line talks to a person who is learning it: help wrapped to kHelpWidth columns
// with an example per subcommand, and "did you mean" for mistyped subcommands, options and
// scenario names.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

namespace bacsim::cli {

inline constexpr size_t kHelpWidth = 100;  // columns of every --help line
inline constexpr size_t kHelpColumn = 30;  // where option descriptions start

// text with every line longer than width broken at spaces; a continuation starts under the
// description column when the line is an option or subcommand line ("  NAME   description"), else
// under the line's own indentation. A word longer than the space left stays whole.
std::string WrapHelp(const std::string& text, size_t width, size_t column);

// CLI11's formatter, its output wrapped by WrapHelp. Set on the top-level app before the
// subcommands are added (they take their parent's formatter).
std::shared_ptr<CLI::Formatter> WrappingFormatter();

// The edit distance of a and b: insertions, deletions, substitutions and swaps of neighbours
// ("rnu" is one from "run"), each counting 1, no substring edited twice.
size_t EditDistance(const std::string& a, const std::string& b);

// The candidate nearest to word when it is near enough to be a typing slip (at most a third of
// the word's length, at least 1, at most 3 edits), else "". The first of equally near ones.
std::string Closest(const std::string& word, const std::vector<std::string>& candidates);

// The footer "Example:\n  bacsim ..." of every subcommand of app (and the top-level one), from the
// table in usage.cc: a command that works as written from the shipped scenarios.
void AddExamples(CLI::App& app);

// The hint for a command line CLI11 refused: for each "--name" in args that `sub` has no option
// of, "unknown option --name (did you mean --tracks?)"; "" when there is none.
std::string UnknownOptionHint(const CLI::App& sub, const std::vector<std::string>& args);

// The names of the shipped scenarios (scenarios/*.yaml of the data folder), sorted.
std::vector<std::string> ShippedScenarios();

// The validator of a SCENARIO argument: a bare name (no '/', no .yaml) that is neither a file nor
// a shipped scenario is a usage error listing the shipped ones and suggesting the nearest.
CLI::Validator ScenarioName();

}  // namespace bacsim::cli
