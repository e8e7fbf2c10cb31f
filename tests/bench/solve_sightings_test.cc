// The sightings a solve of the bundled walk3 session used (3 x 1280x720, 2 s of a rendered walk,
// true rig and subject), scored against the render's truth as bench solve scores them: the tags
// found where the body model predicts them add the small ones the detector cannot decode, with no
// wrong id, and the file `solve --sightings-out` writes reads back as the same sightings.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench/detection_bench.h"
#include "capture/tag_observation.h"
#include "hanim/body.h"
#include "hanim/motion_json.h"
#include "pipeline/session_solve.h"
#include "solve/metrics.h"
#include "tests/test_util.h"

namespace hanimcap::bench {
namespace {

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

// One detection of walk3 serves every solve of this file.
const pipeline::SessionDetections& Walk3Detections() {
  static const pipeline::SessionDetections detections =
      pipeline::DetectSessionTags(kWalk3, "tag36h11", pipeline::SessionSolveOptions{}.quad_decimate, {});
  return detections;
}

pipeline::SessionSolve SolveWalk3(bool predicted_sightings) {
  pipeline::SessionSolveOptions options;
  options.rig_file = kWalk3 + "/truth/rig.yaml";
  options.subject_file = kWalk3 + "/truth/subject.yaml";
  options.predicted_sightings = predicted_sightings;
  return pipeline::SolveDetections(kWalk3, Walk3Detections(), options);
}

double Mpjpe(const pipeline::SessionSolve& s) {
  std::ifstream in(kWalk3 + "/truth/motion.json");
  const hanim::Motion truth = hanim::ReadMotionJson(in, "truth/motion.json");
  const hanim::Body body = hanim::MakeBody(s.subject);
  return solve::EvaluateMotion(body, truth, body, s.solution.motion).mpjpe_mm;
}

// Wholly visible tags of 8 px or more, and of those the ones found.
std::pair<int, int> FoundOf8PxOrMore(const DetectScore& score) {
  int whole = 0, found = 0;
  for (int b = SizeBucket(8); b < kNumSizeBuckets; ++b) {
    whole += score.by_size[b].whole;
    found += score.by_size[b].found;
  }
  return {whole, found};
}

TEST(SolvedSightings, PredictedOnesAddSmallTagsWithNoWrongIdAndLowerTheError) {
  const pipeline::SessionSolve with = SolveWalk3(true), without = SolveWalk3(false);
  const auto truth = ReadTruthTags(kWalk3 + "/truth/tags.jsonl", Walk3Detections().camera_names);
  const DetectScore a = ScoreDetections(truth, pipeline::SolvedSightings(with));
  const DetectScore b = ScoreDetections(truth, pipeline::SolvedSightings(without));

  EXPECT_EQ(without.predicted.searched, 0);
  EXPECT_EQ(without.solution.summary.predicted, 0);
  EXPECT_GT(with.predicted.searched, 0);
  EXPECT_GT(with.solution.summary.predicted, 0);
  // The detector's wrong reports (measured 3: tags partly behind a limb, a hidden corner guessed
  // more than 3 px off) are in both; the predicted sightings add none.
  EXPECT_EQ(a.wrong_ids, b.wrong_ids);
  const PartScore& quad = a.by_source[static_cast<int>(TagSource::kPredictedQuad)];
  const PartScore& aligned = a.by_source[static_cast<int>(TagSource::kAligned)];
  EXPECT_EQ(quad.wrong_ids + aligned.wrong_ids, 0);
  // Most are of wholly visible tags (measured 268 of 325); the others are of tags partly covered,
  // which the score neither finds nor counts wrong within 3 px.
  EXPECT_GT(quad.found + aligned.found, with.solution.summary.predicted * 3 / 4);
  const auto [whole, found_with] = FoundOf8PxOrMore(a);
  const auto [whole_without, found_without] = FoundOf8PxOrMore(b);
  EXPECT_EQ(whole, whole_without);
  // Measured 2090 of 2533 against 1861.
  EXPECT_GT(found_with, found_without + 150);
  // The aligned corners are judged by the same rule as the detector's: within a fraction of a
  // pixel of the truth (measured 0.18 px aligned, 0.14 px from quads; the render's noise gives
  // the detector 0.13 px at 16 px).
  EXPECT_LT(aligned.corner_rms_px(), 0.3);
  EXPECT_LT(quad.corner_rms_px(), 0.3);
  // Measured 6.2 mm against 10.2 mm: the shanks and feet, seen now.
  EXPECT_LT(Mpjpe(with), 0.8 * Mpjpe(without));
}

class SolvedSightingsFile : public test_util::TempDirTest {};

TEST_F(SolvedSightingsFile, ReadsBackAsTheSightingsTheSolveUsed) {
  const pipeline::SessionSolve s = SolveWalk3(true);
  const std::string path = (dir_ / "sightings.jsonl").string();
  pipeline::WriteSolvedSightings(s, path);
  const std::vector<capture::FrameDetections> back = capture::ReadDetections(path, s.camera_names);
  const std::vector<capture::FrameDetections> used = pipeline::SolvedSightings(s);
  ASSERT_EQ(back.size(), used.size());
  int predicted = 0, sightings = 0;
  for (size_t i = 0; i < used.size(); ++i) {
    ASSERT_EQ(back[i].tags.size(), used[i].tags.size()) << i;
    EXPECT_EQ(back[i].camera, used[i].camera);
    EXPECT_EQ(back[i].seq, used[i].seq);
    for (size_t k = 0; k < used[i].tags.size(); ++k) {
      EXPECT_EQ(back[i].tags[k].id, used[i].tags[k].id);
      EXPECT_EQ(back[i].tags[k].corners, used[i].tags[k].corners);
      EXPECT_EQ(back[i].tags[k].predicted, used[i].tags[k].predicted);
      predicted += used[i].tags[k].predicted != capture::Prediction::kNone;
    }
    sightings += static_cast<int>(used[i].tags.size());
  }
  EXPECT_EQ(predicted, s.solution.summary.predicted);
  int solved_sightings = 0;
  for (const solve::InstantObservations& instant : s.solution.instants)
    solved_sightings += static_cast<int>(instant.sightings.size());
  EXPECT_EQ(sightings, solved_sightings);
  // A folder that cannot be made (a file is in its way): the error names it.
  std::ofstream(dir_ / "file") << "x";
  try {
    pipeline::WriteSolvedSightings(s, (dir_ / "file" / "sightings.jsonl").string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "file").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hanimcap::bench
