#include "report/detection_overlay.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/tag_detector.h"
#include "report/pose_overlay.h"

namespace hanimcap::report {
namespace {

// BGR
const cv::Scalar kCorner0(0, 0, 255);  // marks the first corner (the printed tag's bottom left)
const cv::Scalar kId(0, 255, 255);
const cv::Scalar kTrouble(0, 140, 255);  // duplicate ids, rejections, undecodable frames
const cv::Scalar kInfo(230, 230, 230);

// Each tag's first corner ringed and its id beside its top right, so that the tag itself stays
// visible.
void DrawCornersAndIds(const std::vector<capture::TagObservation>& tags, double font_scale, cv::Mat* image) {
  for (const capture::TagObservation& t : tags) {
    cv::circle(*image, FixedPoint(t.corners[0]), 3 << kFixedPointShift, kCorner0, 1, cv::LINE_AA, kFixedPointShift);
    double right = t.corners[0].x(), top = t.corners[0].y();
    for (const Eigen::Vector2d& c : t.corners) {
      right = std::max(right, c.x());
      top = std::min(top, c.y());
    }
    cv::putText(*image, std::to_string(t.id), cv::Point(cvRound(right) + 2, cvRound(top) + 8), cv::FONT_HERSHEY_SIMPLEX,
                font_scale, kId, 1, cv::LINE_AA);
  }
}

// What went wrong in the frame, or "".
std::string Trouble(const capture::FrameDetections& d) {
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
  return trouble;
}

}  // namespace

cv::Mat DrawDetectionOverlay(const capture::FrameDetections& d, const capture::Frame& frame,
                             const capture::CameraInfo& camera) {
  cv::Mat bgr = OverlayCanvas(frame.gray, camera.width, camera.height);
  const double scale = std::max(0.35, camera.height / 1600.0);
  DrawDetectedTags(d.tags, &bgr);
  DrawCornersAndIds(d.tags, scale, &bgr);
  std::string info = camera.name + " seq " + std::to_string(d.seq) + ": " + std::to_string(d.tags.size()) + " tags";
  if (!d.full_search) info += " (tracked)";
  cv::putText(bgr, info, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, scale, kInfo, 1, cv::LINE_AA);
  const std::string trouble = Trouble(d);
  if (!trouble.empty()) cv::putText(bgr, trouble, {8, 44}, cv::FONT_HERSHEY_SIMPLEX, scale, kTrouble, 1, cv::LINE_AA);
  return bgr;
}

DetectionOverlayWriter::DetectionOverlayWriter(const std::string& folder,
                                               const std::vector<capture::CameraInfo>& cameras)
    : folder_(folder), cameras_(cameras), videos_(cameras.size()), png_written_(cameras.size(), false) {
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  if (ec) throw std::runtime_error("cannot create the overlay folder " + folder_ + ": " + ec.message());
}

void DetectionOverlayWriter::Add(const capture::FrameDetections& d, const capture::Frame& frame) {
  const capture::CameraInfo& camera = cameras_[d.camera];
  const cv::Mat image = DrawDetectionOverlay(d, frame, camera);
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

}  // namespace hanimcap::report
