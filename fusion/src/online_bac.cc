#include "bacsim/fusion/online_bac.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Exp;
using core::Log;
using core::Mat3;
using core::Vec3;
namespace {

std::string Seconds(double t_s) {
  std::ostringstream os;
  os.precision(12);
  os << t_s << " s";
  return os.str();
}

// R <- R Exp(phi), eq. (9), without forming Exp: R Exp(phi) = R + a R W + b R W^2, W = Hat(phi),
// a = sin(th) / th, b = (1 - cos(th)) / th^2, and each row of R W is (row of R) x phi. For the
// small angles of one IMU step (th < 0.05) a and b come from their series to th^6, whose
// truncation (th^8 / 9!) is below 1e-16.
inline Mat3 Step(const Mat3& R, const Vec3& w, double dt_s) {
  const Vec3 phi = w * dt_s;
  const double th2 = phi.squaredNorm();
  double a, b;
  if (th2 < 0.05 * 0.05) {
    a = 1.0 - th2 / 6.0 * (1.0 - th2 / 20.0 * (1.0 - th2 / 42.0));
    b = 0.5 - th2 / 24.0 * (1.0 - th2 / 30.0 * (1.0 - th2 / 56.0));
  } else {
    const double th = std::sqrt(th2);
    const double h = std::sin(0.5 * th);
    a = std::sin(th) / th;
    b = 2.0 * h * h / th2;
  }
  Mat3 out;
  for (int r = 0; r < 3; ++r) {
    const Vec3 row = R.row(r).transpose();
    const Vec3 rw = row.cross(phi);  // row r of R W
    const Vec3 rww = rw.cross(phi);  // row r of R W^2
    out.row(r) = (row + a * rw + b * rww).transpose();
  }
  return out;
}

}  // namespace

OnlineBac::OnlineBac(std::vector<GyroCalibration> calibs, std::vector<Vec3> biases, OnlineBacOptions options)
    : calibs_(std::move(calibs)), biases_(std::move(biases)), options_(options) {
  const int n = NumImus();
  if (n < 2) throw std::invalid_argument("OnlineBac: BAC needs N >= 2 IMUs, got " + std::to_string(n));
  if (options_.bac_window < 1)
    throw std::invalid_argument("OnlineBac: window p = " + std::to_string(options_.bac_window) + " must be >= 1");
  if (!(options_.tracking_gain >= 0.0 && options_.tracking_gain <= 1.0))
    throw std::invalid_argument("OnlineBac: tracking_gain must be in [0, 1]");
  if (!(options_.max_reference_delay_s >= 0.0))
    throw std::invalid_argument("OnlineBac: max_reference_delay_s must be >= 0");
  fusion_ = MakeAve(calibs_, biases_);  // validates calibrations and biases
  for (int i = 0; i < n; ++i) {
    single_M_.push_back(calibs_[i].R_m_i * calibs_[i].C);
    single_c_.push_back(-calibs_[i].R_m_i * biases_[i]);
  }
  R_track_.assign(n, Mat3::Identity());
  ring_.assign(static_cast<size_t>(options_.bac_window) * 3 * n, 0.0);
  sum_ = Eigen::MatrixXd::Zero(n, 3);
  mse_ = Eigen::MatrixXd::Zero(n, 3);
  scratch_.resize(3 * n);
}

Eigen::Map<const Eigen::VectorXd> OnlineBac::BufW(int j) const {
  const int rows = 3 * NumImus();
  return Eigen::Map<const Eigen::VectorXd>(w_buf_.data() + static_cast<size_t>(head_ + j) * rows, rows);
}

const Eigen::VectorXd& OnlineBac::StackAt(int j, double t_a, double t_b) const {
  if (options_.hold == RateHold::kZeroOrder || j + 1 >= BufferSize()) {
    scratch_ = BufW(j);
  } else {
    // Midpoint of the linear segment over [t_a, t_b], as IntegrateToTimes does.
    const double u = (0.5 * (t_a + t_b) - BufT(j)) / (BufT(j + 1) - BufT(j));
    scratch_ = (1.0 - u) * BufW(j) + u * BufW(j + 1);
  }
  return scratch_;
}

int OnlineBac::BufferIndexAtOrBefore(double t_s) const {
  const auto begin = t_buf_.begin() + head_;
  return std::max(0, static_cast<int>(std::upper_bound(begin, t_buf_.end(), t_s) - begin) - 1);
}

double OnlineBac::MidpointShare(int j, double t_a, double t_b) const {
  if (options_.hold == RateHold::kZeroOrder || j + 1 >= BufferSize()) return 0.0;
  return (0.5 * (t_a + t_b) - BufT(j)) / (BufT(j + 1) - BufT(j));  // as IntegrateToTimes
}

void OnlineBac::AdvanceTrackers(double t_s) {
  const int n = NumImus();
  const int size = BufferSize();
  int j = BufferIndexAtOrBefore(t_track_);
  double t = t_track_;
  auto step = [&](double t_b) {
    // Each IMU's Master-frame rate R_m_i (C_i w~_i - b_i), linear between samples.
    const double u = MidpointShare(j, t, t_b);
    const double* m0 = m_buf_.data() + static_cast<size_t>(head_ + j) * 3 * n;
    const double* m1 = u > 0.0 ? m0 + 3 * n : m0;
    const double dt = t_b - t;
    for (int i = 0; i < n; ++i) {
      const Vec3 w((1.0 - u) * m0[3 * i] + u * m1[3 * i], (1.0 - u) * m0[3 * i + 1] + u * m1[3 * i + 1],
                   (1.0 - u) * m0[3 * i + 2] + u * m1[3 * i + 2]);
      R_track_[i] = Step(R_track_[i], w, dt);
    }
  };
  while (j + 1 < size && BufT(j + 1) <= t_s) {
    step(BufT(j + 1));
    t = BufT(++j);
  }
  if (t_s > t) {
    step(t_s);
    t = t_s;
  }
  t_track_ = t;
}

void OnlineBac::AdvanceFused(double t_s) const {
  const int size = BufferSize();
  int j = BufferIndexAtOrBefore(t_fused_);
  double t = t_fused_;
  Mat3 R = R_fused_;
  while (j + 1 < size && BufT(j + 1) <= t_s) {
    const double t_b = BufT(j + 1);
    R = Step(R, fusion_.Apply(StackAt(j, t, t_b)), t_b - t);
    t = BufT(++j);
  }
  R_fused_ = R;
  t_fused_ = t;
}

void OnlineBac::ReanchorFused(double t_s, const Mat3& R_w_m) {
  R_fused_ = R_w_m;  // integrated lazily, by Orientation() or before samples are dropped
  t_fused_ = t_s;
}

void OnlineBac::Trim() {
  const double t_keep = BufT(BufferSize() - 1) - options_.max_reference_delay_s;
  // Keep the sample at or before t_keep: a frame at t_keep still has its enclosing interval.
  while (BufferSize() >= 2 && BufT(1) <= t_keep) {
    if (anchored_ && t_track_ < BufT(1)) AdvanceTrackers(BufT(1));
    if (anchored_ && t_fused_ < BufT(1)) AdvanceFused(BufT(1));
    ++head_;
  }
  if (head_ > 16384 && 2 * static_cast<size_t>(head_) > t_buf_.size()) {
    const size_t rows = 3 * static_cast<size_t>(NumImus());
    t_buf_.erase(t_buf_.begin(), t_buf_.begin() + head_);
    w_buf_.erase(w_buf_.begin(), w_buf_.begin() + head_ * rows);
    m_buf_.erase(m_buf_.begin(), m_buf_.begin() + head_ * rows);
    head_ = 0;
  }
}

void OnlineBac::AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) {
  const int rows = 3 * NumImus();
  if (w_stack.size() != rows) {
    std::ostringstream os;
    os << "OnlineBac::AddImu: " << w_stack.size() << " rates for " << NumImus() << " IMUs (need " << rows << ")";
    throw std::invalid_argument(os.str());
  }
  if (!std::isfinite(t_s) || !w_stack.allFinite())
    throw std::invalid_argument("OnlineBac::AddImu: sample at " + Seconds(t_s) + " is not finite");
  if (BufferSize() > 0 && !(t_s > BufT(BufferSize() - 1)))
    throw std::invalid_argument("OnlineBac::AddImu: IMU sample at " + Seconds(t_s) +
                                " is not after the previous one at " + Seconds(BufT(BufferSize() - 1)));
  t_buf_.push_back(t_s);
  const size_t at = w_buf_.size();
  w_buf_.resize(at + rows);
  m_buf_.resize(at + rows);
  for (int i = 0; i < NumImus(); ++i) {
    Eigen::Map<Vec3>(w_buf_.data() + at + 3 * i) = w_stack.segment<3>(3 * i);
    Eigen::Map<Vec3>(m_buf_.data() + at + 3 * i) = single_M_[i] * w_stack.segment<3>(3 * i) + single_c_[i];
  }
  Trim();
}

void OnlineBac::AddReference(double t_s, const Mat3& R_w_m_ref) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument("OnlineBac::AddReference: reference frame at " + Seconds(t_s) + " " + what);
  };
  if (!std::isfinite(t_s) || !R_w_m_ref.allFinite()) fail("is not finite");
  if (frames_ > 0 && !(t_s > t_last_ref_))
    fail("is out of order: not after the previous frame at " + Seconds(t_last_ref_));
  if (BufferSize() == 0) fail("is in the future of the IMU stream (no IMU sample yet)");
  const double t_imu = BufT(BufferSize() - 1);
  if (t_s > t_imu)
    fail("is in the future of the IMU stream (last IMU sample at " + Seconds(t_imu) +
         "); give the IMU samples up to it first");
  const double t_oldest = anchored_ ? std::max(t_track_, BufT(0)) : BufT(0);
  if (t_s < t_oldest)
    fail("arrives too late: the IMU samples kept start at " + Seconds(t_oldest) +
         " (max_reference_delay_s = " + Seconds(options_.max_reference_delay_s) + ")");

  const int n = NumImus();
  if (!anchored_) {
    R_track_.assign(n, R_w_m_ref);
    t_track_ = t_s;
    anchored_ = true;
  } else {
    AdvanceTrackers(t_s);
    const int p = options_.bac_window;
    double* slot = ring_.data() + static_cast<size_t>(next_) * 3 * n;
    for (int i = 0; i < n; ++i) {
      const Vec3 e = AxisError(R_w_m_ref, R_track_[i], calibs_[i].R_m_i);  // eq. (16)
      for (int a = 0; a < 3; ++a) {
        double& v = slot[3 * i + a];
        if (count_ == p) sum_(i, a) -= v;
        v = e(a) * e(a);
        sum_(i, a) += v;
      }
      if (options_.tracking_gain == 1.0) {
        R_track_[i] = R_w_m_ref;
      } else if (options_.tracking_gain > 0.0) {
        R_track_[i] = R_track_[i] * Exp(options_.tracking_gain * Log(R_track_[i].transpose() * R_w_m_ref));
      }
    }
    next_ = (next_ + 1) % p;
    count_ = std::min(count_ + 1, p);
    if (++since_exact_ >= p) {  // the running sums afresh, so rounding does not accumulate
      since_exact_ = 0;
      sum_.setZero();
      for (int s = 0; s < count_; ++s)
        for (int i = 0; i < n; ++i)
          for (int a = 0; a < 3; ++a) sum_(i, a) += ring_[(static_cast<size_t>(s) * n + i) * 3 + a];
    }
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) mse_(i, a) = std::max(0.0, sum_(i, a) / count_);
    // eqs. (18)-(19): the per-axis argmin; when it is the previous well-conditioned choice,
    // ChooseBestAxes and MakeBac would give the same composition again.
    std::array<int, 3> argmin{};
    for (int a = 0; a < 3; ++a) mse_.col(a).minCoeff(&argmin[a]);
    if (has_choice_ && !choice_.fallback && argmin == choice_.imu_of_axis) {
      choice_.mse = mse_;
    } else {
      choice_ = ChooseBestAxes(mse_, calibs_, options_.bac);
      fusion_ = MakeBac(choice_, calibs_, biases_);  // eq. (24)
    }
    has_choice_ = true;
  }
  ReanchorFused(t_s, R_w_m_ref);
  t_last_ref_ = t_s;
  ++frames_;
}

const BacChoice& OnlineBac::Choice() const {
  if (!has_choice_)
    throw std::logic_error("OnlineBac::Choice: no choice yet (" + std::to_string(frames_) +
                           " reference frames; the first error comes with the second frame)");
  return choice_;
}

Eigen::MatrixXd OnlineBac::WindowMse() const { return mse_; }

Vec3 OnlineBac::Rate() const {
  if (BufferSize() == 0) throw std::logic_error("OnlineBac::Rate: no IMU sample yet");
  return fusion_.Apply(BufW(BufferSize() - 1));
}

Vec3 OnlineBac::RateAt(double t_s) const {
  const int last = BufferSize() - 1;
  if (last < 0) throw std::logic_error("OnlineBac::RateAt: no IMU sample yet");
  if (t_s == BufT(last) || last == 0) {
    if (t_s != BufT(last))
      throw std::invalid_argument("OnlineBac::RateAt: " + Seconds(t_s) + " is not the only sample's time");
    return fusion_.Apply(BufW(last));
  }
  if (!(t_s >= BufT(last - 1) && t_s <= BufT(last)))
    throw std::invalid_argument("OnlineBac::RateAt: " + Seconds(t_s) + " is outside the last interval [" +
                                Seconds(BufT(last - 1)) + ", " + Seconds(BufT(last)) + "]");
  if (options_.hold == RateHold::kZeroOrder) return fusion_.Apply(BufW(last - 1));
  const double u = (t_s - BufT(last - 1)) / (BufT(last) - BufT(last - 1));
  return fusion_.Apply((1.0 - u) * BufW(last - 1) + u * BufW(last));
}

Mat3 OnlineBac::Orientation() const {
  if (!anchored_) throw std::logic_error("OnlineBac::Orientation: no reference frame yet");
  AdvanceFused(BufT(BufferSize() - 1));
  return R_fused_;
}

double OnlineBac::LastImuTime() const {
  if (BufferSize() == 0) throw std::logic_error("OnlineBac::LastImuTime: no IMU sample yet");
  return BufT(BufferSize() - 1);
}

}  // namespace bacsim::fusion
