// Detecting the tags of a recorded session into a detections file, as `hanimcap detect` runs it:
// every frame of every camera searched (capture/detect_pipeline.h), one line per frame written to
// tags.jsonl (capture/tag_observation.h), each frame also handed to the caller (an overlay writer).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "capture/detect_pipeline.h"
#include "capture/frame_source.h"
#include "pipeline/observer.h"

namespace hanimcap::pipeline {

struct TagDetectionOptions {
  std::string out;  // the detections file; empty: SESSION/tags.jsonl
  std::string family = capture::TagDetectorOptions{}.family;
  bool tracking = true;    // follow tags from frame to frame (false: a full search in every frame)
  bool keep_gray = false;  // hand each decoded image to on_frame (capture::DetectPipelineOptions)
  // Called once the session is open, with its cameras, before any frame is detected.
  std::function<void(const std::vector<capture::CameraInfo>& cameras)> on_open;
  // Called with every frame's detections, in the order they are written.
  std::function<void(const capture::FrameDetections& d, const capture::Frame& frame)> on_frame;
  Observer observer;  // progress ("detect")
};

struct TagDetection {
  std::string out;  // the file written
  std::vector<capture::CameraInfo> cameras;
  capture::DetectPipelineStats stats;
  size_t damaged_places = 0;  // damaged places in the frame files, skipped (hanimcap info lists them)
};

// Throws OptionError for a family hanimcap does not detect, capture::SessionError for a session
// that cannot be read, and std::runtime_error naming the detections file when it cannot be written
// (an earlier file of that name is then left as it was).
TagDetection DetectSessionTagsToFile(const std::string& session, const TagDetectionOptions& options);

}  // namespace hanimcap::pipeline
