// A recording in the folder layout Kalibr's bag creator (kalibr_bagcreater --folder) reads, so
// that Kalibr's own tools can calibrate bacsim's (or any EuRoC-layout) data:
//
// OUT/imu0.csv, imu1.csv, ...   header "timestamp,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z",
//                               one row per kept IMU sample: absolute ns, rad/s, m/s^2 (the bag
//                               creator takes every imu*.csv file as an IMU stream, topic /imuK)
// OUT/cam0/<timestamp ns>.png   the frames of DIR/mav0/cam0/data/ (topic /cam0/image_raw)
// OUT/imu0.yaml, imu1.yaml, ... the input file Kalibr's --imu takes for each IMU (calibration_io.h)
//
// The IMUs are read through the recording formats (recording_source.h; a EuRoC folder by
// ReadRecording, recording.h, the one reader of the layout, with its checks).
#pragma once

#include <string>
#include <vector>

#include "bacsim/data/recording_source.h"

namespace bacsim::data {

struct KalibrExportSummary {
  std::vector<std::string> imu_files;  // OUT/imuK.csv in order
  std::vector<int> imu_rows;           // rows written per IMU
  std::vector<std::string> cameras;    // camK folders written
  std::vector<int> frames;             // PNG frames per camera
};

// Writes the layout above into out_dir (created when absent). Throws std::runtime_error naming
// the file: an IMU without accelerometer columns (the bag creator needs both), a frame whose name
// is not <digits>.png, a file that cannot be written. The IMUs are read in `format`
// (recording_source.h; "auto": by detection); the frames are taken from DIR/mav0/camK/data/.
KalibrExportSummary ExportKalibrBagFolder(const std::string& dataset_dir, const std::string& out_dir,
                                          const std::string& format = kAutoFormat);

}  // namespace bacsim::data
