#include "bacsim/fusion/estimator_registry.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "bacsim/fusion/baselines.h"
#include "bacsim/fusion/hybrid.h"
#include "bacsim/fusion/streaming.h"

namespace bacsim::fusion {
namespace {

bool IsBuiltInName(const std::string& name) {
  for (const std::string& b : BuiltInMethodNames(3))  // ave, bac, oracle, bac2 (imuK below)
    if (name == b && name.compare(0, 3, "imu") != 0) return true;
  if (name.size() > 3 && name.compare(0, 3, "imu") == 0 && name.find_first_not_of("0123456789", 3) == std::string::npos)
    return true;
  return false;
}

struct Registry {
  std::mutex mutex;
  std::map<std::string, RegisteredEstimator> estimators;
  std::map<std::string, RegisteredStreamingEstimator> streaming;
};

void CheckNewName(const Registry& r, const std::string& name, bool has_factory) {
  if (name.empty() || name.size() > 64 ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
    throw std::invalid_argument("RegisterEstimator: name '" + name + "' must be 1-64 characters of [a-z0-9_]");
  if (IsBuiltInName(name)) throw std::invalid_argument("RegisterEstimator: '" + name + "' is a built-in method");
  if (!has_factory) throw std::invalid_argument("RegisterEstimator: '" + name + "' has no factory");
  if (r.estimators.count(name) || r.streaming.count(name))
    throw std::invalid_argument("RegisterEstimator: '" + name + "' is registered twice");
}

void AddStreaming(Registry& r, const std::string& name, const std::string& description, StreamingFactory make) {
  CheckNewName(r, name, static_cast<bool>(make));
  r.streaming.emplace(name, RegisteredStreamingEstimator{name, description, std::move(make)});
}

void Add(Registry& r, const std::string& name, const std::string& description, EstimatorFactory make) {
  CheckNewName(r, name, static_cast<bool>(make));
  r.estimators.emplace(name, RegisteredEstimator{name, description, std::move(make)});
}

// The registry with the built-in hybrids, made on first use (so that plug-ins registering from
// static initialisers in any order find it).
Registry& TheRegistry() {
  static Registry* r = [] {
    auto* reg = new Registry;
    Add(*reg, "mse_weighted", "per-axis inverse-MSE weighted least squares over all IMU axes (soft BAC)",
        [](const WindowEvidence& ev) { return MakeMseWeighted(ev.mse, ev.calibs, ev.biases); });
    Add(*reg, "pruned_ave", "AVE over the axes not significantly worse than BAC's choice against the reference noise",
        [](const WindowEvidence& ev) {
          if (ev.noise_se.size() == 0)
            throw std::invalid_argument("needs the reference covariance of the window frames");
          return MakePrunedAve(ev.mse, ev.noise_se, ev.bac, ev.calibs, ev.biases);
        });
    Add(*reg, "noise_weighted",
        "inverse-variance weighted least squares over all IMU axes, weights from each IMU's gyro noise density",
        [](const WindowEvidence& ev) { return MakeNoiseWeighted(ev.densities, ev.calibs, ev.biases); });
    AddStreaming(*reg, "bac_online",
                 "online BAC (online_bac.h) streamed over BAC's window, the replay criterion computed online",
                 MakeOnlineBacStream);
    AddStreaming(*reg, "kf_virtual_gyro",
                 "Kalman-filter virtual gyroscope: rate and per-IMU biases as random walks, every gyro axis "
                 "measured, the references while aided",
                 MakeKfVirtualGyroStream);
    AddStreaming(*reg, "median_axes",
                 "per Master axis the median over the IMUs of their corrected rates in the Master frame",
                 MakeMedianAxesStream);
    return reg;
  }();
  return *r;
}

}  // namespace

bool RegisterEstimator(const std::string& name, const std::string& description, EstimatorFactory make) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  Add(r, name, description, std::move(make));
  return true;
}

bool RegisterStreamingEstimator(const std::string& name, const std::string& description, StreamingFactory make) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  AddStreaming(r, name, description, std::move(make));
  return true;
}

std::vector<RegisteredStreamingEstimator> RegisteredStreamingEstimators() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<RegisteredStreamingEstimator> out;
  for (const auto& [name, e] : r.streaming) out.push_back(e);
  return out;
}

std::vector<RegisteredEstimator> RegisteredEstimators() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<RegisteredEstimator> out;
  for (const auto& [name, e] : r.estimators) out.push_back(e);
  return out;
}

LinearFusion MakeRegistered(const RegisteredEstimator& estimator, const WindowEvidence& evidence) {
  const std::string who = "estimator '" + estimator.name + "': ";
  LinearFusion f;
  try {
    f = estimator.make(evidence);
  } catch (const std::exception& e) {
    throw std::runtime_error(who + e.what());
  } catch (...) {
    throw std::runtime_error(who + "threw a non-standard exception");
  }
  const Eigen::Index cols = 3 * static_cast<Eigen::Index>(evidence.calibs.size());
  if (f.M.rows() != 3 || f.M.cols() != cols)
    throw std::runtime_error(who + "its map is " + std::to_string(f.M.rows()) + " x " + std::to_string(f.M.cols()) +
                             ", not 3 x " + std::to_string(cols));
  if (!f.M.allFinite() || !f.c.allFinite()) throw std::runtime_error(who + "its map has NaN or infinite entries");
  f.name = estimator.name;
  return f;
}

std::vector<std::string> BuiltInMethodNames(int n_imus) {
  std::vector<std::string> names = {"ave"};
  if (n_imus >= 2) names.insert(names.end(), {"bac", "oracle"});
  if (n_imus >= 3) names.push_back("bac2");
  for (int i = 0; i < n_imus; ++i) names.push_back("imu" + std::to_string(i));
  return names;
}

std::vector<std::string> MethodNames(int n_imus) {
  std::vector<std::string> names = BuiltInMethodNames(n_imus);
  for (const auto& e : RegisteredEstimators()) names.push_back(e.name);
  for (const auto& e : RegisteredStreamingEstimators()) names.push_back(e.name);
  return names;
}

}  // namespace bacsim::fusion
