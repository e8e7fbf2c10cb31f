// The bundled recording tests/recordings/walk3 (front3: 3 x 1280x720, 2 s at 30 fps) opens whole:
// what later replay tests and the demo use.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "capture/session_reader.h"

namespace hanimcap::capture {
namespace {

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

TEST(BundledRecording, Walk3OpensWithoutDamage) {
  SessionReader reader(kWalk3);
  ASSERT_EQ(reader.cameras().size(), 3u);
  EXPECT_TRUE(reader.damage().empty());
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(reader.cameras()[c].width, 1280);
    EXPECT_EQ(reader.cameras()[c].height, 720);
    EXPECT_EQ(reader.records(c).size(), 60u);
  }
  int frames = 0;
  while (auto frame = reader.Next()) {
    ASSERT_EQ(frame->gray.cols, 1280);
    ASSERT_EQ(frame->gray.rows, 720);
    ++frames;
  }
  EXPECT_EQ(frames, 180);
  EXPECT_TRUE(reader.decode_failures().empty());
  // One truth line per frame and camera.
  std::ifstream truth(kWalk3 + "/truth/tags.jsonl");
  int lines = 0;
  for (std::string line; std::getline(truth, line);) lines += !line.empty();
  EXPECT_EQ(lines, 180);
}

}  // namespace
}  // namespace hanimcap::capture
