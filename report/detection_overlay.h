// What `hanimcap detect --overlay DIR` writes for a person to check the detector by: per camera an
// overlay video, DIR/<camera>.avi (Motion JPEG, OpenCV's own AVI writer: no FFmpeg needed), and its
// first decoded frame, DIR/<camera>_first.png; each frame with its tags drawn (report/pose_overlay.h),
// their first corners ringed, their ids, and a line about what went wrong (undecodable, duplicate
// ids, rejections).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>

#include "capture/frame.h"
#include "capture/frame_source.h"
#include "capture/tag_observation.h"

namespace hanimcap::report {

// One frame with its tags drawn; a dark image of the camera's size when it did not decode.
cv::Mat DrawDetectionOverlay(const capture::FrameDetections& d, const capture::Frame& frame,
                             const capture::CameraInfo& camera);

class DetectionOverlayWriter {
 public:
  // Creates `folder`; throws std::runtime_error naming it when it cannot be.
  DetectionOverlayWriter(const std::string& folder, const std::vector<capture::CameraInfo>& cameras);

  // Adds a frame of camera d.camera; throws std::runtime_error naming a file that cannot be written.
  void Add(const capture::FrameDetections& d, const capture::Frame& frame);

 private:
  std::string folder_;
  std::vector<capture::CameraInfo> cameras_;
  std::vector<cv::VideoWriter> videos_;  // closed when the writer is destroyed
  std::vector<bool> png_written_;
};

}  // namespace hanimcap::report
