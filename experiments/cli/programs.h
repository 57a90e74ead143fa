// What the command line finds and starts outside itself: its data folder (shipped scenarios and
// report scripts, located relative to the executable so that an install tree can move), and the
// report generators, started with posix_spawn and an argument vector (no shell: any path works).
#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace bacsim::cli {

// Starts argv[0] (searched on PATH when it has no '/') with argv, waits, and returns its exit
// status (128 + signal when killed); *cpu_s (when given): the user + system time of the program
// and of the processes it waited for. Throws std::runtime_error naming the program when it cannot
// be started.
int SpawnAndWait(const std::vector<std::string>& argv, double* cpu_s = nullptr);

// What drawing a report cost.
struct ReportTime {
  double wall_s = 0.0;  // [s]
  double cpu_s = 0.0;   // [s] user + system time of the generator
};

// Draws the figures and report of a run folder (report/make_report.py) or a sweep folder
// (report/make_sweep_report.py) with python3. Throws std::runtime_error naming the script, the
// folder and the exit status when it fails.
ReportTime DrawReport(const std::string& script_name, const std::string& folder);

// Ctrl-C and SIGTERM: the first is acknowledged at once on stderr and sets the returned flag
// (stage A stops at once, the tracks under way finish and are saved); a second one exits at once
// with status 130.
std::atomic<bool>* CatchInterrupts();

}  // namespace bacsim::cli
