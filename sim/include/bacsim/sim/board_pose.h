// AprilTag detection (tag36h11) and the pose of the camera relative to the tag board {W}:
// (a) joint: one pose solve over all corners of all accepted tags (homography initialisation, then
//     Gauss-Newton on the reprojection error), or
// (b) averaged: each tag's pose from AprilTag's own estimator, the rotations averaged on SO(3)
//     (core::MeanRotation), as the paper does.
// Tags whose pose disagrees with the others are rejected; frames with too few tags give no pose.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "bacsim/sim/camera.h"
#include "bacsim/sim/pixel_rect.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::sim {

struct TagDetection {
  int id = -1;
  int hamming = 0;  // bits corrected
  double decision_margin = 0.0;
  std::array<Eigen::Vector2d, 4> corners_px;  // [px] full-image pixels, AprilTag order p[0..3]
  bool has_pose = false;                      // AprilTag's per-tag pose (estimate_tag_pose)
  Eigen::Matrix3d R_m_tag = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_m_tag = Eigen::Vector3d::Zero();  // [m]
  double pose_error = 0.0;                            // AprilTag's object-space error of that pose
};

struct DetectorParams {
  int threads = 1;             // AprilTag worker threads
  double quad_decimate = 2.0;  // quad search on a 1/decimate image; corners refined at full res
  double quad_sigma = 0.0;     // [px] Gaussian blur before the quad search
  bool refine_edges = true;    // snap quad edges to the full-resolution gradient
  double decode_sharpening = 0.25;
  int min_white_black_diff = 40;  // [grey levels] tiles of lower contrast are skipped: with pixel
                                  // noise this keeps flat screen areas out of the quad search
  int max_hamming = 1;            // detections with more corrected bits are dropped
  bool refine_corners = true;     // own sub-pixel refinement of the outer corners from the
                                  // black/white crossing along each border edge (board_pose.cc)
};

// Owns an AprilTag detector with the tag36h11 family. Not thread safe: one per thread.
class TagDetector {
 public:
  explicit TagDetector(const DetectorParams& params = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detects tags inside roi (the whole image when roi is null or empty after clipping). With
  // per_tag_pose the AprilTag pose of each tag (size tag_size_m, intrinsics k) is filled in.
  std::vector<TagDetection> Detect(const GreyImage& image, const PixelRect* roi = nullptr,
                                   const Intrinsics* k = nullptr, double tag_size_m = 0.0) const;

  const DetectorParams& params() const { return params_; }

 private:
  DetectorParams params_;
  void* family_ = nullptr;    // apriltag_family_t*
  void* detector_ = nullptr;  // apriltag_detector_t*
};

enum class BoardSolver { kJoint, kAveraged };

// How the joint solve states its frame covariance; the pose estimate is the same under both.
//   kBorderLines: each tag's corners are the crossings of its four border lines (how the corners
//     are found), whose offsets (variance s_o^2) and turns about their midpoints (ends moving
//     +-1 px along the normal, s_a^2) are independent; both variances from the fit's residual by
//     moments (the residual split per tag into its lines' offsets and turns), and the covariance
//     the least-squares pose's: (J^T J)^-1 J^T S J (J^T J)^-1, S = s_o^2 S_o + s_a^2 S_a.
//   kResidual: independent corners of one variance, sigma^2 [(J^T J)^-1]_rot, sigma^2 = SSR / (2n - 6).
enum class FrameCovariance { kBorderLines, kResidual };

struct BoardPoseParams {
  BoardSolver solver = BoardSolver::kJoint;
  int min_tags = 3;                // fewer accepted tags: the frame is missing
  double reject_rms_px = 1.0;      // joint: a tag's RMS reprojection error above
  double reject_rms_factor = 4.0;  //   max(reject_rms_px, factor * median tag RMS) is rejected
  double reject_angle_deg = 1.5;   // averaged: a tag's rotation further than this from the
                                   //   robust mean is rejected
  int max_iterations = 15;         // Gauss-Newton iterations
  // Joint: the frame covariance model (FrameCovariance). The corner variances are the model's
  // moments times residual_variance_factor, floored at min_sigma_px^2. Measured against the exact
  // exposure pose (bench_frame_nees; docs/reference-weighting.md): with kBorderLines the factor is
  // 1 (mean frame NEES 3.01 on paper's track motion, 3.22 on white's calibration motion); with
  // kResidual it was 0.54 (3.00 on the track motion, but 4.6 on the calibration motion, 7.9 in its
  // slowest fifth, where the tag edges stay aligned with the pixel axes and the lines' offsets, which
  // the pose sees, carry more of the error than their turns). The floor only keeps a noise-free
  // render's frame finite.
  FrameCovariance covariance = FrameCovariance::kBorderLines;
  double residual_variance_factor = 1.0;  // [-]
  double min_sigma_px = 0.002;            // [px] floor of the corner noise used for the covariance
};

// The camera pose measured from the board: x_w = R_w_m * x_m + p_w_m.
struct BoardPose {
  Eigen::Matrix3d R_w_m = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();  // [m] camera centre in {W}
  // [rad^2] covariance of the rotation error d in R_w_m = R_true * Exp(d), d in {M}: joint, from
  // the Gauss-Newton normal matrix times the corner residual variance; averaged, the scatter of
  // the per-tag rotations divided by their number.
  Eigen::Matrix3d cov_rot = Eigen::Matrix3d::Zero();
  int n_tags = 0;            // tags used
  int n_rejected = 0;        // tags detected but rejected (disagreeing or unknown id)
  double rms_px = 0.0;       // [px] RMS corner reprojection error of the used tags
  std::vector<int> tag_ids;  // ids of the tags used
};

// The board pose from the detections; nullopt when fewer than params.min_tags tags remain.
std::optional<BoardPose> SolveBoardPose(const TagBoard& board, const Intrinsics& k,
                                        const std::vector<TagDetection>& detections,
                                        const BoardPoseParams& params = {});

// How RefineTagCorners searches across each border edge.
struct CornerRefineParams {
  double max_reach_px = 3.0;     // [px] search half-width across the edge, at most ...
  double reach_fraction = 0.12;  // ... this fraction of the edge's length
  double max_move_px = 2.0;      // [px] a corner moving further fails the refinement
  int max_points = 40;           // crossings sampled per edge (one per 2 px, at least 6)
  // Only black-to-white crossings going outwards (the border's outer edge): a wide search then
  // does not snap to the edge between the black border and a white data cell inside it.
  bool rising_only = false;
};

// Sub-pixel refinement of a tag's four outer corners (AprilTag order) in place, from corners
// within the search reach. False, corners unchanged, when an edge is too short (< 8 px), leaves
// the image, lacks contrast along most of its length or a corner moves too far.
bool RefineTagCorners(const GreyImage& image, std::array<Eigen::Vector2d, 4>* corners,
                      const CornerRefineParams& params = {});

// Bounding box in the image of the screen face seen from the pose (R_w_m, p_w_m), grown by
// margin_px and clipped to the image; empty when the screen is not in view. When part of the
// screen is behind the camera the whole image is returned.
PixelRect PredictBoardRoi(const TagBoard& board, const Intrinsics& k, const Eigen::Matrix3d& R_w_m,
                          const Eigen::Vector3d& p_w_m, double margin_px);

// How many texels of the screen's texture (texture_w x texture_h texels over the screen face) one
// pixel step spans at most, seen from the pose (R_w_m, p_w_m): the largest singular value of
// d(s, t) / d(x, y) (s, t in texels, x, y in pixels), which bounds the length of the texel step of
// any pixel step (llvmpipe takes its level of detail from those of the x and y steps), over a
// 9 x 9 grid of the screen face. Above 1 the texture is minified somewhere. Infinity
// when the camera is not in front of the face within its extent (then the screen box's sides may
// be in view, where the texture is squeezed) or the face is seen edge-on.
double ScreenTexelsPerPixel(const TagBoard& board, int texture_w, int texture_h, const Intrinsics& k,
                            const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m);

}  // namespace bacsim::sim
