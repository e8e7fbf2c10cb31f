// SolveSession called as a library on the bundled motion session walk3 (3 x 1280x720 MJPEG, 2 s of
// a rendered walk, with its truth): the motion it solves, the subject it calibrates, what it tells
// its observer, and the errors it throws.
#include "pipeline/session_solve.h"

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hanim/body.h"
#include "hanim/motion_json.h"
#include "solve/metrics.h"

namespace hanimcap::pipeline {
namespace {

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

double Mpjpe(const hanim::Subject& subject, const hanim::Motion& motion) {
  std::ifstream in(kWalk3 + "/truth/motion.json");
  const hanim::Motion truth = hanim::ReadMotionJson(in, "truth/motion.json");
  const hanim::Body body = hanim::MakeBody(subject);
  return solve::EvaluateMotion(body, truth, body, motion).mpjpe_mm;
}

TEST(SolveSession, SolvesTheBundledWalkWithTheTrueRigAndSubject) {
  SessionSolveOptions options;
  options.rig_file = kWalk3 + "/truth/rig.yaml";
  options.subject_file = kWalk3 + "/truth/subject.yaml";
  std::vector<std::string> stages;
  options.observer.stage = [&](const std::string& line) { stages.push_back(line); };
  const SessionSolve s = SolveSession(kWalk3, options);

  EXPECT_EQ(s.camera_names, (std::vector<std::string>{"cam0", "cam1", "cam2"}));
  EXPECT_EQ(s.rig.cameras.size(), 3u);
  EXPECT_EQ(s.instants.size(), 60u);
  EXPECT_EQ(s.solution.motion.num_frames(), 60);
  EXPECT_EQ(s.solution.summary.bridged, 0);
  EXPECT_LT(s.solution.summary.rms_px, 0.2);  // measured 0.13 px: the render's corner noise
  EXPECT_FALSE(s.subject_calibration.has_value());
  EXPECT_TRUE(stages.empty());  // nothing to say without a subject calibration
  // Measured 6.2 mm (10.2 mm from the detections alone): the shanks' and feet's tags are small
  // (6-12 px), and the search at their predictions finds most of them.
  EXPECT_GT(s.solution.summary.predicted, 0);
  EXPECT_LT(Mpjpe(s.subject, s.solution.motion), 8);
}

TEST(SolveSession, CalibratesTheSubjectAloneWhenAsked) {
  SessionSolveOptions options;
  options.rig_file = kWalk3 + "/truth/rig.yaml";
  options.calibrate_subject = true;
  options.solve_motion = false;
  options.subject_calibration.min_tag_side_px = 14;
  std::vector<std::string> stages;
  options.observer.stage = [&](const std::string& line) { stages.push_back(line); };
  const SessionSolve s = SolveSession(kWalk3, options);

  ASSERT_TRUE(s.subject_calibration.has_value());
  EXPECT_EQ(s.subject_calibration->stats.frames, 60);
  EXPECT_LT(s.subject_calibration->stats.rms_px_after, s.subject_calibration->stats.rms_px_before / 10);
  EXPECT_EQ(s.solution.motion.num_frames(), 0);
  // Calibrated once from the nominal subject's poses, then again from the calibrated subject's
  // with the sightings found at its predictions.
  ASSERT_EQ(stages.size(), 4u);
  EXPECT_EQ(stages[0], "solve: calibrating the subject on 60 frames (2.0 s)");
  EXPECT_EQ(stages[1].rfind("solve: subject calibrated: reprojection RMS ", 0), 0u) << stages[1];
  EXPECT_EQ(stages[2].rfind("solve: calibrating the subject again with ", 0), 0u) << stages[2];
  EXPECT_EQ(stages[3].rfind("solve: subject calibrated: reprojection RMS ", 0), 0u) << stages[3];
}

TEST(SolveSession, SaysWhichFileIsMissingAndWhatToPass) {
  SessionSolveOptions options;
  options.rig_file = kWalk3 + "/no-rig.yaml";
  try {
    SolveSession(kWalk3, options);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), kWalk3 + "/no-rig.yaml not found (given as --rig)");
  }
  options.rig_file = kWalk3 + "/truth/rig.yaml";
  options.cameras = {"cam7"};
  try {
    SolveSession(kWalk3, options);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "camera cam7 is not in the rig " + kWalk3 + "/truth/rig.yaml");
  }
}

TEST(SolveSession, OptionsThatDoNotCheckAreRefusedBeforeAnyWork) {
  SessionSolveOptions options;
  options.loa = 3;
  try {
    SolveSession(kWalk3 + "/no-such-session", options);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SessionSolveOptions::loa = 3: hanimcap solves LOA 1 or 2");
  }
  options.loa = 1;
  options.quad_decimate = 0.5;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  options.quad_decimate = 1;
  options.subject_seconds = 0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap::pipeline
