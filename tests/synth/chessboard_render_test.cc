// The rendered chessboard session (the OpenCV peer of `hanimcap bench calib`): the chessboard like
// an AprilGrid, its corners rendered where the truth says, and its board poses those of the
// AprilGrid session under the same motion and seed.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/board.h"
#include "synth/board_motion.h"
#include "synth/board_render.h"
#include "synth/chessboard_render.h"
#include "synth/random.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kA3 = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml";

std::vector<json> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<json> out;
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

Eigen::Isometry3d FromRows(const json& rows) {
  Eigen::Isometry3d T;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = rows[r][c].get<double>();
  }
  return T;
}

TEST(Chessboard, LikeTheAprilGridSharingItsCentre) {
  const calib::Board board = calib::ReadBoard(kA3);
  const synth::Chessboard cb = synth::ChessboardLike(board);
  // A3: a 254.2 x 360.8 mm grid at half its 53.3 mm pitch: 9.54 x 13.54 half pitches; of the odd
  // sums 10 x 13 squares of 254.2 / 10 mm cover the most of it (9 x 14 would be 25.77 mm squares).
  EXPECT_EQ(cb.squares_x, 10);
  EXPECT_EQ(cb.squares_y, 13);
  EXPECT_NEAR(cb.square_size_m, calib::BoardExtent(board).x() / 10, 1e-15);
  ASSERT_EQ(synth::NumInnerCorners(cb), 108);
  const Eigen::Vector3d mid = 0.5 * (synth::ChessboardCorner(cb, 0) + synth::ChessboardCorner(cb, 107));
  EXPECT_NEAR((mid - synth::BoardCentre(board)).norm(), 0, 1e-15);
  EXPECT_NEAR((synth::ChessboardCorner(cb, 1) - synth::ChessboardCorner(cb, 0)).x(), cb.square_size_m, 1e-15);
  EXPECT_NEAR((synth::ChessboardCorner(cb, 9) - synth::ChessboardCorner(cb, 0)).y(), cb.square_size_m, 1e-15);
  EXPECT_THROW(synth::ChessboardCorner(cb, 108), std::out_of_range);

  const synth::BoardPrint print = synth::MakeChessboardPrint(cb);
  EXPECT_EQ(print.patterns.size(), 65u);  // half of the 130 squares are black
  EXPECT_NEAR((print.tag_centres[0] - Eigen::Vector3d(cb.origin_m.x(), cb.origin_m.y(), 0)).norm(),
              cb.square_size_m / std::sqrt(2), 1e-15)
      << "the bottom-left square is black";
  EXPECT_THROW(synth::MakeChessboardPrint({2, 5, 0.03}), std::invalid_argument);
  calib::Board tiny = board;
  tiny.rows = tiny.cols = 1;  // 41 mm: 1.54 half pitches
  EXPECT_THROW(synth::ChessboardLike(tiny), std::invalid_argument);
}

// Both OpenCV detectors on noise-free 640x480 renders of the A3-like chessboard at three poses
// (facing the camera at 0.6 m; tilted 30 and 20 degrees; tilted 50 degrees at 0.8 m): every
// inner corner found, each near its true pixel.
TEST(Chessboard, OpenCvFindsTheRenderedCornersAtTheTruth) {
  const synth::Chessboard cb = synth::ChessboardLike(calib::ReadBoard(kA3));
  calib::Rig rig;
  rig.cameras.push_back(synth_test::LookingCamera("cam", 640, 480, 560, {0.3, 1.5, 1.2}, {0, 1.1, 0}, -0.04));
  const calib::RigCamera& cam = rig.cameras[0];
  const synth::StudioOptions studio;
  const synth::RoomViews views = synth::MakeRoomViews(rig, 1, studio);
  const synth::BoardPrint print = synth::MakeChessboardPrint(cb);
  synth::SensorOptions noise_free;
  noise_free.read_noise = 0;
  noise_free.shot_noise_gain = 0;
  const Eigen::Vector3d centre(cb.origin_m.x() + cb.squares_x * cb.square_size_m / 2,
                               cb.origin_m.y() + cb.squares_y * cb.square_size_m / 2, 0);
  const cv::Size pattern(cb.squares_x - 1, cb.squares_y - 1);
  struct Pose {
    double tilt_x, tilt_y, depth;
  };
  double worst_sb = 0, worst_classic = 0, sum_sb = 0, sum_classic = 0;
  int n = 0;
  for (const Pose& pose : {Pose{0, 0, 0.6}, Pose{0.52, 0.35, 0.6}, Pose{0.87, -0.2, 0.8}}) {
    Eigen::Isometry3d T_cam_board = Eigen::Isometry3d::Identity();
    T_cam_board.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                           Eigen::AngleAxisd(pose.tilt_x, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                           Eigen::AngleAxisd(pose.tilt_y, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T_cam_board.translation() = Eigen::Vector3d(0, 0, pose.depth) - T_cam_board.linear() * centre;
    const Eigen::Isometry3d T_world_board = cam.T_world_cam * T_cam_board;
    const synth::CameraScene scene =
        synth::MakeBoardScene(print, T_world_board, cam, studio.lighting, studio.materials);
    std::vector<uint8_t> gray;
    synth::Rng rng(3);
    synth::Expose(synth::RenderScenes(views.rays[0], views.backgrounds[0], {scene}, studio.raster), noise_free, rng,
                  &gray);
    const cv::Mat image(480, 640, CV_8UC1, gray.data());
    std::vector<Eigen::Vector2d> truth;
    for (int i = 0; i < synth::NumInnerCorners(cb); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(calib::ProjectWorldPoint(cam, T_world_board * synth::ChessboardCorner(cb, i), &uv));
      ASSERT_TRUE(calib::IsInImage(cam.camera, uv));
      truth.push_back(uv);
    }
    // The detectors' order may be any of the board's symmetries: each corner against the nearest truth.
    const auto error = [&truth](const cv::Point2f& p) {
      double best = 1e9;
      for (const Eigen::Vector2d& t : truth) best = std::min(best, (t - Eigen::Vector2d(p.x, p.y)).norm());
      return best;
    };
    std::vector<cv::Point2f> sb, classic;
    ASSERT_TRUE(cv::findChessboardCornersSB(image, pattern, sb, cv::CALIB_CB_ACCURACY)) << "tilt " << pose.tilt_x;
    ASSERT_TRUE(
        cv::findChessboardCorners(image, pattern, classic, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        << "tilt " << pose.tilt_x;
    cv::cornerSubPix(image, classic, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-3));
    ASSERT_EQ(sb.size(), truth.size());
    ASSERT_EQ(classic.size(), truth.size());
    for (size_t i = 0; i < truth.size(); ++i) {
      worst_sb = std::max(worst_sb, error(sb[i]));
      worst_classic = std::max(worst_classic, error(classic[i]));
      sum_sb += error(sb[i]);
      sum_classic += error(classic[i]);
      ++n;
    }
  }
  std::printf(
      "chessboard corners vs truth over %d: findChessboardCornersSB mean %.4f worst %.4f px; "
      "findChessboardCorners + cornerSubPix mean %.4f worst %.4f px\n",
      n, sum_sb / n, worst_sb, sum_classic / n, worst_classic);
  // Measured (108 corners x 3 views, 18-24 px squares): SB mean 0.043, worst 0.240 px;
  // classic + cornerSubPix mean 0.065, worst 0.147 px (a corner of the 50-degree view). Where the
  // renderer put the squares' edges a pixel off, this would fail.
  EXPECT_LT(sum_sb / n, 0.06);
  EXPECT_LT(worst_sb, 0.4);
  EXPECT_LT(sum_classic / n, 0.08);
  EXPECT_LT(worst_classic, 0.2);
}

class ChessboardSession : public synth_test::ScratchTest {};

// The chessboard session of a short motion (3 views per camera, 1 per pair, 2 fps, 160x120 images)
// has the AprilGrid session's frames and board poses byte for byte, and its truth corners are the
// projections of the board's corners at those poses.
TEST_F(ChessboardSession, SamePosesAsTheAprilGridSessionAndTruthAtTheirProjection) {
  const calib::Board board = calib::ReadBoard(kA3);
  const synth::Chessboard cb = synth::ChessboardLike(board);
  calib::Rig rig;
  rig.cameras.push_back(synth_test::LookingCamera("left", 160, 120, 136, {-1.2, 1.8, 2.1}, {0, 1, 0}, -0.04));
  rig.cameras.push_back(synth_test::LookingCamera("right", 160, 120, 136, {1.2, 1.8, 2.1}, {0, 1, 0}, -0.04));
  synth::BoardMotionOptions mo;
  mo.views_per_camera = 3;
  mo.views_per_pair = 1;
  mo.hold_seconds = 0.5;  // one frame period
  mo.floor_seconds = 0.5;
  const synth::BoardMotion motion = synth::PlanBoardMotion(board, rig, mo);
  synth::SessionRenderOptions o;
  o.seed = 4;
  o.fps = 2;
  o.timing.drop_probability = 0.05;  // drops drawn alike in both sessions
  const synth::SessionRenderSummary grid = synth::RenderBoardSession((dir_ / "grid").string(), board, rig, motion, o);
  const synth::SessionRenderSummary chess =
      synth::RenderChessboardSession((dir_ / "chess").string(), cb, rig, motion, o);
  EXPECT_EQ(chess.frames, grid.frames);
  EXPECT_EQ(chess.images_written, grid.images_written);
  EXPECT_EQ(chess.images_dropped, grid.images_dropped);
  for (const char* f :
       {"truth/board_poses.jsonl", "truth/floor.json", "truth/render.json", "truth/rig.yaml", "rig.yaml"}) {
    EXPECT_EQ(synth_test::Slurp(dir_ / "grid" / f), synth_test::Slurp(dir_ / "chess" / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir_ / "chess" / "board.yaml"));
  const json description = json::parse(synth_test::Slurp(dir_ / "chess/truth/chessboard.json"));
  EXPECT_EQ(description["squares_x"], cb.squares_x);
  EXPECT_EQ(description["square_size_m"].get<double>(), cb.square_size_m);

  const std::vector<json> poses = ReadLines(dir_ / "chess/truth/board_poses.jsonl");
  const std::vector<json> lines = ReadLines(dir_ / "chess/truth/chessboard_corners.jsonl");
  const std::vector<json> tag_lines = ReadLines(dir_ / "grid/truth/tags.jsonl");
  ASSERT_EQ(lines.size(), tag_lines.size());
  double worst = 0;
  int whole_views = 0;
  for (size_t l = 0; l < lines.size(); ++l) {
    const json& line = lines[l];
    for (const char* key : {"camera", "seq", "t_true_ns", "t_ns", "dropped"})
      EXPECT_EQ(line[key], tag_lines[l][key]) << key;
    const Eigen::Isometry3d T = FromRows(poses[line["seq"].get<int>()]["T_world_board"]);
    const calib::RigCamera& cam = rig.cameras[rig.Find(line["camera"].get<std::string>())];
    for (const json& c : line["corners"]) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(calib::ProjectWorldPoint(cam, T * synth::ChessboardCorner(cb, c["id"]), &uv));
      worst = std::max(worst, (uv - Eigen::Vector2d(c["px"][0], c["px"][1])).norm());
    }
    whole_views += static_cast<int>(line["corners"].size()) == synth::NumInnerCorners(cb);
  }
  EXPECT_LT(worst, 1e-6);  // the file rounds to 1e-7 px
  EXPECT_GE(whole_views, 2 * 3) << "each camera sees the whole board in its own views";
}

}  // namespace
}  // namespace hanimcap
