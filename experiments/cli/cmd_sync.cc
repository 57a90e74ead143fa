// bacsim sync A.csv B.csv: the clock offset between two gyro logs of one rigid body, or between a
// gyro log and an orientation reference (--reference), by angular-speed cross-correlation.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "bacsim/data/text_io.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/time_sync.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
struct SyncArgs {
  std::string a, b;
  bool reference = false;
  data::TimeOffsetOptions opt;
  double center_s = 0.0;
  std::string curve;
};
}  // namespace

void RegisterSyncCommand(CLI::App& app) {
  auto s = std::make_shared<SyncArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sync",
      "Clock offset between two gyro logs of one rigid body (t_A = t_B + offset), or between a gyro log A and an "
      "orientation reference B (--reference: t_B = t_A + offset is printed as reference minus gyro). CSV files: a "
      "header line is detected; a time column in s or integer ns, then three rates [rad/s] (or q_w, q_x, q_y, q_z "
      "for a reference)");
  cmd->add_option("A", s->a, "gyro log A")->required()->check(CLI::ExistingFile);
  cmd->add_option("B", s->b, "gyro log B, or with --reference an orientation log")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--reference", s->reference, "B is an orientation reference (time, q_w, q_x, q_y, q_z[, covariance])");
  cmd->add_option("--max-offset-s", s->opt.max_offset_s, "search half-width around the center [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  auto* center = cmd->add_option("--center-s", s->center_s,
                                 "search center [s] (default: 0 when the logs overlap in time, else the difference of "
                                 "their first stamps)");
  cmd->add_option("--lowpass-hz", s->opt.lowpass_hz,
                  "body-motion band: zero-phase low-pass cut-off of the rates before correlating, 0 = none [Hz]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--static-s", s->opt.static_s, "remove each gyro's mean rate over its first seconds (still start)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-second-peak", s->opt.max_second_peak_ratio,
                  "refuse when a second correlation peak reaches this share of the first")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--min-correlation", s->opt.min_peak_correlation, "refuse a weaker peak correlation")
      ->capture_default_str()->check(CLI::Range(-1.0, 1.0));
  cmd->add_option("--curve", s->curve, "write the correlation over the searched offsets to this CSV (offset_s,correlation)");
  cmd->callback([s, center] {
    if (center->count() > 0) s->opt.center_s = s->center_s;
    data::SampleCounts ca, cb;
    const data::RateLog a = data::ReadGyroCsv(s->a, &ca);
    data::TimeOffsetEstimate est;
    std::string b_counts;
    if (s->reference) {
      const data::RecordedAttitude ref = data::ReadAttitudeCsv(s->b);
      b_counts = data::Describe(ref.counts);
      // Reference minus gyro: t_B = t_A + offset.
      est = data::EstimateReferenceOffset(ref.t_s, ref.R_w_m, std::vector<bool>(ref.t_s.size(), true), a, s->opt);
    } else {
      const data::RateLog b = data::ReadGyroCsv(s->b, &cb);
      b_counts = data::Describe(cb);
      est = data::EstimateGyroOffset(a, b, s->opt);
    }
    std::cout << std::setprecision(12);
    if (s->reference)
      std::cout << "offset: t_B = t_A + offset, offset = " << est.offset_s << " s  (B = reference " << s->b
                << ", A = gyro " << s->a << ")\n";
    else
      std::cout << "offset: t_A = t_B + offset, offset = " << est.offset_s << " s  (A = " << s->a << ", B = " << s->b
                << ")\n";
    std::cout << std::setprecision(4) << "peak correlation " << est.peak_correlation << ", second peak "
              << est.second_peak_ratio << " of it";
    if (std::isfinite(est.second_peak_offset_s)) std::cout << std::setprecision(12) << " (at " << est.second_peak_offset_s << " s)";
    std::cout << std::setprecision(12) << "\nsearch " << est.center_s << " +- " << est.max_offset_s << " s, grid "
              << std::setprecision(4) << est.grid_step_s * 1e3 << " ms, low-pass " << est.lowpass_hz << " Hz, "
              << est.intervals_used << " intervals\n";
    std::cout << "A: " << data::Describe(ca) << "\nB: " << b_counts << "\n";
    if (!s->curve.empty()) {
      std::ostringstream os;
      os << std::setprecision(17) << "offset_s,correlation\n";
      for (size_t k = 0; k < est.lags_s.size(); ++k) os << est.lags_s[k] << "," << est.correlation[k] << "\n";
      data::WriteAtomically(s->curve, os.str());
      std::cout << "written: " << s->curve << "\n";
    }
  });
}

}  // namespace bacsim::cli
