// The camera model: pinhole intrinsics from CameraParams, a grey global-shutter image rendered by
// OSMesa, seeded additive Gaussian pixel noise and optional motion blur.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bacsim/sim/params.h"
#include "bacsim/sim/pixel_rect.h"
#include "bacsim/sim/stage_clock.h"

typedef struct mjModel_ mjModel;
typedef struct mjData_ mjData;

namespace bacsim::sim {

class Renderer;

// Pinhole intrinsics of the vision frame {M} (x right, y down, z forward), square pixels.
struct Intrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;  // [px]
  double fy_px = 0.0;  // [px] (H/2) / tan(fovy/2)
  double cx_px = 0.0;  // [px] W/2: AprilTag's pixel coordinates have pixel centres at +0.5
  double cy_px = 0.0;  // [px] H/2

  static Intrinsics FromParams(const CameraParams& params);
  // Projects p_m (in {M}); false when the point is not in front of the camera.
  bool Project(const Eigen::Vector3d& p_m, Eigen::Vector2d* uv_px) const;
};

// 8-bit grey image, top row first, no padding.
struct GreyImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<uint8_t> px;
  void Resize(int w, int h) {
    width_px = w;
    height_px = h;
    px.resize(static_cast<size_t>(w) * h);
  }
};

// Additive Gaussian pixel noise with sigma in grey levels, rounded and clamped to 0..255.
// Frame k's noise comes from its own std::mt19937_64 stream seeded by (seed, k), so a frame's
// noise does not depend on which frames were drawn before it. Each 64-bit draw gives four 16-bit
// uniforms mapped through a table of the Gaussian inverse CDF at the 65536 bin midpoints (tails
// cut at 4.4 sigma), rounded to whole grey levels; this is what makes full-frame noise cost
// ~0.2 ms instead of ~8 ms (camera.cc generates the engine's numbers a block at a time).
class PixelNoise {
 public:
  PixelNoise(double sigma, uint64_t seed);
  // Adds frame frame_index's noise to image; with a region (clipped to the image), to its pixels
  // only, each the same noise as in the whole image.
  void Apply(uint64_t frame_index, GreyImage* image, const PixelRect* region = nullptr) const;
  double sigma() const { return sigma_; }
  // A new base seed (e.g. per Monte Carlo track); the table is kept.
  void Reseed(uint64_t seed) { seed_ = seed; }

 private:
  double sigma_;
  uint64_t seed_;
  std::vector<int8_t> offset_;  // noise in grey levels per 16-bit uniform
};

// Writes an 8-bit grey PNG (top row first). Throws naming the path when it cannot be written.
void WriteGreyPng(const uint8_t* px, int width_px, int height_px, const std::string& path);
// Reads a PNG as 8-bit grey (colour is converted to luma). Throws naming the path on failure.
GreyImage ReadGreyPng(const std::string& path);

// True pose of a MuJoCo camera in the vision convention: R_w_m = cam_xmat * diag(1, -1, -1).
Eigen::Matrix3d CameraRotationWM(const mjData* d, int camera_id);
Eigen::Vector3d CameraPositionW(const mjData* d, int camera_id);

// Renders the model's camera, adds pixel noise: one frame per Capture.
class Camera {
 public:
  // Throws when the camera is missing or its fovy in the model differs from params.fovy_deg.
  Camera(const mjModel* m, const CameraParams& params, uint64_t seed, const std::string& camera_name = "cam0");
  ~Camera();
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  // Renders the state d and adds noise; returns the noisy frame (valid until the next Capture).
  // With a region only its pixels are read back and noised, each the same as in the whole frame;
  // the rest of the frame is 0 (black, no noise).
  const GreyImage& Capture(const mjData* d, const PixelRect* region = nullptr);
  // Motion blur: the mean of the renders of the states over the exposure, then noise.
  const GreyImage& Capture(const std::vector<const mjData*>& sub_exposure_states, const PixelRect* region = nullptr);

  // Noise streams of a new base seed, frame index back to 0 (one camera serving many tracks).
  void Reseed(uint64_t seed) {
    noise_.Reseed(seed);
    frame_index_ = 0;
  }
  // The noise stream index of the next Capture: frame j of a track keeps its noise however the
  // frames are split among threads.
  void SetFrameIndex(uint64_t frame_index) { frame_index_ = frame_index; }

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const CameraParams& params() const { return params_; }
  int camera_id() const;
  uint64_t frame_count() const { return frame_index_; }
  const GreyImage& frame() const { return frame_; }
  Renderer& renderer() { return *renderer_; }
  const PixelNoise& noise() const { return noise_; }
  // Time spent rendering and noising so far (render and noise; the other stages are the
  // CameraReference's), kept across Reseed.
  CameraStageTimes& stage_times() { return times_; }
  const CameraStageTimes& stage_times() const { return times_; }

 private:
  CameraParams params_;
  Intrinsics intrinsics_;
  std::unique_ptr<Renderer> renderer_;
  PixelNoise noise_;
  uint64_t frame_index_ = 0;
  GreyImage frame_;
  std::vector<uint16_t> accumulator_;
  CameraStageTimes times_;
};

}  // namespace bacsim::sim
