#include "bacsim/fusion/streaming.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Mat3;
using core::Vec3;

Eigen::VectorXd StackAtTime(double t_s, double t_a, const Eigen::VectorXd& w_a, double t_b, const Eigen::VectorXd& w_b,
                            RateHold hold) {
  if (t_s >= t_b) return w_b;
  if (hold == RateHold::kZeroOrder || !(t_b > t_a)) return w_a;
  const double u = (t_s - t_a) / (t_b - t_a);
  return (1.0 - u) * w_a + u * w_b;
}

PerSampleStream::PerSampleStream(int num_imus, RateHold hold, std::function<Vec3(const Eigen::VectorXd&)> g)
    : rows_(3 * num_imus), hold_(hold), g_(std::move(g)) {
  if (num_imus < 1) throw std::invalid_argument("PerSampleStream: no IMU");
  if (!g_) throw std::invalid_argument("PerSampleStream: no rate function");
}

void PerSampleStream::AddImu(double t_s, const Eigen::Ref<const Eigen::VectorXd>& w_stack) {
  if (w_stack.size() != rows_)
    throw std::invalid_argument("PerSampleStream::AddImu: " + std::to_string(w_stack.size()) + " rates, need " +
                                std::to_string(rows_));
  if (samples_ > 0 && !(t_s > t_last_)) throw std::invalid_argument("PerSampleStream::AddImu: samples out of order");
  t_prev_ = t_last_;
  w_prev_ = w_last_;
  t_last_ = t_s;
  w_last_ = w_stack;
  ++samples_;
}

Vec3 PerSampleStream::Rate(double t_s) const {
  if (samples_ == 0) throw std::logic_error("PerSampleStream::Rate: no IMU sample yet");
  if (samples_ == 1) return g_(w_last_);
  return g_(StackAtTime(t_s, t_prev_, w_prev_, t_last_, w_last_, hold_));
}

MultiImuSeries StreamOpenLoopRates(const RegisteredStreamingEstimator& estimator, const StreamContext& context,
                                   const MultiImuSeries& imu, int k_first, int k_last,
                                   const std::vector<double>& t_ref_s, const std::vector<Mat3>& R_ref,
                                   const std::vector<Mat3>& cov_ref) {
  const std::string who = "estimator '" + estimator.name + "': ";
  if (t_ref_s.size() != R_ref.size() || cov_ref.size() != R_ref.size())
    throw std::invalid_argument(who + "reference times, orientations and covariances differ in number");
  if (k_first < 0 || k_last >= imu.NumSamples() || k_first > k_last || imu.t_s[k_first] > context.t_open_s ||
      imu.t_s[k_last] < context.t_open_s)
    throw std::invalid_argument(who + "the streamed samples do not enclose the open loop's start");
  std::vector<double> t;
  std::vector<Vec3> w;
  try {
    const std::unique_ptr<StreamingEstimator> e = estimator.make(context);
    if (!e) return MultiImuSeries{};  // does not apply to this rig
    size_t j = 0;
    for (int k = k_first; k <= k_last; ++k) {
      const double t_k = imu.t_s[k];
      e->AddImu(t_k, imu.w.col(k));
      for (; j < t_ref_s.size() && t_ref_s[j] <= t_k; ++j) {
        if (t_ref_s[j] > context.t_open_s) throw std::invalid_argument("a reference lies in the open loop");
        e->AddReference(t_ref_s[j], R_ref[j], cov_ref[j]);
      }
      if (t_k < context.t_open_s) continue;
      if (t.empty()) {  // every frame is in: the rate the open loop starts with
        t.push_back(context.t_open_s);
        w.push_back(e->Rate(context.t_open_s));
        if (!(t_k > context.t_open_s)) continue;
      }
      t.push_back(t_k);
      w.push_back(e->Rate(t_k));
    }
  } catch (const std::exception& x) {
    throw std::runtime_error(who + x.what());
  } catch (...) {
    throw std::runtime_error(who + "threw a non-standard exception");
  }
  MultiImuSeries out;
  out.t_s = t;
  out.w.resize(3, static_cast<Eigen::Index>(w.size()));
  for (size_t q = 0; q < w.size(); ++q) {
    if (!w[q].allFinite()) {
      std::ostringstream os;
      os.precision(12);
      os << who << "its rate is not finite at t = " << t[q] << " s";
      throw std::runtime_error(os.str());
    }
    out.w.col(static_cast<Eigen::Index>(q)) = w[q];
  }
  return out;
}

}  // namespace bacsim::fusion
