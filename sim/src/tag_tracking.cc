// Corner prediction and local refinement of tracked tags.
#include "bacsim/sim/tag_tracking.h"

#include <algorithm>
#include <map>

#include "bacsim/fusion/so3.h"

namespace bacsim::sim {

void PredictPose(const BoardPose& last, const BoardPose* before_last, Eigen::Matrix3d* R_w_m,
                 Eigen::Vector3d* p_w_m) {
  if (!before_last) {
    *R_w_m = last.R_w_m;
    *p_w_m = last.p_w_m;
    return;
  }
  // R(j) = R(j-1) * (R(j-2)^T R(j-1)): the same body-frame turn again; p likewise in {W}.
  const Eigen::Matrix3d step = before_last->R_w_m.transpose() * last.R_w_m;
  *R_w_m = fusion::ProjectToSO3(last.R_w_m * step);
  *p_w_m = 2.0 * last.p_w_m - before_last->p_w_m;
}

bool TrackTags(const GreyImage& image, const TagBoard& board, const Intrinsics& k,
               const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m,
               const std::vector<int>& tag_ids, const TrackingParams& params,
               std::vector<TagDetection>* detections) {
  detections->clear();
  if (tag_ids.empty()) return false;
  std::map<int, int> index_of_id;
  for (size_t j = 0; j < board.ids.size(); ++j) index_of_id[board.ids[j]] = static_cast<int>(j);
  constexpr double kRoom = 2.0;  // [px]
  const Eigen::Matrix3d R_m_w = R_w_m.transpose();
  for (int id : tag_ids) {
    const auto it = index_of_id.find(id);
    if (it == index_of_id.end()) return false;
    const auto corners_w = board.CornersW(it->second);
    TagDetection t;
    t.id = id;
    for (int c = 0; c < 4; ++c) {
      if (!k.Project(R_m_w * (corners_w[c] - p_w_m), &t.corners_px[c])) return false;
    }
    // A tag leaving the image is dropped (the detector finds whole tags only): corners within
    // 2 px of the border. The search may reach outside; samples there are skipped.
    bool inside = true;
    double edge_px = 0.0;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector2d& u = t.corners_px[c];
      inside = inside && u.x() >= kRoom && u.y() >= kRoom && u.x() <= k.width_px - kRoom && u.y() <= k.height_px - kRoom;
      edge_px = std::max(edge_px, (t.corners_px[(c + 1) % 4] - u).norm());
    }
    if (!inside) continue;
    // A tag of 8 cells across (tag36h11's black border included): at most 1.5 cells.
    const double search = std::min(params.search_px, 1.5 * edge_px / 8.0);
    CornerRefineParams wide;
    wide.max_reach_px = search;
    wide.reach_fraction = 1.0;
    wide.max_move_px = search * 1.5;  // a corner of two edges each moved by `search`
    wide.rising_only = true;
    wide.max_points = 12;  // a start for the fine pass, which samples up to 40
    // Then the detector's own refinement from there.
    if (!RefineTagCorners(image, &t.corners_px, wide) || !RefineTagCorners(image, &t.corners_px)) return false;
    for (const Eigen::Vector2d& u : t.corners_px) {
      if (!(u.x() >= 1.0 && u.y() >= 1.0 && u.x() <= k.width_px - 1.0 && u.y() <= k.height_px - 1.0)) return false;
    }
    detections->push_back(t);
  }
  return !detections->empty();
}

bool TrackedPoseFits(const BoardPose& pose, size_t tags_tracked, const TrackingParams& params) {
  return static_cast<size_t>(pose.n_tags) == tags_tracked && pose.n_rejected == 0 &&
         pose.rms_px <= params.max_rms_px;
}

}  // namespace bacsim::sim
