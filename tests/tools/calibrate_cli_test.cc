// `hanimcap calibrate` end to end on a small rendered calibration session (hanimcap render-board):
// the rig it writes against the true one (through `hanimcap eval-rig`), its report, and its errors.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "calib/board.h"
#include "calib/rig.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test_util::Hanimcap;

const std::string kA2 = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a2.yaml";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Two 640x480 cameras 60 degrees apart, 1.5 m from the centre and 1.5 m high, looking at (0, 0.4, 0):
// close enough that the A2 board's 60 mm tags are found lying on the floor (about 12 px wide; an A3
// board's 41 mm tags at calib/rigs/trio640.yaml's 2.9 m are not).
calib::Rig TestRig() {
  calib::Rig rig;
  for (int i = 0; i < 2; ++i) {
    const double azimuth = (i == 0 ? -30 : 30) * M_PI / 180;
    calib::RigCamera c;
    c.camera.name = "cam" + std::to_string(i);
    c.camera.width = 640;
    c.camera.height = 480;
    c.camera.intrinsics = {430.0 + i, 430.5 + i, 320.5 - i, 239.5 + i};
    c.camera.distortion = {-0.05, 0.01, 0.0002, -0.0001, 0};
    c.T_world_cam = calib::LookAt({1.5 * std::sin(azimuth), 1.5, 1.5 * std::cos(azimuth)}, {0, 0.4, 0});
    rig.cameras.push_back(c);
  }
  return rig;
}

// The true rig in the world calibration builds from the board on the floor (calib/rig_calibration.h:
// origin at the centre of the board's grid, +Y its face, +X its x, +Z its -y), from truth/floor.json.
calib::Rig TruthInFloorWorld(const fs::path& session) {
  const calib::Rig truth = calib::ReadRig((session / "truth/rig.yaml").string());
  const calib::Board board = calib::ReadBoard((session / "truth/board.yaml").string());
  const json floor = json::parse(Slurp(session / "truth/floor.json"));
  Eigen::Isometry3d T_world_board = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) T_world_board.matrix()(r, c) = floor["T_world_board"][r][c].get<double>();
  }
  Eigen::Isometry3d T_board_floor = Eigen::Isometry3d::Identity();
  T_board_floor.linear().row(0) = Eigen::Vector3d::UnitX();   // floor X = board x
  T_board_floor.linear().row(1) = -Eigen::Vector3d::UnitZ();  // floor -Z = board y
  T_board_floor.linear().row(2) = Eigen::Vector3d::UnitY();   // floor Y = board z
  T_board_floor.translation() << calib::BoardExtent(board) / 2, 0;
  const Eigen::Isometry3d T_floor_world = (T_world_board * T_board_floor).inverse();
  calib::Rig out = truth;
  for (calib::RigCamera& c : out.cameras) c.T_world_cam = T_floor_world * c.T_world_cam;
  return out;
}

class CalibrateCli : public test_util::TempDirTest {
 protected:
  // One session for all tests: 5 poses per camera (and the pair's and the floor's) at 1 fps, 45
  // frames per camera, of which about 28 show the board; 2.3 s to render, 1.3 s to calibrate.
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("hanimcap_calibrate_cli_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    calib::WriteRig(TestRig(), (root_ / "rig.yaml").string());
    const auto r = Hanimcap("render-board --board " + kA2 + " --rig " + (root_ / "rig.yaml").string() +
                            " --views 5 --fps 1 --jpeg-quality 75 --seed 3 --quiet --out " + session().string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static fs::path session() { return root_ / "session"; }

  static fs::path root_;
};
fs::path CalibrateCli::root_;

json SummaryLine(const std::string& eval_output) {
  const size_t start = eval_output.rfind("{\"summary\"");
  EXPECT_NE(start, std::string::npos) << eval_output;
  return json::parse(eval_output.substr(start == std::string::npos ? 0 : start));
}

TEST_F(CalibrateCli, WritesTheRigInTheFloorsWorldAndAReport) {
  const fs::path rig_path = dir_ / "rig.yaml", report = dir_ / "report";
  const auto r = Hanimcap("calibrate " + session().string() + " --board " + (session() / "board.yaml").string() +
                          " --out " + rig_path.string() + " --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("cam0 (640x480, pinhole-radtan): RMS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("fx 430."), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("position std (x y z)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(2 of 2 cameras)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("WARNING"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << "no progress display when not on a terminal";

  const calib::Rig rig = calib::ReadRig(rig_path.string());
  ASSERT_EQ(rig.cameras.size(), 2u);
  for (const calib::RigCamera& c : rig.cameras) {
    ASSERT_TRUE(c.intrinsics_std && c.distortion_std && c.rms_px) << c.camera.name;
    // The std devs of the intrinsics, refined in the bundle adjustment (0.24 and 0.38 px from each
    // camera's own calibration).
    EXPECT_GT((*c.intrinsics_std)[0], 0.01);
    EXPECT_LT((*c.intrinsics_std)[0], 1.0);
    EXPECT_EQ((*c.distortion_std)[4], 0) << "k3 is not fitted without --k3";
    // The sensor's noise and JPEG give corners of about 0.1 px (measured 0.10 and 0.12 px).
    EXPECT_LT(*c.rms_px, 0.2);
  }
  EXPECT_EQ(rig.created_by, "hanimcap 0.1.0 calibrate");

  // Measured (seed 3), worst camera, the intrinsics refined in the bundle adjustment: focal 4.3e-4,
  // principal point 0.31 px, position 1.94 mm, rotation 0.059 deg (with them held: 1.6e-4, 0.39 px,
  // 1.35 mm, 0.090 deg; 5 views per camera, a 60-degree pair). Reported 1-sigma from each camera's
  // own calibration: fx 0.24-0.38 px (<= 9e-4), (cx, cy) <= 0.33 px; the bundle adjustment's
  // position <= 1 mm and rotation <= 0.035 deg, to which the intrinsics' errors add: 9e-4 of the
  // 1.6 m to the board (1.4 mm) and 0.33 px / 430 px (0.045 deg). The tolerances are 3 sigma of
  // those: 3e-3, 1 px, 5 mm, 0.16 deg.
  calib::WriteRig(TruthInFloorWorld(session()), (dir_ / "truth_floor.yaml").string());
  const auto e = Hanimcap("eval-rig " + (dir_ / "truth_floor.yaml").string() + " " + rig_path.string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  std::printf("%s", e.output.c_str());
  const json s = SummaryLine(e.output);
  EXPECT_LT(s["max_focal_rel_err"].get<double>(), 3e-3) << e.output;
  EXPECT_LT(s["max_principal_point_err_px"].get<double>(), 1.0) << e.output;
  EXPECT_LT(s["max_position_err_mm"].get<double>(), 5.0) << e.output;
  EXPECT_LT(s["max_rotation_err_deg"].get<double>(), 0.16) << e.output;

  for (const char* f : {"index.html", "cam0_coverage.png", "cam1_coverage.png"})
    EXPECT_TRUE(fs::exists(report / f)) << f;
  const std::string html = Slurp(report / "index.html");
  EXPECT_NE(html.find("<img src=\"cam0_coverage.png\""), std::string::npos) << "relative links";
  EXPECT_NE(html.find("<svg class=\"topview\""), std::string::npos);
  EXPECT_NE(html.find("Camera cam1"), std::string::npos);
  EXPECT_NE(html.find("Projection uncertainty"), std::string::npos);
  EXPECT_EQ(html.find("WARNING"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "rig.yaml.tmp"));
}

TEST_F(CalibrateCli, InACamerasWorld) {
  const fs::path rig_path = dir_ / "rig.yaml";
  const auto r = Hanimcap("calibrate " + session().string() + " --board " + kA2 + " --world cam1 --quiet --out " +
                          rig_path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "") << "--quiet";
  const calib::Rig rig = calib::ReadRig(rig_path.string());
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_TRUE(rig.cameras[1].T_world_cam.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  // cam0 in cam1's frame against the truth: measured 0.59 mm and 0.054 deg; tolerances as above.
  const calib::Rig truth = calib::ReadRig((session() / "truth/rig.yaml").string());
  const Eigen::Isometry3d want = truth.cameras[1].T_world_cam.inverse() * truth.cameras[0].T_world_cam;
  const Eigen::Isometry3d got = rig.cameras[0].T_world_cam;
  EXPECT_LT(1e3 * (got.translation() - want.translation()).norm(), 5.0);
  EXPECT_LT(Eigen::AngleAxisd(want.linear().transpose() * got.linear()).angle() * 180 / M_PI, 0.16);
}

// The errors need no rendered session of the full size.
using CalibrateCliErrors = test_util::TempDirTest;

TEST_F(CalibrateCliErrors, ABadBoardFileFails) {
  const fs::path session = dir_ / "no-session";     // the board is read first
  const fs::path kalibr = dir_ / "aprilgrid.yaml";  // Kalibr's printout: apriltag 3.3 cannot decode it
  std::ofstream(kalibr) << "target_type: aprilgrid\ntagCols: 5\ntagRows: 7\ntagSize: 0.06\ntagSpacing: 0.3\n";
  auto r = Hanimcap("calibrate " + session.string() + " --board " + kalibr.string() + " --out " +
                    (dir_ / "r.yaml").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("board file " + kalibr.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("border"), std::string::npos) << r.output;

  const fs::path typo = dir_ / "typo.yaml";
  std::ofstream(typo) << "format: hanimcap-board\nversion: 1\nrows: 7\ncols: 5\ntag_sise_m: 0.06\n";
  r = Hanimcap("calibrate " + session.string() + " --board " + typo.string() + " --out " + (dir_ / "r.yaml").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(typo.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "r.yaml"));
}

TEST_F(CalibrateCliErrors, TooFewViewsOrAWrongWorldFail) {
  // One pose per camera at 0.5 fps: cam1 sees the board in 6 frames, fewer than the 8 needed. (A
  // full search finds it in a 7th: the tag tracker searches around the tags of the frame before,
  // and at 0.5 fps the board has moved on.)
  const fs::path sparse = dir_ / "sparse";
  calib::WriteRig(TestRig(), (dir_ / "rig.yaml").string());
  auto r = Hanimcap("render-board --board " + kA2 + " --rig " + (dir_ / "rig.yaml").string() +
                    " --views 1 --fps 0.5 --jpeg-quality 75 --seed 3 --quiet --out " + sparse.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = Hanimcap("calibrate " + sparse.string() + " --board " + kA2 + " --out " + (dir_ / "r.yaml").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing written"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera cam1 (6 frames show the board)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at least 8 are needed: record more views"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "r.yaml"));

  r = Hanimcap("calibrate " + sparse.string() + " --board " + kA2 + " --world cam7 --out " +
               (dir_ / "r.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--world cam7: neither floor nor a camera of the session (cam0 cam1)"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace hanimcap
