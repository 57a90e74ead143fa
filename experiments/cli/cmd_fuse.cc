// bacsim fuse DATASET --calib calib.yaml --out DIR: stages B and C on one dataset folder.
#include <filesystem>
#include <iomanip>
#include <algorithm>
#include <cmath>
#include <iostream>

#include "bacsim/pipeline/fuse_dataset.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/pipeline/fuse.h"
#include "bacsim/scenario/limits.h"
#include "bacsim/results/method_failures.h"
#include "bacsim/results/results.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/data/references.h"
#include "bacsim/core/number_text.h"
#include "commands.h"
#include "fuse_online.h"

namespace bacsim::cli {
namespace {
struct FuseArgs {
  std::string dataset, calib, out;
  pipeline::FuseOptions opt;
  bool accept_suspect = false;
  bool online = false;                                // --online: fuse_online.h
  std::string method = fusion::kDefaultOnlineMethod;  // --method (with --online)
  std::string format = data::kAutoFormat;             // --format
};

OnlineFuseArgs OnlineArgsOf(const FuseArgs& a) {
  OnlineFuseArgs o;
  o.dataset = a.dataset;
  o.calib = a.calib;
  o.out = a.out;
  o.format = a.format;
  o.ref_sigma_deg = a.opt.ref_sigma_deg;
  o.opt.method = a.method;
  o.opt.aided_s = a.opt.aided_s;
  o.opt.bac_window = a.opt.stage_c.bac_window;
  o.opt.bac = a.opt.stage_c.bac;
  o.opt.hold = a.opt.stage_c.hold;
  o.accept_suspect = a.accept_suspect;
  return o;
}
}  // namespace

namespace {
// A recording without the simulator's truth (a format other than bacsim): evaluate's reader (of
// a.format, resolved) and clock model, one window from the start (aided_s of stage B, open_loop_s scored), scored
// against the ground truth where the recording has one, else the reference; the self-check applies.
void FuseRecording(const FuseArgs& a) {
  pipeline::EvaluateOptions opt;
  opt.calib_file = a.calib;
  opt.aided_s = a.opt.aided_s;
  opt.open_loop_s = a.opt.open_loop_s;
  opt.stride_s = 1e9;  // one window
  opt.ref_sigma_deg = a.opt.ref_sigma_deg;
  opt.reference_weighting = a.opt.reference_weighting;
  opt.stage_c = a.opt.stage_c;
  opt.bac2_given = true;
  opt.format = a.format;
  opt.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  const pipeline::EvaluateResult r = pipeline::EvaluateRecording(a.dataset, a.out, opt);
  if (a.opt.score_against == fusion::ScoreAgainst::kCamera && r.synced.has_truth)
    std::cerr << "bacsim fuse: warning: --score-against camera: a recording with a ground truth is scored against it\n";
  for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
  const results::TrackScores& w = r.windows.front();
  if (w.excluded) throw std::invalid_argument(a.dataset + ": the window failed: " + w.exclusion_reason);
  std::cout << "scored against " << r.description.score_against << "; open-loop error [mrad] at horizon:\n";
  for (const auto& [method, ang] : w.angle_rad) {
    std::cout << "  " << std::left << std::setw(7) << method << std::right;
    for (double h : {0.5, 1.0, 2.0, 5.0})
      for (size_t q = 0; q < w.horizons_s.size(); ++q)
        if (std::abs(w.horizons_s[q] - h) < 1e-9)
          std::cout << std::setw(11) << std::fixed << std::setprecision(3) << ang[q] * 1e3;
    std::cout << "\n";
  }
  std::cout << "written: " << a.out << "/tracks.csv, axis_choice.csv, summary.json\n";
  for (const auto& q : r.suspect) std::cerr << "bacsim fuse: suspect: " << q << "\n";
  ExitIfWithheld(!r.suspect.empty(), a.accept_suspect);
}

// --method's check: the name of a streaming estimator ("" when it is one, else why not).
std::string StreamingEstimatorProblem(std::string& s) {
  try {
    pipeline::FindStreamingEstimator(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// --bac2's IMUs exist in the dataset (--online has no BAC-2).
void CheckBac2Imus(const FuseArgs& a, const data::Dataset& data) {
  const int n = data.track.NumImus();
  for (int i : a.online ? std::vector<int>{} : a.opt.stage_c.bac2_imus)
    if (i >= n)
      throw std::invalid_argument("--bac2 " + fusion::Bac2ImusToString(a.opt.stage_c.bac2_imus) + ": IMU " +
                                  std::to_string(i) + " does not exist: " + a.dataset + " has " + std::to_string(n) +
                                  " IMUs, imu0..imu" + std::to_string(n - 1) +
                                  (n == 2 ? " (with two IMUs BAC itself is BAC-2: pass --bac2 \"\")" : ""));
}

// The calibration's problems, printed; refused unless --accept-suspect. Judged against what a
// constant C can recover from this track (bacsim_truth.yaml), widened by how far the scenario's
// systematic errors move C from the nominal: the calibration comes from another track. A dataset
// written before the constant fit existed is judged against C0.
std::vector<std::string> CheckCalibration(const FuseArgs& a, const data::Dataset& data,
                                          const fusion::StageAResult& calib) {
  const auto& truth = data.track.calib_true;
  const auto problems =
      data.stage_a_targets.size() == calib.imus.size()
          ? fusion::CheckStageA(calib, fusion::TargetsOfAnotherTrack(data.stage_a_targets), 5.0, fusion::kTruthFloorC)
                .problems
          : fusion::StageAProblems(calib,
                                   truth.size() == calib.imus.size() ? truth : std::vector<fusion::GyroCalibration>{});
  for (const auto& q : problems) std::cerr << "bacsim fuse: " << a.calib << ": stage A failed: " << q << "\n";
  if (!problems.empty() && !a.accept_suspect)
    throw results::SuspectResultError(a.calib + ": stage A failed (" + std::to_string(problems.size()) +
                                      " problems above); pass --accept-suspect to fuse with it anyway");
  return problems;
}

// BAC's and the oracle's axes, the open-loop errors at the shown horizons, stage B's fit.
void PrintFuseScores(const FuseArgs& a, const pipeline::ScoredTrack& r) {
  std::cout << "BAC axes (IMU per x, y, z): imu" << r.stage_c.bac.imu_of_axis[0] << " imu"
            << r.stage_c.bac.imu_of_axis[1] << " imu" << r.stage_c.bac.imu_of_axis[2]
            << (r.stage_c.bac.fallback ? " (fallback)" : "") << ", oracle imu" << r.stage_c.oracle.imu_of_axis[0]
            << " imu" << r.stage_c.oracle.imu_of_axis[1] << " imu" << r.stage_c.oracle.imu_of_axis[2] << "\n";
  std::cout << "open-loop error [mrad] against the " << fusion::ToString(a.opt.score_against)
            << " at horizon:\n  method ";
  const std::vector<double> show = {0.5, 1.0, 2.0, 5.0};
  for (double h : show) std::cout << std::setw(9) << h << " s";
  std::cout << "\n";
  for (const auto& [method, ang] : r.scores.angle_rad) {
    std::cout << "  " << std::left << std::setw(7) << method << std::right;
    for (double h : show) {
      std::string cell = "-";
      for (size_t q = 0; q < r.scores.horizons_s.size(); ++q)
        if (std::abs(r.scores.horizons_s[q] - h) < 1e-9) {
          std::ostringstream os;
          os << std::fixed << std::setprecision(3) << ang[q] * 1e3;
          cell = os.str();
        }
      std::cout << std::setw(11) << cell;
    }
    std::cout << "\n";
  }
  const char* weighting = fusion::ToString(a.opt.reference_weighting);
  std::cout << "stage B chi2/dof " << core::ReadableNumber(r.scores.stage_b_chi2_dof, 3)
            << " (median over the IMUs; reference weighting " << weighting << ")\n";
  if (const auto fit = results::StageBFitOf({r.scores}, weighting); !fit.warning.empty())
    std::cerr << "bacsim fuse: warning: " << fit.warning << "\n";
}

// The self-check (pipeline::SelfCheckFusedDataset): scores that cannot be right are no verdict.
std::vector<std::string> SelfCheckFused(const FuseArgs& a, const data::Dataset& data, const fusion::StageAResult& calib,
                                        const pipeline::ScoredTrack& r) {
  const auto suspect = pipeline::SelfCheckFusedDataset(data, calib, a.opt, r);
  if (!suspect.empty()) {
    std::cerr << "bacsim fuse: the self-check finds these scores cannot be right; no verdict:\n";
    for (const auto& q : suspect) std::cerr << "  - " << q << "\n";
    if (!a.accept_suspect) std::cerr << "bacsim fuse: exit 3 (pass --accept-suspect to exit 0)\n";
  }
  return suspect;
}

// fuse's callback: a recording (FuseRecording), or a simulated dataset through stages B and C
// (or streamed with --online).
void RunFuse(const FuseArgs& a) {
  const data::RecordingSource& source = data::RecordingSourceFor(a.dataset, a.format);
  if (!source.HasSimulation()) {
    FuseArgs resolved = a;  // the recording read in the format detected
    resolved.format = source.Name();
    if (resolved.online)
      ExitIfWithheld(FuseOnlineRecording(OnlineArgsOf(resolved)), a.accept_suspect);
    else
      FuseRecording(resolved);
    return;
  }
  const data::Dataset data = source.Simulation(a.dataset);
  CheckBac2Imus(a, data);
  const fusion::StageAResult calib = data::ReadCalibrationYaml(a.calib);
  const auto problems = CheckCalibration(a, data, calib);
  if (a.online) {
    const bool suspect = FuseOnlineDataset(OnlineArgsOf(a), data, calib);
    ExitIfWithheld(suspect || !problems.empty(), a.accept_suspect);
    return;
  }
  const pipeline::ScoredTrack r = pipeline::ScoredTrackOf(pipeline::FuseDataset(data, calib, a.opt), 0);
  core::MakeOutputFolder(a.out);  // fuse --out DIR is created
  results::WriteResultFolder(a.out, {r.scores});
  results::WriteTypicalTrackCsv(a.out + "/typical_track.csv", r.rows);
  // A method that cannot be scored is named, never shown as nan nor left out silently.
  results::WriteMethodFailures(a.out, r.stage_c.failed_methods);
  for (const auto& [method, reason] : r.stage_c.failed_methods)
    std::cerr << "bacsim fuse: " << method << " not scored: " << reason << "\n";
  PrintFuseScores(a, r);
  std::cout << "written: " << a.out << "/tracks.csv, axis_choice.csv, typical_track.csv"
            << (r.stage_c.failed_methods.empty() ? "" : ", method_failures.csv") << "\n";
  ExitIfWithheld(!SelfCheckFused(a, data, calib, r).empty(), a.accept_suspect);
}
}  // namespace

void RegisterFuseCommand(CLI::App& app) {
  auto a = std::make_shared<FuseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fuse",
      "Run stage B (bias tracking) and stage C (BAC, BAC-2, AVE, single IMUs, oracle open loop) on a "
      "dataset folder in the EuRoC layout; writes the per-method errors against its ground truth or its "
      "camera poses. With --online: one streaming estimator run sample by sample as a live system, the "
      "fused orientation per IMU sample");
  cmd->add_option("dataset", a->dataset, "dataset folder (as written by bacsim simulate)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--calib", a->calib, "stage-A calibration yaml (bacsim calibrate)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--aided-s", a->opt.aided_s, "camera-aided seconds from the start")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxTrackSeconds, true, "seconds"));
  CLI::Option* open_loop = cmd->add_option("--open-loop-s", a->opt.open_loop_s, "scored open-loop seconds")
                               ->capture_default_str()
                               ->check(Number(scenario::limits::kHorizonStepS, scenario::limits::kMaxTrackSeconds,
                                              false, "seconds, at least one horizon step"));
  cmd->add_option("--ref-sigma-deg", a->opt.ref_sigma_deg,
                  "per-axis 1-sigma [deg] of reference frames without their own covariance (attitude0)")
      ->capture_default_str()
      ->check(Number(0.0, 10.0, true, "degrees"));
  CLI::Option* weighting =
      AddChoiceOption(cmd, "--reference-weighting", &a->opt.reference_weighting, fusion::kReferenceWeightings,
                      "stage B's weighting of the reference frames: one fixed sigma (sigma_rad, else --ref-sigma-deg), "
                      "each frame's stated covariance, or that rescaled by stage B's chi2/dof");
  AddBacWindowOption(cmd, &a->opt.stage_c.bac_window);
  cmd->add_option("--max-condition", a->opt.stage_c.bac.max_condition, "BAC condition-number limit")
      ->capture_default_str()
      ->check(Number(1.0, 1e12, true, "a condition number is >= 1"));
  CLI::Option* criterion =
      AddChoiceOption(cmd, "--criterion", &a->opt.stage_c.criterion, fusion::kBacCriteria, "BAC criterion");
  CLI::Option* score =
      AddChoiceOption(cmd, "--score-against", &a->opt.score_against, fusion::kScoreAgainsts,
                      "score against the ground truth (open loop from the true orientation) or the camera poses "
                      "mav0/attitude0 (open loop from the last aided pose, the paper's section VI)");
  CLI::Option* bac2 =
      AddBac2Option(cmd, &a->opt.stage_c.bac2_imus, "the two IMUs (0-based, imu0 = 0) of BAC-2, empty for none");
  AddAcceptSuspectFlag(cmd, &a->accept_suspect);
  AddFormatOption(cmd, &a->format);
  CLI::Option* online = cmd->add_flag(
      "--online", a->online,
      "stream the data through one streaming estimator as a live system would (IMU samples and references one at a "
      "time, references up to --aided-s, biases from --calib) and write the fused orientation per IMU sample: "
      "fused_online.csv, fused_online.tum");
  online->excludes(open_loop)->excludes(weighting)->excludes(criterion)->excludes(score)->excludes(bac2);
  cmd->add_option("--method", a->method,
                  "with --online: the streaming estimator (default " + std::string(fusion::kDefaultOnlineMethod) +
                      "; affine methods such as bac or ave are fixed at the end of the aided part and are not "
                      "streaming estimators)")
      ->needs(online)
      ->check(CLI::Validator(StreamingEstimatorProblem, "NAME"));
  cmd->callback([a] { RunFuse(*a); });
}

namespace {
const bool kRegistered = RegisterSubcommand(70, RegisterFuseCommand);
}  // namespace

}  // namespace bacsim::cli
