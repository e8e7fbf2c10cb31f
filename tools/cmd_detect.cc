// hanimcap detect SESSION: the AprilTags in every frame of a session, as tags.jsonl (one line per
// frame, capture/tag_observation.h), with an optional overlay video per camera to look at.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "capture/tag_detector.h"
#include "pipeline/tag_detection.h"
#include "report/detection_overlay.h"
#include "tools/commands.h"
#include "tools/terminal_observer.h"

namespace hanimcap::cli {
namespace {

void PrintSummary(const std::string& session, const pipeline::TagDetection& detection, bool tracking) {
  const capture::DetectPipelineStats& s = detection.stats;
  const std::vector<capture::CameraInfo>& cameras = detection.cameras;
  const int decoded = s.frames - s.undecodable;
  std::printf(
      "hanimcap detect: %s: %d frames from %zu camera%s, %.1f tags per frame, %d undecodable, %d duplicate ids\n",
      session.c_str(), s.frames, cameras.size(), cameras.size() == 1 ? "" : "s",
      decoded > 0 ? double(s.observations) / decoded : 0.0, s.undecodable, s.duplicate_ids);
  std::printf("  rejected:");
  for (int k = 0; k < capture::kNumRejections; ++k)
    std::printf("%s %s %d", k ? "," : "", capture::RejectionName(capture::Rejection(k)), s.rejected[k]);
  std::printf("\n");
  const int unrefined = s.observations - s.unrefined[static_cast<int>(capture::RefineFailure::kNone)];
  if (unrefined > 0) {
    std::printf("  kept with apriltag's corners (our edge fit failed): %d:", unrefined);
    for (int k = 1, first = 1; k < capture::kNumRefineFailures; ++k) {
      if (s.unrefined[k] == 0) continue;
      std::printf("%s %s %d", first ? "" : ",", capture::RefineFailureName(capture::RefineFailure(k)), s.unrefined[k]);
      first = 0;
    }
    std::printf("\n");
  }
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
  if (detection.damaged_places > 0)
    std::printf("  %zu damaged place%s in the frame files skipped (hanimcap info %s lists them)\n",
                detection.damaged_places, detection.damaged_places == 1 ? "" : "s", session.c_str());
  std::printf("  %.2f ms per frame (wall time, one thread per camera); wrote %s\n",
              s.frames > 0 ? 1e3 * s.seconds / s.frames : 0.0, detection.out.c_str());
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
    pipeline::TagDetectionOptions options;
    options.out = args->out;
    options.family = args->family;
    options.tracking = !args->full;
    options.keep_gray = !args->overlay.empty();
    std::unique_ptr<report::DetectionOverlayWriter> overlay;
    if (!args->overlay.empty()) {
      options.on_open = [&](const std::vector<capture::CameraInfo>& cameras) {
        overlay = std::make_unique<report::DetectionOverlayWriter>(args->overlay, cameras);
      };
      options.on_frame = [&](const capture::FrameDetections& d, const capture::Frame& frame) {
        overlay->Add(d, frame);
      };
    }
    const TerminalObserver terminal(args->quiet);
    options.observer = terminal.observer();
    const pipeline::TagDetection detection = pipeline::DetectSessionTagsToFile(args->session, options);
    overlay.reset();  // closes the videos
    if (!args->quiet) PrintSummary(args->session, detection, options.tracking);
  });
}

}  // namespace hanimcap::cli
