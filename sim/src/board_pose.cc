// AprilTag detection and the board pose: joint Gauss-Newton over all corners, or per-tag poses
// averaged on SO(3), with rejection of disagreeing tags.
#include "bacsim/sim/board_pose.h"

#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/tag36h11.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <stdexcept>

#include "bacsim/core/quantile.h"
#include "bacsim/core/so3.h"

namespace bacsim::sim {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
const Mat3 kRWTag = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // tag frame in {W}

// Camera from board: x_m = R_m_w x_w + t_m.
struct PoseMW {
  Mat3 R_m_w = Mat3::Identity();
  Vec3 t_m = Vec3::Zero();
};

// Board-plane point (x, y) of {W} to a normalised image point: the homography of all
// correspondences by the normalised DLT (Hartley), then [r1 r2 t] = H / scale.
bool PoseFromHomography(const std::vector<Vec3>& X_w, const std::vector<Vec2>& x_n, PoseMW* pose) {
  const int n = static_cast<int>(X_w.size());
  if (n < 4) return false;
  auto normaliser = [](const std::vector<Vec2>& p) {
    Vec2 mean = Vec2::Zero();
    for (const Vec2& q : p) mean += q;
    mean /= static_cast<double>(p.size());
    double dist = 0.0;
    for (const Vec2& q : p) dist += (q - mean).norm();
    dist /= static_cast<double>(p.size());
    const double s = dist > 1e-12 ? std::sqrt(2.0) / dist : 1.0;
    Mat3 T;
    T << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
    return T;
  };
  std::vector<Vec2> src(n);
  for (int i = 0; i < n; ++i) src[i] = X_w[i].head<2>();
  const Mat3 Ts = normaliser(src);
  const Mat3 Td = normaliser(x_n);
  Eigen::MatrixXd A(2 * n, 9);
  for (int i = 0; i < n; ++i) {
    const Vec3 s = Ts * src[i].homogeneous();
    const Vec3 d = Td * x_n[i].homogeneous();
    A.row(2 * i) << 0, 0, 0, -s.x(), -s.y(), -1, d.y() * s.x(), d.y() * s.y(), d.y();
    A.row(2 * i + 1) << s.x(), s.y(), 1, 0, 0, 0, -d.x() * s.x(), -d.x() * s.y(), -d.x();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const Mat3 H = Td.inverse() * Hn * Ts;
  double scale = 0.5 * (H.col(0).norm() + H.col(1).norm());
  if (!(scale > 1e-12)) return false;
  if (H(2, 2) < 0.0) scale = -scale;  // board in front of the camera: t_z > 0
  const Vec3 r1 = H.col(0) / scale, r2 = H.col(1) / scale;
  Mat3 M;
  M << r1, r2, r1.cross(r2);
  pose->R_m_w = core::ProjectToSO3(M);
  pose->t_m = H.col(2) / scale;
  return true;
}

using Mat26 = Eigen::Matrix<double, 2, 6>;

// The pixel of board point X_w seen from pose p and, with J, its Jacobian in the left perturbation
// of R_m_w (first three columns) and t_m.
Vec2 ProjectCorner(const Intrinsics& k, const PoseMW& p, const Vec3& X_w, Mat26* J) {
  const Vec3 RX = p.R_m_w * X_w;
  const Vec3 Xc = RX + p.t_m;
  const double iz = 1.0 / Xc.z();
  if (J) {
    Eigen::Matrix<double, 2, 3> J_e_Xc;
    J_e_Xc << k.fx_px * iz, 0.0, -k.fx_px * Xc.x() * iz * iz, 0.0, k.fy_px * iz, -k.fy_px * Xc.y() * iz * iz;
    J->leftCols<3>() = -J_e_Xc * core::Hat(RX);
    J->rightCols<3>() = J_e_Xc;
  }
  return Vec2(k.fx_px * Xc.x() * iz + k.cx_px, k.fy_px * Xc.y() * iz + k.cy_px);
}

// Gauss-Newton on the pixel reprojection error of all points, left perturbation of R_m_w:
// R_m_w <- Exp(d_theta) R_m_w, t_m <- t_m + d_t. Returns the normal matrix J^T J at the solution
// and the sum of squared residuals.
void RefinePose(const Intrinsics& k, const std::vector<Vec3>& X_w, const std::vector<Vec2>& u_px, int max_iterations,
                PoseMW* pose, Mat6* JtJ_out, double* ssr_out) {
  const int n = static_cast<int>(X_w.size());
  auto evaluate = [&](const PoseMW& p, Mat6* JtJ, Vec6* Jtr) {
    double ssr = 0.0;
    if (JtJ) JtJ->setZero();
    if (Jtr) Jtr->setZero();
    for (int i = 0; i < n; ++i) {
      Mat26 J;
      const Vec2 e = ProjectCorner(k, p, X_w[i], JtJ ? &J : nullptr) - u_px[i];
      ssr += e.squaredNorm();
      if (!JtJ) continue;
      *JtJ += J.transpose() * J;
      *Jtr += J.transpose() * e;
    }
    return ssr;
  };
  Mat6 JtJ;
  Vec6 Jtr;
  double ssr = evaluate(*pose, &JtJ, &Jtr);
  double lambda = 1e-6;
  for (int it = 0; it < max_iterations; ++it) {
    Mat6 A = JtJ;
    A.diagonal() *= (1.0 + lambda);
    const Vec6 delta = -A.ldlt().solve(Jtr);
    PoseMW trial;
    trial.R_m_w = core::Exp(delta.head<3>()) * pose->R_m_w;
    trial.t_m = pose->t_m + delta.tail<3>();
    const double ssr_trial = evaluate(trial, nullptr, nullptr);
    if (ssr_trial <= ssr) {
      *pose = trial;
      const bool converged = delta.head<3>().norm() < 1e-10 && delta.tail<3>().norm() < 1e-10;
      ssr = evaluate(*pose, &JtJ, &Jtr);
      lambda = std::max(1e-9, lambda * 0.1);
      if (converged) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  *JtJ_out = JtJ;
  *ssr_out = ssr;
}

double TagRms(const Intrinsics& k, const PoseMW& p, const std::array<Vec3, 4>& X_w, const std::array<Vec2, 4>& u_px) {
  double ssr = 0.0;
  for (int c = 0; c < 4; ++c) {
    Vec2 uv;
    if (!k.Project(p.R_m_w * X_w[c] + p.t_m, &uv)) return 1e9;
    ssr += (uv - u_px[c]).squaredNorm();
  }
  return std::sqrt(ssr / 4.0);
}

struct Matched {
  int index;  // index in the board
  const TagDetection* det;
};

// Known ids, one detection per id (the highest decision margin).
std::vector<Matched> MatchToBoard(const TagBoard& board, const std::vector<TagDetection>& dets, int* n_rejected) {
  std::map<int, int> index_of_id;
  for (size_t j = 0; j < board.ids.size(); ++j) index_of_id[board.ids[j]] = static_cast<int>(j);
  std::map<int, const TagDetection*> best;
  *n_rejected = 0;
  for (const TagDetection& d : dets) {
    if (!index_of_id.count(d.id)) {
      ++*n_rejected;
      continue;
    }
    auto it = best.find(d.id);
    if (it == best.end()) {
      best[d.id] = &d;
    } else {
      ++*n_rejected;
      if (d.decision_margin > it->second->decision_margin) it->second = &d;
    }
  }
  std::vector<Matched> out;
  for (const auto& [id, det] : best) out.push_back({index_of_id[id], det});
  return out;
}

struct JointFit {
  PoseMW pose;
  Mat6 JtJ;
  double ssr = 0.0;
  std::vector<double> tag_rms;  // [px] per tag
  std::vector<Vec3> X_w;        // the tags' corners on the board, four a tag
  std::vector<Vec2> u_px;       // and where they were detected
};

// One joint solve over all corners of the tags: homography initialisation, Gauss-Newton.
bool FitJoint(const TagBoard& board, const Intrinsics& k, const std::vector<Matched>& tags, int max_iterations,
              JointFit* fit) {
  std::vector<Vec3>& X_w = fit->X_w;
  std::vector<Vec2>& u_px = fit->u_px;
  std::vector<Vec2> x_n;
  X_w.clear();
  u_px.clear();
  for (const Matched& t : tags) {
    const auto cw = board.CornersW(t.index);
    for (int c = 0; c < 4; ++c) {
      X_w.push_back(cw[c]);
      const Vec2& u = t.det->corners_px[c];
      u_px.push_back(u);
      x_n.emplace_back((u.x() - k.cx_px) / k.fx_px, (u.y() - k.cy_px) / k.fy_px);
    }
  }
  if (!PoseFromHomography(X_w, x_n, &fit->pose)) return false;
  RefinePose(k, X_w, u_px, max_iterations, &fit->pose, &fit->JtJ, &fit->ssr);
  fit->tag_rms.resize(tags.size());
  for (size_t j = 0; j < tags.size(); ++j) {
    fit->tag_rms[j] = TagRms(k, fit->pose, board.CornersW(tags[j].index), tags[j].det->corners_px);
  }
  return std::isfinite(fit->ssr);
}

// A tag's 8 corner coordinates (AprilTag order, x y each) as functions of its 4 border lines (line
// q through corners q and q + 1), at its projected corners uv: columns 0-3 each line's offset along
// its normal, columns 4-7 each line's turn about its midpoint (its ends moving +-1 px along the
// normal). By central differences of the lines' crossings.
Eigen::Matrix<double, 8, 8> BorderLineModes(const std::array<Vec2, 4>& uv) {
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  auto corners = [&](const Vec8& x) {
    Vec2 p[4], t[4];  // a point on each line and its direction
    for (int q = 0; q < 4; ++q) {
      const Vec2 a = uv[q], b = uv[(q + 1) % 4];
      const Vec2 dir = (b - a).normalized(), nrm(-dir.y(), dir.x());
      p[q] = 0.5 * (a + b) + x(q) * nrm;
      t[q] = (dir * (0.5 * (b - a).norm()) + x(4 + q) * nrm).normalized();
    }
    Vec8 c;
    for (int q = 0; q < 4; ++q) {  // corner q: lines q - 1 and q
      const int r = (q + 3) % 4;
      // p[r] + s t[r] = p[q] + u t[q]: s by Cramer's rule (the lines of a tag are far from parallel).
      const Vec2 d = p[q] - p[r];
      const double det = t[q].x() * t[r].y() - t[q].y() * t[r].x();
      const double s = (t[q].x() * d.y() - t[q].y() * d.x()) / det;
      c.segment<2>(2 * q) = p[r] + s * t[r];
    }
    return c;
  };
  Eigen::Matrix<double, 8, 8> B;
  const double h = 1e-4;  // [px]
  for (int k = 0; k < 8; ++k) {
    Vec8 x = Vec8::Zero();
    x(k) = h;
    const Vec8 up = corners(x);
    x(k) = -h;
    B.col(k) = (up - corners(x)) / (2.0 * h);
  }
  return B;
}

// The rotation block of the joint pose's covariance under FrameCovariance::kBorderLines. X_w and
// u_px hold four corners a tag. With P = J H J^T (H = (J^T J)^-1), W_i the projector of a tag's
// residual onto its lines' offsets (i = o) or turns (a), S_j = B_j B_j^T: the moments
// E[r^T W_i r] = sum_j s_j^2 tr(W_i (I - P) S_j (I - P)), each trace by tags and 6 x 6 blocks.
Mat3 BorderLineCovRot(const Intrinsics& k, const std::vector<Vec3>& X_w, const std::vector<Vec2>& u_px, const PoseMW& p,
                      const Mat6& H, const BoardPoseParams& params) {
  using Mat86 = Eigen::Matrix<double, 8, 6>;
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  Mat6 JSJ[2] = {Mat6::Zero(), Mat6::Zero()}, JWJ[2] = {Mat6::Zero(), Mat6::Zero()};
  Mat6 JSWJ[2][2] = {{Mat6::Zero(), Mat6::Zero()}, {Mat6::Zero(), Mat6::Zero()}};
  Eigen::Matrix2d trWS = Eigen::Matrix2d::Zero();
  Eigen::Vector2d q = Eigen::Vector2d::Zero();
  for (size_t t = 0; 4 * t < X_w.size(); ++t) {
    Mat86 J;
    Eigen::Matrix<double, 8, 1> r;
    std::array<Vec2, 4> uv;
    for (int c = 0; c < 4; ++c) {
      Mat26 Jc;
      uv[c] = ProjectCorner(k, p, X_w[4 * t + c], &Jc);
      J.middleRows<2>(2 * c) = Jc;
      r.segment<2>(2 * c) = uv[c] - u_px[4 * t + c];
    }
    const Mat8 B = BorderLineModes(uv), G = B.partialPivLu().inverse();  // corner coordinates to line coefficients
    Mat8 S[2], W[2];
    Mat86 SJ[2], WJ[2];
    for (int i = 0; i < 2; ++i) {
      S[i] = B.middleCols<4>(4 * i) * B.middleCols<4>(4 * i).transpose();
      W[i] = G.middleRows<4>(4 * i).transpose() * G.middleRows<4>(4 * i);
      SJ[i] = S[i] * J, WJ[i] = W[i] * J;
      JSJ[i] += J.transpose() * SJ[i];
      JWJ[i] += J.transpose() * WJ[i];
      q(i) += r.dot(W[i] * r);
    }
    for (int i = 0; i < 2; ++i) {  // S and W symmetric: tr(W S) elementwise, J^T S W J = (S J)^T (W J)
      for (int j = 0; j < 2; ++j) trWS(i, j) += W[i].cwiseProduct(S[j]).sum(), JSWJ[i][j] += SJ[j].transpose() * WJ[i];
    }
  }
  Eigen::Matrix2d A;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j)
      A(i, j) = trWS(i, j) - 2.0 * (H * JSWJ[i][j]).trace() + (H * JSJ[j] * H * JWJ[i]).trace();
  }
  Eigen::Vector2d s2 = A.partialPivLu().solve(q);
  if (!(s2(0) >= 0.0)) s2 << 0.0, q(1) / A(1, 1);  // one variance alone where the pair is not positive
  if (!(s2(1) >= 0.0)) s2 << q(0) / A(0, 0), 0.0;
  s2 = (params.residual_variance_factor * s2).cwiseMax(params.min_sigma_px * params.min_sigma_px);
  return (H * (s2(0) * JSJ[0] + s2(1) * JSJ[1]) * H).topLeftCorner<3, 3>();
}

std::optional<BoardPose> SolveJoint(const TagBoard& board, const Intrinsics& k, std::vector<Matched> tags,
                                    int n_rejected, const BoardPoseParams& params) {
  JointFit fit;
  if (static_cast<int>(tags.size()) < params.min_tags || !FitJoint(board, k, tags, params.max_iterations, &fit)) {
    return std::nullopt;
  }
  // A bad tag pulls the joint fit towards itself and hides part of its own error, so the tag with
  // the largest residual is judged against the fit of the others (leave one out): rejected when
  // its RMS there exceeds max(reject_rms_px, reject_rms_factor * median RMS of the others).
  while (true) {
    const size_t worst = std::max_element(fit.tag_rms.begin(), fit.tag_rms.end()) - fit.tag_rms.begin();
    if (fit.tag_rms[worst] < 0.5 * params.reject_rms_px) break;
    if (static_cast<int>(tags.size()) - 1 < params.min_tags) {
      if (fit.tag_rms[worst] > params.reject_rms_px) return std::nullopt;
      break;
    }
    std::vector<Matched> others = tags;
    others.erase(others.begin() + worst);
    JointFit loo;
    if (!FitJoint(board, k, others, params.max_iterations, &loo)) break;
    const double rms_worst = TagRms(k, loo.pose, board.CornersW(tags[worst].index), tags[worst].det->corners_px);
    const double limit = std::max(params.reject_rms_px, params.reject_rms_factor * core::UpperMedian(loo.tag_rms));
    if (rms_worst <= limit) break;
    tags = std::move(others);
    fit = std::move(loo);
    ++n_rejected;
  }
  const PoseMW& pose = fit.pose;
  const Mat6& JtJ = fit.JtJ;
  const double ssr = fit.ssr;

  const int n_points = 4 * static_cast<int>(tags.size());
  BoardPose out;
  out.R_w_m = pose.R_m_w.transpose();
  out.p_w_m = -out.R_w_m * pose.t_m;
  out.n_tags = static_cast<int>(tags.size());
  out.n_rejected = n_rejected;
  out.rms_px = std::sqrt(ssr / n_points);
  // FrameCovariance::kResidual: the corner noise variance from the residual (2n - 6 degrees of
  // freedom), scaled and floored; else the border-line model (BorderLineCovRot). R_w_m's right
  // perturbation in {M} is minus the left perturbation of R_m_w, with the same covariance.
  const Mat6 H = JtJ.ldlt().solve(Mat6::Identity());
  if (params.covariance == FrameCovariance::kResidual) {
    const double dof = std::max(1, 2 * n_points - 6);
    const double sigma2 =
        std::max(params.residual_variance_factor * ssr / dof, params.min_sigma_px * params.min_sigma_px);
    out.cov_rot = sigma2 * H.topLeftCorner<3, 3>();
  } else {
    out.cov_rot = BorderLineCovRot(k, fit.X_w, fit.u_px, pose, H, params);
  }
  for (const Matched& t : tags) out.tag_ids.push_back(board.ids[t.index]);
  return out;
}

std::optional<BoardPose> SolveAveraged(const TagBoard& board, const Intrinsics& k, std::vector<Matched> tags,
                                       int n_rejected, const BoardPoseParams& params) {
  std::vector<Mat3> R_w_m_tag;
  std::vector<Vec3> p_w_m_tag;
  std::vector<Matched> with_pose;
  for (const Matched& t : tags) {
    if (!t.det->has_pose) {
      ++n_rejected;
      continue;
    }
    const Mat3 R_w_m = kRWTag * t.det->R_m_tag.transpose();
    R_w_m_tag.push_back(R_w_m);
    p_w_m_tag.push_back(board.centers_w[t.index] - R_w_m * t.det->t_m_tag);
    with_pose.push_back(t);
  }
  const int n = static_cast<int>(R_w_m_tag.size());
  if (n < params.min_tags) return std::nullopt;
  // Robust start: the medoid (smallest summed angle to the others), then the tags within
  // reject_angle_deg of the current mean, averaged, until the set stops changing.
  size_t medoid = 0;
  double best = 1e300;
  for (int a = 0; a < n; ++a) {
    double sum = 0.0;
    for (int b = 0; b < n; ++b) sum += core::AngleBetween(R_w_m_tag[a], R_w_m_tag[b]);
    if (sum < best) best = sum, medoid = a;
  }
  Mat3 R_mean = R_w_m_tag[medoid];
  std::vector<bool> keep(n, true);
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<Mat3> inliers;
    for (int j = 0; j < n; ++j) {
      keep[j] = core::AngleBetween(R_mean, R_w_m_tag[j]) <= params.reject_angle_deg * kDegToRad;
      if (keep[j]) inliers.push_back(R_w_m_tag[j]);
    }
    if (static_cast<int>(inliers.size()) < params.min_tags) return std::nullopt;
    R_mean = core::MeanRotation(inliers);
  }
  BoardPose out;
  out.R_w_m = R_mean;
  Mat3 scatter = Mat3::Zero();
  double ssr = 0.0;
  int used = 0;
  for (int j = 0; j < n; ++j) {
    if (!keep[j]) {
      ++n_rejected;
      continue;
    }
    ++used;
    out.p_w_m += p_w_m_tag[j];
    const Vec3 d = core::Log(R_mean.transpose() * R_w_m_tag[j]);
    scatter += d * d.transpose();
    out.tag_ids.push_back(board.ids[with_pose[j].index]);
  }
  out.p_w_m /= used;
  PoseMW pose{out.R_w_m.transpose(), -out.R_w_m.transpose() * out.p_w_m};
  for (int j = 0; j < n; ++j) {
    if (!keep[j]) continue;
    const double r = TagRms(k, pose, board.CornersW(with_pose[j].index), with_pose[j].det->corners_px);
    ssr += 4.0 * r * r;
  }
  out.n_tags = used;
  out.n_rejected = n_rejected;
  out.rms_px = std::sqrt(ssr / (4.0 * used));
  out.cov_rot = scatter / std::max(1, used - 1) / used;
  return out;
}

// The bilinear grey levels profile[k] at the points q + offset[k] n, k = 0..kProfileSteps, and
// their range [*lo, *hi]. Pixel (i, j) covers [i, i+1) x [j, j+1) and its value is the sample at
// its centre (i + 0.5, j + 0.5). False when a point's four pixels are not all in the image (the
// profile is then not used). The offsets increase with k, so each coordinate of the points changes
// monotonically along the profile (rounding is monotonic too) and all points are inside when both
// ends are; inside, x >= 0 and the truncation to int is the floor.
constexpr int kProfileSteps = 24;
bool SampleProfile(const GreyImage& im, const Vec2& q, const Vec2& n, const double* offset, double* profile, double* lo,
                   double* hi) {
  const double x_first = q.x() + offset[0] * n.x() - 0.5, y_first = q.y() + offset[0] * n.y() - 0.5;
  const double x_last = q.x() + offset[kProfileSteps] * n.x() - 0.5;
  const double y_last = q.y() + offset[kProfileSteps] * n.y() - 0.5;
  const double x_end = im.width_px - 1, y_end = im.height_px - 1;
  if (!(x_first >= 0.0 && x_last >= 0.0 && x_first < x_end && x_last < x_end)) return false;
  if (!(y_first >= 0.0 && y_last >= 0.0 && y_first < y_end && y_last < y_end)) return false;
  const uint8_t* px = im.px.data();
  const size_t w = static_cast<size_t>(im.width_px);
  double min = 1e9, max = -1e9;
  for (int k = 0; k <= kProfileSteps; ++k) {
    const double x = q.x() + offset[k] * n.x() - 0.5, y = q.y() + offset[k] * n.y() - 0.5;
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    const uint8_t* p = px + static_cast<size_t>(y0) * w + x0;
    const double top = p[0] + fx * (p[1] - p[0]);
    const double bottom = p[w] + fx * (p[w + 1] - p[w]);
    profile[k] = top + fy * (bottom - top);
    min = std::min(min, profile[k]);
    max = std::max(max, profile[k]);
  }
  *lo = min;
  *hi = max;
  return true;
}

}  // namespace

// Along each edge of the black border, points where the grey level crosses the middle between the
// black and white levels across the edge; a line fitted to them per edge; corners at the
// intersections of adjacent lines. The crossing of a symmetric blur is unbiased, unlike the quad
// fit of the segmentation (~0.3 px inward here).
bool RefineTagCorners(const GreyImage& im, std::array<Eigen::Vector2d, 4>* corners, const CornerRefineParams& params) {
  const std::array<Vec2, 4>& c = *corners;
  Vec2 centre = Vec2::Zero();
  for (const Vec2& p : c) centre += 0.25 * p;
  std::array<Eigen::Vector3d, 4> lines;  // a u + b v + d = 0 with (a, b) unit
  for (int e = 0; e < 4; ++e) {
    const Vec2& a = c[e];
    const Vec2& b = c[(e + 1) % 4];
    const double length = (b - a).norm();
    if (length < 8.0) return false;
    const Vec2 dir = (b - a) / length;
    Vec2 normal(-dir.y(), dir.x());
    if (normal.dot(0.5 * (a + b) - centre) < 0.0) normal = -normal;  // outward: black -> white
    const double reach = std::min(params.max_reach_px, params.reach_fraction * length);
    const int n_points = std::clamp(static_cast<int>(length / 2.0), 6, std::max(6, params.max_points));
    std::vector<Vec2> pts;
    pts.reserve(n_points);
    constexpr int kSteps = kProfileSteps;
    double offset[kSteps + 1];  // [px] along the normal, the same for every point of the edge
    for (int k = 0; k <= kSteps; ++k) offset[k] = -reach + 2.0 * reach * k / kSteps;
    double profile[kSteps + 1];
    for (int i = 0; i < n_points; ++i) {
      const Vec2 q = a + (0.15 + 0.7 * i / (n_points - 1)) * (b - a);
      double lo = 0.0, hi = 0.0;
      if (!SampleProfile(im, q, normal, offset, profile, &lo, &hi) || hi - lo < 30.0) continue;
      const double mid = 0.5 * (lo + hi);
      // The crossing nearest to the detected edge.
      double best = 1e9;
      for (int k = 0; k < kSteps; ++k) {
        if ((profile[k] - mid) * (profile[k + 1] - mid) > 0.0 || profile[k + 1] == profile[k]) continue;
        if (params.rising_only && profile[k + 1] < profile[k]) continue;
        const double t = k + (mid - profile[k]) / (profile[k + 1] - profile[k]);
        const double s_px = -reach + 2.0 * reach * t / kSteps;
        if (std::abs(s_px) < std::abs(best)) best = s_px;
      }
      if (std::abs(best) <= reach) pts.push_back(q + best * normal);
    }
    if (pts.size() < 4) return false;
    // Total least squares line through the points.
    Vec2 mean = Vec2::Zero();
    for (const Vec2& p : pts) mean += p;
    mean /= static_cast<double>(pts.size());
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (const Vec2& p : pts) S += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(S);
    const Vec2 nrm = eig.eigenvectors().col(0);
    lines[e] = Eigen::Vector3d(nrm.x(), nrm.y(), -nrm.dot(mean));
  }
  std::array<Vec2, 4> refined;
  for (int k = 0; k < 4; ++k) {
    // Corner k lies on edges k-1 (c[k-1] -> c[k]) and k (c[k] -> c[k+1]).
    const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);
    if (std::abs(x.z()) < 1e-12) return false;
    refined[k] = x.head<2>() / x.z();
    if ((refined[k] - c[k]).norm() > params.max_move_px) return false;
  }
  *corners = refined;
  return true;
}

TagDetector::TagDetector(const DetectorParams& params) : params_(params) {
  if (params.threads < 1 || params.quad_decimate < 1.0 || params.quad_sigma < 0.0 || params.max_hamming < 0 ||
      params.max_hamming > 2) {
    throw std::invalid_argument(
        "TagDetector: DetectorParams need threads >= 1, quad_decimate >= 1, quad_sigma >= 0, "
        "max_hamming in 0..2");
  }
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family, params.max_hamming);
  td->nthreads = params.threads;
  td->quad_decimate = static_cast<float>(params.quad_decimate);
  td->quad_sigma = static_cast<float>(params.quad_sigma);
  td->refine_edges = params.refine_edges;
  td->decode_sharpening = params.decode_sharpening;
  td->qtp.min_white_black_diff = params.min_white_black_diff;
  family_ = family;
  detector_ = td;
}

TagDetector::~TagDetector() {
  apriltag_detector_destroy(static_cast<apriltag_detector_t*>(detector_));
  tag36h11_destroy(static_cast<apriltag_family_t*>(family_));
}

std::vector<TagDetection> TagDetector::Detect(const GreyImage& image, const PixelRect* roi, const Intrinsics* k,
                                              double tag_size_m) const {
  if (image.px.size() != static_cast<size_t>(image.width_px) * image.height_px) {
    throw std::invalid_argument("TagDetector::Detect: image buffer does not match its size");
  }
  PixelRect r{0, 0, image.width_px, image.height_px};
  if (roi && !roi->Empty()) {
    r.x0 = std::max(0, roi->x0);
    r.y0 = std::max(0, roi->y0);
    r.x1 = std::min(image.width_px, roi->x1);
    r.y1 = std::min(image.height_px, roi->y1);
  }
  std::vector<TagDetection> out;
  if (r.x1 - r.x0 < 16 || r.y1 - r.y0 < 16) return out;
  image_u8_t im = {r.x1 - r.x0, r.y1 - r.y0, image.width_px,
                   const_cast<uint8_t*>(image.px.data()) + static_cast<size_t>(r.y0) * image.width_px + r.x0};
  zarray_t* dets = apriltag_detector_detect(static_cast<apriltag_detector_t*>(detector_), &im);
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(dets, i, &det);
    if (det->hamming > params_.max_hamming) continue;
    TagDetection t;
    t.id = det->id;
    t.hamming = det->hamming;
    t.decision_margin = det->decision_margin;
    for (int c = 0; c < 4; ++c) t.corners_px[c] = Vec2(det->p[c][0] + r.x0, det->p[c][1] + r.y0);
    if (params_.refine_corners) RefineTagCorners(image, &t.corners_px);
    if (k && tag_size_m > 0.0) {
      // AprilTag's pose in the ROI's own pixel frame: shift the principal point.
      apriltag_detection_info_t info{det, tag_size_m, k->fx_px, k->fy_px, k->cx_px - r.x0, k->cy_px - r.y0};
      apriltag_pose_t pose{nullptr, nullptr};
      t.pose_error = estimate_tag_pose(&info, &pose);
      if (pose.R && pose.t) {
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) t.R_m_tag(a, b) = pose.R->data[3 * a + b];
          t.t_m_tag(a) = pose.t->data[a];
        }
        t.has_pose = true;
      }
      std::free(pose.R);
      std::free(pose.t);
    }
    out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  return out;
}

std::optional<BoardPose> SolveBoardPose(const TagBoard& board, const Intrinsics& k,
                                        const std::vector<TagDetection>& detections, const BoardPoseParams& params) {
  if (params.min_tags < 1) {
    throw std::invalid_argument("SolveBoardPose: BoardPoseParams.min_tags must be >= 1, got " +
                                std::to_string(params.min_tags));
  }
  int n_rejected = 0;
  std::vector<Matched> tags = MatchToBoard(board, detections, &n_rejected);
  if (static_cast<int>(tags.size()) < params.min_tags) return std::nullopt;
  return params.solver == BoardSolver::kJoint ? SolveJoint(board, k, tags, n_rejected, params)
                                              : SolveAveraged(board, k, tags, n_rejected, params);
}

PixelRect PredictBoardRoi(const TagBoard& board, const Intrinsics& k, const Eigen::Matrix3d& R_w_m,
                          const Eigen::Vector3d& p_w_m, double margin_px) {
  const double hx = 0.5 * board.width_m, hy = 0.5 * board.height_m;
  const Vec3 corners_w[4] = {{-hx, -hy, 0}, {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  int behind = 0;
  for (const Vec3& c : corners_w) {
    Vec2 uv;
    if (!k.Project(R_w_m.transpose() * (c - p_w_m), &uv)) {
      ++behind;
      continue;
    }
    x0 = std::min(x0, uv.x()), x1 = std::max(x1, uv.x());
    y0 = std::min(y0, uv.y()), y1 = std::max(y1, uv.y());
  }
  if (behind == 4) return PixelRect{};
  if (behind > 0) return PixelRect{0, 0, k.width_px, k.height_px};
  PixelRect r;
  r.x0 = static_cast<int>(std::floor(std::max(0.0, x0 - margin_px)));
  r.y0 = static_cast<int>(std::floor(std::max(0.0, y0 - margin_px)));
  r.x1 = static_cast<int>(std::ceil(std::min<double>(k.width_px, x1 + margin_px)));
  r.y1 = static_cast<int>(std::ceil(std::min<double>(k.height_px, y1 + margin_px)));
  if (r.Empty()) return PixelRect{};
  return r;
}

double ScreenTexelsPerPixel(const TagBoard& board, int texture_w, int texture_h, const Intrinsics& k,
                            const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& p_w_m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double hx = 0.5 * board.width_m, hy = 0.5 * board.height_m;
  if (!(hx > 0.0 && hy > 0.0) || texture_w < 1 || texture_h < 1) return kInf;
  // In front of the face (z = 0, normal +z) and within its extent: of the screen box only the
  // face is in view.
  if (!(p_w_m.z() > 0.0 && std::abs(p_w_m.x()) < hx && std::abs(p_w_m.y()) < hy)) return kInf;
  const Eigen::Matrix3d R_m_w = R_w_m.transpose();
  const Vec3 a = R_m_w.col(0), b = R_m_w.col(1);                                 // d x_m / d x_w, d x_m / d y_w
  const double sx = texture_w / board.width_m, sy = texture_h / board.height_m;  // texels per m
  constexpr int kGrid = 9;
  double worst = 0.0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const Vec3 x_w(-hx + 2.0 * hx * i / (kGrid - 1), -hy + 2.0 * hy * j / (kGrid - 1), 0.0);
      const Vec3 x_m = R_m_w * (x_w - p_w_m);
      if (!(x_m.z() > 1e-9)) return kInf;
      // Pixel (u, v) per board metre (X, Y): J = d(u, v) / d(X, Y).
      const double z = x_m.z(), u = x_m.x() / z, v = x_m.y() / z;
      Eigen::Matrix2d J;
      J << k.fx_px * (a.x() - u * a.z()) / z, k.fx_px * (b.x() - u * b.z()) / z, k.fy_px * (a.y() - v * a.z()) / z,
          k.fy_px * (b.y() - v * b.z()) / z;
      const double det = J.determinant();
      if (!(std::abs(det) > 1e-12)) return kInf;
      // Texels per pixel, T = diag(sx, sy) J^-1; its largest singular value, the longest texel
      // step of a unit pixel step in any direction, bounds llvmpipe's measure (the longer of
      // the texel steps of the x and y pixel steps).
      const Eigen::Matrix2d T = Eigen::Vector2d(sx, sy).asDiagonal() * J.inverse();
      const double f = 0.5 * T.squaredNorm();
      const double g = std::abs(T.determinant());
      worst = std::max(worst, std::sqrt(f + std::sqrt(std::max(0.0, f * f - g * g))));
    }
  }
  return worst;
}

}  // namespace bacsim::sim
