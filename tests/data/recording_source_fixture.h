// A simulated dataset for the recording-format tests (recording_source.h), written without the
// simulator: the synthetic track of synthetic_track.h through WriteDataset, so every file a
// `bacsim simulate` dataset has (bacsim_truth.yaml, truth.csv, attitude0, ground truth) is there.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "bacsim/data/dataset.h"
#include "synthetic_track.h"

namespace bacsim::data::testing {

// A fresh folder under the test temp dir, unique per process and name.
inline std::filesystem::path FreshFolder(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("bacsim_format_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

// Writes a 2 s, 342 Hz dataset of the synthetic track's IMUs with a 30 Hz camera into dir.
inline Track WriteSimulatedDataset(const std::filesystem::path& dir) {
  SyntheticTrackOptions o;
  o.duration_s = 2.0;
  o.time_offset_s = 0.004;
  o.seed = 5;
  const Track t = SyntheticTrack(o);
  DatasetRig rig;
  for (int i = 0; i < t.NumImus(); ++i) {
    DatasetImu imu;
    imu.name = t.imu_names[i];
    imu.R_m_i = t.calib_true[i].R_m_i;
    imu.C0 = t.calib_true[i].C;
    imu.gyroscope_noise_density = 1e-4;
    imu.gyroscope_random_walk = 1e-5;
    rig.imus.push_back(imu);
  }
  rig.camera.width_px = 640;
  rig.camera.height_px = 480;
  rig.camera.fovy_deg = 42.5;
  rig.camera.fx_px = rig.camera.fy_px = 240.0 / std::tan(0.5 * 42.5 * M_PI / 180.0);
  rig.camera.cx_px = 320;
  rig.camera.cy_px = 240;
  rig.camera.rate_hz = 30;
  rig.camera.time_offset_s = 0.004;
  DatasetWriteOptions w;
  w.seed = 7;
  WriteDataset(dir.string(), t, rig, w);
  return t;
}

}  // namespace bacsim::data::testing
