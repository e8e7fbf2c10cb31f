// Video files as a FrameSource: frames, sizes and container timestamps as written, MJPEG packets
// passed through byte for byte, other codecs re-encoded at a cost measured on tag corners, and a
// message that says what to do for a file that is not a video.
#include "capture/video_file_source.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/clock_alignment.h"
#include "capture/tag_detector.h"
#include "tests/capture/tag_test_util.h"
#include "tests/option_check_util.h"
#include "tests/test_util.h"

namespace hanimcap::capture {
namespace {

constexpr double kFps = 10;

// 640x480 at 1.6 m: the upper body with tags of 16-35 px (as tag_detector_test.cc).
calib::RigCamera SmallCamera() { return tag_test::Camera(640, 480, 600, {0.3, 1.2, 1.6}, {0, 1.0, 0}); }

// Six frames of walking, rendered once for every test (the costly part, ~0.5 s).
const std::vector<tag_test::RenderedFrame>& Rendered() {
  static const std::vector<tag_test::RenderedFrame> frames = [] {
    tag_test::Scene scene(SmallCamera());
    std::vector<tag_test::RenderedFrame> out;
    for (int k = 0; k < 6; ++k) out.push_back(scene.Render({tag_test::MotionPose("walk", 3 * k)}));
    return out;
  }();
  return frames;
}

struct Container {
  const char* file;
  const char* fourcc;
  bool passthrough;  // MJPEG: the packets become the payloads
  int64_t tick_ns;   // the container's time resolution: AVI and MP4 count frames, Matroska whole ms
};

const Container kAvi{"mjpg.avi", "MJPG", true, 1};
const Container kMp4{"mp4v.mp4", "mp4v", false, 1};
const Container kMkv{"mjpg.mkv", "MJPG", true, 1'000'000};
const Container kH264{"h264.mp4", "avc1", false, 1};

class VideoFileSourceTest : public test_util::TempDirTest {
 protected:
  // Writes the rendered frames (from `first` on) with OpenCV's FFmpeg backend; skips the test when
  // this machine's OpenCV cannot write the codec in the container.
  std::string Write(const Container& c, size_t first = 0, size_t count = 6) {
    const std::string path = (dir_ / c.file).string();
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c.fourcc[0], c.fourcc[1], c.fourcc[2], c.fourcc[3]),
                      kFps, {640, 480}, false);
    if (!w.isOpened()) return {};
    for (size_t k = first; k < first + count; ++k) w.write(Rendered()[k % Rendered().size()].gray);
    w.release();
    return path;
  }

  static std::vector<Frame> ReadAll(VideoFileSource& source) {
    std::vector<Frame> frames;
    while (std::optional<Frame> f = source.Next()) frames.push_back(std::move(*f));
    return frames;
  }
};

// The error of the gray frames after the trip through the video and the import, against what was
// rendered: DN, mean absolute.
double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::mean(d)[0];
}

TEST_F(VideoFileSourceTest, ConstantRateFilesKeepFramesSizesAndTimestamps) {
  for (const Container& c : {kAvi, kMp4, kMkv}) {
    SCOPED_TRACE(c.file);
    const std::string path = Write(c);
    if (path.empty()) {
      ADD_FAILURE() << "this OpenCV cannot write " << c.fourcc << " in " << c.file;
      continue;
    }
    const double offset_s = -0.25;
    VideoFileSource source({{path, "", offset_s}});
    ASSERT_EQ(source.cameras().size(), 1u);
    const CameraInfo& cam = source.cameras()[0];
    EXPECT_EQ(cam.name, "cam0");
    EXPECT_EQ(cam.width, 640);
    EXPECT_EQ(cam.height, 480);
    EXPECT_EQ(cam.fps, kFps);
    EXPECT_EQ(cam.format, PixelFormat::kMjpeg);
    EXPECT_EQ(cam.device, path);
    EXPECT_EQ(source.stats(0).passthrough, c.passthrough);

    const std::vector<Frame> frames = ReadAll(source);
    ASSERT_EQ(frames.size(), 6u);
    ClockAlignment clocks(1);
    for (size_t i = 0; i < frames.size(); ++i) {
      const Frame& f = frames[i];
      EXPECT_EQ(f.seq, i);
      EXPECT_EQ(f.host_t_ns, 0);
      EXPECT_EQ(f.flags, uint32_t(kFlagKeyframe));
      // Frame i at i/fps from the container, exactly where it counts frames; Matroska stores whole
      // milliseconds (100 ms here, so exact too, but not at 15 or 30 fps).
      const int64_t expected = std::llround(i * 1e9 / kFps) + std::llround(offset_s * 1e9);
      EXPECT_NEAR(f.t_ns, expected, c.tick_ns / 2) << i;
      ASSERT_EQ(f.gray.rows, 480);
      ASSERT_EQ(f.gray.cols, 640);
      // Against the rendered frame, mean absolute (measured, over the 6 frames): MJPEG in AVI or
      // Matroska (FFmpeg's encoder at OpenCV's default quality) 1.07-1.31 DN, mp4v 1.48-1.59 DN;
      // mostly the render's read noise (sigma 2 DN), which the codecs partly smooth away.
      EXPECT_LT(MeanAbsDiff(f.gray, Rendered()[i].gray), 2.0) << i;
      clocks.Add(0, f);
    }
    // No host timestamps: the clock alignment leaves the file's clock (and its offset) alone.
    EXPECT_EQ(clocks.Shifts(), std::vector<int64_t>{0});
    EXPECT_EQ(source.stats(0).extrapolated, 0u);
  }
}

TEST_F(VideoFileSourceTest, MjpegPacketsPassThroughByteForByte) {
  const std::string path = Write(kAvi);
  ASSERT_FALSE(path.empty());
  std::ifstream in(path, std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  VideoFileSource source({{path, "", 0}});
  ASSERT_TRUE(source.stats(0).passthrough);
  EXPECT_EQ(source.stats(0).codec, "MJPG");
  // Each payload is a whole JPEG that stands in the AVI as it is, after the one before.
  size_t at = 0;
  for (const Frame& f : ReadAll(source)) {
    ASSERT_GE(f.data.size(), 4u);
    EXPECT_EQ(f.data[0], 0xFF);
    EXPECT_EQ(f.data[1], 0xD8);
    const size_t found = file.find(std::string(f.data.begin(), f.data.end()), at);
    ASSERT_NE(found, std::string::npos) << "frame " << f.seq << " is not in the file as it is";
    at = found + f.data.size();
  }
}

// Re-encoding a decoded frame as JPEG at quality 95 moves tag corners against the decoded frame
// itself by (measured) RMS 0.013 px, max 0.047 px over 6 frames and 284 corners; a payload is
// 47 KB against 307 KB raw. The video codec's own loss is not in this (it is against the render's).
TEST_F(VideoFileSourceTest, ReencodingMovesCornersByHundredthsOfAPixel) {
  const std::string path = Write(kMp4);
  ASSERT_FALSE(path.empty());
  VideoFileSource source({{path, "", 0}});
  ASSERT_FALSE(source.stats(0).passthrough);
  EXPECT_EQ(source.stats(0).codec, "mp4v");
  cv::VideoCapture decoded(path, cv::CAP_FFMPEG);
  TagDetector detector;
  double sum_sq = 0, max_error = 0;
  int corners = 0;
  size_t bytes = 0, frames = 0;
  for (const Frame& f : ReadAll(source)) {
    cv::Mat bgr, gray;
    ASSERT_TRUE(decoded.read(bgr));
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    FrameDetections original, imported;
    detector.Detect(gray, &original);
    detector.Detect(f.gray, &imported);
    for (const TagObservation& o : original.tags) {
      const auto it = std::find_if(imported.tags.begin(), imported.tags.end(),
                                   [&](const TagObservation& t) { return t.id == o.id; });
      ASSERT_NE(it, imported.tags.end()) << "tag " << o.id << " lost in frame " << f.seq;
      for (int k = 0; k < 4; ++k) {
        const double e = (it->corners[k] - o.corners[k]).norm();
        sum_sq += e * e;
        max_error = std::max(max_error, e);
        ++corners;
      }
    }
    bytes += f.data.size();
    ++frames;
  }
  const double rms = std::sqrt(sum_sq / std::max(corners, 1));
  std::printf("re-encoded at q95: %d corners, RMS %.4f px, max %.4f px; %.1f KB per frame (raw %.1f KB)\n", corners,
              rms, max_error, bytes / 1e3 / frames, 640 * 480 / 1e3);
  EXPECT_GT(corners, 40);
  EXPECT_LT(rms, 0.02);
  EXPECT_LT(max_error, 0.1);
  EXPECT_LT(bytes / frames, 640u * 480u / 2);
}

TEST_F(VideoFileSourceTest, CamerasMergeByTimestampWithTheirOffsets) {
  // cam1's file starts two frames later (it was started later): with its offset the two agree.
  const std::string a = Write(kAvi, 0, 6);
  const std::string b = Write(kMp4, 2, 4);
  ASSERT_FALSE(a.empty() || b.empty());
  VideoFileSource source({{a, "left", 0}, {b, "right", 2 / kFps}});
  EXPECT_EQ(source.cameras()[0].name, "left");
  EXPECT_EQ(source.cameras()[1].name, "right");
  const std::vector<Frame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 10u);
  for (size_t k = 1; k < frames.size(); ++k) {
    const bool ordered = frames[k - 1].t_ns < frames[k].t_ns ||
                         (frames[k - 1].t_ns == frames[k].t_ns && frames[k - 1].camera < frames[k].camera);
    EXPECT_TRUE(ordered) << k;
  }
  // The same instant from both files: the first frame of cam1 is cam0's third.
  EXPECT_EQ(frames[0].camera, 0);
  EXPECT_EQ(frames[2].camera, 0);
  EXPECT_EQ(frames[2].seq, 2u);
  EXPECT_EQ(frames[3].camera, 1);
  EXPECT_EQ(frames[3].seq, 0u);
  EXPECT_EQ(frames[3].t_ns, frames[2].t_ns);
}

// OpenCV 4.6 gives the frames that an H.264 decoder hands out after the last packet no timestamp
// (measured: the last 2 of 12, libx264's B-frame delay): they are placed 1/fps after the one before.
TEST_F(VideoFileSourceTest, FramesWithoutTimestampsFollowAtTheFrameRate) {
  const std::string path = Write(kH264, 0, 12);
  if (path.empty()) GTEST_SKIP() << "this OpenCV's FFmpeg cannot write H.264 (avc1) in MP4";
  VideoFileSource source({{path, "", 0}});
  const std::vector<Frame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_EQ(source.cameras()[0].fps, kFps);
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_NEAR(frames[i].t_ns, std::llround(i * 1e9 / kFps), 10) << i;
  std::printf("H.264: %llu of 12 frames without a timestamp\n",
              static_cast<unsigned long long>(source.stats(0).extrapolated));
  EXPECT_LT(source.stats(0).extrapolated, 6u);
}

TEST_F(VideoFileSourceTest, WhatIsNotAVideoIsRefusedWithAMessage) {
  auto message = [](const std::vector<VideoFile>& files) -> std::string {
    try {
      VideoFileSource source(files);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "no exception";
  };
  const std::string missing = (dir_ / "none.mp4").string();
  EXPECT_EQ(message({{missing, "", 0}}), "video file " + missing + " not found");
  EXPECT_NE(message({{dir_.string(), "", 0}}).find("is a folder, not a video file"), std::string::npos);
  const std::string text = (dir_ / "notes.mp4").string();
  std::ofstream(text) << "not a video\n";
  std::string m = message({{text, "", 0}});
  EXPECT_NE(m.find("cannot read " + text + " as a video"), std::string::npos) << m;
  EXPECT_NE(m.find("ffmpeg -i " + text), std::string::npos) << m;
  const std::string empty = (dir_ / "empty.avi").string();
  std::ofstream{empty};
  m = message({{empty, "", 0}});
  EXPECT_NE(m.find(empty), std::string::npos) << m;
  const std::string a = Write(kAvi, 0, 2);
  m = message({{a, "x", 0}, {a, "x", 0}});
  EXPECT_NE(m.find("two video files are named x"), std::string::npos) << m;
}

TEST(VideoFileSourceOptionsCheck, RefusesAJpegQualityOutside1To100ByName) {
  using test_util::CheckMessage;
  VideoFileSourceOptions options;
  EXPECT_EQ(CheckMessage(options), "");
  options.jpeg_quality = 0;
  EXPECT_EQ(CheckMessage(options), "VideoFileSourceOptions::jpeg_quality = 0: must be 1-100");
  options.jpeg_quality = 101;
  EXPECT_EQ(CheckMessage(options), "VideoFileSourceOptions::jpeg_quality = 101: must be 1-100");
  options.jpeg_quality = 1;
  EXPECT_EQ(CheckMessage(options), "");
  options.jpeg_quality = 100;
  EXPECT_EQ(CheckMessage(options), "");
  options.jpeg_quality = -5;
  VideoFile file;
  file.path = "any.mp4";  // checked before any file is opened
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { VideoFileSource source({file}, options); }),
            "VideoFileSourceOptions::jpeg_quality = -5: must be 1-100");
}

}  // namespace
}  // namespace hanimcap::capture
