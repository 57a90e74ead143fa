// Plan the frame (detector's region, capture region, mipmaps) -> render and noise -> detect ->
// board pose.
#include "bacsim/sim/camera_reference.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <stdexcept>

#include "bacsim/sim/render.h"
#include "bacsim/sim/rig_model.h"

namespace bacsim::sim {

namespace {

// The corner refinement samples up to 3 px outside a tag's border, bilinearly: 4 px around the
// detector's region cover every pixel it reads.
constexpr int kRefineReachPx = 4;

PixelRect Union(const PixelRect& a, const PixelRect& b) {
  if (a.Empty()) return b;
  if (b.Empty()) return a;
  return PixelRect{std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

}  // namespace

CameraReference::CameraReference(const mjModel* m, const CameraParams& camera, const TagBoard& board, uint64_t seed,
                                 const CameraReferenceParams& params)
    : camera_(m, camera, seed, params.camera_name), board_(board), params_(params), detector_(params.detector) {
  if (params.tracking.keyframe_every < 1 || !(params.tracking.max_rms_px > 0.0) ||
      !(params.tracking.search_px >= 3.0)) {
    throw std::invalid_argument(
        "CameraReference: TrackingParams need keyframe_every >= 1, "
        "max_rms_px > 0, search_px >= 3");
  }
  // Mipmaps may be skipped when the screen face carries the model's only texture, once across the
  // face (texrepeat 1 1, not uniform): then its texel density is the texture's size over the board.
  const int screen = mj_name2id(m, mjOBJ_GEOM, kScreenGeom);
  int textured_others = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const int mat = m->geom_matid[g];
    if (g != screen && mat >= 0 && m->mat_texid[mat] >= 0) ++textured_others;
  }
  const int mat = screen >= 0 ? m->geom_matid[screen] : -1;
  const int tex = mat >= 0 ? m->mat_texid[mat] : -1;
  if (tex >= 0 && textured_others == 0 && m->tex_type[tex] == mjTEXTURE_2D && m->mat_texrepeat[2 * mat] == 1.0f &&
      m->mat_texrepeat[2 * mat + 1] == 1.0f && !m->mat_texuniform[mat]) {
    texture_w_ = m->tex_width[tex];
    texture_h_ = m->tex_height[tex];
  }
}

void CameraReference::PlanFrame(const mjData* d) {
  const Intrinsics& k = camera_.intrinsics();
  const Eigen::Matrix3d R_w_m = CameraRotationWM(d, camera_.camera_id());
  const Eigen::Vector3d p_w_m = CameraPositionW(d, camera_.camera_id());
  const PixelRect whole{0, 0, k.width_px, k.height_px};
  switch (params_.roi) {
    case RoiSource::kFullFrame:
      roi_ = whole;
      break;
    case RoiSource::kRenderState:
      roi_ = PredictBoardRoi(board_, k, R_w_m, p_w_m, params_.roi_margin_px);
      break;
    case RoiSource::kTracking:
      roi_ = previous_ ? PredictBoardRoi(board_, k, previous_->R_w_m, previous_->p_w_m, params_.roi_margin_px) : whole;
      break;
  }
  if (params_.whole_frame) {
    capture_region_ = whole;
    return;
  }
  const PixelRect screen = PredictBoardRoi(board_, k, R_w_m, p_w_m, params_.roi_margin_px + kRefineReachPx);
  const PixelRect detected =
      roi_.Area() == whole.Area() ? PixelRect{} : roi_.GrownClipped(kRefineReachPx, k.width_px, k.height_px);
  capture_region_ = Union(screen, detected);
}

void CameraReference::ChooseMipmapping(const mjData* const* states, size_t n) {
  bool magnified = params_.skip_mipmaps_when_magnified && texture_w_ > 0;
  for (size_t i = 0; magnified && i < n; ++i) {
    const mjData* d = states[i];
    magnified = ScreenTexelsPerPixel(board_, texture_w_, texture_h_, camera_.intrinsics(),
                                     CameraRotationWM(d, camera_.camera_id()),
                                     CameraPositionW(d, camera_.camera_id())) < kMagnifiedTexelsPerPixel;
  }
  camera_.renderer().SetMipmapping(!magnified);
  if (magnified) ++frames_without_mipmaps_;
}

std::optional<BoardPose> CameraReference::Measure(const mjData* d, double t_s) {
  const uint64_t index = camera_.frame_count();
  PlanFrame(d);
  ChooseMipmapping(&d, 1);
  camera_.Capture(d, &capture_region_);
  last_t_s_ = t_s;
  return Detect(index);
}

std::optional<BoardPose> CameraReference::Measure(const std::vector<const mjData*>& sub_exposure_states, double t_s) {
  if (sub_exposure_states.empty()) {
    throw std::invalid_argument("CameraReference::Measure: no sub-exposure states");
  }
  const uint64_t index = camera_.frame_count();
  // The mid-exposure state predicts where the screen is.
  PlanFrame(sub_exposure_states[sub_exposure_states.size() / 2]);
  ChooseMipmapping(sub_exposure_states.data(), sub_exposure_states.size());
  camera_.Capture(sub_exposure_states, &capture_region_);
  last_t_s_ = t_s;
  return Detect(index);
}

std::optional<BoardPose> CameraReference::TrackFrom(const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m) {
  const TrackingParams& tp = params_.tracking;
  bool found = false;
  {
    StageTimer timer(&camera_.stage_times().track);
    found = TrackTags(camera_.frame(), board_, camera_.intrinsics(), R_w_m, p_w_m, board_.ids, tp, &detections_);
  }
  std::optional<BoardPose> pose;
  if (found) {
    StageTimer timer(&camera_.stage_times().pose);
    pose = SolveBoardPose(board_, camera_.intrinsics(), detections_, params_.pose);
  }
  if (!pose || !TrackedPoseFits(*pose, detections_.size(), tp)) return std::nullopt;
  StageTimer timer(&camera_.stage_times().track);
  for (const TagDetection& t : detections_) {
    const int j = static_cast<int>(std::find(board_.ids.begin(), board_.ids.end(), t.id) - board_.ids.begin());
    const int errors = TagCodeErrors(camera_.frame(), board_, camera_.intrinsics(), j, pose->R_w_m, pose->p_w_m);
    if (errors < 0 || errors > tp.max_code_errors) return std::nullopt;
  }
  return pose;
}

std::optional<BoardPose> CameraReference::Track(uint64_t index) {
  const TrackingParams& tp = params_.tracking;
  const uint64_t in_block = index % static_cast<uint64_t>(tp.keyframe_every);
  if (!camera_.params().tracking || params_.pose.solver != BoardSolver::kJoint || in_block == 0 || !history_[0] ||
      history_[0]->index + 1 != index) {
    return std::nullopt;
  }
  // The frame before last only from this block: the history starts again at each keyframe.
  const bool two = in_block >= 2 && history_[1] && history_[1]->index + 2 == index;
  Eigen::Matrix3d R_w_m;
  Eigen::Vector3d p_w_m;
  PredictPose(history_[0]->pose, two ? &history_[1]->pose : nullptr, &R_w_m, &p_w_m);
  std::optional<BoardPose> pose = TrackFrom(R_w_m, p_w_m);
  // The motion changed (a stop, a fast turn): once more from the last pose itself.
  if (!pose && two) pose = TrackFrom(history_[0]->pose.R_w_m, history_[0]->pose.p_w_m);
  if (!pose) ++tracking_lost_;
  return pose;
}

std::optional<BoardPose> CameraReference::Detect(uint64_t index) {
  ++frames_;
  const Intrinsics& k = camera_.intrinsics();
  detections_.clear();
  std::optional<BoardPose> pose = Track(index);
  last_tracked_ = pose.has_value();
  if (pose) {
    ++frames_tracked_;
  } else {
    detections_.clear();
    if (!roi_.Empty()) {
      StageTimer timer(&camera_.stage_times().detect);
      const bool per_tag = params_.pose.solver == BoardSolver::kAveraged;
      detections_ =
          detector_.Detect(camera_.frame(), &roi_, per_tag ? &k : nullptr, per_tag ? board_.params.tag_size_m : 0.0);
    }
    StageTimer timer(&camera_.stage_times().pose);
    pose = SolveBoardPose(board_, k, detections_, params_.pose);
  }
  if (!pose) ++missing_;
  previous_ = pose;
  if (pose) {
    history_[1] = std::move(history_[0]);
    history_[0] = Measured{index, *pose};
  } else {
    history_[0].reset();
    history_[1].reset();
  }
  return pose;
}

void CameraReference::WriteFramePng(const std::string& path) const {
  if (!params_.whole_frame) {
    throw std::logic_error(
        "CameraReference::WriteFramePng: only the screen region of the frame "
        "was rendered; set CameraReferenceParams.whole_frame to write frames");
  }
  const GreyImage& f = camera_.frame();
  WriteGreyPng(f.px.data(), f.width_px, f.height_px, path);
}

}  // namespace bacsim::sim
