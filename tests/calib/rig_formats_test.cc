// Rigs as Kalibr camchains and OpenCV FileStorage files: exact round trips, files as those tools
// write them, format detection, clear messages for bad input, and `hanimcap rig convert`.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/rig.h"
#include "calib/rig_formats.h"
#include "tests/test_util.h"

namespace hanimcap::calib {
namespace {

namespace fs = std::filesystem;

const std::string kRigs = std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/";

std::vector<std::string> ShippedRigs() {
  std::vector<std::string> paths;
  for (const auto& entry : fs::directory_iterator(kRigs)) paths.push_back(entry.path().string());
  return paths;
}

Rig Radtan(Rig rig) {  // Kalibr's radtan has no k3
  for (RigCamera& rc : rig.cameras) rc.camera.distortion[4] = 0;
  return rig;
}

// trio640 as fisheye cameras, with random poses, uncertainties and awkward names: values that a
// round trip through decimal text could easily get wrong.
Rig FisheyeRig() {
  Rig rig = ReadRig(kRigs + "trio640.yaml");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1, 1);
  rig.rms_px = 0.123456789012345;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    RigCamera& rc = rig.cameras[i];
    rc.camera.model = CameraModel::kFisheyeEquidistant;
    rc.camera.distortion = {0.1 * unit(rng), 0.01 * unit(rng), 1e-3 * unit(rng), 1e-4 * unit(rng), 0};
    rc.camera.intrinsics[0] += unit(rng);
    const Eigen::Quaterniond q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    rc.T_world_cam.linear() = q.toRotationMatrix();
    rc.T_world_cam.translation() = Eigen::Vector3d(3 * unit(rng), 3 * unit(rng), 3 * unit(rng));
    rc.intrinsics_std = {std::abs(unit(rng)), std::abs(unit(rng)), 0.1, 1e-20};
    rc.distortion_std = {1e-3, 1e-4, 1e-5, 1e-6, 0};
    rc.rms_px = 0.2 * std::abs(unit(rng));
  }
  rig.cameras[1].camera.name = "cam 1: \"left\" #2";
  return rig;
}

TEST(RigFormats, RoundTripsAreExact) {
  std::vector<Rig> rigs;
  for (const std::string& path : ShippedRigs()) rigs.push_back(Radtan(ReadRig(path)));
  rigs.push_back(FisheyeRig());
  ASSERT_GE(rigs.size(), 5u);
  for (const Rig& rig : rigs) {
    const std::string kalibr = RigToKalibr(rig);
    EXPECT_EQ(ParseKalibrCamchain(kalibr), rig) << kalibr;
    EXPECT_EQ(RigToKalibr(ParseKalibrCamchain(kalibr)), kalibr);
    const std::string opencv = RigToOpenCv(rig);
    EXPECT_EQ(ParseOpenCvRig(opencv), rig) << opencv;
    EXPECT_EQ(RigToOpenCv(ParseOpenCvRig(opencv)), opencv);
    // Detected by content.
    for (const RigFormat format : {RigFormat::kHanimcap, RigFormat::kKalibr, RigFormat::kOpenCv}) {
      RigFormat detected;
      EXPECT_EQ(ParseRigText(ExportRig(rig, format), "x", &detected), rig) << RigFormatName(format);
      EXPECT_EQ(detected, format);
    }
  }
  // The OpenCV file keeps k3 (its radtan has it).
  const Rig desk = ReadRig(kRigs + "desk2.yaml");
  Rig with_k3 = desk;
  with_k3.cameras[0].camera.distortion[4] = 0.0123;
  EXPECT_EQ(ParseOpenCvRig(RigToOpenCv(with_k3)), with_k3);
}

TEST(RigFormats, KalibrExtrinsicsChainFromTheWorldPoses) {
  const Rig rig = ReadRig(kRigs + "studio4.yaml");
  const Rig read = ParseKalibrCamchain(RigToKalibr(rig));
  // Without the hanimcap maps (as Kalibr would rewrite the file), the chain alone gives the same
  // rig seen from cam0.
  std::string plain;
  std::istringstream lines(RigToKalibr(rig));
  bool in_extras = false;
  for (std::string line; std::getline(lines, line);) {
    if (line == "  hanimcap:")
      in_extras = true;
    else if (line.rfind("    ", 0) != 0)
      in_extras = false;
    if (!in_extras) plain += line + "\n";
  }
  const Rig chained = ParseKalibrCamchain(plain, "camchain.yaml");
  ASSERT_EQ(chained.cameras.size(), 4u);
  EXPECT_NE(chained.description.find("World = cam0's frame"), std::string::npos);
  const Eigen::Isometry3d T_cam0_world = rig.cameras[0].T_world_cam.inverse();
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(chained.cameras[i].camera.name, "cam" + std::to_string(i));
    EXPECT_EQ(chained.cameras[i].camera.intrinsics, rig.cameras[i].camera.intrinsics);
    // Four products of rounded matrices: 1e-15 measured, 1e-13 allowed.
    const Eigen::Isometry3d expected = T_cam0_world * rig.cameras[i].T_world_cam;
    EXPECT_LT((chained.cameras[i].T_world_cam.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-13) << i;
  }
  EXPECT_TRUE(chained.cameras[0].T_world_cam.matrix().isIdentity(0));
}

// As Kalibr writes a camchain (PyYAML, numpy floats, block rows), with its extra keys.
constexpr const char* kKalibrCamchain = R"(cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.2813830840921212, 0.07320233617936716, 0.0002648069637478936, 1.7640009658634406e-05]
  distortion_model: radtan
  intrinsics: [458.6548807207614, 457.2966964634893, 367.2158039615726, 248.37534060980727]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.9999972564778362, 0.002312067192424565, 0.0003760081024156, -0.11007380812031]
  - [-0.00231670390271, 0.999898048507103, 0.014089835846691, 0.000399121547014]
  - [-0.000343393120525, -0.014090668452683, 0.999900662637729, -0.000853702503357]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  distortion_model: equidistant
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
)";

TEST(RigFormats, ReadsKalibrsCamchain) {
  RigFormat format;
  const Rig rig = ParseRigText(kKalibrCamchain, "camchain.yaml", &format);
  EXPECT_EQ(format, RigFormat::kKalibr);
  ASSERT_EQ(rig.cameras.size(), 2u);
  const Camera& c0 = rig.cameras[0].camera;
  EXPECT_EQ(c0.name, "cam0");
  EXPECT_EQ(c0.model, CameraModel::kPinholeRadtan);
  EXPECT_EQ(c0.width, 752);
  EXPECT_EQ(c0.height, 480);
  EXPECT_EQ(c0.intrinsics[0], 458.6548807207614);
  EXPECT_EQ(c0.intrinsics[3], 248.37534060980727);
  EXPECT_EQ(c0.distortion, (std::array<double, 5>{-0.2813830840921212, 0.07320233617936716, 0.0002648069637478936,
                                                  1.7640009658634406e-05, 0}));
  const Camera& c1 = rig.cameras[1].camera;
  EXPECT_EQ(c1.model, CameraModel::kFisheyeEquidistant);
  EXPECT_EQ(c1.distortion[3], -3.55590700e-05);
  EXPECT_TRUE(rig.cameras[0].T_world_cam.matrix().isIdentity(0));
  // cam1's pose in cam0's frame: the inverse of T_c1_c0, so cam1 sits 0.11 m along cam0's +x.
  const Eigen::Vector3d t = rig.cameras[1].T_world_cam.translation();
  EXPECT_NEAR(t.x(), 0.11007, 1e-4);
  EXPECT_NEAR(t.norm(), 0.11008, 1e-4);
  // Back to T_c1_c0. Kalibr's rotation is orthonormal to ~1e-10 only (|R^T R - I|), so inverting
  // twice (transposes) returns the translation to 1e-10 (1.7e-10 measured), not to the bit.
  const Eigen::Matrix4d back = rig.cameras[1].T_world_cam.inverse().matrix();
  EXPECT_NEAR(back(0, 3), -0.11007380812031, 1e-9);
  EXPECT_EQ(back(1, 0), -0.00231670390271);
  EXPECT_NE(rig.description.find("camchain.yaml"), std::string::npos);
  // Written by hanimcap, it reads back as itself.
  EXPECT_EQ(ParseKalibrCamchain(RigToKalibr(rig)), rig);
}

TEST(RigFormats, KalibrCannotHoldK3) {
  Rig rig = ReadRig(kRigs + "desk2.yaml");
  rig.cameras[1].camera.distortion[4] = 0.02;
  try {
    RigToKalibr(rig);
    ADD_FAILURE() << "k3 exported to Kalibr";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'cam1' has k3 = 0.02"), std::string::npos) << e.what();
  }
}

void ExpectError(const std::string& text, const std::string& field, int line, const std::string& message) {
  try {
    ParseRigText(text, "in.yaml");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const util::FormatError& e) {
    EXPECT_EQ(e.source(), "in.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

std::string Edited(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(RigFormats, BadKalibrFilesSayWhereAndWhat) {
  const std::string k = kKalibrCamchain;
  ExpectError(k + "imu0:\n  rostopic: /imu\n", "imu0", 22, "Kalibr counts every top-level key as a camera");
  ExpectError(Edited(k, "cam1:", "cam2:"), "cam2", 9, "expected cam0 to cam1 without gaps");
  ExpectError(Edited(k, "camera_model: pinhole\n  distortion_coeffs: [-0.2836",
                     "camera_model: omni\n  distortion_coeffs: [-0.2836"),
              "cam1.camera_model", 16, "'omni' cannot be converted");
  ExpectError(Edited(k, "distortion_model: radtan", "distortion_model: fov"), "cam0.distortion_model", 5,
              "expected radtan, equidistant or none");
  ExpectError(Edited(k, "[-0.28368365, 0.07451284, ", "[0.07451284, "), "cam1.distortion_coeffs", 17,
              "expected a list of 4 numbers [k1, k2, k3, k4]");
  ExpectError(Edited(k, "resolution: [752, 480]", "resolution: [752.5, 480]"), "cam0.resolution[0]", 7,
              "expected an integer");
  ExpectError(Edited(k, "  - [0.0, 0.0, 0.0, 1.0]\n", "  - [0.0, 0.0, 0.1, 1.0]\n"), "cam1.T_cn_cnm1[3]", 14,
              "last row");
  ExpectError(Edited(k, "[0.9999972564778362,", "[0.99,"), "cam1.T_cn_cnm1", 11, "not orthonormal");
  ExpectError(Edited(k, "cam1:\n  T_cn_cnm1:", "cam1:\n  T_cn_cnm2:"), "cam1.T_cn_cnm2", 10, "unknown key");
  ExpectError(Edited(k, "  cam_overlaps: [1]\n", "  T_cn_cnm1: [1]\n"), "cam0.T_cn_cnm1", 2,
              "cam0 has no previous camera");

  // hanimcap's maps: present on all cameras or none, and agreeing with the chain.
  const std::string written = RigToKalibr(ReadRig(kRigs + "desk2.yaml"));
  ExpectError(Edited(written, "  hanimcap:\n    name: \"cam1\"", "  x_hanimcap:\n    name: \"cam1\""),
              "cam1.x_hanimcap", 30, "unknown key");
  const std::string moved = Edited(written, "    - [0, -0.9968602748246672, -0.07918075824648957, 1.2]\n    - [-0.119",
                                   "    - [0, -0.9968602748246672, -0.07918075824648957, 1.25]\n    - [-0.119");
  ExpectError(moved, "cam1.T_cn_cnm1", 21,
              "disagrees with the hanimcap maps' T_world_cam of cam0 and cam1 by up to 0.0498");
}

TEST(RigFormats, ReadsOpenCvCalibrationFiles) {
  // As OpenCV's calibration sample writes one camera (many keys hanimcap does not need).
  const std::string sample = R"(%YAML:1.0
---
calibration_time: "Mon 01 Jan 2024 10:00:00 CET"
nr_of_frames: 25
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 25.
fix_aspect_ratio: 1.
flags: 2
fisheye_model: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.5746697944293521e+02, 0., 3.1950000000000000e+02, 0.,
       6.5746697944293521e+02, 2.3950000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -4.1802327176423804e-01, 5.0715244063187526e-01, 0., 0.,
       -5.7843597214487474e-01 ]
avg_reprojection_error: 3.9259109564815405e-01
)";
  RigFormat format;
  const Rig rig = ParseRigText(sample, "out_camera_data.yml", &format);
  EXPECT_EQ(format, RigFormat::kOpenCv);
  ASSERT_EQ(rig.cameras.size(), 1u);
  const RigCamera& rc = rig.cameras[0];
  EXPECT_EQ(rc.camera.name, "cam0");
  EXPECT_EQ(rc.camera.width, 640);
  EXPECT_EQ(rc.camera.intrinsics,
            (std::array<double, 4>{6.5746697944293521e+02, 6.5746697944293521e+02, 319.5, 239.5}));
  EXPECT_EQ(rc.camera.distortion[4], -5.7843597214487474e-01);
  EXPECT_EQ(rc.rms_px, 3.9259109564815405e-01);
  EXPECT_TRUE(rc.T_world_cam.matrix().isIdentity(0));
  EXPECT_NE(rig.description.find("One camera"), std::string::npos);

  const Rig fisheye = ParseOpenCvRig(Edited(Edited(sample, "fisheye_model: 0", "fisheye_model: 1"),
                                            "rows: 5\n   cols: 1\n   dt: d\n   data: [ -4.1802327176423804e-01, ",
                                            "rows: 4\n   cols: 1\n   dt: d\n   data: [ "));
  EXPECT_EQ(fisheye.cameras[0].camera.model, CameraModel::kFisheyeEquidistant);
  EXPECT_EQ(fisheye.cameras[0].camera.distortion,
            (std::array<double, 5>{5.0715244063187526e-01, 0, 0, -5.7843597214487474e-01, 0}));

  ExpectError(Edited(sample, "fisheye_model: 0", "fisheye_model: 1"), "distortion_coefficients", 0,
              "expected the fisheye model's 4 coefficients");
  ExpectError(Edited(sample, "rows: 5\n   cols: 1\n   dt: d\n   data: [ -4.18",
                     "rows: 8\n   cols: 1\n   dt: d\n   data: [ 0.1, 0.2, 0.3, -4.18"),
              "distortion_coefficients[7]", 0, "k1 k2 p1 p2 k3 only");
  ExpectError(Edited(sample, "6.5746697944293521e+02, 0., 3.195", "6.5746697944293521e+02, 0.5, 3.195"),
              "camera_matrix", 0, "no skew");
  ExpectError(Edited(sample, "image_width: 640\n", ""), "image_width", 0, "missing");
  ExpectError(Edited(sample, "rows: 3\n   cols: 3", "rows: 3\n   cols: 2"), "camera_matrix", 0,
              "expected an opencv-matrix");
}

TEST(RigFormats, BadOpenCvRigsSayWhat) {
  const std::string written = RigToOpenCv(ReadRig(kRigs + "mono1.yaml"));
  ExpectError(Edited(written, "image_height: 720", "image_height: 720\n      lens: wide"), "cameras[0].lens", 0,
              "unknown key");
  ExpectError(Edited(written, "name: cam0", "name: \"\""), "cameras[0].name", 0, "non-empty");
  ExpectError(Edited(written, "model: pinhole-radtan", "model: orthographic"), "cameras[0].model", 0, "unknown model");
  // A rotation edited by another tool: the exact pose no longer matches.
  ExpectError(Edited(written, "data: [ 0., 9.9778515785660882e-01, 3.0731782861983556e+00 ]",
                     "data: [ 0., 9.9778515785660882e-01, 3.07 ]"),
              "cameras[0].hanimcap_T_world_cam", 0, "disagrees with R and T");
  ExpectError(
      Edited(written, "R: !!opencv-matrix\n         rows: 3\n         cols: 3\n         dt: d\n         data: [ 1.,",
             "R: !!opencv-matrix\n         rows: 3\n         cols: 3\n         dt: d\n         data: [ 1.1,"),
      "cameras[0].R", 0, "not orthonormal");
  ExpectError("%YAML:1.0\n---\nfoo: [1, 2\n", "", 0, "malformed OpenCV YAML");
  ExpectError("%YAML:1.0\n---\nfoo: 1\n", "", 0, "expected hanimcap's `cameras` list");
  ExpectError("cameras: []\n", "", 1, "not a rig file");
  ExpectError("format: hanimcap-board\nversion: 1\n", "format", 1, "expected 'hanimcap-rig'");
}

class RigConvert : public test_util::TempDirTest {};

TEST_F(RigConvert, ThroughKalibrAndOpenCvBackToTheSameRig) {
  const std::string original = kRigs + "studio4.yaml";
  const std::string kalibr = (dir_ / "camchain.yaml").string(), opencv = (dir_ / "rig_cv.yml").string(),
                    back = (dir_ / "rig.yaml").string();
  auto r = test_util::Hanimcap("rig convert " + original + " --out " + kalibr + " --format kalibr");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(hanimcap, 4 cameras) -> " + kalibr + " (kalibr)"), std::string::npos) << r.output;
  r = test_util::Hanimcap("rig convert " + kalibr + " --out " + opencv + " --format opencv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(kalibr, 4 cameras)"), std::string::npos) << r.output;
  r = test_util::Hanimcap("rig convert " + opencv + " --out " + back);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(opencv, 4 cameras)"), std::string::npos) << r.output;
  EXPECT_EQ(ReadRig(back), ReadRig(original));

  Rig k3 = ReadRig(original);
  k3.cameras[2].camera.distortion[4] = 0.001;
  WriteRig(k3, (dir_ / "k3.yaml").string());
  r = test_util::Hanimcap("rig convert " + (dir_ / "k3.yaml").string() + " --out " + (dir_ / "k.yaml").string() +
                          " --format kalibr");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("camera 'cam2' has k3 = 0.001"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "k.yaml"));

  EXPECT_EQ(test_util::Hanimcap("rig convert " + original + " --out x.yaml --format colmap").exit_code, 2);
  EXPECT_EQ(test_util::Hanimcap("rig convert " + original + " --out x.json").exit_code, 2);
  EXPECT_EQ(test_util::Hanimcap("rig").exit_code, 2);
  r = test_util::Hanimcap("rig convert " + (dir_ / "missing.yaml").string() + " --out " + back);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing.yaml:0: cannot open"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hanimcap::calib
