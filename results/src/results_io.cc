// Result files: CSV writers and readers, summary.json. Every file is written to a temporary
// sibling and renamed over the target, so readers never see a half-written file.
#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include "bacsim/core/number_text.h"
#include "bacsim/results/results.h"
#include "bacsim/core/csv.h"
#include "bacsim/core/json.h"
#include "bacsim/core/text_io.h"

namespace bacsim::results {
namespace {

namespace fs = std::filesystem;
using core::CsvFile;
using core::CsvRow;
using core::Fnv1a64;
using core::Hex64;
using core::Json;
using core::ReadTextFile;
using core::WriteAtomically;

const char* const kAxisNames[3] = {"x", "y", "z"};
const char* const kTracksHeader = "track,method,horizon_s,angle_rad,stage_b_chi2_dof";
const char* const kTracksHeaderV1 = "track,method,horizon_s,angle_rad";  // before stage_b_chi2_dof
const char* const kAxisHeader = "track,axis,bac_imu,oracle_imu,fallback,condition";
const char* const kExclusionsHeader = "track,reason";
const char* const kTypicalHeader = "time_s,phase,series,value";

// Shortest text that reads back to the same double; "nan", "inf", "-inf" otherwise.
std::string Num(double v) { return core::ExactNumber(v); }

// A number of a result file that must be finite (an angle, a horizon, a time, a value): no "nan"
// or "inf" is ever written; a non-finite one is a bug upstream, refused naming file and place.
std::string FiniteNum(double v, const std::string& path, const std::string& where) {
  if (!std::isfinite(v))
    throw std::invalid_argument(path + ": " + where + " is " + Num(v) +
                                ": a result file holds finite numbers only (a method that cannot be scored is "
                                "listed in method_failures.csv instead)");
  return Num(v);
}

// A CSV field: quoted when it holds a comma or quote; line breaks become spaces.
std::string Field(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A name field (method, phase, series) must not need quoting.
const std::string& Name(const std::string& s, const std::string& path, const char* what) {
  if (s.empty() || s.find_first_of(",\"\n\r") != std::string::npos) {
    throw std::invalid_argument(path + ": " + what + " '" + s + "' is empty or holds a comma, quote or line break");
  }
  return s;
}

// CSV reading through core::ReadCsv: the header must be the one written, numbers parse whole.
CsvFile ReadCsv(const std::string& path, const char* header) {
  core::CsvOptions o;
  o.header = core::CsvHeader::kRequired;
  o.expected_header = header;
  return core::ReadCsv(path, o);
}

int Int(const CsvFile& csv, const CsvRow& row, size_t col, const char* column) {
  return static_cast<int>(core::CsvInteger(csv, row, col, column, INT_MIN, INT_MAX));
}

TrackScores& TrackOf(std::vector<TrackScores>* tracks, int track) {
  for (auto& t : *tracks) {
    if (t.track == track) return t;
  }
  tracks->emplace_back();
  tracks->back().track = track;
  return tracks->back();
}

// --- summary.json -----------------------------------------------------------------------------

Json CiJson(const ConfidenceInterval& ci) {
  Json j;
  j["estimate"] = ci.estimate;
  j["lo"] = ci.lo;
  j["hi"] = ci.hi;
  j["level"] = ci.level;
  j["method"] = ci.method;
  return j;
}

}  // namespace

void WriteTracksCsv(const std::string& path, const std::vector<TrackScores>& tracks) {
  std::string text = std::string(kTracksHeader) + "\n";
  for (const auto& t : tracks) {
    for (const auto& [method, angles] : t.angle_rad) {
      Name(method, path, "method");
      if (angles.size() != t.horizons_s.size()) {
        throw std::invalid_argument(path + ": track " + std::to_string(t.track) + ", method '" + method +
                                    "': " + std::to_string(angles.size()) + " values for " +
                                    std::to_string(t.horizons_s.size()) + " horizons");
      }
      const std::string prefix = std::to_string(t.track) + "," + method + ",";
      const std::string chi2 = std::isfinite(t.stage_b_chi2_dof) ? Num(t.stage_b_chi2_dof) : "";  // empty: unknown
      for (size_t k = 0; k < angles.size(); ++k) {
        const std::string where =
            "track " + std::to_string(t.track) + ", method '" + method + "', horizon " + std::to_string(k);
        text += prefix + FiniteNum(t.horizons_s[k], path, where + ": horizon_s") + "," +
                FiniteNum(angles[k], path, where + ": angle_rad") + "," + chi2 + "\n";
      }
    }
  }
  WriteAtomically(path, text);
}

void WriteAxisChoiceCsv(const std::string& path, const std::vector<TrackScores>& tracks) {
  std::string text = std::string(kAxisHeader) + "\n";
  for (const auto& t : tracks) {
    for (int a = 0; a < 3; ++a) {
      text += std::to_string(t.track) + "," + kAxisNames[a] + "," + std::to_string(t.bac_imu[a]) + "," +
              std::to_string(t.oracle_imu[a]) + "," + (t.bac_fallback ? "1" : "0") + "," +
              (std::isnan(t.bac_condition) ? "" : Num(t.bac_condition)) + "\n";  // empty: no BAC choice
    }
  }
  WriteAtomically(path, text);
}

void WriteExclusionsCsv(const std::string& path, const std::vector<TrackScores>& tracks) {
  std::string text = std::string(kExclusionsHeader) + "\n";
  for (const auto& t : tracks) {
    if (t.excluded) {
      text +=
          std::to_string(t.track) + "," + Field(t.exclusion_reason.empty() ? "unspecified" : t.exclusion_reason) + "\n";
    }
  }
  WriteAtomically(path, text);
}

void WriteTypicalTrackCsv(const std::string& path, const std::vector<TypicalTrackRow>& rows) {
  std::string text = std::string(kTypicalHeader) + "\n";
  for (const auto& r : rows) {
    if (r.phase != "aided" && r.phase != "open_loop") {
      throw std::invalid_argument(path + ": phase '" + r.phase + "' is not aided or open_loop");
    }
    const std::string where = "series '" + r.series + "' at " + Num(r.time_s) + " s";
    text += FiniteNum(r.time_s, path, where + ": time_s") + "," + r.phase + "," + Name(r.series, path, "series") + "," +
            FiniteNum(r.value, path, where + ": value") + "\n";
  }
  WriteAtomically(path, text);
}

namespace {

// summary.json's layout: the lists of objects one element per line even when empty.
const core::JsonStyle kSummaryStyle = {0, {}, {}, {}, {"excluded_list", "methods", "horizons"}};

Json WilcoxonJson(const WilcoxonResult& w) {
  Json j;
  j["w_plus"] = w.w_plus;
  j["w_minus"] = w.w_minus;
  j["n"] = w.n;
  j["n_zero"] = w.n_zero;
  j["exact"] = w.exact;
  j["ties"] = w.ties;
  j["z"] = w.z;
  j["p_two_sided"] = w.p_two_sided;
  j["p_less"] = w.p_less;
  j["p_greater"] = w.p_greater;
  return j;
}

// One horizon of a method in summary.json's "methods" list; the tests only for a tested method.
Json HorizonJson(const HorizonStats& h, bool is_baseline) {
  Json j;
  j["horizon_s"] = h.horizon_s;
  j["mean_rad"] = h.mean_rad;
  j["median_rad"] = h.median_rad;
  j["p95_rad"] = h.p95_rad;
  if (is_baseline) return j;
  j["mean_diff_rad"] = h.mean_diff_rad;
  j["mean_diff_ci"] = CiJson(h.mean_diff_ci);
  j["improvement_pct"] = h.improvement_pct;
  j["improvement_ci"] = CiJson(h.improvement_ci);
  j["wilcoxon"] = WilcoxonJson(h.wilcoxon);
  j["tested"] = h.tested;
  j["p_holm"] = h.p_holm;
  j["verdict"] = h.tested ? Json(h.verdict) : Json(nullptr);
  return j;
}

// The "methods" list of summary.json (and of its versus_best_baseline block).
Json MethodsJson(const std::vector<MethodSummary>& methods) {
  Json list = Json::array();
  for (const auto& m : methods) {
    Json j;
    j["method"] = m.method;
    j["is_baseline"] = m.is_baseline;
    j["better_up_to_s"] = m.better_up_to_s;
    j["headline"] = m.headline;
    j["horizons"] = Json::array();
    for (const auto& h : m.horizons) j["horizons"].push_back(HorizonJson(h, m.is_baseline));
    list.push_back(std::move(j));
  }
  return list;
}

// summary.json's "options" (and "sequential" for a look of a sequential run).
void OptionsJson(Json& j, const SummaryOptions& o) {
  Json& opt = j["options"];
  opt["baseline"] = o.baseline;
  opt["tested"] = o.tested;
  opt["report_horizons_s"] = o.report_horizons_s;
  opt["test_horizons_requested_s"] = o.test_horizons_s;
  opt["bootstrap"] = o.bootstrap;
  opt["seed"] = std::to_string(o.seed);
  opt["alpha"] = o.alpha;
  opt["ci_level"] = o.ci_level;
  opt["ci_method"] = o.ci_method == CiMethod::kBca ? "bca" : "percentile";
  opt["test"] =
      "Wilcoxon signed-rank on paired differences err_method - err_baseline, zeros "
      "dropped, exact for n <= " +
      std::to_string(kWilcoxonExactMaxN) +
      " without ties or zeros, else normal with tie and continuity correction; Holm over "
      "the tested horizons per method";
  if (o.sequential.look > 0) {
    const SequentialInfo& q = o.sequential;
    Json& seq = j["sequential"];
    seq["look"] = q.look;
    seq["max_looks"] = q.max_looks;
    seq["max_tracks"] = q.max_tracks;
    seq["alpha_total"] = q.alpha_total;
    seq["alpha_look"] = o.alpha;
    seq["alpha_spent"] = q.alpha_spent;
    seq["spending"] = q.spending;
  }
}

// summary.json's "tracks": counts, the excluded ones and the exclusion reasons.
Json TracksJson(const ExperimentSummary& s) {
  Json j;
  j["total"] = s.tracks_total;
  j["included"] = s.tracks_included;
  j["excluded"] = static_cast<long long>(s.excluded.size());
  j["excluded_list"] = Json::array();
  for (const auto& e : s.excluded) j["excluded_list"].push_back(Json{{"track", e.track}, {"reason", e.reason}});
  j["exclusion_reasons"] = Json::object();
  for (const auto& [reason, count] : s.exclusion_reasons) j["exclusion_reasons"][reason] = count;
  return j;
}

// summary.json's "axis_usage" and "agreement".
void AxisChoicesJson(Json& j, const ExperimentSummary& s) {
  const AxisUsage& u = s.axis_usage;
  Json& usage = j["axis_usage"];
  usage["imus"] = u.imus;
  usage["axes"] = {"x", "y", "z"};
  usage["bac"] = u.bac;
  usage["oracle"] = u.oracle;
  usage["tracks_bac"] = u.tracks_bac;
  usage["tracks_oracle"] = u.tracks_oracle;
  usage["bac_fallbacks"] = u.bac_fallbacks;
  const Agreement& g = s.agreement;
  Json& agreement = j["agreement"];
  agreement["per_axis"] = {g.per_axis[0], g.per_axis[1], g.per_axis[2]};
  agreement["all_axes"] = g.all_axes;
  agreement["tracks_compared"] = g.tracks_compared;
  agreement["chance_per_axis"] = g.chance_per_axis;
}

}  // namespace

void WriteSummaryJson(const std::string& path, const ExperimentSummary& s,
                      const std::map<std::string, std::string>& metadata) {
  Json j;
  j["format"] = "bacsim-summary";
  j["format_version"] = 1;
  j["metadata"] = Json::object();
  for (const auto& [k, v] : metadata) j["metadata"][k] = v;
  OptionsJson(j, s.options);
  j["tracks"] = TracksJson(s);
  j["verdict_withheld"] = s.verdict_withheld;
  j["horizons_s"] = s.horizons_s;
  j["test_horizons_s"] = s.test_horizons_s;
  j["report_horizons_s"] = s.report_horizons_s;
  j["missing_horizons_s"] = s.missing_horizons_s;
  j["methods"] = MethodsJson(s.methods);
  if (!s.best_baseline.empty()) {
    Json& best = j["versus_best_baseline"];
    best["baseline"] = s.best_baseline;
    best["chosen_by"] = "the literature baseline of lowest mean error over the tested horizons, on these tracks";
    best["methods"] = MethodsJson(s.versus_best);
  }
  AxisChoicesJson(j, s);
  core::WriteJsonFile(path, j, kSummaryStyle);
}

std::vector<TrackScores> ReadTracksCsv(const std::string& path) {
  // The header decides the format: with stage_b_chi2_dof, or the four columns of older folders.
  std::string first;
  {
    std::ifstream in(path);
    std::getline(in, first);
    if (!first.empty() && first.back() == '\r') first.pop_back();
  }
  const bool v1 = first == kTracksHeaderV1;
  const CsvFile csv = ReadCsv(path, v1 ? kTracksHeaderV1 : kTracksHeader);
  std::vector<TrackScores> tracks;
  std::map<int, size_t> index;                                          // track -> position in tracks
  std::map<std::pair<int, std::string>, std::vector<double>> horizons;  // per (track, method)
  for (const CsvRow& row : csv.rows) {
    const auto& f = row.cells;
    const int track = Int(csv, row, 0, "track");
    const std::string& method = f[1];
    if (method.empty()) throw std::runtime_error(csv.At(row, "method") + ": empty");
    // Finite only: a "nan" angle would reach the summary's statistics.
    const double h = core::CsvDouble(csv, row, 2, "horizon_s", false);
    const double angle = core::CsvDouble(csv, row, 3, "angle_rad", false);
    auto it = index.find(track);
    if (it == index.end()) {
      it = index.emplace(track, tracks.size()).first;
      tracks.emplace_back();
      tracks.back().track = track;
    }
    TrackScores& t = tracks[it->second];
    if (!v1 && !f[4].empty()) {
      const double chi2 = core::CsvDouble(csv, row, 4, "stage_b_chi2_dof", false);
      if (std::isfinite(t.stage_b_chi2_dof) && chi2 != t.stage_b_chi2_dof)
        throw std::runtime_error(csv.At(row, "stage_b_chi2_dof") + ": track " + std::to_string(track) +
                                 " has two values (" + Num(t.stage_b_chi2_dof) + " and " + Num(chi2) + ")");
      t.stage_b_chi2_dof = chi2;
    }
    std::vector<double>& hs = horizons[{track, method}];
    if (!hs.empty() && !(h > hs.back())) {
      throw std::runtime_error(csv.At(row, "horizon_s") + ": horizons of track " + std::to_string(track) +
                               ", method '" + method + "' are not increasing");
    }
    hs.push_back(h);
    t.angle_rad[method].push_back(angle);
  }
  for (auto& t : tracks) {
    bool first = true;
    for (const auto& kv : t.angle_rad) {
      const std::vector<double>& hs = horizons[{t.track, kv.first}];
      if (first) {
        t.horizons_s = hs;
        first = false;
      } else if (hs != t.horizons_s) {
        throw std::runtime_error(path + ": track " + std::to_string(t.track) + ", method '" + kv.first +
                                 "' has a different horizon grid from method '" + t.angle_rad.begin()->first + "'");
      }
    }
  }
  return tracks;
}

void ReadAxisChoiceCsv(const std::string& path, std::vector<TrackScores>* tracks) {
  const CsvFile csv = ReadCsv(path, kAxisHeader);
  std::map<int, int> seen;  // track -> axes bitmask
  for (const CsvRow& row : csv.rows) {
    const auto& f = row.cells;
    const int track = Int(csv, row, 0, "track");
    int axis = -1;
    for (int a = 0; a < 3; ++a) {
      if (f[1] == kAxisNames[a]) axis = a;
    }
    if (axis < 0) throw std::runtime_error(csv.At(row, "axis") + ": '" + f[1] + "' is not x, y or z");
    if (seen[track] & (1 << axis)) {
      throw std::runtime_error(csv.Where(row) + "track " + std::to_string(track) + " axis " + f[1] + " repeated");
    }
    seen[track] |= 1 << axis;
    const int bac = Int(csv, row, 2, "bac_imu");
    const int oracle = Int(csv, row, 3, "oracle_imu");
    if (bac < -1 || oracle < -1) {
      throw std::runtime_error(csv.Where(row) + "IMU indices must be >= 0, or -1 for none");
    }
    if (f[4] != "0" && f[4] != "1") {
      throw std::runtime_error(csv.At(row, "fallback") + ": '" + f[4] + "' is not 0 or 1");
    }
    TrackScores& t = TrackOf(tracks, track);
    t.bac_imu[axis] = bac;
    t.oracle_imu[axis] = oracle;
    t.bac_fallback = f[4] == "1";
    // Empty (or "nan", as older folders wrote it): no BAC choice on this track.
    t.bac_condition =
        f[5].empty() ? std::numeric_limits<double>::quiet_NaN() : core::CsvDouble(csv, row, 5, "condition", true);
  }
  for (const auto& [track, mask] : seen) {
    if (mask != 7) {
      throw std::runtime_error(path + ": track " + std::to_string(track) + " does not have all of the axes x, y, z");
    }
  }
}

void ReadExclusionsCsv(const std::string& path, std::vector<TrackScores>* tracks) {
  const CsvFile csv = ReadCsv(path, kExclusionsHeader);
  for (const CsvRow& row : csv.rows) {
    const auto& f = row.cells;
    TrackScores& t = TrackOf(tracks, Int(csv, row, 0, "track"));
    t.excluded = true;
    t.exclusion_reason = f[1].empty() ? "unspecified" : f[1];
  }
}

std::vector<TrackScores> ReadResultFolder(const std::string& dir) {
  const fs::path d(dir);
  std::vector<TrackScores> tracks = ReadTracksCsv((d / "tracks.csv").string());
  if (fs::exists(d / "axis_choice.csv")) ReadAxisChoiceCsv((d / "axis_choice.csv").string(), &tracks);
  if (fs::exists(d / "exclusions.csv")) ReadExclusionsCsv((d / "exclusions.csv").string(), &tracks);
  std::sort(tracks.begin(), tracks.end(), [](const TrackScores& a, const TrackScores& b) { return a.track < b.track; });
  return tracks;
}

void WriteResultFolder(const std::string& dir, const std::vector<TrackScores>& tracks) {
  core::MakeOutputFolder(dir);  // a result folder is created
  const fs::path d(dir);
  WriteTracksCsv((d / "tracks.csv").string(), tracks);
  WriteAxisChoiceCsv((d / "axis_choice.csv").string(), tracks);
  WriteExclusionsCsv((d / "exclusions.csv").string(), tracks);
}

}  // namespace bacsim::results
