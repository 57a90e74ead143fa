// Run folders from Python: the C++ readers of the result files (one reader per format), the
// summary, `summarize` and `compare`, returned as dicts, lists and numpy arrays.
#include <filesystem>

#include "bacsim/results/compare.h"
#include "bacsim/results/results.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/results/summarize.h"
#include "convert.h"

namespace bacsim::python {
namespace {

using namespace results;

py::dict TrackDict(const TrackScores& t) {
  py::dict d;
  d["track"] = t.track;
  d["excluded"] = t.excluded;
  d["exclusion_reason"] = t.exclusion_reason;
  d["horizons_s"] = Eigen::VectorXd(
      Eigen::Map<const Eigen::VectorXd>(t.horizons_s.data(), static_cast<Eigen::Index>(t.horizons_s.size())));
  py::dict angles;
  for (const auto& [method, v] : t.angle_rad)
    angles[py::str(method)] =
        Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  d["angle_rad"] = angles;
  d["bac_imu"] = std::vector<int>(t.bac_imu.begin(), t.bac_imu.end());
  d["oracle_imu"] = std::vector<int>(t.oracle_imu.begin(), t.oracle_imu.end());
  d["bac_fallback"] = t.bac_fallback;
  d["bac_condition"] = t.bac_condition;
  d["stage_b_chi2_dof"] = t.stage_b_chi2_dof;
  return d;
}

py::dict CiDict(const ConfidenceInterval& c) {
  py::dict d;
  d["estimate"] = c.estimate;
  d["lo"] = c.lo;
  d["hi"] = c.hi;
  d["level"] = c.level;
  d["method"] = c.method;
  return d;
}

py::dict WilcoxonDict(const WilcoxonResult& w) {
  py::dict d;
  d["n"] = w.n;
  d["n_zero"] = w.n_zero;
  d["w_plus"] = w.w_plus;
  d["w_minus"] = w.w_minus;
  d["exact"] = w.exact;
  d["z"] = w.z;
  d["p_two_sided"] = w.p_two_sided;
  return d;
}

py::dict HorizonDict(const HorizonStats& h) {
  py::dict d;
  d["horizon_s"] = h.horizon_s;
  d["mean_rad"] = h.mean_rad;
  d["median_rad"] = h.median_rad;
  d["p95_rad"] = h.p95_rad;
  d["mean_diff_rad"] = h.mean_diff_rad;
  d["mean_diff_ci"] = CiDict(h.mean_diff_ci);
  d["improvement_pct"] = h.improvement_pct;
  d["improvement_ci"] = CiDict(h.improvement_ci);
  d["wilcoxon"] = WilcoxonDict(h.wilcoxon);
  d["tested"] = h.tested;
  d["p_holm"] = h.p_holm;
  d["verdict"] = h.verdict;
  return d;
}

py::dict SummaryDict(const ExperimentSummary& s) {
  py::dict d;
  d["tracks_total"] = s.tracks_total;
  d["tracks_included"] = s.tracks_included;
  d["horizons_s"] = s.horizons_s;
  d["test_horizons_s"] = s.test_horizons_s;
  d["verdict_withheld"] = s.verdict_withheld;
  py::dict methods;
  for (const MethodSummary& m : s.methods) {
    py::dict md;
    md["is_baseline"] = m.is_baseline;
    md["better_up_to_s"] = m.better_up_to_s;
    md["headline"] = m.headline;
    py::list hs;
    for (const HorizonStats& h : m.horizons) hs.append(HorizonDict(h));
    md["horizons"] = hs;
    methods[py::str(m.method)] = md;
  }
  d["methods"] = methods;
  d["bac_agreement_all_axes"] = s.agreement.all_axes;
  return d;
}

py::dict CompareDict(const CompareResult& r) {
  py::dict d;
  d["tracks"] = r.tracks;
  d["notes"] = r.notes;
  d["only_in_a"] = r.only_in_a;
  d["only_in_b"] = r.only_in_b;
  d["worse"] = r.worse;
  py::dict methods;
  for (const CompareMethod& m : r.methods) {
    py::list cells;
    for (const CompareCell& c : m.cells) {
      py::dict cd;
      cd["horizon_s"] = c.horizon_s;
      cd["n"] = c.n;
      cd["mean_a_rad"] = c.mean_a_rad;
      cd["mean_b_rad"] = c.mean_b_rad;
      cd["change_pct"] = CiDict(c.change_pct);
      cd["wilcoxon"] = WilcoxonDict(c.wilcoxon);
      cd["p_holm"] = c.p_holm;
      cd["verdict"] = c.verdict;
      cells.append(cd);
    }
    methods[py::str(m.method)] = cells;
  }
  d["methods"] = methods;
  return d;
}

py::dict RunInfoDict(const std::string& dir) {
  const RunInfo i = ReadRunInfo(dir);
  py::dict d;
  d["identity"] = i.identity;
  d["scenario"] = i.scenario;
  d["description"] = i.description;
  d["seed"] = i.seed;
  d["tracks"] = i.tracks;
  d["imus"] = i.imus;
  d["score_against"] = i.score_against;
  d["true_time_offset_s"] = i.true_time_offset_s;
  return d;
}

}  // namespace

void BindResults(py::module_& m) {
  m.def(
      "read_result_folder",
      [](const std::string& dir) {
        py::list out;
        for (const TrackScores& t : ReadResultFolder(dir)) out.append(TrackDict(t));
        return out;
      },
      py::arg("dir"), "The tracks of a result folder (tracks.csv, axis_choice.csv, exclusions.csv) as dicts, by track");
  m.def("run_info", &RunInfoDict, py::arg("dir"), "run.json of a run folder");
  m.def(
      "summary_of",
      [](const std::string& dir, int bootstrap, long long seed) {
        SummaryOptions o;
        o.bootstrap = bootstrap;
        if (seed >= 0)
          o.seed = static_cast<uint64_t>(seed);
        else if (std::filesystem::exists(std::filesystem::path(dir) / "run.json"))
          o.seed = ReadRunInfo(dir).seed;
        return SummaryDict(ComputeSummary(ReadResultFolder(dir), o));
      },
      py::arg("dir"), py::arg("bootstrap") = 2000, py::arg("seed") = -1,
      "The statistics of a result folder's tracks.csv (writes nothing), as summary.json has them; the bootstrap "
      "seed is the run's (run.json) unless given, else 1");
  m.def(
      "summarize",
      [](const std::string& dir, bool allow_missing) {
        SummarizeOptions o;
        o.allow_missing = allow_missing;
        return SummaryDict(SummarizeRun(dir, o).summary);
      },
      py::arg("dir"), py::arg("allow_missing") = false,
      "`bacsim summarize DIR --no-report`: merges the finished tracks, rewrites tracks.csv and summary.json");
  m.def(
      "compare",
      [](const std::string& a, const std::string& b, double alpha, int bootstrap) {
        CompareOptions o;
        o.alpha = alpha;
        o.bootstrap = bootstrap;
        return CompareDict(CompareRuns(a, b, o));
      },
      py::arg("run_a"), py::arg("run_b"), py::arg("alpha") = 0.05, py::arg("bootstrap") = 2000,
      "`bacsim compare RUN_A RUN_B`: the paired comparison; 'worse' names the methods");
}

}  // namespace bacsim::python
