// RecordSession called as a library on fake cameras that replay the bundled recording walk3
// (capture/fake_uvc_device.h): the session it writes (on simulated time, so exactly), its status
// line (on the real clock, as webcams deliver), a camera that fails alone, and the options it refuses.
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

// A fake camera replaying `camera` of walk3 at its 30 fps on simulated time: each camera's clock
// moves only when its thread waits, so what is recorded does not depend on the machine's load.
std::string Fake(const std::string& camera, const std::string& extra = "") {
  return "fake:" + kWalk3 + "@" + camera + ",clock=sim" + extra;
}

// The frames a second holds on a fake's clock: the first and every one less than 1 s after it (the
// fake's frames are 1e9 / 30 ns apart to the nanosecond, so the 31st falls on the second itself).
constexpr uint64_t kFramesInASecond = 30;

class RecordSessionTest : public test_util::TempDirTest {};

TEST_F(RecordSessionTest, RecordsEveryCameraForTheDurationInStep) {
  RecordOptions options;
  options.devices = {Fake("cam0"), Fake("cam1")};
  options.names = {"left", "right"};
  options.out = (dir_ / "s").string();
  options.duration_s = 1;
  const RecordResult r = RecordSession(options);

  ASSERT_TRUE(r.ok()) << r.writer_error;
  ASSERT_EQ(r.cameras.size(), 2u);
  capture::SessionReader session(options.out);
  ASSERT_EQ(session.cameras().size(), 2u);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(session.cameras()[c].name, options.names[c]);
    EXPECT_EQ(r.cameras[c].name, options.names[c]);
    EXPECT_EQ(r.cameras[c].written, kFramesInASecond);
    EXPECT_EQ(session.num_frames(c), kFramesInASecond);
    EXPECT_EQ(r.cameras[c].stats.dropped, 0u);
    EXPECT_TRUE(r.cameras[c].error.empty());
  }
  // The fakes replay a synchronised rig: every frame has its partner, at no skew.
  EXPECT_EQ(r.sync.sets, static_cast<int>(kFramesInASecond));
  EXPECT_EQ(r.sync.complete, static_cast<int>(kFramesInASecond));
  EXPECT_EQ(r.sync.max_skew_ns, 0);
  std::ifstream log(dir_ / "s" / "capture.json");
  const nlohmann::json j = nlohmann::json::parse(log);
  EXPECT_EQ(j["cameras"].size(), 2u);
  EXPECT_EQ(j["cameras"][1]["name"], "right");
  EXPECT_EQ(j["frame_sets"].get<int>(), r.sync.sets);
}

TEST_F(RecordSessionTest, ShowsAStatusLineWhileRecording) {
  RecordOptions options;
  // On the real clock: a second of recording takes a second, and the line comes ten times a second.
  options.devices = {"fake:" + kWalk3 + "@cam0", "fake:" + kWalk3 + "@cam1"};
  options.names = {"left", "right"};
  options.out = (dir_ / "s").string();
  options.duration_s = 1;
  std::vector<std::string> status;
  options.observer.status = [&](const std::string& step, const std::string& text) { status.push_back(step + text); };
  const RecordResult r = RecordSession(options);
  ASSERT_TRUE(r.ok()) << r.writer_error;
  ASSERT_FALSE(status.empty());
  for (const std::string& line : status) {
    EXPECT_EQ(line.rfind("rec", 0), 0u) << line;  // how long, and each camera's rate
    EXPECT_NE(line.find("left "), std::string::npos) << line;
    EXPECT_NE(line.find("right "), std::string::npos) << line;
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
  EXPECT_EQ(r.cameras[0].written, kFramesInASecond);
  EXPECT_NE(r.cameras[1].error.find("unplugged"), std::string::npos) << r.cameras[1].error;
  EXPECT_EQ(r.cameras[1].written, 10u);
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
