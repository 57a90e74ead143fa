// ComputeSummary: the per-method, per-horizon statistics of a Monte Carlo experiment.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "bacsim/core/quantile.h"
#include "bacsim/core/seed.h"
#include "bacsim/core/text_io.h"
#include "bacsim/results/results.h"
#include "bacsim/fusion/baselines.h"

namespace bacsim::results {
using core::Median;
using core::Quantile;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// FNV-1a of a name and a SplitMix64 finaliser: one bootstrap stream per method, independent of
// which other methods are tested and of their order.
uint64_t MethodSeed(uint64_t seed, const std::string& method) { return core::SplitMix64(seed ^ core::Fnv1a64(method)); }

// imuK -> K (0-based, >= 0), else -1.
int ImuNumber(const std::string& method) {
  if (method.size() < 4 || method.compare(0, 3, "imu") != 0) return -1;
  int k = 0;
  for (size_t i = 3; i < method.size(); ++i) {
    if (method[i] < '0' || method[i] > '9' || k > 100000) return -1;
    k = 10 * k + (method[i] - '0');
  }
  return k;
}

std::vector<std::string> AutoTested(const std::set<std::string>& present, const std::string& base) {
  std::vector<std::string> out;
  for (const char* m : {"bac", "bac2", "oracle"}) {
    if (present.count(m) && base != m) out.push_back(m);
  }
  std::vector<std::string> imus, rest;
  for (const auto& m : present) {
    if (m == base || m == "bac" || m == "bac2" || m == "oracle") continue;
    (ImuNumber(m) >= 0 ? imus : rest).push_back(m);
  }
  std::sort(imus.begin(), imus.end(),
            [](const std::string& a, const std::string& b) { return ImuNumber(a) < ImuNumber(b); });
  out.insert(out.end(), imus.begin(), imus.end());
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

std::string FormatSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

std::string JoinSeconds(const std::vector<double>& h) {
  std::string out;
  for (size_t i = 0; i < h.size(); ++i) out += (i ? ", " : "") + FormatSeconds(h[i]);
  return out + " s";
}

std::string Headline(const MethodSummary& m, const ExperimentSummary& s) {
  const SequentialInfo& q = s.options.sequential;
  const std::string tail =
      q.look == 0
          ? " (Holm-adjusted Wilcoxon signed-rank over " + std::to_string(s.test_horizons_s.size()) +
                " horizons, alpha " + FormatSeconds(s.options.alpha) + ", " + std::to_string(s.tracks_included) +
                " tracks)"
          : " (sequential verdict: look " + std::to_string(q.look) + " of at most " + std::to_string(q.max_looks) +
                ", " + std::to_string(s.tracks_included) + " tracks used of at most " + std::to_string(q.max_tracks) +
                "; Holm-adjusted Wilcoxon signed-rank over " + std::to_string(s.test_horizons_s.size()) +
                " horizons at this look's alpha " + FormatSeconds(s.options.alpha) + ", alpha spent " +
                FormatSeconds(q.alpha_spent) + " of " + FormatSeconds(q.alpha_total) + ", " + q.spending + " spending)";
  if (s.test_horizons_s.empty()) return m.method + ": no horizon tested" + tail;
  std::vector<double> better_later, worse;
  const HorizonStats* first = nullptr;
  for (const auto& h : m.horizons) {
    if (!h.tested) continue;
    if (!first) first = &h;
    if (h.verdict == kVerdictWorse) worse.push_back(h.horizon_s);
    if (h.verdict == kVerdictBetter && !(h.horizon_s <= m.better_up_to_s)) {
      better_later.push_back(h.horizon_s);
    }
  }
  std::string out;
  bool too_few = true;
  for (const auto& h : m.horizons)
    if (h.tested) too_few = too_few && h.verdict == kVerdictTooFew;
  if (too_few) return m.method + ": " + kVerdictTooFew + tail;
  if (worse.size() == s.test_horizons_s.size()) {
    return m.method + " is significantly worse than " + s.options.baseline + " at every tested horizon" + tail;
  }
  size_t tested = 0, no_difference = 0;
  for (const auto& h : m.horizons) {
    if (!h.tested) continue;
    ++tested;
    if (h.verdict == kVerdictNone) ++no_difference;
  }
  if (tested > 0 && no_difference == tested) {
    return m.method + " is not significantly different from " + s.options.baseline + " at any of the " +
           std::to_string(tested) + " tested horizons" + tail;
  }
  if (std::isfinite(m.better_up_to_s)) {
    out = m.method + " is significantly better than " + s.options.baseline + " up to " +
          FormatSeconds(m.better_up_to_s) + " s";
  } else {
    out = m.method + " is not significantly better than " + s.options.baseline + " at the first tested horizon (" +
          FormatSeconds(first->horizon_s) + " s)";
  }
  if (!better_later.empty()) {
    out += (std::isfinite(m.better_up_to_s) ? "; better again at " : "; significantly better at ") +
           JoinSeconds(better_later);
  }
  if (!worse.empty()) out += "; significantly worse at " + JoinSeconds(worse);
  return out + tail;
}

}  // namespace

bool TooFewForVerdict(int n, int family_size, double alpha) {
  if (n <= 0) return true;
  if (n >= 60) return false;
  return std::ldexp(2.0, -n) * std::max(1, family_size) >= alpha;
}

const char* HorizonVerdict(const WilcoxonResult& w, double p_holm, int n, int family_size, double alpha) {
  const double null_mean = w.n * (w.n + 1.0) / 4.0;
  if (TooFewForVerdict(n, family_size, alpha)) return kVerdictTooFew;
  if (p_holm < alpha && w.w_plus < null_mean) return kVerdictBetter;
  if (p_holm < alpha && w.w_plus > null_mean) return kVerdictWorse;
  return kVerdictNone;
}

const MethodSummary* ExperimentSummary::Find(const std::string& method) const {
  for (const auto& m : methods) {
    if (m.method == method) return &m;
  }
  return nullptr;
}

namespace {

// ExperimentSummary::versus_best: the best literature baseline by its mean error over the tested
// horizons (s->methods holds it when it was tested), then the same summary with it as baseline.
void CompareWithBestBaseline(const std::vector<TrackScores>& tracks, ExperimentSummary* s) {
  const auto& literature = fusion::LiteratureBaselines();
  auto is_literature = [&](const std::string& m) {
    return std::find(literature.begin(), literature.end(), m) != literature.end();
  };
  double best_mean = std::numeric_limits<double>::infinity();
  for (const MethodSummary& m : s->methods) {
    if (!is_literature(m.method)) continue;
    double sum = 0.0;
    int n = 0;
    for (const HorizonStats& h : m.horizons)
      if (h.tested) sum += h.mean_rad, ++n;
    if (n > 0 && sum / n < best_mean) best_mean = sum / n, s->best_baseline = m.method;
  }
  if (s->best_baseline.empty()) return;
  SummaryOptions o = s->options;
  o.baseline = s->best_baseline;
  o.versus_best_baseline = false;
  o.tested.clear();
  for (const std::string& m : s->options.tested)
    if (m != s->options.baseline && !is_literature(m) && ImuNumber(m) < 0) o.tested.push_back(m);
  if (o.tested.empty()) {
    s->best_baseline.clear();
    return;
  }
  ExperimentSummary v = ComputeSummary(tracks, o);
  for (MethodSummary& m : v.methods)
    if (!m.is_baseline) s->versus_best.push_back(std::move(m));
}

}  // namespace

namespace {

// The tracks not excluded; the excluded ones and their reasons into s.
std::vector<const TrackScores*> IncludedTracks(const std::vector<TrackScores>& tracks, ExperimentSummary* s) {
  std::vector<const TrackScores*> inc;
  for (const auto& t : tracks) {
    if (t.excluded) {
      const std::string reason = t.exclusion_reason.empty() ? "unspecified" : t.exclusion_reason;
      s->excluded.push_back({t.track, reason});
      ++s->exclusion_reasons[reason];
    } else {
      inc.push_back(&t);
    }
  }
  return inc;
}

// One horizon grid for all included tracks (within tol_s): the first's.
const std::vector<double>& CommonHorizonGrid(const std::vector<const TrackScores*>& inc, double tol_s) {
  const std::vector<double>& grid = inc.front()->horizons_s;
  if (grid.empty()) {
    throw std::invalid_argument("ComputeSummary: track " + std::to_string(inc.front()->track) + " has no horizons");
  }
  for (const TrackScores* t : inc) {
    bool same = t->horizons_s.size() == grid.size();
    for (size_t k = 0; same && k < grid.size(); ++k) {
      same = std::abs(t->horizons_s[k] - grid[k]) <= tol_s;
    }
    if (!same) {
      throw std::invalid_argument("ComputeSummary: track " + std::to_string(t->track) +
                                  " has a different horizon grid from track " + std::to_string(inc.front()->track));
    }
  }
  return grid;
}

// The summarized methods: the baseline first, then each of tested once (all in present).
std::vector<std::string> SummarizedMethods(const std::set<std::string>& present, const std::string& baseline,
                                           const std::vector<std::string>& tested) {
  std::vector<std::string> methods = {baseline};
  for (const auto& m : tested) {
    if (m == baseline) continue;
    if (!present.count(m)) {
      throw std::invalid_argument("ComputeSummary: tested method '" + m + "' not in the scores");
    }
    if (std::find(methods.begin(), methods.end(), m) == methods.end()) methods.push_back(m);
  }
  return methods;
}

// Every included track has every method's angles on the grid, finite and non-negative.
void CheckScores(const std::vector<const TrackScores*>& inc, const std::vector<std::string>& methods,
                 const std::vector<double>& grid) {
  for (const auto& m : methods) {
    for (const TrackScores* t : inc) {
      auto it = t->angle_rad.find(m);
      const std::string where = "ComputeSummary: track " + std::to_string(t->track) + ", method '" + m + "'";
      if (it == t->angle_rad.end()) throw std::invalid_argument(where + " missing");
      if (it->second.size() != grid.size()) {
        throw std::invalid_argument(where + ": " + std::to_string(it->second.size()) + " values for " +
                                    std::to_string(grid.size()) + " horizons");
      }
      for (size_t k = 0; k < grid.size(); ++k) {
        if (!(std::isfinite(it->second[k]) && it->second[k] >= 0.0)) {
          throw std::invalid_argument(where + ", horizon " + FormatSeconds(grid[k]) + " s: angle " +
                                      std::to_string(it->second[k]) + " is not a finite non-negative number");
        }
      }
    }
  }
}

// A requested horizon h takes the nearest grid horizon (*k_out) within half the local grid
// spacing or tol_s (so 0.25 s maps to 0.2515 s on a 342 Hz grid); false when there is none.
bool NearestGridHorizon(const std::vector<double>& grid, double h, double tol_s, size_t* k_out) {
  size_t best = 0;
  for (size_t k = 1; k < grid.size(); ++k) {
    if (std::abs(grid[k] - h) < std::abs(grid[best] - h)) best = k;
  }
  double spacing = 0.0;
  if (best > 0) spacing = grid[best] - grid[best - 1];
  if (best + 1 < grid.size()) spacing = std::max(spacing, grid[best + 1] - grid[best]);
  *k_out = best;
  return std::abs(grid[best] - h) <= std::max(tol_s, 0.5 * spacing + 1e-12);
}

// The grid indices of the test family (requested test and report horizons on the grid) and of
// the curves (the test family and at most options.max_curve_points more, the last included).
struct HorizonChoice {
  std::set<size_t> test_idx;
  std::set<size_t> curve_idx;
};

// Chooses them on grid; the summary's missing, report, curve and test horizons into s (the
// grid's values).
HorizonChoice ChooseHorizons(const std::vector<double>& grid, const SummaryOptions& options, ExperimentSummary* s) {
  HorizonChoice c;
  std::vector<double> requested = options.test_horizons_s;
  requested.insert(requested.end(), options.report_horizons_s.begin(), options.report_horizons_s.end());
  std::sort(requested.begin(), requested.end());
  requested.erase(std::unique(requested.begin(), requested.end()), requested.end());
  for (double h : requested) {
    size_t k = 0;
    if (NearestGridHorizon(grid, h, options.horizon_tol_s, &k)) {
      c.test_idx.insert(k);
    } else {
      s->missing_horizons_s.push_back(h);
    }
  }
  for (double h : options.report_horizons_s) {
    size_t k = 0;
    if (NearestGridHorizon(grid, h, options.horizon_tol_s, &k)) s->report_horizons_s.push_back(grid[k]);
  }
  c.curve_idx = c.test_idx;
  const size_t max_points = static_cast<size_t>(std::max(2, options.max_curve_points));
  const size_t step = (grid.size() + max_points - 1) / max_points;
  for (size_t k = 0; k < grid.size(); k += step) c.curve_idx.insert(k);
  c.curve_idx.insert(grid.size() - 1);
  for (size_t k : c.curve_idx) s->horizons_s.push_back(grid[k]);
  for (size_t k : c.test_idx) s->test_horizons_s.push_back(grid[k]);
  return c;
}

// Method m's errors at grid index k over the included tracks.
std::vector<double> ErrorColumn(const std::vector<const TrackScores*>& inc, const std::string& m, size_t k) {
  std::vector<double> v(inc.size());
  for (size_t i = 0; i < inc.size(); ++i) v[i] = inc[i]->angle_rad.at(m)[k];
  return v;
}

// Against the baseline's errors b at the same horizon: the paired Wilcoxon test of the
// differences and the bootstrap intervals (over resamples) of their mean and of the improvement.
void CompareWithBaseline(const std::vector<double>& e, const std::vector<double>& b,
                         const std::vector<std::vector<int>>& resamples, const SummaryOptions& options,
                         HorizonStats* h) {
  const int n = static_cast<int>(e.size());
  std::vector<double> d(n);
  for (int i = 0; i < n; ++i) d[i] = e[i] - b[i];
  h->wilcoxon = WilcoxonSignedRank(d);
  h->mean_diff_ci = BootstrapCi(
      [&](const std::vector<int>& idx) {
        double acc = 0.0;
        for (int i : idx) acc += d[i];
        return acc / static_cast<double>(idx.size());
      },
      n, resamples, options.ci_level, options.ci_method);
  h->mean_diff_rad = h->mean_diff_ci.estimate;
  h->improvement_ci = BootstrapCi(
      [&](const std::vector<int>& idx) {
        double sm = 0.0, sb = 0.0;
        for (int i : idx) {
          sm += e[i];
          sb += b[i];
        }
        return sb > 0.0 ? 100.0 * (1.0 - sm / sb) : kNaN;
      },
      n, resamples, options.ci_level, options.ci_method);
  h->improvement_pct = h->improvement_ci.estimate;
}

// Holm over the method's tested horizons; direction from W+ against its null mean: each tested
// horizon's adjusted p and verdict, and how far the method is better from the first on.
void ApplyHolm(int n, double alpha, MethodSummary* ms) {
  std::vector<double> p;
  std::vector<HorizonStats*> fam;
  for (auto& h : ms->horizons) {
    if (h.tested) {
      p.push_back(h.wilcoxon.p_two_sided);
      fam.push_back(&h);
    }
  }
  const std::vector<double> adj = HolmAdjust(p);
  bool prefix = true;
  for (size_t j = 0; j < fam.size(); ++j) {
    HorizonStats& h = *fam[j];
    h.p_holm = adj[j];
    h.verdict = HorizonVerdict(h.wilcoxon, adj[j], n, static_cast<int>(fam.size()), alpha);
    prefix = prefix && h.verdict == kVerdictBetter;
    if (prefix) ms->better_up_to_s = h.horizon_s;
  }
}

// Method m over the included tracks at the chosen horizons of grid: errors, and against the
// baseline (unless m is it) the tests and intervals.
MethodSummary SummarizeMethod(const std::string& m, const std::vector<const TrackScores*>& inc,
                              const std::vector<double>& grid, const HorizonChoice& c, const SummaryOptions& options) {
  const int n = static_cast<int>(inc.size());
  MethodSummary ms;
  ms.method = m;
  ms.is_baseline = m == options.baseline;
  const auto resamples = BootstrapIndices(n, options.bootstrap, MethodSeed(options.seed, m));
  for (size_t k : c.curve_idx) {
    HorizonStats h;
    h.horizon_s = grid[k];
    const std::vector<double> e = ErrorColumn(inc, m, k);
    double sum = 0.0;
    for (double v : e) sum += v;
    h.mean_rad = sum / n;
    h.median_rad = Median(e);
    h.p95_rad = Quantile(e, 0.95);
    h.tested = !ms.is_baseline && c.test_idx.count(k);
    if (ms.is_baseline) {
      h.mean_diff_rad = kNaN;
      h.improvement_pct = 0.0;
      h.mean_diff_ci = {kNaN, kNaN, kNaN, options.ci_level, "none"};
      h.improvement_ci = {0.0, kNaN, kNaN, options.ci_level, "none"};
    } else {
      CompareWithBaseline(e, ErrorColumn(inc, options.baseline, k), resamples, options, &h);
    }
    ms.horizons.push_back(std::move(h));
  }
  if (!ms.is_baseline) ApplyHolm(n, options.alpha, &ms);
  return ms;
}

// The IMUs the scores name (imuK methods, BAC's and the oracle's axis choices).
int ImuCount(const std::set<std::string>& present, const std::vector<const TrackScores*>& inc) {
  int n_imus = 0;
  for (const auto& m : present) n_imus = std::max(n_imus, ImuNumber(m) + 1);
  for (const TrackScores* t : inc) {
    for (int a = 0; a < 3; ++a) n_imus = std::max({n_imus, t->bac_imu[a] + 1, t->oracle_imu[a] + 1});
  }
  return n_imus;
}

// Axis usage (Fig. 2) and BAC-oracle agreement over the included tracks, of n_imus IMUs, into s.
void CountAxisChoices(const std::vector<const TrackScores*>& inc, int n_imus, ExperimentSummary* s) {
  AxisUsage& u = s->axis_usage;
  for (int i = 0; i < n_imus; ++i) u.imus.push_back("imu" + std::to_string(i));
  u.bac.assign(n_imus, {{0, 0, 0}});
  u.oracle.assign(n_imus, {{0, 0, 0}});
  Agreement& g = s->agreement;
  int agree_all = 0;
  std::array<int, 3> agree{{0, 0, 0}};
  for (const TrackScores* t : inc) {
    bool has_bac = false, has_oracle = false, both = true;
    for (int a = 0; a < 3; ++a) {
      if (t->bac_imu[a] >= 0) {
        ++u.bac[t->bac_imu[a]][a];
        has_bac = true;
      }
      if (t->oracle_imu[a] >= 0) {
        ++u.oracle[t->oracle_imu[a]][a];
        has_oracle = true;
      }
      both = both && t->bac_imu[a] >= 0 && t->oracle_imu[a] >= 0;
    }
    u.tracks_bac += has_bac;
    u.tracks_oracle += has_oracle;
    u.bac_fallbacks += t->bac_fallback;
    if (both) {
      ++g.tracks_compared;
      bool all = true;
      for (int a = 0; a < 3; ++a) {
        const bool same = t->bac_imu[a] == t->oracle_imu[a];
        agree[a] += same;
        all = all && same;
      }
      agree_all += all;
    }
  }
  if (g.tracks_compared > 0) {
    for (int a = 0; a < 3; ++a) g.per_axis[a] = static_cast<double>(agree[a]) / g.tracks_compared;
    g.all_axes = static_cast<double>(agree_all) / g.tracks_compared;
  } else {
    g.per_axis = {{kNaN, kNaN, kNaN}};
    g.all_axes = kNaN;
  }
  g.chance_per_axis = n_imus > 0 ? 1.0 / n_imus : kNaN;
}

}  // namespace

ExperimentSummary ComputeSummary(const std::vector<TrackScores>& tracks, const SummaryOptions& options) {
  if (options.bootstrap < 1) throw std::invalid_argument("ComputeSummary: bootstrap must be >= 1");
  if (!(options.alpha > 0.0 && options.alpha < 1.0)) {
    throw std::invalid_argument("ComputeSummary: alpha outside (0, 1)");
  }
  ExperimentSummary s;
  s.options = options;
  s.tracks_total = static_cast<int>(tracks.size());
  const std::vector<const TrackScores*> inc = IncludedTracks(tracks, &s);
  s.tracks_included = static_cast<int>(inc.size());
  if (inc.empty()) {
    throw std::invalid_argument("ComputeSummary: no included track (" + std::to_string(s.tracks_total) +
                                " tracks, all excluded)");
  }
  const std::vector<double>& grid = CommonHorizonGrid(inc, options.horizon_tol_s);
  std::set<std::string> present;
  for (const TrackScores* t : inc) {
    for (const auto& kv : t->angle_rad) present.insert(kv.first);
  }
  if (!present.count(options.baseline)) {
    throw std::invalid_argument("ComputeSummary: baseline method '" + options.baseline + "' not in the scores");
  }
  if (s.options.tested.empty()) s.options.tested = AutoTested(present, options.baseline);
  const std::vector<std::string> methods = SummarizedMethods(present, options.baseline, s.options.tested);
  CheckScores(inc, methods, grid);

  const HorizonChoice chosen = ChooseHorizons(grid, options, &s);
  for (const auto& m : methods) s.methods.push_back(SummarizeMethod(m, inc, grid, chosen, options));
  for (auto& ms : s.methods) {
    if (!ms.is_baseline) ms.headline = Headline(ms, s);
  }
  if (options.versus_best_baseline) CompareWithBestBaseline(tracks, &s);
  CountAxisChoices(inc, ImuCount(present, inc), &s);
  if (static_cast<double>(s.excluded.size()) > kMaxExcludedShare * s.tracks_total)
    WithholdVerdict(
        &s, "most tracks excluded: " + std::to_string(s.excluded.size()) + " of " + std::to_string(s.tracks_total));
  return s;
}

void WithholdVerdict(ExperimentSummary* s, const std::string& reason) {
  s->verdict_withheld.push_back(reason);
  std::string all;
  for (const auto& r : s->verdict_withheld) all += (all.empty() ? "" : "; ") + r;
  for (std::vector<MethodSummary>* list : {&s->methods, &s->versus_best})
    for (auto& m : *list) {
      if (m.is_baseline) continue;
      m.better_up_to_s = kNaN;
      for (auto& h : m.horizons)
        if (h.tested) h.verdict = kVerdictWithheld;
      m.headline = m.method + ": no verdict: " + all;
    }
}

int ChooseTypicalTrack(const std::vector<TrackScores>& tracks, const std::string& method, const std::string& baseline,
                       double horizon_s) {
  std::vector<std::pair<double, int>> ratio;
  for (const auto& t : tracks) {
    if (t.excluded) continue;
    auto im = t.angle_rad.find(method), ib = t.angle_rad.find(baseline);
    if (im == t.angle_rad.end() || ib == t.angle_rad.end()) continue;
    for (size_t k = 0; k < t.horizons_s.size(); ++k) {
      if (std::abs(t.horizons_s[k] - horizon_s) > 1e-9 || k >= im->second.size() || k >= ib->second.size() ||
          !(ib->second[k] > 0.0)) {
        continue;
      }
      ratio.emplace_back(im->second[k] / ib->second[k], t.track);
      break;
    }
  }
  if (ratio.empty()) {
    throw std::invalid_argument("ChooseTypicalTrack: no included track has '" + method + "' and '" + baseline +
                                "' at " + FormatSeconds(horizon_s) + " s");
  }
  std::sort(ratio.begin(), ratio.end());
  return ratio[(ratio.size() - 1) / 2].second;
}

}  // namespace bacsim::results
