#include "programs.h"

#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "bacsim/data/data_dir.h"

extern char** environ;

namespace bacsim::cli {
namespace fs = std::filesystem;

int SpawnAndWait(const std::vector<std::string>& argv, double* cpu_s) {
  if (argv.empty()) throw std::invalid_argument("SpawnAndWait: no program");
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = argv[0].find('/') == std::string::npos
                     ? posix_spawnp(&pid, argv[0].c_str(), nullptr, nullptr, args.data(), environ)
                     : posix_spawn(&pid, argv[0].c_str(), nullptr, nullptr, args.data(), environ);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  int status = 0;
  rusage usage{};
  while (wait4(pid, &status, 0, &usage) < 0)
    if (errno != EINTR) throw std::runtime_error("waiting for " + argv[0] + ": " + std::strerror(errno));
  if (cpu_s)
    *cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

namespace {
std::atomic<bool> g_interrupt{false};

extern "C" void OnInterrupt(int) {
  if (g_interrupt.exchange(true)) {
    static const char kAgain[] = "\nbacsim: interrupted again: stopping now\n";
    (void)!write(STDERR_FILENO, kAgain, sizeof kAgain - 1);
    _exit(130);
  }
  static const char kAck[] =
      "\nbacsim: interrupt received: stopping after the tracks under way (finished tracks are kept; "
      "Ctrl-C again to stop at once)\n";
  (void)!write(STDERR_FILENO, kAck, sizeof kAck - 1);
}
}  // namespace

std::atomic<bool>* CatchInterrupts() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return &g_interrupt;
}

ReportTime DrawReport(const std::string& script_name, const std::string& folder) {
  std::string looked;
  const std::string data = data::FindDataDir("report/" + script_name, &looked);
  if (data.empty())
    throw std::runtime_error("cannot draw the report: " + script_name + " not found (looked for " + looked +
                             "; set BACSIM_DATA_DIR)");
  const std::string script = (fs::path(data) / "report" / script_name).string();
  if (!fs::is_regular_file(script)) throw std::runtime_error("cannot draw the report: " + script + " is missing");
  // The python3 found at configure time (with numpy and matplotlib), else python3 on PATH.
  std::string python = BACSIM_PYTHON3;
  if (python.find('/') != std::string::npos && access(python.c_str(), X_OK) != 0) python = "python3";
  std::cout.flush();  // what was printed before comes before the generator's lines
  ReportTime time;
  const auto t0 = std::chrono::steady_clock::now();
  const int status = SpawnAndWait({python, script, folder}, &time.cpu_s);
  time.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (status != 0)
    throw std::runtime_error("report generator " + script + " failed on " + folder + " (exit status " +
                             std::to_string(status) + ")");
  return time;
}

}  // namespace bacsim::cli
