// What an evaluation writes besides the result files: summary.json's metadata and the
// calibration it used (evaluate.h).
#include <cmath>
#include <filesystem>

#include "bacsim/data/calibration_io.h"
#include "bacsim/core/text_io.h"
#include "bacsim/pipeline/evaluate.h"
#include "evaluate_internal.h"

namespace bacsim::pipeline::detail {

using results::StageBFit;
using results::StageBFitOf;

namespace fs = std::filesystem;

namespace {

using Metadata = std::map<std::string, std::string>;

void ClockMetadata(const data::Recording& rec, const EvaluateResult& res, Metadata* md) {
  const SyncedRecording& s = res.synced;
  for (const StreamClock& c : s.clocks) {
    const std::string key = "time_offset_" + c.stream;
    if (c.how == "left out") {
      (*md)[key] = "left out";
      continue;
    }
    const std::string sense = c.stream == "reference" ? "t_ref" : c.stream == "ground_truth" ? "t_gt" : "t_" + c.stream;
    (*md)[key] = c.how == "time base" ? c.Describe() : c.Describe() + "; " + sense + " = t_imu0 + offset";
  }
  for (const auto& imu : rec.imus) (*md)["samples_" + imu.name] = data::Describe(imu.counts);
  (*md)["samples_reference"] = data::Describe(rec.reference.counts);
  if (s.has_truth && !s.truth_is_reference) (*md)["samples_ground_truth"] = data::Describe(rec.ground_truth.counts);
  std::string left;
  for (const LeftOutImu& l : s.left_out)
    left += (left.empty() ? "" : "; ") + l.name + " (peak " + Num(l.peak_correlation) + "): " + l.reason;
  if (!left.empty()) (*md)["left_out_imus"] = left;
  (*md)["evaluated_imus"] = res.description.evaluated_imus;
}

void NoiseMetadata(const data::Recording& rec, const EvaluateResult& res, Metadata* md) {
  const EvaluateDescription& d = res.description;
  if (!d.still_segment.empty()) (*md)["still_segment"] = d.still_segment;
  for (size_t i = 0; i < rec.imus.size() && i < d.gyro_noise.size(); ++i)
    (*md)["gyro_noise_" + rec.imus[i].name] = d.gyro_noise[i];
  const auto& names = res.synced.track.imu_names;
  for (size_t q = 0; q < d.stage_a_fit.size() && q < names.size(); ++q) (*md)["stage_a_" + names[q]] = d.stage_a_fit[q];
}

std::vector<std::string> GyroNoiseText(const data::Recording& rec, const EvaluateResult& res) {
  std::vector<std::string> out;
  for (size_t i = 0; i < rec.imus.size(); ++i) {
    std::string v = Num(res.densities[i].noise_density) + " rad/s/sqrt(Hz) (" + res.density_source[i] + ")";
    if (res.static_noise.found && i < res.static_noise.density.size()) {
      const Eigen::Vector3d& a = res.static_noise.density[i];
      v += "; Allan over the still segment x " + Num(a(0)) + ", y " + Num(a(1)) + ", z " + Num(a(2));
    }
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> StageAFitText(const EvaluateResult& res) {
  std::vector<std::string> out;
  const size_t n = std::min(res.stage_a.imus.size(), res.synced.track.imu_names.size());
  for (size_t q = 0; q < n; ++q) {
    const auto& m = res.stage_a.imus[q];
    out.push_back("chi2/dof " + Num(m.chi2_per_dof) + ", sigma R_m_i [deg] " +
                  Num(m.sigma_R_m_i_rad(0) * 180.0 / M_PI) + " " + Num(m.sigma_R_m_i_rad(1) * 180.0 / M_PI) + " " +
                  Num(m.sigma_R_m_i_rad(2) * 180.0 / M_PI));
  }
  return out;
}

}  // namespace

EvaluateDescription DescribeEvaluation(const data::Recording& rec, const EvaluateResult& res,
                                       const std::string& stage_a_source, const EvaluateOptions& opt) {
  EvaluateDescription d;
  const SyncedRecording& s = res.synced;
  d.imus = std::to_string(s.track.NumImus());
  d.score_against = !s.has_truth ? "reference (" + rec.reference.source + ")"
                    : s.truth_is_reference
                        ? "ground truth (state_groundtruth_estimate0, also the reference: one clock offset)"
                        : "ground truth (state_groundtruth_estimate0, its own clock offset)";
  d.stage_a = stage_a_source;
  const double length = opt.aided_s + opt.open_loop_s;
  d.windows = std::to_string(res.windows.size()) + " of " + Num(opt.aided_s) + " s aided + " + Num(opt.open_loop_s) +
              " s open loop, stride " + Num(opt.stride_s > 0.0 ? opt.stride_s : length) + " s";
  for (const auto& name : s.track.imu_names) d.evaluated_imus += (d.evaluated_imus.empty() ? "" : " ") + name;
  if (res.static_noise.found)
    d.still_segment = "[" + Num(res.static_noise.t0_s) + ", " + Num(res.static_noise.t1_s) + "] s (imu0 clock)";
  d.gyro_noise = GyroNoiseText(rec, res);
  if (opt.calib_file.empty()) d.stage_a_fit = StageAFitText(res);
  if (s.track.NumImus() == 1) d.bac = "not applicable (single IMU)";
  return d;
}

Metadata EvaluateMetadata(const data::Recording& rec, const EvaluateResult& res, const EvaluateOptions& opt) {
  Metadata md;
  const EvaluateDescription& d = res.description;
  const int n = res.synced.track.NumImus();
  md["scenario"] = "recording " + rec.dir;
  md["version"] = BACSIM_VERSION;
  md["imus"] = d.imus;
  md["score_against"] = d.score_against;
  md["reference_source"] = rec.reference.source;
  md["stage_a"] = d.stage_a;
  md["reference_weighting"] = fusion::ToString(opt.reference_weighting);
  if (const StageBFit fit = StageBFitOf(res.windows, md["reference_weighting"]); fit.tracks > 0)
    md["stage_b_chi2_dof"] = fit.Text() + (fit.note.empty() ? "" : "; " + fit.note);
  md["windows"] = d.windows;
  md["seed"] = std::to_string(opt.seed);
  if (!d.bac.empty()) md["bac"] = d.bac;
  ClockMetadata(rec, res, &md);
  NoiseMetadata(rec, res, &md);
  md["self_check"] = res.suspect.empty() ? "passed (" + std::to_string(res.checks.size()) + " windows)"
                                         : std::to_string(res.suspect.size()) + " finding(s): scores suspect";
  for (size_t k = 0; k < res.suspect.size(); ++k) md["suspect_" + std::to_string(k + 1)] = res.suspect[k];
  for (size_t k = 0; k < res.warnings.size(); ++k) md["warning_" + std::to_string(k + 1)] = res.warnings[k];
  md["calibration_written"] =
      "calib.yaml, calib-bias.csv, calib-imu.yaml (" + std::to_string(n) + " IMUs: " + d.evaluated_imus + ")";
  return md;
}

}  // namespace bacsim::pipeline::detail

namespace bacsim::pipeline {
namespace {

// Kalibr's IMU entry from stage A's result for one IMU: the gyro's densities, C, the last bias
// and R_m_i; the sensor's own fields (topic, rate, accelerometer, position, clock) are the
// caller's.
data::KalibrImu KalibrImuOf(const fusion::StageAImu& m) {
  data::KalibrImu k;
  k.gyroscope_noise_density = m.noise.noise_density;
  k.gyroscope_random_walk = m.noise.bias_random_walk;
  k.C = m.calib.C;
  k.b = m.bias.b.empty() ? core::Vec3::Zero() : m.bias.b.back();
  k.R_m_i = m.calib.R_m_i;
  return k;
}

}  // namespace

void WriteDatasetKalibrView(const data::Dataset& data, const fusion::StageAResult& r, const std::string& stem) {
  std::vector<data::KalibrImu> kimus;
  for (size_t i = 0; i < r.imus.size(); ++i) {
    data::KalibrImu k = KalibrImuOf(r.imus[i]);
    k.rostopic = "/imu" + std::to_string(i);
    k.update_rate_hz = data.imu_sensors[i].update_rate_hz;  // the stamps' rate
    k.accelerometer_noise_density = data.imu_sensors[i].accelerometer_noise_density;
    k.accelerometer_random_walk = data.imu_sensors[i].accelerometer_random_walk;
    k.p_m_i = data.imu_sensors[i].p_b_s;
    kimus.push_back(k);
  }
  data::KalibrCamera kc;
  kc.width_px = data.camera.width_px;
  kc.height_px = data.camera.height_px;
  kc.intrinsics = {data.camera.fx_px, data.camera.fy_px, data.camera.cx_px, data.camera.cy_px};
  kc.time_offset_s = data.camera.time_offset_s;
  data::WriteKalibrFiles(kimus, kc, stem + "-imu.yaml", stem + "-camchain-imucam.yaml");
}

void WriteRecordingCalibration(const data::Recording& rec, const SyncedRecording& s,
                               const fusion::StageAResult& stage_a, const std::string& calib_path) {
  data::WriteCalibrationYaml(stage_a, calib_path);
  std::vector<data::KalibrImu> kimus;
  for (size_t q = 0; q < stage_a.imus.size() && q < s.imu_index.size(); ++q) {
    const data::RecordedImu& imu = rec.imus[static_cast<size_t>(s.imu_index[q])];
    data::KalibrImu k = KalibrImuOf(stage_a.imus[q]);
    k.rostopic = "/" + imu.name;
    k.update_rate_hz = data::UpdateRateHz(imu);  // the stamps' rate, not a sensor.yaml that disagrees
    k.accelerometer_noise_density = imu.accelerometer_noise_density;
    k.accelerometer_random_walk = imu.accelerometer_random_walk;
    k.p_m_i = imu.T_BS.topRightCorner<3, 1>();
    k.time_offset_s = s.imu_offsets[static_cast<size_t>(s.imu_index[q])].offset_s;
    kimus.push_back(k);
  }
  const std::filesystem::path p(calib_path);
  if (!kimus.empty()) data::WriteKalibrImuFiles(kimus, (p.parent_path() / (p.stem().string() + "-imu.yaml")).string());
}

}  // namespace bacsim::pipeline

namespace bacsim::pipeline::detail {

void WriteUsedCalibration(const data::Recording& rec, const EvaluateResult& res, const std::string& out_dir) {
  WriteRecordingCalibration(rec, res.synced, res.stage_a, (fs::path(out_dir) / "calib.yaml").string());
}

}  // namespace bacsim::pipeline::detail
