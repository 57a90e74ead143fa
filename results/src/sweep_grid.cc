#include "bacsim/results/sweep_grid.h"

#include <yaml-cpp/yaml.h>

#include <climits>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"
#include "bacsim/scenario/limits.h"
#include "bacsim/core/parallel_for.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/results/summarize.h"
#include "bacsim/core/number_text.h"
#include "bacsim/noise/imu_error_params.h"

namespace bacsim::results {
using core::ItemFn;
using core::ParallelFor;
namespace fs = std::filesystem;
using core::Fnv1a64;
using core::Json;
using core::ReadTextFile;
using core::WriteAtomically;

namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t at = s.find(sep, start);
    parts.push_back(s.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) return parts;
    start = at + 1;
  }
}

bool IsName(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// Shortest text that reads back to the same double; "nan" when not finite.
std::string Num(double v) { return core::ExactNumber(v); }

// "key=value,key=value" with characters a folder name should not hold replaced.
std::string PointLabel(const std::vector<SweepAxis>& axes, const std::vector<std::string>& values) {
  std::string label;
  for (size_t a = 0; a < axes.size(); ++a) {
    if (a) label += ",";
    label += axes[a].key + "=" + values[a];
  }
  for (char& c : label)
    if (c == '/' || c == '\\' || c == ' ' || c == ':' || c == '"' || c == '\'') c = '_';
  return label;
}

double ParseFactor(const std::string& v, const std::string& where) {
  const char* begin = v.c_str();
  char* end = nullptr;
  const double f = std::strtod(begin, &end);
  if (end == begin || *end != '\0' || !std::isfinite(f) || f < 0.0)
    throw std::invalid_argument(where + ": '" + std::string(kSystematicScaleKey) + "' value '" + v +
                                "' is not a finite number >= 0");
  return f;
}

bool IsReportHorizon(const ExperimentSummary& s, double h) {
  for (double r : s.report_horizons_s)
    if (std::abs(r - h) < 1e-9) return true;
  return false;
}

}  // namespace

SweepAxis ParseSweepAxis(const std::string& spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos) throw std::invalid_argument("--set '" + spec + "': expected KEY=V1,V2,... (no '=')");
  SweepAxis axis;
  axis.key = Trim(spec.substr(0, eq));
  if (axis.key.empty()) throw std::invalid_argument("--set '" + spec + "': the key before '=' is empty");
  for (const std::string& part : Split(axis.key, '.'))
    if (!IsName(part))
      throw std::invalid_argument("--set '" + spec + "': key '" + axis.key +
                                  "' is not a dotted path of names (e.g. protocol.bac_window)");
  const std::string first = Split(axis.key, '.').front();
  if (first == "imus" || first == "imu_defaults" || first == "base")
    throw std::invalid_argument("--set '" + spec + "': key '" + axis.key + "' cannot be swept ('" + first +
                                "' is not a section of single values); use systematic_scale or one "
                                "scenario file per value");
  const std::string list = spec.substr(eq + 1);
  if (Trim(list).empty()) throw std::invalid_argument("--set '" + spec + "': key '" + axis.key + "' has no values");
  for (const std::string& v : Split(list, ',')) {
    const std::string t = Trim(v);
    if (t.empty())
      throw std::invalid_argument("--set '" + spec + "': key '" + axis.key + "' has an empty value in '" + list + "'");
    axis.values.push_back(t);
  }
  return axis;
}

std::vector<std::vector<std::string>> CartesianProduct(const std::vector<SweepAxis>& axes) {
  std::vector<std::vector<std::string>> rows;
  if (axes.empty()) return rows;
  for (const auto& a : axes)
    if (a.values.empty()) return rows;
  std::vector<size_t> idx(axes.size(), 0);
  for (;;) {
    std::vector<std::string> row;
    for (size_t a = 0; a < axes.size(); ++a) row.push_back(axes[a].values[idx[a]]);
    rows.push_back(row);
    // Odometer: the last axis turns fastest.
    size_t a = axes.size();
    while (a > 0) {
      --a;
      if (++idx[a] < axes[a].values.size()) break;
      idx[a] = 0;
      if (a == 0) return rows;
    }
  }
}

void ScaleSystematicErrors(scenario::Scenario* scenario, double factor) {
  if (!std::isfinite(factor) || factor < 0.0)
    throw std::invalid_argument(std::string(kSystematicScaleKey) + ": factor " + Num(factor) +
                                " is not a finite number >= 0");
  for (scenario::ScenarioImu& imu : scenario->imus) {
    noise::ImuErrorParams& e = imu.errors;
    e.bias_drift.sigma *= factor;
    e.scale_drift.sigma *= factor;
    e.bias_regime.sigma *= factor;
    e.scale_regime.sigma *= factor;
    for (noise::ScheduleStep& step : e.schedule) {
      step.bias *= factor;
      step.scale *= factor;
    }
  }
}

namespace {
// The swept keys differ and do not overlap, and the grid (and its tracks) is within the limits;
// checked before the grid is made (10 keys of 100 values would be 1e20 points).
void CheckSweepAxes(const std::vector<SweepAxis>& axes, int tracks) {
  for (size_t a = 0; a < axes.size(); ++a)
    for (size_t b = 0; b < axes.size(); ++b) {
      if (a == b) continue;
      if (axes[a].key == axes[b].key) throw std::invalid_argument("sweep: key '" + axes[a].key + "' is given twice");
      if (axes[b].key.rfind(axes[a].key + ".", 0) == 0)
        throw std::invalid_argument("sweep: key '" + axes[a].key + "' and key '" + axes[b].key +
                                    "' overlap (one is inside the other)");
    }
  unsigned long long product = 1;
  std::string sizes;
  for (const auto& a : axes) {
    sizes += (sizes.empty() ? "" : " x ") + std::to_string(a.values.size());
    if (a.values.empty()) throw std::invalid_argument("sweep: key '" + a.key + "' has no values");
    product = product > static_cast<unsigned long long>(scenario::limits::kMaxSweepPoints) ? product
                                                                                           : product * a.values.size();
  }
  if (product > static_cast<unsigned long long>(scenario::limits::kMaxSweepPoints))
    throw std::invalid_argument("sweep: the grid of " + sizes + " values has more than the " +
                                std::to_string(scenario::limits::kMaxSweepPoints) + " points a sweep may have");
  if (tracks > 0 &&
      product * static_cast<unsigned long long>(tracks) > static_cast<unsigned long long>(scenario::limits::kMaxTracks))
    throw std::invalid_argument("sweep: " + std::to_string(product) + " points x " + std::to_string(tracks) +
                                " tracks = " + std::to_string(product * tracks) + " tracks, more than the " +
                                std::to_string(scenario::limits::kMaxTracks) + " a sweep may run (a day of CPU)");
}

// The overrides of one point as a scenario file over `base` (systematic_scale, not a scenario
// key, into pt->systematic_scale).
std::string PointOverrides(const std::string& base, const std::vector<SweepAxis>& axes, const std::string& where,
                           SweepPoint* pt) {
  YAML::Node root(YAML::NodeType::Map);
  root["base"] = base;
  for (size_t a = 0; a < axes.size(); ++a) {
    if (axes[a].key == kSystematicScaleKey) {
      pt->systematic_scale = ParseFactor(pt->values[a], where);
      continue;
    }
    YAML::Node value;
    try {
      value = YAML::Load(pt->values[a]);
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(where + ": '" + axes[a].key + "': value '" + pt->values[a] +
                                  "' is not a YAML scalar: " + e.msg);
    }
    const std::vector<std::string> path = Split(axes[a].key, '.');
    std::vector<YAML::Node> chain{root};
    for (size_t s = 0; s + 1 < path.size(); ++s) chain.push_back(chain.back()[path[s]]);
    chain.back()[path.back()] = value;
  }
  YAML::Emitter em;
  em << root;
  return std::string(em.c_str()) + "\n";
}

// Point i of the grid: its name, overrides and parsed scenario.
SweepPoint MakeSweepPoint(const std::string& base, const std::vector<SweepAxis>& axes,
                          const std::vector<std::string>& values, size_t i, int width, int tracks, long long seed) {
  SweepPoint pt;
  pt.index = static_cast<int>(i);
  pt.values = values;
  std::ostringstream name;
  name << std::setw(width) << std::setfill('0') << i << "_" << PointLabel(axes, pt.values);
  pt.name = name.str();
  std::string where = "sweep point " + std::to_string(i) + " (";
  for (size_t a = 0; a < axes.size(); ++a) where += (a ? ", " : "") + axes[a].key + "=" + pt.values[a];
  where += ")";
  pt.overrides_yaml = PointOverrides(base, axes, where, &pt);
  pt.scenario = scenario::ParseScenario(pt.overrides_yaml, where, ".");
  if (pt.systematic_scale != 1.0) ScaleSystematicErrors(&pt.scenario, pt.systematic_scale);
  if (tracks > 0) pt.scenario.protocol.tracks = tracks;
  if (seed >= 0) pt.scenario.seed = static_cast<uint64_t>(seed);
  pt.scenario.source_file = base;
  for (size_t k = 0; k < pt.scenario.imus.size(); ++k)
    noise::Validate(pt.scenario.imus[k].errors, where + ": imus[" + std::to_string(k) + "]");
  return pt;
}
}  // namespace

std::vector<SweepPoint> BuildSweepGrid(const std::string& scenario_path, const std::vector<SweepAxis>& axes, int tracks,
                                       long long seed) {
  if (axes.empty()) throw std::invalid_argument("sweep: no key to sweep (give --set KEY=V1,V2,...)");
  if (!fs::is_regular_file(scenario_path))
    throw std::invalid_argument("sweep: scenario file '" + scenario_path + "' does not exist");
  const std::string base = fs::absolute(scenario_path).lexically_normal().string();
  CheckSweepAxes(axes, tracks);
  const auto combos = CartesianProduct(axes);
  if (combos.empty()) throw std::invalid_argument("sweep: a key has no values");
  const int width = std::max<int>(2, static_cast<int>(std::to_string(combos.size() - 1).size()));

  std::vector<SweepPoint> points;
  for (size_t i = 0; i < combos.size(); ++i)
    points.push_back(MakeSweepPoint(base, axes, combos[i], i, width, tracks, seed));
  // The tracks of every point (a point may sweep protocol.tracks itself) within the run's budget.
  long long total = 0;
  for (const auto& pt : points) total += pt.scenario.protocol.tracks;
  if (total > scenario::limits::kMaxTracks)
    throw std::invalid_argument("sweep: " + std::to_string(points.size()) + " points of " + std::to_string(total) +
                                " tracks in all, more than the " + std::to_string(scenario::limits::kMaxTracks) +
                                " a sweep may run (a day of CPU)");
  return points;
}

std::string SweepIdentity(const std::vector<SweepPoint>& points) {
  std::string identity_text;
  for (const auto& pt : points)
    identity_text += pt.name + "\n" + scenario::ResolvedScenarioYaml(pt.scenario) +
                     "seed=" + std::to_string(pt.scenario.seed) + "\n";
  std::ostringstream id;
  id << std::hex << std::setw(16) << std::setfill('0') << Fnv1a64(identity_text);
  return id.str() + " " + std::to_string(points.size()) + " points\n";
}

namespace {

// The "axes" of sweep.grid.json and sweep.json: [{"key": K, "values": [V, ...]}, ...] on one line.
Json AxesJson(const std::vector<SweepAxis>& axes) {
  Json list = Json::array();
  for (const auto& a : axes) list.push_back({{"key", a.key}, {"values", a.values}});
  return list;
}

}  // namespace

std::string SweepGridJson(const std::string& scenario_path, const std::vector<SweepAxis>& axes, int tracks,
                          long long seed) {
  Json j;
  j["format"] = "bacsim-sweep-grid";
  j["scenario"] = fs::absolute(scenario_path).lexically_normal().string();
  j["tracks"] = tracks;
  j["seed"] = seed;
  j["axes"] = AxesJson(axes);
  core::JsonStyle style;
  style.one_line = {"axes"};
  return core::JsonText(j, style);
}

SweepSummary SummarizeSweep(const std::string& dir, bool allow_missing, int threads) {
  const fs::path out(dir);
  const std::string grid_file = (out / "sweep.grid.json").string();
  if (!fs::exists(grid_file)) throw std::invalid_argument("sweep folder " + dir + " has no sweep.grid.json");
  std::string scenario;
  std::vector<SweepAxis> axes;
  int tracks = -1;
  long long seed = -1;
  const Json doc = core::ReadJsonFile(grid_file);
  const core::JsonFields g(doc, grid_file);
  scenario = g.String("scenario");
  tracks = static_cast<int>(g.Integer("tracks"));
  seed = g.Integer("seed", LLONG_MIN, LLONG_MAX);
  for (const core::JsonFields& a : g.Objects("axes")) {
    SweepAxis axis;
    axis.key = a.String("key");
    axis.values = a.Strings("values");
    axes.push_back(axis);
  }
  SweepSummary result;
  result.axes = axes;
  result.points = BuildSweepGrid(scenario, axes, tracks, seed);
  const std::string identity = SweepIdentity(result.points);
  if (ReadTextFile((out / "sweep.id").string()) != identity)
    throw std::invalid_argument("sweep folder " + dir + ": the grid rebuilt from " + scenario +
                                " no longer matches sweep.id (the scenario file changed since the sweep ran)");
  // Every point's missing tracks first, so that the error lists all of them. A failed point is
  // withheld, not missing.
  const size_t n = result.points.size();
  result.failures.assign(n, "");
  std::string missing;
  for (size_t i = 0; i < n; ++i) {
    const std::string pdir = (out / "points" / result.points[i].name).string();
    result.failures[i] = PointFailure(pdir);
    if (!result.failures[i].empty()) continue;
    if (!fs::exists(fs::path(pdir) / "stage_a.json")) {
      if (allow_missing) {
        result.failures[i] = "stage A is not done (no stage_a.json)";
        continue;
      }
      missing += "\n  points/" + result.points[i].name + ": stage A not done";
      continue;
    }
    const RunFolder folder = RunFolder::Existing(pdir);
    const auto m = folder.MissingTracks();
    if (!m.empty()) missing += "\n  points/" + result.points[i].name + ": " + TrackList(m);
    if (allow_missing && static_cast<int>(m.size()) == folder.info().tracks) result.failures[i] = "no finished track";
  }
  if (!missing.empty() && !allow_missing)
    throw std::invalid_argument("sweep folder " + dir + ": tracks missing:" + missing +
                                "\nfinish them (rerun the missing shards) or pass --allow-missing");
  result.summaries.resize(n);
  ParallelFor(
      n, threads,
      [&](int) -> ItemFn {
        return [&](size_t i) {
          if (!result.failures[i].empty()) return;
          SummarizeOptions so;
          so.allow_missing = allow_missing;
          result.summaries[i] = SummarizeRun((out / "points" / result.points[i].name).string(), so).summary;
        };
      },
      nullptr, "summarising the sweep's points");
  std::vector<SweepPointSummary> tables;
  for (size_t i = 0; i < n; ++i)
    tables.push_back({result.failures[i].empty() ? &result.summaries[i] : nullptr, std::nan(""), result.failures[i]});
  std::tie(result.csv_path, result.json_path) = WriteSweepTables(scenario, identity, axes, result.points, tables, dir);
  return result;
}

void RecordPointFailure(const std::string& point_dir, const std::string& reason) {
  std::string line = reason;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  WriteAtomically((fs::path(point_dir) / kPointFailedFile).string(), line + "\n", core::Parent::kCreate);
}

std::string PointFailure(const std::string& point_dir) {
  const fs::path file = fs::path(point_dir) / kPointFailedFile;
  if (!fs::exists(file)) return "";
  const std::string reason = Trim(ReadTextFile(file.string()));
  return reason.empty() ? "failed (no reason recorded)" : reason;
}

void ClearPointFailure(const std::string& point_dir) {
  std::error_code ec;
  fs::remove(fs::path(point_dir) / kPointFailedFile, ec);
  if (ec)
    throw std::runtime_error("cannot remove " + (fs::path(point_dir) / kPointFailedFile).string() + ": " +
                             ec.message());
}

namespace {

// sweep.json's document: the grid and every point's scenario and timings.
Json SweepJson(const std::string& scenario_path, const std::string& identity, const std::vector<SweepAxis>& axes,
               const std::vector<SweepPoint>& points, const std::vector<SweepPointSummary>& summaries) {
  Json j;
  j["format"] = "bacsim-sweep";
  j["format_version"] = 1;
  j["scenario"] = fs::absolute(scenario_path).lexically_normal().string();
  j["identity"] = Trim(identity);
  j["axes"] = AxesJson(axes);
  j["points"] = Json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const SweepPoint& pt = points[i];
    static const ExperimentSummary kNone;
    const ExperimentSummary& s = summaries[i].summary ? *summaries[i].summary : kNone;
    Json p;
    p["index"] = i;
    p["name"] = pt.name;
    p["dir"] = "points/" + pt.name;
    p["values"] = Json::object();
    for (size_t a = 0; a < axes.size(); ++a) p["values"][axes[a].key] = pt.values[a];
    p["systematic_scale"] = pt.systematic_scale;
    p["tracks"] = pt.scenario.protocol.tracks;
    p["seed"] = pt.scenario.seed;
    p["tracks_excluded"] = s.excluded.size();
    p["tracks_included"] = s.tracks_included;
    p["time_s"] = summaries[i].time_s;
    p["failure"] = summaries[i].failure.empty() ? Json(nullptr) : Json(summaries[i].failure);
    p["verdict_withheld"] = s.verdict_withheld;
    p["overrides_yaml"] = pt.overrides_yaml;
    p["resolved_scenario"] = scenario::ResolvedScenarioYaml(pt.scenario);
    j["points"].push_back(std::move(p));
  }
  return j;
}

}  // namespace

std::pair<std::string, std::string> WriteSweepTables(const std::string& scenario_path, const std::string& identity,
                                                     const std::vector<SweepAxis>& axes,
                                                     const std::vector<SweepPoint>& points,
                                                     const std::vector<SweepPointSummary>& summaries,
                                                     const std::string& out_dir) {
  if (summaries.size() != points.size())
    throw std::invalid_argument("WriteSweepTables: " + std::to_string(summaries.size()) + " summaries for " +
                                std::to_string(points.size()) + " points");
  for (const SweepPointSummary& p : summaries)
    if (!p.summary && p.failure.empty())
      throw std::invalid_argument("WriteSweepTables: a point without its summary or failure");
  const fs::path out(out_dir);
  const int n = static_cast<int>(points.size());
  // sweep.csv: one row per point x tested method x report horizon.
  std::ostringstream csv;
  csv << "point";
  for (const auto& a : axes) csv << "," << a.key;
  csv << ",method,horizon_s,mean_rad,baseline_mean_rad,improvement_pct,ci_lo,ci_hi,p_holm,verdict,"
         "better_up_to_s,agreement_all_axes,tracks_included\n";
  for (int i = 0; i < n; ++i) {
    if (!summaries[i].summary) {  // a failed point: one row that says so (the reason is in sweep.json)
      csv << i;
      for (const auto& v : points[i].values) csv << "," << v;
      csv << ",,nan,nan,nan,nan,nan,nan,nan,point failed,nan,nan,0\n";
      continue;
    }
    const ExperimentSummary& s = *summaries[i].summary;
    const MethodSummary* base = s.Find(s.options.baseline);
    for (const MethodSummary& m : s.methods) {
      if (m.is_baseline) continue;
      for (size_t h = 0; h < m.horizons.size(); ++h) {
        const HorizonStats& hs = m.horizons[h];
        if (!IsReportHorizon(s, hs.horizon_s)) continue;
        csv << i;
        for (const auto& v : points[i].values) csv << "," << v;
        csv << "," << m.method << "," << Num(hs.horizon_s) << "," << Num(hs.mean_rad) << ","
            << Num(base ? base->horizons[h].mean_rad : std::nan("")) << "," << Num(hs.improvement_pct) << ","
            << Num(hs.improvement_ci.lo) << "," << Num(hs.improvement_ci.hi) << "," << Num(hs.p_holm) << ","
            << hs.verdict << "," << Num(m.better_up_to_s) << "," << Num(s.agreement.all_axes) << ","
            << s.tracks_included << "\n";
      }
    }
  }
  const std::string csv_path = (out / "sweep.csv").string();
  WriteAtomically(csv_path, csv.str(), core::Parent::kCreate);

  // sweep.json: the grid and every point's scenario and timings.
  const Json js = SweepJson(scenario_path, identity, axes, points, summaries);
  const std::string json_path = (out / "sweep.json").string();
  core::JsonStyle style;
  style.one_line = {"axes"};
  style.one_line_items = {"points"};  // one point per line, its failure and scenarios on lines of their own
  style.wrap_before = {"failure", "overrides_yaml", "resolved_scenario"};
  style.block_when_empty = {"points"};
  core::WriteJsonFile(json_path, js, style, core::Parent::kCreate);
  return {csv_path, json_path};
}

}  // namespace bacsim::results
