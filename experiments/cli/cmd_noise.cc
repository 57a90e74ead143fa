// bacsim noise SCENARIO --imu K --seconds T --out FILE.csv [--seed S] [--track N]
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>

#include "bacsim/scenario/limits.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/scenario/static_noise.h"
#include "bacsim/core/number_text.h"
#include "commands.h"
#include "usage.h"

namespace bacsim::cli {
namespace {
struct NoiseArgs {
  std::string scenario;
  int imu = 0;
  double seconds = 0.0;
  std::string out;
  long long seed = -1;
  long long track = 0;
};
}  // namespace

void RegisterNoiseCommand(CLI::App& app) {
  auto args = std::make_shared<NoiseArgs>();
  CLI::App* cmd = app.add_subcommand("noise",
                                     "Write the readings of one IMU of a scenario held still (zero true rate) as "
                                     "EuRoC-style CSV, to check the noise model with any Allan-variance tool");
  cmd->add_option("scenario", args->scenario, "scenario YAML file, or the name of a shipped one (paper, white, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--imu", args->imu, "IMU number K, 0-based (imu0, imu1, ...) as in the scenario's imus list")
      ->required()
      ->check(WholeNumber(0, scenario::limits::kMaxImus - 1, "an IMU of the scenario, 0-based"));
  cmd->add_option("--seconds", args->seconds, "recording length T [s]")
      ->required()
      ->check(Number(0.0, 86400.0, true, "seconds; a day of samples at most"));
  cmd->add_option("--out", args->out, "output CSV file")->required();
  AddSeedOption(cmd, &args->seed);
  cmd->add_option("--track", args->track, "track index of the seed streams (default 0)")
      ->check(WholeNumber(0, std::numeric_limits<long long>::max(), "a track index"));
  cmd->callback([args]() {
    const scenario::Scenario sc = scenario::LoadScenario(scenario::FindScenarioFile(args->scenario));
    if (args->imu >= static_cast<int>(sc.imus.size()))
      throw CLI::ValidationError("--imu: the scenario has " + std::to_string(sc.imus.size()) + " IMUs (0.." +
                                 std::to_string(sc.imus.size() - 1) + "), got " + std::to_string(args->imu));
    // Whether --seconds gives a recording (2 samples at least, a bounded number) depends on the
    // scenario's rate: a usage error all the same (exit 2).
    const long long samples = static_cast<long long>(std::floor(args->seconds * sc.imu_rate_hz + 1e-9));
    if (samples < scenario::kMinStaticSamples || samples > scenario::kMaxStaticSamples)
      throw CLI::ValidationError("--seconds: " + std::to_string(samples) + " samples at " +
                                 core::ReadableNumber(sc.imu_rate_hz) + " Hz; a recording has " +
                                 std::to_string(scenario::kMinStaticSamples) + ".." +
                                 std::to_string(scenario::kMaxStaticSamples) + " (at least " +
                                 core::ReadableNumber(scenario::kMinStaticSamples / sc.imu_rate_hz) + " s), got " +
                                 core::ReadableNumber(args->seconds));
    const std::uint64_t seed = args->seed >= 0 ? static_cast<std::uint64_t>(args->seed) : sc.seed;
    const long long rows = scenario::WriteStaticNoiseCsv(sc, args->imu, args->seconds, seed, args->out,
                                                         static_cast<std::uint64_t>(args->track));
    std::cout << "wrote " << rows << " samples of " << sc.imus[args->imu].name << " (" << sc.name << ", "
              << sc.imu_rate_hz << " Hz, seed " << seed << ") to " << args->out << "\n";
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(110, RegisterNoiseCommand);
}  // namespace

}  // namespace bacsim::cli
