// Camera model: intrinsics, pixel noise, motion blur, PNG output.
#include "bacsim/sim/camera.h"

#include <mujoco/mujoco.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "bacsim/sim/render.h"

namespace bacsim::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTableBits = 16;
constexpr int kTableSize = 1 << kTableBits;

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Gaussian inverse CDF at the bin midpoints (k + 0.5) / 65536 by Newton's method, walking out
// from the median so each solve starts next to its root; symmetric by construction.
std::vector<double> InverseCdfTable() {
  std::vector<double> z(kTableSize);
  double zk = 0.0;
  for (int k = kTableSize / 2; k < kTableSize; ++k) {
    const double p = (k + 0.5) / kTableSize;
    for (int it = 0; it < 50; ++it) {
      const double pdf = std::exp(-0.5 * zk * zk) / std::sqrt(2.0 * kPi);
      const double step = (NormalCdf(zk) - p) / pdf;
      zk -= step;
      if (std::abs(step) < 1e-12) break;
    }
    z[k] = zk;
    z[kTableSize - 1 - k] = -zk;
  }
  return z;
}

// std::mt19937_64 (same seeding from a seed sequence, same numbers), generating a whole state of
// 312 numbers at a time in loops without dependencies between their iterations, which the
// compiler vectorises: the noise of a frame takes 76,800 numbers, and the standard engine's
// one-at-a-time generation and tempering were half of PixelNoise::Apply.
class Mt19937_64 {
 public:
  static constexpr size_t kStateSize = 312;

  explicit Mt19937_64(std::seed_seq& seq) {
    // [rand.eng.mers] seed(q): two 32-bit words of q per state word, low word first; an all-zero
    // state (ignoring the low r bits of the first word) becomes 2^63.
    uint32_t a[2 * kStateSize];
    seq.generate(a, a + 2 * kStateSize);
    bool zero = true;
    for (size_t k = 0; k < kStateSize; ++k) {
      x_[k] = static_cast<uint64_t>(a[2 * k]) | static_cast<uint64_t>(a[2 * k + 1]) << 32;
      zero = zero && (k == 0 ? (x_[0] & kUpperMask) == 0 : x_[k] == 0);
    }
    if (zero) x_[0] = uint64_t{1} << 63;
  }

  // Skips the next kStateSize numbers (the state advances as NextBlock's does).
  void SkipBlock() { Twist(); }

  // The next kStateSize numbers of the engine, in order.
  void NextBlock(uint64_t* out) {
    Twist();
    for (size_t k = 0; k < kStateSize; ++k) {
      uint64_t z = x_[k];
      z ^= (z >> 29) & 0x5555555555555555ULL;
      z ^= (z << 17) & 0x71d67fffeda60000ULL;
      z ^= (z << 37) & 0xfff7eee000000000ULL;
      z ^= z >> 43;
      out[k] = z;
    }
  }

 private:
  static constexpr size_t kShift = 156;  // m
  static constexpr uint64_t kUpperMask = ~uint64_t{0} << 31;
  static constexpr uint64_t kLowerMask = ~kUpperMask;
  static constexpr uint64_t kMatrixA = 0xb5026f5aa96619e9ULL;

  static uint64_t Step(uint64_t xk, uint64_t xk1, uint64_t xkm) {
    const uint64_t y = (xk & kUpperMask) | (xk1 & kLowerMask);
    return xkm ^ (y >> 1) ^ ((uint64_t{0} - (y & 1)) & kMatrixA);
  }
  void Twist() {
    for (size_t k = 0; k < kStateSize - kShift; ++k) x_[k] = Step(x_[k], x_[k + 1], x_[k + kShift]);
    for (size_t k = kStateSize - kShift; k < kStateSize - 1; ++k)
      x_[k] = Step(x_[k], x_[k + 1], x_[k + kShift - kStateSize]);
    x_[kStateSize - 1] = Step(x_[kStateSize - 1], x_[0], x_[kShift - 1]);
  }

  uint64_t x_[kStateSize];
};

}  // namespace

Intrinsics Intrinsics::FromParams(const CameraParams& params) {
  if (params.width_px < 1 || params.height_px < 1) {
    throw std::invalid_argument("Intrinsics: CameraParams width_px/height_px must be >= 1, got " +
                                std::to_string(params.width_px) + " x " + std::to_string(params.height_px));
  }
  if (!(params.fovy_deg > 0.0 && params.fovy_deg < 180.0)) {
    throw std::invalid_argument("Intrinsics: CameraParams.fovy_deg must be in (0, 180), got " +
                                std::to_string(params.fovy_deg));
  }
  Intrinsics k;
  k.width_px = params.width_px;
  k.height_px = params.height_px;
  k.fy_px = 0.5 * params.height_px / std::tan(0.5 * params.fovy_deg * kPi / 180.0);
  k.fx_px = k.fy_px;
  k.cx_px = 0.5 * params.width_px;
  k.cy_px = 0.5 * params.height_px;
  return k;
}

bool Intrinsics::Project(const Eigen::Vector3d& p_m, Eigen::Vector2d* uv_px) const {
  if (!(p_m.z() > 1e-9)) return false;
  *uv_px = Eigen::Vector2d(fx_px * p_m.x() / p_m.z() + cx_px, fy_px * p_m.y() / p_m.z() + cy_px);
  return true;
}

PixelNoise::PixelNoise(double sigma, uint64_t seed) : sigma_(sigma), seed_(seed) {
  if (!(sigma >= 0.0) || sigma > 1000.0) {
    throw std::invalid_argument("PixelNoise: sigma must be in [0, 1000] grey levels, got " + std::to_string(sigma));
  }
  if (sigma == 0.0) return;
  static const std::vector<double> z = InverseCdfTable();
  offset_.resize(kTableSize);
  for (int k = 0; k < kTableSize; ++k) {
    // The noise in 1/16 grey levels, then rounded to a whole grey level (half up): adding it to
    // a grey level v and rounding, (16 v + q4 + 8) >> 4, is v + ((q4 + 8) >> 4).
    const int q4 = static_cast<int>(std::lround(std::min(2000.0, std::max(-2000.0, 16.0 * sigma * z[k]))));
    offset_[k] = static_cast<int8_t>((q4 + 8) >> 4);
  }
}

void PixelNoise::Apply(uint64_t frame_index, GreyImage* image, const PixelRect* region) const {
  if (offset_.empty()) return;
  const int w = image->width_px;
  const PixelRect r = region ? region->GrownClipped(0, w, image->height_px) : PixelRect{0, 0, w, image->height_px};
  if (r.Empty()) return;
  std::seed_seq seq{static_cast<uint32_t>(seed_), static_cast<uint32_t>(seed_ >> 32),
                    static_cast<uint32_t>(frame_index), static_cast<uint32_t>(frame_index >> 32)};
  Mt19937_64 rng(seq);
  uint8_t* p = image->px.data();
  const int8_t* table = offset_.data();
  // Pixel i takes the 16-bit uniform i % 4 (from the low bits) of draw i / 4, a block of
  // kStateSize draws at a time: first the noise of the block's pixels from the table, then
  // value + noise clamped to 0..255 (a loop the compiler vectorises). Within a region, pixel i
  // gets the same draw as in the whole image: blocks before, between and after the region's
  // pixels are skipped (the engine still advances), and only the region's row pieces are noised.
  constexpr size_t kBlock = Mt19937_64::kStateSize;
  constexpr size_t kPixels = 4 * kBlock;
  uint64_t draws[kBlock];
  int8_t noise[kPixels];
  const size_t first = static_cast<size_t>(r.y0) * w + r.x0;
  const size_t end = static_cast<size_t>(r.y1 - 1) * w + r.x1;
  for (size_t i = 0; i < end; i += kPixels) {
    if (i + kPixels <= first) {
      rng.SkipBlock();
      continue;
    }
    rng.NextBlock(draws);
    const size_t block_end = std::min(end, i + kPixels);
    // The region's row pieces [row + x0, row + x1) that overlap [i, block_end).
    const int y_first = std::max<int>(r.y0, static_cast<int>(i / w));
    const int y_last = std::min<int>(r.y1 - 1, static_cast<int>((block_end - 1) / w));
    for (int y = y_first; y <= y_last; ++y) {
      const size_t a = std::max(i, static_cast<size_t>(y) * w + r.x0);
      const size_t b = std::min(block_end, static_cast<size_t>(y) * w + r.x1);
      if (a >= b) continue;
      for (size_t d = (a - i) / 4; d < (b - i + 3) / 4; ++d) {
        const uint64_t u = draws[d];
        noise[4 * d] = table[u & 0xffff];
        noise[4 * d + 1] = table[(u >> 16) & 0xffff];
        noise[4 * d + 2] = table[(u >> 32) & 0xffff];
        noise[4 * d + 3] = table[u >> 48];
      }
      uint8_t* q = p + i;
      for (size_t k = a - i; k < b - i; ++k) {
        const int g = q[k] + noise[k];
        q[k] = static_cast<uint8_t>(g < 0 ? 0 : (g > 255 ? 255 : g));
      }
    }
  }
}

void WriteGreyPng(const uint8_t* px, int width_px, int height_px, const std::string& path) {
  if (!px || width_px < 1 || height_px < 1) {
    throw std::invalid_argument("WriteGreyPng: empty image for '" + path + "'");
  }
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (!fp) throw std::runtime_error("WriteGreyPng: cannot open '" + path + "' for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
    throw std::runtime_error("WriteGreyPng: libpng failed writing '" + path + "'");
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, width_px, height_px, 8, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 1);
  png_write_info(png, info);
  for (int y = 0; y < height_px; ++y) {
    png_write_row(png, const_cast<uint8_t*>(px) + static_cast<size_t>(y) * width_px);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(fp) != 0) throw std::runtime_error("WriteGreyPng: error closing '" + path + "'");
}

GreyImage ReadGreyPng(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    throw std::runtime_error("ReadGreyPng: cannot read '" + path + "': " + image.message);
  }
  image.format = PNG_FORMAT_GRAY;
  GreyImage out;
  out.Resize(static_cast<int>(image.width), static_cast<int>(image.height));
  if (!png_image_finish_read(&image, nullptr, out.px.data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    throw std::runtime_error("ReadGreyPng: cannot decode '" + path + "': " + message);
  }
  return out;
}

Eigen::Matrix3d CameraRotationWM(const mjData* d, int camera_id) {
  Eigen::Matrix3d R_w_gl;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R_w_gl(r, c) = d->cam_xmat[9 * camera_id + 3 * r + c];
  }
  return R_w_gl * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
}

Eigen::Vector3d CameraPositionW(const mjData* d, int camera_id) {
  return Eigen::Vector3d(d->cam_xpos[3 * camera_id], d->cam_xpos[3 * camera_id + 1], d->cam_xpos[3 * camera_id + 2]);
}

Camera::Camera(const mjModel* m, const CameraParams& params, uint64_t seed, const std::string& camera_name)
    : params_(params), intrinsics_(Intrinsics::FromParams(params)), noise_(params.pixel_noise_sigma, seed) {
  renderer_ = std::make_unique<Renderer>(m, camera_name, params.width_px, params.height_px);
  const double fovy_model = m->cam_fovy[renderer_->camera_id()];
  if (std::abs(fovy_model - params.fovy_deg) > 1e-6) {
    throw std::invalid_argument("Camera: camera '" + camera_name + "' has fovy " + std::to_string(fovy_model) +
                                " deg in the model but " + std::to_string(params.fovy_deg) +
                                " deg in CameraParams.fovy_deg");
  }
  frame_.Resize(params.width_px, params.height_px);
}

Camera::~Camera() = default;

int Camera::camera_id() const { return renderer_->camera_id(); }

const GreyImage& Camera::Capture(const mjData* d, const PixelRect* region) {
  {
    StageTimer timer(&times_.render);
    renderer_->RenderGrey(d, frame_.px.data(), region);
  }
  StageTimer timer(&times_.noise);
  noise_.Apply(frame_index_++, &frame_, region);
  return frame_;
}

const GreyImage& Camera::Capture(const std::vector<const mjData*>& sub_exposure_states, const PixelRect* region) {
  if (sub_exposure_states.empty()) {
    throw std::invalid_argument("Camera::Capture: no sub-exposure states");
  }
  if (sub_exposure_states.size() == 1) return Capture(sub_exposure_states[0], region);
  if (sub_exposure_states.size() > 256) {
    throw std::invalid_argument("Camera::Capture: at most 256 sub-exposure states, got " +
                                std::to_string(sub_exposure_states.size()));
  }
  {
    StageTimer timer(&times_.render);
    accumulator_.assign(frame_.px.size(), 0);
    for (const mjData* d : sub_exposure_states) {
      renderer_->RenderGrey(d, frame_.px.data(), region);
      for (size_t i = 0; i < frame_.px.size(); ++i) accumulator_[i] += frame_.px[i];
    }
    const uint32_t n = static_cast<uint32_t>(sub_exposure_states.size());
    for (size_t i = 0; i < frame_.px.size(); ++i) {
      frame_.px[i] = static_cast<uint8_t>((accumulator_[i] + n / 2) / n);
    }
  }
  StageTimer timer(&times_.noise);
  noise_.Apply(frame_index_++, &frame_, region);
  return frame_;
}

}  // namespace bacsim::sim
