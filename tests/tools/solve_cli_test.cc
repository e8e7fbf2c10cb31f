// `hanimcap solve` and `hanimcap calibrate-subject` on a short rendered session: the motion files at
// LOA 1 and 2 validate as X3D 4.0 and parse as BVH, the solve scores within what the rendered noise
// allows, and bad input gets a message that says what to pass.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hanim/bvh.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using test_util::Hanimcap;

const std::string kSchema = std::string(HANIMCAP_SHARED_DIR) + "/spec/x3d-4.0-schema/x3d-4.0.xsd";

bool HaveProgram(const std::string& name) {
  return std::system(("command -v " + name + " > /dev/null 2>&1").c_str()) == 0;
}

class SolveCli : public test_util::TempDirTest {
 protected:
  // The studio rig's 4 cameras, 6 frames of walking at 15 fps (0.4 s).
  void SetUp() override {
    TempDirTest::SetUp();
    session_ = dir_ / "walk";
    const auto r =
        Hanimcap("render --motion walk --rig " + std::string(HANIMCAP_SOURCE_DIR) +
                 "/calib/rigs/studio4.yaml --markers default --seconds 0.4 --fps 15 --drop 0 --seed 3 --quiet --out " +
                 session_.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  nlohmann::json Eval(const fs::path& motion, const fs::path& subject) {
    const auto r =
        Hanimcap("eval " + session_.string() + " " + motion.string() + " --subject " + subject.string(), false);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(r.output);
  }

  fs::path session_;
};

TEST_F(SolveCli, WritesLoa1AndLoa2MotionsThatValidateAndScore) {
  const fs::path truth_subject = session_ / "truth" / "subject.yaml";
  for (int loa : {1, 2}) {
    const fs::path stem = dir_ / ("loa" + std::to_string(loa));
    const auto r = Hanimcap("solve " + session_.string() + " --subject " + truth_subject.string() + " --loa " +
                            std::to_string(loa) + " --out " + stem.string() + ".x3d --out " + stem.string() +
                            ".bvh --out " + stem.string() + ".json --out " + stem.string() + ".wrl");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("6 frames from 4 cameras, LOA " + std::to_string(loa)), std::string::npos) << r.output;

    std::ifstream bvh(stem.string() + ".bvh");
    const hanim::BvhFile file = hanim::ReadBvh(bvh, stem.string() + ".bvh");
    EXPECT_EQ(file.motion.num_frames(), 6);
    EXPECT_EQ(file.motion.loa, loa);

    std::ifstream json_in(stem.string() + ".json");
    const hanim::Motion motion = hanim::ReadMotionJson(json_in, stem.string() + ".json");
    EXPECT_EQ(motion.loa, loa);
    EXPECT_EQ(motion.t_ns.front(), 0);

    // Scored on the LOA 1 joints against the truth, with the true subject. The studio's cameras see
    // most tags at 9-16 px, where the detector decodes few (docs/BENCHMARKS.md); the search at the
    // body model's predictions finds most of the rest, the shanks' and feet's too. Measured at LOA 1
    // 0.5 mm over all joints (the worst, a foot, 3.3 mm), at LOA 2 1.1 mm (the extra vertebrae,
    // which no tag tells apart, share the trunk's bend); 14.8 and 16.2 mm from the detections alone.
    const nlohmann::json e = Eval(stem.string() + ".json", truth_subject);
    EXPECT_EQ(e["frames"].get<int>(), 6);
    for (const char* joint :
         {"HumanoidRoot", "vl5", "skullbase", "r_shoulder", "l_elbow", "r_wrist", "l_hip", "l_knee", "r_ankle"})
      EXPECT_LT(e["per_joint"][joint]["mpjpe_mm"].get<double>(), loa == 1 ? 1.0 : 5.0) << joint << ": " << e.dump();
    EXPECT_LT(e["mpjpe_mm"].get<double>(), loa == 1 ? 1.5 : 3.0) << e.dump();
  }
  if (!HaveProgram("xmllint") || !fs::exists(kSchema)) GTEST_SKIP() << "no xmllint or no " << kSchema;
  const fs::path log = dir_ / "xmllint.txt";
  (void)std::system(("xmllint --noout --schema '" + kSchema + "' '" + (dir_ / "loa1.x3d").string() + "' '" +
                     (dir_ / "loa2.x3d").string() + "' > '" + log.string() + "' 2>&1")
                        .c_str());
  std::ifstream log_in(log);
  const std::string v((std::istreambuf_iterator<char>(log_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(v.find((dir_ / "loa1.x3d").string() + " validates"), std::string::npos) << v;
  EXPECT_NE(v.find((dir_ / "loa2.x3d").string() + " validates"), std::string::npos) << v;
}

// --sightings-out writes every sighting the solve used, a tags.jsonl line per camera and frame,
// the predicted ones marked; --no-predicted-sightings solves from the detections alone.
TEST_F(SolveCli, WritesTheSightingsItUsedWithTheirSource) {
  const std::string subject = " --subject " + (session_ / "truth" / "subject.yaml").string();
  const auto sightings = [&](const std::string& flags, int* lines, int* predicted) {
    const fs::path file = dir_ / "sightings.jsonl";
    const auto r = Hanimcap("solve " + session_.string() + subject + " --out " + (dir_ / "m.json").string() +
                            " --sightings-out " + file.string() + flags);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    *lines = *predicted = 0;
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
      ++*lines;
      const nlohmann::json frame = nlohmann::json::parse(line);
      for (const nlohmann::json& t : frame["tags"]) *predicted += t.contains("predicted");
    }
    return r.output;
  };
  int lines = 0, predicted = 0;
  std::string out = sightings("", &lines, &predicted);
  EXPECT_EQ(lines, 24);  // 6 frames of 4 cameras
  EXPECT_GT(predicted, 0);
  EXPECT_NE(out.find("predicted sightings: "), std::string::npos) << out;
  out = sightings(" --no-predicted-sightings", &lines, &predicted);
  EXPECT_EQ(lines, 24);
  EXPECT_EQ(predicted, 0);
  EXPECT_EQ(out.find("predicted sightings: "), std::string::npos) << out;
}

TEST_F(SolveCli, BadInputIsRefusedWithAMessage) {
  const std::string s = session_.string();
  const std::string out = " --out " + (dir_ / "m.json").string();
  auto r = Hanimcap("solve " + s + " --loa 3" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("LOA 1 or 2"), std::string::npos) << r.output;
  r = Hanimcap("solve " + s + " --out " + (dir_ / "m.txt").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(".x3d, .wrl, .bvh or .json"), std::string::npos) << r.output;
  r = Hanimcap("solve " + s + " --rig " + (dir_ / "none.yaml").string() + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("none.yaml not found (given as --rig)"), std::string::npos) << r.output;
  r = Hanimcap("solve " + s + " --camera cam9" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("camera cam9 is not in the rig"), std::string::npos) << r.output;
  fs::remove(session_ / "markers.yaml");
  r = Hanimcap("solve " + s + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("has no markers.yaml; pass one with --markers"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "m.json"));
}

TEST_F(SolveCli, SubjectCalibrationNeedsEnoughFramesAndSaysSo) {
  // 6 frames, every one usable: enough (5 or more), and the subject file reads back.
  const fs::path subject = dir_ / "subject.yaml";
  auto r = Hanimcap("calibrate-subject " + session_.string() + " --out " + subject.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const hanim::Subject s = hanim::ReadSubject(subject.string());
  EXPECT_EQ(s.markers.tags.size(), 57u);
  // A second of a session that has none of the subject's frames after the first: too few.
  r = Hanimcap("calibrate-subject " + session_.string() + " --subject-seconds 0.1 --out " +
               (dir_ / "s2.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("frames"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "s2.yaml"));
}

}  // namespace
}  // namespace hanimcap
