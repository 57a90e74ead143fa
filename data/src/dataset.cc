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

namespace bacsim::data {

namespace fs = std::filesystem;

void ValidateTrack(const Track& t, const std::string& who) {
  const auto bad = [&](const std::string& what) {
    return std::invalid_argument(who + ": " + what);
  };
  const size_t n = t.imu_names.size();
  const size_t K = t.t_imu_s.size();
  if (n == 0) throw bad("no IMUs");
  if (t.R_w_m.size() != K || t.p_w_m.size() != K) throw bad("R_w_m/p_w_m size != IMU samples");
  if (t.w_true.t_s.size() != K || t.w_meas.t_s.size() != K) throw bad("rate series times != t_imu_s");
  const auto dims = [&](const Eigen::MatrixXd& M, const std::string& name) {
    if (static_cast<size_t>(M.rows()) != 3 * n || static_cast<size_t>(M.cols()) != K) {
      throw bad(name + " is " + std::to_string(M.rows()) + " x " + std::to_string(M.cols()) +
                ", expected " + std::to_string(3 * n) + " x " + std::to_string(K));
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
  if (t.t_cam_exposure_s.size() != J || t.R_w_m_cam.size() != J || t.p_w_m_cam.size() != J ||
      t.R_w_m_ref.size() != J || t.ref_valid.size() != J) {
    throw bad("camera fields differ in size from t_cam_s (" + std::to_string(J) + ")");
  }
}

int64_t ToNs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e9)); }

std::string FrameFileName(double t_stamp_s) { return std::to_string(ToNs(t_stamp_s)) + ".png"; }

std::string FramePath(const std::string& dir, double t_stamp_s) {
  return (fs::path(dir) / "cam0" / "data" / FrameFileName(t_stamp_s)).string();
}

namespace {

void MakeDir(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw std::runtime_error("cannot create output folder '" + p.string() + "': " + ec.message());
  if (!fs::is_directory(p)) throw std::runtime_error("output path '" + p.string() + "' is not a folder");
}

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
    const bool close_failed = std::fclose(f_) != 0;
    f_ = nullptr;
    if (bad || close_failed) throw std::runtime_error("writing '" + path_ + "' failed");
  }

 private:
  std::string path_;
  FILE* f_;
};

void Put(FILE* f, double v) { std::fprintf(f, ",%.17g", v); }
void PutQuat(FILE* f, const Eigen::Matrix3d& R, bool w_first) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  if (w_first) Put(f, q.w());
  Put(f, q.x());
  Put(f, q.y());
  Put(f, q.z());
  if (!w_first) Put(f, q.w());
}

void PutTum(FILE* f, double t_s, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  std::fprintf(f, "%.9f %.17g %.17g %.17g", t_s, p.x(), p.y(), p.z());
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  std::fprintf(f, " %.17g %.17g %.17g %.17g\n", q.x(), q.y(), q.z(), q.w());
}

std::vector<double> Flat(const Eigen::Matrix3d& M) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(M(r, c));
  return v;
}

// One parsed CSV row: the timestamp, the other cells, and where it came from.
struct Row {
  int line = 0;
  int64_t t_ns = 0;
  std::vector<std::string> cells;  // after the timestamp
};

std::vector<Row> ReadCsv(const fs::path& p, size_t columns) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("dataset file '" + p.string() + "' is missing or unreadable");
  std::vector<Row> rows;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    const std::string where = p.string() + ":" + std::to_string(n) + ": ";
    if (cells.size() != columns) {
      throw std::runtime_error(where + "expected " + std::to_string(columns) + " columns, got " +
                               std::to_string(cells.size()));
    }
    Row r;
    r.line = n;
    errno = 0;
    char* end = nullptr;
    r.t_ns = std::strtoll(cells[0].c_str(), &end, 10);
    if (cells[0].empty() || *end != '\0' || errno != 0) {
      throw std::runtime_error(where + "timestamp '" + cells[0] + "' is not an integer [ns]");
    }
    r.cells.assign(cells.begin() + 1, cells.end());
    rows.push_back(std::move(r));
  }
  return rows;
}

double Number(const fs::path& p, const Row& r, size_t col) {
  const std::string& s = r.cells[col];
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) {
    throw std::runtime_error(p.string() + ":" + std::to_string(r.line) + ": column " +
                             std::to_string(col + 2) + " '" + s + "' is not a finite number");
  }
  return v;
}

Eigen::Matrix3d QuatAt(const fs::path& p, const Row& r, size_t col) {
  const Eigen::Quaterniond q(Number(p, r, col), Number(p, r, col + 1), Number(p, r, col + 2),
                             Number(p, r, col + 3));
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    throw std::runtime_error(p.string() + ":" + std::to_string(r.line) +
                             ": quaternion is not unit (norm " + std::to_string(q.norm()) + ")");
  }
  return q.normalized().toRotationMatrix();
}

void CheckTimes(const fs::path& p, const std::vector<Row>& rows, const std::vector<int64_t>& t_ns,
                const std::string& against) {
  if (rows.size() != t_ns.size()) {
    throw std::runtime_error(p.string() + ": " + std::to_string(rows.size()) + " rows, " + against +
                             " has " + std::to_string(t_ns.size()));
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].t_ns != t_ns[k]) {
      throw std::runtime_error(p.string() + ":" + std::to_string(rows[k].line) + ": timestamp " +
                               std::to_string(rows[k].t_ns) + " differs from " + against + " (" +
                               std::to_string(t_ns[k]) + ")");
    }
  }
}

Eigen::Matrix3d Mat3From(const YAML::Node& n, const std::string& where) {
  if (!n || !n.IsSequence() || n.size() != 9) {
    throw std::runtime_error(where + ": expected a list of 9 numbers (row-major 3x3)");
  }
  Eigen::Matrix3d M;
  for (int k = 0; k < 9; ++k) M(k / 3, k % 3) = n[k].as<double>();
  return M;
}

YAML::Node Need(const YAML::Node& n, const std::string& key, const std::string& where) {
  const YAML::Node v = n[key];
  if (!v) throw std::runtime_error(where + ": missing key '" + key + "'");
  return v;
}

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
  MakeDir(fs::path(dir) / "cam0");
  if (frames) MakeDir(fs::path(dir) / "cam0" / "data");
}

void WriteDataset(const std::string& dir_str, const Track& t, const DatasetRig& rig,
                  const DatasetWriteOptions& options) {
  ValidateTrack(t, "dataset '" + dir_str + "'");
  if (rig.imus.size() != t.imu_names.size()) {
    throw std::invalid_argument("dataset '" + dir_str + "': rig has " +
                                std::to_string(rig.imus.size()) + " IMUs, track " +
                                std::to_string(t.imu_names.size()));
  }
  for (size_t i = 0; i < rig.imus.size(); ++i) {
    if (rig.imus[i].name != t.imu_names[i]) {
      throw std::invalid_argument("dataset '" + dir_str + "': rig IMU " + std::to_string(i) + " is '" +
                                  rig.imus[i].name + "', track IMU '" + t.imu_names[i] + "'");
    }
  }
  const fs::path dir(dir_str);
  PrepareDatasetDir(dir_str, options.frames);
  const int n = t.NumImus();
  const int K = t.NumImuSamples();
  const int J = t.NumFrames();

  // Per IMU: measured and true series.
  for (int i = 0; i < n; ++i) {
    MakeDir(dir / t.imu_names[i]);
    OutFile data(dir / t.imu_names[i] / "data.csv");
    std::fprintf(data.get(),
                 "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n");
    OutFile truth(dir / t.imu_names[i] / "true.csv");
    std::fprintf(truth.get(),
                 "#timestamp [ns],w_x [rad s^-1],w_y [rad s^-1],w_z [rad s^-1],f_x [m s^-2],"
                 "f_y [m s^-2],f_z [m s^-2],b_x [rad s^-1],b_y [rad s^-1],b_z [rad s^-1],"
                 "C_00,C_01,C_02,C_10,C_11,C_12,C_20,C_21,C_22\n");
    for (int k = 0; k < K; ++k) {
      const long long ns = static_cast<long long>(ToNs(t.t_imu_s[k]));
      std::fprintf(data.get(), "%lld", ns);
      for (int a = 0; a < 3; ++a) Put(data.get(), t.w_meas.w(3 * i + a, k));
      std::fprintf(data.get(), "\n");
      std::fprintf(truth.get(), "%lld", ns);
      for (int a = 0; a < 3; ++a) Put(truth.get(), t.w_true.w(3 * i + a, k));
      for (int a = 0; a < 3; ++a) Put(truth.get(), t.f_true(3 * i + a, k));
      for (int a = 0; a < 3; ++a) Put(truth.get(), t.bias_true(3 * i + a, k));
      for (double c : Flat(t.C_true[i][k])) Put(truth.get(), c);
      std::fprintf(truth.get(), "\n");
    }
    data.Close();
    truth.Close();
  }

  // Ground truth of {M} at IMU rate, EuRoC columns, and TUM.
  MakeDir(dir / "state_groundtruth_estimate0");
  OutFile gt(dir / "state_groundtruth_estimate0" / "data.csv");
  std::fprintf(gt.get(),
               "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
               "q_RS_y [], q_RS_z []\n");
  OutFile gt_tum(dir / "groundtruth.tum");
  std::fprintf(gt_tum.get(), "# t x y z qx qy qz qw: true pose of {M} in {W}, IMU clock\n");
  for (int k = 0; k < K; ++k) {
    std::fprintf(gt.get(), "%lld", static_cast<long long>(ToNs(t.t_imu_s[k])));
    for (int a = 0; a < 3; ++a) Put(gt.get(), t.p_w_m[k][a]);
    PutQuat(gt.get(), t.R_w_m[k], true);
    std::fprintf(gt.get(), "\n");
    PutTum(gt_tum.get(), t.t_imu_s[k], t.p_w_m[k], t.R_w_m[k]);
  }
  gt.Close();
  gt_tum.Close();

  // Camera: frame list, camera-derived orientations, truth at the exposures.
  OutFile cam(dir / "cam0" / "data.csv");
  std::fprintf(cam.get(), "#timestamp [ns],filename\n");
  OutFile poses(dir / "cam0" / "poses.csv");
  std::fprintf(poses.get(), "#timestamp [ns],valid,q_w [],q_x [],q_y [],q_z []\n");
  OutFile ctruth(dir / "cam0" / "truth.csv");
  std::fprintf(ctruth.get(),
               "#timestamp [ns],exposure [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n");
  OutFile cam_tum(dir / "camera.tum");
  std::fprintf(cam_tum.get(),
               "# t x y z qx qy qz qw: camera-derived orientation (valid frames), true position, "
               "camera clock\n");
  for (int j = 0; j < J; ++j) {
    const long long ns = static_cast<long long>(ToNs(t.t_cam_s[j]));
    std::fprintf(cam.get(), "%lld,%s\n", ns, FrameFileName(t.t_cam_s[j]).c_str());
    std::fprintf(poses.get(), "%lld,%d", ns, t.ref_valid[j] ? 1 : 0);
    PutQuat(poses.get(), t.R_w_m_ref[j], true);
    std::fprintf(poses.get(), "\n");
    std::fprintf(ctruth.get(), "%lld,%lld", ns,
                 static_cast<long long>(ToNs(t.t_cam_exposure_s[j])));
    for (int a = 0; a < 3; ++a) Put(ctruth.get(), t.p_w_m_cam[j][a]);
    PutQuat(ctruth.get(), t.R_w_m_cam[j], true);
    std::fprintf(ctruth.get(), "\n");
    if (t.ref_valid[j]) PutTum(cam_tum.get(), t.t_cam_s[j], t.p_w_m_cam[j], t.R_w_m_ref[j]);
  }
  cam.Close();
  poses.Close();
  ctruth.Close();
  cam_tum.Close();

  // dataset.yaml
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "bacsim-euroc-1";
  y << YAML::Key << "seed" << YAML::Value << options.seed;
  y << YAML::Key << "imu_rate_hz" << YAML::Value << options.imu_rate_hz;
  y << YAML::Key << "frames" << YAML::Value << options.frames;
  y << YAML::Key << "frames_note" << YAML::Value
    << "{W}: board frame, screen z = 0, +z towards the camera; {M}: camera, x right, y down, "
       "z forward; R_a_b maps b to a; matrices row-major";
  y << YAML::Key << "imus" << YAML::Value << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) {
    y << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << t.imu_names[i];
    y << YAML::Key << "folder" << YAML::Value << t.imu_names[i];
    y << YAML::Key << "R_m_i" << YAML::Value << YAML::Flow << Flat(rig.imus[i].R_m_i);
    y << YAML::Key << "C" << YAML::Value << YAML::Flow << Flat(rig.imus[i].C0);
    const Eigen::Vector3d& pos = rig.imus[i].position_m;
    y << YAML::Key << "position_m" << YAML::Value << YAML::Flow
      << std::vector<double>{pos.x(), pos.y(), pos.z()};
    y << YAML::Key << "biases" << YAML::Value << t.imu_names[i] + "/true.csv";
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  const DatasetCamera& c = rig.camera;
  y << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  y << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow
    << std::vector<double>{c.fx_px, c.fy_px, c.cx_px, c.cy_px};
  y << YAML::Key << "resolution" << YAML::Value << YAML::Flow
    << std::vector<int>{c.width_px, c.height_px};
  y << YAML::Key << "fovy_deg" << YAML::Value << c.fovy_deg;
  y << YAML::Key << "rate_hz" << YAML::Value << c.rate_hz;
  y << YAML::Key << "time_offset_s" << YAML::Value << t.time_offset_s;
  y << YAML::Key << "pixel_noise_sigma" << YAML::Value << c.pixel_noise_sigma;
  y << YAML::EndMap;
  y << YAML::EndMap;
  OutFile yf(dir / "dataset.yaml");
  std::fprintf(yf.get(), "%s\n", y.c_str());
  yf.Close();
}

Dataset ReadDataset(const std::string& dir_str) {
  const fs::path dir(dir_str);
  const fs::path yaml_path = dir / "dataset.yaml";
  if (!fs::exists(yaml_path)) {
    throw std::runtime_error("dataset file '" + yaml_path.string() + "' is missing");
  }
  Dataset ds;
  Track& t = ds.track;
  const std::string yw = yaml_path.string();
  try {
    const YAML::Node root = YAML::LoadFile(yw);
    ds.seed = Need(root, "seed", yw).as<uint64_t>();
    ds.imu_rate_hz = Need(root, "imu_rate_hz", yw).as<double>();
    ds.frames = Need(root, "frames", yw).as<bool>();
    const YAML::Node imus = Need(root, "imus", yw);
    if (!imus.IsSequence() || imus.size() == 0) throw std::runtime_error(yw + ": 'imus' is empty");
    for (size_t i = 0; i < imus.size(); ++i) {
      const std::string where = yw + ": imus[" + std::to_string(i) + "]";
      t.imu_names.push_back(Need(imus[i], "name", where).as<std::string>());
      fusion::GyroCalibration c;
      c.R_m_i = Mat3From(Need(imus[i], "R_m_i", where), where + ".R_m_i");
      c.C = Mat3From(Need(imus[i], "C", where), where + ".C");
      t.calib_true.push_back(c);
      const YAML::Node p = Need(imus[i], "position_m", where);
      if (!p.IsSequence() || p.size() != 3) throw std::runtime_error(where + ".position_m: need 3 numbers");
      ds.imu_positions_m.emplace_back(p[0].as<double>(), p[1].as<double>(), p[2].as<double>());
    }
    const YAML::Node cam = Need(root, "cam0", yw);
    const YAML::Node in = Need(cam, "intrinsics", yw + ": cam0");
    const YAML::Node res = Need(cam, "resolution", yw + ": cam0");
    if (!in.IsSequence() || in.size() != 4 || !res.IsSequence() || res.size() != 2) {
      throw std::runtime_error(yw + ": cam0 intrinsics need 4 numbers, resolution 2");
    }
    ds.camera.fx_px = in[0].as<double>();
    ds.camera.fy_px = in[1].as<double>();
    ds.camera.cx_px = in[2].as<double>();
    ds.camera.cy_px = in[3].as<double>();
    ds.camera.width_px = res[0].as<int>();
    ds.camera.height_px = res[1].as<int>();
    ds.camera.fovy_deg = Need(cam, "fovy_deg", yw + ": cam0").as<double>();
    ds.camera.rate_hz = Need(cam, "rate_hz", yw + ": cam0").as<double>();
    ds.camera.time_offset_s = Need(cam, "time_offset_s", yw + ": cam0").as<double>();
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(yw + ": " + e.what());
  }
  t.time_offset_s = ds.camera.time_offset_s;
  const int n = t.NumImus();

  // Ground truth defines the IMU sample times.
  const fs::path gt_path = dir / "state_groundtruth_estimate0" / "data.csv";
  const std::vector<Row> gt = ReadCsv(gt_path, 8);
  std::vector<int64_t> t_ns;
  for (const Row& r : gt) {
    if (!t_ns.empty() && r.t_ns <= t_ns.back()) {
      throw std::runtime_error(gt_path.string() + ":" + std::to_string(r.line) +
                               ": timestamps not increasing");
    }
    t_ns.push_back(r.t_ns);
    t.t_imu_s.push_back(FromNs(r.t_ns));
    t.p_w_m.emplace_back(Number(gt_path, r, 0), Number(gt_path, r, 1), Number(gt_path, r, 2));
    t.R_w_m.push_back(QuatAt(gt_path, r, 3));
  }
  const int K = static_cast<int>(t_ns.size());
  t.w_true.t_s = t.w_meas.t_s = t.t_imu_s;
  t.w_true.w.resize(3 * n, K);
  t.w_meas.w.resize(3 * n, K);
  t.f_true.resize(3 * n, K);
  t.bias_true.resize(3 * n, K);
  t.C_true.assign(n, std::vector<Eigen::Matrix3d>(K));
  for (int i = 0; i < n; ++i) {
    const fs::path data_path = dir / t.imu_names[i] / "data.csv";
    const std::vector<Row> data = ReadCsv(data_path, 4);
    CheckTimes(data_path, data, t_ns, gt_path.string());
    const fs::path true_path = dir / t.imu_names[i] / "true.csv";
    const std::vector<Row> tru = ReadCsv(true_path, 19);
    CheckTimes(true_path, tru, t_ns, gt_path.string());
    for (int k = 0; k < K; ++k) {
      for (int a = 0; a < 3; ++a) {
        t.w_meas.w(3 * i + a, k) = Number(data_path, data[k], a);
        t.w_true.w(3 * i + a, k) = Number(true_path, tru[k], a);
        t.f_true(3 * i + a, k) = Number(true_path, tru[k], 3 + a);
        t.bias_true(3 * i + a, k) = Number(true_path, tru[k], 6 + a);
      }
      for (int e = 0; e < 9; ++e) t.C_true[i][k](e / 3, e % 3) = Number(true_path, tru[k], 9 + e);
    }
  }

  const fs::path cam_path = dir / "cam0" / "data.csv";
  const std::vector<Row> cam = ReadCsv(cam_path, 2);
  std::vector<int64_t> cam_ns;
  for (const Row& r : cam) {
    if (!cam_ns.empty() && r.t_ns <= cam_ns.back()) {
      throw std::runtime_error(cam_path.string() + ":" + std::to_string(r.line) +
                               ": timestamps not increasing");
    }
    cam_ns.push_back(r.t_ns);
    t.t_cam_s.push_back(FromNs(r.t_ns));
    ds.frame_files.push_back(r.cells[0]);
  }
  const fs::path poses_path = dir / "cam0" / "poses.csv";
  const std::vector<Row> poses = ReadCsv(poses_path, 6);
  CheckTimes(poses_path, poses, cam_ns, cam_path.string());
  for (const Row& r : poses) {
    if (r.cells[0] != "0" && r.cells[0] != "1") {
      throw std::runtime_error(poses_path.string() + ":" + std::to_string(r.line) +
                               ": valid flag '" + r.cells[0] + "' is not 0 or 1");
    }
    t.ref_valid.push_back(r.cells[0] == "1");
    t.R_w_m_ref.push_back(QuatAt(poses_path, r, 1));
  }
  const fs::path ctruth_path = dir / "cam0" / "truth.csv";
  const std::vector<Row> ctruth = ReadCsv(ctruth_path, 9);
  CheckTimes(ctruth_path, ctruth, cam_ns, cam_path.string());
  for (const Row& r : ctruth) {
    char* end = nullptr;
    const long long ex = std::strtoll(r.cells[0].c_str(), &end, 10);
    if (r.cells[0].empty() || *end != '\0') {
      throw std::runtime_error(ctruth_path.string() + ":" + std::to_string(r.line) +
                               ": exposure '" + r.cells[0] + "' is not an integer [ns]");
    }
    t.t_cam_exposure_s.push_back(FromNs(ex));
    t.p_w_m_cam.emplace_back(Number(ctruth_path, r, 1), Number(ctruth_path, r, 2),
                             Number(ctruth_path, r, 3));
    t.R_w_m_cam.push_back(QuatAt(ctruth_path, r, 4));
  }
  ValidateTrack(t, "dataset '" + dir_str + "'");
  return ds;
}

}  // namespace bacsim::data
