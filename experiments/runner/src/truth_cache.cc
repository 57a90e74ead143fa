#include "bacsim/core/number_text.h"
#include "bacsim/runner/truth_cache.h"

#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/text_io.h"

namespace bacsim::runner {

using core::Fnv1a64;
using core::Hex64;
using core::WriteAtomically;

namespace {

constexpr const char* kMagic = "bacsim-truth-cache 1";

std::string Num(double v) { return core::ExactNumber(v); }

class KeyText {
 public:
  KeyText& operator()(const std::string& name, const std::string& value) {
    os_ << name << " " << value << "\n";
    return *this;
  }
  KeyText& operator()(const std::string& name, double value) { return (*this)(name, Num(value)); }
  std::string str() const { return os_.str(); }

 private:
  std::ostringstream os_;
};

class Writer {
 public:
  void Count(int64_t n) { Raw(&n, sizeof(n)); }
  void D(double v) { Raw(&v, sizeof(v)); }
  template <class M>
  void Mat(const M& m) {  // row-major
    for (int r = 0; r < m.rows(); ++r)
      for (int c = 0; c < m.cols(); ++c) D(m(r, c));
  }
  std::string& bytes() { return bytes_; }

 private:
  void Raw(const void* p, size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, size_t at) : bytes_(bytes), at_(at) {}
  bool ok() const { return ok_; }
  bool at_end() const { return at_ == bytes_.size(); }
  int64_t Count() {
    int64_t n = 0;
    Raw(&n, sizeof(n));
    if (n < 0 || n > (int64_t{1} << 32)) ok_ = false;
    return ok_ ? n : 0;
  }
  double D() {
    double v = 0.0;
    Raw(&v, sizeof(v));
    return v;
  }
  template <class M>
  void Mat(M* m) {
    for (int r = 0; r < m->rows(); ++r)
      for (int c = 0; c < m->cols(); ++c) (*m)(r, c) = D();
  }

 private:
  void Raw(void* p, size_t n) {
    if (!ok_ || bytes_.size() - at_ < n) {
      ok_ = false;
      return;
    }
    std::memcpy(p, bytes_.data() + at_, n);
    at_ += n;
  }
  const std::string& bytes_;
  size_t at_;
  bool ok_ = true;
};

// The line starting at *at (without its newline); advances past it. False at the end.
bool Line(const std::string& s, size_t* at, std::string* line) {
  const size_t nl = s.find('\n', *at);
  if (nl == std::string::npos) return false;
  *line = s.substr(*at, nl - *at);
  *at = nl + 1;
  return true;
}

}  // namespace

std::string TruthCacheProblem(const std::string& value) {
  if (value.empty()) return "must be a folder or 'off', got ''";
  if (value == kTruthCacheOff) return "";
  std::string lower;
  for (char ch : value) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (const char* word : {"off", "none", "no", "false", "0", "disable", "disabled"})
    if (lower == word)
      return "'" + value + "' is ambiguous: write 'off' to turn the cache off, or ./" + value +
             " for a folder of that name";
  std::error_code ec;
  const auto st = std::filesystem::status(value, ec);
  if (std::filesystem::exists(st) && !std::filesystem::is_directory(st))
    return value + ": exists and is not a folder (a folder or 'off')";
  return "";
}

std::string TruthCacheFolder(const std::string& value, const std::string& out_dir) {
  if (value.empty()) return (std::filesystem::path(out_dir) / "truth").string();
  if (const std::string why = TruthCacheProblem(value); !why.empty())
    throw std::invalid_argument("truth cache: " + why);
  return value == kTruthCacheOff ? std::string() : value;
}

std::string TruthKey(const scenario::Scenario& c, const TruthRequest& r, const sim::CameraReferenceParams& cam,
                     const std::string& model_file_bytes, const std::string& texture_bytes) {
  KeyText k;
  k("format", kMagic)("seed", std::to_string(c.seed))("track_id", std::to_string(r.track_id));
  k("duration_s", r.duration_s)("reference_until_s", r.reference_until_s);
  k("frames", std::to_string(r.frame_offset) + " mod " + std::to_string(r.frame_stride));
  k("imu_rate_hz", c.imu_rate_hz)("substeps", r.substeps)("imus", static_cast<double>(c.imus.size()));
  for (size_t i = 0; i < c.imus.size(); ++i) {
    const core::Mat3 R = c.imus[i].R_m_i();
    std::string v;
    for (int a = 0; a < 9; ++a) v += Num(R(a / 3, a % 3)) + " ";
    for (int a = 0; a < 3; ++a) v += Num(c.imus[i].position_m[a]) + (a < 2 ? " " : "");
    k("imu" + std::to_string(i) + "_R_m_i_position_m", v);
  }
  const sim::MotionParams& m = r.motion;
  k("motion.kind", m.kind)("motion.rate_rms_dps", m.rate_rms_dps)("motion.bandwidth_hz", m.bandwidth_hz);
  k("motion.max_tilt_deg", m.max_tilt_deg)("motion.translation_rms_m", m.translation_rms_m);
  k("motion.pivot_fraction", m.pivot_fraction);
  const sim::CameraParams& p = c.camera;
  k("camera.rate_hz", p.rate_hz)("camera.width_px", p.width_px)("camera.height_px", p.height_px);
  k("camera.fovy_deg", p.fovy_deg)("camera.pixel_noise_sigma", p.pixel_noise_sigma);
  k("camera.motion_blur_s", p.motion_blur_s)("camera.time_offset_s", p.time_offset_s);
  k("camera.render", p.render ? 1.0 : 0.0)("camera.synthetic_noise_deg", p.synthetic_noise_deg);
  const sim::ScreenParams& s = c.screen;
  k("screen.distance_m", s.distance_m)("screen.tag_size_m", s.tag_size_m)("screen.rows", s.rows);
  k("screen.cols", s.cols)("screen.gap_m", s.gap_m)("screen.margin_m", s.margin_m);
  const sim::DetectorParams& d = cam.detector;
  k("detector.threads", d.threads)("detector.quad_decimate", d.quad_decimate)("detector.quad_sigma", d.quad_sigma);
  k("detector.refine_edges", d.refine_edges ? 1.0 : 0.0)("detector.decode_sharpening", d.decode_sharpening);
  k("detector.min_white_black_diff", d.min_white_black_diff)("detector.max_hamming", d.max_hamming);
  k("detector.refine_corners", d.refine_corners ? 1.0 : 0.0);
  const sim::BoardPoseParams& b = cam.pose;
  k("pose.solver", static_cast<int>(b.solver))("pose.min_tags", b.min_tags)("pose.reject_rms_px", b.reject_rms_px);
  k("pose.reject_rms_factor", b.reject_rms_factor)("pose.reject_angle_deg", b.reject_angle_deg);
  k("pose.max_iterations", b.max_iterations)("pose.min_sigma_px", b.min_sigma_px);
  k("pose.residual_variance_factor", b.residual_variance_factor)("pose.covariance", static_cast<int>(b.covariance));
  k("camera.tracking", c.camera.tracking ? 1.0 : 0.0)("tracking.keyframe_every", cam.tracking.keyframe_every);
  k("tracking.max_rms_px", cam.tracking.max_rms_px)("tracking.search_px", cam.tracking.search_px);
  k("roi", static_cast<int>(cam.roi))("roi_margin_px", cam.roi_margin_px)("camera_name", cam.camera_name);
  k("model_file_fnv1a", Hex64(Fnv1a64(model_file_bytes)))("texture_fnv1a", Hex64(Fnv1a64(texture_bytes)));
  return k.str();
}

void WriteCachedTruth(const std::string& path, const std::string& key, const CachedTruth& truth) {
  const data::Track& t = truth.track;
  const int K = t.NumImuSamples(), F = t.NumFrames();
  const int N = static_cast<int>(t.w_true.w.rows() / 3);
  if (t.w_true.w.cols() != K || t.f_true.rows() != 3 * N || t.f_true.cols() != K ||
      static_cast<int>(t.R_w_m.size()) != K || static_cast<int>(t.p_w_m.size()) != K ||
      static_cast<int>(t.t_cam_exposure_s.size()) != F || static_cast<int>(t.R_w_m_cam.size()) != F ||
      static_cast<int>(t.p_w_m_cam.size()) != F || static_cast<int>(t.R_w_m_ref.size()) != F ||
      static_cast<int>(t.ref_valid.size()) != F || static_cast<int>(truth.cov.size()) != F) {
    throw std::invalid_argument("truth cache " + path + ": the track's fields disagree in size");
  }
  Writer w;
  w.Count(K);
  w.Count(N);
  w.Count(F);
  w.D(t.time_offset_s);
  for (int k = 0; k < K; ++k) w.D(t.t_imu_s[k]);
  for (int k = 0; k < K; ++k) w.Mat(t.R_w_m[k]);
  for (int k = 0; k < K; ++k) w.Mat(t.p_w_m[k].transpose());
  for (int k = 0; k < K; ++k) w.Mat(t.w_true.w.col(k).transpose());
  for (int k = 0; k < K; ++k) w.Mat(t.f_true.col(k).transpose());
  for (int j = 0; j < F; ++j) w.D(t.t_cam_s[j]);
  for (int j = 0; j < F; ++j) w.D(t.t_cam_exposure_s[j]);
  for (int j = 0; j < F; ++j) w.Mat(t.R_w_m_cam[j]);
  for (int j = 0; j < F; ++j) w.Mat(t.p_w_m_cam[j].transpose());
  for (int j = 0; j < F; ++j) w.Mat(t.R_w_m_ref[j]);
  for (int j = 0; j < F; ++j) w.D(t.ref_valid[j] ? 1.0 : 0.0);
  for (int j = 0; j < F; ++j) w.Mat(truth.cov[j]);
  const std::string& payload = w.bytes();
  std::string file = std::string(kMagic) + "\nkey " + std::to_string(key.size()) + "\n" + key + "payload " +
                     std::to_string(payload.size()) + " " + Hex64(Fnv1a64(payload)) + "\n";
  file += payload;
  WriteAtomically(path, file, core::Parent::kCreate);  // the cache folder is created
}

std::optional<CachedTruth> ReadCachedTruth(const std::string& path, const std::string& key, std::string* why_not) {
  const auto fail = [&](const std::string& why) -> std::optional<CachedTruth> {
    if (why_not) *why_not = why;
    return std::nullopt;
  };
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec))) return fail("no file " + path);
  // Through the one reader: a FIFO or a folder in the cache is an error naming it, not a hang.
  const std::string bytes = core::ReadTextFile(path, std::numeric_limits<long long>::max());
  size_t at = 0;
  std::string line;
  if (!Line(bytes, &at, &line) || line != kMagic) return fail(path + ": not a truth cache of this format");
  if (!Line(bytes, &at, &line) || line.rfind("key ", 0) != 0) return fail(path + ": no key");
  const size_t key_size = std::strtoull(line.c_str() + 4, nullptr, 10);
  if (bytes.size() - at < key_size) return fail(path + ": truncated key");
  if (bytes.compare(at, key_size, key) != 0 || key_size != key.size()) return fail(path + ": stale (another key)");
  at += key_size;
  if (!Line(bytes, &at, &line) || line.rfind("payload ", 0) != 0) return fail(path + ": no payload line");
  std::istringstream pl(line.substr(8));
  size_t payload_size = 0;
  std::string hash;
  pl >> payload_size >> hash;
  if (bytes.size() - at != payload_size) return fail(path + ": truncated payload");
  if (Hex64(Fnv1a64(bytes.substr(at))) != hash) return fail(path + ": damaged payload (checksum)");

  Reader r(bytes, at);
  CachedTruth out;
  data::Track& t = out.track;
  const int K = static_cast<int>(r.Count()), N = static_cast<int>(r.Count()), F = static_cast<int>(r.Count());
  if (!r.ok()) return fail(path + ": bad counts");
  t.time_offset_s = r.D();
  t.t_imu_s.resize(K);
  for (int k = 0; k < K; ++k) t.t_imu_s[k] = r.D();
  t.R_w_m.resize(K);
  for (int k = 0; k < K; ++k) r.Mat(&t.R_w_m[k]);
  t.p_w_m.resize(K);
  for (int k = 0; k < K; ++k) r.Mat(&t.p_w_m[k]);
  t.w_true.t_s = t.t_imu_s;
  t.w_true.w.resize(3 * N, K);
  t.f_true.resize(3 * N, K);
  for (int k = 0; k < K; ++k)
    for (int a = 0; a < 3 * N; ++a) t.w_true.w(a, k) = r.D();
  for (int k = 0; k < K; ++k)
    for (int a = 0; a < 3 * N; ++a) t.f_true(a, k) = r.D();
  t.t_cam_s.resize(F);
  t.t_cam_exposure_s.resize(F);
  t.R_w_m_cam.resize(F);
  t.p_w_m_cam.resize(F);
  t.R_w_m_ref.resize(F);
  t.ref_valid.resize(F);
  out.cov.resize(F);
  for (int j = 0; j < F; ++j) t.t_cam_s[j] = r.D();
  for (int j = 0; j < F; ++j) t.t_cam_exposure_s[j] = r.D();
  for (int j = 0; j < F; ++j) r.Mat(&t.R_w_m_cam[j]);
  for (int j = 0; j < F; ++j) r.Mat(&t.p_w_m_cam[j]);
  for (int j = 0; j < F; ++j) r.Mat(&t.R_w_m_ref[j]);
  for (int j = 0; j < F; ++j) t.ref_valid[j] = r.D() != 0.0;
  for (int j = 0; j < F; ++j) r.Mat(&out.cov[j]);
  if (!r.ok() || !r.at_end()) return fail(path + ": payload does not match its counts");
  return out;
}

}  // namespace bacsim::runner
