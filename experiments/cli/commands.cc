#include "commands.h"

#include "bacsim/experiments/scenario.h"
#include "programs.h"

namespace bacsim::cli {
namespace {
int g_exit_code = 0;
}

void RegisterAllCommands(CLI::App& app) {
  // Shipped scenarios are found in the data folder next to the executable (relocatable installs).
  if (const std::string data = DataDir(); !data.empty()) experiments::SetScenarioDir(data + "/scenarios");
  RegisterRunCommand(app);
#ifdef BACSIM_HAVE_CMD_SWEEP
  RegisterSweepCommand(app);
#endif
  RegisterSummarizeCommand(app);
#ifdef BACSIM_HAVE_CMD_SIMULATE
  RegisterSimulateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_CALIBRATE
  RegisterCalibrateCommand(app);
#endif
  RegisterFuseCommand(app);
#ifdef BACSIM_HAVE_CMD_SYNC
  RegisterSyncCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_EVALUATE
  RegisterEvaluateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_NOISE
  RegisterNoiseCommand(app);
#endif
}

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

}  // namespace bacsim::cli
