// What `run` and `summarize` print of a summary (run_output.h).
#include "run_output.h"

#include <cmath>
#include <iomanip>
#include <iostream>

#include "bacsim/core/number_text.h"

namespace bacsim::cli {

// The table a person reads first: improvement over AVE at the report horizons.
void PrintHeadline(const results::ExperimentSummary& s) {
  const auto& opt = s.options;
  std::cout << "tracks: " << s.tracks_included << " included, " << s.excluded.size() << " excluded\n";
  std::cout << "improvement over AVE [%] (mean, 95% CI; Holm-adjusted Wilcoxon p; verdict)\n";
  for (const auto& m : s.methods) {
    if (m.is_baseline) continue;
    std::cout << "  " << std::left << std::setw(7) << m.method << std::right;
    for (const auto& h : m.horizons) {
      bool report = false;
      for (double r : opt.report_horizons_s) report |= std::abs(r - h.horizon_s) < 1e-9;
      if (!report) continue;
      std::cout << "  " << core::ReadableNumber(h.horizon_s) << " s: " << std::fixed << std::setprecision(1)
                << std::showpos << h.improvement_pct << " [" << h.improvement_ci.lo << ", " << h.improvement_ci.hi
                << "]" << std::noshowpos << std::defaultfloat << " p "
                << (std::isfinite(h.p_holm) ? core::ReadableNumber(h.p_holm, 2) : "(not tested)");
    }
    std::cout << "\n          " << m.headline << "\n";
  }
  if (s.best_baseline.empty()) return;
  std::cout << "against the best literature baseline, " << s.best_baseline
            << " (lowest mean error over the tested horizons):\n";
  for (const auto& m : s.versus_best) std::cout << "  " << m.headline << "\n";
}

void PrintLook(const results::SequentialState& st) {
  if (st.looks.empty()) return;
  const results::LookRecord& r = st.looks.back();
  const size_t looks = results::LookTracks(st.plan).size();
  std::cout << "sequential look " << r.look << " of at most " << looks << ": " << r.tracks << " tracks ("
            << r.tracks_included << " included), tested at alpha " << core::ReadableNumber(r.alpha_look, 3)
            << ", spent " << core::ReadableNumber(r.alpha_spent, 3) << " of " << core::ReadableNumber(st.plan.alpha, 3)
            << ": "
            << (r.verdict             ? "verdict for " + st.plan.method
                : !r.withheld.empty() ? std::string("verdict withheld")
                                      : "no verdict for " + st.plan.method)
            << (st.stopped ? "; stopped (" + st.stop_reason + ")"
                           : "; going on to " + std::to_string(st.NextLookTracks()) + " tracks")
            << "\n";
}

}  // namespace bacsim::cli
