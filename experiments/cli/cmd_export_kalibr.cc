// bacsim export-kalibr DATASET --out DIR [--force]: a dataset folder (EuRoC layout, simulated or
// recorded) in the folder layout Kalibr's bag creator reads (data/kalibr_export.h).
#include <iostream>

#include "bacsim/data/kalibr_export.h"
#include "bacsim/data/recording_source.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
struct ExportKalibrArgs {
  std::string dataset, out;
  bool force = false;
  std::string format = data::kAutoFormat;
};
}  // namespace

void RegisterExportKalibrCommand(CLI::App& app) {
  auto args = std::make_shared<ExportKalibrArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export-kalibr",
      "Write a dataset folder in the layout Kalibr's bag creator reads: imu0.csv, imu1.csv, ... (ns, rad/s, "
      "m/s^2), cam0/<timestamp ns>.png, and one Kalibr --imu input file per IMU (imu0.yaml, ...)");
  cmd->add_option("dataset", args->dataset, "dataset folder (holding mav0/)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", args->out, "output folder (for kalibr_bagcreater --folder)")->required();
  cmd->add_flag("--force", args->force, "write into --out even when it is not empty (files are overwritten)");
  AddFormatOption(cmd, &args->format);
  cmd->callback([args] {
    RequireEmptyFolder(args->out, args->force, "--out");
    const data::KalibrExportSummary s = data::ExportKalibrBagFolder(args->dataset, args->out, args->format);
    for (size_t i = 0; i < s.imu_files.size(); ++i)
      std::cout << "written: " << s.imu_files[i] << " (" << s.imu_rows[i] << " rows)\n";
    for (size_t c = 0; c < s.cameras.size(); ++c)
      std::cout << "written: " << args->out << "/" << s.cameras[c] << "/ (" << s.frames[c] << " frames)\n";
    if (s.cameras.empty())
      std::cout << "no camera frames in " << args->dataset << "/mav0/cam0/data/ (simulate --frames writes them)\n";
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(130, RegisterExportKalibrCommand);
}  // namespace

}  // namespace bacsim::cli
