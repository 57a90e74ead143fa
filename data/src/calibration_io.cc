#include "bacsim/data/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/csv.h"
#include "bacsim/core/text_io.h"
#include "bacsim/core/number_text.h"

namespace bacsim::data {
using core::CheckOutputFile;
using core::CsvDouble;
using core::CsvFile;
using core::CsvOptions;
using core::CsvRow;
using core::Parent;
using core::ReadCsv;
using core::ReadTextFile;
using core::WriteAtomically;

using core::Mat3;
using core::Vec3;
using fusion::BiasTrack;
using fusion::CalibParamName;
using fusion::CheckPlausibleC;
using fusion::kNumCalibParams;
using fusion::StageAImu;
using fusion::StageAResult;
using fusion::ValidateCalibration;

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
    // where is "imuK." or "": a scalar or list in place of the map is named, not yaml-cpp's
    // "operator[] call on a scalar" without the file.
    if (!map.IsMap())
      throw std::runtime_error(source + ": key '" +
                               (where.empty() ? std::string("(top level)") : where.substr(0, where.size() - 1)) +
                               "' must be a map of keys");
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
      throw std::runtime_error(source + ": key '" + name + "' must be a list of " + std::to_string(rows) + " rows");
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) {
      if (!n[r].IsSequence() || static_cast<int>(n[r].size()) != cols)
        throw std::runtime_error(source + ": key '" + name + "' row " + std::to_string(r) + " must have " +
                                 std::to_string(cols) + " numbers");
      for (int c = 0; c < cols; ++c) {
        try {
          m(r, c) = n[r][c].as<double>();
        } catch (const YAML::Exception&) {
          throw std::runtime_error(source + ": key '" + name + "' element (" + std::to_string(r) + "," +
                                   std::to_string(c) + ") is not a number");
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
        throw std::runtime_error(source + ": key '" + name + "' element " + std::to_string(k) + " is not a number");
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
    try {
      return n.as<std::vector<std::string>>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error(source + ": key '" + name + "' must be a list of texts");
    }
  }
};

}  // namespace

std::string CalibrationToYaml(const StageAResult& result, const std::string& bias_file) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Comment("bacsim stage A gyro calibration; w_I = C w_meas - b (eq. 4), w_M = R_m_i w_I (eq. 11)");
  e << YAML::BeginMap;
  e << YAML::Key << "imu_count" << YAML::Value << static_cast<int>(result.imus.size());
  e << YAML::Key << "bias_file" << YAML::Value << bias_file;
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

namespace {

std::string BiasFileOf(const std::string& path) { return std::filesystem::path(path).stem().string() + "-bias.csv"; }

}  // namespace

std::vector<std::string> CalibrationOutputFiles(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string stem = (p.parent_path() / p.stem()).string();
  return {path, (p.parent_path() / BiasFileOf(path)).string(), stem + "-imu.yaml", stem + "-camchain-imucam.yaml"};
}

void CheckCalibrationOutput(const std::string& path, Parent parent) {
  for (const std::string& f : CalibrationOutputFiles(path)) CheckOutputFile(f, parent);
}

void WriteCalibrationYaml(const StageAResult& result, const std::string& path, Parent parent) {
  const std::string bias_file = BiasFileOf(path);
  const std::string text = CalibrationToYaml(result, bias_file);
  // Every file is checked before the first is written: no sibling lands beside a refused path.
  CheckCalibrationOutput(path, parent);
  WriteAtomically((std::filesystem::path(path).parent_path() / bias_file).string(), BiasCsv(result));
  WriteAtomically(path, text);
}

void WriteKalibrFiles(const std::vector<KalibrImu>& imus, const KalibrCamera& camera, const std::string& imu_path,
                      const std::string& camchain_path) {
  const std::string chain = KalibrCamchainYaml(camera, imus);
  CheckOutputFile(camchain_path);
  WriteKalibrImuFiles(imus, imu_path);
  WriteAtomically(camchain_path, chain);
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
  const std::string text = ReadTextFile(path, static_cast<long long>(kMaxCalibBytes));
  StageAResult res = CalibrationFromYaml(text, path);
  std::string bias_file;
  try {
    bias_file = YAML::Load(text)["bias_file"].as<std::string>("");
  } catch (const YAML::Exception&) {
    throw std::runtime_error(path + ": key 'bias_file' must be a file name");
  }
  if (bias_file.empty()) return res;
  const std::string bias_path = (std::filesystem::path(path).parent_path() / bias_file).string();
  std::error_code ec;
  if (!std::filesystem::exists(bias_path, ec))
    throw std::runtime_error(path + ": bias_file '" + bias_path + "' is missing or unreadable");
  CsvOptions opt;
  opt.columns = {6};
  opt.max_bytes = static_cast<long long>(kMaxCalibBytes);
  const CsvFile csv = ReadCsv(bias_path, opt);
  const std::string last = "imu" + std::to_string(res.imus.size() - 1);
  for (const CsvRow& row : csv.rows) {
    const std::string& name = row.cells[0];
    char* end = nullptr;
    const long imu = name.size() > 3 && name.compare(0, 3, "imu") == 0 ? std::strtol(name.c_str() + 3, &end, 10) : -1;
    if (imu < 0 || imu >= static_cast<long>(res.imus.size()) || (end && *end != '\0'))
      throw std::runtime_error(csv.Where(row) + "IMU '" + name + "' is not one of imu0.." + last);
    static const char* const kColumns[5] = {"t_begin", "t_end", "b_x", "b_y", "b_z"};
    double v[5];
    for (int k = 0; k < 5; ++k) v[k] = CsvDouble(csv, row, 1 + k, kColumns[k]);
    BiasTrack& t = res.imus[imu].bias;
    t.t_begin_s.push_back(v[0]);
    t.t_end_s.push_back(v[1]);
    t.b.emplace_back(v[2], v[3], v[4]);
  }
  return res;
}

namespace {

// Every number of a Kalibr file is a float as a YAML 1.1 reader types it (FloatNumber): Kalibr's
// reader refuses integer-typed intrinsics, distortion and time shifts ("320", "-0").
void EmitFloat(YAML::Emitter& e, double v) { e << core::FloatNumber(v); }

void EmitFloats(YAML::Emitter& e, const std::vector<double>& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (double x : v) EmitFloat(e, x);
  e << YAML::EndSeq;
}

template <class M>
void EmitFloatMatrix(YAML::Emitter& e, const M& m) {
  e << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    e << YAML::BeginSeq;
    for (Eigen::Index c = 0; c < m.cols(); ++c) EmitFloat(e, m(r, c));
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

// 4x4 homogeneous transform [R p; 0 1] as Kalibr writes it: a list of four rows.
void EmitTransform(YAML::Emitter& e, const Mat3& R, const Vec3& p) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = p;
  EmitFloatMatrix(e, T);
}

void CheckKalibrImus(const std::vector<KalibrImu>& imus, const char* who) {
  if (imus.empty()) throw std::invalid_argument(std::string(who) + ": no IMUs");
  for (size_t i = 0; i < imus.size(); ++i) {
    if (!(std::abs(imus[i].C.determinant()) > 1e-12))
      throw std::invalid_argument(std::string(who) + ": C of imu" + std::to_string(i) + " is singular");
    if (!(std::abs(imus[i].accelerometer_C.determinant()) > 1e-12))
      throw std::invalid_argument(std::string(who) + ": accelerometer_C of imu" + std::to_string(i) + " is singular");
  }
}

// The keys an IMU input file and a results entry share: rostopic, update_rate, the four densities.
void EmitImuInputKeys(YAML::Emitter& e, const KalibrImu& m) {
  e << YAML::Key << "accelerometer_noise_density" << YAML::Value;
  EmitFloat(e, m.accelerometer_noise_density);
  e << YAML::Key << "accelerometer_random_walk" << YAML::Value;
  EmitFloat(e, m.accelerometer_random_walk);
  e << YAML::Key << "gyroscope_noise_density" << YAML::Value;
  EmitFloat(e, m.gyroscope_noise_density);
  e << YAML::Key << "gyroscope_random_walk" << YAML::Value;
  EmitFloat(e, m.gyroscope_random_walk);
  e << YAML::Key << "rostopic" << YAML::Value << m.rostopic;
  e << YAML::Key << "update_rate" << YAML::Value;
  EmitFloat(e, m.update_rate_hz);
}

// One imu<i> entry of the results layout.
void EmitImuResult(YAML::Emitter& e, const KalibrImu& m, const KalibrImu& ref) {
  const Mat3 M = m.C.inverse();
  // T_i_b = T_m_i^-1 T_m_0: imu0 coordinates into IMU i.
  const Mat3 R_i_b = m.R_m_i.transpose() * ref.R_m_i;
  const Vec3 p_i_b = m.R_m_i.transpose() * (ref.p_m_i - m.p_m_i);
  e << YAML::BeginMap;
  e << YAML::Key << "T_i_b" << YAML::Value;
  EmitTransform(e, R_i_b, p_i_b);
  e << YAML::Key << "accelerometers" << YAML::Value << YAML::BeginMap << YAML::Key << "M" << YAML::Value;
  EmitFloatMatrix(e, Mat3(m.accelerometer_C.inverse()));
  e << YAML::EndMap;
  e << YAML::Key << "gyroscopes" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "A" << YAML::Value;
  EmitFloatMatrix(e, m.A);
  e << YAML::Key << "C_gyro_i" << YAML::Value;
  EmitFloatMatrix(e, Mat3::Identity());
  e << YAML::Key << "M" << YAML::Value;
  EmitFloatMatrix(e, M);
  e << YAML::Key << "bias" << YAML::Value;
  EmitFloats(e, {(M * m.b).x(), (M * m.b).y(), (M * m.b).z()});
  e << YAML::EndMap;
  e << YAML::Key << "model" << YAML::Value << "scale-misalignment";
  e << YAML::Key << "time_offset" << YAML::Value;
  EmitFloat(e, m.time_offset_s - ref.time_offset_s);
  EmitImuInputKeys(e, m);
  e << YAML::EndMap;
}

}  // namespace

std::string KalibrImuYaml(const std::vector<KalibrImu>& imus) {
  CheckKalibrImus(imus, "KalibrImuYaml");
  YAML::Emitter e;
  e << YAML::Comment(
      "Kalibr-style IMU calibration results (bacsim); gyro model w_meas = M w + A a + bias, "
      "M = C^-1 of bacsim's w = C w_meas - b; A: g-sensitivity (0: not modelled)");
  e << YAML::BeginMap;
  for (size_t i = 0; i < imus.size(); ++i) {
    e << YAML::Key << "imu" + std::to_string(i) << YAML::Value;
    EmitImuResult(e, imus[i], imus[0]);
  }
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("KalibrImuYaml: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

std::string KalibrImuInputYaml(const KalibrImu& imu) {
  CheckKalibrImus({imu}, "KalibrImuInputYaml");
  YAML::Emitter e;
  e << YAML::Comment("Kalibr-style IMU input file (bacsim), as kalibr_calibrate_imu_camera --imu reads it");
  e << YAML::BeginMap;
  EmitImuInputKeys(e, imu);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("KalibrImuInputYaml: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

std::string KalibrImuInputPath(const std::string& imu_path, size_t i) {
  const std::string suffix = ".yaml";
  const bool yaml =
      imu_path.size() >= suffix.size() && imu_path.compare(imu_path.size() - suffix.size(), suffix.size(), suffix) == 0;
  return (yaml ? imu_path.substr(0, imu_path.size() - suffix.size()) : imu_path) + std::to_string(i) + suffix;
}

std::string KalibrCamchainYaml(const KalibrCamera& c, const std::vector<KalibrImu>& imus) {
  CheckKalibrImus(imus, "KalibrCamchainYaml");
  if (c.intrinsics.size() != 4 || c.distortion.size() != 4)
    throw std::invalid_argument("KalibrCamchainYaml: intrinsics and distortion need 4 numbers each");
  const KalibrImu& ref = imus[0];
  // T_cam_imu = T_m_c^-1 T_m_0.
  const Mat3 R = c.R_m_c.transpose() * ref.R_m_i;
  const Vec3 p = c.R_m_c.transpose() * (ref.p_m_i - c.p_m_c);
  YAML::Emitter e;
  e << YAML::Comment(
      "Kalibr-style camera-IMU chain (bacsim); T_cam_imu maps imu0 into cam0, t_imu = t_cam + timeshift_cam_imu");
  e << YAML::BeginMap << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "T_cam_imu" << YAML::Value;
  EmitTransform(e, R, p);
  e << YAML::Key << "cam_overlaps" << YAML::Value << YAML::Flow << YAML::BeginSeq << YAML::EndSeq;
  e << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  e << YAML::Key << "distortion_coeffs" << YAML::Value;
  EmitFloats(e, c.distortion);
  e << YAML::Key << "distortion_model" << YAML::Value << "radtan";
  e << YAML::Key << "intrinsics" << YAML::Value;
  EmitFloats(e, c.intrinsics);
  e << YAML::Key << "resolution" << YAML::Value << YAML::Flow << std::vector<int>{c.width_px, c.height_px};
  e << YAML::Key << "rostopic" << YAML::Value << c.rostopic;
  e << YAML::Key << "timeshift_cam_imu" << YAML::Value;
  EmitFloat(e, -(c.time_offset_s - ref.time_offset_s));
  e << YAML::EndMap << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("KalibrCamchainYaml: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

void WriteKalibrImuFiles(const std::vector<KalibrImu>& imus, const std::string& imu_path) {
  std::vector<std::pair<std::string, std::string>> files = {{imu_path, KalibrImuYaml(imus)}};
  for (size_t i = 0; i < imus.size(); ++i)
    files.emplace_back(KalibrImuInputPath(imu_path, i), KalibrImuInputYaml(imus[i]));
  for (const auto& f : files) CheckOutputFile(f.first);
  for (const auto& f : files) WriteAtomically(f.first, f.second);
}

std::string BiasCsv(const StageAResult& result) {
  std::string out = "#imu,t_begin [s],t_end [s],b_x [rad s^-1],b_y [rad s^-1],b_z [rad s^-1]\n";
  char buf[256];
  for (size_t i = 0; i < result.imus.size(); ++i) {
    const BiasTrack& bt = result.imus[i].bias;
    for (size_t k = 0; k < bt.b.size(); ++k) {
      std::snprintf(buf, sizeof(buf), "imu%zu,%.17g,%.17g,%.17g,%.17g,%.17g\n", i, bt.t_begin_s[k], bt.t_end_s[k],
                    bt.b[k].x(), bt.b[k].y(), bt.b[k].z());
      out += buf;
    }
  }
  return out;
}

}  // namespace bacsim::data
