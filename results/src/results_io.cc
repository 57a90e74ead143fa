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
#include "bacsim/core/text_io.h"

namespace bacsim::results {
namespace {

namespace fs = std::filesystem;
using core::CsvFile;
using core::CsvRow;
using core::Fnv1a64;
using core::Hex64;
using core::JsonString;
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
    throw std::invalid_argument(path + ": " + what + " '" + s +
                                "' is empty or holds a comma, quote or line break");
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


std::string JsonNum(double v) { return std::isfinite(v) ? Num(v) : "null"; }

std::string JsonNums(const std::vector<double>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + JsonNum(v[i]);
  return out + "]";
}

// A tiny pretty-printing writer: objects and arrays with commas managed by a stack.
class Json {
 public:
  std::string str() const { return out_; }
  Json& Open(const std::string& key, char bracket) {
    Item(key);
    out_ += bracket;
    first_.push_back(true);
    return *this;
  }
  Json& Close(char bracket) {
    first_.pop_back();
    out_ += "\n" + std::string(2 * first_.size(), ' ') + bracket;
    return *this;
  }
  Json& Raw(const std::string& key, const std::string& value) {
    Item(key);
    out_ += value;
    return *this;
  }
  Json& Str(const std::string& key, const std::string& v) { return Raw(key, JsonString(v)); }
  Json& Number(const std::string& key, double v) { return Raw(key, JsonNum(v)); }
  Json& Int(const std::string& key, long long v) { return Raw(key, std::to_string(v)); }
  Json& Bool(const std::string& key, bool v) { return Raw(key, v ? "true" : "false"); }

 private:
  void Item(const std::string& key) {
    if (!first_.empty()) {
      out_ += first_.back() ? "\n" : ",\n";
      first_.back() = false;
      out_ += std::string(2 * first_.size(), ' ');
    }
    if (!key.empty()) out_ += JsonString(key) + ": ";
  }
  std::string out_;
  std::vector<bool> first_;
};

void CiJson(Json& j, const std::string& key, const ConfidenceInterval& ci) {
  j.Open(key, '{')
      .Number("estimate", ci.estimate)
      .Number("lo", ci.lo)
      .Number("hi", ci.hi)
      .Number("level", ci.level)
      .Str("method", ci.method)
      .Close('}');
}

}  // namespace

void WriteTracksCsv(const std::string& path, const std::vector<TrackScores>& tracks) {
  std::string text = std::string(kTracksHeader) + "\n";
  for (const auto& t : tracks) {
    for (const auto& [method, angles] : t.angle_rad) {
      Name(method, path, "method");
      if (angles.size() != t.horizons_s.size()) {
        throw std::invalid_argument(path + ": track " + std::to_string(t.track) + ", method '" +
                                    method + "': " + std::to_string(angles.size()) +
                                    " values for " + std::to_string(t.horizons_s.size()) +
                                    " horizons");
      }
      const std::string prefix = std::to_string(t.track) + "," + method + ",";
      const std::string chi2 = std::isfinite(t.stage_b_chi2_dof) ? Num(t.stage_b_chi2_dof) : "";  // empty: unknown
      for (size_t k = 0; k < angles.size(); ++k) {
        const std::string where = "track " + std::to_string(t.track) + ", method '" + method + "', horizon " +
                                  std::to_string(k);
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
      text += std::to_string(t.track) + "," + kAxisNames[a] + "," + std::to_string(t.bac_imu[a]) +
              "," + std::to_string(t.oracle_imu[a]) + "," + (t.bac_fallback ? "1" : "0") + "," +
              (std::isnan(t.bac_condition) ? "" : Num(t.bac_condition)) + "\n";  // empty: no BAC choice
    }
  }
  WriteAtomically(path, text);
}

void WriteExclusionsCsv(const std::string& path, const std::vector<TrackScores>& tracks) {
  std::string text = std::string(kExclusionsHeader) + "\n";
  for (const auto& t : tracks) {
    if (t.excluded) {
      text += std::to_string(t.track) + "," +
              Field(t.exclusion_reason.empty() ? "unspecified" : t.exclusion_reason) + "\n";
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
    text += FiniteNum(r.time_s, path, where + ": time_s") + "," + r.phase + "," + Name(r.series, path, "series") +
            "," + FiniteNum(r.value, path, where + ": value") + "\n";
  }
  WriteAtomically(path, text);
}

namespace {

// The "methods" list of summary.json (and of its versus_best_baseline block).
void MethodsJson(Json& j, const std::string& key, const std::vector<MethodSummary>& methods) {
  j.Open(key, '[');
  for (const auto& m : methods) {
    j.Open("", '{')
        .Str("method", m.method)
        .Bool("is_baseline", m.is_baseline)
        .Number("better_up_to_s", m.better_up_to_s)
        .Str("headline", m.headline);
    j.Open("horizons", '[');
    for (const auto& h : m.horizons) {
      j.Open("", '{')
          .Number("horizon_s", h.horizon_s)
          .Number("mean_rad", h.mean_rad)
          .Number("median_rad", h.median_rad)
          .Number("p95_rad", h.p95_rad);
      if (!m.is_baseline) {
        j.Number("mean_diff_rad", h.mean_diff_rad);
        CiJson(j, "mean_diff_ci", h.mean_diff_ci);
        j.Number("improvement_pct", h.improvement_pct);
        CiJson(j, "improvement_ci", h.improvement_ci);
        const WilcoxonResult& w = h.wilcoxon;
        j.Open("wilcoxon", '{')
            .Number("w_plus", w.w_plus)
            .Number("w_minus", w.w_minus)
            .Int("n", w.n)
            .Int("n_zero", w.n_zero)
            .Bool("exact", w.exact)
            .Bool("ties", w.ties)
            .Number("z", w.z)
            .Number("p_two_sided", w.p_two_sided)
            .Number("p_less", w.p_less)
            .Number("p_greater", w.p_greater)
            .Close('}');
        j.Bool("tested", h.tested).Number("p_holm", h.p_holm);
        if (h.tested) {
          j.Str("verdict", h.verdict);
        } else {
          j.Raw("verdict", "null");
        }
      }
      j.Close('}');
    }
    j.Close(']').Close('}');
  }
  j.Close(']');
}

}  // namespace

namespace {

// summary.json's "options" (and "sequential" for a look of a sequential run).
void OptionsJson(Json& j, const SummaryOptions& o) {
  j.Open("options", '{').Str("baseline", o.baseline);
  std::string tested = "[";
  for (size_t i = 0; i < o.tested.size(); ++i) tested += (i ? ", " : "") + JsonString(o.tested[i]);
  j.Raw("tested", tested + "]")
      .Raw("report_horizons_s", JsonNums(o.report_horizons_s))
      .Raw("test_horizons_requested_s", JsonNums(o.test_horizons_s))
      .Int("bootstrap", o.bootstrap)
      .Str("seed", std::to_string(o.seed))
      .Number("alpha", o.alpha)
      .Number("ci_level", o.ci_level)
      .Str("ci_method", o.ci_method == CiMethod::kBca ? "bca" : "percentile")
      .Str("test", "Wilcoxon signed-rank on paired differences err_method - err_baseline, zeros "
                   "dropped, exact for n <= " + std::to_string(kWilcoxonExactMaxN) +
                   " without ties or zeros, else normal with tie and continuity correction; Holm over "
                   "the tested horizons per method")
      .Close('}');
  if (o.sequential.look > 0) {
    const SequentialInfo& q = o.sequential;
    j.Open("sequential", '{')
        .Int("look", q.look)
        .Int("max_looks", q.max_looks)
        .Int("max_tracks", q.max_tracks)
        .Number("alpha_total", q.alpha_total)
        .Number("alpha_look", o.alpha)
        .Number("alpha_spent", q.alpha_spent)
        .Str("spending", q.spending)
        .Close('}');
  }
}

// summary.json's "tracks": counts, the excluded ones and the exclusion reasons.
void TracksJson(Json& j, const ExperimentSummary& s) {
  j.Open("tracks", '{')
      .Int("total", s.tracks_total)
      .Int("included", s.tracks_included)
      .Int("excluded", static_cast<long long>(s.excluded.size()));
  j.Open("excluded_list", '[');
  for (const auto& e : s.excluded) {
    j.Open("", '{').Int("track", e.track).Str("reason", e.reason).Close('}');
  }
  j.Close(']');
  j.Open("exclusion_reasons", '{');
  for (const auto& [reason, count] : s.exclusion_reasons) j.Int(reason, count);
  j.Close('}').Close('}');
}

// summary.json's "axis_usage" and "agreement".
void AxisChoicesJson(Json& j, const ExperimentSummary& s) {
  const AxisUsage& u = s.axis_usage;
  auto counts = [](const std::vector<std::array<int, 3>>& c) {
    std::string out = "[";
    for (size_t i = 0; i < c.size(); ++i) {
      out += (i ? ", [" : "[") + std::to_string(c[i][0]) + ", " + std::to_string(c[i][1]) + ", " +
             std::to_string(c[i][2]) + "]";
    }
    return out + "]";
  };
  std::string imus = "[";
  for (size_t i = 0; i < u.imus.size(); ++i) imus += (i ? ", " : "") + JsonString(u.imus[i]);
  j.Open("axis_usage", '{')
      .Raw("imus", imus + "]")
      .Raw("axes", "[\"x\", \"y\", \"z\"]")
      .Raw("bac", counts(u.bac))
      .Raw("oracle", counts(u.oracle))
      .Int("tracks_bac", u.tracks_bac)
      .Int("tracks_oracle", u.tracks_oracle)
      .Int("bac_fallbacks", u.bac_fallbacks)
      .Close('}');
  const Agreement& g = s.agreement;
  j.Open("agreement", '{')
      .Raw("per_axis", JsonNums({g.per_axis[0], g.per_axis[1], g.per_axis[2]}))
      .Number("all_axes", g.all_axes)
      .Int("tracks_compared", g.tracks_compared)
      .Number("chance_per_axis", g.chance_per_axis)
      .Close('}');
}

}  // namespace

void WriteSummaryJson(const std::string& path, const ExperimentSummary& s,
                      const std::map<std::string, std::string>& metadata) {
  Json j;
  j.Open("", '{').Str("format", "bacsim-summary").Int("format_version", 1);
  j.Open("metadata", '{');
  for (const auto& [k, v] : metadata) j.Str(k, v);
  j.Close('}');
  OptionsJson(j, s.options);
  TracksJson(j, s);

  std::string withheld = "[";
  for (size_t i = 0; i < s.verdict_withheld.size(); ++i)
    withheld += (i ? ", " : "") + JsonString(s.verdict_withheld[i]);
  j.Raw("verdict_withheld", withheld + "]");
  j.Raw("horizons_s", JsonNums(s.horizons_s))
      .Raw("test_horizons_s", JsonNums(s.test_horizons_s))
      .Raw("report_horizons_s", JsonNums(s.report_horizons_s))
      .Raw("missing_horizons_s", JsonNums(s.missing_horizons_s));

  MethodsJson(j, "methods", s.methods);
  if (!s.best_baseline.empty()) {
    j.Open("versus_best_baseline", '{')
        .Str("baseline", s.best_baseline)
        .Str("chosen_by", "the literature baseline of lowest mean error over the tested horizons, on these tracks");
    MethodsJson(j, "methods", s.versus_best);
    j.Close('}');
  }
  AxisChoicesJson(j, s);
  j.Close('}');
  WriteAtomically(path, j.str() + "\n");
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
  std::map<int, size_t> index;                        // track -> position in tracks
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
      throw std::runtime_error(csv.At(row, "horizon_s") + ": horizons of track " +
                               std::to_string(track) + ", method '" + method +
                               "' are not increasing");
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
        throw std::runtime_error(path + ": track " + std::to_string(t.track) + ", method '" +
                                 kv.first + "' has a different horizon grid from method '" +
                                 t.angle_rad.begin()->first + "'");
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
      throw std::runtime_error(csv.Where(row) + "track " +
                               std::to_string(track) + " axis " + f[1] + " repeated");
    }
    seen[track] |= 1 << axis;
    const int bac = Int(csv, row, 2, "bac_imu");
    const int oracle = Int(csv, row, 3, "oracle_imu");
    if (bac < -1 || oracle < -1) {
      throw std::runtime_error(csv.Where(row) +
                               "IMU indices must be >= 0, or -1 for none");
    }
    if (f[4] != "0" && f[4] != "1") {
      throw std::runtime_error(csv.At(row, "fallback") + ": '" + f[4] + "' is not 0 or 1");
    }
    TrackScores& t = TrackOf(tracks, track);
    t.bac_imu[axis] = bac;
    t.oracle_imu[axis] = oracle;
    t.bac_fallback = f[4] == "1";
    // Empty (or "nan", as older folders wrote it): no BAC choice on this track.
    t.bac_condition = f[5].empty() ? std::numeric_limits<double>::quiet_NaN()
                                   : core::CsvDouble(csv, row, 5, "condition", true);
  }
  for (const auto& [track, mask] : seen) {
    if (mask != 7) {
      throw std::runtime_error(path + ": track " + std::to_string(track) +
                               " does not have all of the axes x, y, z");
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
  std::sort(tracks.begin(), tracks.end(),
            [](const TrackScores& a, const TrackScores& b) { return a.track < b.track; });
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
