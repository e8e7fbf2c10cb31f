// The rendered calibration session (hanimcap render-board): the board's plan of poses, the truth
// it writes, and that a detector finds the rendered board where the truth says.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calib/board.h"
#include "capture/session_reader.h"
#include "capture/tag_detector.h"
#include "synth/board_motion.h"
#include "synth/board_render.h"
#include "synth/random.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using synth::BoardKey;

const std::string kA3 = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml";

// Two small cameras 60 degrees apart around the capture area, as a rig's neighbours are.
calib::Rig SmallRig(int width = 320, int height = 240) {
  calib::Rig rig;
  const double f = 0.85 * width;
  rig.cameras.push_back(synth_test::LookingCamera("left", width, height, f, {-1.2, 1.8, 2.1}, {0, 1, 0}, -0.04));
  rig.cameras.push_back(synth_test::LookingCamera("right", width, height, f, {1.2, 1.8, 2.1}, {0, 1, 0}, -0.04));
  return rig;
}

Eigen::Isometry3d FromRows(const json& rows) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  }
  Eigen::Isometry3d T;
  T.matrix() = m;
  return T;
}

std::vector<json> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<json> out;
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

// Angle between the board's face normal and the direction to the camera, degrees.
double ViewAngle(const calib::RigCamera& camera, const Eigen::Isometry3d& T_world_board, const calib::Board& board) {
  const Eigen::Vector3d to_camera =
      (camera.T_world_cam.translation() - T_world_board * synth::BoardCentre(board)).normalized();
  return std::acos(to_camera.dot(T_world_board.rotation().col(2))) * 180 / 3.14159265358979;
}

// Where no camera would see the floor's tags large enough, the board still ends face up on the
// floor, in the middle of the cameras.
TEST(BoardMotion, EndsFaceUpOnTheFloorWhereNoCameraSeesIt) {
  const calib::Board board = calib::ReadBoard(kA3);
  const calib::Rig rig = SmallRig();
  synth::BoardMotionOptions o;
  o.views_per_camera = 2;
  o.views_per_pair = 0;
  o.floor_min_tag_px = 1000;
  const BoardKey floor = synth::PlanBoardMotion(board, rig, o).keys.back();
  ASSERT_EQ(floor.purpose, BoardKey::Purpose::kFloor);
  EXPECT_TRUE(floor.cameras.empty());
  EXPECT_NEAR((floor.T_world_board.rotation().col(2) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  const Eigen::Vector3d mid = (rig.cameras[0].T_world_cam.translation() + rig.cameras[1].T_world_cam.translation()) / 2;
  const Eigen::Vector3d centre = floor.T_world_board * synth::BoardCentre(board);
  EXPECT_NEAR((centre - Eigen::Vector3d(mid.x(), 0, mid.z())).norm(), 0, 1e-12);
}

TEST(BoardMotion, ViewsAreDiverseSharedAndEndOnTheFloor) {
  const calib::Board board = calib::ReadBoard(kA3);
  const calib::Rig rig = SmallRig();
  synth::BoardMotionOptions o;
  o.views_per_camera = 12;
  o.views_per_pair = 3;
  o.floor_min_tag_px = 0;  // the planned geometry only: at 320x240 the floor's tags are too small to find
  const synth::BoardMotion motion = synth::PlanBoardMotion(board, rig, o);
  for (int c = 0; c < 2; ++c) {
    const calib::RigCamera& cam = rig.cameras[c];
    int views = 0;
    double max_angle = 0, min_angle = 90;
    bool corner_reached[4] = {false, false, false, false};  // image quarters, by the board's nearest corner
    for (const BoardKey& k : motion.keys) {
      if (k.purpose != BoardKey::Purpose::kCamera || k.cameras[0] != c) continue;
      ++views;
      EXPECT_TRUE(synth::BoardInView(board, cam, k.T_world_board, o.margin_px));
      const double angle = ViewAngle(cam, k.T_world_board, board);
      max_angle = std::max(max_angle, angle);
      min_angle = std::min(min_angle, angle);
      // A quarter is reached when a corner of the grid lies in the outer half of it (towards the
      // image corner), so that the views cover the image's corners, not only its middle.
      const Eigen::Vector2d e = calib::BoardExtent(board);
      for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(e.x(), 0, 0),
                                       Eigen::Vector3d(0, e.y(), 0), Eigen::Vector3d(e.x(), e.y(), 0)}) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(calib::ProjectWorldPoint(cam, k.T_world_board * p, &uv));
        const double fx = uv.x() / cam.camera.width, fy = uv.y() / cam.camera.height;
        if (fx < 0.25 && fy < 0.25) corner_reached[0] = true;
        if (fx > 0.75 && fy < 0.25) corner_reached[1] = true;
        if (fx < 0.25 && fy > 0.75) corner_reached[2] = true;
        if (fx > 0.75 && fy > 0.75) corner_reached[3] = true;
      }
    }
    EXPECT_EQ(views, o.views_per_camera) << cam.camera.name;
    // Tilts up to 60 degrees about both axes: the views span a wide range of angles.
    EXPECT_GT(max_angle, 40) << cam.camera.name;
    EXPECT_LT(min_angle, 25) << cam.camera.name;
    for (int q = 0; q < 4; ++q) EXPECT_TRUE(corner_reached[q]) << cam.camera.name << " quarter " << q;
  }
  int pairs = 0;
  for (const BoardKey& k : motion.keys) {
    if (k.purpose != BoardKey::Purpose::kPair) continue;
    ++pairs;
    EXPECT_TRUE(synth::BoardInView(board, rig.cameras[0], k.T_world_board, o.margin_px));
    EXPECT_TRUE(synth::BoardInView(board, rig.cameras[1], k.T_world_board, o.margin_px));
  }
  EXPECT_EQ(pairs, o.views_per_pair);
  const BoardKey& floor = motion.keys.back();
  ASSERT_EQ(floor.purpose, BoardKey::Purpose::kFloor);
  EXPECT_EQ(floor.cameras.size(), 2u) << "both cameras see the floor in front of them";
  EXPECT_NEAR(floor.end - floor.start, o.floor_seconds, 1e-12);
  EXPECT_NEAR((floor.T_world_board.rotation().col(2) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  EXPECT_NEAR(floor.T_world_board.translation().y(), 0, 1e-12);

  // Carried smoothly: the pose changes little from one 30 fps frame to the next anywhere.
  double max_step = 0;
  for (double t = 0; t + 1.0 / 30 <= motion.duration; t += 1.0 / 30) {
    const Eigen::Vector3d a = motion.PoseAt(t) * motion.centre, b = motion.PoseAt(t + 1.0 / 30) * motion.centre;
    max_step = std::max(max_step, (b - a).norm());
  }
  EXPECT_LT(max_step, o.speed / 30 * 1.01);
}

class BoardSession : public synth_test::ScratchTest {
 protected:
  // A short session: 3 views per camera, 1 per pair, 2 frames per second, 160x120 images.
  synth::SessionRenderSummary Render(const fs::path& out, const calib::Rig& rig, uint64_t seed) {
    synth::BoardMotionOptions mo;
    mo.views_per_camera = 3;
    mo.views_per_pair = 1;
    mo.seed = seed;
    mo.hold_seconds = 0.5;  // one frame period
    mo.floor_seconds = 0.5;
    motion_ = synth::PlanBoardMotion(board_, rig, mo);
    synth::SessionRenderOptions o;
    o.seed = seed;
    o.fps = 2;
    o.timing.drop_probability = 0;
    return synth::RenderBoardSession(out.string(), board_, rig, motion_, o);
  }
  calib::Board board_ = calib::ReadBoard(kA3);
  synth::BoardMotion motion_;
};

TEST_F(BoardSession, TruthIsTheProjectionOfTheBoardAndEveryCameraGetsItsViews) {
  const calib::Rig rig = SmallRig(160, 120);
  const fs::path out = dir_ / "s";
  const synth::SessionRenderSummary s = Render(out, rig, 3);
  EXPECT_EQ(s.images_written, 2 * s.frames);
  for (const char* f : {"session.json", "rig.yaml", "board.yaml", "truth/rig.yaml", "truth/board.yaml",
                        "truth/board_poses.jsonl", "truth/tags.jsonl", "truth/floor.json", "truth/render.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_EQ(calib::ReadBoard((out / "truth/board.yaml").string()), board_);
  const calib::Rig truth_rig = calib::ReadRig((out / "truth/rig.yaml").string());
  const std::vector<json> poses = ReadLines(out / "truth/board_poses.jsonl");
  const std::vector<json> tags = ReadLines(out / "truth/tags.jsonl");
  ASSERT_EQ(static_cast<int>(poses.size()), s.frames);
  ASSERT_EQ(tags.size(), poses.size() * 2);

  double worst = 0;
  std::map<std::string, int> good_views;  // held camera views with >= 4 whole tags
  for (const json& line : tags) {
    const int seq = line["seq"];
    const json& pose = poses[seq];
    EXPECT_EQ(pose["seq"], seq);
    EXPECT_EQ(pose["t_true_ns"], line["t_true_ns"]);
    const Eigen::Isometry3d T = FromRows(pose["T_world_board"]);
    const calib::RigCamera& cam = truth_rig.cameras[truth_rig.Find(line["camera"].get<std::string>())];
    int whole = 0;
    for (const json& tag : line["tags"]) {
      const std::array<Eigen::Vector3d, 4> corners = calib::TagCorners(board_, tag["id"]);
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(calib::ProjectWorldPoint(cam, T * corners[k], &uv));
        worst = std::max(worst, (uv - Eigen::Vector2d(tag["corners"][k][0], tag["corners"][k][1])).norm());
      }
      whole += tag["visibility"].get<double>() == 1;
    }
    if (pose["purpose"] == "camera" && whole >= 4) ++good_views[cam.camera.name];
  }
  EXPECT_LT(worst, 1e-6);  // the file rounds to 1e-7 px
  for (const calib::RigCamera& c : rig.cameras) EXPECT_GE(good_views[c.camera.name], 3) << c.camera.name;

  const json floor = json::parse(synth_test::Slurp(out / "truth/floor.json"));
  ASSERT_FALSE(floor["frames"].empty());
  for (const json& f : floor["frames"]) {
    const Eigen::Isometry3d T = FromRows(poses[f.get<int>()]["T_world_board"]);
    EXPECT_NEAR((T.rotation().col(2) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
    for (int id = board_.first_id; id < board_.first_id + calib::NumTags(board_); ++id) {
      for (const Eigen::Vector3d& p : calib::TagCorners(board_, id)) EXPECT_NEAR((T * p).y(), 0, 1e-12);
    }
  }
  EXPECT_EQ(floor["frames"].back().get<int>(), s.frames - 1) << "the session ends on the floor";
}

TEST_F(BoardSession, SameSeedSameBytes) {
  const calib::Rig rig = SmallRig(96, 72);
  Render(dir_ / "a", rig, 5);
  Render(dir_ / "b", rig, 5);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "a")) {
    if (!e.is_regular_file()) continue;
    ++files;
    const fs::path rel = fs::relative(e.path(), dir_ / "a");
    EXPECT_EQ(synth_test::Slurp(e.path()), synth_test::Slurp(dir_ / "b" / rel)) << rel;
  }
  EXPECT_GE(files, 10);
}

// One close, tilted view at 640x480 with the default noise and no JPEG: apriltag (through
// capture::TagDetector and its corner refinement) finds every whole tag near the truth.
TEST(BoardRender, DetectorFindsTheBoardAtTheTruth) {
  const calib::Board board = calib::ReadBoard(kA3);
  calib::Rig rig;
  rig.cameras.push_back(synth_test::LookingCamera("cam", 640, 480, 560, {0.3, 1.5, 1.2}, {0, 1.1, 0}, -0.04));
  const calib::RigCamera& cam = rig.cameras[0];
  // The board 0.75 m in front of the camera, facing it, tilted 30 and 20 degrees.
  Eigen::Isometry3d T_cam_board = Eigen::Isometry3d::Identity();
  T_cam_board.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                         Eigen::AngleAxisd(0.52, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                         Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_cam_board.translation() = Eigen::Vector3d(0, 0, 0.75) - T_cam_board.linear() * synth::BoardCentre(board);
  const Eigen::Isometry3d T_world_board = cam.T_world_cam * T_cam_board;
  ASSERT_TRUE(synth::BoardInView(board, cam, T_world_board, 4));

  const synth::StudioOptions studio;
  const synth::RoomViews views = synth::MakeRoomViews(rig, 1, studio);
  const synth::BoardPrint print = synth::MakeBoardPrint(board);
  const synth::CameraScene scene = synth::MakeBoardScene(print, T_world_board, cam, studio.lighting, studio.materials);
  std::vector<uint8_t> gray;
  synth::Rng rng(3);
  synth::Expose(synth::RenderScenes(views.rays[0], views.backgrounds[0], {scene}, studio.raster),
                synth::SensorOptions{}, rng, &gray);
  const cv::Mat image(480, 640, CV_8UC1, gray.data());

  capture::TagDetector detector;
  capture::FrameDetections frame;
  detector.Detect(image, &frame);
  std::map<int, synth::TagTruth> truth;
  for (const synth::TagTruth& t : synth::BoardTruth(print, T_world_board, cam, views.rays[0], scene)) {
    if (t.visibility == 1) truth[board.first_id + t.tag] = t;
  }
  ASSERT_EQ(static_cast<int>(truth.size()), calib::NumTags(board));
  int found = 0;
  double worst = 0;
  for (const capture::TagObservation& obs : frame.tags) {
    const auto it = truth.find(obs.id);
    ASSERT_NE(it, truth.end()) << "id " << obs.id << " is not on the board";
    ++found;
    for (int k = 0; k < 4; ++k) worst = std::max(worst, (obs.corners[k] - it->second.corners[k]).norm());
  }
  std::printf("board: %d of %zu tags found, worst corner %.3f px\n", found, truth.size(), worst);
  EXPECT_EQ(found, static_cast<int>(truth.size()));
  EXPECT_LT(worst, 0.1);
}

TEST_F(BoardSession, CliWritesASessionThatInfoReads) {
  calib::WriteRig(SmallRig(96, 72), (dir_ / "rig.yaml").string());
  const fs::path out = dir_ / "cli";
  const test_util::CommandResult r =
      test_util::Hanimcap("render-board --board " + kA3 + " --rig " + (dir_ / "rig.yaml").string() +
                          " --views 2 --fps 2 --seed 2 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ms per image"), std::string::npos) << r.output;
  const test_util::CommandResult info = test_util::Hanimcap("info " + out.string());
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("left"), std::string::npos) << info.output;
  capture::SessionReader reader(out.string());
  EXPECT_EQ(reader.cameras().size(), 2u);
  EXPECT_TRUE(reader.damage().empty());
  const test_util::CommandResult bad =
      test_util::Hanimcap("render-board --board " + kA3 + " --rig " + (dir_ / "rig.yaml").string() +
                          " --views 0 --out " + (dir_ / "x").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

}  // namespace
}  // namespace hanimcap
