// hanimcap record and devices on fake cameras that play back the bundled recording (on simulated
// time, so exactly, or in real time): the session they write, a camera unplugged mid-stream,
// Ctrl-C, settings the driver changed.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/session_reader.h"
#include "solve/motion_solver.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

using test_util::Hanimcap;

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

// A fake replaying `camera` of walk3 in real time.
std::string Fake(const std::string& camera, const std::string& extra = "") {
  return "fake:" + kWalk3 + "@" + camera + extra;
}

// The same on simulated time: its clock moves only when its camera's thread waits, so what is
// recorded does not depend on the machine's load.
std::string SimulatedFake(const std::string& camera, const std::string& extra = "") {
  return Fake(camera, ",clock=sim" + extra);
}

// The frames a second holds on a fake's clock: the first and every one less than 1 s after it (the
// fake's frames are 1e9 / 30 ns apart to the nanosecond, so the 31st falls on the second itself).
constexpr size_t kFramesInASecond = 30;

// More than two of walk3's frames (JPEGs of 40-50 kB) in a camera's file.
constexpr uintmax_t kSomeFramesBytes = 200'000;

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

class RecordCli : public test_util::TempDirTest {};

TEST_F(RecordCli, ThreeCamerasGiveASessionOfTheirFramesUnchanged) {
  const std::string out = (dir_ / "s").string();
  const auto r = Hanimcap("record " + SimulatedFake("cam0") + " " + SimulatedFake("cam1") + " " +
                          SimulatedFake("cam2") + " --out " + out + " --duration 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  capture::SessionReader session(out);
  ASSERT_EQ(session.cameras().size(), 3u);
  EXPECT_TRUE(session.damage().empty());
  capture::SessionReader original(kWalk3, {.verify_payloads = false, .decode = false});
  const size_t n = original.num_frames(0);
  std::vector<std::pair<int64_t, size_t>> first;  // per camera: the first frame's timestamp and recorded frame
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(session.cameras()[c].name, "cam" + std::to_string(c));
    EXPECT_EQ(session.cameras()[c].width, 1280);
    ASSERT_EQ(session.num_frames(c), kFramesInASecond) << c;
    // Which recorded frame the fake began with (it replays the recording on the clock's time).
    const capture::Frame f0 = session.ReadFrame(c, 0, false);
    size_t j0 = n;
    for (size_t j = 0; j < n && j0 == n; ++j)
      if (original.ReadFrame(c, j, false).data == f0.data) j0 = j;
    ASSERT_LT(j0, n) << "camera " << c << " recorded a frame that is not in the played-back session";
    first.emplace_back(f0.t_ns, j0);
    for (size_t i = 0; i < session.num_frames(c); ++i) {
      const capture::Frame f = session.ReadFrame(c, i, false);
      EXPECT_EQ(f.seq, i);
      // The record path writes the camera's JPEG as it came: byte for byte the played-back frame.
      EXPECT_EQ(f.data, original.ReadFrame(c, (j0 + f.seq) % n, false).data) << c << " " << i;
    }
  }
  // The fakes replay a synchronised rig: equal timestamps show the same recorded instant.
  for (int c = 1; c < 3; ++c) {
    const int64_t period = std::llround(1e9 / 30);
    const double frames_apart = static_cast<double>(first[c].first - first[0].first) / static_cast<double>(period);
    EXPECT_NEAR(frames_apart, std::round(frames_apart), 0.01) << c;
    EXPECT_EQ(static_cast<long>(first[c].second) - static_cast<long>(first[0].second), std::lround(frames_apart)) << c;
  }
  const nlohmann::json log = ReadJson(dir_ / "s" / "capture.json");
  ASSERT_EQ(log["cameras"].size(), 3u);
  EXPECT_EQ(log["cameras"][1]["dropped"], 0);
  EXPECT_EQ(log["cameras"][1]["fake_device"]["dropped_no_buffer"], 0);
  // Synchronised, with the fakes' default timing (no jitter): every set complete, at no skew.
  EXPECT_EQ(log["complete_frame_sets"].get<size_t>(), kFramesInASecond);
  EXPECT_EQ(log["max_skew_ms"].get<double>(), 0.0);
}

TEST_F(RecordCli, AnUnpluggedCameraStopsAloneAndTheSessionStaysValid) {
  const std::string out = (dir_ / "s").string();
  const auto r = Hanimcap("record " + SimulatedFake("cam0") + " " + SimulatedFake("cam1", ",unplug_at=10") + " --out " +
                          out + " --duration 1 --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cam1): VIDIOC_DQBUF: the camera was unplugged"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("holds everything recorded"), std::string::npos) << r.output;
  capture::SessionReader session(out);
  EXPECT_TRUE(session.damage().empty());
  EXPECT_EQ(session.num_frames(1), 10u);
  EXPECT_EQ(session.num_frames(0), kFramesInASecond);
  const nlohmann::json log = ReadJson(dir_ / "s" / "capture.json");
  EXPECT_NE(log["cameras"][1]["error"].get<std::string>().find("unplugged"), std::string::npos);
  EXPECT_EQ(log["cameras"][0]["error"], "");
}

TEST_F(RecordCli, CtrlCLeavesACompleteSession) {
  const std::string out = (dir_ / "s").string();
  const std::string log = (dir_ / "log.txt").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string c0 = Fake("cam0"), c1 = Fake("cam1");
    freopen(log.c_str(), "w", stderr);
    execl(HANIMCAP_BINARY, HANIMCAP_BINARY, "record", c0.c_str(), c1.c_str(), "--out", out.c_str(), "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until both cameras have written frames (however long a busy machine takes), then
  // interrupt as a user would.
  const auto written = [&](const char* file) {
    std::error_code ec;
    const uintmax_t bytes = std::filesystem::file_size(dir_ / "s" / file, ec);
    return !ec && bytes > kSomeFramesBytes;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (std::chrono::steady_clock::now() < deadline && !(written("cam0.frames") && written("cam1.frames")))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status)) << text;
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
  capture::SessionReader session(out);
  EXPECT_TRUE(session.damage().empty());
  // Every frame written before the interrupt is in the session, and the log says how many.
  const nlohmann::json capture_log = ReadJson(dir_ / "s" / "capture.json");
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(session.num_frames(c), 2u) << c;
    EXPECT_EQ(capture_log["cameras"][c]["written"].get<size_t>(), session.num_frames(c)) << c;
  }
}

TEST_F(RecordCli, SettingsTheDriverChangedAreReported) {
  const auto r = Hanimcap("record fake:pattern --out " + (dir_ / "s").string() +
                          " --size 1000x700 --fps 60 --exposure 500000 --duration 0.2 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("note: asked 1000x700, the driver gave 1280x720"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("note: asked 60 fps, the driver gave 30 fps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("asked 5000, the driver set 2047"), std::string::npos) << r.output;
  const nlohmann::json log = ReadJson(dir_ / "s" / "capture.json");
  EXPECT_EQ(log["cameras"][0]["width"], 1280);
}

TEST_F(RecordCli, ABusyCameraIsAnErrorBeforeAnythingIsRecorded) {
  const auto r = Hanimcap("record fake:pattern fake:pattern,busy --out " + (dir_ / "s").string() + " --duration 1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("fake:pattern,busy: cannot set the format (VIDIOC_S_FMT): the camera is busy"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "s"));
  const auto bad = Hanimcap("record fake:pattern,unplugat=3 --out " + (dir_ / "t").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("unplugat"), std::string::npos) << bad.output;
}

TEST_F(RecordCli, LiveSolvesWhileRecordingAndWritesTheMotionBesideTheFrames) {
  const std::string out = (dir_ / "s").string();
  const auto r =
      Hanimcap("live " + Fake("cam0") + " " + Fake("cam1") + " " + Fake("cam2") + " --rig " + kWalk3 +
               "/truth/rig.yaml --subject " + kWalk3 + "/truth/subject.yaml --out " + out + " --duration 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  capture::SessionReader session(out);
  EXPECT_EQ(session.cameras().size(), 3u);
  EXPECT_EQ(session.manifest().rig, "rig.yaml");  // copied in, so that `hanimcap solve` runs on it again
  const nlohmann::json stats = ReadJson(dir_ / "s" / "live" / "stats.json");
  // With every frame detected in time, the instants are solved as offline (0.13-0.16 px measured,
  // the true rig and subject); a few at the start have too few tags (bridged). A machine too slow
  // to detect every frame (a sanitizer build, a loaded CI runner) skips frames for the solve, and
  // tracking over the gaps is worse (measured under three busy loops: 126 of 272 frames skipped,
  // 0.38 px): then only the solver's own bound holds, under the RMS at which it declares a frame
  // lost.
  EXPECT_GE(stats["instants"].get<int>(), stats["skipped"].get<int>() == 0 ? 29 : 10);
  if (stats["skipped"].get<int>() == 0) {
    EXPECT_GE(stats["solved"].get<int>(), stats["instants"].get<int>() - 6);
    EXPECT_LT(stats["rms_px"].get<double>(), 0.3);
  } else {
    EXPECT_GE(stats["solved"].get<int>(), stats["instants"].get<int>() / 2);
    EXPECT_LT(stats["rms_px"].get<double>(), solve::MotionSolveOptions{}.lost_rms_px);
  }
  std::ifstream motion(dir_ / "s" / "live" / "motion.json");
  const nlohmann::json m = nlohmann::json::parse(motion);
  EXPECT_EQ(m["frames"].size(), stats["instants"].get<size_t>());
  EXPECT_TRUE(std::filesystem::exists(dir_ / "s" / "live" / "motion.bvh"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "s" / "live" / "motion.x3d"));
  const auto again = Hanimcap("solve " + out + " --subject " + kWalk3 + "/truth/subject.yaml --out " +
                              (dir_ / "again.json").string() + " --quiet");
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

TEST_F(RecordCli, DevicesListsFormatsSizesRatesAndControls) {
  const auto r = Hanimcap("devices fake:pattern", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("MJPG (Motion-JPEG)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1280x720 at 30, 15 fps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Exposure Time, Absolute"), std::string::npos) << r.output;
  const auto j = Hanimcap("devices fake:pattern --json", false);
  ASSERT_EQ(j.exit_code, 0);
  const nlohmann::json d = nlohmann::json::parse(j.output);
  EXPECT_EQ(d[0]["formats"][0]["fourcc"], "MJPG");
  const auto missing = Hanimcap("devices /dev/video97");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("/dev/video97: cannot open: no such device"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace hanimcap
