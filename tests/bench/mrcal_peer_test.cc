// The mrcal peer of `hanimcap bench calib` on synthetic views: a 2-camera rig (pinhole-radtan with
// distortion, camera 0 at the world's origin) sees a 5 x 7 AprilGrid at 34 instants, its corners
// projected through the true cameras with Gaussian noise of sigma = 0.1 px per axis, tags outside
// the image or randomly "missed" left out. Skipped when mrcal is not installed.
#include "bench/mrcal_peer.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "tests/calib/board_pose_util.h"

#include "calib/rig.h"
#include "tests/test_util.h"

namespace hanimcap::bench {
namespace {

constexpr double kSigmaPx = 0.1;

// Spacing 1/4 makes mrcal's grid 5 points per tag (bench/mrcal_peer.h), so the solve is fast;
// MrcalGrid's own test covers the shipped boards' 0.3.
calib::Board TestBoard() {
  calib::Board b;
  b.rows = 5;
  b.cols = 7;
  b.tag_size = 0.04;
  b.spacing = 0.25;
  b.first_id = 300;
  return b;
}

struct Scene {
  calib::Board board = TestBoard();
  calib::Rig truth;
  std::vector<calib::Camera> seeds;  // the truth with a rough focal length, what the peer is given
  std::vector<calib::BoardView> views;
};

// A view for each camera that sees at least 4 whole tags; a tag with a corner outside the image,
// and one in 4 of the others (a detector's misses), is left out.
void AddInstant(Scene& s, const Eigen::Isometry3d& T_world_board, uint64_t seq, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, kSigmaPx);
  std::bernoulli_distribution missed(0.25);
  for (int c = 0; c < static_cast<int>(s.truth.cameras.size()); ++c) {
    const calib::RigCamera& cam = s.truth.cameras[c];
    calib::BoardView view{c, seq, static_cast<int64_t>(seq) * 33'333'333, {}};
    for (int id = s.board.first_id; id < s.board.first_id + calib::NumTags(s.board); ++id) {
      const auto corners = calib::TagCorners(s.board, id);
      std::vector<calib::BoardCorner> tag;
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector2d uv;
        if (!calib::ProjectWorldPoint(cam, T_world_board * corners[k], &uv) || !calib::IsInImage(cam.camera, uv)) break;
        tag.push_back({id, k, uv + Eigen::Vector2d(noise(rng), noise(rng)), corners[k],
                       kSigmaPx * kSigmaPx * Eigen::Matrix2d::Identity()});
      }
      if (tag.size() == 4 && !missed(rng)) view.corners.insert(view.corners.end(), tag.begin(), tag.end());
    }
    if (view.num_tags() >= 4) s.views.push_back(view);
  }
}

// 12 instants in front of each camera (the board anywhere in its image, 0.6-1.1 m away, tilted up
// by up to ~50 degrees) and 10 between the two.
Scene MakeScene() {
  Scene s;
  calib::RigCamera c0, c1;
  c0.camera = {.name = "left",
               .width = 1280,
               .height = 720,
               .intrinsics = {801.2, 800.6, 642.3, 358.1},
               .distortion = {-0.12, 0.03, 0.0006, -0.0004, 0}};
  c1.camera = {.name = "right",
               .width = 1280,
               .height = 720,
               .intrinsics = {905.0, 904.1, 631.7, 366.2},
               .distortion = {-0.09, 0.02, -0.0003, 0.0005, 0}};
  c1.T_world_cam = Eigen::Translation3d(0.4, 0.02, 0.05) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitZ());
  s.truth.cameras = {c0, c1};
  for (const calib::RigCamera& c : s.truth.cameras) {
    calib::Camera seed = c.camera;
    seed.intrinsics[0] *= 1.05;
    s.seeds.push_back(seed);
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  uint64_t seq = 0;
  for (int c = 0; c < 2; ++c) {
    const calib::RigCamera& cam = s.truth.cameras[c];
    for (int k = 0; k < 12; ++k) {
      const double depth = 0.85 + 0.25 * u(rng);
      const Eigen::Vector3d centre_cam(0.38 * u(rng) * depth / cam.camera.fx() * cam.camera.width,
                                       0.38 * u(rng) * depth / cam.camera.fy() * cam.camera.height, depth);
      const Eigen::Vector3d centre = cam.T_world_cam * centre_cam;
      const Eigen::Vector3d facing =
          (cam.T_world_cam.translation() - centre).normalized() + 0.7 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      AddInstant(s, board_test::FacingPose(s.board, centre, facing, std::numbers::pi * u(rng)), seq++, rng);
    }
  }
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector3d centre(0.2 + 0.25 * u(rng), 0.15 * u(rng), 1.0 + 0.2 * u(rng));
    const Eigen::Vector3d facing = -centre.normalized() +
                                   (s.truth.cameras[1].T_world_cam.translation() - centre).normalized() +
                                   0.4 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    AddInstant(s, board_test::FacingPose(s.board, centre, facing, std::numbers::pi * u(rng)), seq++, rng);
  }
  return s;
}

constexpr const char* kNotInstalled = "mrcal not installed";

TEST(MrcalGrid, PutsEveryAprilGridCornerOnAGridPoint) {
  calib::Board a3 = calib::ReadBoard(std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml");
  ASSERT_EQ(a3.rows, 7);
  ASSERT_EQ(a3.cols, 5);
  const MrcalGrid grid = MrcalGridFor(a3);
  // spacing 0.3 = 3/10: 10 steps per tag, 13 from tag to tag.
  EXPECT_EQ(grid.divisions, 10);
  EXPECT_EQ(grid.tag_steps, 13);
  EXPECT_EQ(grid.width_n, 4 * 13 + 11);
  EXPECT_EQ(grid.height_n, 6 * 13 + 11);
  EXPECT_DOUBLE_EQ(grid.spacing, a3.tag_size / 10);
  // Every corner is on a grid point (to rounding), and the last tag's far corner is the last point.
  for (int id = a3.first_id; id < a3.first_id + calib::NumTags(a3); ++id) {
    for (const Eigen::Vector3d& p : calib::TagCorners(a3, id)) {
      const Eigen::Vector2d steps = p.head<2>() / grid.spacing;
      EXPECT_NEAR(steps.x(), std::round(steps.x()), 1e-9) << id;
      EXPECT_NEAR(steps.y(), std::round(steps.y()), 1e-9) << id;
    }
  }
  const Eigen::Vector3d far = calib::TagCorners(a3, a3.first_id + calib::NumTags(a3) - 1)[2];
  EXPECT_NEAR(far.x(), (grid.width_n - 1) * grid.spacing, 1e-12);
  EXPECT_NEAR(far.y(), (grid.height_n - 1) * grid.spacing, 1e-12);

  a3.spacing = 0.25;
  EXPECT_EQ(MrcalGridFor(a3).divisions, 4);
  EXPECT_EQ(MrcalGridFor(a3).tag_steps, 5);
  a3.spacing = 0.3183;
  EXPECT_THROW(MrcalGridFor(a3), std::invalid_argument);
}

class MrcalPeerTest : public test_util::TempDirTest {};

TEST_F(MrcalPeerTest, RecoversTheRigFromOurCorners) {
  const Scene s = MakeScene();
  const PeerCalibration r =
      CalibrateWithMrcal(s.board, s.views, s.seeds, calib::CameraModel::kPinholeRadtan, (dir_ / "mrcal").string());
  if (r.error.rfind(kNotInstalled, 0) == 0) GTEST_SKIP() << r.error;
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.method, "mrcal");
  ASSERT_EQ(r.rig.cameras.size(), 2u);
  int views[2] = {0, 0};
  for (const calib::BoardView& v : s.views) ++views[v.camera];
  EXPECT_EQ(r.views_used, (std::vector<int>{views[0], views[1]}));
  // The residuals are the rendered noise: 2-D RMS ~ sigma sqrt(2) = 0.141 px. Measured: 0.139-0.141.
  ASSERT_EQ(r.rms_px.size(), 2u);
  for (double rms : r.rms_px) EXPECT_NEAR(rms, kSigmaPx * std::sqrt(2.0), 0.01);
  EXPECT_GT(r.seconds, 0);

  for (int c = 0; c < 2; ++c) {
    SCOPED_TRACE(c);
    const calib::Camera& got = r.rig.cameras[c].camera;
    const calib::Camera& want = s.truth.cameras[c].camera;
    EXPECT_EQ(got.name, want.name);
    EXPECT_EQ(got.model, calib::CameraModel::kPinholeRadtan);
    // Tolerances: about 4x the RMS error over 8 noise seeds of this scene (errors against the
    // truth: fx, fy RMS 0.10 px, max 0.21; cx, cy RMS 0.17 px, max 0.46).
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(got.intrinsics[i], want.intrinsics[i], 0.4);
    for (int i = 2; i < 4; ++i) EXPECT_NEAR(got.intrinsics[i], want.intrinsics[i], 0.7);
    EXPECT_EQ(got.distortion[4], 0);
    // The distortion, by the projection it makes: over a grid of image points, the calibrated
    // pixel of each true ray. The worst is in the image's corners, where few board corners were
    // seen. Measured over the 8 seeds: 0.10-0.88 px.
    double worst = 0;
    for (int y = 20; y < want.height; y += 80) {
      for (int x = 20; x < want.width; x += 80) {
        Eigen::Vector3d ray;
        ASSERT_TRUE(calib::UnprojectPixel(want, Eigen::Vector2d(x, y), &ray));
        Eigen::Vector2d uv;
        ASSERT_TRUE(calib::ProjectPoint(got, ray, &uv));
        worst = std::max(worst, (uv - Eigen::Vector2d(x, y)).norm());
      }
    }
    EXPECT_LT(worst, 1.2);
  }
  // Camera 0 is mrcal's reference, and our world.
  EXPECT_TRUE(r.rig.cameras[0].T_world_cam.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  const Eigen::Isometry3d& got = r.rig.cameras[1].T_world_cam;
  const Eigen::Isometry3d& want = s.truth.cameras[1].T_world_cam;
  // Measured over the 8 seeds: position error RMS 0.09 mm, max 0.20; rotation RMS 0.017 deg,
  // max 0.032.
  EXPECT_LT((got.translation() - want.translation()).norm(), 0.4e-3);
  const double angle = Eigen::AngleAxisd(got.linear().transpose() * want.linear()).angle();
  EXPECT_LT(angle * 180 / std::numbers::pi, 0.07);
}

TEST_F(MrcalPeerTest, FisheyeIsNotAnMrcalModel) {
  const Scene s = MakeScene();
  const PeerCalibration r =
      CalibrateWithMrcal(s.board, s.views, s.seeds, calib::CameraModel::kFisheyeEquidistant, (dir_ / "mrcal").string());
  EXPECT_EQ(r.error.rfind("mrcal has no equidistant fisheye model", 0), 0u) << r.error;
  EXPECT_TRUE(r.rig.cameras.empty());
}

TEST_F(MrcalPeerTest, CamerasThatShareNoViewFailWithMrcalsMessage) {
  Scene s = MakeScene();
  // Camera 1 sees the board only at instants camera 0 does not.
  std::vector<calib::BoardView> apart;
  for (calib::BoardView v : s.views) {
    if (v.camera == 1) v.seq += 1000;
    apart.push_back(v);
  }
  const PeerCalibration r =
      CalibrateWithMrcal(s.board, apart, s.seeds, calib::CameraModel::kPinholeRadtan, (dir_ / "mrcal").string());
  if (r.error.rfind(kNotInstalled, 0) == 0) GTEST_SKIP() << r.error;
  EXPECT_NE(r.error.find("mrcal failed"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("overlap"), std::string::npos) << r.error;
  EXPECT_TRUE(r.rig.cameras.empty());
}

}  // namespace
}  // namespace hanimcap::bench
