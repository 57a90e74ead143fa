// Tag tracking between frames, as fiducial pipelines do between full detections: each tag's
// corners predicted from the previous measured poses (constant velocity on SO(3) and in
// translation), projected through the camera model, refined locally to sub-pixel. Only what a
// real camera pipeline has: previous measurements, the board layout and the intrinsics.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bacsim/sim/board_pose.h"
#include "bacsim/sim/camera.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::sim {

struct TrackingParams {
  // Frames whose index is a multiple of this are detected afresh (and the tracking history starts
  // again there), so the frames of a track can be split among threads in blocks of this many
  // without changing any result. It also brings back tags lost to an occlusion.
  int keyframe_every = 30;
  // A tracked frame is accepted only when every tracked tag refines, none is rejected by the pose
  // solve, and the refined corners fit the solved pose to this RMS; else it is detected afresh.
  double max_rms_px = 0.5;
  // [px] The wide search across each predicted edge: at most this, and at most 1.5 tag cells
  // (the edge between the border and a white data cell is 2 cells inside the outer edge).
  double search_px = 14.0;
  // A tracked tag showing more wrong code bits than this at the solved pose fails the frame.
  int max_code_errors = 2;
};

// The pose of frame j from those of frames j-1 (last) and j-2 (before_last, may be null: then the
// last pose itself): the relative motion from j-2 to j-1 applied once more, in the camera frame.
void PredictPose(const BoardPose& last, const BoardPose* before_last, Eigen::Matrix3d* R_w_m, Eigen::Vector3d* p_w_m);

// The tags `tag_ids` of the board found around their corners projected from the pose
// (R_w_m, p_w_m): a wide rising-edge search, then the detector's own sub-pixel refinement from
// there. Tags whose predicted corners are not all inside the image (2 px from its border) are
// left out: they are leaving the view. False when a tag inside does not refine (occluded, the
// prediction too far off) or none is left. The detections carry the ids and corners only
// (hamming 0, no per-tag pose).
bool TrackTags(const GreyImage& image, const TagBoard& board, const Intrinsics& k, const Eigen::Matrix3d& R_w_m,
               const Eigen::Vector3d& p_w_m, const std::vector<int>& tag_ids, const TrackingParams& params,
               std::vector<TagDetection>* detections);

// The number of tag `tag_index`'s 36 code bits that the image shows wrong, the cells' centres
// projected from the pose (R_w_m, p_w_m) and thresholded halfway between the tag's black border
// and its white ring; -1 when a cell is outside the image or the contrast is too low. Tracking
// never decodes, so this is what keeps a tracked pose from locking onto a neighbouring tag.
int TagCodeErrors(const GreyImage& image, const TagBoard& board, const Intrinsics& k, int tag_index,
                  const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m);

// Whether a pose solved from tracked tags is accepted (TrackingParams.max_rms_px, all tags kept).
bool TrackedPoseFits(const BoardPose& pose, size_t tags_tracked, const TrackingParams& params);

}  // namespace bacsim::sim
