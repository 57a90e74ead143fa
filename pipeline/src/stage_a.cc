#include "bacsim/pipeline/stage_a.h"

#include <cmath>

#include "bacsim/core/number_text.h"

namespace bacsim::pipeline {

namespace {
double WhiteNoiseOf(const DensityEvidence& e, const DensityOverride& chosen, std::string* source) {
  if (chosen.noise > 0.0) {
    *source = "option";
    return chosen.noise;
  }
  if (e.stated_noise > 0.0) {
    *source = "sensor.yaml";
    return e.stated_noise;
  }
  if (e.allan) {
    *source = "allan";
    return std::sqrt(e.allan->squaredNorm() / 3.0);  // one density per IMU: the RMS over the axes
  }
  *source = "default";
  return -1.0;
}
}  // namespace

std::vector<fusion::ImuNoiseDensities> ChooseDensities(const std::vector<DensityEvidence>& imus,
                                                       const DensityOverride& chosen, std::vector<std::string>* source,
                                                       std::vector<std::string>* warnings) {
  std::vector<fusion::ImuNoiseDensities> d(imus.size());
  source->assign(imus.size(), "");
  for (size_t i = 0; i < imus.size(); ++i) {
    const DensityEvidence& e = imus[i];
    const double white = WhiteNoiseOf(e, chosen, &(*source)[i]);
    if (white > 0.0)
      d[i].noise_density = white;
    else
      warnings->push_back(e.name + ": no gyroscope_noise_density (option, sensor.yaml, or a still segment of >= " +
                          core::ReadableNumber(chosen.static_min_s, 6) + " s for an Allan estimate); using the default " +
                          core::ReadableNumber(d[i].noise_density, 6) + " rad/s/sqrt(Hz)");
    if (chosen.random_walk > 0.0)
      d[i].bias_random_walk = chosen.random_walk;
    else if (e.stated_random_walk > 0.0)
      d[i].bias_random_walk = e.stated_random_walk;
    else
      warnings->push_back(e.name + ": no gyroscope_random_walk (option or sensor.yaml); using the default " +
                          core::ReadableNumber(d[i].bias_random_walk, 6) + " rad/s^2/sqrt(Hz)");
  }
  return d;
}

StageAOutcome RunStageA(const fusion::MultiImuSeries& imu, const std::vector<fusion::OrientationReference>& refs,
                        const std::vector<fusion::ImuNoiseDensities>& densities, const StageARun& run) {
  StageAOutcome out;
  out.result = fusion::CalibrateStageA(imu, refs, densities, run.solve);
  fusion::ScaleStageACovariance(&out.result);
  out.check = fusion::CheckStageA(out.result, run.targets);
  return out;
}

}  // namespace bacsim::pipeline
