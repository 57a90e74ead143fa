// The camera orientation reference of one track: render the state, add pixel noise, detect the
// tags where the screen is expected, solve the board pose. One object per thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/sim/board_pose.h"
#include "bacsim/sim/camera.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/sim/tag_tracking.h"

namespace bacsim::sim {

// Where the detector looks.
enum class RoiSource {
  kFullFrame,    // the whole image
  kRenderState,  // the screen's bounding box seen from the rendered camera pose (simulation only)
  kTracking,     // the screen's box seen from the previous measured pose; full frame when there is none
};

struct CameraReferenceParams {
  DetectorParams detector;
  BoardPoseParams pose;
  // The whole frame, for the runner and simulate alike: with only the screen region rendered,
  // the black rest costs AprilTag little (bench_camera BM_Pipeline, noise 1, fast 1: 2.68 ms a
  // frame whole, 2.72 ms in the region, one core), and the detections do not depend on a
  // predicted region's tiling.
  RoiSource roi = RoiSource::kFullFrame;
  double roi_margin_px = 24.0;  // [px] grown around the predicted screen box
  std::string camera_name = "cam0";
  // Render, read back and noise the whole frame (needed to write frames). Otherwise only the
  // screen's box seen from the rendered state, grown by roi_margin_px + 4 px, together with the
  // detector's region grown by 4 px (the corner refinement's reach): the rest of the frame is
  // background, left black and noise-free, and every pixel the detector's result depends on is
  // the same as in the whole frame. Frames are the same either way inside that region.
  bool whole_frame = false;
  // Frames in which the screen's texture is magnified everywhere (ScreenTexelsPerPixel below
  // kMagnifiedTexelsPerPixel) are rendered without mipmaps (Renderer::SetMipmapping): the same
  // pixels, a third less rasterising. False: always MuJoCo's mipmapped filtering.
  bool skip_mipmaps_when_magnified = true;
  // With CameraParams.tracking (and the joint solver): how tags are tracked between detections.
  TrackingParams tracking;
};

// The texels-per-pixel bound under which a frame is rendered without mipmaps: llvmpipe switches
// to minification at 1 (level of detail 0), per 2 x 2 pixel quad; 5% margin for the grid
// sampling of ScreenTexelsPerPixel and the quads' finite differences.
inline constexpr double kMagnifiedTexelsPerPixel = 0.95;

class CameraReference {
 public:
  CameraReference(const mjModel* m, const CameraParams& camera, const TagBoard& board, uint64_t seed,
                  const CameraReferenceParams& params = {});

  // Measures the camera pose from the frame of state d (taken at t_s); nullopt is a missing frame
  // (too few tags), counted in missing_frames().
  std::optional<BoardPose> Measure(const mjData* d, double t_s);
  // The same with the pixel noise of frame `frame_index` of the current seed.
  std::optional<BoardPose> Measure(const mjData* d, double t_s, uint64_t frame_index) {
    camera_.SetFrameIndex(frame_index);
    return Measure(d, t_s);
  }
  // Starts a new track: pixel-noise seed, frame index 0, no previous pose, counters cleared.
  void Reset(uint64_t seed) {
    camera_.Reseed(seed);
    previous_.reset();
    history_[0].reset();
    history_[1].reset();
    frames_ = 0;
    missing_ = 0;
    frames_tracked_ = 0;
    tracking_lost_ = 0;
  }
  // Motion blur: the frame is the mean of the renders of the sub-exposure states.
  std::optional<BoardPose> Measure(const std::vector<const mjData*>& sub_exposure_states, double t_s);

  // The last noisy frame as an 8-bit grey PNG. Throws std::logic_error unless the frame is whole
  // (CameraReferenceParams.whole_frame).
  void WriteFramePng(const std::string& path) const;

  const GreyImage& frame() const { return camera_.frame(); }
  const PixelRect& last_roi() const { return roi_; }
  // The part of the last frame that was rendered and noised (the whole image with whole_frame).
  const PixelRect& last_capture_region() const { return capture_region_; }
  // Frames rendered without mipmaps so far (skip_mipmaps_when_magnified).
  uint64_t frames_without_mipmaps() const { return frames_without_mipmaps_; }
  const std::vector<TagDetection>& last_detections() const { return detections_; }
  double last_t_s() const { return last_t_s_; }
  uint64_t frames() const { return frames_; }
  uint64_t missing_frames() const { return missing_; }
  // Frames measured from tracked tags; frames where tracking was tried but did not fit (detected
  // afresh then). The others were detected by AprilTag (keyframes, no usable previous pose).
  uint64_t frames_tracked() const { return frames_tracked_; }
  uint64_t tracking_lost() const { return tracking_lost_; }
  // Whether the last frame was measured from tracked tags.
  bool last_tracked() const { return last_tracked_; }
  // Time per stage so far (render and noise are the camera's), kept across Reset.
  const CameraStageTimes& stage_times() const { return camera_.stage_times(); }
  Camera& camera() { return camera_; }
  const TagBoard& board() const { return board_; }
  const CameraReferenceParams& params() const { return params_; }

 private:
  // The detector's region and the capture region for the state d (the mid-exposure state).
  void PlanFrame(const mjData* d);
  // Measures the frame just captured, frame `index` of the track.
  std::optional<BoardPose> Detect(uint64_t index);
  // The pose from tags tracked from the previous frames; nullopt when not applicable or lost.
  std::optional<BoardPose> Track(uint64_t index);
  // Tags tracked from the predicted pose; nullopt unless they refine, fit and read right.
  std::optional<BoardPose> TrackFrom(const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m);
  // Mipmaps off when the screen's texture is magnified in every one of the n states.
  void ChooseMipmapping(const mjData* const* states, size_t n);

  Camera camera_;
  TagBoard board_;
  CameraReferenceParams params_;
  TagDetector detector_;
  PixelRect roi_;
  PixelRect capture_region_;
  int texture_w_ = 0, texture_h_ = 0;  // the screen face's texture; 0: not found, mipmaps kept
  uint64_t frames_without_mipmaps_ = 0;
  std::vector<TagDetection> detections_;
  std::optional<BoardPose> previous_;
  struct Measured {
    uint64_t index;
    BoardPose pose;
  };
  std::optional<Measured> history_[2];  // the last two measured frames, newest first
  bool last_tracked_ = false;
  uint64_t frames_tracked_ = 0;
  uint64_t tracking_lost_ = 0;
  double last_t_s_ = 0.0;
  uint64_t frames_ = 0;
  uint64_t missing_ = 0;
};

}  // namespace bacsim::sim
