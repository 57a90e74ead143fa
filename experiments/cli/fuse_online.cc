// bacsim fuse DATASET --calib calib.yaml --out DIR --online [--method NAME] (fuse_online.h).
#include "fuse_online.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "bacsim/data/calibration_io.h"
#include "bacsim/data/recording.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/core/number_text.h"

namespace bacsim::cli {
namespace {

std::string Mrad(double rad) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << rad * 1e3;
  return os.str();
}

// The self-check (CheckOnline): its line on stdout, its reasons on stderr; true when suspect.
bool SelfCheck(const pipeline::OnlineResult& r, const pipeline::OnlineStream& stream, const fusion::StreamContext& ctx,
               const OnlineFuseArgs& a) {
  double density = 0.0;
  for (const auto& d : ctx.evidence.densities) density = std::max(density, d.noise_density);
  const pipeline::OnlineCheck c =
      pipeline::CheckOnline(r, stream, ctx, a.opt, pipeline::StatedSigma(stream.refs), density);
  std::cout << "self-check: " << c.spans << " aided spans of >= " << core::ReadableNumber(pipeline::kOnlineCheckSpanS)
            << " s, median residual " << (c.spans ? core::ReadableNumber(c.span_ratio, 3) : std::string("-"))
            << " x the stated sigma (limit " << core::ReadableNumber(pipeline::kFitSigmas) << "); open loop at "
            << core::ReadableNumber(c.horizon_s)
            << " s: " << (std::isfinite(c.growth_ratio) ? core::ReadableNumber(c.growth_ratio, 3) : std::string("-"))
            << " of the bound\n";
  if (c.reasons.empty()) return false;
  std::cerr << "bacsim fuse: the self-check finds these results cannot be right:\n";
  for (const auto& q : c.reasons) std::cerr << "  - " << q << "\n";
  if (!a.accept_suspect) std::cerr << "bacsim fuse: exit 3 (pass --accept-suspect to exit 0)\n";
  return true;
}

// Streams, writes and prints: the throughput line, the errors where there is a truth, the
// self-check; true when the self-check finds the results suspect.
bool Run(const OnlineFuseArgs& a, const pipeline::OnlineStream& stream, const fusion::StageAResult& calib) {
  const fusion::RegisteredStreamingEstimator e = pipeline::FindStreamingEstimator(a.opt.method);
  const fusion::StreamContext ctx = pipeline::OnlineContext(calib, stream, a.opt);
  const pipeline::OnlineResult r = pipeline::StreamFuse(e, ctx, stream, a.opt);
  if (r.references_given == 0)
    std::cerr << "bacsim fuse: warning: no reference in the first " << core::ReadableNumber(a.opt.aided_s)
              << " s (--aided-s): every row is unreferenced (integrated from the identity)\n";
  pipeline::WriteOnlineResult(a.out, r, stream.epoch_ns);
  const double K = static_cast<double>(r.rows.size());
  std::cout << "streamed " << r.rows.size() << " IMU samples and " << r.references_given << " references through "
            << r.method << " in " << core::ReadableNumber(r.stream_wall_s, 3)
            << " s: " << core::ReadableNumber(r.stream_wall_s > 0.0 ? K / r.stream_wall_s : 0.0, 3) << " samples/s\n";
  if (r.has_truth && r.references_given > 0) {
    double sum2 = 0.0, max_aided = 0.0;
    int n_aided = 0;
    for (const auto& row : r.rows)
      if (row.phase == pipeline::OnlinePhase::kAided) {
        sum2 += row.error_rad * row.error_rad;
        max_aided = std::max(max_aided, row.error_rad);
        ++n_aided;
      }
    std::cout << "error against the " << stream.truth_name << " [mrad]: aided RMS "
              << Mrad(n_aided ? std::sqrt(sum2 / n_aided) : 0.0) << ", max " << Mrad(max_aided)
              << "; open loop from the last reference (t = " << core::ReadableNumber(r.t_last_ref_s) << " s) at";
    for (double h : {0.5, 1.0, 2.0, 5.0}) {
      std::string cell = "-";
      for (const auto& row : r.rows)
        if (row.t_s >= r.t_last_ref_s + h - 1e-9) {
          cell = Mrad(row.error_rad);
          break;
        }
      std::cout << " " << core::ReadableNumber(h) << " s " << cell;
    }
    std::cout << "\n";
  }
  std::cout << "written: " << a.out << "/fused_online.csv, fused_online.tum\n";
  return SelfCheck(r, stream, ctx, a);
}

}  // namespace

bool FuseOnlineDataset(const OnlineFuseArgs& a, const data::Dataset& dataset, const fusion::StageAResult& calib) {
  if (calib.calibs.size() != static_cast<size_t>(dataset.track.NumImus()))
    throw std::invalid_argument("fuse: the calibration " + a.calib + " has " + std::to_string(calib.calibs.size()) +
                                " IMUs, the dataset " + std::to_string(dataset.track.NumImus()));
  return Run(a, pipeline::StreamOfDataset(dataset, a.ref_sigma_deg), calib);
}

bool FuseOnlineRecording(const OnlineFuseArgs& a) {
  pipeline::FindStreamingEstimator(a.opt.method);  // a bad name before any reading
  const data::Recording rec = data::ReadRecordingAs(a.dataset, a.format);
  for (const auto& w : rec.warnings) std::cerr << "bacsim: warning: " << w << "\n";
  const pipeline::SyncedRecording s =
      pipeline::SyncRecording(rec, pipeline::ClockOptions{}, a.ref_sigma_deg * M_PI / 180.0);
  std::cout << "clock offsets (t_X = t_imu0 + offset):\n";
  for (const auto& c : s.clocks)
    std::cout << "  " << c.stream << ": " << (c.how == "left out" ? std::string("left out") : c.Describe()) << "\n";
  for (const auto& w : s.warnings) std::cerr << "bacsim: warning: " << w << "\n";
  // The calibration file: one entry per IMU of the recording, or per evaluated IMU (as evaluate).
  const fusion::StageAResult all = data::ReadCalibrationYaml(a.calib);
  fusion::StageAResult calib = all;
  if (all.calibs.size() == rec.imus.size() && s.imu_index.size() != rec.imus.size()) {
    calib.calibs.clear();
    calib.imus.clear();
    for (int i : s.imu_index) {
      calib.calibs.push_back(all.calibs[static_cast<size_t>(i)]);
      if (static_cast<size_t>(i) < all.imus.size()) calib.imus.push_back(all.imus[static_cast<size_t>(i)]);
    }
  } else if (all.calibs.size() != s.imu_index.size()) {
    throw std::invalid_argument("fuse: the calibration " + a.calib + " has " + std::to_string(all.calibs.size()) +
                                " IMUs, the recording " + std::to_string(rec.imus.size()) + " (" +
                                std::to_string(s.imu_index.size()) + " synchronised)");
  }
  return Run(a, pipeline::StreamOfRecording(s, rec.epoch_ns), calib);
}

}  // namespace bacsim::cli
