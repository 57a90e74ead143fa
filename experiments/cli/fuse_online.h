// `bacsim fuse --online` (experiments/online_fuse.h) on the two inputs `fuse` accepts: a simulated
// dataset (its calibration already checked by cmd_fuse.cc) and a recording (read and synchronised
// as evaluate does).
#pragma once

#include <string>

#include "bacsim/data/dataset.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/pipeline/online_fuse.h"
#include "bacsim/fusion/calibration.h"

namespace bacsim::cli {

struct OnlineFuseArgs {
  std::string dataset, calib, out;
  double ref_sigma_deg = fusion::kDefaultRefSigmaDeg;
  pipeline::OnlineOptions opt;
  std::string format = data::kAutoFormat;  // the recording's format (data/recording_source.h)
  bool accept_suspect = false;             // --accept-suspect: only the exit code changes
};

// Stream, write, print; true when the self-check (pipeline::CheckOnline) finds the results
// suspect (its reasons printed to stderr; the caller decides the exit code).
bool FuseOnlineDataset(const OnlineFuseArgs& a, const data::Dataset& dataset, const fusion::StageAResult& calib);
bool FuseOnlineRecording(const OnlineFuseArgs& a);

}  // namespace bacsim::cli
