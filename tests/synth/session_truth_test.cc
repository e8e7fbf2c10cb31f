// A rendered session's truth agrees with itself (its true corners are the projections of its true
// tags) and a seed fixes every byte of the session.
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "calib/example_rigs.h"
#include "capture/session_reader.h"
#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "synth/session_render.h"
#include "synth/subject_variation.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

using synth_test::ScratchTest;
using synth_test::Slurp;
namespace fs = std::filesystem;

// The example rig's camera with everything scaled by 1/4: the same lens, a quarter of the work.
calib::Rig SmallRig(const std::string& name, int cameras) {
  calib::Rig rig = calib::ExampleRig(name);
  rig.cameras.resize(cameras);
  for (calib::RigCamera& c : rig.cameras) {
    c.camera.width /= 4;
    c.camera.height /= 4;
    for (int k = 0; k < 4; ++k) c.camera.intrinsics[k] /= 4;
  }
  return rig;
}

struct Rendered {
  hanim::Subject subject;
  synth::SessionRenderSummary summary;
};

Rendered Render(const fs::path& folder, uint64_t seed, const calib::Rig& rig, int frames, capture::PixelFormat format) {
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(1);
  const hanim::Motion motion = hanim::WaveMotion(skeleton, 1.0, 30);
  const hanim::MarkerSet markers = hanim::DefaultMarkerSet();
  Rendered r;
  r.subject = synth::DrawSubject(markers, 1, hanim::Table::kCorrected, seed);
  synth::SessionRenderOptions options;
  options.seed = seed;
  options.frames = frames;
  options.format = format;
  options.timing.drop_probability = 0.2;  // some gaps to check
  r.summary = synth::RenderSession(folder.string(), motion, rig, markers, r.subject, options);
  return r;
}

class SessionTruth : public ScratchTest {};

// The true corners in truth/tags.jsonl are the projections of the true 3-D corners,
// computed here from nothing but the other truth files (rig, subject, motion).
TEST_F(SessionTruth, CornersAreTheProjectionsOfTheTrueTags) {
  const calib::Rig rig = calib::ExampleRig("studio4");  // distortion on every camera
  Render(dir_ / "s", 11, rig, 3, capture::PixelFormat::kGray8);
  const fs::path truth = dir_ / "s" / "truth";
  const calib::Rig true_rig = calib::ReadRig((truth / "rig.yaml").string());
  const hanim::Subject subject = hanim::ReadSubject((truth / "subject.yaml").string());
  std::ifstream motion_in(truth / "motion.json");
  const hanim::Motion motion = hanim::ReadMotionJson(motion_in, "motion.json");
  ASSERT_EQ(motion.num_frames(), 3);
  const hanim::Body body = hanim::MakeBody(subject);
  const std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, subject.markers);

  std::ifstream lines(truth / "tags.jsonl");
  std::string line;
  int records = 0, corners_checked = 0, partly_visible = 0;
  double worst = 0;
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    ++records;
    const int cam = true_rig.Find(j["camera"].get<std::string>());
    ASSERT_GE(cam, 0);
    const int seq = j["seq"].get<int>();
    std::vector<hanim::Rigid> world;
    hanim::SegmentTransforms(body, motion.frames.at(seq), &world);
    for (const auto& t : j["tags"]) {
      const int index = subject.markers.Find(t["family"].get<std::string>(), t["id"].get<int>());
      ASSERT_GE(index, 0);
      const auto corners = hanim::TagCornersInWorld(tags[index], world);
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(calib::ProjectWorldPoint(true_rig.cameras[cam], corners[k], &uv));
        const Eigen::Vector2d stored(t["corners"][k][0].get<double>(), t["corners"][k][1].get<double>());
        worst = std::max(worst, (uv - stored).norm());
        ++corners_checked;
      }
      const double v = t["visibility"].get<double>();
      EXPECT_GE(v, 0);
      EXPECT_LE(v, 1);
      if (v > 0) ++partly_visible;
    }
  }
  EXPECT_EQ(records, 3 * 4);  // every camera and frame, dropped ones included
  EXPECT_GT(corners_checked, 300);
  EXPECT_GT(partly_visible, 40);
  EXPECT_LT(worst, 1e-6);
}

// The session opens with the capture reader: every camera, its frames with gaps where frames were
// dropped, marked synthetic, timestamps that follow the true times.
TEST_F(SessionTruth, IsARegularSession) {
  const Rendered r = Render(dir_ / "s", 3, SmallRig("studio4", 2), 12, capture::PixelFormat::kMjpeg);
  capture::SessionReader reader((dir_ / "s").string());
  ASSERT_EQ(reader.cameras().size(), 2u);
  EXPECT_EQ(reader.manifest().truth, "truth/");
  size_t frames = 0;
  for (int c = 0; c < 2; ++c) {
    frames += reader.num_frames(c);
    const auto& records = reader.records(c);
    for (size_t i = 1; i < records.size(); ++i) {
      EXPECT_GT(records[i].seq, records[i - 1].seq);
      EXPECT_GT(records[i].t_ns, records[i - 1].t_ns);
      EXPECT_NEAR(double(records[i].t_ns - records[i - 1].t_ns), (records[i].seq - records[i - 1].seq) * 1e9 / 30, 5e6);
    }
    for (size_t i = 0; i < records.size(); ++i) EXPECT_TRUE(records[i].flags & capture::kFlagSynthetic);
    const capture::Frame f = reader.ReadFrame(c, 0);
    EXPECT_EQ(f.gray.cols, 320);
    EXPECT_EQ(f.gray.rows, 180);
  }
  EXPECT_EQ(int(frames), r.summary.images_written);
  EXPECT_EQ(r.summary.images_written + r.summary.images_dropped, 24);
  EXPECT_GT(r.summary.images_dropped, 0);  // drop probability 0.2 over 24 images, seed 3
}

std::map<std::string, std::string> FolderBytes(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = Slurp(e.path());
  }
  return out;
}

// The same seed gives the same bytes in every file; another seed, other frames and another
// subject.
TEST_F(SessionTruth, SameSeedSameBytes) {
  const calib::Rig rig = SmallRig("desk2", 2);
  Render(dir_ / "a", 5, rig, 3, capture::PixelFormat::kMjpeg);
  Render(dir_ / "b", 5, rig, 3, capture::PixelFormat::kMjpeg);
  Render(dir_ / "c", 6, rig, 3, capture::PixelFormat::kMjpeg);
  const auto a = FolderBytes(dir_ / "a"), b = FolderBytes(dir_ / "b"), c = FolderBytes(dir_ / "c");
  ASSERT_GE(a.size(), 10u);
  EXPECT_TRUE(a == b);
  ASSERT_EQ(a.size(), c.size());
  for (const char* f : {"cam0.frames", "cam1.frames", "truth/subject.yaml", "truth/tags.jsonl"}) {
    ASSERT_TRUE(a.count(f)) << f;
    EXPECT_NE(a.at(f), c.at(f)) << f;
  }
}

TEST_F(SessionTruth, RefusesAnExistingSessionAndMismatchedInputs) {
  const calib::Rig rig = SmallRig("mono1", 1);
  Render(dir_ / "s", 1, rig, 1, capture::PixelFormat::kGray8);
  EXPECT_THROW(Render(dir_ / "s", 1, rig, 1, capture::PixelFormat::kGray8), capture::SessionError);

  const hanim::Motion motion = hanim::HoldMotion(hanim::Skeleton::Build(2), 1, 30);
  synth::SessionRenderOptions options;
  options.frames = 1;
  EXPECT_THROW(
      synth::RenderSession((dir_ / "t").string(), motion, rig, hanim::DefaultMarkerSet(),
                           synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected), options),
      std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
