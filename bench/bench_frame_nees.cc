// Consistency of the rendered camera's stated frame covariance: over one long rendered track of a
// scenario (its track motion, the runner's camera settings), each measured frame's
//   NEES = d^T cov_rot^-1 d,   d = Log(R_w_m,true^T R_w_m,meas)  (right perturbation, {M})
// against the simulator's exact exposure pose, mean 3 when cov_rot is right. Also the corner noise
// that would make it so (sigma_eff: cov_rot = sigma^2 [(J^T J)^-1]_rot, so NEES sigma^2 / 3 is the
// variance the pose error implies), the corner residual of the fit, the detected corners' error
// against the exact projection, and the share of that error the pose cannot absorb (each tag's
// corners moved along their own diagonals, out of or into the tag: a tag drawn larger or smaller).
//
// Each frame's covariance is also recomputed here, at the solver's pose from its detections, under
// other corner models (the pose is the same, only the covariance differs): the residual's
// (FrameCovariance::kResidual) with factor 1 and 0.54, one nuisance dilation per tag (marginalised,
// or random), one variance per tag, and the border lines' (kBorderLines, as the solver's default):
// each one's NEES mean, median and mean by quintile of the true angular rate.
//
// usage: bench_frame_nees [SCENARIO=paper] [SECONDS=60] [SEED=scenario seed] [MOTION=track|calibration]
//                        [CSV]
// CSV: one row per measured frame: index, each model's NEES (in the order printed), the true rate
// [rad/s], tags used, rotation error d [rad] (3 values, {M}), tracked (1) or detected, mipmaps off this frame (1),
// camera distance from the board's origin [m], the view's tilt [rad], the tag edges' mean angle to
// the nearest pixel axis [deg].
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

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

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

// The joint solve's linearisation at its solution, four points a used tag: the Jacobian of each
// corner's residual (projection minus detection) in the left perturbation of R_m_w and t_m (the
// solver's; its covariance is R_w_m's right one), the residual, and the unit image direction from
// the tag's projected centre to the projected corner (a dilation's direction).
struct FramePoints {
  std::vector<Mat26> J;
  std::vector<Eigen::Vector2d> e, dir, uv;
  Mat6 JtJ = Mat6::Zero();
  double ssr = 0.0;
  int tags = 0;
  double edge_axis_deg = 0.0;  // [deg] mean angle of the projected tag edges to the nearest pixel axis
};

FramePoints Linearise(const sim::TagBoard& board, const sim::Intrinsics& k, const sim::BoardPose& pose,
                      const std::vector<sim::TagDetection>& dets) {
  FramePoints fp;
  const Eigen::Matrix3d R_m_w = pose.R_w_m.transpose();
  const Eigen::Vector3d t_m = -R_m_w * pose.p_w_m;
  for (const sim::TagDetection& det : dets) {
    if (std::find(pose.tag_ids.begin(), pose.tag_ids.end(), det.id) == pose.tag_ids.end()) continue;
    const int j = static_cast<int>(std::find(board.ids.begin(), board.ids.end(), det.id) - board.ids.begin());
    const auto cw = board.CornersW(j);
    Eigen::Vector2d uv[4], c = Eigen::Vector2d::Zero();
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector3d Xc = R_m_w * cw[q] + t_m;
      uv[q] = Eigen::Vector2d(k.fx_px * Xc.x() / Xc.z() + k.cx_px, k.fy_px * Xc.y() / Xc.z() + k.cy_px);
      c += uv[q] / 4.0;
    }
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector2d edge = uv[(q + 1) % 4] - uv[q];
      const double a = std::fmod(std::abs(std::atan2(edge.y(), edge.x())) * 180.0 / M_PI, 90.0);
      fp.edge_axis_deg += std::min(a, 90.0 - a) / (4.0 * pose.tag_ids.size());
    }
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector3d RX = R_m_w * cw[q], Xc = RX + t_m;
      const double iz = 1.0 / Xc.z();
      Eigen::Matrix<double, 2, 3> J_e_Xc;
      J_e_Xc << k.fx_px * iz, 0.0, -k.fx_px * Xc.x() * iz * iz, 0.0, k.fy_px * iz, -k.fy_px * Xc.y() * iz * iz;
      Mat26 J;
      J.leftCols<3>() = -J_e_Xc * core::Hat(RX);
      J.rightCols<3>() = J_e_Xc;
      fp.J.push_back(J);
      fp.e.push_back(uv[q] - det.corners_px[q]);
      fp.dir.push_back((uv[q] - c).normalized());
      fp.uv.push_back(uv[q]);
      fp.JtJ += J.transpose() * J;
      fp.ssr += fp.e.back().squaredNorm();
    }
    ++fp.tags;
  }
  return fp;
}

// The solver's own model: sigma^2 [(J^T J)^-1]_rot, sigma^2 = max(factor SSR / (2n - 6), floor^2).
Eigen::Matrix3d ResidualCov(const FramePoints& fp, double factor, double floor_px) {
  const double dof = std::max(1, 2 * static_cast<int>(fp.e.size()) - 6);
  const double sigma2 = std::max(factor * fp.ssr / dof, floor_px * floor_px);
  return (sigma2 * fp.JtJ.ldlt().solve(Mat6::Identity())).topLeftCorner<3, 3>();
}

// One nuisance dilation per tag (its corners moved by delta_t along dir): the corner noise from the
// residual left after fitting pose and dilations (2n - 6 - m dof). marginal: the augmented normal
// matrix's pose block (the dilations marginalised: the covariance of the estimate that fits
// them); otherwise the plain estimate's with the dilations random, their variance from the
// fitted ones: (J^T J)^-1 (sigma^2 J^T J + sigma_d^2 J^T D D^T J) (J^T J)^-1.
Eigen::Matrix3d DilationCov(const FramePoints& fp, double factor, double floor_px, bool marginal) {
  const int n = static_cast<int>(fp.e.size()), m = fp.tags, q = 6 + m;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(q, q);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(q);
  N.topLeftCorner<6, 6>() = fp.JtJ;
  for (int i = 0; i < n; ++i) {
    const int t = 6 + i / 4;
    N.block<6, 1>(0, t) += fp.J[i].transpose() * fp.dir[i];
    N(t, t) += 1.0;
    g.head<6>() += fp.J[i].transpose() * fp.e[i];
    g(t) += fp.dir[i].dot(fp.e[i]);
  }
  N.bottomLeftCorner(m, 6) = N.topRightCorner(6, m).transpose();
  const Eigen::MatrixXd Ninv = N.ldlt().solve(Eigen::MatrixXd::Identity(q, q));
  const double ssr_left = std::max(0.0, fp.ssr - g.dot(Ninv * g));
  const double sigma2 = std::max(factor * ssr_left / std::max(1, 2 * n - 6 - m), floor_px * floor_px);
  if (marginal) return sigma2 * Ninv.topLeftCorner<3, 3>();
  const Eigen::VectorXd delta = Ninv * g;
  const double sigma2_d =
      std::max(0.0, (delta.tail(m).squaredNorm() - sigma2 * Ninv.bottomRightCorner(m, m).trace()) / m);
  const Eigen::MatrixXd JtD = N.topRightCorner(6, m);
  const Mat6 H = fp.JtJ.ldlt().solve(Mat6::Identity());
  return (H * (sigma2 * fp.JtJ + sigma2_d * JtD * JtD.transpose()) * H).topLeftCorner<3, 3>();
}

// One corner variance per tag from its own residual (8 values less its leverage), the plain
// estimate's covariance (J^T J)^-1 (sum_t sigma_t^2 J_t^T J_t) (J^T J)^-1.
Eigen::Matrix3d PerTagCov(const FramePoints& fp, double factor, double floor_px) {
  const Mat6 H = fp.JtJ.ldlt().solve(Mat6::Identity());
  Mat6 meat = Mat6::Zero();
  for (int t = 0; t < fp.tags; ++t) {
    Mat6 JtJ_t = Mat6::Zero();
    double ss = 0.0;
    for (int i = 4 * t; i < 4 * t + 4; ++i) JtJ_t += fp.J[i].transpose() * fp.J[i], ss += fp.e[i].squaredNorm();
    const double leverage = (H * JtJ_t).trace();
    meat += std::max(factor * ss / std::max(1.0, 8.0 - leverage), floor_px * floor_px) * JtJ_t;
  }
  return (H * meat * H).topLeftCorner<3, 3>();
}

// A tag's 8 corner coordinates as functions of its 4 border lines (line q through corners q and
// q + 1): columns 0-3 each line's offset along its normal, columns 4-7 each line's turn about its
// midpoint, by its ends moving +-1 px along the normal; from the projected corners.
Eigen::Matrix<double, 8, 8> LineModes(const Eigen::Vector2d* uv) {
  auto corners = [&](const Eigen::Matrix<double, 8, 1>& x) {
    Eigen::Vector2d p[4], t[4];  // a point and the direction of each line
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector2d a = uv[q], b = uv[(q + 1) % 4], mid = 0.5 * (a + b);
      const Eigen::Vector2d dir = (b - a).normalized(), nrm(-dir.y(), dir.x());
      const double half = 0.5 * (b - a).norm();
      p[q] = mid + x(q) * nrm;
      t[q] = (dir * half + x(4 + q) * nrm).normalized();
    }
    Eigen::Matrix<double, 8, 1> c;
    for (int q = 0; q < 4; ++q) {  // corner q: lines q - 1 and q
      const int r = (q + 3) % 4;
      Eigen::Matrix2d A;
      A << t[r], -t[q];
      const Eigen::Vector2d st = A.colPivHouseholderQr().solve(p[q] - p[r]);
      c.segment<2>(2 * q) = p[r] + st(0) * t[r];
    }
    return c;
  };
  Eigen::Matrix<double, 8, 8> B;
  const double h = 1e-4;
  for (int k = 0; k < 8; ++k) {
    Eigen::Matrix<double, 8, 1> x = Eigen::Matrix<double, 8, 1>::Zero();
    x(k) = h;
    const Eigen::Matrix<double, 8, 1> up = corners(x);
    x(k) = -h;
    B.col(k) = (up - corners(x)) / (2.0 * h);
  }
  return B;
}

// The corner errors as those of the tags' border lines: each line's offset (variance s_o^2) and
// turn (s_a^2) independent. Both variances from the residual by moments: the residual split per tag
// into the lines' offset and turn coefficients, E[r^T W r] = s_o^2 tr(W M S_o M) + s_a^2 tr(W M S_a M)
// with M = I - J (J^T J)^-1 J^T; the plain estimate's covariance (J^T J)^-1 J^T S J (J^T J)^-1.
Eigen::Matrix3d LineCov(const FramePoints& fp, double factor, double floor_px) {
  const int n2 = 2 * static_cast<int>(fp.e.size());
  Eigen::MatrixXd J(n2, 6), So = Eigen::MatrixXd::Zero(n2, n2), Sa = So, Wo = So, Wa = So;
  Eigen::VectorXd r(n2);
  for (size_t i = 0; i < fp.e.size(); ++i) J.middleRows<2>(2 * i) = fp.J[i], r.segment<2>(2 * i) = fp.e[i];
  for (int t = 0; t < fp.tags; ++t) {
    const Eigen::Matrix<double, 8, 8> B = LineModes(&fp.uv[4 * t]);
    const Eigen::Matrix<double, 8, 8> G = B.inverse();  // corner coordinates to line coefficients
    So.block<8, 8>(8 * t, 8 * t) = B.leftCols<4>() * B.leftCols<4>().transpose();
    Sa.block<8, 8>(8 * t, 8 * t) = B.rightCols<4>() * B.rightCols<4>().transpose();
    Wo.block<8, 8>(8 * t, 8 * t) = G.topRows<4>().transpose() * G.topRows<4>();
    Wa.block<8, 8>(8 * t, 8 * t) = G.bottomRows<4>().transpose() * G.bottomRows<4>();
  }
  const Mat6 H = fp.JtJ.ldlt().solve(Mat6::Identity());
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n2, n2) - J * H * J.transpose();
  const Eigen::MatrixXd MoM = M * So * M, MaM = M * Sa * M;
  Eigen::Matrix2d A;
  A << (Wo * MoM).trace(), (Wo * MaM).trace(), (Wa * MoM).trace(), (Wa * MaM).trace();
  const Eigen::Vector2d q(r.dot(Wo * r), r.dot(Wa * r));
  Eigen::Vector2d s2 = A.colPivHouseholderQr().solve(q);
  if (s2(0) < 0.0) s2 << 0.0, q(1) / A(1, 1);  // one variance alone where the pair is not positive
  if (s2(1) < 0.0) s2 << q(0) / A(0, 0), 0.0;
  s2 = (factor * s2).cwiseMax(floor_px * floor_px);
  const Mat6 cov = H * J.transpose() * (s2(0) * So + s2(1) * Sa) * J * H;
  return cov.topLeftCorner<3, 3>();
}

// One frame covariance model and each measured frame's (rate, NEES).
struct Variant {
  const char* name;
  std::function<Eigen::Matrix3d(const FramePoints&)> cov;
  std::vector<std::pair<double, double>> rate_nees;
};

std::vector<Variant> MakeVariants(const sim::BoardPoseParams& bp) {
  const double fl = bp.min_sigma_px;
  std::vector<Variant> v;
  v.push_back({"stated (the solver's)", nullptr, {}});
  v.push_back({"residual x1", [=](const FramePoints& fp) { return ResidualCov(fp, 1.0, fl); }, {}});
  v.push_back({"residual x0.54", [=](const FramePoints& fp) { return ResidualCov(fp, 0.54, fl); }, {}});
  v.push_back({"dilation x1", [=](const FramePoints& fp) { return DilationCov(fp, 1.0, fl, true); }, {}});
  v.push_back({"dilation-random x1", [=](const FramePoints& fp) { return DilationCov(fp, 1.0, fl, false); }, {}});
  v.push_back({"per-tag x1", [=](const FramePoints& fp) { return PerTagCov(fp, 1.0, fl); }, {}});
  v.push_back({"border lines x1", [=](const FramePoints& fp) { return LineCov(fp, 1.0, fl); }, {}});
  return v;
}

void PrintVariant(Variant& v) {
  std::vector<double> nees;
  double mean = 0.0;
  for (const auto& rn : v.rate_nees) nees.push_back(rn.second), mean += rn.second / v.rate_nees.size();
  std::sort(v.rate_nees.begin(), v.rate_nees.end());
  std::printf("  %-20s mean %.3f median %.3f  by rate quintile:", v.name, mean, core::UpperMedian(nees));
  for (int q = 0; q < 5; ++q) {
    const size_t b = v.rate_nees.size() * q / 5, e = v.rate_nees.size() * (q + 1) / 5;
    double m = 0.0;
    for (size_t i = b; i < e; ++i) m += v.rate_nees[i].second / static_cast<double>(e - b);
    std::printf(" [%.2f..%.2f] %.2f", v.rate_nees[b].first, v.rate_nees[e - 1].first, m);
  }
  std::printf("\n");
}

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
  const bool calibration = argc > 4 && std::string(argv[4]) == "calibration";
  const sim::Motion motion = sim::MakeMotion(calibration ? sc.calibration_motion : sc.motion, sc.screen.distance_m,
                                             seconds, sim::TrackStreamSeed(seed, 0, sim::kMotionStream));
  std::vector<Variant> variants = MakeVariants(camera.params().pose);
  FILE* csv = argc > 5 ? std::fopen(argv[5], "w") : nullptr;  // CSV: one row per measured frame
  uint64_t no_mip_before = 0;
  double max_stated_diff = 0.0;  // the bench's own "residual (stated)" against the solver's cov_rot
  Eigen::Matrix3d R_prev = Eigen::Matrix3d::Identity();
  double t_prev = 0.0;
  camera.Reset(sim::TrackStreamSeed(seed, 0, noise::kCameraStream));

  std::vector<double> nees, sigma_resid, sigma_eff2, rms_fit, err_true, dil_share_res, dil_share_true, ang;
  const sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    sim::CameraReading r;
    struct Keep {  // the true pose of this frame for the next one's rate
      const sim::CameraFrame& f;
      Eigen::Matrix3d& R;
      double& t;
      ~Keep() { R = f.R_w_m, t = f.t_exposure_s; }
    } keep{f, R_prev, t_prev};
    const auto pose = camera.Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    const core::Vec3 d = core::Log(f.R_w_m.transpose() * pose->R_w_m);
    const double e = d.dot(pose->cov_rot.ldlt().solve(d));
    if (csv) std::fprintf(csv, "%d", f.index);
    // The true angular rate over the frame interval before this one (rendered frames are periodic).
    const double rate =
        f.index == 0 ? 0.0 : core::Log(R_prev.transpose() * f.R_w_m).norm() / std::max(1e-9, f.t_exposure_s - t_prev);
    const FramePoints fp = Linearise(board, k, *pose, camera.last_detections());
    for (Variant& v : variants) {
      const double nees_v = &v == &variants[0] ? e : d.dot(v.cov(fp).ldlt().solve(d));
      v.rate_nees.push_back({rate, nees_v});
      if (&v == &variants.back()) max_stated_diff = std::max(max_stated_diff, std::abs(nees_v - e) / e);
      if (csv) std::fprintf(csv, ",%.6g", nees_v);
    }
    if (csv) {
      const uint64_t no_mip = camera.frames_without_mipmaps();
      // The view's tilt: the angle between the camera's axis and the board's normal.
      const double tilt = std::acos(std::min(1.0, std::abs(f.R_w_m(2, 2))));
      std::fprintf(csv, ",%.6g,%d,%.6g,%.6g,%.6g,%d,%d,%.4f,%.4f,%.4f\n", rate, pose->n_tags, d.x(), d.y(), d.z(),
                   camera.last_tracked() ? 1 : 0, no_mip != no_mip_before ? 1 : 0, f.p_w_m.norm(), tilt,
                   fp.edge_axis_deg);
      no_mip_before = no_mip;
    }
    nees.push_back(e);
    ang.push_back(d.norm());
    const int n_pts = 4 * pose->n_tags;
    const double dof = std::max(1, 2 * n_pts - 6);
    // The corner variance the residual alone implies (SSR / dof) and the one the pose error implies
    // under the residual model's geometry: NEES_x1 * SSR / dof / 3.
    const double resid2 = pose->rms_px * pose->rms_px * n_pts / dof;
    sigma_resid.push_back(std::sqrt(resid2));
    sigma_eff2.push_back(variants[1].rate_nees.back().second * resid2 / 3.0);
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
  std::printf("scenario %s, seed %llu, %.0f s rendered %s track, %zu frames measured\n", name.c_str(),
              static_cast<unsigned long long>(seed), seconds, calibration ? "calibration" : "track", nees.size());
  std::printf("  frame NEES (rotation, 3 dof): mean %.3f, median %.3f (expected 3, 2.37)\n", mean_nees,
              core::UpperMedian(nees));
  std::printf("  rotation error: median %.5f deg\n", core::UpperMedian(ang) * 180.0 / M_PI);
  std::printf("  corner sigma: residual SSR/dof median %.4f px, implied by the pose errors %.4f px (rms over frames)\n",
              core::UpperMedian(sigma_resid), std::sqrt(mean_eff2));
  std::printf("  corner rms: fit residual median %.4f px, against the exact projection %.4f px\n",
              core::UpperMedian(rms_fit), core::UpperMedian(err_true));
  std::printf("  tag-dilation share of the squared corner error: residual %.3f, against exact %.3f (median)\n",
              core::UpperMedian(dil_share_res), core::UpperMedian(dil_share_true));
  std::printf("  frame covariance models (same poses; NEES 3 expected; rate in rad/s):\n");
  for (Variant& v : variants) PrintVariant(v);
  std::printf("  (\"border lines x1\" recomputed here: largest relative NEES difference to the solver's %.1e)\n",
              max_stated_diff);
  if (csv) std::fclose(csv);
  return 0;
}
