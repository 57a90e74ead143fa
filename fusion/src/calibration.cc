#include "bacsim/fusion/calibration.h"
#include "bacsim/core/number_text.h"
#include "bacsim/core/parallel_for.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "bacsim/fusion/estimators.h"
#include "calibration_costs.h"
#include "stage_a_sandwich.h"

namespace bacsim::fusion {
using core::AngleBetween;
using core::Log;
using core::Mat3;
using core::ProjectToSO3;
using core::Vec3;
namespace {

using internal::BiasProcessCost;
using internal::GyroIntervalCost;
using internal::RateSegment;
using internal::ReferenceCost;

constexpr double kTimeEps = 1e-9;          // [s] two times closer than this are one node
constexpr double kMaxInitIntervalS = 0.2;  // [s] longer reference gaps are not used for the init
// [-] Draws of white errors that estimate the sandwich's leverage correction (stage_a_sandwich.h).
constexpr int kSandwichDraws = 8;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string Fmt(double v) { return core::ReadableNumber(v, 6); }

// References validated and cut to the span of the IMU data.
struct PreparedRefs {
  std::vector<OrientationReference> refs;
  std::vector<std::string> warnings;
};

PreparedRefs PrepareReferences(const MultiImuSeries& imu,
                               const std::vector<OrientationReference>& refs, const SolveOptions& solve,
                               const std::string& who) {
  const int min_refs = solve.min_references;
  ValidateSeries(imu, who);
  if (!(solve.max_abs_rate_rad_s > 0.0))
    throw std::invalid_argument(who + ": max_abs_rate_rad_s must be > 0");
  if (!(solve.reference_loss_k >= 0.0) || !std::isfinite(solve.reference_loss_k))
    throw std::invalid_argument(who + ": reference_loss_k must be finite and >= 0 (0: no robust loss)");
  for (Eigen::Index k = 0; k < imu.w.cols(); ++k)
    for (Eigen::Index r = 0; r < imu.w.rows(); ++r)
      if (std::abs(imu.w(r, k)) > solve.max_abs_rate_rad_s) {
        std::ostringstream os;
        os << who << ": rate of IMU " << r / 3 << " axis " << "xyz"[r % 3] << " at sample " << k
           << " (t = " << Fmt(imu.t_s[k]) << " s) is " << Fmt(imu.w(r, k)) << " rad/s, beyond "
           << Fmt(solve.max_abs_rate_rad_s) << " rad/s: no gyroscope measures that (a corrupt sample, "
           << "or not in rad/s?)";
        throw std::invalid_argument(os.str());
      }
  if (imu.NumSamples() < 2)
    throw std::invalid_argument(who + ": need at least 2 IMU samples, got " +
                                std::to_string(imu.NumSamples()));
  if (refs.empty()) throw std::invalid_argument(who + ": no orientation references given");
  for (size_t j = 0; j < refs.size(); ++j) {
    const auto& r = refs[j];
    const std::string at = who + ": reference " + std::to_string(j) + " (t = " + Fmt(r.t_s) + " s)";
    if (!std::isfinite(r.t_s)) throw std::invalid_argument(at + ": time is not finite");
    if (j > 0 && !(r.t_s > refs[j - 1].t_s))
      throw std::invalid_argument(at + ": reference times must increase strictly");
    if (!r.R_w_m.allFinite() || (r.R_w_m.transpose() * r.R_w_m - Mat3::Identity()).norm() > 1e-6 ||
        std::abs(r.R_w_m.determinant() - 1.0) > 1e-6)
      throw std::invalid_argument(at + ": R_w_m is not a rotation matrix");
    if (!r.cov.allFinite() || (r.cov - r.cov.transpose()).norm() > 1e-9 * r.cov.norm() ||
        r.cov.llt().info() != Eigen::Success)
      throw std::invalid_argument(at + ": cov is not symmetric positive definite");
  }
  const double t0 = imu.t_s.front();
  const double t1 = imu.t_s.back();
  PreparedRefs out;
  for (const auto& r : refs)
    if (r.t_s >= t0 - kTimeEps && r.t_s <= t1 + kTimeEps) out.refs.push_back(r);
  for (auto& r : out.refs) r.t_s = std::clamp(r.t_s, t0, t1);
  if (out.refs.empty())
    throw std::invalid_argument(who + ": references [" + Fmt(refs.front().t_s) + ", " +
                                Fmt(refs.back().t_s) + "] s and IMU data [" + Fmt(t0) + ", " +
                                Fmt(t1) + "] s do not overlap in time");
  if (static_cast<int>(out.refs.size()) < std::max(min_refs, 2))
    throw std::invalid_argument(who + ": only " + std::to_string(out.refs.size()) +
                                " references lie inside the IMU data [" + Fmt(t0) + ", " +
                                Fmt(t1) + "] s, need at least " +
                                std::to_string(std::max(min_refs, 2)));
  const size_t dropped = refs.size() - out.refs.size();
  if (dropped > 0)
    out.warnings.push_back(std::to_string(dropped) +
                           " references outside the IMU data were not used");
  return out;
}

std::vector<ImuNoiseDensities> ExpandNoise(const std::vector<ImuNoiseDensities>& noise, int n,
                                           const std::string& who) {
  std::vector<ImuNoiseDensities> out;
  if (noise.size() == 1)
    out.assign(n, noise[0]);
  else if (static_cast<int>(noise.size()) == n)
    out = noise;
  else
    throw std::invalid_argument(who + ": " + std::to_string(noise.size()) +
                                " noise densities for " + std::to_string(n) +
                                " IMUs (give 1 or one per IMU)");
  for (int i = 0; i < n; ++i) {
    const auto& d = out[i];
    const std::string at = who + ": noise of IMU " + std::to_string(i);
    if (!(d.noise_density > 0.0) || !std::isfinite(d.noise_density))
      throw std::invalid_argument(at + ": noise_density must be finite and > 0");
    if (!(d.bias_random_walk >= 0.0) || !std::isfinite(d.bias_random_walk))
      throw std::invalid_argument(at + ": bias_random_walk must be finite and >= 0");
    if (!(d.bias_tau_s > 0.0)) throw std::invalid_argument(at + ": bias_tau_s must be > 0");
  }
  return out;
}

// State times and the bias piece of each state interval (shared by all IMUs).
struct Layout {
  std::vector<double> t_node;        // [s]
  std::vector<int> node_of_ref;      // reference j sits on node node_of_ref[j]
  std::vector<int> bias_of_interval; // node interval n uses bias piece bias_of_interval[n]
  std::vector<double> bias_begin_s;  // [s] per bias piece
  std::vector<double> bias_end_s;    // [s]
};

Layout MakeLayout(const std::vector<double>& t_imu, const std::vector<OrientationReference>& refs,
                  StateRate rate, bool constant_bias) {
  Layout L;
  const int J = static_cast<int>(refs.size());
  for (int j = 0; j < J; ++j) {
    L.node_of_ref.push_back(static_cast<int>(L.t_node.size()));
    L.t_node.push_back(refs[j].t_s);
    if (j + 1 == J) break;
    const int piece = constant_bias ? 0 : j;
    L.bias_of_interval.push_back(piece);
    if (rate == StateRate::kPerImuSample) {
      auto it = std::upper_bound(t_imu.begin(), t_imu.end(), refs[j].t_s + kTimeEps);
      for (; it != t_imu.end() && *it < refs[j + 1].t_s - kTimeEps; ++it) {
        L.t_node.push_back(*it);
        L.bias_of_interval.push_back(piece);
      }
    }
  }
  if (constant_bias) {
    L.bias_begin_s = {refs.front().t_s};
    L.bias_end_s = {refs.back().t_s};
  } else {
    for (int j = 0; j + 1 < J; ++j) {
      L.bias_begin_s.push_back(refs[j].t_s);
      L.bias_end_s.push_back(refs[j + 1].t_s);
    }
  }
  return L;
}

// The cubic through the rates at samples k-1 .. k+2 of IMU i, at time t (Lagrange form).
Vec3 CubicRate(const MultiImuSeries& imu, int i, int k, double t) {
  Vec3 out = Vec3::Zero();
  for (int m = k - 1; m <= k + 2; ++m) {
    double l = 1.0;
    for (int n = k - 1; n <= k + 2; ++n)
      if (n != m) l *= (t - imu.t_s[n]) / (imu.t_s[m] - imu.t_s[n]);
    out += l * imu.Rate(i, m);
  }
  return out;
}

// The measured rate of IMU i over [a, b] cut at the sample times. Linear hold: each piece's rate
// is the mean over the piece of the line between its two samples, or, with `cubic` and a sample
// on either side, of the cubic through the four nearest samples (its mean is exact by the
// two-point Gauss rule). Summed over whole steps the line's mean is the trapezoid rule, which
// shrinks a rate oscillating at Omega by (Omega h)^2 / 12 (3e-5 at 1.1 Hz and 342 Hz): stage A
// would fit that into C; the cubic's error is O(h^4).
std::vector<RateSegment> MakeSegments(const MultiImuSeries& imu, int i, double a, double b,
                                      RateHold hold, bool cubic = false) {
  std::vector<RateSegment> segs;
  const auto& t = imu.t_s;
  const int K = imu.NumSamples();
  int k = static_cast<int>(std::upper_bound(t.begin(), t.end(), a) - t.begin()) - 1;
  k = std::clamp(k, 0, K - 2);
  for (; k + 1 < K && t[k] < b; ++k) {
    const double s = std::max(a, t[k]);
    const double e = std::min(b, t[k + 1]);
    if (!(e > s)) continue;
    RateSegment seg;
    seg.dt_s = e - s;
    if (hold == RateHold::kZeroOrder) {
      seg.u = imu.Rate(i, k);
    } else if (cubic && k >= 1 && k + 2 < K) {
      const double c = 0.5 * (s + e), g = 0.5 * (e - s) / std::sqrt(3.0);
      seg.u = 0.5 * (CubicRate(imu, i, k, c - g) + CubicRate(imu, i, k, c + g));
    } else {
      const double alpha = (0.5 * (s + e) - t[k]) / (t[k + 1] - t[k]);
      seg.u = (1.0 - alpha) * imu.Rate(i, k) + alpha * imu.Rate(i, k + 1);
    }
    segs.push_back(seg);
  }
  return segs;
}

struct ImuJob {
  const MultiImuSeries* imu = nullptr;
  int index = 0;
  const std::vector<OrientationReference>* refs = nullptr;
  const Layout* layout = nullptr;
  ImuNoiseDensities noise;
  SolveOptions solve;
  bool estimate_calib = true;
  GyroCalibration calib;        // start values (stage A) or fixed values (stage B)
  bool has_bias_init = false;
  Vec3 bias_init = Vec3::Zero();
  double unobservable_sigma = 1e-2;
  CovarianceMethod covariance = CovarianceMethod::kSchur;
  CovarianceModel model = CovarianceModel::kSandwich;
  int hac_bandwidth = 0;
  bool cubic_rates = false;  // MakeSegments' cubic (stage A: StageAOptions::cubic_rates)
};

struct ImuOutcome {
  GyroCalibration calib;
  Mat9 cov = Mat9::Zero();
  Mat9 cov_information = Mat9::Zero();
  bool sandwich = false;
  int hac_bandwidth = 0;
  std::vector<std::string> unobservable;
  std::vector<Mat3> R_ref_nodes;  // at the references
  std::vector<Vec3> bias;         // per bias piece
  double initial_cost = 0.0, final_cost = 0.0, chi2_per_dof = 0.0, time_s = 0.0;
  int iterations = 0;
  bool converged = false;
  std::vector<std::string> warnings;
};

// Start values without ground truth: R_m_i by aligning the (mean-free) measured rates with the
// rates differenced from the references (Kabsch), then the constant bias that remains.
void InitialAlignment(const ImuJob& job, bool align_rotation, Mat3* R_m_i, Vec3* b) {
  const auto& refs = *job.refs;
  std::vector<Vec3> w_m, u;
  std::vector<double> w;
  for (size_t j = 0; j + 1 < refs.size(); ++j) {
    const double dt = refs[j + 1].t_s - refs[j].t_s;
    if (dt > kMaxInitIntervalS) continue;
    const auto segs = MakeSegments(*job.imu, job.index, refs[j].t_s, refs[j + 1].t_s,
                                   job.solve.rate_hold);
    Vec3 sum = Vec3::Zero();
    for (const auto& s : segs) sum += s.u * s.dt_s;
    w_m.push_back(Log(refs[j].R_w_m.transpose() * refs[j + 1].R_w_m) / dt);
    u.push_back(job.calib.C * sum / dt);
    w.push_back(dt);
  }
  if (w.empty()) {
    *b = Vec3::Zero();
    return;
  }
  double w_sum = 0.0;
  Vec3 w_m_mean = Vec3::Zero(), u_mean = Vec3::Zero();
  for (size_t k = 0; k < w.size(); ++k) {
    w_m_mean += w[k] * w_m[k];
    u_mean += w[k] * u[k];
    w_sum += w[k];
  }
  w_m_mean /= w_sum;
  u_mean /= w_sum;
  if (align_rotation) {
    Mat3 H = Mat3::Zero();
    for (size_t k = 0; k < w.size(); ++k)
      H += w[k] * (w_m[k] - w_m_mean) * (u[k] - u_mean).transpose();
    *R_m_i = H.norm() > 0.0 ? ProjectToSO3(H) : Mat3::Identity();
  }
  *b = u_mean - R_m_i->transpose() * w_m_mean;
}

ImuOutcome SolveImu(const ImuJob& job) {
  const auto start = std::chrono::steady_clock::now();
  const auto& refs = *job.refs;
  const Layout& L = *job.layout;
  const int num_nodes = static_cast<int>(L.t_node.size());
  const int num_bias = static_cast<int>(L.bias_begin_s.size());
  ImuOutcome out;

  // Start values.
  Mat3 R_m_i = job.calib.R_m_i;
  Vec3 b0 = Vec3::Zero();
  InitialAlignment(job, job.estimate_calib, &R_m_i, &b0);
  if (job.has_bias_init) b0 = job.bias_init;

  std::array<double, 6> c6;
  internal::ParamsFromLower(job.calib.C, c6.data());
  std::array<double, 4> q_m;
  internal::RotToQuat(R_m_i, q_m.data());
  std::vector<std::array<double, 4>> q(num_nodes);
  std::vector<std::array<double, 3>> b(num_bias);
  for (auto& bb : b) Eigen::Map<Vec3>{bb.data()} = b0;

  std::vector<std::vector<RateSegment>> segs(num_nodes - 1);
  for (int n = 0; n + 1 < num_nodes; ++n)
    segs[n] = MakeSegments(*job.imu, job.index, L.t_node[n], L.t_node[n + 1], job.solve.rate_hold, job.cubic_rates);
  {
    // Orientation states: the references, states between them integrated from the last one.
    int j = 0;
    Mat3 R = refs[0].R_w_m;
    for (int n = 0; n < num_nodes; ++n) {
      if (j < static_cast<int>(refs.size()) && L.node_of_ref[j] == n) {
        R = refs[j].R_w_m;
        ++j;
      }
      internal::RotToQuat(R, q[n].data());
      if (n + 1 < num_nodes)
        R = R * R_m_i * internal::Preintegrate(segs[n], job.calib.C, b0) * R_m_i.transpose();
    }
  }

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  internal::RightQuaternionManifold manifold;
  problem.AddParameterBlock(c6.data(), 6);
  problem.AddParameterBlock(q_m.data(), 4, &manifold);
  for (auto& qq : q) problem.AddParameterBlock(qq.data(), 4, &manifold);
  for (auto& bb : b) problem.AddParameterBlock(bb.data(), 3);
  if (!job.estimate_calib) {
    problem.SetParameterBlockConstant(c6.data());
    problem.SetParameterBlockConstant(q_m.data());
  }
  // Every residual block in the order added and the reference interval it belongs to (the
  // sandwich covariance groups the score by it).
  std::vector<ceres::ResidualBlockId> blocks;
  std::vector<double> block_t;
  // Gyro kinematics, eqs. (4), (9)-(11): white noise integrated over the interval.
  for (int n = 0; n + 1 < num_nodes; ++n) {
    const double sqrt_info = 1.0 / (job.noise.noise_density * std::sqrt(L.t_node[n + 1] - L.t_node[n]));
    block_t.push_back(0.5 * (L.t_node[n] + L.t_node[n + 1]));
    blocks.push_back(problem.AddResidualBlock(new GyroIntervalCost(std::move(segs[n]), sqrt_info), nullptr,
                             c6.data(), b[L.bias_of_interval[n]].data(), q_m.data(), q[n].data(),
                             q[n + 1].data()));
  }
  // References, eq. (14) first term, through the robust loss (SolveOptions::reference_loss_k),
  // plain least squares (a = infinity) until a wild frame switches it on below.
  double loss_a = std::numeric_limits<double>::infinity();
  std::vector<Mat3> sqrt_info_ref(refs.size());
  for (size_t j = 0; j < refs.size(); ++j) {
    const Mat3 Lc = refs[j].cov.llt().matrixL();
    sqrt_info_ref[j] = Lc.inverse();
    block_t.push_back(refs[j].t_s);
    blocks.push_back(problem.AddResidualBlock(
        new ReferenceCost(refs[j].R_w_m, sqrt_info_ref[j]),
        job.solve.reference_loss_k > 0.0 ? new internal::QuadraticLogTailLoss(&loss_a) : nullptr,
        q[L.node_of_ref[j]].data()));
  }
  // Bias process between the centres of consecutive pieces, eq. (5) with the exact
  // discretisation of eq. (2).
  for (int j = 0; j + 1 < num_bias; ++j) {
    const double dt = 0.5 * (L.bias_begin_s[j + 1] + L.bias_end_s[j + 1]) -
                      0.5 * (L.bias_begin_s[j] + L.bias_end_s[j]);
    const double tau = job.noise.bias_tau_s;
    const double gamma = GammaFromTau(tau, dt);
    const double q_rw = job.noise.bias_random_walk * job.noise.bias_random_walk;
    const double var = std::isinf(tau) ? q_rw * dt : -q_rw * 0.5 * tau * std::expm1(-2.0 * dt / tau);
    block_t.push_back(0.5 * (L.bias_begin_s[j + 1] + L.bias_end_s[j]));
    blocks.push_back(problem.AddResidualBlock(new BiasProcessCost(gamma, std::sqrt(var)), nullptr, b[j].data(),
                                              b[j + 1].data()));
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = job.solve.max_iterations;
  so.function_tolerance = job.solve.function_tolerance;
  so.gradient_tolerance = job.solve.gradient_tolerance;
  so.parameter_tolerance = job.solve.parameter_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const auto c6_0 = c6;
  const auto q_m_0 = q_m;
  const auto q_0 = q;
  const auto b_0 = b;
  ceres::Solve(so, &problem, &summary);
  if (job.solve.reference_loss_k > 0.0 && summary.IsSolutionUsable()) {
    // The whitened reference residuals of the least-squares fit, their robust scale, and the
    // threshold a = k max(1, s_hat); a residual beyond it: solved again with the loss on.
    std::vector<double> u(refs.size());
    for (size_t j = 0; j < refs.size(); ++j)
      u[j] = (sqrt_info_ref[j] * Log(refs[j].R_w_m.transpose() * internal::QuatToRot(q[L.node_of_ref[j]].data()))).norm();
    std::vector<double> sorted = u;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double s_hat = sorted[sorted.size() / 2] / 1.5382;
    const double a = job.solve.reference_loss_k * std::max(1.0, s_hat);
    int beyond = 0;
    double worst = 0.0, t_worst = 0.0;
    for (size_t j = 0; j < refs.size(); ++j)
      if (u[j] > a) {
        ++beyond;
        if (u[j] > worst) worst = u[j], t_worst = refs[j].t_s;
      }
    if (beyond > 0) {
      // In place: the parameter blocks point into these arrays.
      c6 = c6_0, q_m = q_m_0;
      std::copy(q_0.begin(), q_0.end(), q.begin());
      std::copy(b_0.begin(), b_0.end(), b.begin());
      loss_a = a;
      summary = ceres::Solver::Summary();
      ceres::Solve(so, &problem, &summary);
      out.warnings.push_back(std::to_string(beyond) + " of " + std::to_string(refs.size()) + " references lie beyond " +
                             Fmt(a) + " sigma of the least-squares fit (the worst at t = " + Fmt(t_worst) + " s, " +
                             Fmt(worst) + " sigma): solved with the robust loss, which all but ignores them (wild "
                             "frames, or a reference covariance set far too small)");
    }
  }
  const std::string failed = std::string(job.estimate_calib ? "stage A" : "stage B") +
                             " failed: imu" + std::to_string(job.index) + ": ";
  // A solve that failed, or whose cost is not finite, gives no estimate at all.
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw std::runtime_error(failed + "the solver failed: " + summary.message);
  if (!std::isfinite(summary.initial_cost) || !std::isfinite(summary.final_cost))
    throw std::runtime_error(failed + "the cost is not finite (initial " + Fmt(summary.initial_cost) +
                             ", final " + Fmt(summary.final_cost) + ")");
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!out.converged)
    out.warnings.push_back("solver did not converge after " + std::to_string(out.iterations) +
                           " iterations: " + summary.message);
  const int num_params = (job.estimate_calib ? kNumCalibParams : 0) + 3 * num_nodes + 3 * num_bias;
  const int dof = problem.NumResiduals() - num_params;
  out.chi2_per_dof = dof > 0 ? 2.0 * out.final_cost / dof : 0.0;
  if (out.chi2_per_dof > job.solve.max_chi2_per_dof)
    out.warnings.push_back("poor fit: chi2 per degree of freedom " + Fmt(out.chi2_per_dof) +
                           " > " + Fmt(job.solve.max_chi2_per_dof) +
                           " (noise densities, reference covariance or rate hold do not match)");

  out.calib.C = internal::LowerFromParams(c6.data());
  out.calib.R_m_i = internal::QuatToRot(q_m.data());
  for (size_t j = 0; j < refs.size(); ++j)
    out.R_ref_nodes.push_back(internal::QuatToRot(q[L.node_of_ref[j]].data()));
  for (auto& bb : b) out.bias.emplace_back(bb[0], bb[1], bb[2]);
  if (!out.calib.C.allFinite() || !out.calib.R_m_i.allFinite())
    throw std::runtime_error(failed + "C or R_m_i is not finite");
  for (const Vec3& bb : out.bias)
    if (!bb.allFinite()) throw std::runtime_error(failed + "a bias is not finite");

  if (job.estimate_calib) {
    // Marginal covariance of (C, R_m_i): Schur complement of the states in J^T J, in the tangent
    // space (Problem::Evaluate applies the manifolds' Plus Jacobians).
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks.push_back(c6.data());
    eo.parameter_blocks.push_back(q_m.data());
    for (auto& qq : q) eo.parameter_blocks.push_back(qq.data());
    for (auto& bb : b) eo.parameter_blocks.push_back(bb.data());
    eo.residual_blocks = blocks;
    ceres::CRSMatrix crs;
    std::vector<double> residuals;
    if (!problem.Evaluate(eo, nullptr, &residuals, nullptr, &crs))
      throw std::runtime_error(failed + "the Jacobian cannot be evaluated at the solution");
    if (crs.num_cols != kNumCalibParams + 3 * num_nodes + 3 * num_bias ||
        crs.rows.size() != static_cast<size_t>(crs.num_rows) + 1 ||
        crs.values.size() != crs.cols.size())
      throw std::runtime_error(failed + "the Jacobian has an unexpected shape");
    for (double v : crs.values)
      if (!std::isfinite(v)) throw std::runtime_error(failed + "the Jacobian is not finite at the solution");
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor>> J_row(
        crs.num_rows, crs.num_cols, static_cast<Eigen::Index>(crs.values.size()), crs.rows.data(),
        crs.cols.data(), crs.values.data());
    const Eigen::SparseMatrix<double> J = J_row;
    const int ns = crs.num_cols - kNumCalibParams;
    const Eigen::MatrixXd J_p = J.leftCols(kNumCalibParams);
    const Eigen::SparseMatrix<double> J_s = J.rightCols(ns);
    const Eigen::SparseMatrix<double> H_ss = J_s.transpose() * J_s;
    const Eigen::MatrixXd H_sp = J_s.transpose() * J_p;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H_ss);
    Eigen::MatrixXd X;  // H_ss^-1 H_sp
    Mat9 info = Mat9::Zero();
    if (ldlt.info() != Eigen::Success) {
      out.warnings.push_back("covariance: the state block is singular; no uncertainty available");
      out.cov = Mat9::Constant(std::numeric_limits<double>::infinity());
    } else {
      X = ldlt.solve(H_sp);
      info = J_p.transpose() * J_p - H_sp.transpose() * X;
      info = 0.5 * (info + info.transpose()).eval();
      // Directions the data do not fix have (near) zero information; their variance is capped at
      // 1e20 times the best-determined one instead of dividing by zero.
      Eigen::SelfAdjointEigenSolver<Mat9> es(info);
      const double d_max = std::max(es.eigenvalues().maxCoeff(), 1e-300);
      Eigen::Matrix<double, 9, 1> inv;
      for (int k = 0; k < 9; ++k) inv(k) = 1.0 / std::max(es.eigenvalues()(k), 1e-20 * d_max);
      out.cov = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    }
    if (job.covariance == CovarianceMethod::kCeres) {
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::SPARSE_QR;
      co.num_threads = 1;
      ceres::Covariance covariance(co);
      const std::vector<std::pair<const double*, const double*>> blocks = {
          {c6.data(), c6.data()}, {c6.data(), q_m.data()}, {q_m.data(), q_m.data()}};
      Eigen::Matrix<double, 9, 9, Eigen::RowMajor> cov_rm;
      if (covariance.Compute(blocks, &problem) &&
          covariance.GetCovarianceMatrixInTangentSpace({c6.data(), q_m.data()}, cov_rm.data()))
        out.cov = cov_rm;
      else
        out.warnings.push_back("ceres::Covariance failed (rank deficient); using the Schur complement");
    }
    out.cov_information = out.cov;
    if (job.model == CovarianceModel::kSandwich && out.cov.allFinite() && X.size() > 0) {
      // The score per reference interval (stage_a_sandwich.h): rows of A = J_p - J_s X.
      if (residuals.size() != static_cast<size_t>(crs.num_rows) || crs.num_rows != 3 * static_cast<int>(blocks.size()))
        throw std::runtime_error(failed + "the residuals have an unexpected shape");
      const Eigen::MatrixXd A = J_p - J_s * X;
      std::vector<double> t_ref;
      for (const auto& r : refs) t_ref.push_back(r.t_s);
      std::vector<int> group(residuals.size());
      for (size_t k = 0; k < blocks.size(); ++k) {
        const int t = static_cast<int>(std::upper_bound(t_ref.begin(), t_ref.end(), block_t[k] + kTimeEps) -
                                       t_ref.begin()) - 1;
        for (int row = 0; row < 3; ++row) group[3 * k + row] = std::clamp(t, 0, static_cast<int>(refs.size()) - 1);
      }
      // (I - P) e: e minus its least-squares fit by the whole Jacobian, the states eliminated.
      const Eigen::LDLT<Mat9> info_ldlt(info);
      const auto residual_of = [&](const Eigen::VectorXd& e) -> Eigen::VectorXd {
        const Eigen::VectorXd b_s = J_s.transpose() * e;
        const Eigen::Matrix<double, 9, 1> x_p =
            info_ldlt.solve(J_p.transpose() * e - H_sp.transpose() * ldlt.solve(b_s));
        const Eigen::VectorXd x_s = ldlt.solve(b_s - H_sp * x_p);
        return e - J_p * x_p - J_s * x_s;
      };
      const internal::SandwichResult sw = internal::SandwichCovariance(
          A, Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size())), group,
          static_cast<int>(refs.size()), info, job.hac_bandwidth, kMinHacBandwidth, residual_of, kSandwichDraws,
          0x5a4d7769636bULL + static_cast<uint64_t>(job.index));
      if (sw.ok) {
        out.cov = sw.cov;
        out.sandwich = true;
        out.hac_bandwidth = sw.bandwidth;
      }
    }
    if (!out.cov.allFinite())
      throw std::runtime_error(failed + "the covariance of C and R_m_i is not finite (the state block is singular)");
    for (int k = 0; k < kNumCalibParams; ++k) {
      // Observability is a property of the information, not of the residuals: the plain inverse.
      const double sigma = std::sqrt(std::max(out.cov_information(k, k), 0.0));
      if (!(sigma <= job.unobservable_sigma)) {
        out.unobservable.push_back(CalibParamName(k));
        out.warnings.push_back(std::string(CalibParamName(k)) +
                               " is not observable from this motion: 1-sigma " + Fmt(sigma) +
                               " > " + Fmt(job.unobservable_sigma) +
                               ": the value returned is not an estimate");
      }
    }
  }
  // A parameter the motion does not fix is reported unobservable, whatever its value; the others
  // must give a plausible C.
  if (job.estimate_calib && out.unobservable.empty()) {
    try {
      CheckPlausibleC(out.calib.C, "estimated");
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(failed + e.what());
    }
  }
  out.time_s = Seconds(start);
  return out;
}

BiasTrack MakeTrack(const Layout& L, const std::vector<Vec3>& b) {
  BiasTrack t;
  t.t_begin_s = L.bias_begin_s;
  t.t_end_s = L.bias_end_s;
  t.b = b;
  return t;
}

// Lays out and solves every IMU on its own (the costs decouple, eq. 15), in parallel; `stage`
// sets the fields that differ between stage A and stage B.
std::vector<ImuOutcome> SolveEachImu(const MultiImuSeries& imu, const PreparedRefs& prepared,
                                     const std::vector<ImuNoiseDensities>& dens, const SolveOptions& solve,
                                     std::vector<Layout>* layouts,
                                     const std::function<void(int, ImuJob*)>& stage) {
  const int N = imu.NumImus();
  layouts->assign(N, Layout{});
  std::vector<ImuOutcome> outcomes(N);
  // Every IMU solved whatever fails; the lowest failing IMU's error rethrown as it was thrown.
  core::ParallelForAll(N, solve.num_threads, [&](size_t item) {
    const int i = static_cast<int>(item);
    (*layouts)[i] = MakeLayout(imu.t_s, prepared.refs, solve.state_rate, dens[i].bias_random_walk == 0.0);
    ImuJob job;
    job.imu = &imu;
    job.index = i;
    job.refs = &prepared.refs;
    job.layout = &(*layouts)[i];
    job.noise = dens[i];
    job.solve = solve;
    stage(i, &job);
    outcomes[i] = SolveImu(job);
  });
  return outcomes;
}

}  // namespace

Vec3 BiasTrack::At(double t_s) const {
  if (b.empty()) throw std::invalid_argument("BiasTrack::At: empty track");
  const auto it = std::upper_bound(t_begin_s.begin(), t_begin_s.end(), t_s);
  const size_t j = it == t_begin_s.begin() ? 0 : static_cast<size_t>(it - t_begin_s.begin()) - 1;
  return b[std::min(j, b.size() - 1)];
}

const char* CalibParamName(int index) {
  static const char* kNames[kNumCalibParams] = {"C(0,0)", "C(1,0)", "C(1,1)",
                                                "C(2,0)", "C(2,1)", "C(2,2)",
                                                "R_m_i(x)", "R_m_i(y)", "R_m_i(z)"};
  if (index < 0 || index >= kNumCalibParams)
    throw std::invalid_argument("CalibParamName: index " + std::to_string(index) + " not in [0, 9)");
  return kNames[index];
}

void CheckPlausibleC(const Mat3& C, const std::string& who) {
  if (!C.allFinite()) throw std::invalid_argument(who + " C has a non-finite element");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const double d = C(r, c) - (r == c ? 1.0 : 0.0);
      if (!(std::abs(d) <= kMaxCDeviation)) {
        std::ostringstream os;
        os << who << " C(" << r << "," << c << ") = " << Fmt(C(r, c)) << " is not within "
           << Fmt(kMaxCDeviation) << " of the identity: no gyroscope's scale or cross-axis error "
           << "is that large";
        throw std::invalid_argument(os.str());
      }
    }
  const Eigen::JacobiSVD<Mat3> svd(C);
  const Vec3 sv = svd.singularValues();
  const double cond = sv(2) > 0.0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
  if (!(cond <= kMaxCCondition)) {
    std::ostringstream os;
    os << who << " C is near singular: condition number " << Fmt(cond) << " > " << Fmt(kMaxCCondition)
       << " (det " << Fmt(C.determinant()) << ")";
    throw std::invalid_argument(os.str());
  }
}

namespace {
// One IMU's estimate against its target: R_m_i per axis, C per element, C(t)'s spread.
void CheckImuAgainst(const StageAImu& m, const CalibrationTarget& target, const std::string& who, double n_sigma,
                     double c_floor, StageACheck* out) {
  const auto ratio = [&](double err, double allowed, const std::string& what) {
    const double q = std::abs(err) / allowed;
    if (!(q <= out->worst_ratio)) {
      out->worst_ratio = q;
      out->worst = who + what;
    }
    return std::abs(err) <= allowed;
  };
  const GyroCalibration& truth = target.calib;
  const bool with_spread = (target.C_spread.array() != 0.0).any();
  // R_m_i: the right-perturbation error per IMU axis against its 1-sigma.
  const Vec3 e = Log(truth.R_m_i.transpose() * m.calib.R_m_i);
  bool r_said = false;
  for (int a = 0; a < 3; ++a) {
    const double allowed = n_sigma * m.sigma_R_m_i_rad(a) + kTruthFloorRad;
    if (ratio(e(a), allowed, std::string(" R_m_i(") + "xyz"[a] + ")") || r_said) continue;
    std::ostringstream os;
    os << who << ": R_m_i is " << Fmt(AngleBetween(truth.R_m_i, m.calib.R_m_i) * 180.0 / M_PI)
       << " deg from the truth (axis " << "xyz"[a] << ": " << Fmt(e(a) * 180.0 / M_PI) << " deg, more than "
       << Fmt(n_sigma) << " sigma + " << Fmt(kTruthFloorRad * 180.0 / M_PI) << " deg = " << Fmt(allowed * 180.0 / M_PI)
       << " deg)";
    out->problems.push_back(os.str());
    r_said = true;
  }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c <= r; ++c) {
      const std::string el = "C(" + std::to_string(r) + "," + std::to_string(c) + ")";
      const double d = m.calib.C(r, c) - truth.C(r, c), spread = target.C_spread(r, c);
      const double drift = target.C_drift(r, c);
      const double allowed = n_sigma * m.sigma_C(r, c) + spread + drift + c_floor;
      if (ratio(d, allowed, " " + el)) continue;
      std::ostringstream os;
      os << who << ": " << el << " = " << Fmt(m.calib.C(r, c)) << " is " << Fmt(d) << " from the truth "
         << Fmt(truth.C(r, c));
      if (with_spread)
        os << " (the constant C the calibration track supports; nominal " << Fmt(target.C_nominal(r, c)) << ")";
      os << ", more than " << Fmt(n_sigma) << " sigma + ";
      if (with_spread) os << "spread " << Fmt(spread) << " + ";
      if (drift > 0.0) os << "drift from C0 " << Fmt(drift) << " + ";
      os << Fmt(c_floor) << " = " << Fmt(allowed);
      out->problems.push_back(os.str());
    }
  Eigen::Index r = 0, c = 0;
  const double spread = target.C_spread.maxCoeff(&r, &c);
  if (spread > kMaxCSpread) {
    std::ostringstream os;
    os << who << ": the true C(t) moves by " << Fmt(spread) << " rms in C(" << r << "," << c
       << ") about the constant C the calibration track supports, more than " << Fmt(kMaxCSpread)
       << ": no constant C stands for it (a scale jump or a scale regime switching within the track)";
    out->problems.push_back(os.str());
  }
}
}  // namespace

StageACheck CheckStageA(const StageAResult& result, const std::vector<CalibrationTarget>& targets, double n_sigma,
                        double c_floor) {
  StageACheck out;
  if (!targets.empty() && targets.size() != result.imus.size())
    throw std::invalid_argument("CheckStageA: " + std::to_string(targets.size()) + " targets for " +
                                std::to_string(result.imus.size()) + " IMUs");
  for (size_t i = 0; i < result.imus.size(); ++i) {
    const StageAImu& m = result.imus[i];
    const std::string who = "imu" + std::to_string(i);
    if (!m.converged)
      out.problems.push_back(who + ": the solve did not converge (" + std::to_string(m.iterations) + " iterations)");
    if (!m.unobservable.empty()) {
      std::string list;
      for (const auto& u : m.unobservable) list += (list.empty() ? "" : ", ") + u;
      out.problems.push_back(who + ": " + list + " not observable from the calibration motion");
    }
    if (!targets.empty()) CheckImuAgainst(m, targets[i], who, n_sigma, c_floor, &out);
  }
  return out;
}

std::vector<CalibrationTarget> TargetsOfAnotherTrack(std::vector<CalibrationTarget> targets) {
  for (CalibrationTarget& t : targets) t.C_drift = (t.calib.C - t.C_nominal).cwiseAbs();
  return targets;
}

std::vector<std::string> StageAProblems(const StageAResult& result, const std::vector<GyroCalibration>& truth,
                                        double n_sigma) {
  if (!truth.empty() && truth.size() != result.imus.size())
    throw std::invalid_argument("StageAProblems: " + std::to_string(truth.size()) + " true calibrations for " +
                                std::to_string(result.imus.size()) + " IMUs");
  std::vector<CalibrationTarget> targets;
  for (const GyroCalibration& g : truth) {
    CalibrationTarget t;
    t.calib = g;
    t.C_nominal = g.C;
    targets.push_back(t);
  }
  return CheckStageA(result, targets, n_sigma, kTruthFloorC).problems;
}

std::vector<std::string> ScaleStageACovariance(StageAResult* result, double lo, double hi) {
  std::vector<std::string> out;
  for (size_t i = 0; i < result->imus.size(); ++i) {
    StageAImu& m = result->imus[i];
    const double s = m.chi2_per_dof;
    if (!(s > 0.0) || !std::isfinite(s) || (s >= lo && s <= hi)) continue;
    if (m.model == CovarianceModel::kSandwich) {
      // The sandwich is measured from the residuals themselves: their size is in it already.
      std::ostringstream os;
      os << "imu" << i << ": stage A chi2/dof " << Fmt(s) << " is outside [" << Fmt(lo) << ", " << Fmt(hi)
         << "]: the noise model does not describe the residuals ("
         << (s > hi ? "larger than it says: a drifting scale or bias, a residual time offset, noise densities or "
                      "a reference covariance set too small"
                    : "smaller than it says: noise densities or a reference covariance set too large")
         << "); the covariance reported is the sandwich's, which carries that, not scaled";
      out.push_back(os.str());
      result->warnings.push_back(os.str());
      continue;
    }
    m.cov *= s;
    m.sigma_C *= std::sqrt(s);
    m.sigma_R_m_i_rad *= std::sqrt(s);
    std::ostringstream os;
    os << "imu" << i << ": stage A chi2/dof " << Fmt(s) << " is outside [" << Fmt(lo) << ", " << Fmt(hi)
       << "]: its covariance is scaled by " << Fmt(s) << " (sigmas by " << Fmt(std::sqrt(s)) << "); "
       << (s > hi ? "the residuals are larger than the noise model says: likely a residual time offset between the "
                    "IMU and the reference, rates or stamps in other units, or noise densities / a reference "
                    "covariance set too small"
                  : "the residuals are smaller than the noise model says: likely noise densities or a reference "
                    "covariance set too large");
    out.push_back(os.str());
    result->warnings.push_back(os.str());
  }
  return out;
}

std::vector<Vec3> StageAResult::FinalBiases() const {
  std::vector<Vec3> out;
  for (const auto& m : imus) out.push_back(m.bias.b.empty() ? Vec3::Zero() : m.bias.b.back());
  return out;
}

std::vector<Vec3> StageBResult::FinalBiases() const {
  std::vector<Vec3> out;
  for (const auto& m : imus) out.push_back(m.bias_end);
  return out;
}

double StageBResult::MedianChi2PerDof() const {
  std::vector<double> v;
  for (const auto& m : imus) v.push_back(m.chi2_per_dof);
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::vector<Mat3>> StageBResult::EstimatedOrientations() const {
  std::vector<std::vector<Mat3>> out;
  for (const auto& m : imus) out.push_back(m.R_w_m);
  return out;
}

StageAResult CalibrateStageA(const MultiImuSeries& imu, const std::vector<OrientationReference>& refs,
                             const std::vector<ImuNoiseDensities>& noise,
                             const StageAOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string who = "CalibrateStageA";
  PreparedRefs prepared = PrepareReferences(imu, refs, options.solve, who);
  const int N = imu.NumImus();
  const auto dens = ExpandNoise(noise, N, who);
  if (!(options.unobservable_sigma > 0.0))
    throw std::invalid_argument(who + ": unobservable_sigma must be > 0");

  std::vector<Layout> layouts;
  std::vector<ImuOutcome> outcomes = SolveEachImu(imu, prepared, dens, options.solve, &layouts, [&](int, ImuJob* job) {
    job->estimate_calib = true;
    job->unobservable_sigma = options.unobservable_sigma;
    job->covariance = options.covariance;
    job->model = options.model;
    job->hac_bandwidth = options.hac_bandwidth;
    job->cubic_rates = options.cubic_rates;
  });

  StageAResult res;
  for (const auto& w : prepared.warnings) res.warnings.push_back(w);
  for (const auto& r : prepared.refs) res.t_ref_s.push_back(r.t_s);
  for (int i = 0; i < N; ++i) {
    auto& o = outcomes[i];
    StageAImu m;
    m.calib = o.calib;
    m.noise = dens[i];
    m.cov = o.cov;
    m.cov_information = o.cov_information;
    m.model = o.sandwich ? CovarianceModel::kSandwich : CovarianceModel::kInformation;
    m.hac_bandwidth = o.hac_bandwidth;
    for (int k = 0; k < 6; ++k) {
      static const int kRow[6] = {0, 1, 1, 2, 2, 2}, kCol[6] = {0, 0, 1, 0, 1, 2};
      m.sigma_C(kRow[k], kCol[k]) = std::sqrt(std::max(o.cov(k, k), 0.0));
    }
    for (int a = 0; a < 3; ++a) m.sigma_R_m_i_rad(a) = std::sqrt(std::max(o.cov(6 + a, 6 + a), 0.0));
    m.unobservable = o.unobservable;
    m.bias = MakeTrack(layouts[i], o.bias);
    m.R_w_m = o.R_ref_nodes;
    m.initial_cost = o.initial_cost;
    m.final_cost = o.final_cost;
    m.chi2_per_dof = o.chi2_per_dof;
    m.iterations = o.iterations;
    m.time_s = o.time_s;
    m.converged = o.converged;
    m.warnings = o.warnings;
    for (const auto& w : o.warnings) res.warnings.push_back("imu" + std::to_string(i) + ": " + w);
    res.calibs.push_back(m.calib);
    res.imus.push_back(std::move(m));
  }
  res.time_s = Seconds(start);
  return res;
}

StageBResult TrackStageB(const MultiImuSeries& imu, const std::vector<OrientationReference>& refs,
                         const std::vector<GyroCalibration>& calibs,
                         const std::vector<ImuNoiseDensities>& noise,
                         const StageBOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string who = "TrackStageB";
  PreparedRefs prepared = PrepareReferences(imu, refs, options.solve, who);
  const int N = imu.NumImus();
  const auto dens = ExpandNoise(noise, N, who);
  if (static_cast<int>(calibs.size()) != N)
    throw std::invalid_argument(who + ": " + std::to_string(calibs.size()) +
                                " calibrations for " + std::to_string(N) + " IMUs");
  for (int i = 0; i < N; ++i) ValidateCalibration(calibs[i], who + ": calibration of IMU " + std::to_string(i));
  if (!options.initial_biases.empty() && static_cast<int>(options.initial_biases.size()) != N)
    throw std::invalid_argument(who + ": " + std::to_string(options.initial_biases.size()) +
                                " initial biases for " + std::to_string(N) + " IMUs");

  std::vector<Layout> layouts;
  std::vector<ImuOutcome> outcomes = SolveEachImu(imu, prepared, dens, options.solve, &layouts, [&](int i, ImuJob* job) {
    job->estimate_calib = false;
    job->calib = calibs[i];
    if (!options.initial_biases.empty()) {
      job->has_bias_init = true;
      job->bias_init = options.initial_biases[i];
    }
  });

  StageBResult res;
  for (const auto& w : prepared.warnings) res.warnings.push_back(w);
  for (const auto& r : prepared.refs) {
    res.t_ref_s.push_back(r.t_s);
    res.R_w_m_ref.push_back(r.R_w_m);
  }
  for (int i = 0; i < N; ++i) {
    auto& o = outcomes[i];
    StageBImu m;
    m.bias = MakeTrack(layouts[i], o.bias);
    m.bias_end = o.bias.back();
    m.R_w_m = o.R_ref_nodes;
    for (size_t j = 0; j < prepared.refs.size(); ++j)
      m.e_i.push_back(AxisError(prepared.refs[j].R_w_m, m.R_w_m[j], calibs[i].R_m_i));  // eq. (16)
    m.initial_cost = o.initial_cost;
    m.final_cost = o.final_cost;
    m.chi2_per_dof = o.chi2_per_dof;
    m.iterations = o.iterations;
    m.time_s = o.time_s;
    m.converged = o.converged;
    m.warnings = o.warnings;
    for (const auto& w : o.warnings) res.warnings.push_back("imu" + std::to_string(i) + ": " + w);
    res.imus.push_back(std::move(m));
  }
  res.time_s = Seconds(start);
  return res;
}

}  // namespace bacsim::fusion
