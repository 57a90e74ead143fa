#include "bacsim/fusion/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
namespace {

constexpr int kMaxCalibImus = 64;
constexpr std::uintmax_t kMaxCalibBytes = 256u << 20;

template <class M>
void EmitMatrix(YAML::Emitter& e, const M& m) {
  e << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    e << YAML::BeginSeq;
    for (Eigen::Index c = 0; c < m.cols(); ++c) e << m(r, c);
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

void EmitVec3(YAML::Emitter& e, const Vec3& v) {
  e << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

void EmitStrings(YAML::Emitter& e, const std::vector<std::string>& s) {
  e << YAML::BeginSeq;
  for (const auto& x : s) e << x;
  e << YAML::EndSeq;
}

// Reading with errors that name the source and key.
struct Reader {
  std::string source;

  YAML::Node Get(const YAML::Node& map, const std::string& key, const std::string& where) const {
    const YAML::Node n = map[key];
    if (!n) throw std::runtime_error(source + ": missing key '" + where + key + "'");
    return n;
  }
  double Double(const YAML::Node& map, const std::string& key, const std::string& where) const {
    try {
      return Get(map, key, where).as<double>();
    } catch (const YAML::Exception& ex) {
      throw std::runtime_error(source + ": key '" + where + key + "' is not a number");
    }
  }
  Eigen::MatrixXd Matrix(const YAML::Node& n, int rows, int cols, const std::string& name) const {
    if (!n.IsSequence() || static_cast<int>(n.size()) != rows)
      throw std::runtime_error(source + ": key '" + name + "' must be a list of " +
                               std::to_string(rows) + " rows");
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) {
      if (!n[r].IsSequence() || static_cast<int>(n[r].size()) != cols)
        throw std::runtime_error(source + ": key '" + name + "' row " + std::to_string(r) +
                                 " must have " + std::to_string(cols) + " numbers");
      for (int c = 0; c < cols; ++c) {
        try {
          m(r, c) = n[r][c].as<double>();
        } catch (const YAML::Exception&) {
          throw std::runtime_error(source + ": key '" + name + "' element (" + std::to_string(r) +
                                   "," + std::to_string(c) + ") is not a number");
        }
      }
    }
    return m;
  }
  Vec3 Vector3(const YAML::Node& n, const std::string& name) const {
    if (!n.IsSequence() || n.size() != 3)
      throw std::runtime_error(source + ": key '" + name + "' must be a list of 3 numbers");
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
      try {
        v(k) = n[k].as<double>();
      } catch (const YAML::Exception&) {
        throw std::runtime_error(source + ": key '" + name + "' element " + std::to_string(k) +
                                 " is not a number");
      }
    }
    return v;
  }
  std::vector<double> Doubles(const YAML::Node& n, const std::string& name) const {
    if (!n.IsSequence()) throw std::runtime_error(source + ": key '" + name + "' must be a list");
    try {
      return n.as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(source + ": key '" + name + "' must be a list of numbers");
    }
  }
  std::vector<std::string> Strings(const YAML::Node& n, const std::string& name) const {
    if (!n.IsSequence()) throw std::runtime_error(source + ": key '" + name + "' must be a list");
    return n.as<std::vector<std::string>>();
  }
};

}  // namespace

std::string CalibrationToYaml(const StageAResult& result) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Comment("bacsim stage A gyro calibration; w_I = C w_meas - b (eq. 4), w_M = R_m_i w_I (eq. 11)");
  e << YAML::BeginMap;
  e << YAML::Key << "imu_count" << YAML::Value << static_cast<int>(result.imus.size());
  for (size_t i = 0; i < result.imus.size(); ++i) {
    const StageAImu& m = result.imus[i];
    e << YAML::Key << "imu" + std::to_string(i) << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "model" << YAML::Value << "scale-misalignment-lower-triangular";
    e << YAML::Key << "C" << YAML::Value;
    EmitMatrix(e, m.calib.C);
    e << YAML::Key << "C_sigma" << YAML::Value;
    EmitMatrix(e, m.sigma_C);
    e << YAML::Key << "R_m_i" << YAML::Value;
    EmitMatrix(e, m.calib.R_m_i);
    e << YAML::Key << "R_m_i_sigma_rad" << YAML::Value;
    EmitVec3(e, m.sigma_R_m_i_rad);
    e << YAML::Key << "covariance_order" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int k = 0; k < kNumCalibParams; ++k) e << CalibParamName(k);
    e << YAML::EndSeq;
    e << YAML::Key << "covariance" << YAML::Value;
    EmitMatrix(e, m.cov);
    e << YAML::Key << "unobservable" << YAML::Value << YAML::Flow;
    EmitStrings(e, m.unobservable);
    e << YAML::Key << "gyroscope_noise_density" << YAML::Value << m.noise.noise_density;
    e << YAML::Key << "gyroscope_random_walk" << YAML::Value << m.noise.bias_random_walk;
    e << YAML::Key << "gyroscope_bias_tau_s" << YAML::Value << m.noise.bias_tau_s;
    e << YAML::Key << "bias_end" << YAML::Value;
    EmitVec3(e, m.bias.b.empty() ? Vec3::Zero() : m.bias.b.back());
    e << YAML::Key << "bias" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "t_begin_s" << YAML::Value << YAML::Flow << m.bias.t_begin_s;
    e << YAML::Key << "t_end_s" << YAML::Value << YAML::Flow << m.bias.t_end_s;
    e << YAML::Key << "b" << YAML::Value << YAML::BeginSeq;
    for (const auto& b : m.bias.b) EmitVec3(e, b);
    e << YAML::EndSeq << YAML::EndMap;
    e << YAML::Key << "initial_cost" << YAML::Value << m.initial_cost;
    e << YAML::Key << "final_cost" << YAML::Value << m.final_cost;
    e << YAML::Key << "chi2_per_dof" << YAML::Value << m.chi2_per_dof;
    e << YAML::Key << "iterations" << YAML::Value << m.iterations;
    e << YAML::Key << "time_s" << YAML::Value << m.time_s;
    e << YAML::Key << "converged" << YAML::Value << m.converged;
    e << YAML::Key << "warnings" << YAML::Value;
    EmitStrings(e, m.warnings);
    e << YAML::EndMap;
  }
  e << YAML::Key << "time_s" << YAML::Value << result.time_s;
  e << YAML::Key << "warnings" << YAML::Value;
  EmitStrings(e, result.warnings);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("CalibrationToYaml: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

void WriteCalibrationYaml(const StageAResult& result, const std::string& path) {
  const std::string text = CalibrationToYaml(result);
  std::ofstream f(path);
  if (!f) throw std::runtime_error("WriteCalibrationYaml: cannot open '" + path + "' for writing");
  f << text;
  if (!f) throw std::runtime_error("WriteCalibrationYaml: writing '" + path + "' failed");
}

StageAResult CalibrationFromYaml(const std::string& text, const std::string& source) {
  Reader rd{source};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& ex) {
    throw std::runtime_error(source + ": not valid yaml: " + ex.what());
  }
  if (!root.IsMap()) throw std::runtime_error(source + ": top level must be a map");
  const double count = rd.Double(root, "imu_count", "");
  if (!(count >= 1 && count <= kMaxCalibImus) || count != std::floor(count))
    throw std::runtime_error(source + ": imu_count must be a whole number in 1.." + std::to_string(kMaxCalibImus));
  const int n = static_cast<int>(count);
  StageAResult res;
  for (int i = 0; i < n; ++i) {
    const std::string key = "imu" + std::to_string(i);
    const YAML::Node node = rd.Get(root, key, "");
    const std::string w = key + ".";
    StageAImu m;
    m.calib.C = rd.Matrix(rd.Get(node, "C", w), 3, 3, w + "C");
    m.calib.R_m_i = rd.Matrix(rd.Get(node, "R_m_i", w), 3, 3, w + "R_m_i");
    ValidateCalibration(m.calib, source + ": " + key);
    CheckPlausibleC(m.calib.C, source + ": " + key + ":");
    m.sigma_C = rd.Matrix(rd.Get(node, "C_sigma", w), 3, 3, w + "C_sigma");
    m.sigma_R_m_i_rad = rd.Vector3(rd.Get(node, "R_m_i_sigma_rad", w), w + "R_m_i_sigma_rad");
    m.cov = rd.Matrix(rd.Get(node, "covariance", w), 9, 9, w + "covariance");
    m.unobservable = rd.Strings(rd.Get(node, "unobservable", w), w + "unobservable");
    m.noise.noise_density = rd.Double(node, "gyroscope_noise_density", w);
    m.noise.bias_random_walk = rd.Double(node, "gyroscope_random_walk", w);
    m.noise.bias_tau_s = rd.Double(node, "gyroscope_bias_tau_s", w);
    const YAML::Node bias = rd.Get(node, "bias", w);
    m.bias.t_begin_s = rd.Doubles(rd.Get(bias, "t_begin_s", w + "bias."), w + "bias.t_begin_s");
    m.bias.t_end_s = rd.Doubles(rd.Get(bias, "t_end_s", w + "bias."), w + "bias.t_end_s");
    const YAML::Node b = rd.Get(bias, "b", w + "bias.");
    if (!b.IsSequence() || b.size() != m.bias.t_begin_s.size() ||
        m.bias.t_end_s.size() != m.bias.t_begin_s.size())
      throw std::runtime_error(source + ": key '" + w +
                               "bias': t_begin_s, t_end_s and b must have the same length");
    for (size_t k = 0; k < b.size(); ++k)
      m.bias.b.push_back(rd.Vector3(b[k], w + "bias.b[" + std::to_string(k) + "]"));
    m.initial_cost = rd.Double(node, "initial_cost", w);
    m.final_cost = rd.Double(node, "final_cost", w);
    m.chi2_per_dof = rd.Double(node, "chi2_per_dof", w);
    const double iterations = rd.Double(node, "iterations", w);
    if (!(iterations >= 0 && iterations <= 1e9) || iterations != std::floor(iterations))
      throw std::runtime_error(source + ": key '" + w + "iterations' must be a whole number >= 0");
    m.iterations = static_cast<int>(iterations);
    m.time_s = rd.Double(node, "time_s", w);
    try {
      m.converged = rd.Get(node, "converged", w).as<bool>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(source + ": key '" + w + "converged' must be true or false");
    }
    m.warnings = rd.Strings(rd.Get(node, "warnings", w), w + "warnings");
    res.calibs.push_back(m.calib);
    res.imus.push_back(std::move(m));
  }
  res.time_s = rd.Double(root, "time_s", "");
  res.warnings = rd.Strings(rd.Get(root, "warnings", ""), "warnings");
  return res;
}

StageAResult ReadCalibrationYaml(const std::string& path) {
  // Only regular files of a plausible size (a calib.yaml of 16 IMUs over an hour is a few MB).
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error("ReadCalibrationYaml: '" + path + "' is not a regular file");
  if (std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > kMaxCalibBytes)
    throw std::runtime_error("ReadCalibrationYaml: '" + path + "' is larger than " + std::to_string(kMaxCalibBytes) +
                             " bytes");
  std::ifstream f(path);
  if (!f) throw std::runtime_error("ReadCalibrationYaml: cannot open '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return CalibrationFromYaml(ss.str(), path);
}

}  // namespace bacsim::fusion
