// `hanimcap eval` on a tiny rendered session: its own truth scores zero, a copy with known errors
// scores them, and a session without truth is refused with a message that says so.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "calib/rig.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;

using test_util::Hanimcap;

class EvalCli : public test_util::TempDirTest {
 protected:
  // One camera of the studio rig at 1/8 size and 3 frames of waving: only truth/ matters here.
  void SetUp() override {
    TempDirTest::SetUp();
    calib::Rig rig = calib::ReadRig(std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/studio4.yaml");
    rig.cameras.resize(1);
    calib::Camera& c = rig.cameras[0].camera;
    c.width /= 8;
    c.height /= 8;
    for (double& v : c.intrinsics) v /= 8;
    calib::WriteRig(rig, (dir_ / "rig.yaml").string());
    session_ = dir_ / "wave";
    const auto r =
        Hanimcap("render --motion wave --rig " + (dir_ / "rig.yaml").string() +
                 " --markers default --seconds 0.5 --fps 6 --drop 0 --seed 2 --quiet --out " + session_.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  nlohmann::json Eval(const fs::path& motion, const std::string& extra = "") {
    const auto r = Hanimcap("eval " + session_.string() + " " + motion.string() + extra, false);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(r.output);
  }

  fs::path session_;
};

TEST_F(EvalCli, TheSessionsOwnTruthScoresZero) {
  const nlohmann::json j = Eval(session_ / "truth" / "motion.json");
  EXPECT_EQ(j["mpjpe_mm"].get<double>(), 0.0);
  EXPECT_EQ(j["joint_angle_rmse_deg"].get<double>(), 0.0);
  EXPECT_EQ(j["frames"].get<int>(), 3);
  EXPECT_EQ(j["unmatched_frames"].get<int>(), 0);
  ASSERT_EQ(j["per_joint"].size(), 18u);  // the LOA 1 joints
  EXPECT_EQ(j["per_joint"]["l_elbow"]["mpjpe_mm"].get<double>(), 0.0);
  EXPECT_EQ(j["per_joint"]["l_elbow"]["angle_rmse_deg"].get<double>(), 0.0);
}

TEST_F(EvalCli, APerturbedCopyScoresItsPerturbation) {
  std::ifstream in(session_ / "truth" / "motion.json");
  hanim::Motion motion = hanim::ReadMotionJson(in, "motion.json");
  const hanim::Body body = hanim::MakeBody(hanim::ReadSubject((session_ / "truth" / "subject.yaml").string()));
  const int elbow = body.skeleton().JointIndex("l_elbow");
  const int wrist = body.skeleton().JointIndex("l_wrist");
  // The root 5 mm off (3-4-5), and the left forearm twisted by 10 degrees about its own axis, which
  // leaves the wrist's centre in place: every joint 5 mm off, one local rotation 10 degrees.
  const Eigen::Vector3d forearm = (body.center(wrist) - body.center(elbow)).normalized();
  const Eigen::Quaterniond twist(Eigen::AngleAxisd(10 * std::numbers::pi / 180, forearm));
  for (hanim::Pose& p : motion.frames) {
    p.root_translation += Eigen::Vector3d(0.003, 0.004, 0);
    p.rotations[elbow] = p.rotations[elbow] * twist;
  }
  const fs::path perturbed = dir_ / "perturbed.json";
  {
    std::ofstream out(perturbed);
    hanim::WriteMotionJson(out, motion);
  }
  const nlohmann::json j = Eval(perturbed);
  EXPECT_NEAR(j["mpjpe_mm"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(j["joint_angle_rmse_deg"].get<double>(), std::sqrt(100.0 / 18), 1e-9);
  EXPECT_EQ(j["frames"].get<int>(), 3);
  for (const auto& [name, e] : j["per_joint"].items()) {
    EXPECT_NEAR(e["mpjpe_mm"].get<double>(), 5.0, 1e-9) << name;
    EXPECT_NEAR(e["angle_rmse_deg"].get<double>(), name == "l_elbow" ? 10.0 : 0.0, 1e-9) << name;
  }

  // Solved with another subject: the same motion through a body 10 % larger (the drawn subject
  // scales every segment) is off, with the same local rotations.
  hanim::Subject subject = hanim::ReadSubject((session_ / "truth" / "subject.yaml").string());
  ASSERT_FALSE(subject.segment_scales.empty());
  for (auto& [segment, scale] : subject.segment_scales) scale *= 1.1;
  hanim::WriteSubject(subject, (dir_ / "large.yaml").string());
  const nlohmann::json large = Eval(session_ / "truth" / "motion.json", " --subject " + (dir_ / "large.yaml").string());
  EXPECT_GT(large["mpjpe_mm"].get<double>(), 5.0);
  EXPECT_EQ(large["joint_angle_rmse_deg"].get<double>(), 0.0);
}

TEST_F(EvalCli, ASessionWithoutTruthIsRefused) {
  const fs::path motion = dir_ / "motion.json";
  fs::copy_file(session_ / "truth" / "motion.json", motion);
  fs::remove_all(session_ / "truth");
  const auto r = Hanimcap("eval " + session_.string() + " " + motion.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find((session_ / "truth" / "motion.json").string() + " not found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no ground truth"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hanimcap render"), std::string::npos) << r.output;

  EXPECT_EQ(Hanimcap("eval " + session_.string()).exit_code, 2);
  EXPECT_EQ(Hanimcap("eval " + session_.string() + " motion.bvh").exit_code, 2);
  EXPECT_EQ(Hanimcap("eval " + (dir_ / "nowhere").string() + " " + motion.string()).exit_code, 1);
}

}  // namespace
}  // namespace hanimcap
