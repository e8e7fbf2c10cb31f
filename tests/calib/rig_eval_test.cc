// EvaluateRig and `hanimcap eval-rig` on hand-made rigs whose errors are known exactly.
#include "calib/rig_eval.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

RigCamera MakeCamera(const std::string& name, const Eigen::Vector3d& eye) {
  RigCamera c;
  c.camera.name = name;
  c.camera.width = 1280;
  c.camera.height = 720;
  c.camera.intrinsics = {800, 800, 640, 360};
  c.T_world_cam = LookAt(eye, {0, 1, 0});
  return c;
}

Rig Truth() {
  Rig rig;
  rig.cameras = {MakeCamera("cam0", {1.5, 2, 1.5}), MakeCamera("cam1", {-1.5, 2, 1.5}),
                 MakeCamera("cam2", {0, 2.5, -2})};
  return rig;
}

// cam1 off by known amounts: fy 1 % (fx 0.5 %), principal point (3, 4) px, centre (3, 0, 4) mm,
// a 0.5 degree turn.
Rig Estimate() {
  Rig rig = Truth();
  Camera& c = rig.cameras[1].camera;
  c.intrinsics = {804, 808, 643, 364};
  rig.cameras[1].T_world_cam.translation() += Eigen::Vector3d(0.003, 0, 0.004);
  rig.cameras[1].T_world_cam.linear() =
      rig.cameras[1].T_world_cam.linear() * Eigen::AngleAxisd(0.5 * kDeg, Eigen::Vector3d(1, 2, 3).normalized());
  return rig;
}

TEST(EvaluateRig, ExactFiguresOnAHandMadeRig) {
  const RigEvaluation eval = EvaluateRig(Truth(), Estimate());
  ASSERT_EQ(eval.cameras.size(), 3u);
  for (int i : {0, 2}) {
    EXPECT_EQ(eval.cameras[i].focal_rel_err, 0);
    EXPECT_EQ(eval.cameras[i].principal_point_err_px, 0);
    EXPECT_EQ(eval.cameras[i].position_err_mm, 0);
    EXPECT_EQ(eval.cameras[i].rotation_err_deg, 0);
  }
  const CameraError& e = eval.cameras[1];
  EXPECT_EQ(e.camera, "cam1");
  EXPECT_DOUBLE_EQ(e.focal_rel_err, 0.01);
  EXPECT_DOUBLE_EQ(e.principal_point_err_px, 5);
  EXPECT_NEAR(e.position_err_mm, 5, 1e-9);
  EXPECT_NEAR(e.rotation_err_deg, 0.5, 1e-9);
}

TEST(EvaluateRig, RigidAlignmentUndoesAChangeOfWorld) {
  // The same rig in another world frame (turned 30 degrees about Y, moved 2 m).
  Eigen::Isometry3d T_other_world = Eigen::Isometry3d::Identity();
  T_other_world.linear() = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_other_world.translation() = Eigen::Vector3d(2, 0.5, -1);
  Rig moved = Truth();
  for (RigCamera& c : moved.cameras) c.T_world_cam = T_other_world * c.T_world_cam;

  EXPECT_GT(EvaluateRig(Truth(), moved).cameras[0].position_err_mm, 1000);
  const RigEvaluation aligned = EvaluateRig(Truth(), moved, RigAlignment::kRigid);
  EXPECT_TRUE(aligned.T_true_estimate.isApprox(T_other_world.inverse(), 1e-12));
  for (const CameraError& e : aligned.cameras) {
    EXPECT_NEAR(e.position_err_mm, 0, 1e-9) << e.camera;
    EXPECT_NEAR(e.rotation_err_deg, 0, 1e-9) << e.camera;
  }
  // Rigid, not a similarity: a rig 1 % too large keeps its error (the camera centres are 2.0-2.6 m
  // from their mean, so about 20 mm).
  Rig scaled = Truth();
  for (RigCamera& c : scaled.cameras) c.T_world_cam.translation() *= 1.01;
  EXPECT_GT(EvaluateRig(Truth(), scaled, RigAlignment::kRigid).cameras[0].position_err_mm, 10);
}

TEST(EvaluateRig, MismatchesFailClearly) {
  Rig renamed = Truth();
  renamed.cameras[2].camera.name = "camX";
  try {
    EvaluateRig(Truth(), renamed);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "eval-rig: the rigs do not hold the same cameras: not in the true rig: camX; missing from the "
                 "estimate: cam2");
  }
  Rig resized = Truth();
  resized.cameras[0].camera.width = 640;
  EXPECT_THROW(EvaluateRig(Truth(), resized), std::invalid_argument);
  Rig two = Truth();
  two.cameras.pop_back();
  Rig truth_two = two;
  try {
    EvaluateRig(truth_two, two, RigAlignment::kRigid);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "eval-rig: aligning the rigs needs 3 cameras whose centres are not on one line (2 cameras); compare "
                 "them in one world frame without the alignment");
  }
}

class EvalRigCli : public test_util::TempDirTest {};

TEST_F(EvalRigCli, PrintsOneJsonLinePerCameraAndASummary) {
  const std::string truth = (dir_ / "truth.yaml").string(), estimate = (dir_ / "rig.yaml").string();
  WriteRig(Truth(), truth);
  WriteRig(Estimate(), estimate);
  const test_util::CommandResult r = test_util::Hanimcap("eval-rig " + truth + " " + estimate, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  std::vector<std::string> text;
  std::vector<nlohmann::json> json;
  while (std::getline(lines, line)) text.push_back(line), json.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(json.size(), 4u);
  // The keys in DESIGN.md's order.
  EXPECT_EQ(text[3].rfind("{\"summary\":\"eval-rig\",\"cameras\":3,\"aligned\":false,\"max_focal_rel_err\":", 0), 0u)
      << text[3];
  EXPECT_EQ(text[0],
            "{\"camera\":\"cam0\",\"focal_rel_err\":0.0,\"principal_point_err_px\":0.0,\"position_err_mm\":0.0,"
            "\"rotation_err_deg\":0.0}");
  EXPECT_EQ(json[1]["camera"], "cam1");
  EXPECT_DOUBLE_EQ(json[1]["focal_rel_err"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(json[1]["principal_point_err_px"].get<double>(), 5);
  EXPECT_NEAR(json[1]["position_err_mm"].get<double>(), 5, 1e-9);
  EXPECT_NEAR(json[1]["rotation_err_deg"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(json[3]["max_position_err_mm"].get<double>(), 5, 1e-9);
  EXPECT_DOUBLE_EQ(json[3]["max_focal_rel_err"].get<double>(), 0.01);

  const test_util::CommandResult aligned = test_util::Hanimcap("eval-rig " + truth + " " + estimate + " --align", false);
  EXPECT_EQ(aligned.exit_code, 0);
  EXPECT_NE(aligned.output.find("\"aligned\":true"), std::string::npos);
}

TEST_F(EvalRigCli, FailsOnAMissingFileOrUnmatchedCameras) {
  const std::string truth = (dir_ / "truth.yaml").string(), other = (dir_ / "other.yaml").string();
  WriteRig(Truth(), truth);
  test_util::CommandResult r = test_util::Hanimcap("eval-rig " + truth + " " + (dir_ / "none.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("none.yaml"), std::string::npos) << r.output;
  Rig two = Truth();
  two.cameras.pop_back();
  WriteRig(two, other);
  r = test_util::Hanimcap("eval-rig " + truth + " " + other);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("missing from the estimate: cam2"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace calib
