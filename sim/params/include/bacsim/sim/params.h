// Plain parameter structs of the simulator (no MuJoCo needed to include): rig geometry, motion,
// camera. Scenario files fill them (experiments/ scenario parser); defaults are the paper's set-up.
#pragma once

#include <Eigen/Core>
#include <string>

namespace bacsim::sim {

// Hand-held motion of one track: smooth band-limited rotation on all axes, small translation,
// the tag screen kept in view.
struct MotionParams {
  std::string kind = "handheld";    // "handheld" | "calibration" | "static"
  double rate_rms_dps = 40.0;       // [deg/s] RMS angular rate per axis
  double bandwidth_hz = 1.5;        // [Hz] upper edge of the rate spectrum
  double max_tilt_deg = 20.0;       // [deg] orientation kept within this cone of the rest pose
  double translation_rms_m = 0.02;  // [m] RMS translation per axis
  double pivot_fraction = 0.5;      // [-] the rig turns about the point this fraction of
                                    //     ScreenParams::distance_m ahead of the camera on its
                                    //     optical axis (1: the screen centre stays at the image
                                    //     centre; 0: turns about the camera centre)
};

struct CameraParams {
  double rate_hz = 30.0;              // [Hz] frame rate
  int width_px = 640;                 // [px]
  int height_px = 480;                // [px]
  double fovy_deg = 42.5;             // [deg] vertical field of view (RealSense D435 infrared-like)
  double pixel_noise_sigma = 2.0;     // [grey levels, 0-255] additive Gaussian pixel noise
  double motion_blur_s = 0.0;         // [s] exposure for motion blur, 0 = none
  double time_offset_s = 0.0;         // [s] camera clock minus IMU clock
  bool render = true;                 // false: synthetic reference (truth + rotation noise)
  double synthetic_noise_deg = 0.05;  // [deg] per-axis sigma of the synthetic reference
  bool tracking = true;               // rendered: tags tracked between full detections (else every
                                      // frame is detected afresh by AprilTag)
};

// Screen with the tag array and the rig's rest pose in front of it.
struct ScreenParams {
  double distance_m = 0.6;   // [m] camera to screen at rest
  double tag_size_m = 0.08;  // [m] outer edge of the black border
  int rows = 2;              // tag array rows
  int cols = 3;              // tag array columns (rows * cols tags, ids 0..)
  double gap_m = 0.04;       // [m] white gap between tags
  double margin_m = 0.04;    // [m] white border around the tag array (screen edge)
};

}  // namespace bacsim::sim
