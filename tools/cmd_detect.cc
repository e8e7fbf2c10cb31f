// hanimcap detect SESSION: the AprilTags in every frame of a session, as tags.jsonl (one line per
// frame, capture/tag_observation.h), with an optional overlay video per camera to look at.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/detect_pipeline.h"
#include "capture/tag_detector.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "util/text_file.h"

namespace hanimcap::cli {
namespace {

namespace fs = std::filesystem;

// BGR
const cv::Scalar kDetected(0, 220, 0);   // found by a full or region detection
const cv::Scalar kTracked(255, 190, 0);  // followed from the last frame
const cv::Scalar kCorner0(0, 0, 255);    // marks the first corner (the printed tag's bottom left)
const cv::Scalar kId(0, 255, 255);
const cv::Scalar kTrouble(0, 140, 255);  // duplicate ids, rejections, undecodable frames
const cv::Scalar kInfo(230, 230, 230);

constexpr int kShift = 4;  // cv drawing in 1/16 px, so that sub-pixel corners are drawn where they are

cv::Point Fixed(const Eigen::Vector2d& p) { return {cvRound(p.x() * (1 << kShift)), cvRound(p.y() * (1 << kShift))}; }

// One frame with its tags drawn: quad, corner 0, id; and a line about what went wrong.
cv::Mat DrawOverlay(const capture::FrameDetections& d, const capture::Frame& frame, const capture::CameraInfo& camera) {
  cv::Mat bgr;
  if (frame.gray.empty()) {
    bgr = cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar(40, 40, 40));
  } else {
    cv::cvtColor(frame.gray, bgr, cv::COLOR_GRAY2BGR);
  }
  const double scale = std::max(0.35, camera.height / 1600.0);
  for (const capture::TagObservation& t : d.tags) {
    const cv::Scalar& colour = t.tracked ? kTracked : kDetected;
    for (int k = 0; k < 4; ++k)
      cv::line(bgr, Fixed(t.corners[k]), Fixed(t.corners[(k + 1) % 4]), colour, 1, cv::LINE_AA, kShift);
    cv::circle(bgr, Fixed(t.corners[0]), 3 << kShift, kCorner0, 1, cv::LINE_AA, kShift);
    // The id beside the tag's top right, so that the tag itself stays visible.
    double right = t.corners[0].x(), top = t.corners[0].y();
    for (const Eigen::Vector2d& c : t.corners) {
      right = std::max(right, c.x());
      top = std::min(top, c.y());
    }
    cv::putText(bgr, std::to_string(t.id), cv::Point(cvRound(right) + 2, cvRound(top) + 8), cv::FONT_HERSHEY_SIMPLEX,
                scale, kId, 1, cv::LINE_AA);
  }
  std::string info = camera.name + " seq " + std::to_string(d.seq) + ": " + std::to_string(d.tags.size()) + " tags";
  if (!d.full_search) info += " (tracked)";
  cv::putText(bgr, info, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, scale, kInfo, 1, cv::LINE_AA);
  std::string trouble;
  if (!d.decoded) trouble = "undecodable: " + d.error;
  if (!d.duplicate_ids.empty()) {
    trouble += "duplicate ids:";
    for (int id : d.duplicate_ids) trouble += " " + std::to_string(id);
  }
  for (int k = 0; k < capture::kNumRejections; ++k)
    if (d.rejected[k] > 0)
      trouble += std::string(trouble.empty() ? "" : "  ") + "rejected " +
                 capture::RejectionName(capture::Rejection(k)) + " " + std::to_string(d.rejected[k]);
  if (!trouble.empty()) cv::putText(bgr, trouble, {8, 44}, cv::FONT_HERSHEY_SIMPLEX, scale, kTrouble, 1, cv::LINE_AA);
  return bgr;
}

// DIR/<camera>.avi (Motion JPEG, written by OpenCV's own AVI writer, no FFmpeg needed) and
// DIR/<camera>_first.png, the first decoded frame.
class Overlay {
 public:
  Overlay(const std::string& folder, const std::vector<capture::CameraInfo>& cameras)
      : folder_(folder), cameras_(cameras), videos_(cameras.size()), png_written_(cameras.size(), false) {
    std::error_code ec;
    fs::create_directories(folder_, ec);
    if (ec) throw std::runtime_error("cannot create the overlay folder " + folder_ + ": " + ec.message());
  }

  void Add(const capture::FrameDetections& d, const capture::Frame& frame) {
    const capture::CameraInfo& camera = cameras_[d.camera];
    const cv::Mat image = DrawOverlay(d, frame, camera);
    cv::VideoWriter& video = videos_[d.camera];
    if (!video.isOpened()) {
      const std::string path = folder_ + "/" + camera.name + ".avi";
      if (!video.open(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                      camera.fps > 0 ? camera.fps : 30, image.size(), true))
        throw std::runtime_error("cannot write the overlay video " + path);
    }
    video.write(image);
    if (d.decoded && !png_written_[d.camera]) {
      const std::string path = folder_ + "/" + camera.name + "_first.png";
      if (!cv::imwrite(path, image)) throw std::runtime_error("cannot write " + path);
      png_written_[d.camera] = true;
    }
  }

 private:
  std::string folder_;
  std::vector<capture::CameraInfo> cameras_;
  std::vector<cv::VideoWriter> videos_;
  std::vector<bool> png_written_;
};

void PrintSummary(const std::string& session, const std::string& out, const capture::SessionReader& reader,
                  const capture::DetectPipelineStats& s, bool tracking) {
  const int decoded = s.frames - s.undecodable;
  std::printf(
      "hanimcap detect: %s: %d frames from %zu camera%s, %.1f tags per frame, %d undecodable, %d duplicate ids\n",
      session.c_str(), s.frames, reader.cameras().size(), reader.cameras().size() == 1 ? "" : "s",
      decoded > 0 ? double(s.observations) / decoded : 0.0, s.undecodable, s.duplicate_ids);
  std::printf("  rejected:");
  for (int k = 0; k < capture::kNumRejections; ++k)
    std::printf("%s %s %d", k ? "," : "", capture::RejectionName(capture::Rejection(k)), s.rejected[k]);
  std::printf("\n");
  if (tracking) {
    int full = 0, tracked = 0, lost = 0;
    for (const capture::TagTrackerStats& t : s.per_camera) {
      full += t.full_searches;
      tracked += t.tracked;
      lost += t.lost;
    }
    std::printf("  tracking: %.0f%% of the tags followed from the frame before, %d full searches, %d tracks lost\n",
                s.observations > 0 ? 100.0 * tracked / s.observations : 0.0, full, lost);
  }
  if (!reader.damage().empty())
    std::printf("  %zu damaged place%s in the frame files skipped (hanimcap info %s lists them)\n",
                reader.damage().size(), reader.damage().size() == 1 ? "" : "s", session.c_str());
  std::printf("  %.2f ms per frame (wall time, one thread per camera); wrote %s\n",
              s.frames > 0 ? 1e3 * s.seconds / s.frames : 0.0, out.c_str());
}

}  // namespace

void AddDetectCommand(CLI::App& app) {
  struct Args {
    std::string session;
    std::string out;
    std::string overlay;
    bool full = false;
    std::string family = capture::TagDetectorOptions{}.family;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("detect", "Detect the AprilTags in every frame of a session (writes tags.jsonl)");
  cmd->add_option("SESSION", args->session, "Session folder")->required();
  cmd->add_option("--out", args->out, "Detections file (default: SESSION/tags.jsonl)");
  cmd->add_option("--overlay", args->overlay,
                  "Folder for one overlay video (MJPEG AVI) and first-frame PNG per camera");
  cmd->add_flag("--full", args->full, "A full detection in every frame instead of following tags from frame to frame");
  cmd->add_option("--family", args->family, "Tag family: tag36h11 or tagStandard41h12")->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress display and no summary");
  cmd->callback([args] {
    if (!capture::IsDetectableFamily(args->family))
      throw UsageError("--family " + args->family + ": not a family hanimcap detects (tag36h11, tagStandard41h12)");
    capture::SessionReaderOptions reader_options;
    reader_options.decode = false;  // the pipeline's workers decode, one per camera
    capture::SessionReader reader(args->session, reader_options);
    const std::string out = args->out.empty() ? (fs::path(args->session) / "tags.jsonl").string() : args->out;

    capture::DetectPipelineOptions options;
    options.tracker.tracking = !args->full;
    options.tracker.detector.family = args->family;
    options.keep_gray = !args->overlay.empty();
    std::unique_ptr<Overlay> overlay;
    if (!args->overlay.empty()) overlay = std::make_unique<Overlay>(args->overlay, reader.cameras());

    Progress progress("detect", args->quiet);
    capture::DetectPipelineStats stats;
    util::WriteFileAtomically(out, [&](std::ostream& file) {
      stats = capture::DetectSession(
          reader, options,
          [&](const capture::FrameDetections& d, const capture::Frame& frame) {
            file << capture::DetectionsToJsonLine(d, reader.cameras()[d.camera].name) << '\n';
            if (overlay) overlay->Add(d, frame);
          },
          [&](int done, int total) { progress.Update(done, total); });
    });
    progress.Finish();
    overlay.reset();  // closes the videos
    if (!args->quiet) PrintSummary(args->session, out, reader, stats, options.tracker.tracking);
  });
}

}  // namespace hanimcap::cli
