// Corner prediction and local refinement of tracked tags.
#include "bacsim/sim/tag_tracking.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <map>
#include <memory>

#include "bacsim/core/so3.h"

namespace bacsim::sim {
namespace {

struct FamilyDeleter {
  void operator()(apriltag_family_t* f) const { tag36h11_destroy(f); }
};

const apriltag_family_t& Family() {
  static const std::unique_ptr<apriltag_family_t, FamilyDeleter> family(tag36h11_create());
  return *family;
}

// Grey level at pixel coordinates u (nearest pixel); -1 outside the image.
int GreyAt(const GreyImage& im, const Eigen::Vector2d& u) {
  const int x = static_cast<int>(std::floor(u.x())), y = static_cast<int>(std::floor(u.y()));
  if (x < 0 || y < 0 || x >= im.width_px || y >= im.height_px) return -1;
  return im.px[static_cast<size_t>(y) * im.width_px + x];
}

}  // namespace

int TagCodeErrors(const GreyImage& image, const TagBoard& board, const Intrinsics& k, int tag_index,
                  const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m) {
  const apriltag_family_t& f = Family();
  const int id = board.ids.at(tag_index);
  if (id < 0 || id >= static_cast<int>(f.ncodes)) return -1;
  const int n = f.total_width, offset = (f.total_width - f.width_at_border) / 2;
  const double cell_m = board.params.tag_size_m / f.width_at_border;
  const Eigen::Vector3d& c = board.centers_w[tag_index];
  const Eigen::Matrix3d R_m_w = R_w_m.transpose();
  // Cell (x, y) of the tag's grid, row 0 at the top (+y of {W}), as WriteTagBoardPng draws it.
  auto grey = [&](int x, int y) {
    const Eigen::Vector3d X(c.x() + ((x + 0.5) - 0.5 * n) * cell_m, c.y() + (0.5 * n - (y + 0.5)) * cell_m, 0.0);
    Eigen::Vector2d u;
    return k.Project(R_m_w * (X - p_w_m), &u) ? GreyAt(image, u) : -1;
  };
  // Black and white levels: the border ring's and the white ring's cells at the middle of each side.
  const int mid = n / 2;
  const int black[4] = {grey(offset, mid), grey(n - 1 - offset, mid), grey(mid, offset), grey(mid, n - 1 - offset)};
  const int white[4] = {grey(0, mid), grey(n - 1, mid), grey(mid, 0), grey(mid, n - 1)};
  double b = 0.0, w = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (black[i] < 0 || white[i] < 0) return -1;
    b += 0.25 * black[i], w += 0.25 * white[i];
  }
  if (w - b < 30.0) return -1;
  const double threshold = 0.5 * (b + w);
  int errors = 0;
  for (uint32_t i = 0; i < f.nbits; ++i) {
    const int g = grey(static_cast<int>(f.bit_x[i]) + offset, static_cast<int>(f.bit_y[i]) + offset);
    if (g < 0) return -1;
    const bool white_bit = (f.codes[id] >> (f.nbits - 1 - i)) & 1u;
    errors += (g > threshold) != white_bit;
  }
  return errors;
}

void PredictPose(const BoardPose& last, const BoardPose* before_last, Eigen::Matrix3d* R_w_m, Eigen::Vector3d* p_w_m) {
  if (!before_last) {
    *R_w_m = last.R_w_m;
    *p_w_m = last.p_w_m;
    return;
  }
  // R(j) = R(j-1) * (R(j-2)^T R(j-1)): the same body-frame turn again; p likewise in {W}.
  const Eigen::Matrix3d step = before_last->R_w_m.transpose() * last.R_w_m;
  *R_w_m = core::ProjectToSO3(last.R_w_m * step);
  *p_w_m = 2.0 * last.p_w_m - before_last->p_w_m;
}

bool TrackTags(const GreyImage& image, const TagBoard& board, const Intrinsics& k, const Eigen::Matrix3d& R_w_m,
               const Eigen::Vector3d& p_w_m, const std::vector<int>& tag_ids, const TrackingParams& params,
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
      inside =
          inside && u.x() >= kRoom && u.y() >= kRoom && u.x() <= k.width_px - kRoom && u.y() <= k.height_px - kRoom;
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
  return static_cast<size_t>(pose.n_tags) == tags_tracked && pose.n_rejected == 0 && pose.rms_px <= params.max_rms_px;
}

}  // namespace bacsim::sim
