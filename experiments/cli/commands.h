// Subcommands of the bacsim command line. Each Register* adds one subcommand whose callback does
// the work; a callback reports failure by throwing (main prints "bacsim SUBCOMMAND: error: ...",
// exit status 1; SuspectResultError 3) or by setting the exit code.
//
// Options that several subcommands share are added by one function each (Add*Option below), so
// that an option has one range, one message and one default everywhere; range errors are words
// ("--tracks: must be a whole number in 1..100000 (tracks), got '1e9'"), exit status 2.
#pragma once

#include <CLI/CLI.hpp>

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "bacsim/scenario/limits.h"

namespace bacsim::pipeline {
struct EvaluateOptions;
}

namespace bacsim::cli {

// A subcommand registers itself from its own file, as an estimator does (estimator_registry.h):
//   namespace { const bool kRegistered = RegisterSubcommand(70, RegisterFuseCommand); }
// `rank` orders --help (smaller first). The files built into the program are its subcommands:
// the CLI's CMakeLists.txt leaves the simulating ones out without the simulator.
bool RegisterSubcommand(int rank, std::function<void(CLI::App&)> add);

// Every registered subcommand into `app`, by rank.
void RegisterAllCommands(CLI::App& app);

// The exit status the last command asked for (0 unless set).
int ExitCode();
void SetExitCode(int code);

// Validators whose message says what was expected, in words, and what was given.
// A whole number in lo..hi (no sign for lo >= 0, no exponent, no fraction).
CLI::Validator WholeNumber(long long lo, long long hi, const std::string& what);
// A finite number in (lo, hi] (lo_open) or [lo, hi]: NaN and inf are refused ("must be a number
// in (0, 10] (degrees), got 'nan'"). Every floating option of every subcommand is checked by it,
// not by CLI11's PositiveNumber, NonNegativeNumber or Range, which let NaN through.
CLI::Validator Number(double lo, double hi, bool lo_open, const std::string& what);

// The shared options.
CLI::Option* AddSeedOption(CLI::App* cmd, long long* seed);  // --seed S, 0..2^63-1, -1 = scenario's
CLI::Option* AddTracksOption(CLI::App* cmd, int* tracks, const std::string& help);    // 1..kMaxTracks
CLI::Option* AddThreadsOption(CLI::App* cmd, int* threads, const std::string& help);  // 0..kMaxThreads
// --accept-suspect: go on after a failed or suspect stage A (the verdict is withheld, exit 0).
CLI::Option* AddAcceptSuspectFlag(CLI::App* cmd, bool* accept);
// --truth-cache DIR|off: where the runner caches the tracks' truth (experiments/truth_cache.h);
// *value stays empty (DIR/truth of --out) unless given; a bad value (empty, OFF, none, a file) is
// an error. Only in a CLI with the simulator (run, sweep).
CLI::Option* AddTruthCacheOption(CLI::App* cmd, std::string* value, const std::string& help);
// --bac2 K,L: two distinct IMU numbers, or "" for none, parsed by fusion::ParseBac2Imus into *bac2
// (whose value is the default); whether they exist is the command's check.
// --bac-window (and its old name --window, hidden, with a warning) into *p.
void AddBacWindowOption(CLI::App* cmd, int* p);
CLI::Option* AddBac2Option(CLI::App* cmd, std::vector<int>* bac2, const std::string& help);

// --format NAME: the format of the recording(s) a command reads (data/recording_source.h), into
// *format, whose value is the default (data::kAutoFormat: by detection). A name no source has is
// an error listing the known ones, exit 2.
CLI::Option* AddFormatOption(CLI::App* cmd, std::string* format);

// The options of a recording's windows, clocks and stage C (pipeline::EvaluateOptions): --aided-s,
// --open-loop-s, --stride-s, --ref-sigma-deg, --gyro-noise-density, --gyro-random-walk,
// --static-min-s, --max-offset-s, --center-s, --lowpass-hz, --bac-window, --bac2, --seed, --format; *opt holds
// the defaults (fusion/protocol_defaults.h through EvaluateOptions). --center-s sets
// opt->sync.center_s only when given; --bac2 sets opt->bac2_given.
void AddRecordingOptions(CLI::App* cmd, pipeline::EvaluateOptions* opt);

// --NAME for one of the values `all` of an enum (fusion::RateHold, fusion::BacCriterion, ...), given
// by its ToString name; *value is the default. A name not in `all` is an error listing them.
template <class E, size_t N>
CLI::Option* AddChoiceOption(CLI::App* cmd, const std::string& name, E* value, const std::array<E, N>& all,
                             const std::string& help) {
  std::string list;
  for (E e : all) list += std::string(list.empty() ? "" : ", ") + ToString(e);
  auto* opt = cmd->add_option_function<std::string>(
      name,
      [value, all](const std::string& s) {
        for (E e : all)
          if (s == ToString(e)) *value = e;
      },
      help + ": " + list + " (default " + ToString(*value) + ")");
  opt->check(CLI::Validator(
      [all, list](std::string& s) -> std::string {
        for (E e : all)
          if (s == ToString(e)) return "";
        return "must be one of " + list + ", got '" + s + "'";
      },
      "NAME"));
  return opt;
}

// Throws std::invalid_argument naming `option` when dir exists and is not empty, unless force.
void RequireEmptyFolder(const std::string& dir, bool force, const std::string& option);
// Exit kExitSuspect (via SetExitCode) when a finished result withholds its verdict and the user
// did not pass --accept-suspect; the reasons are on stderr already.
void ExitIfWithheld(bool withheld, bool accept_suspect);

}  // namespace bacsim::cli
