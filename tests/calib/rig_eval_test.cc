// EvaluateRig, ProjectionDifference and `hanimcap eval-rig` on hand-made rigs and cameras whose
// errors are known exactly (each expectation computed here without calib's unprojection or fit).
#include "calib/rig_eval.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace hanimcap::calib {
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
    // Not 0 exactly: the unprojection inverts the lens to 1e-12, the fitted rotation is I to 1e-16.
    EXPECT_NEAR(eval.cameras[i].projection_err_px, 0, 1e-9);
    EXPECT_NEAR(eval.cameras[i].projection_rms_px, 0, 1e-9);
  }
  const CameraError& e = eval.cameras[1];
  EXPECT_EQ(e.camera, "cam1");
  EXPECT_DOUBLE_EQ(e.focal_rel_err, 0.01);
  EXPECT_DOUBLE_EQ(e.principal_point_err_px, 5);
  EXPECT_NEAR(e.position_err_mm, 5, 1e-9);
  EXPECT_NEAR(e.rotation_err_deg, 0.5, 1e-9);
  EXPECT_GT(e.projection_err_px, 1);  // a 1 % focal length error alone is 0.01 * 734 px at the corners
}

// A distortion-free camera whose grid (ProjectionDifference's: 81 x 46 pixels over 1280x720) is
// symmetric about its principal point, so the fitted rotations below are known by symmetry.
Camera Symmetric() {
  Camera c;
  c.name = "cam";
  c.width = 1280;
  c.height = 720;
  c.intrinsics = {800, 800, 639.5, 359.5};
  return c;
}

std::vector<Eigen::Vector2d> Grid() {
  std::vector<Eigen::Vector2d> grid;
  for (int j = 0; j <= 45; ++j) {
    for (int i = 0; i <= 80; ++i) grid.emplace_back(i * 1279.0 / 80, j * 719.0 / 45);
  }
  return grid;
}

TEST(ProjectionDifference, IdenticalCamerasDifferByNothing) {
  Camera fisheye = Symmetric();
  fisheye.model = CameraModel::kFisheyeEquidistant;
  fisheye.intrinsics = {500.3, 499.8, 641.2, 359.4};
  fisheye.distortion = {0.02, -0.01, 0.004, -0.001, 0};
  for (const Camera& c : {Symmetric(), fisheye}) {
    const ProjectionDiff d = ProjectionDifference(c, c);
    EXPECT_EQ(d.num_pixels, 81 * 46);
    EXPECT_NEAR(d.max_px, 0, 1e-9);
    EXPECT_NEAR(d.rms_px, 0, 1e-9);
    EXPECT_TRUE(d.R_estimate_truth.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  }
}

// A principal point 1 px to the right is nearly the camera turned by 1/f about its y axis, but not
// quite: a turn moves the image by f (1 + x^2) per radian at normalised x, a shift by 1 px
// everywhere. The best turn (about y by symmetry, its angle in closed form: it maximises
// sum e . R_y(a) t = A cos a + B sin a + C) leaves the shift's mismatch, computed here directly.
TEST(ProjectionDifference, APrincipalPointShiftIsMostlyARotation) {
  const Camera truth = Symmetric();
  Camera estimate = truth;
  estimate.intrinsics[2] += 1;
  const double f = 800, cx = 639.5, cy = 359.5;
  double A = 0, B = 0;
  for (const Eigen::Vector2d& uv : Grid()) {
    const Eigen::Vector3d t = Eigen::Vector3d((uv.x() - cx) / f, (uv.y() - cy) / f, 1).normalized();
    const Eigen::Vector3d e = Eigen::Vector3d((uv.x() - cx - 1) / f, (uv.y() - cy) / f, 1).normalized();
    A += e.x() * t.x() + e.z() * t.z();
    B += e.x() * t.z() - e.z() * t.x();
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(std::atan2(B, A), Eigen::Vector3d::UnitY()).toRotationMatrix();
  double worst = 0, sum2 = 0;
  for (const Eigen::Vector2d& uv : Grid()) {
    const Eigen::Vector3d p = R * Eigen::Vector3d((uv.x() - cx) / f, (uv.y() - cy) / f, 1);
    const double d = (Eigen::Vector2d(f * p.x() / p.z() + cx + 1, f * p.y() / p.z() + cy) - uv).norm();
    worst = std::max(worst, d);
    sum2 += d * d;
  }
  const double rms = std::sqrt(sum2 / Grid().size());
  const ProjectionDiff d = ProjectionDifference(truth, estimate);
  EXPECT_TRUE(d.R_estimate_truth.isApprox(R, 1e-12));
  EXPECT_NEAR(d.max_px, worst, 1e-9);
  EXPECT_NEAR(d.rms_px, rms, 1e-9);
  // The figures (for the record, and against a wrong expectation of "about 0"): the turn takes
  // out most of the shift at the centre but over-corrects at the corners.
  std::cout << "1 px principal point shift: max " << worst << " px, rms " << rms << " px, turn "
            << std::atan2(B, A) / kDeg << " deg\n";
  EXPECT_LT(rms, 0.5);
}

// k1 = 1e-3 more: the rays of the two cameras differ in length only, symmetrically about the
// principal point, so the fitted rotation is I and the difference at normalised radius r is
// f k1 r^3 (the estimate's radial factor 1 + k1 r^2 on the true ray).
TEST(ProjectionDifference, ARadialDistortionChangeIsNotARotation) {
  const Camera truth = Symmetric();
  Camera estimate = truth;
  estimate.distortion[0] = 1e-3;
  double worst = 0, sum2 = 0;
  for (const Eigen::Vector2d& uv : Grid()) {
    const double r = std::hypot(uv.x() - 639.5, uv.y() - 359.5) / 800;
    worst = std::max(worst, 800 * 1e-3 * r * r * r);
    sum2 += std::pow(800 * 1e-3 * r * r * r, 2);
  }
  const ProjectionDiff d = ProjectionDifference(truth, estimate);
  EXPECT_TRUE(d.R_estimate_truth.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(d.max_px, worst, 1e-9);
  EXPECT_NEAR(d.max_px, 800 * 1e-3 * std::pow(std::hypot(639.5, 359.5) / 800, 3), 1e-9);  // at the corners
  EXPECT_NEAR(d.rms_px, std::sqrt(sum2 / Grid().size()), 1e-9);
}

TEST(ProjectionDifference, FailsOnDifferentImageSizes) {
  Camera small = Symmetric();
  small.width = 640;
  EXPECT_THROW(ProjectionDifference(Symmetric(), small), std::invalid_argument);
}

// The whole rig turned about its world's origin: about X tilts the floor, about Y turns the heading only, and
// R_y(h) R_x(t) (a twist after a swing) is exactly tilt t, heading h.
TEST(EvaluateRig, FloorTiltAndHeading) {
  auto turned = [](const Eigen::Matrix3d& R) {
    Rig rig = Truth();
    for (RigCamera& c : rig.cameras) c.T_world_cam = Eigen::Isometry3d(R) * c.T_world_cam;
    return rig;
  };
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY();
  const RigEvaluation same = EvaluateRig(Truth(), Truth());
  EXPECT_NEAR(same.floor_tilt_deg, 0, 1e-12);
  EXPECT_NEAR(same.heading_err_deg, 0, 1e-12);
  const RigEvaluation about_x = EvaluateRig(Truth(), turned(Eigen::AngleAxisd(0.1 * kDeg, x).toRotationMatrix()));
  EXPECT_NEAR(about_x.floor_tilt_deg, 0.1, 1e-12);
  EXPECT_NEAR(about_x.heading_err_deg, 0, 1e-12);
  const RigEvaluation about_y = EvaluateRig(Truth(), turned(Eigen::AngleAxisd(-0.1 * kDeg, y).toRotationMatrix()));
  EXPECT_NEAR(about_y.floor_tilt_deg, 0, 1e-12);
  EXPECT_NEAR(about_y.heading_err_deg, 0.1, 1e-12);
  const RigEvaluation both = EvaluateRig(
      Truth(), turned((Eigen::AngleAxisd(0.3 * kDeg, y) * Eigen::AngleAxisd(0.05 * kDeg, x)).toRotationMatrix()));
  EXPECT_NEAR(both.floor_tilt_deg, 0.05, 1e-12);
  EXPECT_NEAR(both.heading_err_deg, 0.3, 1e-12);
  // Taken from the rigs as given: the alignment, which undoes the turn, does not hide it.
  const RigEvaluation aligned =
      EvaluateRig(Truth(), turned(Eigen::AngleAxisd(0.1 * kDeg, x).toRotationMatrix()), RigAlignment::kRigid);
  EXPECT_NEAR(aligned.cameras[0].rotation_err_deg, 0, 1e-9);
  EXPECT_NEAR(aligned.floor_tilt_deg, 0.1, 1e-12);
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
  // The keys in docs/ARCHITECTURE.md's order, then the projection's.
  auto keys = [](const std::string& line) {
    const nlohmann::ordered_json parsed = nlohmann::ordered_json::parse(line);
    std::vector<std::string> names;
    for (const auto& [key, value] : parsed.items()) names.push_back(key);
    return names;
  };
  EXPECT_EQ(keys(text[3]),
            (std::vector<std::string>{"summary", "cameras", "aligned", "max_focal_rel_err",
                                      "max_principal_point_err_px", "max_position_err_mm", "max_rotation_err_deg",
                                      "max_projection_err_px", "floor_tilt_deg", "heading_err_deg"}));
  EXPECT_EQ(keys(text[0]),
            (std::vector<std::string>{"camera", "focal_rel_err", "principal_point_err_px", "position_err_mm",
                                      "rotation_err_deg", "projection_err_px", "projection_rms_px"}));
  EXPECT_EQ(text[0].rfind("{\"camera\":\"cam0\",\"focal_rel_err\":0.0,\"principal_point_err_px\":0.0,", 0), 0u)
      << text[0];
  EXPECT_NEAR(json[0]["projection_err_px"].get<double>(), 0, 1e-9);
  const RigEvaluation eval = EvaluateRig(Truth(), Estimate());
  EXPECT_DOUBLE_EQ(json[1]["projection_err_px"].get<double>(), eval.cameras[1].projection_err_px);
  EXPECT_DOUBLE_EQ(json[1]["projection_rms_px"].get<double>(), eval.cameras[1].projection_rms_px);
  EXPECT_DOUBLE_EQ(json[3]["max_projection_err_px"].get<double>(), eval.cameras[1].projection_err_px);
  EXPECT_DOUBLE_EQ(json[3]["floor_tilt_deg"].get<double>(), eval.floor_tilt_deg);
  EXPECT_DOUBLE_EQ(json[3]["heading_err_deg"].get<double>(), eval.heading_err_deg);
  EXPECT_EQ(json[1]["camera"], "cam1");
  EXPECT_DOUBLE_EQ(json[1]["focal_rel_err"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(json[1]["principal_point_err_px"].get<double>(), 5);
  EXPECT_NEAR(json[1]["position_err_mm"].get<double>(), 5, 1e-9);
  EXPECT_NEAR(json[1]["rotation_err_deg"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(json[3]["max_position_err_mm"].get<double>(), 5, 1e-9);
  EXPECT_DOUBLE_EQ(json[3]["max_focal_rel_err"].get<double>(), 0.01);

  const test_util::CommandResult aligned =
      test_util::Hanimcap("eval-rig " + truth + " " + estimate + " --align", false);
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
}  // namespace hanimcap::calib
