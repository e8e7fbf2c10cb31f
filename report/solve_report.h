// The report of `hanimcap solve --report DIR`: what a person looks at to judge a solve. index.html
// (self-contained: inline SVG plots, no scripts fetched) with the reprojection residual over time,
// the tags used per frame (and which frames were bridged or re-initialised), the joint-angle curves,
// the subject calibration's figures when there was one; overlay images of chosen frames (camera
// image, detected tag corners, the solved tags and skeleton reprojected) and an overlay video per
// camera (MJPEG AVI); and summary.json with the figures the page shows.
#pragma once

#include <string>

#include "pipeline/observer.h"
#include "pipeline/session_solve.h"

namespace hanimcap::report {

struct SolveReportOptions {
  int overlay_frames = 6;       // still overlays per camera, spread over the session
  bool video = true;            // overlay video per camera
  int video_max_width = 960;    // videos are downscaled to at most this width
  pipeline::Observer observer;  // progress ("report")

  // Throws std::invalid_argument naming the field for a negative overlay_frames or a
  // video_max_width below 2.
  void Check() const;
};

// Writes the report into `dir` (created if missing; files already there with the same names are
// replaced). `session` is the folder that was solved (its frames are read again for the overlays).
// Throws std::runtime_error naming the file that cannot be written.
void WriteSolveReport(const std::string& dir, const std::string& session, const pipeline::SessionSolve& solve,
                      const SolveReportOptions& options = {});

}  // namespace hanimcap::report
