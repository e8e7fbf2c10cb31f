// The bundled calibration session, tests/recordings/calib3 (scripts/make-recordings.sh), calibrates
// within the calibration targets (focal 0.05 %, principal point 0.3 px, projection 0.1 px, camera
// 1 mm and 0.02 deg, floor 0.1 deg): what the README's pipeline starts from. The same 3 cameras recorded the
// bundled motion session tests/recordings/walk3.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "calib/rig.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test_util::Hanimcap;

const std::string kRecordings = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings";

class BundledCalibration : public test_util::TempDirTest {};

TEST_F(BundledCalibration, CalibratesWithinTheTargets) {
  const std::string session = kRecordings + "/calib3";
  const fs::path rig = dir_ / "rig.yaml", report = dir_ / "report";
  const auto r = Hanimcap("calibrate " + session + " --board " + session + "/board.yaml --out " + rig.string() +
                          " --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("WARNING"), std::string::npos) << r.output;
  // The same cameras as the motion session's.
  const calib::Rig walk = calib::ReadRig(kRecordings + "/walk3/rig.yaml");
  const calib::Rig got = calib::ReadRig(rig.string());
  ASSERT_EQ(got.cameras.size(), walk.cameras.size());
  for (size_t c = 0; c < walk.cameras.size(); ++c) EXPECT_EQ(got.cameras[c].camera.name, walk.cameras[c].camera.name);

  // The floor board lies on the world's origin with the heading calibration assumes, so the rig
  // comes out in the rendered world: the floor's figures need no alignment.
  const auto floor = Hanimcap("eval-rig " + session + "/rig.yaml " + rig.string());
  ASSERT_EQ(floor.exit_code, 0) << floor.output;
  const json f = json::parse(floor.output.substr(floor.output.rfind("{\"summary\"")));
  // The floor within 0.1 deg (measured 0.026 deg).
  EXPECT_LT(f["floor_tilt_deg"].get<double>(), 0.1) << floor.output;
  EXPECT_LT(f["heading_err_deg"].get<double>(), 0.1) << floor.output;

  // The rig's own geometry, after a rigid alignment on the camera centres (measured:
  // docs/BENCHMARKS.md, "The bundled calibration").
  const auto aligned = Hanimcap("eval-rig " + session + "/rig.yaml " + rig.string() + " --align");
  ASSERT_EQ(aligned.exit_code, 0) << aligned.output;
  const json a = json::parse(aligned.output.substr(aligned.output.rfind("{\"summary\"")));
  EXPECT_LE(a["max_focal_rel_err"].get<double>(), 5e-4) << aligned.output;
  EXPECT_LE(a["max_principal_point_err_px"].get<double>(), 0.3) << aligned.output;
  EXPECT_LE(a["max_projection_err_px"].get<double>(), 0.1) << aligned.output;
  EXPECT_LE(a["max_position_err_mm"].get<double>(), 1.0) << aligned.output;
  EXPECT_LE(a["max_rotation_err_deg"].get<double>(), 0.02) << aligned.output;

  // The report with its plots: a coverage map per camera, charts and the top view inline.
  for (const auto& c : got.cameras)
    EXPECT_TRUE(fs::exists(report / (c.camera.name + "_coverage.png"))) << c.camera.name;
  std::ifstream in(report / "index.html");
  std::stringstream html;
  html << in.rdbuf();
  EXPECT_NE(html.str().find("<svg class=\"topview\""), std::string::npos);
  EXPECT_NE(html.str().find("<img src=\"cam2_coverage.png\""), std::string::npos);
  EXPECT_NE(html.str().find("Intrinsics as written (refined in the bundle adjustment)"), std::string::npos);
}

}  // namespace
}  // namespace hanimcap
