// The OpenCV chessboard peer of `hanimcap bench calib` on a small rendered chessboard session: its
// corners in the board's order, the intrinsics and the second camera's pose near the truth.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/opencv_chessboard.h"
#include "calib/board.h"
#include "capture/session_reader.h"
#include "synth/board_motion.h"
#include "synth/chessboard_render.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap::bench {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kA3 = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml";

class OpenCvChessboard : public test_util::TempDirTest {
 protected:
  // Two 640x480 cameras, the A3-like chessboard held 8 times before each and 4 times (fisheye: 6)
  // where both see it, one frame recorded per held pose (2 fps, the moving frames left out), the
  // default sensor noise and MJPEG 90. Pinhole: f 540 and 560 px, k1 -0.04, 2.4 m apart; fisheye
  // (equidistant): f 420 and 430 px, k1 0.03, k2 -0.01, 1.4 m apart, so that the pair's views are
  // near enough for the detector.
  void Render(calib::CameraModel model) {
    const bool fisheye = model == calib::CameraModel::kFisheyeEquidistant;
    const double x = fisheye ? 0.7 : 1.2;
    rig_.cameras.push_back(
        synth_test::LookingCamera("left", 640, 480, fisheye ? 420 : 540, {-x, 1.8, 2.1}, {0, 1, 0}, -0.04));
    rig_.cameras.push_back(
        synth_test::LookingCamera("right", 640, 480, fisheye ? 430 : 560, {x, 1.8, 2.1}, {0, 1, 0}, -0.04));
    if (fisheye) {
      for (calib::RigCamera& c : rig_.cameras) {
        c.camera.model = model;
        c.camera.distortion = {0.03, -0.01, 0, 0, 0};
      }
    }
    const calib::Board board = calib::ReadBoard(kA3);
    // Squares of the tag pitch (20 inner corners): at 640x480 the denser default board is lost in
    // the far and tilted views of these few poses.
    chessboard_ = synth::ChessboardLike(board, 1);
    synth::BoardMotionOptions mo;
    mo.views_per_camera = 8;
    mo.views_per_pair = fisheye ? 6 : 4;
    mo.hold_seconds = 0.5;
    mo.floor_seconds = 0.5;
    motion_ = synth::PlanBoardMotion(board, rig_, mo);
    synth::SessionRenderOptions o;
    o.fps = 2;
    o.timing.drop_probability = 0;
    const synth::BoardMotion& motion = motion_;
    o.timing.recorded = [&motion](int k) { return motion.KeyAt(k / 2.0) >= 0; };
    session_ = (dir_ / "chess").string();
    synth::RenderChessboardSession(session_, chessboard_, rig_, motion_, o);
  }

  struct Tolerances {
    double rms_px, focal_rel, principal_px, projection_px, position_mm, rotation_deg;
  };
  // Calibrates the session and checks both cameras' intrinsics and the right camera's pose in the
  // left's frame (the world).
  void ExpectNearTruth(calib::CameraModel model, const Tolerances& tol) {
    int last_done = 0, last_total = 0;
    const bench::PeerCalibration r =
        bench::CalibrateChessboardWithOpenCv(session_, chessboard_, model, [&](int done, int total) {
          last_done = done;
          last_total = total;
        });
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_EQ(r.method, "opencv-chessboard");
    EXPECT_EQ(last_done, last_total);
    ASSERT_EQ(r.rig.cameras.size(), 2u) << r.rig.description;
    ASSERT_EQ(r.rms_px.size(), 2u);
    ASSERT_EQ(r.views_used.size(), 2u);
    EXPECT_GT(r.seconds, 0);
    for (int c = 0; c < 2; ++c) {
      const calib::Camera& est = r.rig.cameras[c].camera;
      const calib::Camera& truth = rig_.cameras[c].camera;
      EXPECT_EQ(est.name, truth.name);
      EXPECT_EQ(est.model, model);
      std::printf(
          "%s: %d views, rms %.3f px; fx %+.3f%% fy %+.3f%% cx %+.2f cy %+.2f px, k1 %.4f (truth %.4f) k2 %.4f "
          "(%.4f) %.5f %.5f\n",
          est.name.c_str(), r.views_used[c], r.rms_px[c], 100 * (est.fx() / truth.fx() - 1),
          100 * (est.fy() / truth.fy() - 1), est.cx() - truth.cx(), est.cy() - truth.cy(), est.distortion[0],
          truth.distortion[0], est.distortion[1], truth.distortion[1], est.distortion[2], est.distortion[3]);
      EXPECT_GE(r.views_used[c], 8);
      EXPECT_EQ(est.distortion[4], 0) << "k3 held at 0 (pinhole), unused (fisheye)";
      EXPECT_LT(r.rms_px[c], tol.rms_px);
      EXPECT_NEAR(est.fx() / truth.fx(), 1, tol.focal_rel);
      EXPECT_NEAR(est.fy() / truth.fy(), 1, tol.focal_rel);
      EXPECT_NEAR(est.cx(), truth.cx(), tol.principal_px);
      EXPECT_NEAR(est.cy(), truth.cy(), tol.principal_px);
      // The lens as a whole: how far the estimate projects the ray of each pixel (every 8th) from it.
      double worst_px = 0;
      for (int v = 0; v < truth.height; v += 8) {
        for (int u = 0; u < truth.width; u += 8) {
          Eigen::Vector3d ray;
          Eigen::Vector2d uv;
          if (calib::UnprojectPixel(truth, Eigen::Vector2d(u, v), &ray) && calib::ProjectPoint(est, ray, &uv)) {
            worst_px = std::max(worst_px, (uv - Eigen::Vector2d(u, v)).norm());
          }
        }
      }
      std::printf("  projection off by up to %.2f px over the image\n", worst_px);
      EXPECT_LT(worst_px, tol.projection_px);
    }
    EXPECT_TRUE(r.rig.cameras[0].T_world_cam.isApprox(Eigen::Isometry3d::Identity()))
        << "the world is the left camera's frame";
    const Eigen::Isometry3d truth_01 = rig_.cameras[0].T_world_cam.inverse() * rig_.cameras[1].T_world_cam;
    const Eigen::Isometry3d est_01 = r.rig.cameras[1].T_world_cam;
    const double position_mm = 1e3 * (est_01.translation() - truth_01.translation()).norm();
    const double rotation_deg =
        Eigen::AngleAxisd(est_01.rotation().transpose() * truth_01.rotation()).angle() * 180 / M_PI;
    std::printf("right in left's frame: position %.2f mm, rotation %.3f deg off (baseline %.0f mm)\n", position_mm,
                rotation_deg, 1e3 * truth_01.translation().norm());
    EXPECT_LT(position_mm, tol.position_mm);
    EXPECT_LT(rotation_deg, tol.rotation_deg);
  }

  calib::Rig rig_;
  synth::Chessboard chessboard_;
  synth::BoardMotion motion_;
  std::string session_;
};

TEST_F(OpenCvChessboard, CornersComeInTheBoardsOrder) {
  Render(calib::CameraModel::kPinholeRadtan);
  std::map<std::pair<std::string, uint64_t>, json> truth;
  std::ifstream in(fs::path(session_) / "truth/chessboard_corners.jsonl");
  for (std::string line; std::getline(in, line);) {
    const json j = json::parse(line);
    truth[{j["camera"].get<std::string>(), j["seq"].get<uint64_t>()}] = j["corners"];
  }
  capture::SessionReader reader(session_);
  int found = 0;
  double worst = 0;
  for (int c = 0; c < 2; ++c) {
    for (size_t i = 0; i < reader.num_frames(c); ++i) {
      const capture::Frame frame = reader.ReadFrame(c, i);
      std::vector<cv::Point2f> corners;
      if (!bench::FindChessboard(frame.gray, chessboard_, &corners)) continue;
      ++found;
      const json& t = truth.at({reader.cameras()[c].name, frame.seq});
      ASSERT_EQ(t.size(), corners.size()) << "found whole, so every corner is in view";
      for (const json& corner : t) {
        const cv::Point2f& p = corners[corner["id"].get<int>()];
        worst = std::max(worst, std::hypot(p.x - corner["px"][0].get<double>(), p.y - corner["px"][1].get<double>()));
      }
    }
  }
  std::printf("%d views found, worst corner %.3f px from its truth\n", found, worst);
  // 2 x 8 own views, 4 shared and the floor's: measured 24 found, the worst corner 0.19 px off
  // (noise, JPEG, steep views). A corner in another's place (the order of a mirror image or a half
  // turn) would be a square, 10 px or more, off.
  EXPECT_GE(found, 2 * 8);
  EXPECT_LT(worst, 0.4);
}

// Measured (12 views per camera, 20 corners each): rms 0.067 px; fx, fy off by 0.19-0.37 %; cx, cy
// by up to 1.6 px; the projection off by up to 4.0 px over the whole image (the image corners are
// beyond the few views' corners); the right camera 8.9 mm and 0.10 deg off. Tolerances about twice.
TEST_F(OpenCvChessboard, RecoversPinholeIntrinsicsAndTheSecondCamerasPose) {
  Render(calib::CameraModel::kPinholeRadtan);
  ExpectNearTruth(calib::CameraModel::kPinholeRadtan, {0.15, 0.0075, 3.5, 8, 20, 0.25});
  // A pair needing more frames than the session has links no cameras: the right one is left out, named.
  bench::OpenCvChessboardOptions strict;
  strict.min_shared_views = 1000;
  const bench::PeerCalibration alone =
      bench::CalibrateChessboardWithOpenCv(session_, chessboard_, calib::CameraModel::kPinholeRadtan, {}, strict);
  EXPECT_TRUE(alone.error.empty()) << alone.error;
  ASSERT_EQ(alone.rig.cameras.size(), 1u);
  EXPECT_EQ(alone.rig.cameras[0].camera.name, "left");
  EXPECT_NE(alone.rig.description.find("right (shares too few frames"), std::string::npos) << alone.rig.description;
}

// Measured (12 and 10 views, 2 dropped as ill-conditioned): rms 0.061 px; fx, fy off by 0.10-0.17 %;
// cx, cy by up to 1.14 px; the projection off by up to 13 px in the right camera's image corners
// (k1-k4 trade off where no corner was seen); the right camera 1.7 mm and 0.29 deg off.
// Tolerances about twice.
TEST_F(OpenCvChessboard, RecoversFisheyeIntrinsicsAndTheSecondCamerasPose) {
  Render(calib::CameraModel::kFisheyeEquidistant);
  ExpectNearTruth(calib::CameraModel::kFisheyeEquidistant, {0.15, 0.004, 2.5, 26, 4, 0.6});
}

TEST(OpenCvChessboardArgs, RefusesAnAmbiguousBoardAndAMissingSession) {
  EXPECT_THROW(bench::CalibrateChessboardWithOpenCv("/nonexistent", {5, 7, 0.04}, calib::CameraModel::kPinholeRadtan),
               std::invalid_argument);
  EXPECT_THROW(bench::CalibrateChessboardWithOpenCv("/nonexistent", {5, 6, 0.04}, calib::CameraModel::kPinholeRadtan),
               capture::SessionError);
}

}  // namespace

}  // namespace hanimcap::bench
