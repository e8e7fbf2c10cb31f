// RecordSession called as a library on fake cameras that replay the bundled recording walk3 on the
// real clock, as webcams deliver them (capture/fake_uvc_device.h): the session it writes, its status line, a camera
// that fails alone, and the options it refuses.
#include "pipeline/record_session.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/session_reader.h"
#include "tests/test_util.h"

namespace hanimcap::pipeline {
namespace {

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

// A fake camera replaying `camera` of walk3 at its 30 fps. (Not on the simulated clock: the camera
// threads would move one clock for each other.)
std::string Fake(const std::string& camera, const std::string& extra = "") {
  return "fake:" + kWalk3 + "@" + camera + extra;
}

class RecordSessionTest : public test_util::TempDirTest {};

TEST_F(RecordSessionTest, RecordsEveryCameraForTheDurationWithAStatusLine) {
  RecordOptions options;
  options.devices = {Fake("cam0"), Fake("cam1")};
  options.names = {"left", "right"};
  options.out = (dir_ / "s").string();
  options.duration_s = 1;
  std::vector<std::string> status;
  options.observer.status = [&](const std::string& step, const std::string& text) { status.push_back(step + text); };
  const RecordResult r = RecordSession(options);

  ASSERT_TRUE(r.ok()) << r.writer_error;
  ASSERT_EQ(r.cameras.size(), 2u);
  capture::SessionReader session(options.out);
  ASSERT_EQ(session.cameras().size(), 2u);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(session.cameras()[c].name, options.names[c]);
    EXPECT_EQ(r.cameras[c].name, options.names[c]);
    EXPECT_EQ(r.cameras[c].written, session.num_frames(c));
    // 1 s at 30 fps, measured on the frames' host timestamps. On a busy machine a camera thread may
    // fall behind, so the driver drops frames (sequence gaps) or hands several over at once (their
    // host timestamps close together: a frame or two more fit in the second).
    EXPECT_GE(r.cameras[c].written + r.cameras[c].stats.dropped, 29u);
    EXPECT_LE(r.cameras[c].written, 34u);
    EXPECT_TRUE(r.cameras[c].error.empty());
  }
  EXPECT_GE(r.sync.sets, 29 - static_cast<int>(r.cameras[0].stats.dropped));
  std::ifstream log(dir_ / "s" / "capture.json");
  const nlohmann::json j = nlohmann::json::parse(log);
  EXPECT_EQ(j["cameras"].size(), 2u);
  EXPECT_EQ(j["cameras"][1]["name"], "right");
  EXPECT_EQ(j["frame_sets"].get<int>(), r.sync.sets);
  // Shown ten times a second while recording: how long, and each camera's rate.
  for (const std::string& line : status) {
    EXPECT_EQ(line.rfind("rec", 0), 0u) << line;
    EXPECT_NE(line.find("left "), std::string::npos) << line;
    EXPECT_NE(line.find(" MB/s"), std::string::npos) << line;
  }
}

TEST_F(RecordSessionTest, ACameraThatIsUnpluggedStopsAloneAndTheOthersRecordToTheEnd) {
  RecordOptions options;
  options.devices = {Fake("cam0"), Fake("cam1", ",unplug_at=10")};
  options.out = (dir_ / "s").string();
  options.duration_s = 1;
  const RecordResult r = RecordSession(options);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.cameras[0].error.empty());
  EXPECT_GE(r.cameras[0].written + r.cameras[0].stats.dropped, 29u);
  EXPECT_FALSE(r.cameras[1].error.empty());
  EXPECT_LE(r.cameras[1].written, 10u);
  capture::SessionReader session(options.out);  // still a valid session
  EXPECT_EQ(session.num_frames(1), r.cameras[1].written);
}

TEST_F(RecordSessionTest, OptionsThatDoNotCheckAreRefusedBeforeAnyCameraOpens) {
  RecordOptions options;
  options.out = (dir_ / "s").string();
  EXPECT_THROW(RecordSession(options), std::invalid_argument);  // no camera
  options.devices = {Fake("cam0"), Fake("cam1")};
  options.names = {"only-one"};
  try {
    RecordSession(options);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "record: 1 names for 2 cameras; give one per camera or none");
  }
  options.names.clear();
  options.duration_s = -1;
  EXPECT_THROW(RecordSession(options), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "s"));
}

}  // namespace
}  // namespace hanimcap::pipeline
