#include "bacsim/fusion/baselines.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>

#include "bacsim/fusion/hybrid.h"
#include "bacsim/fusion/online_bac.h"

namespace bacsim::fusion {
using core::Exp;
using core::Log;
using core::Mat3;
using core::Vec3;

Eigen::MatrixXd CorrectedAxisNoiseVariance(const std::vector<ImuNoiseDensities>& densities,
                                           const std::vector<GyroCalibration>& calibs) {
  const size_t n = calibs.size();
  if (densities.size() != n) {
    std::ostringstream os;
    os << "needs the gyro noise densities of every IMU: " << densities.size() << " for " << n << " IMUs";
    throw std::invalid_argument(os.str());
  }
  Eigen::MatrixXd var(static_cast<Eigen::Index>(n), 3);
  for (size_t i = 0; i < n; ++i) {
    const Vec3 N = AxisNoiseDensity(densities[i]);
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(N(a)) || !(N(a) > 0.0)) {
        std::ostringstream os;
        os << "gyro noise density of IMU " << i << " axis "
           << "xyz"[a] << " is " << N(a) << ", not finite and > 0";
        throw std::invalid_argument(os.str());
      }
    // y = C w~ - b with white noise n on w~ (diagonal N^2): var(y_a) = sum_b C(a, b)^2 N_b^2.
    const Vec3 v = calibs[i].C.cwiseAbs2() * N.cwiseAbs2();
    var.row(static_cast<Eigen::Index>(i)) = v.transpose();
  }
  return var;
}

LinearFusion MakeNoiseWeighted(const std::vector<ImuNoiseDensities>& densities,
                               const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases) {
  const Eigen::MatrixXd var = CorrectedAxisNoiseVariance(densities, calibs);
  return MakeWeightedAxes(var.cwiseInverse(), calibs, biases, "noise_weighted");
}

Vec3 MedianAxesRate(const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases,
                    const Eigen::Ref<const Eigen::VectorXd>& w_stack) {
  const int n = static_cast<int>(calibs.size());
  std::vector<Vec3> m(n);
  for (int i = 0; i < n; ++i) m[i] = calibs[i].R_m_i * CorrectRate(calibs[i].C, w_stack.segment<3>(3 * i), biases[i]);
  Vec3 out;
  std::vector<double> v(n);
  for (int a = 0; a < 3; ++a) {
    for (int i = 0; i < n; ++i) v[i] = m[i](a);
    std::sort(v.begin(), v.end());
    out(a) = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  return out;
}

std::unique_ptr<StreamingEstimator> MakeMedianAxesStream(const StreamContext& context) {
  const auto& ev = context.evidence;
  MakeAve(ev.calibs, ev.biases);  // validates the calibrations and biases
  return std::make_unique<PerSampleStream>(
      static_cast<int>(ev.calibs.size()), context.hold,
      [calibs = ev.calibs, biases = ev.biases](const Eigen::VectorXd& w) { return MedianAxesRate(calibs, biases, w); });
}

namespace {

class OnlineBacStream : public StreamingEstimator {
 public:
  OnlineBacStream(const StreamContext& c, OnlineBacOptions o)
      : bac_(c.evidence.calibs, c.evidence.biases, o), t_window_s_(c.t_window_s) {}
  void AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) override { bac_.AddImu(t_s, w_stack); }
  void AddReference(double t_s, const Mat3& R_w_m, const Mat3&) override {
    if (t_s >= t_window_s_) bac_.AddReference(t_s, R_w_m);
  }
  Vec3 Rate(double t_s) const override { return bac_.RateAt(t_s); }

 private:
  OnlineBac bac_;
  double t_window_s_;
};

}  // namespace

KfVirtualGyro::KfVirtualGyro(const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases,
                             const std::vector<ImuNoiseDensities>& densities, KfVirtualGyroOptions options)
    : n_(static_cast<int>(calibs.size())), options_(options), b_(biases) {
  MakeAve(calibs, biases);  // validates the calibrations and biases
  var_axis_ = CorrectedAxisNoiseVariance(densities, std::vector<GyroCalibration>(calibs.size()));  // N^2 per raw axis
  weighted_ = MakeNoiseWeighted(densities, calibs, biases);
  if (!(options_.bias_prior_sigma_rad_s >= 0.0) || !(options_.rate_prior_sigma_rad_s > 0.0) ||
      !(options_.initial_rate_psd > 0.0) || !(options_.min_rate_psd > 0.0))
    throw std::invalid_argument("KfVirtualGyro: prior sigmas and rate densities must be > 0");
  Mat3 noise_a = Mat3::Zero();  // covariance density of the noise-weighted rate [rad^2/s]
  for (int i = 0; i < n_; ++i) {
    const double rw = densities[i].bias_random_walk;
    if (!std::isfinite(rw) || rw < 0.0)
      throw std::invalid_argument("KfVirtualGyro: bias random walk of IMU " + std::to_string(i) +
                                  " is not finite and >= 0");
    q_b_.push_back(rw * rw);
    C_inv_.push_back(calibs[i].C.inverse());
    C_inv_R_i_m_.push_back(C_inv_.back() * calibs[i].R_m_i.transpose());
    const Mat3 M_i = weighted_.M.block<3, 3>(0, 3 * i);
    noise_a += M_i * var_axis_.row(i).transpose().asDiagonal() * M_i.transpose();
  }
  s_a2_ = noise_a.trace() / 3.0;
  const int D = 6 + 3 * n_;
  P_ = Eigen::MatrixXd::Zero(D, D);
  P_.block<3, 3>(3, 3) = Mat3::Identity() * options_.rate_prior_sigma_rad_s * options_.rate_prior_sigma_rad_s;
  for (int i = 0; i < n_; ++i)
    P_.block<3, 3>(6 + 3 * i, 6 + 3 * i) =
        Mat3::Identity() * options_.bias_prior_sigma_rad_s * options_.bias_prior_sigma_rad_s;
  q_w_ = options_.initial_rate_psd;
}

void KfVirtualGyro::Propagate(double dt) {
  const int D = static_cast<int>(P_.rows());
  if (anchored_) {
    // theta' = A theta + dt (w - w^), A = Exp(-w^ dt): Phi P Phi^T touches the theta rows and columns.
    const Mat3 A = Exp(-w_ * dt);
    const Eigen::MatrixXd top = A * P_.topRows(3) + dt * P_.middleRows(3, 3);
    P_.topRows(3) = top;
    const Eigen::MatrixXd left = P_.leftCols(3) * A.transpose() + dt * P_.middleCols(3, 3);
    P_.leftCols(3) = left;
    R_ = R_ * Exp(w_ * dt);
    // The rate's random walk integrated into the orientation.
    P_.block<3, 3>(0, 0) += Mat3::Identity() * q_w_ * dt * dt * dt / 3.0;
    P_.block<3, 3>(0, 3) += Mat3::Identity() * q_w_ * dt * dt / 2.0;
    P_.block<3, 3>(3, 0) += Mat3::Identity() * q_w_ * dt * dt / 2.0;
  }
  P_.block<3, 3>(3, 3) += Mat3::Identity() * q_w_ * dt;
  for (int i = 0; i < n_; ++i) P_.block<3, 3>(6 + 3 * i, 6 + 3 * i) += Mat3::Identity() * q_b_[i] * dt;
  (void)D;
}

void KfVirtualGyro::AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) {
  if (w_stack.size() != 3 * n_)
    throw std::invalid_argument("KfVirtualGyro::AddImu: " + std::to_string(w_stack.size()) + " rates for " +
                                std::to_string(n_) + " IMUs");
  if (!std::isfinite(t_s) || !w_stack.allFinite())
    throw std::invalid_argument("KfVirtualGyro::AddImu: sample not finite");
  if (samples_ > 0 && !(t_s > t_last_)) throw std::invalid_argument("KfVirtualGyro::AddImu: samples out of order");
  const Vec3 a = weighted_.Apply(w_stack);
  if (samples_ == 0) {  // the first sample: the rate's prior mean
    w_ = a;
    a_last_ = a;
    t_last_ = t_s;
    ++samples_;
    return;
  }
  const double dt = t_s - t_last_;
  // The rate's random-walk density from the motion (method of moments on the increments).
  inc_sum_ += (a - a_last_).squaredNorm() / 3.0;
  noise_sum_ += 2.0 * s_a2_ / dt;
  dt_sum_ += dt;
  if (++inc_n_ >= 10) q_w_ = std::max(options_.min_rate_psd, (inc_sum_ - noise_sum_) / dt_sum_);
  Propagate(dt);
  // 3N scalar updates: w~_ia = (C_i^-1 (R_i_m w + b_i))_a + n, var(n) = N_ia^2 / dt.
  const int D = static_cast<int>(P_.rows());
  Vec3 d_theta = Vec3::Zero();
  Eigen::VectorXd PHt(D);
  for (int i = 0; i < n_; ++i)
    for (int ax = 0; ax < 3; ++ax) {
      const Eigen::RowVector3d h_w = C_inv_R_i_m_[i].row(ax);
      const Eigen::RowVector3d h_b = C_inv_[i].row(ax);
      const int cb = 6 + 3 * i;
      const double r = w_stack(3 * i + ax) - h_w.dot(w_) - h_b.dot(b_[i]);
      PHt = P_.middleCols(3, 3) * h_w.transpose() + P_.middleCols(cb, 3) * h_b.transpose();
      const double s = h_w.dot(PHt.segment<3>(3)) + h_b.dot(PHt.segment<3>(cb)) + var_axis_(i, ax) / dt;
      const Eigen::VectorXd k = PHt / s;
      d_theta += k.head<3>() * r;
      w_ += k.segment<3>(3) * r;
      for (int j = 0; j < n_; ++j) b_[j] += k.segment<3>(6 + 3 * j) * r;
      P_.noalias() -= k * PHt.transpose();
    }
  if (anchored_) R_ = R_ * Exp(d_theta);
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  a_last_ = a;
  t_last_ = t_s;
  ++samples_;
}

void KfVirtualGyro::AddReference(double t_s, const Mat3& R_w_m, const Mat3& cov) {
  if (samples_ == 0 || !(t_s <= t_last_))
    throw std::invalid_argument("KfVirtualGyro::AddReference: the frame is in the future of the IMU stream");
  if (!R_w_m.allFinite() || !cov.allFinite())
    throw std::invalid_argument("KfVirtualGyro::AddReference: frame not finite");
  const double lag = t_last_ - t_s;  // the frame, carried to the last sample with the current rate
  const Mat3 R_ref = R_w_m * Exp(w_ * lag);
  const int D = static_cast<int>(P_.rows());
  if (!anchored_) {  // theta = v - lag (w - w^)
    anchored_ = true;
    R_ = R_ref;
    const Eigen::MatrixXd Pw = P_.middleRows(3, 3);  // 3 x D
    P_.topRows(3) = -lag * Pw;
    P_.leftCols(3) = P_.topRows(3).transpose();
    P_.block<3, 3>(0, 0) = cov + lag * lag * P_.block<3, 3>(3, 3);
    return;
  }
  // z = Log(R^^T R_ref) = theta - lag (w - w^) + v.
  const Vec3 z = Log(R_.transpose() * R_ref);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, D);
  H.block<3, 3>(0, 0) = Mat3::Identity();
  H.block<3, 3>(0, 3) = -lag * Mat3::Identity();
  const Eigen::MatrixXd PHt = P_ * H.transpose();
  const Mat3 S = H * PHt + cov;
  const Eigen::MatrixXd K = PHt * S.inverse();
  const Eigen::VectorXd dx = K * z;
  P_ -= K * S * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  R_ = R_ * Exp(Vec3(dx.head<3>()));
  w_ += dx.segment<3>(3);
  for (int j = 0; j < n_; ++j) b_[j] += dx.segment<3>(6 + 3 * j);
}

std::unique_ptr<StreamingEstimator> MakeKfVirtualGyroStream(const StreamContext& context) {
  const auto& ev = context.evidence;
  if (ev.densities.size() != ev.calibs.size())
    throw std::invalid_argument("needs the gyro noise densities of every IMU (stage A's)");
  return std::make_unique<KfVirtualGyro>(ev.calibs, ev.biases, ev.densities);
}

std::unique_ptr<StreamingEstimator> MakeOnlineBacStream(const StreamContext& context) {
  if (context.evidence.calibs.size() < 2) return nullptr;  // BAC needs two IMUs
  OnlineBacOptions o;
  o.bac_window = std::max(1, context.evidence.bac_window);
  o.bac = context.bac;
  o.hold = context.hold;
  o.tracking_gain = 0.0;
  return std::make_unique<OnlineBacStream>(context, o);
}

}  // namespace bacsim::fusion
