// Helpers shared by the files of `evaluate` (recording_sync.cc, evaluate.cc, online_check.cc); not
// installed.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "bacsim/data/recording.h"
#include "bacsim/data/time_sync.h"
#include "bacsim/data/track.h"

namespace bacsim::pipeline {
struct EvaluateOptions;
struct EvaluateResult;
}  // namespace bacsim::pipeline

namespace bacsim::pipeline::detail {

// A number as the messages print it (6 significant digits).
std::string Num(double v);

// [s] as "12.345 ms".
std::string Ms(double s);

// Linear interpolation of a rate log at t (t inside its span).
Eigen::Vector3d RateAt(const data::RateLog& log, double t);

// The median (the mean of the two middle values of an even count); NaN for none.
double MedianOf(std::vector<double> v);

// The median spacing of ascending stamps (0 for fewer than two).
double MedianSpacing(const std::vector<double>& t);

// The samples inside [t0, t1]; covering: from the last at or before t0 to the first at or after
// t1 instead, so that a reference at t0 or t1 (whose stamp rarely falls on an IMU sample) lies
// inside the slice's span and is not dropped by stage B.
data::Track SliceTrack(const data::Track& t, double t0, double t1, bool covering);

// The words of an evaluation (EvaluateDescription), from its result.
EvaluateDescription DescribeEvaluation(const data::Recording& rec, const EvaluateResult& res,
                                       const std::string& stage_a_source, const EvaluateOptions& opt);
// summary.json's metadata of an evaluation (strings, as run's): res.description's text, the
// recording, its clocks with their peak quality, its damage, the IMUs left out, the self-check.
std::map<std::string, std::string> EvaluateMetadata(const data::Recording& rec, const EvaluateResult& res,
                                                    const EvaluateOptions& opt);

// The calibration the evaluation used, as calib.yaml (+ calib-bias.csv) and Kalibr's results
// layout (calib-imu.yaml), in out_dir: for the evaluated IMUs, in their order.
void WriteUsedCalibration(const data::Recording& rec, const EvaluateResult& res, const std::string& out_dir);

}  // namespace bacsim::pipeline::detail
