#include "bacsim/results/sequential.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/core/number_text.h"

namespace bacsim::results {
namespace fs = std::filesystem;

namespace {
constexpr const char* kFile = "sequential.json";

std::string Num(double v) { return core::ExactNumber(v); }
}  // namespace

std::string ToString(Spending s) { return s == Spending::kPocock ? "pocock" : "obrien-fleming"; }

void ValidatePlan(const SequentialPlan& plan) {
  if (plan.look_every < 1)
    throw std::invalid_argument("--look-every: must be >= 1 track, got " + std::to_string(plan.look_every));
  if (plan.max_tracks < 1)
    throw std::invalid_argument("--max-tracks: must be >= 1 track, got " + std::to_string(plan.max_tracks));
  if (!(plan.alpha > 0.0 && plan.alpha < 1.0))
    throw std::invalid_argument("sequential alpha must be in (0, 1), got " + Num(plan.alpha));
  if (plan.method.empty()) throw std::invalid_argument("sequential plan: no method to test");
}

double SpentAlpha(Spending spending, double alpha, double t) {
  if (!(t > 0.0)) return 0.0;
  if (t >= 1.0) return alpha;
  if (spending == Spending::kPocock) return alpha * std::log(1.0 + (std::exp(1.0) - 1.0) * t);
  return 2.0 - 2.0 * NormalCdf(NormalQuantile(1.0 - 0.5 * alpha) / std::sqrt(t));
}

std::vector<int> LookTracks(const SequentialPlan& plan) {
  ValidatePlan(plan);
  std::vector<int> n;
  for (long long k = plan.look_every; k < plan.max_tracks; k += plan.look_every) n.push_back(static_cast<int>(k));
  n.push_back(plan.max_tracks);
  return n;
}

double LookAlpha(const SequentialPlan& plan, int look, SequentialInfo* info) {
  const std::vector<int> n = LookTracks(plan);
  if (look < 1 || look > static_cast<int>(n.size()))
    throw std::invalid_argument("LookAlpha: look " + std::to_string(look) + " outside 1.." + std::to_string(n.size()));
  const auto spent = [&](int k) {  // after look k (0 = none)
    if (k == 0) return 0.0;
    if (k == static_cast<int>(n.size())) return plan.alpha;
    return SpentAlpha(plan.spending, plan.alpha, static_cast<double>(n[k - 1]) / plan.max_tracks);
  };
  const double a = spent(look) - spent(look - 1);
  if (info) {
    info->look = look;
    info->max_looks = static_cast<int>(n.size());
    info->max_tracks = plan.max_tracks;
    info->alpha_total = plan.alpha;
    info->alpha_spent = spent(look);
    info->spending = ToString(plan.spending);
  }
  return a;
}

bool ReachedVerdict(const ExperimentSummary& s, const std::string& method) {
  const MethodSummary* m = s.Find(method);
  if (!m) throw std::invalid_argument("sequential test: method '" + method + "' is not in the run's scores");
  for (const auto& h : m->horizons)
    if (h.tested && (h.verdict == kVerdictBetter || h.verdict == kVerdictWorse)) return true;
  return false;
}

SequentialOutcome RunSequential(const std::vector<TrackScores>& tracks, const SequentialPlan& plan,
                                const SummaryOptions& base) {
  const std::vector<int> n = LookTracks(plan);
  if (static_cast<int>(tracks.size()) < plan.max_tracks)
    throw std::invalid_argument("RunSequential: " + std::to_string(tracks.size()) + " tracks for a plan of " +
                                std::to_string(plan.max_tracks));
  SequentialOutcome out;
  for (size_t k = 0; k < n.size(); ++k) {
    SummaryOptions opt = base;
    opt.alpha = LookAlpha(plan, static_cast<int>(k + 1), &opt.sequential);
    out.last = ComputeSummary(std::vector<TrackScores>(tracks.begin(), tracks.begin() + n[k]), opt);
    out.looks = static_cast<int>(k + 1);
    out.tracks_used = n[k];
    if (ReachedVerdict(out.last, plan.method)) {
      out.stop_look = out.looks;
      break;
    }
  }
  return out;
}

int SequentialState::NextLookTracks() const {
  if (stopped) return 0;
  const std::vector<int> n = LookTracks(plan);
  return looks.size() < n.size() ? n[looks.size()] : 0;
}

void WriteSequentialState(const std::string& dir, const SequentialState& st) {
  using core::Json;
  Json j;
  j["format"] = "bacsim-sequential";
  j["format_version"] = 1;
  j["procedure"] = "alpha spending (Lan & DeMets 1983, " + ToString(st.plan.spending) +
                   " type); each look's Holm-adjusted Wilcoxon tests at the alpha it spends, looks combined by "
                   "Bonferroni: overall false-verdict rate <= alpha";
  Json& plan = j["plan"];
  plan["method"] = st.plan.method;
  plan["alpha"] = st.plan.alpha;
  plan["look_every"] = st.plan.look_every;
  plan["max_tracks"] = st.plan.max_tracks;
  plan["spending"] = ToString(st.plan.spending);
  plan["look_tracks"] = LookTracks(st.plan);
  j["looks"] = Json::array();
  for (const LookRecord& r : st.looks) {
    SequentialInfo info;
    const double a = LookAlpha(st.plan, r.look, &info);  // from the plan, never from the file's digits
    j["looks"].push_back({{"look", r.look},
                          {"tracks", r.tracks},
                          {"tracks_included", r.tracks_included},
                          {"alpha_look", a},
                          {"alpha_spent", info.alpha_spent},
                          {"verdict", r.verdict},
                          {"withheld", r.withheld},
                          {"headline", r.headline}});
  }
  j["stopped"] = st.stopped;
  j["stop_reason"] = st.stop_reason;
  // One look per line, its reasons and headline on lines of their own.
  const core::JsonStyle style = {0, {}, {"looks"}, {"withheld", "headline"}, {}};
  core::WriteJsonFile((fs::path(dir) / kFile).string(), j, style);
}

namespace {

// The plan of a sequential.json.
SequentialPlan ReadPlan(const core::JsonFields& p) {
  SequentialPlan plan;
  plan.method = p.String("method");
  plan.alpha = p.Number("alpha");
  plan.look_every = static_cast<int>(p.Integer("look_every"));
  plan.max_tracks = static_cast<int>(p.Integer("max_tracks"));
  const std::string sp = p.String("spending");
  bool known = false;
  for (Spending s : kAllSpendings)
    if (sp == ToString(s)) plan.spending = s, known = true;
  if (!known) p.Fail("spending", "unknown spending '" + sp + "'");
  return plan;
}

}  // namespace

std::optional<SequentialState> ReadSequentialState(const std::string& dir) {
  const std::string path = (fs::path(dir) / kFile).string();
  if (!fs::exists(path)) return std::nullopt;
  SequentialState st;
  const core::Json doc = core::ReadJsonFile(path);
  const core::JsonFields y(doc, path);
  if (!y.Has("format") || !y.At("format").is_string() || y.String("format") != "bacsim-sequential")
    y.Fail("format", "not a bacsim-sequential file");
  st.plan = ReadPlan(y.Object("plan"));
  try {
    ValidatePlan(st.plan);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": malformed sequential state: " + e.what());
  }
  for (const core::JsonFields& l : y.Objects("looks")) {
    LookRecord r;
    r.look = static_cast<int>(l.Integer("look"));
    r.tracks = static_cast<int>(l.Integer("tracks"));
    r.tracks_included = static_cast<int>(l.Integer("tracks_included"));
    r.alpha_look = l.Number("alpha_look");
    r.alpha_spent = l.Number("alpha_spent");
    r.verdict = l.Bool("verdict");
    r.withheld = l.Strings("withheld");
    r.headline = l.String("headline");
    if (r.look != static_cast<int>(st.looks.size()) + 1)
      l.Fail("look", "look " + std::to_string(r.look) + " out of order");
    st.looks.push_back(std::move(r));
  }
  st.stopped = y.Bool("stopped");
  st.stop_reason = y.String("stop_reason");
  return st;
}

SequentialState OpenSequential(const std::string& dir, const SequentialPlan& plan) {
  ValidatePlan(plan);
  std::optional<SequentialState> st = ReadSequentialState(dir);
  if (!st) {
    SequentialState fresh;
    fresh.plan = plan;
    return fresh;
  }
  const SequentialPlan& was = st->plan;
  const auto differs = [&](const std::string& option, const std::string& then, const std::string& now) {
    throw std::invalid_argument(option + ": " + dir + " holds a sequential run with " + option + " " + then + ", not " +
                                now + "; resume it with the same options or use a new --out");
  };
  if (was.look_every != plan.look_every)
    differs("--look-every", std::to_string(was.look_every), std::to_string(plan.look_every));
  if (was.max_tracks != plan.max_tracks)
    differs("--max-tracks", std::to_string(was.max_tracks), std::to_string(plan.max_tracks));
  if (was.spending != plan.spending) differs("--spending", ToString(was.spending), ToString(plan.spending));
  if (was.method != plan.method) differs("the tested method", was.method, plan.method);
  if (was.alpha != plan.alpha) differs("alpha", Num(was.alpha), Num(plan.alpha));
  return *st;
}

SummarizeResult TakeLook(const std::string& dir, SequentialState* st) {
  const std::vector<int> n = LookTracks(st->plan);
  const bool redo = st->stopped;
  if (redo && st->looks.empty()) throw std::runtime_error(dir + ": " + kFile + " is stopped without a look");
  const int look = redo ? static_cast<int>(st->looks.size()) : static_cast<int>(st->looks.size()) + 1;
  if (look > static_cast<int>(n.size()))
    throw std::runtime_error(dir + ": " + kFile + " holds more looks than its plan has");
  std::vector<int> missing;
  for (int k : RunFolder::Existing(dir).MissingTracks())
    if (k < n[look - 1]) missing.push_back(k);
  if (!missing.empty())
    throw std::invalid_argument("run folder " + dir + ": look " + std::to_string(look) +
                                " of the sequential run needs tracks 0.." + std::to_string(n[look - 1] - 1) + ", " +
                                std::to_string(missing.size()) + " missing: " + TrackList(missing) +
                                "; finish them (rerun the shards, or `bacsim run ... "
                                "--until-verdict --resume` with the run's options) first");
  SummarizeOptions so;
  so.track_limit = n[look - 1];
  so.alpha = LookAlpha(st->plan, look, &so.sequential);
  SummarizeResult r = SummarizeRun(dir, so);
  if (redo) return r;
  LookRecord rec;
  rec.look = look;
  rec.tracks = n[look - 1];
  rec.tracks_included = r.summary.tracks_included;
  rec.alpha_look = so.alpha;
  rec.alpha_spent = so.sequential.alpha_spent;
  rec.verdict = ReachedVerdict(r.summary, st->plan.method);
  rec.withheld = r.summary.verdict_withheld;
  rec.headline = r.summary.Find(st->plan.method)->headline;
  st->looks.push_back(rec);
  if (rec.verdict) {
    st->stopped = true;
    st->stop_reason = "verdict at look " + std::to_string(look);
  } else if (!rec.withheld.empty()) {
    st->stopped = true;
    st->stop_reason = "verdict withheld at look " + std::to_string(look);
  } else if (look == static_cast<int>(n.size())) {
    st->stopped = true;
    st->stop_reason = "last look (" + std::to_string(n.back()) + " tracks) without a verdict";
  }
  WriteSequentialState(dir, *st);
  return r;
}

}  // namespace bacsim::results
