#include "commands.h"

namespace bacsim::cli {
namespace {
int g_exit_code = 0;
}

void RegisterAllCommands(CLI::App& app) {
  RegisterRunCommand(app);
#ifdef BACSIM_HAVE_CMD_SWEEP
  RegisterSweepCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_SIMULATE
  RegisterSimulateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_CALIBRATE
  RegisterCalibrateCommand(app);
#endif
  RegisterFuseCommand(app);
#ifdef BACSIM_HAVE_CMD_NOISE
  RegisterNoiseCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_COMPARE
  RegisterCompareCommand(app);
#endif
}

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

}  // namespace bacsim::cli
