// Writing a session and reading it back gives the very bytes, timestamps and flags that went in.
#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/session_reader.h"
#include "capture/session_writer.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

class SessionRoundTrip : public TempDirTest {
 protected:
  SessionManifest TwoCameras() {
    return Manifest({Camera("cam0", 64, 48, PixelFormat::kGray8), Camera("cam1", 80, 60, PixelFormat::kMjpeg)});
  }
};

TEST_F(SessionRoundTrip, BytesTimestampsAndFlagsComeBackExactly) {
  const SessionManifest m = TwoCameras();
  WriteSession(dir_ / "s", m, 12);
  SessionReader reader((dir_ / "s").string());
  ASSERT_EQ(reader.cameras().size(), 2u);
  EXPECT_TRUE(reader.damage().empty());
  for (int c = 0; c < 2; ++c) {
    const CameraInfo& info = reader.cameras()[c];
    EXPECT_EQ(info.name, m.cameras[c].info.name);
    EXPECT_EQ(info.width, m.cameras[c].info.width);
    EXPECT_EQ(info.height, m.cameras[c].info.height);
    EXPECT_EQ(info.format, m.cameras[c].info.format);
    EXPECT_EQ(info.fps, 30);
    EXPECT_EQ(info.device, "synthetic");
    ASSERT_EQ(reader.num_frames(c), 12u);
    for (size_t i = 0; i < 12; ++i) {
      const Frame want = MakeFrame(c, i, info);
      const Frame got = reader.ReadFrame(c, i);
      EXPECT_EQ(got.camera, c);
      EXPECT_EQ(got.seq, want.seq);
      EXPECT_EQ(got.t_ns, want.t_ns);
      EXPECT_EQ(got.host_t_ns, want.host_t_ns);
      EXPECT_EQ(got.flags, want.flags);
      EXPECT_EQ(got.data, want.data) << "camera " << c << " frame " << i;
      ASSERT_FALSE(got.gray.empty());
      if (info.format == PixelFormat::kGray8) {
        EXPECT_EQ(MaxAbsDiff(got.gray, Pattern(c, i, info.width, info.height)), 0);
      } else {
        // libjpeg-turbo's gray output equals OpenCV's own decoding of the same bytes.
        EXPECT_EQ(MaxAbsDiff(got.gray, cv::imdecode(want.data, cv::IMREAD_GRAYSCALE)), 0);
      }
    }
  }
}

TEST_F(SessionRoundTrip, ColourJpegDecodesToItsLuma) {
  // Webcams send colour (YUV 4:2:2) MJPEG; the reader decodes straight to gray.
  SessionManifest m = Manifest({Camera("cam0", 96, 64, PixelFormat::kMjpeg)});
  Frame f = MakeFrame(0, 0, m.cameras[0].info);
  cv::Mat colour;
  cv::merge(std::vector<cv::Mat>{Pattern(0, 0, 96, 64), Pattern(0, 5, 96, 64), Pattern(0, 9, 96, 64)}, colour);
  cv::imencode(".jpg", colour, f.data, {cv::IMWRITE_JPEG_QUALITY, 85});
  {
    SessionWriter w((dir_ / "s").string(), m);
    ASSERT_TRUE(w.Append(0, f));
  }
  SessionReader reader((dir_ / "s").string());
  const Frame got = reader.ReadFrame(0, 0);
  EXPECT_EQ(got.data, f.data);
  EXPECT_LE(MaxAbsDiff(got.gray, cv::imdecode(f.data, cv::IMREAD_GRAYSCALE)), 1);
}

TEST_F(SessionRoundTrip, SameFramesGiveTheSameFileBytes) {
  const SessionManifest m = TwoCameras();
  WriteSession(dir_ / "a", m, 5);
  WriteSession(dir_ / "b", m, 5);
  for (const char* f : {"session.json", "cam0.frames", "cam1.frames"})
    EXPECT_EQ(ReadBytes(dir_ / "a" / f), ReadBytes(dir_ / "b" / f)) << f;
}

TEST_F(SessionRoundTrip, NextMergesCamerasByDeviceTime) {
  const SessionManifest m = TwoCameras();
  WriteSession(dir_ / "s", m, 6);
  SessionReader reader((dir_ / "s").string());
  int64_t last = INT64_MIN;
  std::vector<int> per_camera(2, 0);
  int n = 0;
  while (auto f = reader.Next()) {
    EXPECT_GE(f->t_ns, last);
    last = f->t_ns;
    EXPECT_EQ(f->seq, uint64_t(per_camera[f->camera]++));  // each camera in file order
    EXPECT_FALSE(f->gray.empty());
    ++n;
  }
  EXPECT_EQ(n, 12);
  reader.Rewind();
  ASSERT_TRUE(reader.Next().has_value());
}

TEST_F(SessionRoundTrip, ManifestAndFileLayoutAreAsDocumented) {
  SessionManifest m = TwoCameras();
  m.rig = "rig.yaml";
  m.truth = "truth/";
  WriteSession(dir_ / "s", m, 2);
  const auto j = nlohmann::json::parse(ReadBytes(dir_ / "s" / "session.json"));
  EXPECT_EQ(j["format"], "hanimcap-session");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["created"], "2024-01-01T00:00:00Z");
  EXPECT_EQ(j["rig"], "rig.yaml");
  EXPECT_EQ(j["truth"], "truth/");
  EXPECT_FALSE(j.contains("markers"));
  EXPECT_EQ(j["cameras"][1]["file"], "cam1.frames");
  EXPECT_EQ(j["cameras"][1]["pixel_format"], "MJPG");
  EXPECT_EQ(j["cameras"][0]["pixel_format"], "GREY");

  // cam0.frames: 36 + 4 bytes of file header ("cam0"), then record 0's header, then 64*48 bytes.
  const std::vector<uint8_t> bytes = ReadBytes(dir_ / "s" / "cam0.frames");
  ASSERT_EQ(bytes.size(), 40 + 2 * (48 + 64 * 48u));
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "HCFRAMES");
  EXPECT_EQ(std::string(bytes.begin() + 16, bytes.begin() + 20), "GREY");
  EXPECT_EQ(std::string(bytes.begin() + 32, bytes.begin() + 36), "cam0");
  const uint8_t* r = bytes.data() + 40 + 48 + 64 * 48;  // record 1
  EXPECT_EQ(std::string(r, r + 4), "HREC");
  EXPECT_EQ(r[4], 48);
  EXPECT_EQ(r[8], 1);  // seq 1, little-endian
  int64_t t = 0;
  for (int i = 7; i >= 0; --i) t = t << 8 | r[16 + i];
  EXPECT_EQ(t, MakeFrame(0, 1, m.cameras[0].info).t_ns);
  uint32_t size = 0;
  for (int i = 3; i >= 0; --i) size = size << 8 | r[36 + i];
  EXPECT_EQ(size, 64u * 48u);

  SessionReader reader((dir_ / "s").string());
  EXPECT_EQ(reader.manifest().rig, "rig.yaml");
  EXPECT_EQ(reader.manifest().truth, "truth/");
  EXPECT_EQ(reader.manifest().created_by, "hanimcap capture tests");
  EXPECT_EQ(reader.records(0)[1].offset, 40u + 48 + 64 * 48);
}

TEST_F(SessionRoundTrip, EmptyPayloadsAndReaderFlagsAreNotRecorded) {
  SessionManifest m = Manifest({Camera("cam0", 16, 16, PixelFormat::kMjpeg)});
  {
    SessionWriter w((dir_ / "s").string(), m);
    Frame f;
    f.seq = 4;
    f.flags = kFlagError | kFlagDecodeError | kFlagCrcError;  // reader-only bits are dropped
    ASSERT_TRUE(w.Append(0, f));
    EXPECT_EQ(w.frames_written(0), 1u);
  }
  SessionReader reader((dir_ / "s").string());
  ASSERT_EQ(reader.num_frames(0), 1u);
  EXPECT_EQ(reader.records(0)[0].flags, uint32_t(kFlagError));
  const Frame f = reader.ReadFrame(0, 0);
  EXPECT_TRUE(f.data.empty());
  EXPECT_TRUE(f.flags & kFlagDecodeError);  // an empty "JPEG" does not decode; reported, no crash
  ASSERT_EQ(reader.decode_failures().size(), 1u);
}

TEST_F(SessionRoundTrip, WriterDefaultsAndRefusals) {
  SessionManifest m =
      Manifest({Camera("left cam", 8, 8, PixelFormat::kGray8), Camera("right", 8, 8, PixelFormat::kGray8)});
  m.created.clear();
  {
    SessionWriter w((dir_ / "nested" / "s").string(), m);
    EXPECT_EQ(w.manifest().cameras[0].file, "cam0.frames");  // not a plain name: by index
    EXPECT_EQ(w.manifest().cameras[1].file, "right.frames");
    EXPECT_EQ(w.manifest().created.size(), 20u);  // YYYY-MM-DDTHH:MM:SSZ
    EXPECT_THROW((void)w.Append(2, Frame{}), std::invalid_argument);
    Frame wrong;
    wrong.data.resize(10);
    EXPECT_THROW((void)w.Append(0, wrong), std::invalid_argument);
    EXPECT_TRUE(w.Close());
    Frame ok;
    ok.data.resize(64);
    EXPECT_FALSE(w.Append(0, ok));  // closed
  }
  // An existing session is never overwritten.
  try {
    SessionWriter again((dir_ / "nested" / "s").string(), m);
    FAIL() << "expected SessionError";
  } catch (const SessionError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a session"), std::string::npos) << e.what();
  }
  SessionManifest dup = Manifest({Camera("a", 8, 8, PixelFormat::kGray8), Camera("a", 8, 8, PixelFormat::kGray8)});
  EXPECT_THROW(SessionWriter((dir_ / "dup").string(), dup), SessionError);
  EXPECT_THROW(SessionWriter((dir_ / "none").string(), Manifest({})), SessionError);
}

TEST_F(SessionRoundTrip, ReadFrameOutOfRangeSaysWhatExists) {
  WriteSession(dir_ / "s", TwoCameras(), 3);
  SessionReader reader((dir_ / "s").string());
  try {
    reader.ReadFrame(1, 3);
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("cam1 has 3 frames (0-2)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(reader.ReadFrame(2, 0), std::out_of_range);
  EXPECT_EQ(reader.FindCamera("cam1"), 1);
  EXPECT_EQ(reader.FindCamera("cam9"), -1);
}

TEST_F(SessionRoundTrip, HeaderOnlyOpeningGivesTheSameFrames) {
  WriteSession(dir_ / "s", TwoCameras(), 4);
  SessionReaderOptions options;
  options.verify_payloads = false;
  options.decode = false;
  SessionReader reader((dir_ / "s").string(), options);
  int n = 0;
  while (auto f = reader.Next()) {
    EXPECT_TRUE(f->gray.empty());
    EXPECT_EQ(f->data, MakeFrame(f->camera, f->seq, reader.cameras()[f->camera]).data);
    ++n;
  }
  EXPECT_EQ(n, 8);
  EXPECT_TRUE(reader.damage().empty());
}

}  // namespace
}  // namespace hanimcap::capture
