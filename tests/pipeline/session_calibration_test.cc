// CalibrateSession called as a library on the bundled board session calib3 (3 x 1280x720 MJPEG, a
// rendered AprilGrid carried through the cameras' views and laid on the floor, with its truth):
// what it tells its observer, the rig it returns, and the errors it throws.
#include "pipeline/session_calibration.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/rig_eval.h"
#include "pipeline/option_error.h"

namespace hanimcap::pipeline {
namespace {

const std::string kCalib3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/calib3";
const std::string kBoard = kCalib3 + "/board.yaml";

// What a pipeline told its observer.
struct Told {
  std::vector<std::string> stages;
  std::vector<std::string> steps_ended;
  int last_done = 0, last_total = 0;
};

Observer Recording(Told* told) {
  Observer o;
  o.progress = [told](const std::string&, int done, int total) { told->last_done = done, told->last_total = total; };
  o.end = [told](const std::string& step) { told->steps_ended.push_back(step); };
  o.stage = [told](const std::string& line) { told->stages.push_back(line); };
  return o;
}

TEST(CalibrateSession, CalibratesTheBundledBoardSessionInTheFloorsWorld) {
  Told told;
  SessionCalibrationOptions options;
  options.observer = Recording(&told);
  const SessionCalibration c = CalibrateSession(kCalib3, kBoard, options);

  EXPECT_EQ(c.camera_names, (std::vector<std::string>{"cam0", "cam1", "cam2"}));
  // cam0's 28th view: four small tags whose sides were too short to fit; three now fit, and one
  // is kept with apriltag's corners.
  EXPECT_EQ(c.detection.views_per_camera, (std::vector<int>{28, 34, 27}));
  EXPECT_EQ(c.detection.stats.frames, 164);
  EXPECT_TRUE(c.warnings.empty());
  EXPECT_TRUE(c.intrinsics_refined);
  ASSERT_EQ(c.intrinsics.size(), 3u);
  for (const auto& in : c.intrinsics) {
    ASSERT_TRUE(in.has_value());
    EXPECT_LT(in->rms_px, 0.1) << in->camera.name;  // the render's corner noise: 0.076-0.094 px measured
  }
  ASSERT_EQ(c.rig.cameras.size(), 3u);
  EXPECT_EQ(c.rig.created_by, "hanimcap 0.1.0 calibrate");
  for (const calib::RigCamera& rc : c.rig.cameras) EXPECT_TRUE(rc.intrinsics_std.has_value()) << rc.camera.name;
  EXPECT_TRUE(c.rig_calibration.converged);
  EXPECT_EQ(c.rig_calibration.num_floor_instants, 1);

  // In the floor's world as the truth is, without an alignment: the floor board's pose sets the
  // world (measured: tilt 0.024 deg, focal 2-8e-5, centres 1.1-1.4 mm off).
  const calib::RigEvaluation e = calib::EvaluateRig(calib::ReadRig(kCalib3 + "/truth/rig.yaml"), c.rig);
  EXPECT_LT(e.floor_tilt_deg, 0.1);
  for (const calib::CameraError& ce : e.cameras) {
    EXPECT_LT(ce.focal_rel_err, 5e-4) << ce.camera;
    EXPECT_LT(ce.position_err_mm, 2) << ce.camera;
  }

  // The stage lines `hanimcap calibrate` prints, in order, and the detection's progress to the end.
  ASSERT_EQ(told.stages.size(), 8u);
  EXPECT_EQ(told.stages[0], "calibrate: board seen in 89 frames (cam0 28, cam1 34, cam2 27) of 164");
  EXPECT_EQ(told.stages[2], "calibrate: intrinsics of 3 cameras (pinhole-radtan)");
  EXPECT_EQ(told.stages[6], "calibrate: floor: 1 frame seqs in the last 1 s");
  EXPECT_EQ(told.stages[7], "calibrate: rig: bundle adjustment with the intrinsics, world = floor");
  EXPECT_EQ(told.steps_ended, (std::vector<std::string>{"detect"}));
  EXPECT_EQ(told.last_done, told.last_total);
  EXPECT_EQ(told.last_total, 164);
}

TEST(CalibrateSession, AWorldThatIsNoCameraOfTheSessionIsAnOptionError) {
  SessionCalibrationOptions options;
  options.world = "cam9";
  try {
    CalibrateSession(kCalib3, kBoard, options);
    FAIL() << "no throw";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "world");
    EXPECT_STREQ(e.what(), "--world cam9: neither floor nor a camera of the session (cam0 cam1 cam2)");
  }
}

TEST(CalibrateSession, OptionsThatDoNotCheckAreRefusedBeforeAnyWork) {
  SessionCalibrationOptions options;
  options.floor_seconds = 0;
  try {
    CalibrateSession(kCalib3 + "/no-such-session", kBoard, options);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SessionCalibrationOptions::floor_seconds = 0: must be positive");
  }
  options.floor_seconds = 1;
  options.world = "";
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(CalibrateSession, ABoardFileThatIsNotThereIsNamed) {
  try {
    CalibrateSession(kCalib3, kCalib3 + "/no-board.yaml", {});
    FAIL() << "no throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no-board.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hanimcap::pipeline
