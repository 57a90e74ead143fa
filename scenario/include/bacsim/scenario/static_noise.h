// Static recordings of one IMU of a scenario, for checking the noise with any Allan tool.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bacsim/scenario/scenario.h"

namespace bacsim::scenario {

// Bounds on a static recording's samples (rate x seconds): fewer than two are no noise record; more
// than 1e8 (2.4 GB of readings in memory, 8 GB of CSV; a day at 1 kHz) exceed the memory budget.
inline constexpr long long kMinStaticSamples = 2;
inline constexpr long long kMaxStaticSamples = 100000000;

// Readings of IMU imu (0-based) of the scenario held still for `seconds`: zero true rate, the
// specific force of the rig at rest facing the screen (9.81 m/s^2 along -y of the Master frame,
// whose y axis points down), seeded with SeedStream{seed, track, imu}. Sample k is at k / rate.
std::vector<core::Vec3> StaticReadings(const Scenario& scenario, int imu, double seconds, std::uint64_t seed,
                                       std::uint64_t track = 0);

// The same written as EuRoC-style CSV: the header
//   #timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]
// then one row per sample (integer nanoseconds, rates in shortest round-trip decimal form).
// Returns the number of rows. Throws std::invalid_argument on a bad IMU index or duration (fewer
// than kMinStaticSamples or more than kMaxStaticSamples samples), std::runtime_error naming the
// file when it cannot be written: the file is checked before the readings are made
// (core::CheckOutputFile: a FIFO, device or link refused, its folder must exist) and written
// whole or not at all (core::AtomicFile: a full disk leaves no partial CSV).
long long WriteStaticNoiseCsv(const Scenario& scenario, int imu, double seconds, std::uint64_t seed,
                              const std::string& path, std::uint64_t track = 0);

}  // namespace bacsim::scenario
