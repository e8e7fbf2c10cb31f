// The search of a recorded session's frames at the body model's predictions: a frame whose payload
// is damaged on disk, or that did not decode at detection, is skipped without a search or an
// exception, and the frames around it are searched as usual, the tags found within half a pixel
// of the rendered truth.
#include "pipeline/predicted_sightings.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/session_format.h"
#include "capture/session_reader.h"
#include "capture/tag_detector.h"
#include "hanim/markers.h"
#include "tests/test_util.h"

namespace hanimcap::pipeline {
namespace {

namespace fs = std::filesystem;

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

class SessionSightingFinderTest : public test_util::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    session_ = (dir_ / "walk3").string();
    fs::copy(kWalk3, session_, fs::copy_options::recursive);
    markers_ = hanim::ReadMarkerSet(kWalk3 + "/markers.yaml");
  }

  // Zeroes the middle of cam0's frame `index`'s JPEG payload (its checksum no longer matches).
  void DamageCam0Frame(size_t index) {
    capture::SessionReaderOptions headers;
    headers.verify_payloads = false;
    const capture::SessionReader reader(session_, headers);
    const capture::RecordInfo& r = reader.records(0).at(index);
    std::fstream file(session_ + "/cam0.frames", std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(r.offset + capture::kRecordHeaderSize + r.payload_size / 2));
    const std::string zeros(256, '\0');
    file.write(zeros.data(), zeros.size());
  }

  // Cam0's frame `index` as an instant's frame, and a prediction of every tag apriltag decodes in
  // it (from the undamaged recording) at its decoded corners.
  void Predict(size_t index, solve::InstantObservations* instant, std::vector<solve::PredictedSighting>* predicted) {
    capture::SessionReader reader(kWalk3);
    const capture::Frame frame = reader.ReadFrame(0, index);
    instant->frames.push_back({0, 0, frame.seq, frame.t_ns, true});
    capture::TagDetector detector;
    capture::FrameDetections d;
    detector.Detect(frame.gray, &d);
    for (const capture::TagObservation& t : d.tags) {
      for (size_t k = 0; k < markers_.tags.size(); ++k) {
        if (markers_.tags[k].id != t.id) continue;
        solve::PredictedSighting p;
        p.rig_camera = 0;
        p.tag = static_cast<int>(k);
        p.corners = t.corners;
        p.sigma_px = 1;
        predicted->push_back(p);
      }
    }
  }

  // The rendered truth of cam0's frame `seq` (truth/tags.jsonl's line).
  static nlohmann::json TruthOfCam0(uint64_t seq) {
    std::ifstream in(kWalk3 + "/truth/tags.jsonl");
    for (std::string line; std::getline(in, line);) {
      nlohmann::json j = nlohmann::json::parse(line);
      if (j["camera"] == "cam0" && j["seq"].get<uint64_t>() == seq) return j;
    }
    ADD_FAILURE() << "no truth for cam0 seq " << seq;
    return {};
  }

  std::string session_;
  hanim::MarkerSet markers_;
};

TEST_F(SessionSightingFinderTest, SkipsADamagedFrameAndOneThatDidNotDecode) {
  DamageCam0Frame(5);
  SessionSightingFinder finder(session_, markers_, capture::TagSearchOptions{});

  solve::InstantObservations damaged, good, undecoded;
  std::vector<solve::PredictedSighting> at_damaged, at_good, at_undecoded;
  Predict(5, &damaged, &at_damaged);
  Predict(6, &good, &at_good);
  Predict(7, &undecoded, &at_undecoded);
  undecoded.frames.front().decoded = false;
  ASSERT_GE(at_damaged.size(), 5u);
  ASSERT_GE(at_good.size(), 5u);

  EXPECT_TRUE(finder.Find(damaged, at_damaged).empty());
  EXPECT_EQ(finder.stats().frames_decoded, 1);  // read, found damaged, not searched
  EXPECT_EQ(finder.stats().searched, 0);
  EXPECT_TRUE(finder.Find(undecoded, at_undecoded).empty());
  EXPECT_EQ(finder.stats().frames_decoded, 1);  // not even read
  EXPECT_EQ(finder.stats().searched, 0);

  // The next frame is searched: every tag apriltag decodes there is found at its corners.
  const std::vector<solve::TagSighting> found = finder.Find(good, at_good);
  EXPECT_EQ(finder.stats().searched, static_cast<int>(at_good.size()));
  ASSERT_EQ(found.size(), at_good.size());
  const nlohmann::json truth = TruthOfCam0(good.frames.front().seq);
  int compared = 0;
  for (size_t i = 0; i < found.size(); ++i) {
    EXPECT_EQ(found[i].rig_camera, 0);
    EXPECT_EQ(found[i].tag, at_good[i].tag);
    EXPECT_NE(found[i].predicted, capture::Prediction::kNone);
    for (const nlohmann::json& t : truth["tags"]) {
      if (t["id"].get<int>() != markers_.tags[found[i].tag].id || t["visibility"].get<double>() < 1) continue;
      ++compared;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d c(t["corners"][k][0].get<double>(), t["corners"][k][1].get<double>());
        EXPECT_LT((found[i].corners[k] - c).norm(), 0.5) << "tag " << t["id"] << " corner " << k;
      }
    }
  }
  EXPECT_GE(compared, 5);
}

}  // namespace
}  // namespace hanimcap::pipeline
