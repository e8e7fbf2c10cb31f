// Tag detection over a whole session: one worker thread per camera (decode, then its TagTracker),
// fed through bounded queues, results delivered in the session's frame order.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "capture/gray_decoder.h"
#include "capture/session_reader.h"
#include "capture/tag_tracker.h"

namespace hanimcap::capture {

struct DetectPipelineOptions {
  TagTrackerOptions tracker;
  // Each camera's lens for the corner refinement (CornerRefineOptions::lens), in the session's
  // camera order; a camera past the end or with an empty entry keeps tracker.detector.refine.lens.
  std::vector<LensUndistortion> lens;
  int queue_depth = 8;  // frames waiting per camera; the reader blocks beyond it
  // Hand the decoded gray image to the callback (for overlays); off saves nothing but a move.
  bool keep_gray = false;

  // Check(): throws std::invalid_argument naming the field for whatever the tracker's Check()
  // refuses (a queue_depth below 1 is taken as 1).
  void Check() const;
};

struct DetectPipelineStats {
  int frames = 0;
  int undecodable = 0;  // corrupt or truncated frames reported and skipped
  int observations = 0;
  int duplicate_ids = 0;
  std::array<int, kNumRejections> rejected{};
  // Observations kept with apriltag's corners, by why the refinement failed (kNone: refined).
  std::array<int, kNumRefineFailures> unrefined{};
  std::vector<TagTrackerStats> per_camera;
  double seconds = 0;  // wall time
};

// Called in session order (SessionReader::Next's) for every frame: its detections, and the frame
// itself (gray filled when keep_gray, data always).
using DetectionSink = std::function<void(const FrameDetections&, const Frame&)>;
// Called after every delivered frame with the frames done and the total.
using DetectProgress = std::function<void(int done, int total)>;

// What each of DetectSession's workers does with one frame of `camera`: decodes frame->data into
// frame->gray (unless gray is already there) and runs `tracker` on it. A frame that does not decode
// is flagged kFlagDecodeError and reported decoded=false with the decoder's error, never thrown.
FrameDetections DetectFrame(const CameraInfo& camera, GrayDecoder& decoder, TagTracker& tracker, Frame* frame);

// Runs the detection over every frame of `session` (opened with decode off: the workers decode).
// A frame that does not decode is delivered with decoded=false, never thrown. Throws
// std::invalid_argument for options that fail Check(), before any frame is read.
DetectPipelineStats DetectSession(SessionReader& session, const DetectPipelineOptions& options,
                                  const DetectionSink& sink, const DetectProgress& progress = {});

}  // namespace hanimcap::capture
