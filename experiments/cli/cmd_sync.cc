// bacsim sync A.csv B.csv: the clock offset between two gyro logs of one rigid body, or between a
// gyro log and an orientation reference (--reference, any layout data::ReadAttitudeCsv reads), by
// angular-speed cross-correlation.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bacsim/core/text_io.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/time_sync.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
// An offset [s] to 1 us at least: 12 significant digits, more when its whole seconds take more
// than 6 (clocks an epoch apart, e.g. a unix-time log against a microcontroller's counter).
std::string Seconds(double s) {
  const int whole = std::abs(s) >= 1.0 ? static_cast<int>(std::floor(std::log10(std::abs(s)))) + 1 : 1;
  std::ostringstream os;
  os << std::setprecision(std::max(12, whole + 6)) << s;
  return os.str();
}

struct SyncArgs {
  std::string a, b;
  bool reference = false;
  data::TimeOffsetOptions opt;
  double center_s = 0.0;
  std::string curve;
};

// The estimate as sync prints it, and its correlation curve into --curve.
void PrintSync(const SyncArgs& s, const data::TimeOffsetEstimate& est, const std::string& a_counts,
               const std::string& b_label, const std::string& b_counts) {
  if (s.reference)
    std::cout << "offset: t_B = t_A + offset, offset = " << Seconds(est.offset_s) << " s  (B = reference " << s.b
              << ", A = gyro " << s.a << ")\n";
  else
    std::cout << "offset: t_A = t_B + offset, offset = " << Seconds(est.offset_s) << " s  (A = " << s.a
              << ", B = " << s.b << ")\n";
  std::cout << std::setprecision(4) << "peak correlation " << est.peak_correlation << ", second peak "
            << est.second_peak_ratio << " of it";
  if (std::isfinite(est.second_peak_offset_s)) std::cout << " (at " << Seconds(est.second_peak_offset_s) << " s)";
  std::cout << std::setprecision(12) << "\nsearch " << Seconds(est.center_s) << " +- " << est.max_offset_s
            << " s, grid " << std::setprecision(4) << est.grid_step_s * 1e3 << " ms, low-pass " << est.lowpass_hz
            << " Hz, " << est.intervals_used << " intervals\n";
  std::cout << "A: " << a_counts << "\n" << b_label << b_counts << "\n";
  if (!s.curve.empty()) {
    std::ostringstream os;
    os << std::setprecision(17) << "offset_s,correlation\n";
    for (size_t k = 0; k < est.lags_s.size(); ++k) os << est.lags_s[k] << "," << est.correlation[k] << "\n";
    core::WriteAtomically(s.curve, os.str());
    std::cout << "written: " << s.curve << "\n";
  }
}

// sync's callback (center_given: --center-s was given).
void RunSync(const SyncArgs& s, bool center_given) {
  data::TimeOffsetOptions opt = s.opt;
  if (center_given) opt.center_s = s.center_s;
  if (!s.curve.empty()) core::CheckOutputFile(s.curve);  // before the work: no FIFO, device or link
  data::SampleCounts ca, cb;
  // What the readers repaired (a wrapped clock) or found doubtful, before any estimate can fail.
  const auto warn = [](const std::vector<std::string>& warnings) {
    for (const std::string& w : warnings) std::cerr << "bacsim: warning: " << w << "\n";
  };
  const data::RateLog a = data::ReadGyroCsv(s.a, &ca);
  warn(ca.warnings);
  data::TimeOffsetEstimate est;
  std::string b_counts, b_label = "B: ";
  if (s.reference) {
    const data::RecordedAttitude ref = data::ReadAttitudeCsv(s.b);
    warn(ref.counts.warnings);
    b_label = "B (" + ref.layout + " layout): ";
    b_counts = data::Describe(ref.counts);
    // Reference minus gyro: t_B = t_A + offset.
    est = data::EstimateReferenceOffset(ref.t_s, ref.R_w_m, std::vector<bool>(ref.t_s.size(), true), a, opt);
  } else {
    const data::RateLog b = data::ReadGyroCsv(s.b, &cb);
    warn(cb.warnings);
    b_counts = data::Describe(cb);
    est = data::EstimateGyroOffset(a, b, opt);
  }
  PrintSync(s, est, data::Describe(ca), b_label, b_counts);
}
}  // namespace

void RegisterSyncCommand(CLI::App& app) {
  auto s = std::make_shared<SyncArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sync",
      "Clock offset between two gyro logs of one rigid body (t_A = t_B + offset), or between a gyro log A and an "
      "orientation reference B (--reference: t_B = t_A + offset is printed as reference minus gyro). Gyro CSV files: "
      "a header line is detected; a time column in s or integer ns, then three rates [rad/s]. A reference: a "
      "recording's source folder (attitude0/, vicon0/, state_groundtruth_estimate0/) or its data.csv, or any file "
      "in one of their layouts (time, q_w, q_x, q_y, q_z[, 6 covariance]; time, p xyz, q wxyz; EuRoC's 17-column "
      "ground truth), or TUM (t x y z qx qy qz qw, whitespace-separated, seconds)");
  cmd->add_option("A", s->a, "gyro log A")->required()->check(CLI::ExistingFile);
  cmd->add_option("B", s->b, "gyro log B, or with --reference an orientation log or a source folder")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_flag("--reference", s->reference,
                "B is an orientation reference: a source folder, its data.csv, an attitude0/vicon0/ground-truth "
                "layout CSV or a TUM file");
  cmd->add_option("--max-offset-s", s->opt.max_offset_s, "search half-width around the center [s]")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxClockOffsetS, true, "seconds"));
  auto* center = cmd->add_option("--center-s", s->center_s,
                                 "search center [s] (default: 0 when the logs overlap in time, else the difference of "
                                 "their first stamps)")
                     ->check(Number(-1e9, 1e9, false, "seconds"));
  cmd->add_option("--lowpass-hz", s->opt.lowpass_hz,
                  "body-motion band: zero-phase low-pass cut-off of the rates before correlating, 0 = none [Hz]")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxImuRateHz, false, "Hz, 0 = none"));
  cmd->add_option("--static-s", s->opt.static_s, "remove each gyro's mean rate over its first seconds (still start)")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxRecordingSeconds, false, "seconds"));
  cmd->add_option("--max-second-peak", s->opt.max_second_peak_ratio,
                  "refuse when a second correlation peak reaches this share of the first")
      ->capture_default_str()
      ->check(Number(0.0, 1.0, false, "a ratio"));
  cmd->add_option("--min-correlation", s->opt.min_peak_correlation, "refuse a weaker peak correlation")
      ->capture_default_str()
      ->check(Number(-1.0, 1.0, false, "a correlation"));
  cmd->add_option("--curve", s->curve,
                  "write the correlation over the searched offsets to this CSV (offset_s,correlation)");
  cmd->callback([s, center] { RunSync(*s, center->count() > 0); });
}

namespace {
const bool kRegistered = RegisterSubcommand(80, RegisterSyncCommand);
}  // namespace

}  // namespace bacsim::cli
