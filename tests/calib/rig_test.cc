// rig.yaml: exact round trips, and one clear message (file, field, line, what is expected) for
// each kind of bad input.
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/rig.h"

namespace hanimcap::calib {
namespace {

// Random values, not round ones: a round trip of 0.5 proves little.
Rig RandomRig(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_int_distribution<int> num_cameras(1, 6);
  std::bernoulli_distribution coin(0.5);
  Rig rig;
  if (coin(rng)) rig.created_by = "hanimcap calibrate 0.1.0 (seed " + std::to_string(seed) + ")";
  if (coin(rng)) rig.description = "random rig: \"quoted\", colon: here, # not a comment, tab\t, ü";
  if (coin(rng)) rig.rms_px = 0.3 * std::abs(unit(rng));
  const int n = num_cameras(rng);
  for (int i = 0; i < n; ++i) {
    RigCamera rc;
    Camera& c = rc.camera;
    c.name = i == 1 ? "cam 1: \"front\" #left" : "cam" + std::to_string(i);
    c.model = coin(rng) ? CameraModel::kPinholeRadtan : CameraModel::kFisheyeEquidistant;
    c.width = 320 + static_cast<int>(1600 * std::abs(unit(rng)));
    c.height = 240 + static_cast<int>(900 * std::abs(unit(rng)));
    c.intrinsics = {900 + 300 * unit(rng), 900 + 300 * unit(rng), c.width / 2.0 + 20 * unit(rng),
                    c.height / 2.0 + 20 * unit(rng)};
    for (int k = 0; k < c.num_distortion(); ++k) c.distortion[k] = 0.3 * unit(rng) * std::pow(10.0, -k);
    const Eigen::Quaterniond q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    rc.T_world_cam = Eigen::Isometry3d::Identity();
    rc.T_world_cam.linear() = q.toRotationMatrix();
    rc.T_world_cam.translation() = Eigen::Vector3d(3 * unit(rng), 3 * unit(rng), 3 * unit(rng));
    if (coin(rng)) {
      rc.intrinsics_std = {std::abs(unit(rng)), std::abs(unit(rng)), 1e-3 * std::abs(unit(rng)), 0};
      rc.distortion_std.emplace();
      rc.distortion_std->fill(0);
      for (int k = 0; k < c.num_distortion(); ++k) (*rc.distortion_std)[k] = 1e-4 * std::abs(unit(rng));
    }
    if (coin(rng)) rc.rms_px = 0.2 * std::abs(unit(rng));
    rig.cameras.push_back(rc);
  }
  return rig;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("hanimcap_rig_test_" + std::to_string(getpid()) + "_" + name))
      .string();
}

TEST(Rig, TextRoundTripIsExact) {
  int fisheye = 0, radtan = 0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const Rig rig = RandomRig(seed);
    for (const RigCamera& rc : rig.cameras) (rc.camera.model == CameraModel::kPinholeRadtan ? radtan : fisheye)++;
    const std::string text = RigToYaml(rig);
    const Rig back = ParseRig(text, "round-trip.yaml");
    ASSERT_TRUE(back == rig) << text;
    EXPECT_EQ(RigToYaml(back), text);
  }
  EXPECT_GT(fisheye, 50);
  EXPECT_GT(radtan, 50);
}

TEST(Rig, NumbersOfEveryMagnitudeRoundTrip) {
  const std::vector<double> values = {0.0004,
                                      -0.0,
                                      1e-5,
                                      9.999999999999999e-6,
                                      1e-20,
                                      -5e-324,
                                      1e300,
                                      1e15,
                                      999999999999999.9,
                                      0.1 + 0.2,
                                      1.0 / 3,
                                      -2.5e-7,
                                      123456789.123456789,
                                      4.9406564584124654e-300};
  Rig rig = RandomRig(3);
  rig.cameras.resize(1);
  RigCamera& rc = rig.cameras[0];
  rc.camera.model = CameraModel::kPinholeRadtan;
  for (size_t i = 0; i < values.size(); ++i) {
    rc.camera.distortion[i % 5] = values[i];
    rc.T_world_cam.translation()[i % 3] = values[i];
    const std::string text = RigToYaml(rig);
    const Rig back = ParseRig(text);
    ASSERT_TRUE(back == rig) << values[i] << "\n" << text;
    EXPECT_EQ(std::signbit(back.cameras[0].camera.distortion[i % 5]), std::signbit(values[i]));
  }
  rc.camera.distortion = {0.0004, 1e-20, 900, 0, 0};
  const std::string text = RigToYaml(rig);
  EXPECT_NE(text.find("distortion: [0.0004, 1.0e-20, 900, 0, 0]"), std::string::npos) << text;
}

TEST(Rig, FileRoundTripIsExact) {
  const std::string path = TempPath("round_trip.yaml");
  for (unsigned seed = 1000; seed < 1010; ++seed) {
    const Rig rig = RandomRig(seed);
    WriteRig(rig, path);
    EXPECT_TRUE(ReadRig(path) == rig);
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  }
  std::filesystem::remove(path);
}

TEST(Rig, FindsCamerasByName) {
  Rig rig = RandomRig(7);
  rig.cameras.resize(3);
  rig.cameras[0].camera.name = "left";
  rig.cameras[1].camera.name = "right";
  rig.cameras[2].camera.name = "top";
  EXPECT_EQ(rig.Find("left"), 0);
  EXPECT_EQ(rig.Find("top"), 2);
  EXPECT_EQ(rig.Find("Top"), -1);
  EXPECT_EQ(rig.Find(""), -1);
}

TEST(Rig, LookAtFramesTheCamera) {
  const Eigen::Vector3d eye(1.5, 2, 1.5), target(0, 1, 0);
  const Eigen::Isometry3d T = LookAt(eye, target);
  const Eigen::Matrix3d R = T.linear();
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-15);
  EXPECT_NEAR(R.determinant(), 1, 1e-15);
  EXPECT_NEAR((T * Eigen::Vector3d(0, 0, (target - eye).norm()) - target).norm(), 0, 1e-15);  // z looks at it
  EXPECT_LT(R.col(1).dot(Eigen::Vector3d::UnitY()), 0);                                       // y is down
  EXPECT_NEAR(R.col(0).y(), 0, 1e-15);                                                        // no roll
  // Camera in front of the subject (+Z) looking back: the subject's left (+X) is on the image right.
  EXPECT_GT(LookAt({0, 1.2, 3}, {0, 1, 0}).linear().col(0).x(), 0.99);
  EXPECT_THROW(LookAt(eye, eye), std::invalid_argument);
  EXPECT_THROW(LookAt({0, 3, 0}, {0, 1, 0}), std::invalid_argument);
}

TEST(Rig, ProjectsWorldPoints) {
  RigCamera rc;
  rc.camera.width = 1280;
  rc.camera.height = 720;
  rc.camera.intrinsics = {900, 900, 640, 360};
  rc.T_world_cam = LookAt({0, 1.2, 3}, {0, 1.2, 0});
  Eigen::Vector2d uv;
  ASSERT_TRUE(ProjectWorldPoint(rc, {0.3, 1.2, 0}, &uv));  // 0.3 m to the subject's left, 3 m away
  EXPECT_NEAR(uv.x(), 640 + 900 * 0.1, 1e-9);
  EXPECT_NEAR(uv.y(), 360, 1e-9);
  EXPECT_FALSE(ProjectWorldPoint(rc, {0, 1.2, 4}, &uv));  // behind the camera
  EXPECT_NEAR((WorldToCamera(rc, {0, 1.2, 0}) - Eigen::Vector3d(0, 0, 3)).norm(), 0, 1e-15);
}

// Line numbers matter to the error tests below.
const char* const kValidRig =
    "format: hanimcap-rig\n"                  // 1
    "version: 1\n"                            // 2
    "cameras:\n"                              // 3
    "  - name: cam0\n"                        // 4
    "    model: pinhole-radtan\n"             // 5
    "    image_size: [1280, 720]\n"           // 6
    "    intrinsics: [900, 900, 640, 360]\n"  // 7
    "    distortion: [0, 0, 0, 0, 0]\n"       // 8
    "    T_world_cam:\n"                      // 9
    "      - [1, 0, 0, 0]\n"                  // 10
    "      - [0, 1, 0, 0]\n"                  // 11
    "      - [0, 0, 1, 0]\n"                  // 12
    "      - [0, 0, 0, 1]\n"                  // 13
    "  - name: cam1\n"                        // 14
    "    model: fisheye-equidistant\n"        // 15
    "    image_size: [640, 480]\n"            // 16
    "    intrinsics: [300, 300, 320, 240]\n"  // 17
    "    distortion: [0.01, 0, 0, 0]\n"       // 18
    "    T_world_cam:\n"                      // 19
    "      - [1, 0, 0, 1]\n"                  // 20
    "      - [0, 1, 0, 0]\n"                  // 21
    "      - [0, 0, 1, 0]\n"                  // 22
    "      - [0, 0, 0, 1]\n";                 // 23

// kValidRig with the first occurrence of `from` replaced.
std::string Edited(const std::string& from, const std::string& to, size_t occurrence = 0) {
  std::string text = kValidRig;
  size_t at = text.find(from);
  for (size_t i = 0; i < occurrence && at != std::string::npos; ++i) at = text.find(from, at + 1);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The error names the source, the line and the field, and says what was expected.
void ExpectError(const std::string& text, const std::string& field, int line, const std::string& expected) {
  try {
    ParseRig(text, "studio.yaml");
    ADD_FAILURE() << "no error for field " << field << " in\n" << text;
  } catch (const RigFormatError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.source(), "studio.yaml");
    EXPECT_EQ(e.field(), field) << message;
    EXPECT_EQ(e.line(), line) << message;
    EXPECT_NE(message.find("studio.yaml:" + std::to_string(line) + ": "), std::string::npos) << message;
    if (!field.empty()) {
      EXPECT_NE(message.find(": " + field + ": "), std::string::npos) << message;
    }
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    if (std::getenv("HANIMCAP_PRINT_ERRORS")) std::printf("%s\n", message.c_str());
  }
}

TEST(RigErrors, TheValidRigReads) {
  const Rig rig = ParseRig(kValidRig, "studio.yaml");
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[1].camera.model, CameraModel::kFisheyeEquidistant);
  EXPECT_EQ(rig.cameras[1].camera.distortion[0], 0.01);
  EXPECT_EQ(rig.cameras[1].T_world_cam.translation(), Eigen::Vector3d(1, 0, 0));
  EXPECT_FALSE(rig.cameras[0].intrinsics_std.has_value());
}

TEST(RigErrors, MissingFile) {
  try {
    ReadRig("/nonexistent/dir/rig.yaml");
    ADD_FAILURE();
  } catch (const RigFormatError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/rig.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

TEST(RigErrors, DirectoryInsteadOfAFile) {
  try {
    ReadRig(std::filesystem::temp_directory_path().string());
    ADD_FAILURE();
  } catch (const RigFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(RigErrors, MalformedYaml) {
  ExpectError(Edited("intrinsics: [900, 900, 640, 360]", "intrinsics: [900, 900, 640, 360"), "", 8, "malformed YAML");
  ExpectError(Edited("    model: pinhole-radtan", "   model: pinhole-radtan"), "", 5, "malformed YAML");
}

TEST(RigErrors, MalformedYamlInAFileNamesTheFile) {
  const std::string path = TempPath("malformed.yaml");
  std::ofstream(path) << Edited("    model: pinhole-radtan", "   model: pinhole-radtan");
  try {
    ReadRig(path);
    ADD_FAILURE();
  } catch (const RigFormatError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_EQ(std::string(e.what()).rfind(path + ":5: malformed YAML", 0), 0u) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(RigErrors, MissingField) {
  ExpectError(Edited("    intrinsics: [900, 900, 640, 360]\n", ""), "cameras[0].intrinsics", 4,
              "missing; expected [fx, fy, cx, cy]");
  ExpectError(Edited("    model: fisheye-equidistant\n", ""), "cameras[1].model", 14,
              "missing; expected pinhole-radtan");
  ExpectError(Edited("version: 1\n", ""), "version", 1, "missing");
  ExpectError("version: 1\ncameras: []\n", "format", 1, "missing; expected hanimcap-rig");
  ExpectError("format: hanimcap-rig\nversion: 1\n", "cameras", 1, "missing; expected a list of cameras");
}

TEST(RigErrors, WrongType) {
  ExpectError(Edited("[900, 900, 640, 360]", "[900, abc, 640, 360]"), "cameras[0].intrinsics[1]", 7,
              "expected a finite number, got 'abc'");
  ExpectError(Edited("[900, 900, 640, 360]", "900"), "cameras[0].intrinsics", 7,
              "expected a list of 4 numbers [fx, fy, cx, cy], got '900'");
  ExpectError(Edited("[640, 480]", "[640.5, 480]"), "cameras[1].image_size[0]", 16, "expected an integer");
  ExpectError(Edited("name: cam1", "name: [a, b]"), "cameras[1].name", 14, "expected a string, got a list of 2");
  ExpectError(Edited("[0.01, 0, 0, 0]", "[.nan, 0, 0, 0]"), "cameras[1].distortion[0]", 18,
              "expected a finite number, got '.nan'");
  ExpectError(Edited("      - [0, 1, 0, 0]\n", "      - {a: 1}\n"), "cameras[0].T_world_cam[1]", 11,
              "expected a row of 4 numbers, got a map");
  ExpectError(Edited("  - name: cam1", "  - cam1\n  - name: cam1"), "cameras[1]", 14, "expected a camera");
  ExpectError("- 1\n- 2\n", "", 1, "expected a map starting with 'format: hanimcap-rig', got a list of 2");
  ExpectError("", "", 0, "the file is empty; expected a map starting with 'format: hanimcap-rig'");
}

TEST(RigErrors, WrongListLength) {
  ExpectError(Edited("[0.01, 0, 0, 0]", "[0.01, 0, 0, 0, 0]"), "cameras[1].distortion", 18,
              "expected a list of 4 numbers [k1, k2, k3, k4], got a list of 5");
  ExpectError(Edited("[0, 0, 0, 0, 0]", "[0, 0, 0, 0]"), "cameras[0].distortion", 8,
              "expected a list of 5 numbers [k1, k2, p1, p2, k3], got a list of 4");
  ExpectError(Edited("[1280, 720]", "[1280, 720, 3]"), "cameras[0].image_size", 6, "expected a list of 2 integers");
  ExpectError(Edited("      - [0, 0, 0, 1]\n", "", 1), "cameras[1].T_world_cam", 20, "expected a 4x4 matrix");
  ExpectError(Edited("[0, 0, 1, 0]", "[0, 0, 1]", 1), "cameras[1].T_world_cam[2]", 22, "expected a row of 4 numbers");
  ExpectError("format: hanimcap-rig\nversion: 1\ncameras: []\n", "cameras", 3, "expected a list of at least one");
}

TEST(RigErrors, BadValues) {
  ExpectError(Edited("[900, 900, 640, 360]", "[-900, 900, 640, 360]"), "cameras[0].intrinsics[0]", 7,
              "expected a positive number");
  ExpectError(Edited("[640, 480]", "[0, 480]"), "cameras[1].image_size", 16, "expected a positive width and height");
  ExpectError(Edited("      - [0, 0, 0, 1]\n", "      - [0, 0, 0.1, 1]\n"), "cameras[0].T_world_cam[3]", 13,
              "expected the last row [0, 0, 0, 1]");
  ExpectError(Edited("format: hanimcap-rig", "format: kalibr"), "format", 1, "expected 'hanimcap-rig', got 'kalibr'");
  ExpectError(Edited("version: 1", "version: 2"), "version", 2, "2 is not supported; expected 1");
  ExpectError(Edited("  - name: cam1\n", "  - name: cam1\n    rms_px: -1\n"), "cameras[1].rms_px", 15,
              "expected a number >= 0");
}

TEST(RigErrors, RotationNotOrthonormal) {
  ExpectError(Edited("[1, 0, 0, 1]", "[1, 0.01, 0, 1]"), "cameras[1].T_world_cam", 20,
              "the rotation part is not orthonormal (max |R^T R - I| = 0.01); expected at most 1e-06");
  // 1e-7 is within the tolerance, for rigs written by other tools with fewer digits.
  EXPECT_NO_THROW(ParseRig(Edited("[1, 0, 0, 1]", "[1, 1e-7, 0, 1]"), "studio.yaml"));
  ExpectError(Edited("[1, 0, 0, 1]", "[-1, 0, 0, 1]"), "cameras[1].T_world_cam", 20, "reflection");
}

TEST(RigErrors, DuplicateCameraNames) {
  ExpectError(Edited("name: cam1", "name: cam0"), "cameras[1].name", 14,
              "duplicate camera name 'cam0' (also cameras[0], line 4)");
}

TEST(RigErrors, UnknownModel) {
  ExpectError(Edited("model: fisheye-equidistant", "model: pinhole-equi"), "cameras[1].model", 15,
              "unknown model 'pinhole-equi'; expected pinhole-radtan or fisheye-equidistant");
}

TEST(RigErrors, UnknownOrRepeatedKeys) {
  ExpectError(Edited("    distortion: [0.01, 0, 0, 0]\n", "    distortion: [0.01, 0, 0, 0]\n    distorsion: [0]\n"),
              "cameras[1].distorsion", 19, "unknown key 'distorsion'; expected one of name, model");
  ExpectError(Edited("version: 1\n", "version: 1\nrms: 0.1\n"), "rms", 3, "unknown key 'rms'");
  ExpectError(Edited("    model: pinhole-radtan\n", "    model: pinhole-radtan\n    model: pinhole-radtan\n"),
              "cameras[0].model", 6, "repeated key (first on line 5)");
}

TEST(RigErrors, OptionalFieldsAreChecked) {
  ExpectError(Edited("  - name: cam1\n", "  - name: cam1\n    distortion_std: [1, 2, 3, 4, 5]\n"),
              "cameras[1].distortion_std", 15, "expected a list of 4 numbers");
  ExpectError(Edited("  - name: cam1\n", "  - name: cam1\n    intrinsics_std: [1, 2, -3, 4]\n"),
              "cameras[1].intrinsics_std[2]", 15, "expected a number >= 0");
}

TEST(RigErrors, WritingARigThatWouldNotReadBackFails) {
  Rig rig = ParseRig(kValidRig);
  rig.cameras[1].camera.intrinsics[2] = NAN;
  try {
    RigToYaml(rig);
    ADD_FAILURE();
  } catch (const RigFormatError& e) {
    EXPECT_EQ(e.field(), "cameras[1].intrinsics[2]") << e.what();
  }
  rig = ParseRig(kValidRig);
  rig.cameras[1].camera.name = "cam0";
  EXPECT_THROW(RigToYaml(rig), RigFormatError);
  rig.cameras[1].camera.name = "cam1";
  EXPECT_THROW(WriteRig(rig, "/dev/null/rig.yaml"), std::runtime_error);  // a parent that is not a folder
}

}  // namespace
}  // namespace hanimcap::calib
