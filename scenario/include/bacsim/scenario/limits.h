// Upper bounds on every size a scenario file or the command line can ask for, so that a typo
// (`imu_rate_hz: 1e7`, `--tracks 1e9`) is an error naming the bound instead of a run that hangs
// or exhausts memory. Each bound is derived from a budget stated beside it; the scenario parser
// and the CLI both check against these.
#pragma once

namespace bacsim::scenario::limits {

// Memory: one simulated track holds, per IMU sample, the true and measured rates of every IMU
// and the truth (about (2 N + 1) x 3 doubles + an orientation, ~300 B for N = 3), and stage A
// holds its Ceres problem over the calibration track. Budget: 2 GB per track in memory.
//   samples per track = rate x (aided + open loop) <= kMaxSamplesPerTrack
inline constexpr double kMaxSamplesPerTrack = 2e7;  // ~6 GB worst case at N = 16, ~2 GB at N = 3
inline constexpr double kMaxImuRateHz = 10000.0;    // [Hz] fastest MEMS gyro output data rate (8 kHz)
inline constexpr double kMaxCameraRateHz = 1000.0;  // [Hz] beyond any machine-vision camera in use
inline constexpr int kMaxImus = 16;                 // the rig model holds 2..16 IMUs

// Time: one track of 15 s takes about 1 s of CPU with the rendered camera; budget one day of
// CPU for a run: durations up to an hour of simulated time per track, 1e5 tracks.
inline constexpr double kMaxTrackSeconds = 3600.0;  // [s] aided_s + open_loop_s, calibration_s
inline constexpr int kMaxTracks = 100000;
// Rendering: a frame of 8192 x 8192 px is 256 MB of RGBA; the camera model refuses beyond.
inline constexpr int kMaxImagePx = 8192;
// A random process whose mean dwell (regime switch) or correlation time (Gauss-Markov) is shorter
// than this is not a systematic error but white noise; and 1e9 switches per track do not fit the
// time budget. [s]
inline constexpr double kMinDwellS = 1e-3;
// Threads: each worker holds a MuJoCo model, an off-screen renderer and a track (~60 MB); 256
// workers ~ 16 GB.
inline constexpr int kMaxThreads = 256;
// A seed is any 64-bit value the CLI accepts as a signed 64-bit integer: 0..2^63-1.
// Input files: a scenario is a few kB; anything above this is not a scenario.
inline constexpr long long kMaxScenarioFileBytes = 1 << 20;  // 1 MiB
inline constexpr int kMaxBaseChain = 16;                     // `base:` includes
// [s] step of the grid of scored open-loop horizons; an open loop shorter than one step scores
// nothing.
inline constexpr double kHorizonStepS = 0.05;

// Command-line values (every floating option is checked by cli::Number: finite, in a range).
// [deg] a reference 1-sigma beyond it is no orientation reference (the fuse --ref-sigma-deg bound).
inline constexpr double kMaxRefSigmaDeg = 10.0;
// [rad/s/sqrt(Hz)], [rad/s^2/sqrt(Hz)] a gyro noise density or bias random walk beyond 1 is no gyro
// (MEMS: 1e-4..1e-2).
inline constexpr double kMaxGyroNoise = 1.0;
// [s] a declared or searched clock offset beyond it is not one (recording.h's time_offset_s bound).
inline constexpr double kMaxClockOffsetS = 1e6;
// [s] a log or still segment longer than a day is not one recording.
inline constexpr double kMaxRecordingSeconds = 86400.0;
// [s] how long a shard waits for another process's stage A: a week.
inline constexpr double kMaxStageAWaitS = 7 * 86400.0;
// Sweeps: each point is a run folder with its own report and, uncached, its own simulation; the
// heat map and sweep.html stay readable up to a few hundred. Budget: the run's day of CPU, i.e.
// points x tracks per point <= kMaxTracks, and at most kMaxSweepPoints points.
inline constexpr int kMaxSweepPoints = 1000;

}  // namespace bacsim::scenario::limits
