// bacsim sessions end to end (experiments/sessions.h): two sessions of simulated recordings in the
// EuRoC layout (a 30 s calibration recording each, then 16 s recordings; the reference 10 Hz and
// 0.2 s ahead of the IMUs, as test_evaluate_e2e writes them), evaluated and pooled. The pool must be
// the per-recording results renumbered, the per-session summaries ComputeSummary over their
// windows, a resume and two shards byte-identical to one run, and a bad collection or a folder of
// another collection refused with the file, line and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "bacsim/data/calibration_io.h"
#include "bacsim/core/text_io.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/pipeline/sessions.h"
#include "bacsim/sim/driver.h"
#include "common/message_of.h"

namespace bsc = bacsim::scenario;
namespace brs = bacsim::results;
namespace bpl = bacsim::pipeline;
namespace bf = bacsim::fusion;
namespace bs = bacsim::sim;
namespace bd = bacsim::data;
namespace fs = std::filesystem;
using bacsim::testutil::MessageOf;

namespace {

constexpr int64_t kEpochNs = 1700000000000000000;
constexpr double kRefOffsetS = 0.2;

// The rig and IMU errors of test_evaluate_e2e: the `paper` scenario's IMUs, a 0.02 deg camera.
bs::RigSpec Rig() {
  bs::RigSpec rig = bs::DefaultRigSpec();
  rig.camera.time_offset_s = 0.0;
  rig.camera.synthetic_noise_deg = 0.02;
  const bsc::Scenario paper = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  for (size_t i = 0; i < rig.imus.size() && i < paper.imus.size(); ++i) rig.imus[i].errors = paper.imus[i].errors;
  return rig;
}

int64_t Ns(double t_s) { return kEpochNs + static_cast<int64_t>(std::llround(t_s * 1e9)); }

// A recording of `duration_s` (track `track` of seed 77): imuK/data.csv + sensor.yaml, every third
// camera frame as a 10 Hz attitude0 kRefOffsetS ahead, and the truth as state_groundtruth_estimate0.
void WriteRecording(const fs::path& dir, double duration_s, uint64_t track) {
  bs::SimOptions o;
  o.duration_s = duration_s;
  const bd::Track t = bs::SimulateTrack(Rig(), bs::MotionParams{}, o, 77, track);
  for (int i = 0; i < t.NumImus(); ++i) {
    const fs::path d = dir / "mav0" / ("imu" + std::to_string(i));
    fs::create_directories(d);
    std::ofstream f(d / "data.csv");
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n";
    f.precision(17);
    for (int k = 0; k < t.NumImuSamples(); ++k) {
      f << Ns(t.t_imu_s[k]);
      for (int a = 0; a < 3; ++a) f << "," << t.w_meas.w(3 * i + a, k);
      f << "\n";
    }
    std::ofstream y(d / "sensor.yaml");
    const Eigen::Matrix3d R = t.calib_true[i].R_m_i;
    y << "sensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) y << (r || c ? ", " : "") << (r < 3 && c < 3 ? R(r, c) : (r == c ? 1.0 : 0.0));
    y << "]\nrate_hz: 342\n";
  }
  const fs::path a = dir / "mav0" / "attitude0";
  fs::create_directories(a);
  std::ofstream f(a / "data.csv");
  f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  f.precision(17);
  for (int j = 0; j < t.NumFrames(); j += 3) {
    if (!t.ref_valid[j] || t.t_cam_exposure_s[j] < 0.5 || t.t_cam_exposure_s[j] > duration_s - 0.5) continue;
    const Eigen::Quaterniond q(t.R_w_m_ref[j]);
    f << Ns(t.t_cam_exposure_s[j] + kRefOffsetS) << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z()
      << "\n";
  }
  const fs::path g = dir / "mav0" / "state_groundtruth_estimate0";
  fs::create_directories(g);
  std::ofstream gt(g / "data.csv");
  gt << "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bw_x,bw_y,bw_z,ba_x,ba_y,ba_z\n";
  gt.precision(17);
  for (int k = 0; k < t.NumImuSamples(); ++k) {
    const Eigen::Quaterniond q(t.R_w_m[k]);
    gt << Ns(t.t_imu_s[k]) << "," << t.p_w_m[k].x() << "," << t.p_w_m[k].y() << "," << t.p_w_m[k].z() << "," << q.w()
       << "," << q.x() << "," << q.y() << "," << q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream os;
  os << f.rdbuf();
  return f ? os.str() : "(unreadable " + p.string() + ")";
}

void WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
}

const char* kCollection =
    "# two sessions\n"
    "sessions:\n"
    "  - name: morning\n"
    "    calibration: cal_morning\n"
    "    recordings: [flight1, flight2]\n"
    "  - name: afternoon\n"
    "    calibration: cal_afternoon\n"
    "    recordings:\n"
    "      - flight3\n";

// The pooled files a run writes, and those of the sessions.
const std::vector<std::string> kPooledFiles = {"tracks.csv",
                                               "axis_choice.csv",
                                               "exclusions.csv",
                                               "summary.json",
                                               "sessions.csv",
                                               "sessions/morning/summary.json",
                                               "sessions/afternoon/summary.json"};

class SessionsE2e : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: CTest runs each test of the suite as its own process, in parallel.
    root_ = fs::temp_directory_path() / ("bacsim_test_sessions_e2e." + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    WriteRecording(root_ / "cal_morning", 30.0, 100);
    WriteRecording(root_ / "flight1", 16.0, 0);
    WriteRecording(root_ / "flight2", 16.0, 1);
    WriteRecording(root_ / "cal_afternoon", 30.0, 101);
    WriteRecording(root_ / "flight3", 16.0, 2);
    WriteFile(root_ / "collection.yaml", kCollection);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static bpl::SessionsOptions Options() {
    bpl::SessionsOptions o;
    o.evaluate.aided_s = 4.0;
    o.evaluate.open_loop_s = 2.0;
    o.evaluate.stride_s = 3.0;
    o.evaluate.ref_sigma_deg = 0.02;
    return o;
  }

  // The collection in one process, unsharded, into root_/out_whole (once per process).
  static const bpl::SessionsResult& Whole() {
    static const bpl::SessionsResult r =
        bpl::RunSessions((root_ / "collection.yaml").string(), (root_ / "out_whole").string(), Options());
    return r;
  }

  static fs::path root_;
};
fs::path SessionsE2e::root_;

const std::vector<std::pair<std::string, std::string>> kRecordings = {
    {"morning", "flight1"}, {"morning", "flight2"}, {"afternoon", "flight3"}};

TEST_F(SessionsE2e, PoolIsThePerRecordingWindowsRenumbered) {
  const bpl::SessionsResult& whole_ = Whole();
  ASSERT_TRUE(whole_.pooled);
  EXPECT_EQ(whole_.evaluated, 3);
  EXPECT_TRUE(whole_.summary.verdict_withheld.empty());
  const fs::path out = root_ / "out_whole";
  std::vector<brs::TrackScores> concat;
  std::map<std::string, std::vector<brs::TrackScores>> by_session;
  for (const auto& [s, r] : kRecordings) {
    std::vector<brs::TrackScores> w = brs::ReadResultFolder((out / "sessions" / s / r).string());
    EXPECT_GE(w.size(), 3u) << s << "/" << r;
    for (auto& x : w) {
      x.track = static_cast<int>(concat.size());
      concat.push_back(x);
      by_session[s].push_back(x);
    }
  }
  EXPECT_EQ(whole_.summary.tracks_total, static_cast<int>(concat.size()));
  const fs::path mine = root_ / "concat";
  fs::create_directories(mine);
  brs::WriteResultFolder(mine.string(), concat);
  for (const char* f : {"tracks.csv", "axis_choice.csv", "exclusions.csv"})
    EXPECT_EQ(Slurp(out / f), Slurp(mine / f)) << f;

  // Per session: ComputeSummary over its windows, with the run's seed.
  ASSERT_EQ(whole_.sessions.size(), 2u);
  brs::SummaryOptions so;
  so.seed = Options().evaluate.seed;
  for (const auto& b : whole_.sessions) {
    ASSERT_TRUE(b.summarized) << b.name;
    const brs::ExperimentSummary want = brs::ComputeSummary(by_session[b.name], so);
    EXPECT_EQ(b.windows, static_cast<int>(by_session[b.name].size()));
    EXPECT_EQ(b.summary.tracks_included, want.tracks_included);
    ASSERT_EQ(b.summary.methods.size(), want.methods.size());
    for (size_t m = 0; m < want.methods.size(); ++m) {
      ASSERT_EQ(b.summary.methods[m].horizons.size(), want.methods[m].horizons.size());
      for (size_t q = 0; q < want.methods[m].horizons.size(); ++q) {
        const auto &got = b.summary.methods[m].horizons[q], &exp = want.methods[m].horizons[q];
        EXPECT_EQ(got.mean_rad, exp.mean_rad) << b.name << " " << want.methods[m].method;
        EXPECT_EQ(got.verdict, exp.verdict) << b.name << " " << want.methods[m].method;
        if (!std::isnan(exp.p_holm)) {
          EXPECT_EQ(got.p_holm, exp.p_holm);
        }
      }
    }
  }
  // sessions.csv: a row per session, method and report horizon, from those summaries.
  const std::string csv = Slurp(out / "sessions.csv");
  EXPECT_EQ(csv.rfind("session,recordings,windows_included,method,horizon_s,mean_rad,improvement_pct,verdict\n", 0),
            0u);
  const auto* bac = whole_.sessions[0].summary.Find("bac");
  ASSERT_NE(bac, nullptr);
  EXPECT_NE(csv.find("morning,2," + std::to_string(whole_.sessions[0].windows_included) + ",bac,1,"), std::string::npos)
      << csv;
  // The pool's metadata names each recording with its windows and offsets.
  const std::string summary = Slurp(out / "summary.json");
  EXPECT_NE(summary.find("\"recording_morning/flight2\": \"tracks "), std::string::npos);
  EXPECT_NE(summary.find("; offsets: imu1 "), std::string::npos);
  EXPECT_NE(summary.find("); reference "), std::string::npos);
  EXPECT_NE(summary.find("\"session_afternoon\": \"calibration: recording cal_afternoon"), std::string::npos);
}

// A session's stage A is the one `evaluate FIRST --calibration CAL` computes, and its first
// recording scores exactly as that command scores it.
TEST_F(SessionsE2e, StageAIsEvaluateWithTheCalibrationRecording) {
  ASSERT_TRUE(Whole().pooled);  // root_/out_whole
  bpl::EvaluateOptions eo = Options().evaluate;
  eo.calibration_dir = (root_ / "cal_morning").string();
  const bpl::EvaluateResult direct =
      bpl::EvaluateRecording((root_ / "flight1").string(), (root_ / "direct_flight1").string(), eo);
  const bf::StageAResult file =
      bd::ReadCalibrationYaml((root_ / "out_whole" / "sessions" / "morning" / "calib.yaml").string());
  ASSERT_EQ(file.calibs.size(), direct.stage_a.calibs.size());
  for (size_t i = 0; i < file.calibs.size(); ++i) {
    EXPECT_EQ(file.calibs[i].C, direct.stage_a.calibs[i].C) << i;
    EXPECT_EQ(file.calibs[i].R_m_i, direct.stage_a.calibs[i].R_m_i) << i;
  }
  for (const char* f : {"tracks.csv", "axis_choice.csv", "exclusions.csv"})
    EXPECT_EQ(Slurp(root_ / "direct_flight1" / f), Slurp(root_ / "out_whole" / "sessions" / "morning" / "flight1" / f))
        << f;
}

TEST_F(SessionsE2e, ResumeReevaluatesOnlyTheUnfinishedRecording) {
  ASSERT_TRUE(Whole().pooled);  // root_/out_whole
  const fs::path out = root_ / "out_resume";
  fs::remove_all(out);
  fs::copy(root_ / "out_whole", out, fs::copy_options::recursive);
  for (const auto& f : kPooledFiles) fs::remove(out / f);
  fs::remove(out / "sessions" / "morning" / "flight2" / "done");
  bpl::SessionsOptions o = Options();
  o.resume = true;
  const bpl::SessionsResult r = bpl::RunSessions((root_ / "collection.yaml").string(), out.string(), o);
  EXPECT_EQ(r.evaluated, 1);
  EXPECT_EQ(r.resumed, 2);
  ASSERT_TRUE(r.pooled);
  for (const auto& f : kPooledFiles) EXPECT_EQ(Slurp(out / f), Slurp(root_ / "out_whole" / f)) << f;
  // A rerun with nothing left only pools.
  const bpl::SessionsResult again = bpl::RunSessions((root_ / "collection.yaml").string(), out.string(), Options());
  EXPECT_EQ(again.evaluated, 0);
  EXPECT_TRUE(again.pooled);
}

TEST_F(SessionsE2e, TwoShardsThenAPoolingRunEqualOneRun) {
  ASSERT_TRUE(Whole().pooled);  // root_/out_whole
  const fs::path out = root_ / "out_shards";
  fs::remove_all(out);
  const std::string coll = (root_ / "collection.yaml").string();
  bpl::SessionsOptions o = Options();
  o.shard = brs::ParseShard("1/2");
  const bpl::SessionsResult a = bpl::RunSessions(coll, out.string(), o);
  EXPECT_EQ(a.evaluated, 2);  // recordings 0 and 2
  EXPECT_FALSE(a.pooled);
  EXPECT_EQ(a.missing, std::vector<std::string>{"morning/flight2"});
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  o.shard = brs::ParseShard("2/2");
  const bpl::SessionsResult b = bpl::RunSessions(coll, out.string(), o);
  EXPECT_EQ(b.evaluated, 1);
  EXPECT_TRUE(b.pooled);  // the last shard finds every recording done
  for (const auto& f : kPooledFiles) fs::remove(out / f);
  const bpl::SessionsResult c = bpl::RunSessions(coll, out.string(), Options());
  EXPECT_EQ(c.evaluated, 0);
  ASSERT_TRUE(c.pooled);
  for (const auto& f : kPooledFiles) EXPECT_EQ(Slurp(out / f), Slurp(root_ / "out_whole" / f)) << f;
}

TEST_F(SessionsE2e, AFolderOfAnotherCollectionOrOptionsIsRefused) {
  ASSERT_TRUE(Whole().pooled);  // root_/out_whole
  const fs::path other = root_ / "other.yaml";
  WriteFile(other, "sessions:\n  - name: morning\n    calibration: cal_morning\n    recordings: [flight1]\n");
  const std::string out = (root_ / "out_whole").string();
  const std::string m = MessageOf([&] { bpl::RunSessions(other.string(), out, Options()); });
  EXPECT_NE(m.find("holds a different collection run"), std::string::npos) << m;
  bpl::SessionsOptions o = Options();
  o.evaluate.aided_s = 5.0;
  const std::string m2 = MessageOf([&] { bpl::RunSessions((root_ / "collection.yaml").string(), out, o); });
  EXPECT_NE(m2.find("options differ: aided_s 4 there, 5 here"), std::string::npos) << m2;
  // A folder holding something else, and --resume of a folder holding nothing.
  const fs::path full = root_ / "full";
  fs::create_directories(full);
  WriteFile(full / "keep.txt", "mine\n");
  EXPECT_NE(MessageOf([&] {
              bpl::RunSessions((root_ / "collection.yaml").string(), full.string(), Options());
            }).find("is not empty and holds no collection"),
            std::string::npos);
  o = Options();
  o.resume = true;
  EXPECT_NE(MessageOf([&] {
              bpl::RunSessions((root_ / "collection.yaml").string(), (root_ / "nothing").string(), o);
            }).find("--resume"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(root_ / "nothing"));
}

TEST_F(SessionsE2e, ABadCollectionNamesFileLineAndKey) {
  const fs::path bad = root_ / "bad.yaml";
  const std::string b = bad.string();
  const auto message = [&](const std::string& text) {
    WriteFile(bad, text);
    return MessageOf([&] { bpl::ReadCollection(b); });
  };
  const std::string head = "sessions:\n  - name: morning\n    calibration: cal_morning\n";
  EXPECT_NE(message(head + "    recordings: [flight1]\n    recording: [flight2]\n")
                .find(b + ":5: unknown key 'sessions[0].recording'; did you mean 'recordings'?"),
            std::string::npos);
  EXPECT_NE(message(head + "    recordings:\n      - flight1\n      - flight9\n")
                .find(b + ":6: 'sessions[0].recordings[1]': " + (root_ / "flight9").string() + ": no such folder"),
            std::string::npos);
  EXPECT_NE(message("sessions:\n  - name: morning\n    calibration: cal_nowhere\n    recordings: [flight1]\n")
                .find(b + ":3: 'sessions[0].calibration': " + (root_ / "cal_nowhere").string() + ": no such folder"),
            std::string::npos);
  EXPECT_NE(message(head + "    recordings: [flight1]\n  - name: morning\n    calibration: cal_afternoon\n"
                           "    recordings: [flight2]\n")
                .find(b + ":5: 'sessions[1].name': duplicate session name 'morning' (also sessions[0].name at line 2)"),
            std::string::npos);
  EXPECT_NE(message(head + "    recordings: [flight1]\n  - name: later\n    calibration: cal_afternoon\n"
                           "    recordings: [flight2, ./flight1]\n")
                .find(b + ":7: 'sessions[1].recordings[1]': './flight1' is listed twice (also "
                          "sessions[0].recordings[0] at line 4)"),
            std::string::npos);
  EXPECT_NE(message("sessions:\n  - name: morning\n    recordings: [flight1]\n")
                .find(b + ":2: 'sessions[0].calibration': missing"),
            std::string::npos);
  EXPECT_NE(message(head).find(b + ":2: 'sessions[0].recordings': missing"), std::string::npos);
  EXPECT_NE(message(head + "    recordings: [cal_morning]\n").find("is also a calibration recording"),
            std::string::npos);
}

// Trust: a recording that fails withholds the pooled verdict, naming it; with accept_suspect it is
// left out, named, and the verdict over the others stands. A suspect recording (its done file
// carries the self-check's findings) likewise, but it is pooled when not accepted.
TEST_F(SessionsE2e, FailedAndSuspectRecordingsWithholdTheVerdictOrAreLeftOut) {
  const bpl::SessionsResult& whole_ = Whole();
  const fs::path broken = root_ / "broken";
  fs::remove_all(broken);
  fs::copy(root_ / "flight3", broken, fs::copy_options::recursive);
  fs::remove_all(broken / "mav0" / "attitude0");
  fs::remove_all(broken / "mav0" / "state_groundtruth_estimate0");  // no reference at all
  const fs::path coll = root_ / "with_broken.yaml";
  WriteFile(coll, std::string(kCollection) + "      - broken\n");
  const fs::path out = root_ / "out_broken";
  fs::remove_all(out);
  const bpl::SessionsResult r = bpl::RunSessions(coll.string(), out.string(), Options());
  ASSERT_TRUE(r.pooled);
  EXPECT_EQ(r.evaluated, 4);
  ASSERT_EQ(r.summary.verdict_withheld.size(), 1u);
  EXPECT_NE(r.summary.verdict_withheld[0].find("recording afternoon/broken failed: "), std::string::npos)
      << r.summary.verdict_withheld[0];
  EXPECT_NE(r.summary.verdict_withheld[0].find("no reference orientation"), std::string::npos);
  EXPECT_EQ(r.summary.tracks_total, whole_.summary.tracks_total);
  EXPECT_FALSE(r.sessions[1].summary.verdict_withheld.empty());
  EXPECT_TRUE(r.sessions[0].summary.verdict_withheld.empty());

  bpl::SessionsOptions o = Options();
  o.accept_suspect = true;
  const bpl::SessionsResult acc = bpl::RunSessions(coll.string(), out.string(), o);
  EXPECT_EQ(acc.evaluated, 0);
  ASSERT_EQ(acc.left_out.size(), 1u);
  EXPECT_EQ(acc.left_out[0].rfind("afternoon/broken: failed: ", 0), 0u) << acc.left_out[0];
  EXPECT_TRUE(acc.summary.verdict_withheld.empty());
  for (const char* f : {"tracks.csv", "axis_choice.csv", "exclusions.csv"})
    EXPECT_EQ(Slurp(out / f), Slurp(root_ / "out_whole" / f)) << f;
  EXPECT_NE(Slurp(out / "summary.json").find("\"left_out_afternoon/broken\": \"failed: "), std::string::npos);

  // flight1 suspect: pooled with the verdict withheld, or left out.
  {
    std::ofstream f(out / "sessions" / "morning" / "flight1" / "done", std::ios::app);
    f << "suspect=AVE's error at 0 s is not 0 (test)\n";
  }
  const bpl::SessionsResult sus = bpl::RunSessions(coll.string(), out.string(), Options());
  EXPECT_EQ(sus.summary.tracks_total, whole_.summary.tracks_total);
  ASSERT_EQ(sus.summary.verdict_withheld.size(), 2u);
  EXPECT_EQ(sus.summary.verdict_withheld[0], "recording morning/flight1 suspect: AVE's error at 0 s is not 0 (test)");
  const bpl::SessionsResult sus_acc = bpl::RunSessions(coll.string(), out.string(), o);
  ASSERT_EQ(sus_acc.left_out.size(), 2u);
  EXPECT_EQ(sus_acc.left_out[0], "morning/flight1: suspect: AVE's error at 0 s is not 0 (test)");
  EXPECT_TRUE(sus_acc.summary.verdict_withheld.empty());
  EXPECT_LT(sus_acc.summary.tracks_total, whole_.summary.tracks_total);
  EXPECT_EQ(sus_acc.sessions[0].recordings, 1);

  // A session whose stage-A evaluation was suspect (stage_a.txt): once for the session, or every
  // recording of it left out.
  {
    std::ofstream f(out / "sessions" / "afternoon" / "stage_a.txt", std::ios::app);
    f << "suspect=stage A's chi2 is off (test)\n";
  }
  const bpl::SessionsResult a_sus = bpl::RunSessions(coll.string(), out.string(), Options());
  ASSERT_EQ(a_sus.summary.verdict_withheld.size(), 3u);
  EXPECT_EQ(a_sus.summary.verdict_withheld[1],
            "session afternoon: stage A (evaluate flight3 --calibration cal_afternoon) is suspect: stage A's chi2 is "
            "off (test)");
  const bpl::SessionsResult a_acc = bpl::RunSessions(coll.string(), out.string(), o);
  ASSERT_EQ(a_acc.left_out.size(), 3u);
  EXPECT_EQ(a_acc.left_out[1],
            "afternoon/flight3: its session's stage A (evaluate flight3 --calibration "
            "cal_afternoon) is suspect: stage A's chi2 is off (test)");
  EXPECT_EQ(a_acc.sessions[1].recordings, 0);
  EXPECT_FALSE(a_acc.sessions[1].summarized);
  EXPECT_NE(Slurp(out / "sessions.csv").find("afternoon,0,0,,,,,no window included\n"), std::string::npos);
}

}  // namespace
