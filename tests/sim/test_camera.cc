// Camera pipeline: tag texture, OSMesa render, pixel noise, AprilTag board pose.
#include <gtest/gtest.h>
#include <unistd.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <set>
#include <sstream>

#include "bacsim/core/so3.h"
#include "bacsim/sim/board_pose.h"
#include "bacsim/sim/camera.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/render.h"
#include "bacsim/sim/tag_board.h"
#include "bacsim/sim/tag_tracking.h"

namespace bacsim::sim {
namespace {

using core::Mat3;
using core::Vec3;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// One scratch folder per test process, removed when the process exits.
std::string TempDir() {
  struct Scratch {
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("bacsim_test_camera_" + std::to_string(::getpid()));
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Scratch scratch;
  std::filesystem::create_directories(scratch.dir);
  return scratch.dir.string();
}

// A screen box with the board texture on its +z face (z = 0) and a free body "rig" whose frame is
// {M}, carrying camera "cam0" (MuJoCo camera axes x, -y, -z of {M}).
struct Scene {
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  TagBoard board;
  CameraParams camera;

  // With an occluder: a dark 6 x 6 cm card on a free joint (qpos 7..13), out of sight below the
  // screen until PlaceOccluder.
  explicit Scene(const ScreenParams& screen = {}, const CameraParams& cam = {}, bool occluder = false) : camera(cam) {
    board = MakeTagBoard(screen);
    const std::string png = TempDir() + "/board.png";
    WriteTagBoardPng(board, 8, png);
    std::ostringstream xml;
    xml << "<mujoco><visual><global offwidth='" << cam.width_px << "' offheight='" << cam.height_px
        << "'/><quality offsamples='0'/></visual>"
        << "<asset><texture name='tags' type='2d' file='" << png << "'/>"
        << "<material name='screen' texture='tags' texrepeat='1 1' emission='1' specular='0' "
           "shininess='0' reflectance='0'/></asset><worldbody>"
        << "<body name='screen' pos='0 0 -0.005'><geom name='screen_face' type='box' size='" << 0.5 * board.width_m
        << " " << 0.5 * board.height_m << " 0.005' material='screen'/></body>"
        << "<body name='rig'><freejoint name='rig_free'/><geom type='box' size='0.01 0.01 0.01' "
           "pos='0 0 -0.03' rgba='0.2 0.2 0.2 1' contype='0' conaffinity='0'/>"
        << "<camera name='cam0' xyaxes='1 0 0 0 -1 0' fovy='" << cam.fovy_deg << "'/></body>"
        << (occluder ? "<body name='occluder' pos='0 0 -1'><freejoint name='occluder_free'/><geom type='box' "
                       "size='0.03 0.03 0.001' rgba='0.1 0.1 0.1 1' contype='0' conaffinity='0'/></body>"
                     : "")
        << "</worldbody></mujoco>";
    const std::string path = TempDir() + "/scene.xml";
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(xml.str().c_str(), f);
    std::fclose(f);
    char error[1000] = "";
    model.reset(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
    if (!model) throw std::runtime_error(std::string("test scene: ") + error);
    data.reset(mj_makeData(model.get()));
  }

  // Puts the occluder's centre at p_w (flat, parallel to the screen).
  void PlaceOccluder(const Vec3& p_w) {
    double* qpos = data->qpos + 7;
    qpos[0] = p_w.x(), qpos[1] = p_w.y(), qpos[2] = p_w.z();
    qpos[3] = 1.0, qpos[4] = qpos[5] = qpos[6] = 0.0;
    mj_forward(model.get(), data.get());
  }

  // Places {M} at p_w_m with orientation R_w_m.
  void SetPose(const Mat3& R_w_m, const Vec3& p_w_m) {
    const Eigen::Quaterniond q(R_w_m);
    double* qpos = data->qpos;
    qpos[0] = p_w_m.x(), qpos[1] = p_w_m.y(), qpos[2] = p_w_m.z();
    qpos[3] = q.w(), qpos[4] = q.x(), qpos[5] = q.y(), qpos[6] = q.z();
    mj_forward(model.get(), data.get());
  }
};

// Looking straight down at the screen from height h: {M} z = -z of {W}, x = +x, y = -y.
Mat3 LookingDown() { return Vec3(1.0, -1.0, -1.0).asDiagonal(); }

// A camera at distance h along the ray from the board centre tilted by (ax, ay), looking at the
// board centre, rolled by rz about its axis.
void TiltedPose(double ax_rad, double ay_rad, double rz_rad, double h_m, Mat3* R_w_m, Vec3* p_w_m) {
  *R_w_m = core::Rx(ax_rad) * core::Ry(ay_rad) * LookingDown() * core::Rz(rz_rad);
  *p_w_m = -h_m * R_w_m->col(2);
}

::testing::AssertionResult RotationNear(const Mat3& R_a, const Mat3& R_b, double tol_deg) {
  const double err_deg = core::AngleBetween(R_a, R_b) / kDeg;
  if (err_deg <= tol_deg) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "rotation error " << err_deg << " deg > " << tol_deg;
}

TEST(TagBoard, LayoutOnCellGridAndCornerOrder) {
  const TagBoard b = MakeTagBoard(ScreenParams{});
  ASSERT_EQ(b.ids.size(), 6u);
  EXPECT_EQ(b.ids.front(), 0);
  // Row-major from the top left: tag 0 is top left, tag 2 top right, tag 3 bottom left.
  EXPECT_LT(b.centers_w[0].x(), b.centers_w[1].x());
  EXPECT_GT(b.centers_w[0].y(), b.centers_w[3].y());
  const auto c = b.CornersW(0);
  const double s = b.params.tag_size_m;
  EXPECT_NEAR((c[1] - c[0]).norm(), s, 1e-12);
  EXPECT_NEAR(c[1].x() - c[0].x(), s, 1e-12);  // p0 -> p1 along +x
  EXPECT_NEAR(c[2].y() - c[1].y(), s, 1e-12);  // p1 -> p2 along +y
  EXPECT_THROW(b.CornersW(6), std::out_of_range);
  ScreenParams bad;
  bad.tag_size_m = 0.0;
  EXPECT_THROW(MakeTagBoard(bad), std::invalid_argument);
}

TEST(TagBoard, TextureDecodesToIntendedIdsAtIntendedCorners) {
  ScreenParams sp;
  sp.rows = 3;
  sp.cols = 4;
  sp.gap_m = 0.03;
  const TagBoard b = MakeTagBoard(sp);
  const int ppc = 6;
  const std::string png = TempDir() + "/decode.png";
  WriteTagBoardPng(b, ppc, png);
  const GreyImage im = ReadGreyPng(png);
  const double texel_m = b.params.tag_size_m / 8.0 / ppc;
  EXPECT_EQ(im.width_px, static_cast<int>(std::lround(b.width_m / texel_m)));
  DetectorParams dp;
  dp.quad_decimate = 1.0;
  const TagDetector detector(dp);
  const auto dets = detector.Detect(im);
  std::set<int> ids;
  for (const TagDetection& d : dets) {
    ids.insert(d.id);
    EXPECT_EQ(d.hamming, 0);
    ASSERT_GE(d.id, 0);
    ASSERT_LT(d.id, 12);
    const auto corners = b.CornersW(d.id);
    for (int k = 0; k < 4; ++k) {
      // Texture pixel of the corner (pixel centres at +0.5, image up = +y).
      const double u = (corners[k].x() + 0.5 * b.width_m) / texel_m;
      const double v = (0.5 * b.height_m - corners[k].y()) / texel_m;
      EXPECT_NEAR(d.corners_px[k].x(), u, 0.6) << "tag " << d.id << " corner " << k;
      EXPECT_NEAR(d.corners_px[k].y(), v, 0.6) << "tag " << d.id << " corner " << k;
    }
  }
  EXPECT_EQ(ids.size(), 12u);
  EXPECT_EQ(dets.size(), 12u);
}

TEST(TagBoard, UnwritablePathThrows) {
  const TagBoard b = MakeTagBoard(ScreenParams{});
  EXPECT_THROW(WriteTagBoardPng(b, 4, "/nonexistent_dir/x.png"), std::runtime_error);
  EXPECT_THROW(WriteTagBoardPng(b, 0, TempDir() + "/x.png"), std::invalid_argument);
}

TEST(Intrinsics, FromFovy) {
  CameraParams p;
  p.fovy_deg = 60.0;
  const Intrinsics k = Intrinsics::FromParams(p);
  EXPECT_NEAR(k.fy_px, 240.0 / std::tan(30.0 * kDeg), 1e-9);
  EXPECT_EQ(k.fx_px, k.fy_px);
  EXPECT_EQ(k.cx_px, 320.0);
  EXPECT_EQ(k.cy_px, 240.0);
  Eigen::Vector2d uv;
  EXPECT_FALSE(k.Project(Vec3(0, 0, -1), &uv));
}

TEST(PixelNoise, SeededDeterministicAndGaussian) {
  GreyImage a, b, c;
  a.Resize(640, 480);
  std::fill(a.px.begin(), a.px.end(), 128);
  b = a;
  c = a;
  const PixelNoise n1(3.0, 42), n2(3.0, 42), n3(3.0, 43);
  n1.Apply(7, &a);
  n2.Apply(7, &b);
  n3.Apply(7, &c);
  EXPECT_EQ(a.px, b.px);
  EXPECT_NE(a.px, c.px);
  GreyImage d = b;
  std::fill(d.px.begin(), d.px.end(), 128);
  n1.Apply(8, &d);
  EXPECT_NE(a.px, d.px);  // another frame, another stream
  // Moments over 307200 pixels: the noise after rounding has variance sigma^2 + 1/12.
  double sum = 0.0, sum2 = 0.0;
  for (uint8_t v : a.px) {
    sum += v - 128.0;
    sum2 += (v - 128.0) * (v - 128.0);
  }
  const double n = static_cast<double>(a.px.size());
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.03);  // 5 standard errors
  EXPECT_NEAR(std::sqrt(var), std::sqrt(9.0 + 1.0 / 12.0), 0.03);
  EXPECT_THROW(PixelNoise(-1.0, 1), std::invalid_argument);
}

// The noise of pixel i is a non-decreasing function (the table of the inverse CDF) of the 16-bit
// uniform i % 4 of draw i / 4 of std::mt19937_64 seeded by (seed, frame): ordered by that
// uniform, the noise never decreases. A frame whose noise came from other numbers, or from the
// right numbers in another order, breaks the order (here 9,999 pixels, 2,500 draws, a tail of
// 3 pixels in the last draw).
TEST(PixelNoise, DrawsAreTheStdMt19937_64StreamOfTheFrame) {
  const uint64_t seed = 0x0123456789abcdefULL, frame = (uint64_t{1} << 35) + 17;
  GreyImage im;
  im.Resize(101, 99);
  std::fill(im.px.begin(), im.px.end(), 128);
  PixelNoise(10.0, seed).Apply(frame, &im);  // |noise| <= 44 grey levels: never clamped
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(frame),
                    static_cast<uint32_t>(frame >> 32)};
  std::mt19937_64 rng(seq);
  std::vector<std::pair<uint32_t, int>> u_noise(im.px.size());
  uint64_t r = 0;
  for (size_t i = 0; i < im.px.size(); ++i) {
    if (i % 4 == 0) r = rng();
    u_noise[i] = {static_cast<uint32_t>((r >> (16 * (i % 4))) & 0xffff), im.px[i] - 128};
  }
  std::sort(u_noise.begin(), u_noise.end());
  int decreasing = 0;
  for (size_t i = 1; i < u_noise.size(); ++i) decreasing += u_noise[i].second < u_noise[i - 1].second;
  EXPECT_EQ(decreasing, 0);
  EXPECT_LE(u_noise.front().second, -25);  // the noise spans the distribution
  EXPECT_GE(u_noise.back().second, 25);
}

// Frames of fixed content, seeds and frame indices (FNV-1a of the pixels): the noise of the
// runs made so far stays what it was when the engine's numbers are generated otherwise. Sizes
// with and without a tail draw; sigma 50 clamps at 0 and 255.
TEST(PixelNoise, FramesKeepTheirNoise) {
  struct Case {
    int w, h;
    double sigma;
    uint64_t seed, frame, fnv1a;
  };
  const Case cases[] = {{640, 480, 2.0, 0x1234, 5, 0x42ddc31ec14ab1f3ULL},
                        {37, 13, 50.0, 99, 0, 0x5cd786c7600f0554ULL},
                        {31, 7, 0.5, uint64_t{1} << 40, (uint64_t{1} << 33) + 3, 0x1982a214e9a77d24ULL}};
  for (const Case& c : cases) {
    GreyImage im;
    im.Resize(c.w, c.h);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) im.px[y * c.w + x] = static_cast<uint8_t>((3 * x + 7 * y) % 256);
    PixelNoise(c.sigma, c.seed).Apply(c.frame, &im);
    uint64_t h = 1469598103934665603ULL;
    for (uint8_t v : im.px) h = (h ^ v) * 1099511628211ULL;
    EXPECT_EQ(h, c.fnv1a) << c.w << " x " << c.h << " sigma " << c.sigma;
  }
}

TEST(BoardPose, ExactProjectionsGiveExactPoseAndOutlierIsRejected) {
  const TagBoard board = MakeTagBoard(ScreenParams{});
  const Intrinsics k = Intrinsics::FromParams(CameraParams{});
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(12 * kDeg, -8 * kDeg, 20 * kDeg, 0.6, &R_w_m, &p_w_m);
  std::vector<TagDetection> dets;
  for (size_t j = 0; j < board.ids.size(); ++j) {
    TagDetection d;
    d.id = board.ids[j];
    const auto cw = board.CornersW(static_cast<int>(j));
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(k.Project(R_w_m.transpose() * (cw[c] - p_w_m), &d.corners_px[c]));
    dets.push_back(d);
  }
  auto pose = SolveBoardPose(board, k, dets);
  ASSERT_TRUE(pose);
  EXPECT_TRUE(RotationNear(pose->R_w_m, R_w_m, 1e-7));
  EXPECT_LT((pose->p_w_m - p_w_m).norm(), 1e-9);
  EXPECT_EQ(pose->n_tags, 6);
  EXPECT_LT(pose->rms_px, 1e-6);

  // One tag's corners moved by 4 px: rejected, the pose stays exact.
  std::vector<TagDetection> bad = dets;
  for (auto& c : bad[4].corners_px) c += Eigen::Vector2d(4.0, -3.0);
  TagDetection unknown = dets[0];
  unknown.id = 77;  // not on the board
  bad.push_back(unknown);
  pose = SolveBoardPose(board, k, bad);
  ASSERT_TRUE(pose);
  EXPECT_EQ(pose->n_tags, 5);
  EXPECT_EQ(pose->n_rejected, 2);
  EXPECT_TRUE(RotationNear(pose->R_w_m, R_w_m, 1e-7));

  // Too few tags: missing, not guessed.
  std::vector<TagDetection> two(dets.begin(), dets.begin() + 2);
  EXPECT_FALSE(SolveBoardPose(board, k, two));
}

TEST(BoardPose, JointCovariancePredictsTheScatter) {
  // Corners with Gaussian noise of 0.3 px: the mean of d^T cov^-1 d over trials must be 3
  // (chi-square with 3 dof; 400 trials: standard error 0.12, the bound is 4 of them).
  const TagBoard board = MakeTagBoard(ScreenParams{});
  const Intrinsics k = Intrinsics::FromParams(CameraParams{});
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(-10 * kDeg, 15 * kDeg, -30 * kDeg, 0.55, &R_w_m, &p_w_m);
  std::mt19937_64 rng(123);
  std::normal_distribution<double> noise(0.0, 0.3);
  double sum = 0.0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    std::vector<TagDetection> dets;
    for (size_t j = 0; j < board.ids.size(); ++j) {
      TagDetection d;
      d.id = board.ids[j];
      const auto cw = board.CornersW(static_cast<int>(j));
      for (int c = 0; c < 4; ++c) {
        k.Project(R_w_m.transpose() * (cw[c] - p_w_m), &d.corners_px[c]);
        d.corners_px[c] += Eigen::Vector2d(noise(rng), noise(rng));
      }
      dets.push_back(d);
    }
    // Independent corner noise: for a square tag that is the border-line model with equal offset
    // and turn variances (the default model, factor 1).
    const auto pose = SolveBoardPose(board, k, dets);
    ASSERT_TRUE(pose);
    const Vec3 d = core::Log(R_w_m.transpose() * pose->R_w_m);
    sum += d.dot(pose->cov_rot.inverse() * d);
  }
  EXPECT_NEAR(sum / trials, 3.0, 0.5);
}

// Detected corners as the crossings of each tag's four border lines, the true lines moved along
// their normals by N(0, sigma_offset^2) and turned about their midpoints by N(0, sigma_turn^2) (the
// ends moving along the normal): the corner errors the pose sees are not those of independent
// corners. Returns the mean frame NEES over the trials under the given parameters.
double BorderLineNees(const BoardPoseParams& params, double sigma_offset, double sigma_turn, int trials) {
  const TagBoard board = MakeTagBoard(ScreenParams{});
  const Intrinsics k = Intrinsics::FromParams(CameraParams{});
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(8 * kDeg, -12 * kDeg, 25 * kDeg, 0.6, &R_w_m, &p_w_m);
  std::mt19937_64 rng(321);
  std::normal_distribution<double> unit(0.0, 1.0);
  double sum = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<TagDetection> dets;
    for (size_t j = 0; j < board.ids.size(); ++j) {
      TagDetection d;
      d.id = board.ids[j];
      const auto cw = board.CornersW(static_cast<int>(j));
      Eigen::Vector2d uv[4], p[4], t[4];
      for (int c = 0; c < 4; ++c) k.Project(R_w_m.transpose() * (cw[c] - p_w_m), &uv[c]);
      for (int q = 0; q < 4; ++q) {  // line q through corners q and q + 1, moved and turned
        const Eigen::Vector2d e = uv[(q + 1) % 4] - uv[q], n = Eigen::Vector2d(-e.y(), e.x()).normalized();
        p[q] = 0.5 * (uv[q] + uv[(q + 1) % 4]) + sigma_offset * unit(rng) * n;
        t[q] = (0.5 * e + sigma_turn * unit(rng) * n).normalized();
      }
      for (int q = 0; q < 4; ++q) {  // corner q: the crossing of lines q - 1 and q
        const int r = (q + 3) % 4;
        Eigen::Matrix2d A;
        A << t[r], -t[q];
        d.corners_px[q] = p[r] + A.colPivHouseholderQr().solve(p[q] - p[r])(0) * t[r];
      }
      dets.push_back(d);
    }
    const auto pose = SolveBoardPose(board, k, dets, params);
    if (!pose) return -1.0;
    const Vec3 d = core::Log(R_w_m.transpose() * pose->R_w_m);
    sum += d.dot(pose->cov_rot.inverse() * d);
  }
  return sum / trials;
}

TEST(BoardPose, BorderLineCovariancePredictsTheScatter) {
  // 400 trials: the mean of a chi-square with 3 dof has standard error 0.12; the bound is 4 of them.
  // Offsets dominant (the edges along the pixel axes on the calibration motion: the pose sees more
  // of the corner error than the residual) and turns dominant: the default (border lines, factor
  // 1) states the scatter both times; one variance for independent corners does not.
  BoardPoseParams residual;
  residual.covariance = FrameCovariance::kResidual;
  for (const auto& [offset, turn] : {std::pair{0.3, 0.03}, std::pair{0.03, 0.3}}) {
    const double lines = BorderLineNees(BoardPoseParams{}, offset, turn, 400);
    const double one = BorderLineNees(residual, offset, turn, 400);
    std::printf("offset %.2f px, turn %.2f px: mean NEES border lines %.2f, one corner variance %.2f\n", offset, turn,
                lines, one);
    EXPECT_NEAR(lines, 3.0, 0.5) << offset << " " << turn;
    EXPECT_GT(std::abs(one - 3.0), 1.0) << offset << " " << turn;
  }
}

class RenderedPose : public ::testing::TestWithParam<BoardSolver> {};

TEST_P(RenderedPose, KnownPosesYieldKnownBoardPose) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.pixel_noise_sigma = 0.0;
  CameraReferenceParams rp;
  rp.pose.solver = GetParam();
  CameraReference ref(scene.model.get(), cam, scene.board, 1, rp);
  // (tilt x, tilt y, roll, distance): fronto-parallel, tilted, rolled, off-centre.
  const double cases[][4] = {{0, 0, 0, 0.6},    {15, 0, 0, 0.6},    {0, -20, 0, 0.55},
                             {10, 12, 35, 0.6}, {-18, 8, -60, 0.5}, {5, -5, 90, 0.7}};
  // Joint: 0.05 deg, all six tags, 3 mm. Averaged per-tag AprilTag poses: 1 deg and 1 cm (a
  // single tag flips by up to ~1 deg near fronto-parallel: the two-solution ambiguity), flipped tags rejected.
  const bool joint = GetParam() == BoardSolver::kJoint;
  const double tol_deg = joint ? 0.05 : 1.0;
  const double tol_m = joint ? 0.003 : 0.01;
  for (const auto& c : cases) {
    Mat3 R_w_m;
    Vec3 p_w_m;
    TiltedPose(c[0] * kDeg, c[1] * kDeg, c[2] * kDeg, c[3], &R_w_m, &p_w_m);
    scene.SetPose(R_w_m, p_w_m);
    const auto pose = ref.Measure(scene.data.get(), 0.0);
    ASSERT_TRUE(pose) << "case " << c[0] << " " << c[1] << " " << c[2];
    EXPECT_GE(pose->n_tags, joint ? 6 : 4);
    EXPECT_TRUE(RotationNear(pose->R_w_m, R_w_m, tol_deg)) << "case " << c[0] << " " << c[1] << " " << c[2];
    EXPECT_LT((pose->p_w_m - p_w_m).norm(), tol_m);
  }
  EXPECT_EQ(ref.missing_frames(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Solvers, RenderedPose, ::testing::Values(BoardSolver::kJoint, BoardSolver::kAveraged));

TEST(CameraReference, OutOfViewGivesCountedMissingFrames) {
  Scene scene;
  for (RoiSource roi : {RoiSource::kRenderState, RoiSource::kFullFrame, RoiSource::kTracking}) {
    CameraReferenceParams rp;
    rp.roi = roi;
    CameraReference ref(scene.model.get(), scene.camera, scene.board, 5, rp);
    // Looking up, away from the screen.
    scene.SetPose(Mat3::Identity(), Vec3(0, 0, 0.6));
    EXPECT_FALSE(ref.Measure(scene.data.get(), 0.0));
    // Screen far off to the side: at most a part of a tag in view.
    scene.SetPose(LookingDown(), Vec3(0.45, 0.0, 0.6));
    EXPECT_FALSE(ref.Measure(scene.data.get(), 0.033));
    // Camera behind the screen.
    scene.SetPose(Mat3::Identity(), Vec3(0, 0, -0.6));
    EXPECT_FALSE(ref.Measure(scene.data.get(), 0.066));
    EXPECT_EQ(ref.frames(), 3u);
    EXPECT_EQ(ref.missing_frames(), 3u);
    // And back in view.
    scene.SetPose(LookingDown(), Vec3(0, 0, 0.6));
    EXPECT_TRUE(ref.Measure(scene.data.get(), 0.1));
    EXPECT_EQ(ref.missing_frames(), 3u);
  }
}

TEST(CameraReference, NoisyFramesAreSeededAndStillMeasured) {
  Scene scene;
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(8 * kDeg, -6 * kDeg, 15 * kDeg, 0.6, &R_w_m, &p_w_m);
  scene.SetPose(R_w_m, p_w_m);
  CameraReferenceParams whole;
  whole.whole_frame = true;
  CameraReference a(scene.model.get(), scene.camera, scene.board, 99, whole);
  CameraReference b(scene.model.get(), scene.camera, scene.board, 99, whole);
  CameraReference c(scene.model.get(), scene.camera, scene.board, 100, whole);
  const auto pa = a.Measure(scene.data.get(), 0.0);
  const auto pb = b.Measure(scene.data.get(), 0.0);
  c.Measure(scene.data.get(), 0.0);
  EXPECT_EQ(a.frame().px, b.frame().px);
  EXPECT_NE(a.frame().px, c.frame().px);
  ASSERT_TRUE(pa && pb);
  EXPECT_EQ(pa->R_w_m, pb->R_w_m);
  EXPECT_EQ(pa->n_tags, 6);
  EXPECT_TRUE(RotationNear(pa->R_w_m, R_w_m, 0.15));
  const std::string png = TempDir() + "/frame.png";
  a.WriteFramePng(png);
  EXPECT_EQ(ReadGreyPng(png).px, a.frame().px);
}

TEST(PixelNoise, RegionGetsTheWholeFrameNoiseAndNothingElse) {
  const PixelNoise noise(3.0, 7);
  GreyImage flat;
  flat.Resize(640, 480);
  std::fill(flat.px.begin(), flat.px.end(), uint8_t{128});
  GreyImage whole = flat;
  noise.Apply(5, &whole);
  // Regions starting, ending and lying inside the engine's 1248-pixel blocks, one row, the image.
  const PixelRect regions[] = {{100, 37, 533, 411}, {0, 0, 640, 1},   {639, 479, 640, 480},
                               {3, 1, 5, 2},        {0, 0, 640, 480}, {-20, -5, 700, 3}};
  for (const PixelRect& r : regions) {
    GreyImage part = flat;
    noise.Apply(5, &part, &r);
    const PixelRect c = r.GrownClipped(0, 640, 480);
    size_t differing_inside = 0, noised_outside = 0;
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        const size_t i = static_cast<size_t>(y) * 640 + x;
        const bool inside = x >= c.x0 && x < c.x1 && y >= c.y0 && y < c.y1;
        if (inside && part.px[i] != whole.px[i]) ++differing_inside;
        if (!inside && part.px[i] != 128) ++noised_outside;
      }
    }
    EXPECT_EQ(differing_inside, 0u) << "region " << r.x0 << " " << r.y0 << " " << r.x1 << " " << r.y1;
    EXPECT_EQ(noised_outside, 0u) << "region " << r.x0 << " " << r.y0 << " " << r.x1 << " " << r.y1;
  }
  // An empty region adds nothing.
  GreyImage none = flat;
  const PixelRect empty{10, 10, 10, 20};
  noise.Apply(5, &none, &empty);
  EXPECT_EQ(none.px, flat.px);
}

TEST(ScreenTexelsPerPixel, HeadOnIsTexelsPerMetreTimesDistanceOverFocalLength) {
  const TagBoard board = MakeTagBoard(ScreenParams{});
  const Intrinsics k = Intrinsics::FromParams(CameraParams{});
  const int tw = 320, th = 224;
  for (double h : {0.3, 0.6, 1.1}) {
    // Looking straight at the face, every point is at depth h: ds/dx = (tw / width) h / f.
    const double expected = tw / board.width_m * h / k.fx_px;
    const double got = ScreenTexelsPerPixel(board, tw, th, k, LookingDown(), Vec3(0.01, -0.02, h));
    EXPECT_NEAR(got, expected, 1e-12 * expected) << "h = " << h;
  }
  // Tilting the view away from the normal squeezes the far side: more texels per pixel.
  Mat3 R;
  Vec3 p;
  TiltedPose(0.0, 25.0 * kDeg, 0.0, 0.6, &R, &p);
  EXPECT_GT(ScreenTexelsPerPixel(board, tw, th, k, R, p),
            1.1 * ScreenTexelsPerPixel(board, tw, th, k, LookingDown(), Vec3(0, 0, 0.6)));
  // Beside the face's extent (the box's side in view), behind it, or looking away: infinity.
  EXPECT_TRUE(std::isinf(ScreenTexelsPerPixel(board, tw, th, k, LookingDown(), Vec3(0.3, 0, 0.6))));
  EXPECT_TRUE(std::isinf(ScreenTexelsPerPixel(board, tw, th, k, Mat3::Identity(), Vec3(0, 0, -0.6))));
  EXPECT_TRUE(std::isinf(ScreenTexelsPerPixel(board, tw, th, k, Mat3::Identity(), Vec3(0, 0, 0.6))));
}

// The claim behind rendering without mipmaps: below kMagnifiedTexelsPerPixel the frames are the
// same pixel for pixel; beyond 1 texel per pixel they are not (so the switch is real).
TEST(Renderer, WithoutMipmapsTheSamePixelsWhereverTheScreenIsMagnified) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.pixel_noise_sigma = 0.0;
  Camera camera(scene.model.get(), cam, 1);
  const int tex = scene.model->mat_texid[scene.model->geom_matid[0]];
  ASSERT_GE(tex, 0);
  const int tw = scene.model->tex_width[tex], th = scene.model->tex_height[tex];
  int same_magnified = 0, differing_minified = 0;
  double largest_magnified = 0.0;
  for (double h : {0.45, 0.55, 0.6, 0.65, 0.7, 0.74, 1.0, 1.4}) {
    for (const auto& tilt : {std::array<double, 3>{0, 0, 0}, {8, -6, 30}, {-12, 10, -70}, {0, 15, 10}}) {
      // Turned about its own centre, a little off the board's centre, still facing the board.
      const Mat3 R = LookingDown() * core::Rx(tilt[0] * kDeg) * core::Ry(tilt[1] * kDeg) * core::Rz(tilt[2] * kDeg);
      const Vec3 p(0.03, -0.02, h);
      scene.SetPose(R, p);
      camera.renderer().SetMipmapping(true);
      const std::vector<uint8_t> mip = camera.Capture(scene.data.get()).px;
      camera.renderer().SetMipmapping(false);
      const std::vector<uint8_t> plain = camera.Capture(scene.data.get()).px;
      const double rho = ScreenTexelsPerPixel(scene.board, tw, th, camera.intrinsics(), R, p);
      if (rho < kMagnifiedTexelsPerPixel) {
        EXPECT_EQ(mip, plain) << "h " << h << " tilt " << tilt[0] << " " << tilt[1] << ": " << rho
                              << " texels per pixel";
        ++same_magnified;
        largest_magnified = std::max(largest_magnified, rho);
      } else if (rho > 1.3 && mip != plain) {
        ++differing_minified;
      }
    }
  }
  EXPECT_GE(same_magnified, 16);
  EXPECT_GT(largest_magnified, 0.9);  // the check reached close to the bound
  EXPECT_GE(differing_minified, 6);
  camera.renderer().SetMipmapping(true);
}

// The claim behind rendering without the depth buffer: with the screen the only geom in front of
// the camera the frames are the same pixel for pixel as with it, over poses near and far, tilted
// and with the box's sides in view; the skip is taken there, and not with a second geom in view.
TEST(Renderer, WithoutTheDepthBufferTheSamePixelsWhenOnlyTheScreenIsInView) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.pixel_noise_sigma = 0.0;
  Camera with(scene.model.get(), cam, 1), without(scene.model.get(), cam, 1);
  with.renderer().SetSkipUnneededDepth(false);
  int frames = 0, in_view = 0;
  for (double h : {0.3, 0.6, 1.0, 1.6}) {
    for (const auto& tilt : {std::array<double, 3>{0, 0, 0}, {8, -6, 30}, {-12, 10, -70}, {0, 20, 10}}) {
      const Mat3 R = LookingDown() * core::Rx(tilt[0] * kDeg) * core::Ry(tilt[1] * kDeg) * core::Rz(tilt[2] * kDeg);
      scene.SetPose(R, Vec3(0.05, -0.03, h));
      const std::vector<uint8_t> a = with.Capture(scene.data.get()).px;
      const std::vector<uint8_t> b = without.Capture(scene.data.get()).px;
      EXPECT_EQ(a, b) << "h " << h << " tilt " << tilt[0] << " " << tilt[1] << " " << tilt[2];
      in_view += *std::max_element(b.begin(), b.end()) > 200;  // the screen is in the frame
      ++frames;
    }
  }
  EXPECT_GE(in_view, 12);
  EXPECT_EQ(with.renderer().frames_without_depth(), 0u);
  EXPECT_EQ(without.renderer().frames_without_depth(), static_cast<uint64_t>(frames));

  // A card 2 cm in front of the screen, over a tag: the depth buffer is kept, and the card hides
  // the same pixels (drawn after the screen or before, the depth decides).
  Scene occluded(ScreenParams{}, CameraParams{}, /*occluder=*/true);
  occluded.PlaceOccluder(occluded.board.centers_w[0] + Vec3(-0.04, 0.0, 0.02));
  occluded.SetPose(LookingDown(), Vec3(0.0, 0.0, 0.6));
  Camera plain(occluded.model.get(), cam, 1), skipping(occluded.model.get(), cam, 1);
  plain.renderer().SetSkipUnneededDepth(false);
  EXPECT_EQ(plain.Capture(occluded.data.get()).px, skipping.Capture(occluded.data.get()).px);
  EXPECT_EQ(skipping.renderer().frames_without_depth(), 0u);
}

// Only the screen region rendered and noised: the detector sees the same pixels where it looks,
// so the same detections and poses as from whole frames, for every region source.
TEST(CameraReference, ScreenRegionGivesTheWholeFramesMeasurements) {
  Scene scene;
  for (RoiSource roi : {RoiSource::kFullFrame, RoiSource::kRenderState, RoiSource::kTracking}) {
    CameraReferenceParams whole, part;
    whole.roi = part.roi = roi;
    whole.whole_frame = true;
    whole.skip_mipmaps_when_magnified = false;
    CameraReference a(scene.model.get(), scene.camera, scene.board, 3, whole);
    CameraReference b(scene.model.get(), scene.camera, scene.board, 3, part);
    const double cases[][4] = {{0, 0, 0, 0.6}, {14, -9, 20, 0.62}, {-20, 12, -50, 0.5}, {6, 18, 80, 0.9}};
    int frame = 0;
    for (const auto& c : cases) {
      Mat3 R;
      Vec3 p;
      TiltedPose(c[0] * kDeg, c[1] * kDeg, c[2] * kDeg, c[3], &R, &p);
      scene.SetPose(R, p);
      const auto pa = a.Measure(scene.data.get(), 0.0, frame);
      const auto pb = b.Measure(scene.data.get(), 0.0, frame);
      ++frame;
      ASSERT_TRUE(pa && pb) << "case " << c[0] << " " << c[1];
      EXPECT_EQ(pa->R_w_m, pb->R_w_m) << "case " << c[0] << " " << c[1];
      EXPECT_EQ(pa->p_w_m, pb->p_w_m);
      EXPECT_EQ(pa->n_tags, pb->n_tags);
      // The region holds the screen; outside it the frame is black.
      const PixelRect& r = b.last_capture_region();
      EXPECT_LT(r.Area(), a.last_capture_region().Area());
      for (int y = r.y0; y < r.y1; ++y) {
        for (int x = r.x0; x < r.x1; ++x) {
          const size_t i = static_cast<size_t>(y) * scene.camera.width_px + x;
          ASSERT_EQ(a.frame().px[i], b.frame().px[i]) << "pixel " << x << " " << y;
        }
      }
      EXPECT_EQ(b.frame().px[0], 0);
    }
    // Fronto-parallel at 0.6 m the screen is magnified: rendered without mipmaps.
    EXPECT_EQ(a.frames_without_mipmaps(), 0u);
    EXPECT_GE(b.frames_without_mipmaps(), 1u);
    EXPECT_THROW(b.WriteFramePng(TempDir() + "/part.png"), std::logic_error);
  }
}

TEST(Camera, MotionBlurAveragesSubExposures) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.pixel_noise_sigma = 0.0;
  Camera camera(scene.model.get(), cam, 1);
  scene.SetPose(LookingDown(), Vec3(0, 0, 0.6));
  const GreyImage sharp = camera.Capture(scene.data.get());
  std::vector<std::unique_ptr<mjData, Scene::DataDeleter>> states;
  std::vector<const mjData*> ptrs;
  for (int i = 0; i < 4; ++i) {
    states.emplace_back(mj_makeData(scene.model.get()));
    scene.SetPose(LookingDown() * core::Rz(0.01 * i), Vec3(0.002 * i, 0, 0.6));
    mj_copyData(states.back().get(), scene.model.get(), scene.data.get());
    ptrs.push_back(states.back().get());
  }
  const GreyImage blurred = camera.Capture(ptrs);
  // Blur makes intermediate grey levels at the tag edges: more pixels strictly between 20 and 235.
  auto mid = [](const GreyImage& im) {
    return std::count_if(im.px.begin(), im.px.end(), [](uint8_t v) { return v > 20 && v < 235; });
  };
  EXPECT_GT(mid(blurred), 2 * mid(sharp));
  // A blur over identical states equals the sharp frame.
  scene.SetPose(LookingDown(), Vec3(0, 0, 0.6));
  for (auto& s : states) mj_copyData(s.get(), scene.model.get(), scene.data.get());
  EXPECT_EQ(camera.Capture(ptrs).px, sharp.px);
}

TEST(Camera, BadModelOrParamsThrow) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.fovy_deg = 50.0;  // the model's camera has 42.5
  EXPECT_THROW(Camera(scene.model.get(), cam, 1), std::invalid_argument);
  EXPECT_THROW(Camera(scene.model.get(), scene.camera, 1, "no_such_camera"), std::invalid_argument);
  CameraParams big = scene.camera;
  big.width_px = 1280;  // larger than the model's off-screen buffer
  EXPECT_THROW(Camera(scene.model.get(), big, 1), std::invalid_argument);
}

// A slow sweep around the board (tilts and roll, up to ~25 deg/s): frame j's camera pose.
void SweepPose(int j, Mat3* R_w_m, Vec3* p_w_m) {
  const double t = j / 30.0, two_pi = 2.0 * 3.14159265358979323846;
  TiltedPose(8.0 * std::sin(two_pi * 0.5 * t) * kDeg, 6.0 * std::cos(two_pi * 0.4 * t) * kDeg,
             10.0 * std::sin(two_pi * 0.3 * t) * kDeg, 0.6 + 0.03 * std::sin(two_pi * 0.2 * t), R_w_m, p_w_m);
}

double Quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

TEST(CameraReference, TrackingMatchesTheDetectorOnTheSameFrames) {
  Scene scene;
  CameraParams tracked = scene.camera, detected = scene.camera;  // pixel noise 2 grey levels
  tracked.tracking = true;
  detected.tracking = false;
  CameraReference a(scene.model.get(), tracked, scene.board, 7);
  CameraReference b(scene.model.get(), detected, scene.board, 7);
  constexpr int kFrames = 60;
  std::vector<double> err_a, err_b;
  double worst_diff_deg = 0.0;
  for (int j = 0; j < kFrames; ++j) {
    Mat3 R_w_m;
    Vec3 p_w_m;
    SweepPose(j, &R_w_m, &p_w_m);
    scene.SetPose(R_w_m, p_w_m);
    const auto pa = a.Measure(scene.data.get(), j / 30.0, j);
    const auto pb = b.Measure(scene.data.get(), j / 30.0, j);
    ASSERT_TRUE(pa && pb) << "frame " << j;
    EXPECT_EQ(a.frame().px, b.frame().px) << "frame " << j;  // the same pixels
    err_a.push_back(core::AngleBetween(pa->R_w_m, R_w_m) / kDeg);
    err_b.push_back(core::AngleBetween(pb->R_w_m, R_w_m) / kDeg);
    worst_diff_deg = std::max(worst_diff_deg, core::AngleBetween(pa->R_w_m, pb->R_w_m) / kDeg);
    EXPECT_LT((pa->p_w_m - p_w_m).norm(), 0.003) << "frame " << j;
  }
  // Detected afresh: the keyframes 0 and 30 and at most a few frames whose tracking did not fit.
  EXPECT_GE(a.frames_tracked(), 52u);
  EXPECT_LE(a.frames_tracked() + a.tracking_lost(), static_cast<uint64_t>(kFrames - 2));
  EXPECT_EQ(b.frames_tracked(), 0u);
  EXPECT_EQ(b.tracking_lost(), 0u);
  // Tracking vs the exact truth no worse than the detector's (to a tenth, plus 0.5 mdeg), and
  // within bench_camera --accuracy's figures for the detector with pixel noise (0.0043 / 0.042).
  const double med_a = Quantile(err_a, 0.5), med_b = Quantile(err_b, 0.5);
  const double p95_a = Quantile(err_a, 0.95), p95_b = Quantile(err_b, 0.95);
  EXPECT_LE(med_a, 1.1 * med_b + 0.0005) << med_a << " vs " << med_b;
  EXPECT_LE(p95_a, 1.1 * p95_b + 0.0005) << p95_a << " vs " << p95_b;
  EXPECT_LT(med_a, 0.0043);
  EXPECT_LT(p95_a, 0.042);
  EXPECT_LT(worst_diff_deg, 0.03);
}

TEST(CameraReference, TrackingIsDeterministic) {
  Scene scene;
  CameraReference a(scene.model.get(), scene.camera, scene.board, 3);
  CameraReference b(scene.model.get(), scene.camera, scene.board, 3);
  for (int j = 0; j < 25; ++j) {
    Mat3 R_w_m;
    Vec3 p_w_m;
    SweepPose(j, &R_w_m, &p_w_m);
    scene.SetPose(R_w_m, p_w_m);
    const auto pa = a.Measure(scene.data.get(), j / 30.0, j);
    const auto pb = b.Measure(scene.data.get(), j / 30.0, j);
    ASSERT_TRUE(pa && pb);
    EXPECT_EQ(pa->R_w_m, pb->R_w_m);
    EXPECT_EQ(pa->p_w_m, pb->p_w_m);
  }
  EXPECT_EQ(a.frames_tracked(), b.frames_tracked());
  EXPECT_GT(a.frames_tracked(), 20u);
}

TEST(CameraReference, AJumpIsDetectedAfreshNotLockedOnto) {
  Scene scene;
  CameraReference ref(scene.model.get(), scene.camera, scene.board, 5);
  Mat3 R_w_m;
  Vec3 p_w_m;
  for (int j = 0; j < 6; ++j) {
    SweepPose(j, &R_w_m, &p_w_m);
    scene.SetPose(R_w_m, p_w_m);
    ASSERT_TRUE(ref.Measure(scene.data.get(), j / 30.0, j));
  }
  EXPECT_TRUE(ref.last_tracked());
  // A fast turn (4 deg and 2 cm in one frame, 120 deg/s) and a jump by one tag pitch.
  const Vec3 pitch(scene.board.centers_w[1].x() - scene.board.centers_w[0].x(), 0.0, 0.0);
  const std::pair<Mat3, Vec3> jumps[] = {{core::Rx(4.0 * kDeg) * R_w_m, p_w_m + Vec3(0.02, 0.0, 0.0)},
                                         {R_w_m, p_w_m + pitch}};
  uint64_t j = 6;
  for (const auto& [R_jump, p_jump] : jumps) {
    const uint64_t lost = ref.tracking_lost();
    scene.SetPose(R_jump, p_jump);
    const auto pose = ref.Measure(scene.data.get(), j / 30.0, j);
    ++j;
    ASSERT_TRUE(pose);
    EXPECT_FALSE(ref.last_tracked());
    EXPECT_EQ(ref.tracking_lost(), lost + 1);
    EXPECT_TRUE(RotationNear(pose->R_w_m, R_jump, 0.05));
    EXPECT_LT((pose->p_w_m - p_jump).norm(), 0.003);
    // Held still: tracked again from the fresh detection.
    const auto again = ref.Measure(scene.data.get(), j / 30.0, j);
    ++j;
    ASSERT_TRUE(again);
    EXPECT_TRUE(ref.last_tracked());
    EXPECT_TRUE(RotationNear(again->R_w_m, R_jump, 0.05));
  }
}

TEST(CameraReference, AnOccludedTagIsDetectedAfreshNotLockedOnto) {
  Scene scene({}, {}, /*occluder=*/true);
  CameraReference ref(scene.model.get(), scene.camera, scene.board, 9);
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(5 * kDeg, -4 * kDeg, 10 * kDeg, 0.6, &R_w_m, &p_w_m);
  scene.SetPose(R_w_m, p_w_m);
  for (uint64_t j = 0; j < 3; ++j) ASSERT_TRUE(ref.Measure(scene.data.get(), j / 30.0, j));
  EXPECT_TRUE(ref.last_tracked());
  // The card over the left three quarters of tag 0, 2 cm above the screen.
  scene.PlaceOccluder(scene.board.centers_w[0] + Vec3(-0.04, 0.0, 0.02));
  for (uint64_t j = 3; j < 6; ++j) {
    const uint64_t lost = ref.tracking_lost();
    const auto pose = ref.Measure(scene.data.get(), j / 30.0, j);
    ASSERT_TRUE(pose);
    EXPECT_FALSE(ref.last_tracked()) << "frame " << j;
    EXPECT_EQ(ref.tracking_lost(), lost + 1);
    EXPECT_EQ(std::count(pose->tag_ids.begin(), pose->tag_ids.end(), scene.board.ids[0]), 0);
    EXPECT_TRUE(RotationNear(pose->R_w_m, R_w_m, 0.05));
  }
  // Card gone: tracked again.
  scene.PlaceOccluder(Vec3(0.0, 0.0, -1.0));
  ASSERT_TRUE(ref.Measure(scene.data.get(), 6 / 30.0, 6));
  EXPECT_TRUE(ref.last_tracked());
}

TEST(TagCodeErrors, TheRightTagReadsRightItsNeighbourDoesNot) {
  Scene scene;
  CameraParams cam = scene.camera;
  cam.pixel_noise_sigma = 0.0;
  CameraReferenceParams whole;
  whole.whole_frame = true;
  CameraReference ref(scene.model.get(), cam, scene.board, 1, whole);
  Mat3 R_w_m;
  Vec3 p_w_m;
  TiltedPose(6 * kDeg, 5 * kDeg, 20 * kDeg, 0.6, &R_w_m, &p_w_m);
  scene.SetPose(R_w_m, p_w_m);
  ASSERT_TRUE(ref.Measure(scene.data.get(), 0.0));
  const Intrinsics k = Intrinsics::FromParams(cam);
  // At the true pose every tag reads right; with the pose shifted by one tag pitch each tag's
  // cells fall on its neighbour, whose code differs in many bits.
  const Vec3 pitch = scene.board.centers_w[1] - scene.board.centers_w[0];
  for (int t = 0; t < static_cast<int>(scene.board.ids.size()); ++t) {
    EXPECT_EQ(TagCodeErrors(ref.frame(), scene.board, k, t, R_w_m, p_w_m), 0) << "tag " << t;
  }
  for (int t : {0, 3}) {  // tags 0 and 3 read where tags 1 and 4 are
    EXPECT_GT(TagCodeErrors(ref.frame(), scene.board, k, t, R_w_m, p_w_m - pitch), 2) << "tag " << t;
  }
}

}  // namespace
}  // namespace bacsim::sim
