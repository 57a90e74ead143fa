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

PreparedRefs PrepareReferences(const MultiImuSeries& imu, const std::vector<OrientationReference>& refs,
                               const SolveOptions& solve, const std::string& who) {
  const int min_refs = solve.min_references;
  ValidateSeries(imu, who);
  if (!(solve.max_abs_rate_rad_s > 0.0)) throw std::invalid_argument(who + ": max_abs_rate_rad_s must be > 0");
  if (!(solve.reference_loss_k >= 0.0) || !std::isfinite(solve.reference_loss_k))
    throw std::invalid_argument(who + ": reference_loss_k must be finite and >= 0 (0: no robust loss)");
  for (Eigen::Index k = 0; k < imu.w.cols(); ++k)
    for (Eigen::Index r = 0; r < imu.w.rows(); ++r)
      if (std::abs(imu.w(r, k)) > solve.max_abs_rate_rad_s) {
        std::ostringstream os;
        os << who << ": rate of IMU " << r / 3 << " axis "
           << "xyz"[r % 3] << " at sample " << k << " (t = " << Fmt(imu.t_s[k]) << " s) is " << Fmt(imu.w(r, k))
           << " rad/s, beyond " << Fmt(solve.max_abs_rate_rad_s)
           << " rad/s: no gyroscope measures that (a corrupt sample, "
           << "or not in rad/s?)";
        throw std::invalid_argument(os.str());
      }
  if (imu.NumSamples() < 2)
    throw std::invalid_argument(who + ": need at least 2 IMU samples, got " + std::to_string(imu.NumSamples()));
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
    throw std::invalid_argument(who + ": references [" + Fmt(refs.front().t_s) + ", " + Fmt(refs.back().t_s) +
                                "] s and IMU data [" + Fmt(t0) + ", " + Fmt(t1) + "] s do not overlap in time");
  if (static_cast<int>(out.refs.size()) < std::max(min_refs, 2))
    throw std::invalid_argument(who + ": only " + std::to_string(out.refs.size()) +
                                " references lie inside the IMU data [" + Fmt(t0) + ", " + Fmt(t1) +
                                "] s, need at least " + std::to_string(std::max(min_refs, 2)));
  const size_t dropped = refs.size() - out.refs.size();
  if (dropped > 0) out.warnings.push_back(std::to_string(dropped) + " references outside the IMU data were not used");
  return out;
}

std::vector<ImuNoiseDensities> ExpandNoise(const std::vector<ImuNoiseDensities>& noise, int n, const std::string& who) {
  std::vector<ImuNoiseDensities> out;
  if (noise.size() == 1)
    out.assign(n, noise[0]);
  else if (static_cast<int>(noise.size()) == n)
    out = noise;
  else
    throw std::invalid_argument(who + ": " + std::to_string(noise.size()) + " noise densities for " +
                                std::to_string(n) + " IMUs (give 1 or one per IMU)");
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
  std::vector<double> t_node;         // [s]
  std::vector<int> node_of_ref;       // reference j sits on node node_of_ref[j]
  std::vector<int> bias_of_interval;  // node interval n uses bias piece bias_of_interval[n]
  std::vector<double> bias_begin_s;   // [s] per bias piece
  std::vector<double> bias_end_s;     // [s]
};

Layout MakeLayout(const std::vector<double>& t_imu, const std::vector<OrientationReference>& refs, StateRate rate,
                  bool constant_bias) {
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
std::vector<RateSegment> MakeSegments(const MultiImuSeries& imu, int i, double a, double b, RateHold hold,
                                      bool cubic = false) {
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
  GyroCalibration calib;  // start values (stage A) or fixed values (stage B)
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
    const auto segs = MakeSegments(*job.imu, job.index, refs[j].t_s, refs[j + 1].t_s, job.solve.rate_hold);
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
    for (size_t k = 0; k < w.size(); ++k) H += w[k] * (w_m[k] - w_m_mean) * (u[k] - u_mean).transpose();
    *R_m_i = H.norm() > 0.0 ? ProjectToSO3(H) : Mat3::Identity();
  }
  *b = u_mean - R_m_i->transpose() * w_m_mean;
}

// The Jacobian at the solution, its columns split into the calibration's (p) and the states' (s),
// and the pieces of the Schur complement that eliminates the states.
struct Linearization {
  std::vector<double> residuals;
  int num_rows = 0;
  Eigen::MatrixXd J_p;
  Eigen::SparseMatrix<double> J_s;
  Eigen::MatrixXd H_sp;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;  // of H_ss = J_s^T J_s
  Eigen::MatrixXd X;                                        // H_ss^-1 H_sp (empty: H_ss singular)
  Mat9 info = Mat9::Zero();                                 // of (C, R_m_i), the states eliminated
};

// Reference residuals beyond the robust loss's threshold after a least-squares fit.
struct WildReferences {
  double a = 0.0;  // [sigma] the threshold k max(1, s_hat)
  int beyond = 0;
  double worst = 0.0, t_worst = 0.0;
};

// Stage A or B for one IMU, in its phases: start values, parameter and residual blocks, the solve
// (again with the robust loss when a reference is wild), checks of the result, its assembly and
// the covariance of (C, R_m_i). The problem points into the members: an ImuSolver is not copied.
class ImuSolver {
 public:
  explicit ImuSolver(const ImuJob& job);
  ImuSolver(const ImuSolver&) = delete;
  ImuSolver& operator=(const ImuSolver&) = delete;
  ImuOutcome Run();

 private:
  static ceres::Problem::Options ProblemOptions();
  std::vector<std::vector<RateSegment>> StartValues();
  void AddParameterBlocks();
  void AddGyroBlocks(std::vector<std::vector<RateSegment>>* segs);
  void AddReferenceBlocks();
  void AddBiasProcessBlocks();
  ceres::Solver::Options SolverOptions() const;
  void Solve();
  WildReferences FindWildReferences() const;
  void CheckSolve();
  void AssembleResult();
  void Covariance();
  void Linearize(Linearization* lin);
  void SchurCovariance(Linearization* lin);
  void CeresCovariance();
  void SandwichCovariance(const Linearization& lin);
  void CheckObservability();

  const ImuJob& job_;
  const std::vector<OrientationReference>& refs_;
  const Layout& L_;
  const int num_nodes_;
  const int num_bias_;
  const std::string failed_;  // the start of every error message
  std::array<double, 6> c6_;
  std::array<double, 4> q_m_;
  std::vector<std::array<double, 4>> q_;
  std::vector<std::array<double, 3>> b_;
  internal::RightQuaternionManifold manifold_;
  // The robust loss's threshold: plain least squares (infinity) until a wild frame switches it on.
  double loss_a_ = std::numeric_limits<double>::infinity();
  std::vector<Mat3> sqrt_info_ref_;
  // Every residual block in the order added and the reference interval it belongs to (the
  // sandwich covariance groups the score by it).
  std::vector<ceres::ResidualBlockId> blocks_;
  std::vector<double> block_t_;
  ceres::Problem problem_;
  ceres::Solver::Summary summary_;
  ImuOutcome out_;
};

ImuSolver::ImuSolver(const ImuJob& job)
    : job_(job),
      refs_(*job.refs),
      L_(*job.layout),
      num_nodes_(static_cast<int>(L_.t_node.size())),
      num_bias_(static_cast<int>(L_.bias_begin_s.size())),
      failed_(std::string(job.estimate_calib ? "stage A" : "stage B") + " failed: imu" + std::to_string(job.index) +
              ": "),
      problem_(ProblemOptions()) {}

ceres::Problem::Options ImuSolver::ProblemOptions() {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return problem_options;
}

ImuOutcome ImuSolver::Run() {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<RateSegment>> segs = StartValues();
  AddParameterBlocks();
  AddGyroBlocks(&segs);
  AddReferenceBlocks();
  AddBiasProcessBlocks();
  Solve();
  CheckSolve();
  AssembleResult();
  if (job_.estimate_calib) Covariance();
  // A parameter the motion does not fix is reported unobservable, whatever its value; the others
  // must give a plausible C.
  if (job_.estimate_calib && out_.unobservable.empty()) {
    try {
      CheckPlausibleC(out_.calib.C, "estimated");
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(failed_ + e.what());
    }
  }
  out_.time_s = Seconds(start);
  return std::move(out_);
}

// Start values of C, R_m_i, the biases and the orientation states; returns the measured rate of
// each state interval.
std::vector<std::vector<RateSegment>> ImuSolver::StartValues() {
  Mat3 R_m_i = job_.calib.R_m_i;
  Vec3 b0 = Vec3::Zero();
  InitialAlignment(job_, job_.estimate_calib, &R_m_i, &b0);
  if (job_.has_bias_init) b0 = job_.bias_init;

  internal::ParamsFromLower(job_.calib.C, c6_.data());
  internal::RotToQuat(R_m_i, q_m_.data());
  q_.resize(num_nodes_);
  b_.resize(num_bias_);
  for (auto& bb : b_) Eigen::Map<Vec3>{bb.data()} = b0;

  std::vector<std::vector<RateSegment>> segs(num_nodes_ - 1);
  for (int n = 0; n + 1 < num_nodes_; ++n)
    segs[n] =
        MakeSegments(*job_.imu, job_.index, L_.t_node[n], L_.t_node[n + 1], job_.solve.rate_hold, job_.cubic_rates);
  // Orientation states: the references, states between them integrated from the last one.
  int j = 0;
  Mat3 R = refs_[0].R_w_m;
  for (int n = 0; n < num_nodes_; ++n) {
    if (j < static_cast<int>(refs_.size()) && L_.node_of_ref[j] == n) {
      R = refs_[j].R_w_m;
      ++j;
    }
    internal::RotToQuat(R, q_[n].data());
    if (n + 1 < num_nodes_) R = R * R_m_i * internal::Preintegrate(segs[n], job_.calib.C, b0) * R_m_i.transpose();
  }
  return segs;
}

void ImuSolver::AddParameterBlocks() {
  problem_.AddParameterBlock(c6_.data(), 6);
  problem_.AddParameterBlock(q_m_.data(), 4, &manifold_);
  for (auto& qq : q_) problem_.AddParameterBlock(qq.data(), 4, &manifold_);
  for (auto& bb : b_) problem_.AddParameterBlock(bb.data(), 3);
  if (!job_.estimate_calib) {
    problem_.SetParameterBlockConstant(c6_.data());
    problem_.SetParameterBlockConstant(q_m_.data());
  }
}

// Gyro kinematics, eqs. (4), (9)-(11): white noise integrated over the interval.
void ImuSolver::AddGyroBlocks(std::vector<std::vector<RateSegment>>* segs) {
  for (int n = 0; n + 1 < num_nodes_; ++n) {
    const double sqrt_info = 1.0 / (job_.noise.noise_density * std::sqrt(L_.t_node[n + 1] - L_.t_node[n]));
    block_t_.push_back(0.5 * (L_.t_node[n] + L_.t_node[n + 1]));
    blocks_.push_back(problem_.AddResidualBlock(new GyroIntervalCost(std::move((*segs)[n]), sqrt_info), nullptr,
                                                c6_.data(), b_[L_.bias_of_interval[n]].data(), q_m_.data(),
                                                q_[n].data(), q_[n + 1].data()));
  }
}

// References, eq. (14) first term, through the robust loss (SolveOptions::reference_loss_k),
// plain least squares (a = infinity) until a wild frame switches it on (Solve).
void ImuSolver::AddReferenceBlocks() {
  sqrt_info_ref_.resize(refs_.size());
  for (size_t j = 0; j < refs_.size(); ++j) {
    const Mat3 Lc = refs_[j].cov.llt().matrixL();
    sqrt_info_ref_[j] = Lc.inverse();
    block_t_.push_back(refs_[j].t_s);
    blocks_.push_back(problem_.AddResidualBlock(
        new ReferenceCost(refs_[j].R_w_m, sqrt_info_ref_[j]),
        job_.solve.reference_loss_k > 0.0 ? new internal::QuadraticLogTailLoss(&loss_a_) : nullptr,
        q_[L_.node_of_ref[j]].data()));
  }
}

// Bias process between the centres of consecutive pieces, eq. (5) with the exact
// discretisation of eq. (2).
void ImuSolver::AddBiasProcessBlocks() {
  for (int j = 0; j + 1 < num_bias_; ++j) {
    const double dt =
        0.5 * (L_.bias_begin_s[j + 1] + L_.bias_end_s[j + 1]) - 0.5 * (L_.bias_begin_s[j] + L_.bias_end_s[j]);
    const double tau = job_.noise.bias_tau_s;
    const double gamma = GammaFromTau(tau, dt);
    const double q_rw = job_.noise.bias_random_walk * job_.noise.bias_random_walk;
    const double var = std::isinf(tau) ? q_rw * dt : -q_rw * 0.5 * tau * std::expm1(-2.0 * dt / tau);
    block_t_.push_back(0.5 * (L_.bias_begin_s[j + 1] + L_.bias_end_s[j]));
    blocks_.push_back(
        problem_.AddResidualBlock(new BiasProcessCost(gamma, std::sqrt(var)), nullptr, b_[j].data(), b_[j + 1].data()));
  }
}

ceres::Solver::Options ImuSolver::SolverOptions() const {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = job_.solve.max_iterations;
  so.function_tolerance = job_.solve.function_tolerance;
  so.gradient_tolerance = job_.solve.gradient_tolerance;
  so.parameter_tolerance = job_.solve.parameter_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  return so;
}

// Least squares first; a reference residual beyond the robust threshold: solved again from the
// same start values with the loss on.
void ImuSolver::Solve() {
  const ceres::Solver::Options so = SolverOptions();
  const auto c6_0 = c6_;
  const auto q_m_0 = q_m_;
  const auto q_0 = q_;
  const auto b_0 = b_;
  ceres::Solve(so, &problem_, &summary_);
  if (!(job_.solve.reference_loss_k > 0.0 && summary_.IsSolutionUsable())) return;
  const WildReferences wild = FindWildReferences();
  if (wild.beyond == 0) return;
  // In place: the parameter blocks point into these arrays.
  c6_ = c6_0, q_m_ = q_m_0;
  std::copy(q_0.begin(), q_0.end(), q_.begin());
  std::copy(b_0.begin(), b_0.end(), b_.begin());
  loss_a_ = wild.a;
  summary_ = ceres::Solver::Summary();
  ceres::Solve(so, &problem_, &summary_);
  out_.warnings.push_back(
      std::to_string(wild.beyond) + " of " + std::to_string(refs_.size()) + " references lie beyond " + Fmt(wild.a) +
      " sigma of the least-squares fit (the worst at t = " + Fmt(wild.t_worst) + " s, " + Fmt(wild.worst) +
      " sigma): solved with the robust loss, which all but ignores them (wild "
      "frames, or a reference covariance set far too small)");
}

// The whitened reference residuals of the least-squares fit, their robust scale, and the
// threshold a = k max(1, s_hat); the residuals beyond it.
WildReferences ImuSolver::FindWildReferences() const {
  std::vector<double> u(refs_.size());
  for (size_t j = 0; j < refs_.size(); ++j)
    u[j] = (sqrt_info_ref_[j] * Log(refs_[j].R_w_m.transpose() * internal::QuatToRot(q_[L_.node_of_ref[j]].data())))
               .norm();
  std::vector<double> sorted = u;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double s_hat = sorted[sorted.size() / 2] / 1.5382;
  WildReferences wild;
  wild.a = job_.solve.reference_loss_k * std::max(1.0, s_hat);
  for (size_t j = 0; j < refs_.size(); ++j)
    if (u[j] > wild.a) {
      ++wild.beyond;
      if (u[j] > wild.worst) wild.worst = u[j], wild.t_worst = refs_[j].t_s;
    }
  return wild;
}

// A solve that failed, or whose cost is not finite, gives no estimate at all; the solver's
// statistics and the fit's chi2.
void ImuSolver::CheckSolve() {
  const ceres::Solver::Summary& summary = summary_;
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw std::runtime_error(failed_ + "the solver failed: " + summary.message);
  if (!std::isfinite(summary.initial_cost) || !std::isfinite(summary.final_cost))
    throw std::runtime_error(failed_ + "the cost is not finite (initial " + Fmt(summary.initial_cost) + ", final " +
                             Fmt(summary.final_cost) + ")");
  out_.initial_cost = summary.initial_cost;
  out_.final_cost = summary.final_cost;
  out_.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out_.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!out_.converged)
    out_.warnings.push_back("solver did not converge after " + std::to_string(out_.iterations) +
                            " iterations: " + summary.message);
  const int num_params = (job_.estimate_calib ? kNumCalibParams : 0) + 3 * num_nodes_ + 3 * num_bias_;
  const int dof = problem_.NumResiduals() - num_params;
  out_.chi2_per_dof = dof > 0 ? 2.0 * out_.final_cost / dof : 0.0;
  if (out_.chi2_per_dof > job_.solve.max_chi2_per_dof)
    out_.warnings.push_back("poor fit: chi2 per degree of freedom " + Fmt(out_.chi2_per_dof) + " > " +
                            Fmt(job_.solve.max_chi2_per_dof) +
                            " (noise densities, reference covariance or rate hold do not match)");
}

void ImuSolver::AssembleResult() {
  out_.calib.C = internal::LowerFromParams(c6_.data());
  out_.calib.R_m_i = internal::QuatToRot(q_m_.data());
  for (size_t j = 0; j < refs_.size(); ++j)
    out_.R_ref_nodes.push_back(internal::QuatToRot(q_[L_.node_of_ref[j]].data()));
  for (auto& bb : b_) out_.bias.emplace_back(bb[0], bb[1], bb[2]);
  if (!out_.calib.C.allFinite() || !out_.calib.R_m_i.allFinite())
    throw std::runtime_error(failed_ + "C or R_m_i is not finite");
  for (const Vec3& bb : out_.bias)
    if (!bb.allFinite()) throw std::runtime_error(failed_ + "a bias is not finite");
}

// The covariance of (C, R_m_i): the inverse information (Schur complement, or ceres::Covariance),
// then by default the sandwich about it; and which parameters the motion does not fix.
void ImuSolver::Covariance() {
  Linearization lin;
  Linearize(&lin);
  SchurCovariance(&lin);
  if (job_.covariance == CovarianceMethod::kCeres) CeresCovariance();
  out_.cov_information = out_.cov;
  if (job_.model == CovarianceModel::kSandwich && out_.cov.allFinite() && lin.X.size() > 0) SandwichCovariance(lin);
  if (!out_.cov.allFinite())
    throw std::runtime_error(failed_ + "the covariance of C and R_m_i is not finite (the state block is singular)");
  CheckObservability();
}

// The Jacobian at the solution in the tangent space (Problem::Evaluate applies the manifolds'
// Plus Jacobians), split into its calibration and state columns.
void ImuSolver::Linearize(Linearization* lin) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks.push_back(c6_.data());
  eo.parameter_blocks.push_back(q_m_.data());
  for (auto& qq : q_) eo.parameter_blocks.push_back(qq.data());
  for (auto& bb : b_) eo.parameter_blocks.push_back(bb.data());
  eo.residual_blocks = blocks_;
  ceres::CRSMatrix crs;
  if (!problem_.Evaluate(eo, nullptr, &lin->residuals, nullptr, &crs))
    throw std::runtime_error(failed_ + "the Jacobian cannot be evaluated at the solution");
  if (crs.num_cols != kNumCalibParams + 3 * num_nodes_ + 3 * num_bias_ ||
      crs.rows.size() != static_cast<size_t>(crs.num_rows) + 1 || crs.values.size() != crs.cols.size())
    throw std::runtime_error(failed_ + "the Jacobian has an unexpected shape");
  for (double v : crs.values)
    if (!std::isfinite(v)) throw std::runtime_error(failed_ + "the Jacobian is not finite at the solution");
  lin->num_rows = crs.num_rows;
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor>> J_row(
      crs.num_rows, crs.num_cols, static_cast<Eigen::Index>(crs.values.size()), crs.rows.data(), crs.cols.data(),
      crs.values.data());
  const Eigen::SparseMatrix<double> J = J_row;
  const int ns = crs.num_cols - kNumCalibParams;
  lin->J_p = J.leftCols(kNumCalibParams);
  lin->J_s = J.rightCols(ns);
  const Eigen::SparseMatrix<double> H_ss = lin->J_s.transpose() * lin->J_s;
  lin->H_sp = lin->J_s.transpose() * lin->J_p;
  lin->ldlt.compute(H_ss);
}

// Marginal covariance of (C, R_m_i): the Schur complement of the states in J^T J, inverted.
void ImuSolver::SchurCovariance(Linearization* lin) {
  if (lin->ldlt.info() != Eigen::Success) {
    out_.warnings.push_back("covariance: the state block is singular; no uncertainty available");
    out_.cov = Mat9::Constant(std::numeric_limits<double>::infinity());
    return;
  }
  lin->X = lin->ldlt.solve(lin->H_sp);
  Mat9& info = lin->info;
  info = lin->J_p.transpose() * lin->J_p - lin->H_sp.transpose() * lin->X;
  info = 0.5 * (info + info.transpose()).eval();
  // Directions the data do not fix have (near) zero information; their variance is capped at
  // 1e20 times the best-determined one instead of dividing by zero.
  Eigen::SelfAdjointEigenSolver<Mat9> es(info);
  const double d_max = std::max(es.eigenvalues().maxCoeff(), 1e-300);
  Eigen::Matrix<double, 9, 1> inv;
  for (int k = 0; k < 9; ++k) inv(k) = 1.0 / std::max(es.eigenvalues()(k), 1e-20 * d_max);
  out_.cov = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

void ImuSolver::CeresCovariance() {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> pairs = {
      {c6_.data(), c6_.data()}, {c6_.data(), q_m_.data()}, {q_m_.data(), q_m_.data()}};
  Eigen::Matrix<double, 9, 9, Eigen::RowMajor> cov_rm;
  if (covariance.Compute(pairs, &problem_) &&
      covariance.GetCovarianceMatrixInTangentSpace({c6_.data(), q_m_.data()}, cov_rm.data()))
    out_.cov = cov_rm;
  else
    out_.warnings.push_back("ceres::Covariance failed (rank deficient); using the Schur complement");
}

// The score per reference interval (stage_a_sandwich.h): rows of A = J_p - J_s X.
void ImuSolver::SandwichCovariance(const Linearization& lin) {
  const std::vector<double>& residuals = lin.residuals;
  if (residuals.size() != static_cast<size_t>(lin.num_rows) || lin.num_rows != 3 * static_cast<int>(blocks_.size()))
    throw std::runtime_error(failed_ + "the residuals have an unexpected shape");
  const Eigen::MatrixXd A = lin.J_p - lin.J_s * lin.X;
  std::vector<double> t_ref;
  for (const auto& r : refs_) t_ref.push_back(r.t_s);
  std::vector<int> group(residuals.size());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const int t =
        static_cast<int>(std::upper_bound(t_ref.begin(), t_ref.end(), block_t_[k] + kTimeEps) - t_ref.begin()) - 1;
    for (int row = 0; row < 3; ++row) group[3 * k + row] = std::clamp(t, 0, static_cast<int>(refs_.size()) - 1);
  }
  // (I - P) e: e minus its least-squares fit by the whole Jacobian, the states eliminated.
  const Eigen::LDLT<Mat9> info_ldlt(lin.info);
  const auto residual_of = [&](const Eigen::VectorXd& e) -> Eigen::VectorXd {
    const Eigen::VectorXd b_s = lin.J_s.transpose() * e;
    const Eigen::Matrix<double, 9, 1> x_p =
        info_ldlt.solve(lin.J_p.transpose() * e - lin.H_sp.transpose() * lin.ldlt.solve(b_s));
    const Eigen::VectorXd x_s = lin.ldlt.solve(b_s - lin.H_sp * x_p);
    return e - lin.J_p * x_p - lin.J_s * x_s;
  };
  const internal::SandwichResult sw = internal::SandwichCovariance(
      A, Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size())), group,
      static_cast<int>(refs_.size()), lin.info, job_.hac_bandwidth, kMinHacBandwidth, residual_of, kSandwichDraws,
      0x5a4d7769636bULL + static_cast<uint64_t>(job_.index));
  if (sw.ok) {
    out_.cov = sw.cov;
    out_.sandwich = true;
    out_.hac_bandwidth = sw.bandwidth;
  }
}

// Observability is a property of the information, not of the residuals: the plain inverse.
void ImuSolver::CheckObservability() {
  for (int k = 0; k < kNumCalibParams; ++k) {
    const double sigma = std::sqrt(std::max(out_.cov_information(k, k), 0.0));
    if (!(sigma <= job_.unobservable_sigma)) {
      out_.unobservable.push_back(CalibParamName(k));
      out_.warnings.push_back(std::string(CalibParamName(k)) + " is not observable from this motion: 1-sigma " +
                              Fmt(sigma) + " > " + Fmt(job_.unobservable_sigma) +
                              ": the value returned is not an estimate");
    }
  }
}

ImuOutcome SolveImu(const ImuJob& job) {
  ImuSolver solver(job);
  return solver.Run();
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
                                     std::vector<Layout>* layouts, const std::function<void(int, ImuJob*)>& stage) {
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
  static const char* kNames[kNumCalibParams] = {"C(0,0)", "C(1,0)",   "C(1,1)",   "C(2,0)",  "C(2,1)",
                                                "C(2,2)", "R_m_i(x)", "R_m_i(y)", "R_m_i(z)"};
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
        os << who << " C(" << r << "," << c << ") = " << Fmt(C(r, c)) << " is not within " << Fmt(kMaxCDeviation)
           << " of the identity: no gyroscope's scale or cross-axis error "
           << "is that large";
        throw std::invalid_argument(os.str());
      }
    }
  const Eigen::JacobiSVD<Mat3> svd(C);
  const Vec3 sv = svd.singularValues();
  const double cond = sv(2) > 0.0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
  if (!(cond <= kMaxCCondition)) {
    std::ostringstream os;
    os << who << " C is near singular: condition number " << Fmt(cond) << " > " << Fmt(kMaxCCondition) << " (det "
       << Fmt(C.determinant()) << ")";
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
       << " deg from the truth (axis "
       << "xyz"[a] << ": " << Fmt(e(a) * 180.0 / M_PI) << " deg, more than " << Fmt(n_sigma) << " sigma + "
       << Fmt(kTruthFloorRad * 180.0 / M_PI) << " deg = " << Fmt(allowed * 180.0 / M_PI) << " deg)";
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
                             const std::vector<ImuNoiseDensities>& noise, const StageAOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string who = "CalibrateStageA";
  PreparedRefs prepared = PrepareReferences(imu, refs, options.solve, who);
  const int N = imu.NumImus();
  const auto dens = ExpandNoise(noise, N, who);
  if (!(options.unobservable_sigma > 0.0)) throw std::invalid_argument(who + ": unobservable_sigma must be > 0");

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
                         const std::vector<GyroCalibration>& calibs, const std::vector<ImuNoiseDensities>& noise,
                         const StageBOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string who = "TrackStageB";
  PreparedRefs prepared = PrepareReferences(imu, refs, options.solve, who);
  const int N = imu.NumImus();
  const auto dens = ExpandNoise(noise, N, who);
  if (static_cast<int>(calibs.size()) != N)
    throw std::invalid_argument(who + ": " + std::to_string(calibs.size()) + " calibrations for " + std::to_string(N) +
                                " IMUs");
  for (int i = 0; i < N; ++i) ValidateCalibration(calibs[i], who + ": calibration of IMU " + std::to_string(i));
  if (!options.initial_biases.empty() && static_cast<int>(options.initial_biases.size()) != N)
    throw std::invalid_argument(who + ": " + std::to_string(options.initial_biases.size()) + " initial biases for " +
                                std::to_string(N) + " IMUs");

  std::vector<Layout> layouts;
  std::vector<ImuOutcome> outcomes =
      SolveEachImu(imu, prepared, dens, options.solve, &layouts, [&](int i, ImuJob* job) {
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
