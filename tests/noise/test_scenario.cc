// Scenario files: the shipped library parses, bad input fails with file, line and key, the
// resolved scenario round-trips, and static recordings have the configured noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bacsim/scenario/scenario.h"
#include "bacsim/scenario/static_noise.h"
#include "bacsim/noise/allan.h"
#include "common/message_of.h"
#include "common/temp_path.h"

namespace bsc = bacsim::scenario;
using Vec3 = Eigen::Vector3d;

namespace {

const char* kShipped[] = {"paper", "white", "fast-systematic", "failing-axis", "paper-2imu"};

// In a folder of this process's own, under the names the messages are checked with.
std::string TempPath(const std::string& name) {
  const std::filesystem::path dir = bacsim::testutil::TempPath("bacsim_scenario");
  std::filesystem::create_directories(dir);
  return (dir / ("bacsim_scenario_" + name)).string();
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

// The error message of loading `text` (as file `name`), or "" when it loads.
std::string LoadError(const std::string& name, const std::string& text) {
  const std::string path = WriteFile(name, text);
  try {
    bsc::LoadScenario(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

const std::string kMinimal =
    "name: t\n"                               // line 1
    "imus:\n"                                 // line 2
    "  - name: a\n"                           // line 3
    "    preset: mpu9150\n"                   // line 4
    "  - name: b\n"                           // line 5
    "    gyroscope_noise_density: 1.0e-4\n";  // line 6

}  // namespace

TEST(Scenario, ShippedScenariosParse) {
  for (const char* name : kShipped) {
    SCOPED_TRACE(name);
    const bsc::Scenario sc = bsc::LoadScenario(bsc::FindScenarioFile(name));
    EXPECT_EQ(sc.name, name);
    EXPECT_GE(sc.imus.size(), 2u);
    for (const auto& imu : sc.imus) EXPECT_NO_THROW(bacsim::noise::Validate(imu.errors, imu.name));
  }
}

TEST(Scenario, ShippedScenariosComeFromTheBuildTreesDataFolderNotTheSources) {
  // Copied at configure time into <build>/share/bacsim/scenarios; the test program is
  // <build>/tests/noise/test_scenario.
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe");
  const std::filesystem::path build = exe.parent_path().parent_path().parent_path();
  EXPECT_EQ(std::filesystem::path(bsc::ScenarioDir()), build / "share" / "bacsim" / "scenarios");
  EXPECT_EQ(std::filesystem::path(bsc::FindScenarioFile("paper")),
            build / "share" / "bacsim" / "scenarios" / "paper.yaml");
  const std::string missing = bacsim::testutil::MessageOf([] { bsc::FindScenarioFile("no-such-scenario"); });
  EXPECT_NE(missing.find("no scenario 'no-such-scenario' (tried 'no-such-scenario' and '" +
                         (build / "share" / "bacsim" / "scenarios" / "no-such-scenario.yaml").string() + "')"),
            std::string::npos)
      << missing;
}

TEST(Scenario, PaperIsTheRigOfTheBrief) {
  const bsc::Scenario sc = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  ASSERT_EQ(sc.imus.size(), 3u);
  EXPECT_EQ(sc.imu_rate_hz, 342.0);
  EXPECT_EQ(sc.protocol.tracks, 44);
  EXPECT_EQ(sc.calibration_motion.kind, "calibration");
  const auto& e2 = sc.imus[1].errors;
  EXPECT_NEAR(e2.gyroscope_noise_density.x(), 0.005 * M_PI / 180.0, 1e-12);  // from the preset
  EXPECT_EQ(e2.scale_drift.sigma, Vec3(0.0045, 0.0015, 0.0030));
  EXPECT_NEAR(1.0 / e2.C(1, 1), 1.012, 1e-12);  // scale_error y of imu1
  // R_m_i = Rz(yaw) Ry(pitch) Rx(roll).
  const Vec3 rpy = sc.imus[1].mounting_rpy_deg * M_PI / 180.0;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                             Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
                                .toRotationMatrix();
  EXPECT_LT((sc.imus[1].R_m_i() - R).norm(), 1e-15);
}

TEST(Scenario, BaseAndOverrides) {
  const bsc::Scenario paper = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  const bsc::Scenario two = bsc::LoadScenario(bsc::FindScenarioFile("paper-2imu"));
  ASSERT_EQ(two.imus.size(), 2u);
  EXPECT_EQ(two.imus[0].name, "imu0");
  EXPECT_EQ(two.imus[0].errors.C, paper.imus[1].errors.C);
  EXPECT_EQ(two.imus[1].errors.bias_regime.sigma, paper.imus[2].errors.bias_regime.sigma);
  EXPECT_TRUE(two.protocol.bac2_imus.empty());
  EXPECT_EQ(two.camera.rate_hz, paper.camera.rate_hz);

  const bsc::Scenario fast = bsc::LoadScenario(bsc::FindScenarioFile("fast-systematic"));
  EXPECT_EQ(fast.imus[0].errors.scale_drift.sigma, paper.imus[0].errors.scale_drift.sigma);
  EXPECT_EQ(fast.imus[0].errors.scale_drift.tau_s, Vec3::Constant(0.3));
  EXPECT_LT(fast.imus[2].errors.bias_regime.mean_dwell_s.maxCoeff(), 1.0);

  const bsc::Scenario white = bsc::LoadScenario(bsc::FindScenarioFile("white"));
  for (const auto& imu : white.imus) {
    EXPECT_EQ(imu.errors.gyroscope_noise_density, white.imus[0].errors.gyroscope_noise_density);
    EXPECT_FALSE(imu.errors.scale_drift.Active());
    EXPECT_FALSE(imu.errors.bias_regime.Active());
    EXPECT_EQ(imu.errors.quantisation_lsb, 0.0);
    EXPECT_EQ(imu.errors.C, Eigen::Matrix3d::Identity());
  }
  const bsc::Scenario fail = bsc::LoadScenario(bsc::FindScenarioFile("failing-axis"));
  EXPECT_GT(fail.imus[1].errors.scale_regime.sigma.y(), 5.0 * fail.imus[0].errors.scale_regime.sigma.maxCoeff());
}

TEST(Scenario, TypoNamesFileLineAndKey) {
  const std::string err = LoadError("typo.yaml", kMinimal + "    gyroscope_nois_density: 1.0e-4\n");
  EXPECT_TRUE(Contains(err,
                       "bacsim_scenario_typo.yaml:7: unknown key "
                       "'imus[1].gyroscope_nois_density'; did you mean "
                       "'gyroscope_noise_density'?"));
  const std::string top = LoadError("typo_top.yaml", kMinimal + "motoin: {kind: static}\n");
  EXPECT_TRUE(Contains(top, ":7: unknown key 'motoin'; did you mean 'motion'?"));
  const std::string nested = LoadError("typo_nested.yaml", kMinimal + "protocol:\n  trakcs: 3\n");
  EXPECT_TRUE(Contains(nested, ":8: unknown key 'protocol.trakcs'; did you mean 'tracks'?"));
  const std::string sub = LoadError("typo_sub.yaml", kMinimal + "    bias_gm: {sigma: 1.0e-4, tau: 3.0}\n");
  EXPECT_TRUE(Contains(sub, ":7: unknown key 'imus[1].bias_gm.tau'; did you mean 'tau_s'?"));
}

TEST(Scenario, BadValuesNameFileLineAndKey) {
  const std::string neg = LoadError("neg.yaml", kMinimal + "    gyroscope_random_walk: [0, -1.0e-5, 0]\n");
  EXPECT_TRUE(Contains(neg, "neg.yaml:7: 'imus[1].gyroscope_random_walk': must be >= 0, axis y"));
  const std::string tau = LoadError("tau.yaml", kMinimal +
                                                    "    scale_drift:\n      sigma: 0.001\n"
                                                    "      tau_s: 0.0\n");
  EXPECT_TRUE(Contains(tau, "tau.yaml:9: 'imus[1].scale_drift.tau_s': must be > 0"));
  const std::string sing = LoadError("sing.yaml", kMinimal + "    C: [[1, 0, 0], [0, 1, 0], [0, 0, 0]]\n");
  EXPECT_TRUE(Contains(sing, "sing.yaml:7: 'imus[1].C'"));
  EXPECT_TRUE(Contains(sing, "singular"));
  const std::string upper = LoadError("upper.yaml", kMinimal + "    C: [[1, 0.01, 0], [0, 1, 0], [0, 0, 1]]\n");
  EXPECT_TRUE(Contains(upper, "upper.yaml:7: 'imus[1].C'"));
  EXPECT_TRUE(Contains(upper, "lower triangular"));
  EXPECT_EQ(LoadError("full.yaml", kMinimal + "    allow_full_c: true\n"
                                              "    C: [[1, 0.01, 0], [0, 1, 0], [0, 0, 1]]\n"),
            "");
  const std::string type = LoadError("type.yaml", kMinimal + "protocol: {tracks: many}\n");
  EXPECT_TRUE(Contains(type, "type.yaml:7: 'protocol.tracks': expected an integer, got 'many'"));
  const std::string vec = LoadError("vec.yaml", kMinimal + "    position_m: [1, 2]\n");
  EXPECT_TRUE(Contains(vec, "vec.yaml:7: 'imus[1].position_m': expected a number or a list of 3"));
  const std::string choice = LoadError("choice.yaml", kMinimal + "protocol: {criterion: best}\n");
  EXPECT_TRUE(Contains(choice, "'protocol.criterion': must be one of stage_b, replay"));
  const std::string missing = LoadError("missing.yaml", "name: x\nseed: 3\n");
  EXPECT_TRUE(Contains(missing, "missing.yaml:1: 'imus': missing required section"));
  const std::string preset = LoadError("preset.yaml", kMinimal + "    preset: mpu6050\n");
  EXPECT_TRUE(Contains(preset, "preset.yaml:7: 'imus[1].preset': unknown IMU preset 'mpu6050'"));
  const std::string dup = LoadError("dup.yaml", kMinimal + "  - name: a\n");
  EXPECT_TRUE(Contains(dup, "dup.yaml:7: 'imus[2].name': repeats the IMU name 'a'"));
  const std::string syntax = LoadError("syntax.yaml", "imus: [\n");
  EXPECT_TRUE(Contains(syntax, "syntax.yaml:"));
  const std::string self = LoadError("self.yaml", "base: bacsim_scenario_self.yaml\n");
  EXPECT_TRUE(Contains(self, "includes itself"));
  const std::string nobase = LoadError("nobase.yaml", "base: no_such_file.yaml\n");
  EXPECT_TRUE(Contains(nobase, "nobase.yaml:1: 'base'"));
  const std::string sched = LoadError("sched.yaml", kMinimal +
                                                        "    schedule:\n      - {t_s: 5.0, bias: 0.001}\n"
                                                        "      - {t_s: 2.0, scale: [0, 0.01, 0]}\n");
  EXPECT_TRUE(Contains(sched, "sched.yaml:9: 'imus[1].schedule[1].t_s'"));
}

// Resolving and re-parsing gives the same scenario: the resolved YAML (every double in shortest
// round-trip form) is a fixed point, and the fields compare equal.
// Constraints that used to pass the parser and fail per track after minutes of stage A (or hang,
// exhaust memory, or convert 1e300 to int), now errors at parse time with file, line and key and
// the bound.
TEST(ScenarioHardening, LateConstraintsFailAtParseTimeWithFileLineKey) {
  struct Case {
    const char* yaml;
    const char* expect;
  };
  const Case cases[] = {
      {"protocol:\n  bac_window: 301\n",
       "c.yaml:8: 'protocol.bac_window': BAC window p = 301 must be in [1, 300], the aided reference frames"},
      {"protocol:\n  max_condition: 1\n", "c.yaml:8: 'protocol.max_condition': must be > 1"},
      {"protocol:\n  max_condition: 0.5\n", "c.yaml:8: 'protocol.max_condition': must be > 1"},
      {"protocol:\n  open_loop_s: 0.04\n",
       "c.yaml:8: 'protocol.open_loop_s': must be >= 0.05 (one step of the scored horizon grid)"},
      {"motion:\n  pivot_fraction: 2\n", "c.yaml:8: 'motion.pivot_fraction': must be in [0, 1]"},
      {"calibration_motion:\n  max_tilt_deg: 95\n", "c.yaml:8: 'calibration_motion.max_tilt_deg': must be in (0, 90)"},
      {"camera:\n  width_px: 10\n", "c.yaml:8: 'camera.width_px': must be >= 16"},
      {"camera:\n  fovy_deg: 179\n", "c.yaml:8: 'camera.fovy_deg': must be in (1, 170)"},
      {"imu_rate_hz: 1e7\n",
       "c.yaml:7: 'imu_rate_hz': must be <= 10000 (the fastest MEMS gyro output rate), got 10000000"},
      {"protocol:\n  open_loop_s: 1e7\n",
       "c.yaml:8: 'protocol.open_loop_s': must be <= 3600 (simulated seconds per track)"},
      {"protocol:\n  aided_s: 1e300\n", "c.yaml:8: 'protocol.aided_s': must be <= 3600"},
      {"protocol:\n  tracks: 1000000\n", "c.yaml:8: 'protocol.tracks': must be <= 100000"},
      {"imu_rate_hz: 9000\nprotocol:\n  calibration_s: 3000\n",
       "c.yaml:7: 'imu_rate_hz': imu_rate_hz x track length = 27000000 samples per track, more than 20000000"},
      {"protocol:\n  aided_s: 0.2\n",
       "c.yaml:8: 'protocol.aided_s': must be >= 10 (aided_s x camera.rate_hz: stage B needs 10 references), got 6"},
  };
  for (const Case& c : cases) {
    EXPECT_TRUE(Contains(LoadError("c.yaml", kMinimal + c.yaml), c.expect)) << c.yaml;
  }
  // Per IMU: a dwell of 1e-9 s, a near-singular C (det 1e-5, condition number 1e6), a bad name.
  EXPECT_TRUE(Contains(LoadError("d.yaml", kMinimal + "    bias_regime: {sigma: 1e-4, mean_dwell_s: 1e-9}\n"),
                       "d.yaml:7: 'imus[1].bias_regime.mean_dwell_s': must be >= 0.001"));
  EXPECT_TRUE(Contains(LoadError("s.yaml", kMinimal + "    C: [[1, 0, 0], [0, 1, 0], [0, 0, 1.0e-5]]\n"),
                       "s.yaml:7: 'imus[1].C': C(2,2) = 1e-05 is not within 0.5 of the identity"));
  EXPECT_TRUE(Contains(LoadError("n.yaml", "name: t\nimus:\n  - name: 'a b'\n"),
                       "n.yaml:3: 'imus[0].name': must be letters, digits, '_' or '-', got 'a b'"));
  // The shipped scenarios and the defaults pass.
  EXPECT_EQ(LoadError("ok.yaml", kMinimal + "protocol:\n  bac_window: 300\n  open_loop_s: 0.05\n"), "");
}

// The protocol's choices are parsed once, into enums and 0-based indices; a bad value is an error
// at its file, line and key naming what is allowed.
TEST(Scenario, ProtocolChoicesAreTyped) {
  const std::string path =
      WriteFile("typed.yaml", kMinimal +
                                  "protocol: {bac2_imus: ' 1 , 0 ', criterion: replay, score_against: camera,\n"
                                  "           stage_a: truth, rate_hold: zero_order}\n");
  const bsc::Scenario sc = bsc::LoadScenario(path);
  EXPECT_EQ(sc.protocol.bac2_imus, (std::vector<int>{1, 0}));
  EXPECT_EQ(sc.protocol.criterion, bacsim::fusion::BacCriterion::kReplay);
  EXPECT_EQ(sc.protocol.score_against, bacsim::fusion::ScoreAgainst::kCamera);
  EXPECT_EQ(sc.protocol.stage_a, bsc::StageA::kTruth);
  EXPECT_EQ(sc.protocol.rate_hold, bacsim::fusion::RateHold::kZeroOrder);
  const std::string resolved = bsc::ResolvedScenarioYaml(sc);
  for (const char* line : {"bac2_imus: \"1,0\"", "criterion: \"replay\"", "score_against: \"camera\"",
                           "stage_a: \"truth\"", "rate_hold: \"zero_order\""})
    EXPECT_TRUE(Contains(resolved, line));
  const bsc::Scenario defaults = bsc::LoadScenario(WriteFile("defaults.yaml", kMinimal));
  EXPECT_EQ(defaults.protocol.bac2_imus, (std::vector<int>{1, 2}));
  EXPECT_EQ(defaults.protocol.criterion, bacsim::fusion::BacCriterion::kStageB);
  EXPECT_EQ(defaults.protocol.score_against, bacsim::fusion::ScoreAgainst::kTruth);
  EXPECT_EQ(defaults.protocol.stage_a, bsc::StageA::kEstimate);
  EXPECT_EQ(defaults.protocol.rate_hold, bacsim::fusion::RateHold::kLinear);

  struct Case {
    const char* yaml;
    const char* expect;
  };
  const Case cases[] = {
      {"protocol:\n  rate_hold: cubic\n",
       "p.yaml:8: 'protocol.rate_hold': must be one of linear, zero_order, got 'cubic'"},
      {"protocol:\n  stage_a: guess\n", "p.yaml:8: 'protocol.stage_a': must be one of estimate, truth, got 'guess'"},
      {"protocol:\n  score_against: ground\n",
       "p.yaml:8: 'protocol.score_against': must be one of truth, camera, got 'ground'"},
      {"protocol:\n  criterion: best\n", "p.yaml:8: 'protocol.criterion': must be one of stage_b, replay, got 'best'"},
      {"protocol:\n  bac2_imus: '1,1'\n",
       "p.yaml:8: 'protocol.bac2_imus': the two IMUs of BAC-2 must differ, got '1,1'"},
      {"protocol:\n  bac2_imus: 'a,1'\n",
       "p.yaml:8: 'protocol.bac2_imus': 'a' in 'a,1' is not an IMU number (0-based, imu0 = 0)"},
      {"protocol:\n  bac2_imus: '-1,1'\n", "p.yaml:8: 'protocol.bac2_imus': '-1' in '-1,1' is not an IMU number"},
      {"protocol:\n  bac2_imus: '0,1,2'\n", "p.yaml:8: 'protocol.bac2_imus': BAC-2 takes exactly two IMUs"},
      {"protocol:\n  bac2_imus: '1,'\n", "p.yaml:8: 'protocol.bac2_imus': '' in '1,' is not an IMU number"},
      {"protocol:\n  bac2_imus: '0,2'\n",
       "p.yaml:8: 'protocol.bac2_imus': IMU 2 does not exist: the rig has 2 IMUs, imu0..imu1 (with two IMUs BAC "
       "itself is BAC-2: give \"\")"},
  };
  for (const Case& c : cases) EXPECT_TRUE(Contains(LoadError("p.yaml", kMinimal + c.yaml), c.expect)) << c.yaml;
}

TEST(ScenarioHardening, InputFilesAreRegularAndBounded) {
  // base: /dev/zero used to read forever; a folder gave "basic_filebuf::underflow" naming no file.
  EXPECT_TRUE(Contains(LoadError("z.yaml", "base: /dev/zero\n" + kMinimal),
                       "z.yaml:1: 'base': /dev/zero: not a regular file (a character device)"));
  EXPECT_TRUE(Contains(LoadError("dir.yaml", "base: /tmp\n" + kMinimal),
                       "dir.yaml:1: 'base': /tmp: not a regular file (a folder)"));
  const std::string big = WriteFile("big.yaml", kMinimal + "# " + std::string(2 << 20, 'x') + "\n");
  try {
    bsc::LoadScenario(big);
    ADD_FAILURE() << "no error";
  } catch (const std::exception& e) {
    EXPECT_TRUE(Contains(e.what(), big + ": " + std::to_string(kMinimal.size() + 3 + (2 << 20)) +
                                       " bytes, more than the 1048576 bytes"));
  }
}

TEST(Scenario, ResolvedRoundTrip) {
  std::vector<std::string> files;
  for (const char* name : kShipped) files.push_back(bsc::FindScenarioFile(name));
  files.push_back(WriteFile("rich.yaml", kMinimal +
                                             "    allow_full_c: true\n"
                                             "    C: [[1.01, 0.002, -0.003], [0.001, 0.99, 0.004], [0, 0.1, 1.02]]\n"
                                             "    g_sensitivity: [[1e-4, 0, 0], [0, 2e-4, 0], [0, 0, 3e-4]]\n"
                                             "    schedule:\n      - {t_s: 2.0, bias: [0, 0.01, 0]}\n"
                                             "      - {t_s: 5.5, scale: 0.02}\n"
                                             "protocol: {bac2_imus: '', criterion: replay}\n"
                                             "camera: {render: false, time_offset_s: -0.0031}\n"));
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const bsc::Scenario a = bsc::LoadScenario(f);
    const std::string ya = bsc::ResolvedScenarioYaml(a);
    const bsc::Scenario b = bsc::ParseScenario(ya, "resolved.yaml");
    EXPECT_EQ(bsc::ResolvedScenarioYaml(b), ya);
    ASSERT_EQ(a.imus.size(), b.imus.size());
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.protocol.bac2_imus, b.protocol.bac2_imus);
    EXPECT_EQ(a.camera.render, b.camera.render);
    for (size_t i = 0; i < a.imus.size(); ++i) {
      const auto &p = a.imus[i].errors, &q = b.imus[i].errors;
      EXPECT_EQ(a.imus[i].name, b.imus[i].name);
      EXPECT_EQ(a.imus[i].mounting_rpy_deg, b.imus[i].mounting_rpy_deg);
      EXPECT_EQ(p.C, q.C);
      EXPECT_EQ(p.allow_full_c, q.allow_full_c);
      EXPECT_EQ(p.gyroscope_noise_density, q.gyroscope_noise_density);
      EXPECT_EQ(p.quantisation_lsb, q.quantisation_lsb);
      EXPECT_EQ(p.scale_drift.tau_s, q.scale_drift.tau_s);
      EXPECT_EQ(p.bias_regime.sigma, q.bias_regime.sigma);
      EXPECT_EQ(p.g_sensitivity, q.g_sensitivity);
      EXPECT_EQ(p.temperature.ramp_degc_per_s, q.temperature.ramp_degc_per_s);
      ASSERT_EQ(p.schedule.size(), q.schedule.size());
      for (size_t k = 0; k < p.schedule.size(); ++k) {
        EXPECT_EQ(p.schedule[k].t_s, q.schedule[k].t_s);
        EXPECT_EQ(p.schedule[k].bias, q.schedule[k].bias);
        EXPECT_EQ(p.schedule[k].scale, q.schedule[k].scale);
      }
    }
  }
  const std::string out = TempPath("resolved_out.yaml");
  bsc::WriteResolvedScenario(bsc::LoadScenario(files[0]), out);
  EXPECT_EQ(bsc::ResolvedScenarioYaml(bsc::LoadScenario(out)), bsc::ResolvedScenarioYaml(bsc::LoadScenario(files[0])));
}

namespace {
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  return f;
}
}  // namespace

// The static CSV: EuRoC header, one row per sample, values equal to the simulator's, and white.yaml's
// white noise density recovered by the Allan deviation at 1 s (300 s: standard error ~4 %, tol 10 %).
TEST(StaticNoise, CsvHasHeaderRowsAndNoiseStatistics) {
  const bsc::Scenario sc = bsc::LoadScenario(bsc::FindScenarioFile("white"));
  const std::string path = TempPath("static.csv");
  const double seconds = 300.0;
  const long long rows = bsc::WriteStaticNoiseCsv(sc, 1, seconds, 17, path);
  EXPECT_EQ(rows, static_cast<long long>(seconds * sc.imu_rate_hz));
  const auto expected = bsc::StaticReadings(sc, 1, seconds, 17);
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]");
  std::vector<std::vector<double>> w(3);
  long long k = 0, last_ns = -1;
  while (std::getline(in, line)) {
    const auto f = SplitCsv(line);
    ASSERT_EQ(f.size(), 4u) << line;
    const long long t_ns = std::stoll(f[0]);
    EXPECT_GT(t_ns, last_ns);
    EXPECT_NEAR(t_ns, k * 1e9 / sc.imu_rate_hz, 0.5);
    last_ns = t_ns;
    for (int a = 0; a < 3; ++a) {
      const double v = std::stod(f[1 + a]);
      ASSERT_EQ(v, expected[k][a]) << "row " << k;
      w[a].push_back(v);
    }
    ++k;
  }
  EXPECT_EQ(k, rows);
  for (int a = 0; a < 3; ++a) {
    const double adev =
        bacsim::noise::OverlappingAllanDeviation(w[a], sc.imu_rate_hz, {std::llround(sc.imu_rate_hz)})[0].adev;
    const double N = sc.imus[1].errors.gyroscope_noise_density[a];
    EXPECT_NEAR(adev / N, 1.0, 0.10) << "axis " << a;
  }
  // Reproducible per seed, different for another seed.
  EXPECT_EQ(bsc::StaticReadings(sc, 1, 1.0, 17)[100], expected[100]);
  EXPECT_NE(bsc::StaticReadings(sc, 1, 1.0, 18)[100], expected[100]);
  EXPECT_THROW(bsc::WriteStaticNoiseCsv(sc, 3, 1.0, 1, path), std::invalid_argument);
  EXPECT_THROW(bsc::WriteStaticNoiseCsv(sc, 0, -1.0, 1, path), std::invalid_argument);
  EXPECT_THROW(bsc::WriteStaticNoiseCsv(sc, 0, 1.0, 1, "/no/such/dir/x.csv"), std::runtime_error);
}
