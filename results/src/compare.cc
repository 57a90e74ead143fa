#include "bacsim/core/number_text.h"
#include "bacsim/results/compare.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/text_io.h"

namespace bacsim::results {
using core::Fnv1a64;
using core::ReadTextFile;
using core::WriteAtomically;
namespace {
namespace fs = std::filesystem;

void Flatten(const YAML::Node& node, const std::string& path, std::map<std::string, std::string>* out) {
  if (node.IsMap()) {
    for (const auto& kv : node) Flatten(kv.second, (path.empty() ? "" : path + ".") + kv.first.as<std::string>(), out);
  } else if (node.IsSequence()) {
    if (node.size() == 0) (*out)[path] = "[]";
    for (size_t i = 0; i < node.size(); ++i) Flatten(node[i], path + "[" + std::to_string(i) + "]", out);
  } else if (node.IsScalar()) {
    (*out)[path] = node.Scalar();
  } else {
    (*out)[path] = "~";
  }
}

bool AllowedToDiffer(const std::string& key) {
  static const std::set<std::string> kAllowed = {"name",
                                                 "description",
                                                 "protocol.bac_window",
                                                 "protocol.max_condition",
                                                 "protocol.criterion",
                                                 "protocol.bac2_imus",
                                                 "protocol.stage_a",
                                                 "protocol.rate_hold",
                                                 "protocol.calibration_s",
                                                 "protocol.reference_weighting"};
  return kAllowed.count(key) > 0;
}

std::string Fmt(double v, int prec = 3) { return core::ReadableNumber(v, prec); }

// Index of the grid horizon nearest h within half the local spacing, or -1.
int NearestHorizon(const std::vector<double>& grid, double h) {
  int best = -1;
  for (size_t k = 0; k < grid.size(); ++k)
    if (best < 0 || std::abs(grid[k] - h) < std::abs(grid[best] - h)) best = static_cast<int>(k);
  if (best < 0) return -1;
  double spacing = 0.0;
  if (best > 0) spacing = grid[best] - grid[best - 1];
  if (best + 1 < static_cast<int>(grid.size())) spacing = std::max(spacing, grid[best + 1] - grid[best]);
  return std::abs(grid[best] - h) <= 0.5 * spacing + 1e-9 ? best : -1;
}

uint64_t MethodSeed(uint64_t seed, const std::string& method) { return seed ^ Fnv1a64(method); }

}  // namespace

std::vector<std::string> TruthDifferences(const std::string& resolved_a, const std::string& resolved_b,
                                          std::vector<std::string>* notes) {
  std::map<std::string, std::string> a, b;
  Flatten(YAML::Load(resolved_a), "", &a);
  Flatten(YAML::Load(resolved_b), "", &b);
  std::set<std::string> keys;
  for (const auto& kv : a) keys.insert(kv.first);
  for (const auto& kv : b) keys.insert(kv.first);
  std::vector<std::string> diff;
  for (const auto& k : keys) {
    const auto ia = a.find(k), ib = b.find(k);
    const std::string va = ia == a.end() ? "(absent)" : ia->second;
    const std::string vb = ib == b.end() ? "(absent)" : ib->second;
    if (va == vb) continue;
    const std::string line = k + ": " + va + " vs " + vb;
    if (AllowedToDiffer(k)) {
      if (notes) notes->push_back(line);
    } else {
      diff.push_back(line);
    }
  }
  return diff;
}

namespace {
using TrackPairs = std::vector<std::pair<const TrackScores*, const TrackScores*>>;

// The tracks of A and B paired by number (both runs must hold the same tracks), those excluded
// in either left out; their numbers into r->tracks.
TrackPairs PairTracks(const std::vector<TrackScores>& a, const std::vector<TrackScores>& b, CompareResult* r) {
  std::map<int, const TrackScores*> ma, mb;
  for (const auto& t : a) ma[t.track] = &t;
  for (const auto& t : b) mb[t.track] = &t;
  std::vector<int> only_a, only_b;
  for (const auto& [k, t] : ma)
    if (!mb.count(k)) only_a.push_back(k);
  for (const auto& [k, t] : mb)
    if (!ma.count(k)) only_b.push_back(k);
  if (!only_a.empty() || !only_b.empty()) {
    std::ostringstream os;
    os << "the runs do not share their tracks: " << ma.size() << " tracks in A, " << mb.size() << " in B";
    if (!only_a.empty()) os << "; only in A: track " << only_a.front() << (only_a.size() > 1 ? " and others" : "");
    if (!only_b.empty()) os << "; only in B: track " << only_b.front() << (only_b.size() > 1 ? " and others" : "");
    throw std::invalid_argument(os.str());
  }
  TrackPairs pairs;
  for (const auto& [k, ta] : ma) {
    const TrackScores* tb = mb.at(k);
    if (ta->excluded || tb->excluded) continue;
    pairs.emplace_back(ta, tb);
    r->tracks.push_back(k);
  }
  if (pairs.empty()) throw std::invalid_argument("no track is included in both runs");
  return pairs;
}

// The compared horizons both grids hold: (index in A, index in B).
std::vector<std::pair<int, int>> SharedHorizons(const TrackPairs& pairs, const CompareOptions& options) {
  const std::vector<double>& grid_a = pairs.front().first->horizons_s;
  const std::vector<double>& grid_b = pairs.front().second->horizons_s;
  std::vector<std::pair<int, int>> hk;
  for (double h : options.horizons_s) {
    const int ka = NearestHorizon(grid_a, h), kb = NearestHorizon(grid_b, h);
    if (ka >= 0 && kb >= 0 && std::abs(grid_a[ka] - grid_b[kb]) < 1e-6) hk.emplace_back(ka, kb);
  }
  if (hk.empty()) throw std::invalid_argument("the runs share none of the compared horizons");
  return hk;
}

// Method m at horizon (ka, kb): the mean errors, the signed-rank test of B - A and the bootstrap
// interval of the change in percent.
CompareCell CompareAtHorizon(const TrackPairs& pairs, const std::string& m, int ka, int kb,
                             const std::vector<std::vector<int>>& resamples, const CompareOptions& options) {
  const int n = static_cast<int>(pairs.size());
  CompareCell c;
  c.horizon_s = pairs.front().first->horizons_s[ka];
  c.n = n;
  std::vector<double> ea(n), eb(n), d(n);
  for (int i = 0; i < n; ++i) {
    const auto& va = pairs[i].first->angle_rad.at(m);
    const auto& vb = pairs[i].second->angle_rad.at(m);
    if (ka >= static_cast<int>(va.size()) || kb >= static_cast<int>(vb.size()))
      throw std::invalid_argument("method '" + m + "' lacks horizon " + Fmt(c.horizon_s) + " s on track " +
                                  std::to_string(pairs[i].first->track));
    ea[i] = va[ka];
    eb[i] = vb[kb];
    d[i] = eb[i] - ea[i];
    c.mean_a_rad += ea[i] / n;
    c.mean_b_rad += eb[i] / n;
  }
  c.wilcoxon = WilcoxonSignedRank(d);
  c.change_pct = BootstrapCi(
      [&](const std::vector<int>& idx) {
        double sa = 0.0, sb = 0.0;
        for (int i : idx) sa += ea[i], sb += eb[i];
        return sa > 0.0 ? 100.0 * (sb / sa - 1.0) : std::nan("");
      },
      n, resamples, options.ci_level, CiMethod::kBca);
  return c;
}

// Holm-adjusts the method's p values over its horizons and gives each cell its verdict; true when
// B is worse at some horizon.
bool JudgeCells(const std::vector<double>& p, const CompareOptions& options, CompareMethod* cm) {
  const auto adj = HolmAdjust(p);
  bool worse = false;
  for (size_t j = 0; j < cm->cells.size(); ++j) {
    CompareCell& c = cm->cells[j];
    c.p_holm = adj[j];
    const double null_mean = c.wilcoxon.n * (c.wilcoxon.n + 1.0) / 4.0;
    if (c.wilcoxon.n == 0) {
      c.verdict = kVerdictIdentical;
    } else if (TooFewForVerdict(c.n, static_cast<int>(cm->cells.size()), options.alpha)) {
      c.verdict = kVerdictTooFew;
    } else if (adj[j] < options.alpha && c.wilcoxon.w_plus > null_mean) {
      c.verdict = kVerdictWorse;
      worse = true;
    } else if (adj[j] < options.alpha && c.wilcoxon.w_plus < null_mean) {
      c.verdict = kVerdictBetter;
    } else {
      c.verdict = kVerdictNone;
    }
  }
  return worse;
}

}  // namespace

CompareResult CompareTracks(const std::vector<TrackScores>& a, const std::vector<TrackScores>& b,
                            const CompareOptions& options) {
  CompareResult r;
  const TrackPairs pairs = PairTracks(a, b, &r);
  std::set<std::string> ms_a, ms_b;
  for (const auto& [ta, tb] : pairs) {
    for (const auto& kv : ta->angle_rad) ms_a.insert(kv.first);
    for (const auto& kv : tb->angle_rad) ms_b.insert(kv.first);
  }
  for (const auto& m : ms_a)
    if (!ms_b.count(m)) r.only_in_a.push_back(m);
  for (const auto& m : ms_b)
    if (!ms_a.count(m)) r.only_in_b.push_back(m);
  const std::vector<std::pair<int, int>> hk = SharedHorizons(pairs, options);
  const int n = static_cast<int>(pairs.size());
  for (const auto& m : ms_a) {
    if (!ms_b.count(m)) continue;
    CompareMethod cm;
    cm.method = m;
    const auto resamples = BootstrapIndices(n, options.bootstrap, MethodSeed(options.seed, m));
    std::vector<double> p;
    for (const auto& [ka, kb] : hk) {
      cm.cells.push_back(CompareAtHorizon(pairs, m, ka, kb, resamples, options));
      p.push_back(cm.cells.back().wilcoxon.p_two_sided);
    }
    if (JudgeCells(p, options, &cm)) r.worse.push_back(m);
    r.methods.push_back(std::move(cm));
  }
  return r;
}

namespace {
// A folder compare can read: its resolved scenario and its tracks' table.
void RequireRunFolder(const std::string& dir) {
  std::error_code ec;
  for (const char* file : {"scenario.resolved.yaml", "tracks.csv"}) {
    if (fs::exists(fs::path(dir) / file, ec)) continue;
    throw std::invalid_argument(dir + " is not a bacsim run folder (no " + file +
                                (std::string(file) == "tracks.csv" && fs::exists(fs::path(dir) / "run.json", ec)
                                     ? "; a run whose tracks are not summarised yet: bacsim summarize " + dir
                                     : "") +
                                ")");
  }
}
}  // namespace

CompareResult CompareRuns(const std::string& run_a, const std::string& run_b, const CompareOptions& options) {
  RequireRunFolder(run_a);
  RequireRunFolder(run_b);
  const std::string ya = (fs::path(run_a) / "scenario.resolved.yaml").string();
  const std::string yb = (fs::path(run_b) / "scenario.resolved.yaml").string();
  std::vector<std::string> notes;
  const auto diff = TruthDifferences(ReadTextFile(ya), ReadTextFile(yb), &notes);
  if (!diff.empty()) {
    std::string msg = "compare: the runs do not share their truth (" + ya + " vs " + yb + "):";
    const size_t shown = std::min<size_t>(diff.size(), 12);
    for (size_t i = 0; i < shown; ++i) msg += "\n  " + diff[i];
    if (diff.size() > shown) msg += "\n  ... and " + std::to_string(diff.size() - shown) + " more keys";
    throw std::invalid_argument(msg);
  }
  CompareResult r;
  try {
    r = CompareTracks(ReadResultFolder(run_a), ReadResultFolder(run_b), options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("compare " + run_a + " " + run_b + ": " + e.what());
  }
  r.notes = notes;
  return r;
}

std::string FormatCompare(const CompareResult& r, const std::string& run_a, const std::string& run_b) {
  std::ostringstream os;
  os << "A = " << run_a << "\nB = " << run_b << "\n"
     << r.tracks.size()
     << " paired tracks; change = 100 (mean err B / mean err A - 1) [%], positive = B worse; paired Wilcoxon "
        "signed-rank, Holm over each method's horizons\n";
  for (const auto& n : r.notes) os << "differs (allowed): " << n << "\n";
  for (const auto& m : r.only_in_a) os << "only in A: " << m << "\n";
  for (const auto& m : r.only_in_b) os << "only in B: " << m << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-14s %6s %11s %11s %26s %9s  %s\n", "method", "h [s]", "A [mrad]", "B [mrad]",
                "change [%] (95% CI)", "p_holm", "verdict (B vs A)");
  os << line;
  for (const auto& m : r.methods)
    for (const auto& c : m.cells) {
      char ci[64];
      std::snprintf(ci, sizeof ci, "%+.1f [%+.1f, %+.1f]", c.change_pct.estimate, c.change_pct.lo, c.change_pct.hi);
      std::snprintf(line, sizeof line, "%-14s %6.3g %11.4f %11.4f %26s %9.3g  %s\n", m.method.c_str(), c.horizon_s,
                    1e3 * c.mean_a_rad, 1e3 * c.mean_b_rad, ci, c.p_holm, c.verdict.c_str());
      os << line;
    }
  return os.str();
}

}  // namespace bacsim::results
