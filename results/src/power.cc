#include "bacsim/results/power.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"
#include "bacsim/core/number_text.h"
#include "bacsim/core/seed.h"

namespace bacsim::results {
namespace fs = std::filesystem;

namespace {
std::string Num(double v) { return core::ExactNumber(v); }
}  // namespace

namespace {

// The options EstimatePower refuses.
void CheckPowerOptions(const PowerOptions& o) {
  if (!(o.effect_pct > 0.0 && o.effect_pct <= 100.0))
    throw std::invalid_argument("--effect: must be a percentage in (0, 100], got " + Num(o.effect_pct));
  if (!(o.power > 0.0 && o.power < 1.0)) throw std::invalid_argument("--power: must be in (0, 1), got " + Num(o.power));
  if (o.resamples < 10) throw std::invalid_argument("--resamples: must be >= 10, got " + std::to_string(o.resamples));
}

// The pilot's included tracks.
std::vector<const TrackScores*> IncludedTracks(const std::vector<TrackScores>& pilot) {
  std::vector<const TrackScores*> inc;
  for (const auto& t : pilot)
    if (!t.excluded) inc.push_back(&t);
  return inc;
}

// Per track of inc, the method's error at grid index k (horizon h) scaled by c so that its
// improvement over the baseline is the hypothesised effect_pct, minus the baseline's:
// 1 - c mean(e_m) / mean(e_b) = E / 100.
std::vector<double> ShiftedDifferences(const std::vector<const TrackScores*>& inc, const std::string& method,
                                       const std::string& baseline, size_t k, double h, double effect_pct) {
  const int m = static_cast<int>(inc.size());
  double mean_m = 0.0, mean_b = 0.0;
  for (int i = 0; i < m; ++i) {
    mean_m += inc[i]->angle_rad.at(method)[k] / m;
    mean_b += inc[i]->angle_rad.at(baseline)[k] / m;
  }
  if (!(mean_m > 0.0 && mean_b > 0.0))
    throw std::invalid_argument("the pilot's mean error of " + method + " or " + baseline + " at " + Num(h) +
                                " s is zero: no improvement in percent is defined there");
  const double c = (1.0 - effect_pct / 100.0) * mean_b / mean_m;
  std::vector<double> d(m);
  for (int i = 0; i < m; ++i) d[i] = c * inc[i]->angle_rad.at(method)[k] - inc[i]->angle_rad.at(baseline)[k];
  return d;
}

// Horizon h of the pilot: the share of the shifted differences d's Walsh averages below zero, the
// method's improvement in the pilot (ms).
PowerHorizon PilotHorizon(double h, const std::vector<double>& d, const MethodSummary& ms) {
  PowerHorizon ph;
  const int m = static_cast<int>(d.size());
  long long below = 0, pairs = 0;  // Walsh averages (d'_i + d'_j) / 2, i <= j, below zero
  for (int a = 0; a < m; ++a)
    for (int b = a; b < m; ++b, ++pairs) below += d[a] + d[b] < 0.0;
  ph.walsh_below_zero = static_cast<double>(below) / static_cast<double>(pairs);
  ph.horizon_s = h;
  for (const auto& hs : ms.horizons)
    if (hs.horizon_s == h) ph.pilot_improvement_pct = hs.improvement_pct;
  return ph;
}

// The power at every horizon of n tracks resampled from the shifted differences d
// ([horizon][track]): the share of o.resamples resamples whose Holm-adjusted test calls the method
// better; each n computed once.
class ResampledPower {
 public:
  ResampledPower(const std::vector<std::vector<double>>& d, const PowerOptions& o, double alpha)
      : d_(d), o_(o), alpha_(alpha) {}

  const std::vector<double>& At(int n) {
    auto it = cache_.find(n);
    if (it != cache_.end()) return it->second;
    const size_t H = d_.size();
    const int m = static_cast<int>(d_.front().size());
    const auto idx = ResampleIndices(m, n, o_.resamples, core::DeriveSeed(o_.seed, {static_cast<uint64_t>(n)}));
    std::vector<int> better(H, 0);
    std::vector<double> x(n), p(H);
    std::vector<WilcoxonResult> w(H);
    for (const auto& row : idx) {
      for (size_t j = 0; j < H; ++j) {
        for (int i = 0; i < n; ++i) x[i] = d_[j][row[i]];
        w[j] = WilcoxonSignedRank(x);
        p[j] = w[j].p_two_sided;
      }
      const std::vector<double> adj = HolmAdjust(p);
      for (size_t j = 0; j < H; ++j)
        better[j] += std::string(HorizonVerdict(w[j], adj[j], n, static_cast<int>(H), alpha_)) == kVerdictBetter;
    }
    std::vector<double> pw(H);
    for (size_t j = 0; j < H; ++j) pw[j] = static_cast<double>(better[j]) / o_.resamples;
    return cache_.emplace(n, pw).first->second;
  }
  // Every n computed, in increasing order.
  const std::map<int, std::vector<double>>& Evaluated() const { return cache_; }

 private:
  const std::vector<std::vector<double>>& d_;
  const PowerOptions& o_;
  double alpha_;
  std::map<int, std::vector<double>> cache_;
};

// Horizon j's ph with the fewest tracks (from n_min, at most o.max_tracks) whose power reaches
// o.power, found by doubling then bisection; tracks 0 when even o.max_tracks do not.
PowerHorizon FewestTracks(PowerHorizon ph, size_t j, int n_min, const PowerOptions& o, ResampledPower* power) {
  const auto se = [&](double p) { return std::sqrt(p * (1.0 - p) / o.resamples); };
  int lo = n_min - 1, n = n_min;
  while (power->At(n)[j] < o.power && n < o.max_tracks) {
    lo = n;
    n = static_cast<int>(std::min<long long>(2LL * n, o.max_tracks));
  }
  if (power->At(n)[j] < o.power) {
    ph.tracks = 0;
    ph.power_at = power->At(n)[j];
    ph.power_se = se(ph.power_at);
    return ph;
  }
  int hi = n;
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (power->At(mid)[j] >= o.power ? hi : lo) = mid;
  }
  ph.tracks = hi;
  ph.power_at = power->At(hi)[j];
  ph.power_se = se(ph.power_at);
  ph.power_below = hi > n_min ? power->At(hi - 1)[j] : 0.0;
  return ph;
}

}  // namespace

PowerResult EstimatePower(const std::vector<TrackScores>& pilot, const PowerOptions& o) {
  CheckPowerOptions(o);
  SummaryOptions so = o.summary;
  so.tested = {o.method};
  so.bootstrap = 1;  // only the horizons and the pilot's improvement are used
  so.sequential = SequentialInfo{};
  const ExperimentSummary s = ComputeSummary(pilot, so);
  const MethodSummary* ms = s.Find(o.method);
  if (!ms) throw std::invalid_argument("method '" + o.method + "' is not in the pilot run");
  const std::vector<const TrackScores*> inc = IncludedTracks(pilot);
  const int m = static_cast<int>(inc.size());
  if (m < 2)
    throw std::invalid_argument("the pilot run has " + std::to_string(m) + " included tracks; at least 2 are needed");
  const std::vector<double>& grid = inc.front()->horizons_s;
  const double alpha = so.alpha;

  PowerResult r;
  r.options = o;
  r.pilot_tracks = m;
  const size_t H = s.test_horizons_s.size();
  if (H == 0) throw std::invalid_argument("no tested horizon on the pilot's horizon grid");
  std::vector<std::vector<double>> d(H);  // shifted differences [horizon][track]
  for (size_t j = 0; j < H; ++j) {
    const double h = s.test_horizons_s[j];
    const size_t k = static_cast<size_t>(std::find(grid.begin(), grid.end(), h) - grid.begin());
    d[j] = ShiftedDifferences(inc, o.method, so.baseline, k, h, o.effect_pct);
    r.horizons.push_back(PilotHorizon(h, d[j], *ms));
  }

  int n_min = 2;
  while (TooFewForVerdict(n_min, static_cast<int>(H), alpha)) ++n_min;
  if (o.max_tracks < n_min)
    throw std::invalid_argument("--max-tracks: " + std::to_string(o.max_tracks) + " is below the " +
                                std::to_string(n_min) + " tracks any verdict needs over " + std::to_string(H) +
                                " horizons");
  ResampledPower power(d, o, alpha);
  for (size_t j = 0; j < H; ++j) r.horizons[j] = FewestTracks(r.horizons[j], j, n_min, o, &power);
  for (const auto& [n, pw] : power.Evaluated()) r.evaluated.emplace_back(n, pw);
  return r;
}

void WritePowerJson(const std::string& path, const PowerResult& r) {
  using core::Json;
  const PowerOptions& o = r.options;
  Json j;
  j["format"] = "bacsim-power";
  j["format_version"] = 1;
  j["method"] = o.method;
  j["baseline"] = o.summary.baseline;
  j["effect_pct"] = o.effect_pct;
  j["power"] = o.power;
  j["alpha"] = o.summary.alpha;
  j["resamples"] = o.resamples;
  j["seed"] = std::to_string(o.seed);
  j["max_tracks"] = o.max_tracks;
  j["pilot_tracks"] = r.pilot_tracks;
  j["procedure"] =
      "the pilot's method errors scaled so that its improvement over the baseline is effect_pct, "
      "the paired differences of n tracks resampled with replacement, the summary's Wilcoxon signed-rank "
      "tests with Holm over the tested horizons; power = share of resamples with the verdict 'better'";
  j["horizons"] = Json::array();
  for (const PowerHorizon& h : r.horizons) {
    j["horizons"].push_back({{"horizon_s", h.horizon_s},
                             {"pilot_improvement_pct", h.pilot_improvement_pct},
                             {"walsh_below_zero", h.walsh_below_zero},
                             {"tracks", h.tracks > 0 ? Json(h.tracks) : Json(nullptr)},
                             {"power_at_tracks", h.power_at},
                             {"power_se", h.power_se},
                             {"power_below", h.power_below}});
  }
  j["evaluated"] = Json::array();
  for (const auto& [n, power] : r.evaluated) j["evaluated"].push_back({{"tracks", n}, {"power", power}});
  // One horizon, one evaluated size per line.
  const core::JsonStyle style = {0, {}, {"horizons", "evaluated"}, {}, {"horizons", "evaluated"}};
  core::WriteJsonFile(path, j, style);
}

PowerResult PowerOfRun(const std::string& dir, const PowerOptions& options) {
  if (!fs::exists(fs::path(dir) / "tracks.csv"))
    throw std::invalid_argument("run folder " + dir + " holds no tracks.csv: finish the run, or `bacsim summarize " +
                                dir + "`, first");
  const PowerResult r = EstimatePower(ReadResultFolder(dir), options);
  WritePowerJson((fs::path(dir) / "power.json").string(), r);
  return r;
}

}  // namespace bacsim::results
