#include "bacsim/data/dataset.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bacsim/data/calibration_io.h"
#include "bacsim/core/csv.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/stage_a_target.h"
#include "bacsim/core/text_io.h"

namespace bacsim::data {
using core::CsvFile;
using core::CsvHeader;
using core::CsvOptions;
using core::CsvRow;
using core::MakeOutputFolder;
using core::ReadTextFile;

namespace fs = std::filesystem;

void ValidateTrack(const Track& t, const std::string& who) {
  const auto bad = [&](const std::string& what) { return std::invalid_argument(who + ": " + what); };
  const size_t n = t.imu_names.size();
  const size_t K = t.t_imu_s.size();
  if (n == 0) throw bad("no IMUs");
  if (t.R_w_m.size() != K || t.p_w_m.size() != K) throw bad("R_w_m/p_w_m size != IMU samples");
  if (t.w_true.t_s.size() != K || t.w_meas.t_s.size() != K) throw bad("rate series times != t_imu_s");
  const auto dims = [&](const Eigen::MatrixXd& M, const std::string& name) {
    if (static_cast<size_t>(M.rows()) != 3 * n || static_cast<size_t>(M.cols()) != K) {
      throw bad(name + " is " + std::to_string(M.rows()) + " x " + std::to_string(M.cols()) + ", expected " +
                std::to_string(3 * n) + " x " + std::to_string(K));
    }
  };
  dims(t.w_true.w, "w_true");
  dims(t.w_meas.w, "w_meas");
  dims(t.f_true, "f_true");
  dims(t.bias_true, "bias_true");
  if (t.C_true.size() != n) throw bad("C_true has " + std::to_string(t.C_true.size()) + " IMUs");
  for (size_t i = 0; i < n; ++i) {
    if (t.C_true[i].size() != K) throw bad("C_true of IMU " + std::to_string(i) + " size != samples");
  }
  if (t.calib_true.size() != n) throw bad("calib_true size != IMUs");
  const size_t J = t.t_cam_s.size();
  if (t.t_cam_exposure_s.size() != J || t.R_w_m_cam.size() != J || t.p_w_m_cam.size() != J || t.R_w_m_ref.size() != J ||
      t.ref_valid.size() != J) {
    throw bad("camera fields differ in size from t_cam_s (" + std::to_string(J) + ")");
  }
}

int64_t ToNs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e9)); }

std::string FrameFileName(double t_stamp_s, int64_t epoch_ns) {
  return std::to_string(epoch_ns + ToNs(t_stamp_s)) + ".png";
}

std::string FramePath(const std::string& dir, double t_stamp_s, int64_t epoch_ns) {
  return (fs::path(dir) / "mav0" / "cam0" / "data" / FrameFileName(t_stamp_s, epoch_ns)).string();
}

namespace {

constexpr char kImuHeader[] =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
constexpr char kGyroHeader[] = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]";

void MakeDir(const fs::path& p) { MakeOutputFolder(p.string()); }

// A file opened for writing; Close() reports a failed write naming the file.
class OutFile {
 public:
  explicit OutFile(const fs::path& p) : path_(p.string()), f_(std::fopen(path_.c_str(), "w")) {
    if (!f_) throw std::runtime_error("cannot write '" + path_ + "': " + std::strerror(errno));
  }
  ~OutFile() {
    if (f_) std::fclose(f_);
  }
  FILE* get() { return f_; }
  void Close() {
    const bool bad = std::ferror(f_) != 0;
    const int write_errno = errno;
    const bool close_failed = std::fclose(f_) != 0;
    f_ = nullptr;
    if (bad || close_failed)
      throw std::runtime_error("writing '" + path_ + "' failed: " + std::strerror(close_failed ? errno : write_errno));
  }

 private:
  std::string path_;
  FILE* f_;
};

void WriteText(const fs::path& p, const std::string& text) {
  OutFile f(p);
  std::fputs(text.c_str(), f.get());
  f.Close();
}

void Put(FILE* f, double v) { std::fprintf(f, ",%.17g", v); }
void PutNs(FILE* f, int64_t ns) { std::fprintf(f, "%lld", static_cast<long long>(ns)); }
Eigen::Quaterniond Quat(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}
void PutQuat(FILE* f, const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q = Quat(R);
  Put(f, q.w());
  Put(f, q.x());
  Put(f, q.y());
  Put(f, q.z());
}

// TUM line: the stamp in seconds printed from the integer nanoseconds (no rounding).
void PutTum(FILE* f, int64_t t_ns, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  std::fprintf(f, "%lld.%09lld %.17g %.17g %.17g", static_cast<long long>(t_ns / 1000000000LL),
               static_cast<long long>(t_ns % 1000000000LL), p.x(), p.y(), p.z());
  const Eigen::Quaterniond q = Quat(R);
  std::fprintf(f, " %.17g %.17g %.17g %.17g\n", q.x(), q.y(), q.z(), q.w());
}

std::vector<double> Flat(const Eigen::Matrix3d& M) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(M(r, c));
  return v;
}

// 4x4 sensor-to-body transform, row-major, as EuRoC's T_BS.
std::vector<double> FlatT(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.push_back(R(r, c));
    v.push_back(p[r]);
  }
  for (double x : {0.0, 0.0, 0.0, 1.0}) v.push_back(x);
  return v;
}

void EmitT(YAML::Emitter& y, const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  y << YAML::Key << "T_BS" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "cols" << YAML::Value << 4;
  y << YAML::Key << "rows" << YAML::Value << 4;
  y << YAML::Key << "data" << YAML::Value << YAML::Flow << FlatT(R, p);
  y << YAML::EndMap;
}

std::string Text(const YAML::Emitter& y, const std::string& who) {
  if (!y.good()) throw std::runtime_error(who + ": " + y.GetLastError());
  return std::string(y.c_str()) + "\n";
}

// One parsed CSV row: the timestamp, the other cells, and where it came from.
struct Row {
  int line = 0;
  int64_t t_ns = 0;
  std::vector<std::string> cells;  // after the timestamp
};

// Rows of a CSV whose column count is one of `columns` (the first row decides; all agree), through
// the one CSV reader; '#' lines are comments, the first cell an integer timestamp [ns].
std::vector<Row> ReadCsv(const fs::path& p, const std::vector<size_t>& columns) {
  std::error_code ec;
  if (!fs::exists(p, ec)) throw std::runtime_error("dataset file '" + p.string() + "' is missing or unreadable");
  CsvOptions o;
  o.header = CsvHeader::kNone;
  o.columns = columns;
  o.trim = true;
  const CsvFile csv = core::ReadCsv(p.string(), o);
  std::vector<Row> rows;
  rows.reserve(csv.rows.size());
  for (const CsvRow& c : csv.rows) {
    Row r;
    r.line = c.line;
    errno = 0;
    char* end = nullptr;
    r.t_ns = std::strtoll(c.cells[0].c_str(), &end, 10);
    if (c.cells[0].empty() || *end != '\0' || errno != 0)
      throw std::runtime_error(csv.Where(c) + "timestamp '" + c.cells[0] + "' is not an integer [ns]");
    r.cells.assign(c.cells.begin() + 1, c.cells.end());
    rows.push_back(std::move(r));
  }
  return rows;
}

double Number(const fs::path& p, const Row& r, size_t col) {
  const std::string& s = r.cells[col];
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) {
    throw std::runtime_error(p.string() + ":" + std::to_string(r.line) + ": column " + std::to_string(col + 2) + " '" +
                             s + "' is not a finite number");
  }
  return v;
}

Eigen::Matrix3d QuatAt(const fs::path& p, const Row& r, size_t col) {
  const Eigen::Quaterniond q(Number(p, r, col), Number(p, r, col + 1), Number(p, r, col + 2), Number(p, r, col + 3));
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    throw std::runtime_error(p.string() + ":" + std::to_string(r.line) + ": quaternion is not unit (norm " +
                             std::to_string(q.norm()) + ")");
  }
  return q.normalized().toRotationMatrix();
}

void CheckTimes(const fs::path& p, const std::vector<Row>& rows, const std::vector<int64_t>& t_ns,
                const std::string& against) {
  if (rows.size() != t_ns.size()) {
    throw std::runtime_error(p.string() + ": " + std::to_string(rows.size()) + " rows, " + against + " has " +
                             std::to_string(t_ns.size()));
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].t_ns != t_ns[k]) {
      throw std::runtime_error(p.string() + ":" + std::to_string(rows[k].line) + ": timestamp " +
                               std::to_string(rows[k].t_ns) + " differs from " + against + " (" +
                               std::to_string(t_ns[k]) + ")");
    }
  }
}

YAML::Node Need(const YAML::Node& n, const std::string& key, const std::string& where) {
  if (!n.IsMap()) throw std::runtime_error(where + ": must be a map of keys, holding '" + key + "'");
  const YAML::Node v = n[key];
  if (!v) throw std::runtime_error(where + ": missing key '" + key + "'");
  return v;
}

std::vector<double> Numbers(const YAML::Node& n, size_t count, const std::string& where) {
  if (!n.IsSequence() || n.size() != count)
    throw std::runtime_error(where + ": expected a list of " + std::to_string(count) + " numbers");
  return n.as<std::vector<double>>();
}

Eigen::Matrix3d Mat3From(const YAML::Node& n, const std::string& where) {
  const std::vector<double> v = Numbers(n, 9, where + " (row-major 3x3)");
  Eigen::Matrix3d M;
  for (int k = 0; k < 9; ++k) M(k / 3, k % 3) = v[k];
  return M;
}

YAML::Node LoadYaml(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(p, ec))) throw std::runtime_error("dataset file '" + p.string() + "' is missing");
  const std::string text = ReadTextFile(p.string());  // regular files only: no read blocks
  try {
    const YAML::Node n = YAML::Load(text);
    // Every file of the layout is a map of keys: a scalar or list is refused naming the file
    // (indexing it would throw yaml-cpp's message without the name).
    if (!n.IsMap())
      throw std::runtime_error(p.string() + ":" + std::to_string(n.Mark().line + 1) + ": not a map of keys (" +
                               (n.IsSequence() ? "a list"
                                : n.IsNull()   ? "empty"
                                               : "a bare value") +
                               " at the top level)");
    return n;
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(p.string() + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(p.string() + ": " + e.what());
  }
}

// T_BS of a sensor.yaml: rotation (orthonormal, det +1 within 1e-6) and translation.
}  // namespace

void PrepareOutputDir(const std::string& dir) {
  MakeDir(dir);
  // A folder can exist and still be read-only: probe it.
  const fs::path probe = fs::path(dir) / ".bacsim_write_probe";
  OutFile(probe).Close();
  std::error_code ec;
  fs::remove(probe, ec);
}

void PrepareDatasetDir(const std::string& dir, bool frames) {
  PrepareOutputDir(dir);
  MakeDir(fs::path(dir) / "mav0" / "cam0");
  if (frames) MakeDir(fs::path(dir) / "mav0" / "cam0" / "data");
}

namespace {

// The inputs WriteDataset refuses, before it writes anything.
void CheckDatasetInputs(const Track& t, const DatasetRig& rig, const DatasetWriteOptions& options,
                        const std::string& who) {
  const int n = t.NumImus();
  const int K = t.NumImuSamples();
  const int J = t.NumFrames();
  if (static_cast<int>(rig.imus.size()) != n) {
    throw std::invalid_argument(who + ": rig has " + std::to_string(rig.imus.size()) + " IMUs, track " +
                                std::to_string(n));
  }
  for (int i = 0; i < n; ++i) {
    if (rig.imus[i].name != t.imu_names[i]) {
      throw std::invalid_argument(who + ": rig IMU " + std::to_string(i) + " is '" + rig.imus[i].name +
                                  "', track IMU '" + t.imu_names[i] + "'");
    }
  }
  const bool accel = options.a_meas.size() > 0;
  if (accel && (options.a_meas.rows() != 3 * n || options.a_meas.cols() != K || options.a_bias.rows() != 3 * n ||
                options.a_bias.cols() != K)) {
    throw std::invalid_argument(who + ": a_meas and a_bias must be " + std::to_string(3 * n) + " x " +
                                std::to_string(K) + " (3 rows per IMU, one column per sample)");
  }
  if (!options.ref_cov.empty() && static_cast<int>(options.ref_cov.size()) != J) {
    throw std::invalid_argument(who + ": ref_cov has " + std::to_string(options.ref_cov.size()) +
                                " entries, the track " + std::to_string(J) + " frames");
  }
  if (!(options.imu_rate_hz > 0.0)) throw std::invalid_argument(who + ": imu_rate_hz must be > 0");
  for (int k = 0; k < K; ++k) {
    if (options.epoch_ns + ToNs(t.t_imu_s[k]) < 1000000000LL)
      throw std::invalid_argument(who + ": epoch_ns " + std::to_string(options.epoch_ns) +
                                  " puts IMU stamps under 1 s; use a realistic epoch");
  }
}

// body.yaml: {M} is the body.
void WriteBodyYaml(const fs::path& mav0, const std::string& who) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "comment" << YAML::Value
    << "body frame {M} = cam0 (x right, y down, z along the optical axis); every sensor's T_BS "
       "maps its frame into {M}; the reference attitude0 and the ground truth are R_w_m of {M} in "
       "the tag board frame {W} (screen z = 0, +z towards the camera)";
  y << YAML::Key << "frame" << YAML::Value << "M";
  y << YAML::EndMap;
  WriteText(mav0 / "body.yaml", Text(y, who));
}

// IMU i's sensor.yaml.
void WriteImuSensorYaml(const fs::path& path, const std::string& imu_name, const DatasetImu& di, double imu_rate_hz,
                        const std::string& who) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "sensor_type" << YAML::Value << "imu";
  y << YAML::Key << "comment" << YAML::Value
    << "bacsim simulated IMU '" + imu_name +
           "'; gyro corrected as w = C w_meas - b (C, "
           "mounting and biases in bacsim_truth.yaml and truth.csv)";
  EmitT(y, di.R_m_i, di.position_m);
  y << YAML::Key << "rate_hz" << YAML::Value << imu_rate_hz;
  y << YAML::Key << "gyroscope_noise_density" << YAML::Value << di.gyroscope_noise_density;
  y << YAML::Key << "gyroscope_random_walk" << YAML::Value << di.gyroscope_random_walk;
  y << YAML::Key << "accelerometer_noise_density" << YAML::Value << di.accelerometer_noise_density;
  y << YAML::Key << "accelerometer_random_walk" << YAML::Value << di.accelerometer_random_walk;
  y << YAML::EndMap;
  WriteText(path, Text(y, who));
}

// IMU i's folder: 7-column (or 4-column without accelerometer) measurements, sensor.yaml, truth.
void WriteImuFolder(const fs::path& mav0, int i, const Track& t, const DatasetImu& di,
                    const DatasetWriteOptions& options, const Eigen::MatrixXd& a_bias, const std::string& who) {
  const std::string folder = "imu" + std::to_string(i);
  const bool accel = options.a_meas.size() > 0;
  MakeDir(mav0 / folder);
  WriteImuSensorYaml(mav0 / folder / "sensor.yaml", t.imu_names[i], di, options.imu_rate_hz, who);
  OutFile data(mav0 / folder / "data.csv");
  std::fprintf(data.get(), "%s\n", accel ? kImuHeader : kGyroHeader);
  OutFile truth(mav0 / folder / "truth.csv");
  std::fprintf(truth.get(),
               "#timestamp [ns],w_x [rad s^-1],w_y [rad s^-1],w_z [rad s^-1],f_x [m s^-2],"
               "f_y [m s^-2],f_z [m s^-2],b_x [rad s^-1],b_y [rad s^-1],b_z [rad s^-1],"
               "C_00,C_01,C_02,C_10,C_11,C_12,C_20,C_21,C_22,ba_x [m s^-2],ba_y [m s^-2],"
               "ba_z [m s^-2]\n");
  for (int k = 0; k < t.NumImuSamples(); ++k) {
    const int64_t t_ns = options.epoch_ns + ToNs(t.t_imu_s[k]);
    PutNs(data.get(), t_ns);
    for (int a = 0; a < 3; ++a) Put(data.get(), t.w_meas.w(3 * i + a, k));
    if (accel)
      for (int a = 0; a < 3; ++a) Put(data.get(), options.a_meas(3 * i + a, k));
    std::fprintf(data.get(), "\n");
    PutNs(truth.get(), t_ns);
    for (int a = 0; a < 3; ++a) Put(truth.get(), t.w_true.w(3 * i + a, k));
    for (int a = 0; a < 3; ++a) Put(truth.get(), t.f_true(3 * i + a, k));
    for (int a = 0; a < 3; ++a) Put(truth.get(), t.bias_true(3 * i + a, k));
    for (double c : Flat(t.C_true[i][k])) Put(truth.get(), c);
    for (int a = 0; a < 3; ++a) Put(truth.get(), a_bias(3 * i + a, k));
    std::fprintf(truth.get(), "\n");
  }
  data.Close();
  truth.Close();
}

// Ground truth of {M} at IMU rate (EuRoC's 17 columns) and TUM.
void WriteGroundTruth(const fs::path& dir, const Track& t, const Eigen::MatrixXd& a_bias, int64_t epoch_ns) {
  const fs::path mav0 = dir / "mav0";
  const int K = t.NumImuSamples();
  MakeDir(mav0 / "state_groundtruth_estimate0");
  OutFile gt(mav0 / "state_groundtruth_estimate0" / "data.csv");
  std::fprintf(gt.get(),
               "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
               "q_RS_z [],v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],"
               "b_w_RS_S_y [rad s^-1],b_w_RS_S_z [rad s^-1],b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],"
               "b_a_RS_S_z [m s^-2]\n");
  OutFile gt_tum(dir / "groundtruth.tum");
  std::fprintf(gt_tum.get(), "# t x y z qx qy qz qw: true pose of {M} in {W}, IMU clock\n");
  for (int k = 0; k < K; ++k) {
    const int64_t t_ns = epoch_ns + ToNs(t.t_imu_s[k]);
    PutNs(gt.get(), t_ns);
    for (int a = 0; a < 3; ++a) Put(gt.get(), t.p_w_m[k][a]);
    PutQuat(gt.get(), t.R_w_m[k]);
    // v = dp/dt by central differences (one-sided at the ends).
    const int k0 = std::max(0, k - 1), k1 = std::min(K - 1, k + 1);
    const Eigen::Vector3d v = k1 > k0 ? Eigen::Vector3d((t.p_w_m[k1] - t.p_w_m[k0]) / (t.t_imu_s[k1] - t.t_imu_s[k0]))
                                      : Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a) Put(gt.get(), v[a]);
    for (int a = 0; a < 3; ++a) Put(gt.get(), t.bias_true(a, k));
    for (int a = 0; a < 3; ++a) Put(gt.get(), a_bias(a, k));
    std::fprintf(gt.get(), "\n");
    PutTum(gt_tum.get(), t_ns, t.p_w_m[k], t.R_w_m[k]);
  }
  gt.Close();
  gt_tum.Close();
}

// The camera's sensor.yaml.
void WriteCameraSensorYaml(const fs::path& path, const DatasetCamera& c, const std::string& who) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "sensor_type" << YAML::Value << "camera";
  y << YAML::Key << "comment" << YAML::Value
    << "bacsim rendered camera (the body frame {M} itself); frames in data/ when written";
  EmitT(y, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  y << YAML::Key << "rate_hz" << YAML::Value << c.rate_hz;
  y << YAML::Key << "resolution" << YAML::Value << YAML::Flow << std::vector<int>{c.width_px, c.height_px};
  y << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  y << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow
    << std::vector<double>{c.fx_px, c.fy_px, c.cx_px, c.cy_px};
  y << YAML::Key << "distortion_model" << YAML::Value << "radial-tangential";
  y << YAML::Key << "distortion_coefficients" << YAML::Value << YAML::Flow << std::vector<double>{0.0, 0.0, 0.0, 0.0};
  y << YAML::EndMap;
  WriteText(path, Text(y, who));
}

// Camera: frame list, sensor.yaml, truth at the exposures.
void WriteCameraFolder(const fs::path& mav0, const Track& t, const DatasetCamera& c, int64_t epoch_ns,
                       const std::string& who) {
  const auto ns = [&](double t_s) { return epoch_ns + ToNs(t_s); };
  WriteCameraSensorYaml(mav0 / "cam0" / "sensor.yaml", c, who);
  OutFile cam(mav0 / "cam0" / "data.csv");
  std::fprintf(cam.get(), "#timestamp [ns],filename\n");
  OutFile ctruth(mav0 / "cam0" / "truth.csv");
  std::fprintf(ctruth.get(), "#timestamp [ns],exposure [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n");
  for (int j = 0; j < t.NumFrames(); ++j) {
    const int64_t t_ns = ns(t.t_cam_s[j]);
    PutNs(cam.get(), t_ns);
    std::fprintf(cam.get(), ",%s\n", FrameFileName(t.t_cam_s[j], epoch_ns).c_str());
    PutNs(ctruth.get(), t_ns);
    std::fprintf(ctruth.get(), ",");
    PutNs(ctruth.get(), ns(t.t_cam_exposure_s[j]));
    for (int a = 0; a < 3; ++a) Put(ctruth.get(), t.p_w_m_cam[j][a]);
    PutQuat(ctruth.get(), t.R_w_m_cam[j]);
    std::fprintf(ctruth.get(), "\n");
  }
  cam.Close();
  ctruth.Close();
}

// attitude0's sensor.yaml.
void WriteAttitudeSensorYaml(const fs::path& path, double rate_hz, const DatasetWriteOptions& options,
                             const std::string& who) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "sensor_type" << YAML::Value << "attitude";
  y << YAML::Key << "comment" << YAML::Value
    << "orientation R_w_m of the body {M} in the tag board frame {W}, camera clock; covariance "
       "columns: right perturbation R = R_true Exp(d), d in {M} [rad^2]";
  y << YAML::Key << "source" << YAML::Value << options.ref_source;
  y << YAML::Key << "rate_hz" << YAML::Value << rate_hz;
  if (options.ref_sigma_rad > 0.0) y << YAML::Key << "sigma_rad" << YAML::Value << options.ref_sigma_rad;
  y << YAML::EndMap;
  WriteText(path, Text(y, who));
}

// The reference: the frames the camera measured, with their covariance.
void WriteReference(const fs::path& dir, const Track& t, double camera_rate_hz, const DatasetWriteOptions& options,
                    const std::string& who) {
  const fs::path mav0 = dir / "mav0";
  MakeDir(mav0 / "attitude0");
  WriteAttitudeSensorYaml(mav0 / "attitude0" / "sensor.yaml", camera_rate_hz, options, who);
  OutFile att(mav0 / "attitude0" / "data.csv");
  const bool with_cov = !options.ref_cov.empty();
  std::fprintf(att.get(), "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []%s\n",
               with_cov ? ",cov_xx [rad^2],cov_xy [rad^2],cov_xz [rad^2],cov_yy [rad^2],"
                          "cov_yz [rad^2],cov_zz [rad^2]"
                        : "");
  OutFile att_tum(dir / "attitude0.tum");
  std::fprintf(att_tum.get(),
               "# t x y z qx qy qz qw: reference orientation (attitude0), true position, camera clock\n");
  for (int j = 0; j < t.NumFrames(); ++j) {
    if (!t.ref_valid[j]) continue;
    const int64_t t_ns = options.epoch_ns + ToNs(t.t_cam_s[j]);
    PutNs(att.get(), t_ns);
    PutQuat(att.get(), t.R_w_m_ref[j]);
    if (with_cov) {
      const Eigen::Matrix3d& S = options.ref_cov[j];
      for (double v : {S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2)}) Put(att.get(), v);
    }
    std::fprintf(att.get(), "\n");
    PutTum(att_tum.get(), t_ns, t.p_w_m_cam[j], t.R_w_m_ref[j]);
  }
  att.Close();
  att_tum.Close();
}

// What a constant-C stage A can recover over the references' span (none for a motion that leaves
// C undetermined), with its span and note in y.
std::vector<fusion::CalibrationTarget> EmitConstantFit(YAML::Emitter& y, const Track& t) {
  double t_begin = 0.0, t_end = 0.0;
  ReferenceSpan(t, &t_begin, &t_end);
  std::vector<fusion::CalibrationTarget> targets;
  try {
    targets = ConstantCTargets(t, t_begin, t_end);
    y << YAML::Key << "constant_fit_span_s" << YAML::Value << YAML::Flow << std::vector<double>{t_begin, t_end};
    y << YAML::Key << "constant_fit_note" << YAML::Value
      << "C_constant_fit: the constant C that best maps the noise-free rates C(t)^-1 w_true to w_true over "
         "constant_fit_span_s (least squares per row); C_constant_fit_spread: the rate-weighted rms of C(t) "
         "about it; C: the nominal C0";
  } catch (const std::invalid_argument&) {
    targets.clear();
  }
  return targets;
}

// bacsim_truth.yaml's entry of IMU i.
void EmitTruthImu(YAML::Emitter& y, int i, const std::string& name, const DatasetImu& di,
                  const std::vector<fusion::CalibrationTarget>& targets) {
  y << YAML::BeginMap;
  y << YAML::Key << "name" << YAML::Value << name;
  y << YAML::Key << "folder" << YAML::Value << "imu" + std::to_string(i);
  y << YAML::Key << "R_m_i" << YAML::Value << YAML::Flow << Flat(di.R_m_i);
  y << YAML::Key << "C" << YAML::Value << YAML::Flow << Flat(di.C0);
  if (!targets.empty()) {
    y << YAML::Key << "C_constant_fit" << YAML::Value << YAML::Flow << Flat(targets[i].calib.C);
    y << YAML::Key << "C_constant_fit_spread" << YAML::Value << YAML::Flow << Flat(targets[i].C_spread);
  }
  y << YAML::Key << "accelerometer_C" << YAML::Value << YAML::Flow << Flat(di.accelerometer_C);
  const Eigen::Vector3d& pos = di.position_m;
  y << YAML::Key << "position_m" << YAML::Value << YAML::Flow << std::vector<double>{pos.x(), pos.y(), pos.z()};
  y << YAML::EndMap;
}

// Simulator-only truth: bacsim_truth.yaml.
void WriteTruthYaml(const fs::path& mav0, const Track& t, const DatasetRig& rig, const DatasetWriteOptions& options,
                    const std::string& who) {
  const DatasetCamera& c = rig.camera;
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "bacsim-truth-1";
  y << YAML::Key << "epoch_ns" << YAML::Value << static_cast<long long>(options.epoch_ns);
  y << YAML::Key << "seed" << YAML::Value << options.seed;
  y << YAML::Key << "track" << YAML::Value << options.track;
  y << YAML::Key << "imu_rate_hz" << YAML::Value << options.imu_rate_hz;
  y << YAML::Key << "frames" << YAML::Value << options.frames;
  y << YAML::Key << "frames_note" << YAML::Value
    << "{W}: board frame, screen z = 0, +z towards the camera; {M}: camera, x right, y down, "
       "z forward; R_a_b maps b to a; matrices row-major; gyro w_I = C w_meas - b, "
       "accelerometer f_I = C_a a_meas - b_a";
  const std::vector<fusion::CalibrationTarget> targets = EmitConstantFit(y, t);
  y << YAML::Key << "imus" << YAML::Value << YAML::BeginSeq;
  for (int i = 0; i < t.NumImus(); ++i) EmitTruthImu(y, i, t.imu_names[i], rig.imus[i], targets);
  y << YAML::EndSeq;
  y << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "fovy_deg" << YAML::Value << c.fovy_deg;
  y << YAML::Key << "time_offset_s" << YAML::Value << t.time_offset_s;
  y << YAML::Key << "pixel_noise_sigma" << YAML::Value << c.pixel_noise_sigma;
  y << YAML::EndMap;
  y << YAML::EndMap;
  WriteText(mav0 / "bacsim_truth.yaml", Text(y, who));
}

// The true calibration as Kalibr writes it: truth-imu.yaml, its per-IMU inputs, the camchain.
void WriteKalibrTruth(const fs::path& dir, const Track& t, const DatasetRig& rig, double imu_rate_hz) {
  const int n = t.NumImus();
  const DatasetCamera& c = rig.camera;
  std::vector<data::KalibrImu> kimus(n);
  for (int i = 0; i < n; ++i) {
    data::KalibrImu& k = kimus[i];
    k.rostopic = "/imu" + std::to_string(i);
    k.update_rate_hz = imu_rate_hz;
    k.gyroscope_noise_density = rig.imus[i].gyroscope_noise_density;
    k.gyroscope_random_walk = rig.imus[i].gyroscope_random_walk;
    k.accelerometer_noise_density = rig.imus[i].accelerometer_noise_density;
    k.accelerometer_random_walk = rig.imus[i].accelerometer_random_walk;
    k.C = rig.imus[i].C0;
    k.accelerometer_C = rig.imus[i].accelerometer_C;
    k.A = rig.imus[i].C0.inverse() * rig.imus[i].g_sensitivity;  // w_meas = M (w + b + G f): A = M G
    k.b = t.bias_true.block<3, 1>(3 * i, 0);
    k.R_m_i = rig.imus[i].R_m_i;
    k.p_m_i = rig.imus[i].position_m;
  }
  data::KalibrCamera kc;
  kc.width_px = c.width_px;
  kc.height_px = c.height_px;
  kc.intrinsics = {c.fx_px, c.fy_px, c.cx_px, c.cy_px};
  kc.time_offset_s = t.time_offset_s;
  kc.R_m_c = Eigen::Matrix3d::Identity();
  WriteText(dir / "truth-imu.yaml", data::KalibrImuYaml(kimus));
  for (int i = 0; i < n; ++i)
    WriteText(data::KalibrImuInputPath((dir / "truth-imu.yaml").string(), i), data::KalibrImuInputYaml(kimus[i]));
  WriteText(dir / "truth-camchain-imucam.yaml", data::KalibrCamchainYaml(kc, kimus));
}

}  // namespace

void WriteDataset(const std::string& dir_str, const Track& t, const DatasetRig& rig,
                  const DatasetWriteOptions& options) {
  const std::string who = "dataset '" + dir_str + "'";
  ValidateTrack(t, who);
  CheckDatasetInputs(t, rig, options, who);
  const int n = t.NumImus();
  const int K = t.NumImuSamples();
  const bool accel = options.a_meas.size() > 0;
  const fs::path dir(dir_str);
  const fs::path mav0 = dir / "mav0";
  PrepareDatasetDir(dir_str, options.frames);
  const Eigen::MatrixXd a_bias = accel ? options.a_bias : Eigen::MatrixXd::Zero(3 * n, K);
  WriteBodyYaml(mav0, who);
  for (int i = 0; i < n; ++i) WriteImuFolder(mav0, i, t, rig.imus[i], options, a_bias, who);
  WriteGroundTruth(dir, t, a_bias, options.epoch_ns);
  WriteCameraFolder(mav0, t, rig.camera, options.epoch_ns, who);
  WriteReference(dir, t, rig.camera.rate_hz, options, who);
  WriteTruthYaml(mav0, t, rig, options, who);
  WriteKalibrTruth(dir, t, rig, options.imu_rate_hz);
}

namespace {

// bacsim_truth.yaml: epoch, seed, track, rate, frames, the IMUs' names, true mountings and C (and
// the constant-C targets when stated), the camera's fovy and time offset.
Dataset ReadTruthYaml(const fs::path& truth_path) {
  Dataset ds;
  Track& t = ds.track;
  const std::string yw = truth_path.string();
  const YAML::Node root = LoadYaml(truth_path);
  try {
    ds.epoch_ns = Need(root, "epoch_ns", yw).as<int64_t>();
    ds.seed = Need(root, "seed", yw).as<uint64_t>();
    ds.track_index = Need(root, "track", yw).as<uint64_t>();
    ds.imu_rate_hz = Need(root, "imu_rate_hz", yw).as<double>();
    ds.frames = Need(root, "frames", yw).as<bool>();
    const YAML::Node imus = Need(root, "imus", yw);
    if (!imus.IsSequence() || imus.size() == 0) throw std::runtime_error(yw + ": 'imus' is empty");
    for (size_t i = 0; i < imus.size(); ++i) {
      const std::string where = yw + ": imus[" + std::to_string(i) + "]";
      t.imu_names.push_back(Need(imus[i], "name", where).as<std::string>());
      fusion::GyroCalibration g;
      g.R_m_i = Mat3From(Need(imus[i], "R_m_i", where), where + ".R_m_i");
      g.C = Mat3From(Need(imus[i], "C", where), where + ".C");
      t.calib_true.push_back(g);
      if (imus[i]["C_constant_fit"]) {
        fusion::CalibrationTarget target;
        target.calib = g;
        target.C_nominal = g.C;
        target.calib.C = Mat3From(imus[i]["C_constant_fit"], where + ".C_constant_fit");
        target.C_spread = Mat3From(Need(imus[i], "C_constant_fit_spread", where), where + ".C_constant_fit_spread");
        ds.stage_a_targets.push_back(target);
      }
    }
    const YAML::Node cam = Need(root, "cam0", yw);
    ds.camera.fovy_deg = Need(cam, "fovy_deg", yw + ": cam0").as<double>();
    ds.camera.time_offset_s = Need(cam, "time_offset_s", yw + ": cam0").as<double>();
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(yw + ": " + e.what());
  }
  t.time_offset_s = ds.camera.time_offset_s;
  return ds;
}

// Camera sensor.yaml: camera with its intrinsics, size and rate set.
DatasetCamera ReadCameraSensorYaml(const fs::path& p, DatasetCamera camera) {
  const YAML::Node y = LoadYaml(p);
  const std::string w = p.string();
  try {
    const std::vector<double> in = Numbers(Need(y, "intrinsics", w), 4, w + ": intrinsics");
    const std::vector<double> res = Numbers(Need(y, "resolution", w), 2, w + ": resolution");
    camera.fx_px = in[0];
    camera.fy_px = in[1];
    camera.cx_px = in[2];
    camera.cy_px = in[3];
    camera.width_px = static_cast<int>(res[0]);
    camera.height_px = static_cast<int>(res[1]);
    camera.rate_hz = Need(y, "rate_hz", w).as<double>();
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(w + ": " + e.what());
  }
  return camera;
}

// A simulated dataset drops nothing: every row the sample rule would drop is an error here.
void CheckAllKept(const std::string& file, const SampleCounts& c, bool gaps_allowed) {
  if (c.kept != c.rows)
    throw std::runtime_error(file + ":" + std::to_string(c.first_dropped_line) + ": row dropped by the sample rule (" +
                             Describe(c) + "); a simulated dataset drops none");
  if (!gaps_allowed && c.gaps > 0)
    throw std::runtime_error(file + ": " + Describe(c) + "; a simulated dataset has no gaps");
}

// An IMU's sensor.yaml (w) as the recording reader read it; rate and gyro noise must be > 0.
DatasetImuSensor ImuSensorOf(const RecordedImu& imu, const std::string& w) {
  if (!imu.has_sensor_yaml) throw std::runtime_error("'" + w + "' is missing");
  DatasetImuSensor s;
  s.R_b_s = imu.T_BS.topLeftCorner<3, 3>();
  s.p_b_s = imu.T_BS.topRightCorner<3, 1>();
  const auto positive = [&](const char* key, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) throw std::runtime_error(w + ": key '" + key + "' must be > 0");
    return v;
  };
  s.rate_hz = positive("rate_hz", imu.rate_hz);
  s.update_rate_hz = UpdateRateHz(imu);
  s.gyroscope_noise_density = positive("gyroscope_noise_density", imu.gyroscope_noise_density);
  s.gyroscope_random_walk = positive("gyroscope_random_walk", imu.gyroscope_random_walk);
  s.accelerometer_noise_density = imu.accelerometer_noise_density;
  s.accelerometer_random_walk = imu.accelerometer_random_walk;
  return s;
}

// Ground truth (gt, read from gt_file) defines the IMU sample times: appends its stamps relative
// to epoch_ns, positions and orientations to t.
void ReadGroundTruth(const RecordedAttitude& gt, const std::string& gt_file, int64_t epoch_ns, Track* t) {
  if (gt.empty()) throw std::runtime_error(gt_file + ": missing");
  CheckAllKept(gt_file, gt.counts, false);
  for (size_t k = 0; k < gt.t_ns.size(); ++k) {
    t->t_imu_s.push_back(FromNs(gt.t_ns[k] - epoch_ns));
    t->p_w_m.push_back(gt.p_w_m[k]);
    t->R_w_m.push_back(gt.R_w_m[k]);
  }
}

// IMU i of folder: its sensor, measurements (read by the recording reader, stamps those of the
// ground truth t_ns from gt_file) and truth.csv, into ds.
void ReadImuFolder(const fs::path& folder, int i, const RecordedImu& imu, const std::vector<int64_t>& t_ns,
                   const std::string& gt_file, Dataset* ds) {
  Track& t = ds->track;
  const DatasetImuSensor s = ImuSensorOf(imu, (folder / "sensor.yaml").string());
  ds->imu_positions_m.push_back(s.p_b_s);
  ds->imu_sensors.push_back(s);
  CheckAllKept(imu.file, imu.counts, false);
  if (imu.t_ns.size() != t_ns.size()) {
    throw std::runtime_error(imu.file + ": " + std::to_string(imu.t_ns.size()) + " rows, " + gt_file + " has " +
                             std::to_string(t_ns.size()));
  }
  for (size_t k = 0; k < t_ns.size(); ++k)
    if (imu.t_ns[k] != t_ns[k]) {
      throw std::runtime_error(imu.file + ":" + std::to_string(imu.line[k]) + ": timestamp " +
                               std::to_string(imu.t_ns[k]) + " differs from " + gt_file + " (" +
                               std::to_string(t_ns[k]) + ")");
    }
  const fs::path true_path = folder / "truth.csv";
  const std::vector<Row> tru = ReadCsv(true_path, {22});
  CheckTimes(true_path, tru, t_ns, gt_file);
  for (int k = 0; k < static_cast<int>(t_ns.size()); ++k) {
    t.w_meas.w.block<3, 1>(3 * i, k) = imu.gyro.w[k];
    if (!imu.accel.empty()) ds->a_meas.block<3, 1>(3 * i, k) = imu.accel[k];
    for (int a = 0; a < 3; ++a) {
      t.w_true.w(3 * i + a, k) = Number(true_path, tru[k], a);
      t.f_true(3 * i + a, k) = Number(true_path, tru[k], 3 + a);
      t.bias_true(3 * i + a, k) = Number(true_path, tru[k], 6 + a);
    }
    for (int e = 0; e < 9; ++e) t.C_true[i][k](e / 3, e % 3) = Number(true_path, tru[k], 9 + e);
  }
}

// cam0/data.csv and cam0/truth.csv into ds: the frames' stamps, files, exposures and true poses.
// Returns the frames' absolute stamps [ns].
std::vector<int64_t> ReadCameraFrames(const fs::path& mav0, Dataset* ds) {
  Track& t = ds->track;
  const auto rel_s = [&](int64_t t_ns) { return FromNs(t_ns - ds->epoch_ns); };
  const fs::path cam_path = mav0 / "cam0" / "data.csv";
  const std::vector<Row> cam = ReadCsv(cam_path, {2});
  std::vector<int64_t> cam_ns;
  for (const Row& r : cam) {
    if (!cam_ns.empty() && r.t_ns <= cam_ns.back()) {
      throw std::runtime_error(cam_path.string() + ":" + std::to_string(r.line) + ": timestamps not increasing");
    }
    cam_ns.push_back(r.t_ns);
    t.t_cam_s.push_back(rel_s(r.t_ns));
    ds->frame_files.push_back(r.cells[0]);
  }
  const fs::path ctruth_path = mav0 / "cam0" / "truth.csv";
  const std::vector<Row> ctruth = ReadCsv(ctruth_path, {9});
  CheckTimes(ctruth_path, ctruth, cam_ns, cam_path.string());
  for (const Row& r : ctruth) {
    char* end = nullptr;
    const long long ex = std::strtoll(r.cells[0].c_str(), &end, 10);
    if (r.cells[0].empty() || *end != '\0') {
      throw std::runtime_error(ctruth_path.string() + ":" + std::to_string(r.line) + ": exposure '" + r.cells[0] +
                               "' is not an integer [ns]");
    }
    t.t_cam_exposure_s.push_back(rel_s(ex));
    t.p_w_m_cam.emplace_back(Number(ctruth_path, r, 1), Number(ctruth_path, r, 2), Number(ctruth_path, r, 3));
    t.R_w_m_cam.push_back(QuatAt(ctruth_path, r, 4));
  }
  return cam_ns;
}

// The reference (att, read from att_path): rows at a subset of the camera stamps cam_ns (from
// cam_file), into ds's per-frame reference and covariance.
void ReadReferenceFrames(const RecordedAttitude& att, const fs::path& att_path, const std::vector<int64_t>& cam_ns,
                         const std::string& cam_file, Dataset* ds) {
  Track& t = ds->track;
  const int J = static_cast<int>(cam_ns.size());
  if (att.source != "attitude0") throw std::runtime_error("'" + att_path.string() + "' is missing");
  CheckAllKept(att.file, att.counts, true);  // gaps: frames without a reference
  ds->ref_sigma_rad = att.sigma_rad;
  t.R_w_m_ref.assign(J, Eigen::Matrix3d::Identity());
  t.ref_valid.assign(J, false);
  ds->ref_cov.assign(J, Eigen::Matrix3d::Zero());
  ds->ref_has_cov.assign(J, false);
  size_t j = 0;
  for (size_t r = 0; r < att.t_ns.size(); ++r) {
    while (j < cam_ns.size() && cam_ns[j] < att.t_ns[r]) ++j;
    if (j == cam_ns.size() || cam_ns[j] != att.t_ns[r]) {
      throw std::runtime_error(att_path.string() + ":" + std::to_string(att.line[r]) + ": timestamp " +
                               std::to_string(att.t_ns[r]) + " is not a later stamp of " + cam_file);
    }
    t.ref_valid[j] = true;
    t.R_w_m_ref[j] = att.R_w_m[r];
    if (!att.cov.empty()) {
      ds->ref_cov[j] = att.cov[r];
      ds->ref_has_cov[j] = true;
    }
    ++j;
  }
}

}  // namespace

Dataset ReadDataset(const std::string& dir_str) {
  const fs::path dir(dir_str);
  const fs::path mav0 = dir / "mav0";
  if (!fs::is_directory(mav0)) throw std::runtime_error("dataset folder '" + mav0.string() + "' is missing");
  const fs::path truth_path = mav0 / "bacsim_truth.yaml";
  Dataset ds = ReadTruthYaml(truth_path);
  Track& t = ds.track;
  const int n = t.NumImus();
  ds.camera = ReadCameraSensorYaml(mav0 / "cam0" / "sensor.yaml", ds.camera);

  // The measurements, through the one reader of the layout (recording.h) and its checks: finite
  // values, rad/s-looking rates, integer-ns stamps, monotonicity, unit quaternions, rigid T_BS.
  const Recording rec = ReadRecording(dir_str);
  const std::string gt_file = (mav0 / "state_groundtruth_estimate0" / "data.csv").string();
  ReadGroundTruth(rec.ground_truth, gt_file, ds.epoch_ns, &t);
  const std::vector<int64_t>& t_ns = rec.ground_truth.t_ns;
  const int K = static_cast<int>(t_ns.size());
  if (static_cast<int>(rec.imus.size()) != n) {
    throw std::runtime_error(truth_path.string() + ": " + std::to_string(n) + " IMUs, but " + (mav0 / "imu0").string() +
                             ".. holds " + std::to_string(rec.imus.size()));
  }
  t.w_true.t_s = t.w_meas.t_s = t.t_imu_s;
  t.w_true.w.resize(3 * n, K);
  t.w_meas.w.resize(3 * n, K);
  t.f_true.resize(3 * n, K);
  t.bias_true.resize(3 * n, K);
  ds.a_meas = Eigen::MatrixXd::Zero(3 * n, K);
  t.C_true.assign(n, std::vector<Eigen::Matrix3d>(K));
  for (int i = 0; i < n; ++i) ReadImuFolder(mav0 / ("imu" + std::to_string(i)), i, rec.imus[i], t_ns, gt_file, &ds);

  const std::vector<int64_t> cam_ns = ReadCameraFrames(mav0, &ds);
  ReadReferenceFrames(rec.reference, mav0 / "attitude0" / "data.csv", cam_ns, (mav0 / "cam0" / "data.csv").string(),
                      &ds);
  ValidateTrack(t, "dataset '" + dir_str + "'");
  return ds;
}

std::vector<Eigen::Matrix3d> FrameCovariances(const Dataset& data, double default_sigma_rad) {
  const double s = data.ref_sigma_rad > 0.0 ? data.ref_sigma_rad : default_sigma_rad;
  std::vector<Eigen::Matrix3d> cov(data.track.NumFrames(), Eigen::Matrix3d::Identity() * s * s);
  for (size_t j = 0; j < cov.size() && j < data.ref_has_cov.size(); ++j)
    if (data.ref_has_cov[j]) cov[j] = data.ref_cov[j];
  return cov;
}

}  // namespace bacsim::data
