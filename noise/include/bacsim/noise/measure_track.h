// The noise stage: one call turns the true motion of a track's IMUs (rates and specific forces)
// into what their sensors output, gyroscope and accelerometer, with the error states behind each
// sample. Its parts are GyroSimulator (gyro_simulator.h) and AccelSimulator (accel_simulator.h),
// one of each per IMU, IMU i on its own seed streams SeedStream{base_seed, track, i}: the gyro's
// terms kWhite..kScaleRegime, the accelerometer's kAccelWhite..kAccelTurnOn (seed.h), so the two
// sensors never share a draw and adding one never changes the other. The runner's track simulator
// (sim::ApplyImuErrors after the truth) and therefore `bacsim run` and `bacsim simulate` call it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "bacsim/fusion/integration.h"
#include "bacsim/noise/imu_error_params.h"

namespace bacsim::noise {

// The measured streams of N IMUs over K samples; rows 3i..3i+2 are IMU i in its own frame.
struct ImuMeasurements {
  fusion::MultiImuSeries w_meas;          // [rad/s] gyroscope output, times of the true rates
  Eigen::MatrixXd gyro_bias;              // [rad/s] 3N x K total additive bias b of eq. (3)
  std::vector<std::vector<Mat3>> gyro_C;  // [IMU][sample] effective C(t) of eq. (3)
  Eigen::MatrixXd a_meas;                 // [m/s^2] 3N x K accelerometer output
  Eigen::MatrixXd a_bias;                 // [m/s^2] 3N x K total accelerometer bias b_a
};

// Measures a track: w_true (3N x K true rates, strictly increasing times) and f_true (3N x K true
// specific forces, which also drive the gyro's g-sensitivity) through the error models imus[i] at
// rate_hz. A bad parameter is a ParamError naming IMU i by names[i] (optional, else "imu<i>") and
// the key. Throws std::invalid_argument on sizes that disagree.
ImuMeasurements MeasureTrack(const std::vector<ImuErrorParams>& imus, double rate_hz, std::uint64_t base_seed,
                             std::uint64_t track, const fusion::MultiImuSeries& w_true, const Eigen::MatrixXd& f_true,
                             const std::vector<std::string>& names = {});

}  // namespace bacsim::noise
