// Subcommands of the bacsim command line. Each Register* adds one subcommand whose callback does
// the work; a callback reports failure by throwing (main prints the message, exit status 1) or by
// setting the exit code.
#pragma once

#include <CLI/CLI.hpp>

namespace bacsim::cli {

void RegisterRunCommand(CLI::App& app);       // bacsim run SCENARIO --out DIR ...
void RegisterFuseCommand(CLI::App& app);      // bacsim fuse DATASET --calib calib.yaml --out DIR
void RegisterNoiseCommand(CLI::App& app);     // bacsim noise SCENARIO --imu K --seconds T --out F
void RegisterSimulateCommand(CLI::App& app);  // bacsim simulate SCENARIO --out DIR
void RegisterCalibrateCommand(CLI::App& app); // bacsim calibrate DATASET --out calib.yaml
void RegisterSweepCommand(CLI::App& app);     // bacsim sweep SCENARIO --out DIR --set KEY=V1,V2 ...
void RegisterCompareCommand(CLI::App& app);   // bacsim compare RUN_A RUN_B

// All of the above, in the order --help lists them.
void RegisterAllCommands(CLI::App& app);

// The exit status the last command asked for (0 unless set).
int ExitCode();
void SetExitCode(int code);

}  // namespace bacsim::cli
