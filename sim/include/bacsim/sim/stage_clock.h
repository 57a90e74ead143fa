// Time spent in the stages of the camera pipeline: wall time and the calling thread's CPU time
// (llvmpipe rasterises in the calling thread, LP_NUM_THREADS=0, so a render's CPU time is the
// thread's own). The clock itself is the fusion core's (fusion/stage_clock.h), shared with the
// timing of stages B and C.
#pragma once

#include "bacsim/fusion/stage_clock.h"

namespace bacsim::sim {

using fusion::StageClock;
using fusion::StageTimer;
using fusion::ThreadCpuSeconds;

// The camera pipeline's stages.
struct CameraStageTimes {
  StageClock render;  // rasterising and reading back (Renderer::RenderGrey, motion-blur mean)
  StageClock noise;   // pixel noise
  StageClock detect;  // AprilTag detection with the corner refinement (full detections only)
  StageClock track;   // corner prediction and local refinement of tracked frames
  StageClock pose;    // board pose solves
  CameraStageTimes& operator+=(const CameraStageTimes& o) {
    render += o.render, noise += o.noise, detect += o.detect, track += o.track, pose += o.pose;
    return *this;
  }
};

}  // namespace bacsim::sim
