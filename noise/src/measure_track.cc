#include "bacsim/noise/measure_track.h"

#include <stdexcept>

#include "bacsim/noise/accel_simulator.h"
#include "bacsim/noise/gyro_simulator.h"
#include "bacsim/noise/seed.h"

namespace bacsim::noise {

namespace {

// Sizes the gyro fields of *out for n IMUs over the samples of w_true.
void SizeGyroStreams(const fusion::MultiImuSeries& w_true, ImuMeasurements* out) {
  const int n = w_true.NumImus(), K = w_true.NumSamples();
  out->w_meas.t_s = w_true.t_s;
  out->w_meas.w.resize(3 * n, K);
  out->gyro_bias.resize(3 * n, K);
  out->gyro_C.assign(n, std::vector<Mat3>(K));
}

// IMU i's gyroscope over its samples in time order, from its own streams; f (3N x K) drives the
// g-sensitivity, none = zero specific force.
void MeasureGyro(const ImuErrorParams& p, double rate_hz, std::uint64_t base_seed, std::uint64_t track, int i,
                 const fusion::MultiImuSeries& w_true, const Eigen::MatrixXd* f, ImuMeasurements* out) {
  GyroSimulator gyro(p, rate_hz, SeedStream{base_seed, track, static_cast<std::uint64_t>(i)});
  for (int k = 0; k < w_true.NumSamples(); ++k) {
    const Vec3 f_k = f ? Vec3(f->block<3, 1>(3 * i, k)) : Vec3::Zero();
    out->w_meas.w.block<3, 1>(3 * i, k) = gyro.Measure(w_true.t_s[k], w_true.Rate(i, k), f_k);
    out->gyro_bias.block<3, 1>(3 * i, k) = gyro.Truth().b;
    out->gyro_C[i][k] = gyro.Truth().C;
  }
}

// IMU i's accelerometer from the true specific force, on its own streams.
void MeasureAccel(const AccelErrorParams& p, double rate_hz, std::uint64_t base_seed, std::uint64_t track, int i,
                  const std::string& who, const std::vector<double>& t_s, const Eigen::MatrixXd& f,
                  ImuMeasurements* out) {
  AccelSimulator acc(p, rate_hz, SeedStream{base_seed, track, static_cast<std::uint64_t>(i)}, who);
  for (int k = 0; k < static_cast<int>(t_s.size()); ++k) {
    out->a_meas.block<3, 1>(3 * i, k) = acc.Measure(t_s[k], f.block<3, 1>(3 * i, k));
    out->a_bias.block<3, 1>(3 * i, k) = acc.Bias();
  }
}

// Throws unless there is one parameter set per IMU of w_true and, when given, f is 3N x K.
void CheckSizes(const std::string& who, size_t params, const fusion::MultiImuSeries& w_true, const Eigen::MatrixXd* f) {
  fusion::ValidateSeries(w_true, who);
  const int n = w_true.NumImus(), K = w_true.NumSamples();
  if (static_cast<int>(params) != n)
    throw std::invalid_argument(who + ": " + std::to_string(params) + " IMU parameter sets for " + std::to_string(n) +
                                " IMUs");
  if (f && (f->rows() != 3 * n || f->cols() != K))
    throw std::invalid_argument(who + ": specific forces must be 3N x K (" + std::to_string(3 * n) + " x " +
                                std::to_string(K) + "), got " + std::to_string(f->rows()) + " x " +
                                std::to_string(f->cols()));
}

}  // namespace

ImuMeasurements MeasureTrack(const std::vector<ImuErrorParams>& imus, double rate_hz, std::uint64_t base_seed,
                             std::uint64_t track, const fusion::MultiImuSeries& w_true, const Eigen::MatrixXd& f_true,
                             const std::vector<std::string>& names) {
  CheckSizes("MeasureTrack", imus.size(), w_true, &f_true);
  const int n = w_true.NumImus(), K = w_true.NumSamples();
  if (!names.empty() && static_cast<int>(names.size()) != n)
    throw std::invalid_argument("MeasureTrack: " + std::to_string(names.size()) + " IMU names for " +
                                std::to_string(n) + " IMUs");
  ImuMeasurements out;
  SizeGyroStreams(w_true, &out);
  out.a_meas.resize(3 * n, K);
  out.a_bias.resize(3 * n, K);
  for (int i = 0; i < n; ++i) {
    const std::string who = names.empty() ? "imu" + std::to_string(i) : names[i];
    Validate(imus[i], who);  // both sensors' terms, named by the IMU
    MeasureGyro(imus[i], rate_hz, base_seed, track, i, w_true, &f_true, &out);
    MeasureAccel(imus[i].accel, rate_hz, base_seed, track, i, who, w_true.t_s, f_true, &out);
  }
  return out;
}

fusion::MultiImuSeries SimulateGyros(const std::vector<ImuErrorParams>& params, double rate_hz, std::uint64_t base_seed,
                                     std::uint64_t track, const fusion::MultiImuSeries& w_true,
                                     const Eigen::MatrixXd* f_i, std::vector<GyroTruthSeries>* truth) {
  CheckSizes("SimulateGyros", params.size(), w_true, f_i);
  const int n = w_true.NumImus(), K = w_true.NumSamples();
  ImuMeasurements m;
  SizeGyroStreams(w_true, &m);
  for (int i = 0; i < n; ++i) MeasureGyro(params[i], rate_hz, base_seed, track, i, w_true, f_i, &m);
  if (truth) {
    truth->assign(n, GyroTruthSeries{});
    for (int i = 0; i < n; ++i) {
      (*truth)[i].b.resize(K);
      for (int k = 0; k < K; ++k) (*truth)[i].b[k] = m.gyro_bias.block<3, 1>(3 * i, k);
      (*truth)[i].C = std::move(m.gyro_C[i]);
    }
  }
  return std::move(m.w_meas);
}

}  // namespace bacsim::noise
