// Consistency of the rendered camera's stated frame covariance: over one long rendered track of a
// scenario (its track motion, the runner's camera settings), each measured frame's
//   NEES = d^T cov_rot^-1 d,   d = Log(R_w_m,true^T R_w_m,meas)  (right perturbation, {M})
// against the simulator's exact exposure pose, mean 3 when cov_rot is right. Also the corner noise
// that would make it so (sigma_eff: cov_rot = sigma^2 [(J^T J)^-1]_rot, so NEES sigma^2 / 3 is the
// variance the pose error implies), the corner residual of the fit, the detected corners' error
// against the exact projection, and the share of that error the pose cannot absorb (each tag's
// corners moved along their own diagonals, out of or into the tag: a tag drawn larger or smaller).
//
// usage: bench_frame_nees [SCENARIO=paper] [SECONDS=60] [SEED=scenario seed]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bacsim/core/quantile.h"
#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/core/so3.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: bench-local shorthand

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "paper";
  const double seconds = argc > 2 ? std::atof(argv[2]) : 60.0;
  scenario::Scenario sc = scenario::LoadScenario(scenario::FindScenarioFile(name));
  const uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : sc.seed;
  if (!sc.camera.render) {
    std::fprintf(stderr, "scenario '%s' has no rendered camera\n", name.c_str());
    return 2;
  }
  const sim::RigSpec rig = runner::RigOf(sc);
  const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
  const std::string texture =
      (std::filesystem::temp_directory_path() / ("bacsim_frame_nees_board_" + name + ".png")).string();
  const sim::ScreenModel screen = sim::MakeScreenModel(board, texture);
  sim::RigSimulator simulator(rig, screen);
  sim::CameraReference camera(simulator.mujoco().model(), sc.camera, board, 0);
  const sim::Intrinsics& k = camera.camera().intrinsics();
  sim::SimOptions opt;
  opt.duration_s = seconds;
  opt.imu_rate_hz = sc.imu_rate_hz;
  const sim::Motion motion =
      sim::MakeMotion(sc.motion, sc.screen.distance_m, seconds, sim::TrackStreamSeed(seed, 0, sim::kMotionStream));
  camera.Reset(sim::TrackStreamSeed(seed, 0, noise::kCameraStream));

  std::vector<double> nees_resid;  // NEES had the covariance used the residual variance, unfloored
  std::vector<double> nees, sigma_stated, sigma_eff2, rms_fit, err_true, dil_share_res, dil_share_true, ang;
  const sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    sim::CameraReading r;
    const auto pose = camera.Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    const core::Vec3 d = core::Log(f.R_w_m.transpose() * pose->R_w_m);
    const double e = d.dot(pose->cov_rot.ldlt().solve(d));
    nees.push_back(e);
    ang.push_back(d.norm());
    const int n_pts = 4 * pose->n_tags;
    const double dof = std::max(1, 2 * n_pts - 6);
    const sim::BoardPoseParams& bp = camera.params().pose;
    const double sigma2 = std::max(bp.residual_variance_factor * pose->rms_px * pose->rms_px * n_pts / dof,
                                   bp.min_sigma_px * bp.min_sigma_px);
    sigma_stated.push_back(std::sqrt(sigma2));
    sigma_eff2.push_back(e * sigma2 / 3.0);
    const double resid2 = pose->rms_px * pose->rms_px * n_pts / dof;
    nees_resid.push_back(e * sigma2 / resid2);  // as if residual_variance_factor were 1, no floor
    rms_fit.push_back(pose->rms_px);
    // Corner errors against the exact projection and the fit's residuals, per used tag.
    double ss_true = 0.0, ss_true_dil = 0.0, ss_res = 0.0, ss_res_dil = 0.0;
    for (const sim::TagDetection& det : camera.last_detections()) {
      const auto it = std::find(pose->tag_ids.begin(), pose->tag_ids.end(), det.id);
      if (it == pose->tag_ids.end()) continue;
      const int j = static_cast<int>(std::find(board.ids.begin(), board.ids.end(), det.id) - board.ids.begin());
      const auto cw = board.CornersW(j);
      for (int which = 0; which < 2; ++which) {
        const Eigen::Matrix3d& R = which == 0 ? f.R_w_m : pose->R_w_m;
        const Eigen::Vector3d& p = which == 0 ? f.p_w_m : pose->p_w_m;
        Eigen::Vector2d u[4], c = Eigen::Vector2d::Zero();
        for (int q = 0; q < 4; ++q) {
          k.Project(R.transpose() * (cw[q] - p), &u[q]);
          c += u[q] / 4.0;
        }
        double dil = 0.0, ss = 0.0;
        for (int q = 0; q < 4; ++q) {
          const Eigen::Vector2d res = det.corners_px[q] - u[q];
          dil += res.dot((u[q] - c).normalized()) / 4.0;
          ss += res.squaredNorm();
        }
        (which == 0 ? ss_true : ss_res) += ss;
        (which == 0 ? ss_true_dil : ss_res_dil) += 4.0 * dil * dil;
      }
    }
    err_true.push_back(std::sqrt(ss_true / n_pts));
    dil_share_true.push_back(ss_true_dil / ss_true);
    dil_share_res.push_back(ss_res_dil / ss_res);
    return r;
  };
  simulator.Simulate(motion, opt, seed, 0, hook);
  double mean_nees = 0.0, mean_eff2 = 0.0;
  for (size_t i = 0; i < nees.size(); ++i) mean_nees += nees[i] / nees.size(), mean_eff2 += sigma_eff2[i] / nees.size();
  std::printf("scenario %s, seed %llu, %.0f s rendered track, %zu frames measured\n", name.c_str(),
              static_cast<unsigned long long>(seed), seconds, nees.size());
  std::printf("  frame NEES (rotation, 3 dof): mean %.3f, median %.3f (expected 3, 2.37)\n", mean_nees,
              core::UpperMedian(nees));
  double mean_resid = 0.0;
  for (double v : nees_resid) mean_resid += v / nees_resid.size();
  std::printf("  frame NEES with the unfloored residual variance: mean %.3f, median %.3f\n", mean_resid,
              core::UpperMedian(nees_resid));
  std::printf("  rotation error: median %.5f deg\n", core::UpperMedian(ang) * 180.0 / M_PI);
  std::printf("  corner sigma: stated median %.4f px, implied by the pose errors %.4f px (rms over frames)\n",
              core::UpperMedian(sigma_stated), std::sqrt(mean_eff2));
  std::printf("  corner rms: fit residual median %.4f px, against the exact projection %.4f px\n",
              core::UpperMedian(rms_fit), core::UpperMedian(err_true));
  std::printf("  tag-dilation share of the squared corner error: residual %.3f, against exact %.3f (median)\n",
              core::UpperMedian(dil_share_res), core::UpperMedian(dil_share_true));
  return 0;
}
