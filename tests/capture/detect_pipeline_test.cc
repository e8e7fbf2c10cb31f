// DetectSession: threads per camera, results in the session's order and identical to a plain
// single-threaded loop; undecodable frames reported, not thrown; failures reach the caller.
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/rig.h"
#include "capture/detect_pipeline.h"
#include "capture/gray_decoder.h"
#include "capture/session_writer.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "hanim/skeleton.h"
#include "synth/session_render.h"
#include "synth/subject_variation.h"
#include "tests/capture/session_test_util.h"
#include "tests/option_check_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

struct Delivered {
  int camera = 0;
  uint64_t seq = 0;
  std::string line;  // the detections as tags.jsonl writes them: every field compared at once
  bool operator==(const Delivered&) const = default;
};

void PrintTo(const Delivered& d, std::ostream* os) { *os << "cam" << d.camera << " seq " << d.seq << ": " << d.line; }

class DetectPipeline : public TempDirTest {
 protected:
  static constexpr int kCameras = 4;
  static constexpr int kFrames = 6;

  // Four cameras of the studio rig, cropped to their central 640x360 (full-size tags, a quarter of
  // the pixels), walking at 10 fps: the clock offsets interleave the cameras' frames in varying order.
  static void SetUpTestSuite() {
    session_ =
        new fs::path(fs::temp_directory_path() / ("hanimcap_" + std::to_string(::getpid()) + "_detect_pipeline"));
    fs::remove_all(*session_);
    calib::Rig rig = calib::ReadRig(std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/studio4.yaml");
    ASSERT_EQ(rig.cameras.size(), size_t(kCameras));
    for (calib::RigCamera& c : rig.cameras) {
      c.camera.width = 640;
      c.camera.height = 360;
      c.camera.intrinsics[2] -= 320;
      c.camera.intrinsics[3] -= 180;
    }
    const hanim::MarkerSet markers = hanim::DefaultMarkerSet();
    const hanim::Motion motion = hanim::BuiltinMotion("walk", hanim::Skeleton::Build(1), 1, 10);
    const hanim::Subject subject = synth::NominalSubject(markers, motion.loa, motion.table);
    synth::SessionRenderOptions options;
    options.fps = 10;
    options.frames = kFrames;
    options.timing.drop_probability = 0;
    options.seed = 3;
    synth::RenderSession(session_->string(), motion, rig, markers, subject, options);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*session_);
    delete session_;
  }

  static DetectPipelineOptions Options(int depth) {
    DetectPipelineOptions o;
    o.queue_depth = depth;
    return o;
  }

  static std::vector<Delivered> RunPipeline(const std::string& folder, const DetectPipelineOptions& options,
                                            DetectPipelineStats* stats = nullptr) {
    SessionReaderOptions ro;
    ro.decode = false;
    SessionReader reader(folder, ro);
    std::vector<Delivered> out;
    int last_done = 0;
    const DetectPipelineStats s = DetectSession(
        reader, options,
        [&](const FrameDetections& d, const Frame& f) {
          EXPECT_EQ(d.camera, f.camera);
          EXPECT_EQ(d.seq, f.seq);
          EXPECT_FALSE(f.data.empty());
          EXPECT_EQ(f.gray.empty(), !options.keep_gray || !d.decoded);
          out.push_back({d.camera, d.seq, DetectionsToJsonLine(d, reader.cameras()[d.camera].name)});
        },
        [&](int done, int total) {
          EXPECT_EQ(done, last_done + 1);
          EXPECT_LE(done, total);
          last_done = done;
        });
    if (stats) *stats = s;
    return out;
  }

  // What the pipeline must equal: one loop, one decoder, a tracker per camera.
  static std::vector<Delivered> RunSerial(const std::string& folder, const TagTrackerOptions& options) {
    SessionReaderOptions ro;
    ro.decode = false;
    SessionReader reader(folder, ro);
    GrayDecoder decoder;
    std::vector<std::unique_ptr<TagTracker>> trackers;
    for (size_t c = 0; c < reader.cameras().size(); ++c) trackers.push_back(std::make_unique<TagTracker>(options));
    std::vector<Delivered> out;
    while (std::optional<Frame> f = reader.Next()) {
      const CameraInfo& info = reader.cameras()[f->camera];
      std::string error;
      if (!decoder.Decode(f->data.data(), f->data.size(), info.format, info.width, info.height, &f->gray, &error))
        continue;
      out.push_back({f->camera, f->seq, DetectionsToJsonLine(trackers[f->camera]->Process(*f), info.name)});
    }
    return out;
  }

  static fs::path* session_;
};

fs::path* DetectPipeline::session_ = nullptr;

TEST_F(DetectPipeline, SessionOrderAndResultsOfASerialRun) {
  const std::vector<Delivered> serial = RunSerial(session_->string(), {});
  ASSERT_EQ(serial.size(), size_t(kCameras * kFrames));
  // The cameras' frames interleave (not camera by camera), so order really is at stake.
  int switches = 0;
  for (size_t i = 1; i < serial.size(); ++i) switches += serial[i].camera != serial[i - 1].camera;
  EXPECT_GT(switches, kFrames);

  for (int depth : {1, 2, 8}) {
    SCOPED_TRACE("queue depth " + std::to_string(depth));
    DetectPipelineStats stats;
    DetectPipelineOptions options = Options(depth);
    options.keep_gray = depth == 2;
    EXPECT_EQ(RunPipeline(session_->string(), options, &stats), serial);
    EXPECT_EQ(stats.frames, kCameras * kFrames);
    EXPECT_EQ(stats.undecodable, 0);
    EXPECT_GT(stats.observations, kCameras * kFrames * 3);  // the walk shows several tags to every camera
    ASSERT_EQ(stats.per_camera.size(), size_t(kCameras));
    for (const TagTrackerStats& t : stats.per_camera) EXPECT_EQ(t.frames, kFrames);
    EXPECT_GT(stats.seconds, 0);
  }
}

TEST_F(DetectPipeline, FullSearchEveryFrameToo) {
  TagTrackerOptions tracker;
  tracker.tracking = false;
  DetectPipelineOptions options = Options(3);
  options.tracker = tracker;
  EXPECT_EQ(RunPipeline(session_->string(), options), RunSerial(session_->string(), tracker));
}

// A copy of the session in which two frames are broken JPEGs with intact records (as a camera
// sends them) and one record's bytes are corrupt on disk.
TEST_F(DetectPipeline, UndecodableFramesAreReportedAndSkipped) {
  const std::vector<Delivered> good = RunPipeline(session_->string(), Options(2));
  const fs::path damaged = dir_ / "damaged";
  {
    SessionReaderOptions ro;
    ro.decode = false;
    SessionReader reader(session_->string(), ro);
    SessionManifest manifest = reader.manifest();
    SessionWriter writer(damaged.string(), manifest);
    while (std::optional<Frame> f = reader.Next()) {
      if (f->camera == 1 && f->seq == 2) f->data.resize(f->data.size() / 2);  // truncated
      if (f->camera == 3 && f->seq == 4)
        for (size_t i = f->data.size() / 3; i < f->data.size() / 3 + 64; ++i) f->data[i] = 0xA5;  // garbage scan data
      ASSERT_TRUE(writer.Append(f->camera, *f)) << writer.error();
    }
    ASSERT_TRUE(writer.Close()) << writer.error();
  }
  {
    SessionReader reader(damaged.string());
    const fs::path cam2 = reader.file_path(2);
    std::vector<uint8_t> bytes = ReadBytes(cam2);
    bytes[reader.records(2)[3].offset + kRecordHeaderSize + 100] ^= 0x40;  // checksum mismatch: the reader drops it
    WriteBytes(cam2, bytes);
  }

  DetectPipelineStats stats;
  const std::vector<Delivered> got = RunPipeline(damaged.string(), Options(2), &stats);
  EXPECT_EQ(stats.frames, kCameras * kFrames - 1);
  EXPECT_EQ(stats.undecodable, 2);
  // Every frame but the corrupt record, in the same order; the broken JPEGs flagged.
  ASSERT_EQ(got.size(), good.size() - 1);
  std::vector<Delivered> decoded;
  for (size_t i = 0, j = 0; i < got.size(); ++i, ++j) {
    if (good[j].camera == 2 && good[j].seq == 3) ++j;
    SCOPED_TRACE(got[i].line);
    EXPECT_EQ(got[i].camera, good[j].camera);
    EXPECT_EQ(got[i].seq, good[j].seq);
    const bool broken = (got[i].camera == 1 && got[i].seq == 2) || (got[i].camera == 3 && got[i].seq == 4);
    EXPECT_EQ(got[i].line.find("\"decoded\":false,\"error\":\"JPEG") != std::string::npos, broken)
        << "flagged exactly when broken";
    if (broken) {
      EXPECT_NE(got[i].line.find("\"tags\":[]"), std::string::npos);
    } else {
      decoded.push_back(got[i]);
    }
  }
  // The rest is what a serial run that skips the broken frames finds (a camera's tracks outlive
  // its broken frame as they outlive a dropped one).
  EXPECT_EQ(decoded, RunSerial(damaged.string(), {}));
}

TEST_F(DetectPipeline, SinkAndWorkerFailuresReachTheCaller) {
  SessionReaderOptions ro;
  ro.decode = false;
  {
    SessionReader reader(session_->string(), ro);
    int calls = 0;
    EXPECT_THROW(
        {
          try {
            DetectSession(reader, Options(1), [&](const FrameDetections&, const Frame&) {
              if (++calls == 5) throw std::runtime_error("sink full");
            });
          } catch (const std::runtime_error& e) {
            EXPECT_STREQ(e.what(), "sink full");
            throw;
          }
        },
        std::runtime_error);
    EXPECT_EQ(calls, 5);
  }
  {
    SessionReader reader(session_->string(), ro);
    DetectPipelineOptions options = Options(2);
    options.tracker.detector.family = "tag99h99";  // the options' check refuses it
    EXPECT_THROW(DetectSession(reader, options, [](const FrameDetections&, const Frame&) {}), std::invalid_argument);
  }
  {
    // A worker that fails: the lens throws in every camera's corner refinement.
    SessionReader reader(session_->string(), ro);
    DetectPipelineOptions options = Options(2);
    LensUndistortion failing;
    failing.undistort = [](const Eigen::Vector2d&, Eigen::Vector2d*) -> bool {
      throw std::runtime_error("lens failed");
    };
    failing.distort = [](const Eigen::Vector2d&, Eigen::Vector2d*) { return false; };
    options.lens.assign(kCameras, failing);
    try {
      DetectSession(reader, options, [](const FrameDetections&, const Frame&) {});
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "lens failed");
    }
  }
}

TEST(DetectPipelineOptionsCheck, RefusesTheTrackersBadValuesByName) {
  using test_util::CheckMessage;
  EXPECT_EQ(CheckMessage(DetectPipelineOptions{}), "");
  DetectPipelineOptions options;
  options.tracker.full_search_every = 0;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::full_search_every = 0: must be at least 1");
  options = {};
  options.tracker.detector.family = "tag99h99";
  EXPECT_EQ(CheckMessage(options), "TagDetectorOptions::family = tag99h99: must be one of tag36h11, tagStandard41h12");
  options = {};
  options.queue_depth = 0;  // taken as 1
  EXPECT_EQ(CheckMessage(options), "");
}

TEST_F(DetectPipeline, DetectSessionNamesTheBadFieldBeforeReading) {
  SessionReaderOptions ro;
  ro.decode = false;
  SessionReader reader(session_->string(), ro);
  DetectPipelineOptions options = Options(2);
  options.tracker.lost_after = 0;
  int calls = 0;
  EXPECT_EQ(test_util::InvalidArgumentMessage(
                [&] { DetectSession(reader, options, [&](const FrameDetections&, const Frame&) { ++calls; }); }),
            "TagTrackerOptions::lost_after = 0: must be at least 1");
  EXPECT_EQ(calls, 0);
  // Nothing was read: the reader still starts at the first frame.
  SessionReader fresh(session_->string(), ro);
  const std::optional<Frame> first = reader.Next(), expected = fresh.Next();
  ASSERT_TRUE(first && expected);
  EXPECT_EQ(first->camera, expected->camera);
  EXPECT_EQ(first->seq, expected->seq);
}

}  // namespace
}  // namespace hanimcap::capture
