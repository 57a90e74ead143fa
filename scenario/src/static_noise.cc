#include "bacsim/scenario/static_noise.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "bacsim/core/text_io.h"
#include "bacsim/core/number_text.h"

#include "bacsim/noise/gyro_simulator.h"

namespace bacsim::scenario {

namespace {

long long SampleCount(const Scenario& sc, double seconds) {
  return static_cast<long long>(std::floor(seconds * sc.imu_rate_hz + 1e-9));
}

constexpr double kStandardGravity = 9.80665;  // [m/s^2]

void CheckArgs(const Scenario& sc, int imu, double seconds) {
  if (imu < 0 || imu >= static_cast<int>(sc.imus.size()))
    throw std::invalid_argument("IMU index " + std::to_string(imu) + " out of range: scenario '" + sc.name + "' has " +
                                std::to_string(sc.imus.size()) + " IMUs");
  if (!(seconds > 0.0) || !std::isfinite(seconds)) throw std::invalid_argument("the duration must be > 0 s");
  // Fewer than two samples is no noise record (no Allan variance, no rate): refused, not an empty CSV.
  const long long n = SampleCount(sc, seconds);
  if (n < kMinStaticSamples)
    throw std::invalid_argument("--seconds " + core::ReadableNumber(seconds) + " gives " + std::to_string(n) +
                                " sample(s) at " + core::ReadableNumber(sc.imu_rate_hz) + " Hz; at least " +
                                std::to_string(kMinStaticSamples) + " are needed (" +
                                core::ReadableNumber(kMinStaticSamples / sc.imu_rate_hz) + " s)");
  if (n > kMaxStaticSamples)
    throw std::invalid_argument("--seconds " + core::ReadableNumber(seconds) + " gives " + std::to_string(n) +
                                " samples at " + core::ReadableNumber(sc.imu_rate_hz) + " Hz, more than the " +
                                std::to_string(kMaxStaticSamples) + " a recording may have (memory)");
}

}  // namespace

std::vector<core::Vec3> StaticReadings(const Scenario& sc, int imu, double seconds, std::uint64_t seed,
                                       std::uint64_t track) {
  CheckArgs(sc, imu, seconds);
  const ScenarioImu& spec = sc.imus[imu];
  // At rest the specific force points up: -y in the Master (vision) frame.
  const core::Vec3 f_i = spec.R_m_i().transpose() * core::Vec3(0.0, -kStandardGravity, 0.0);
  noise::GyroSimulator sim(spec.errors, sc.imu_rate_hz,
                           noise::SeedStream{seed, track, static_cast<std::uint64_t>(imu)});
  const long long n = SampleCount(sc, seconds);
  std::vector<core::Vec3> out;
  out.reserve(n);
  for (long long k = 0; k < n; ++k) out.push_back(sim.Measure(k / sc.imu_rate_hz, core::Vec3::Zero(), f_i));
  return out;
}

long long WriteStaticNoiseCsv(const Scenario& sc, int imu, double seconds, std::uint64_t seed, const std::string& path,
                              std::uint64_t track) {
  CheckArgs(sc, imu, seconds);
  // The file is checked before the work and written whole or not at all (core::AtomicFile): a
  // FIFO or a device is refused, a full disk leaves no partial CSV.
  core::AtomicFile out(path);
  const std::vector<core::Vec3> w = StaticReadings(sc, imu, seconds, seed, track);
  out.Write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n");
  char buf[128];
  for (size_t k = 0; k < w.size(); ++k) {
    const long long t_ns = std::llround(static_cast<double>(k) * 1e9 / sc.imu_rate_hz);
    char* p = std::to_chars(buf, buf + sizeof(buf), t_ns).ptr;
    for (int a = 0; a < 3; ++a) {
      *p++ = ',';
      p = std::to_chars(p, buf + sizeof(buf), w[k][a]).ptr;
    }
    *p++ = '\n';
    out.Write(buf, static_cast<size_t>(p - buf));
  }
  out.Commit();
  return static_cast<long long>(w.size());
}

}  // namespace bacsim::scenario
