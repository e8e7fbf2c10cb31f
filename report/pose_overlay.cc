#include "report/pose_overlay.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace hanimcap::report {
namespace {

// Distinct from the gray camera image and from each other (BGR).
const cv::Scalar kDetectedBgr(0, 200, 0);
const cv::Scalar kTrackedBgr(255, 190, 0);
const cv::Scalar kUnrefinedBgr(0, 140, 255);
const cv::Scalar kTagBgr(255, 0, 255);
const cv::Scalar kSkeletonBgr(0, 230, 255);

double Scale(const cv::Mat& image) { return std::max(0.4, image.cols / 1600.0); }
int LineWidth(const cv::Mat& image) { return std::max(1, static_cast<int>(std::lround(1.5 * Scale(image)))); }

// A projection that lands near the image (far-off points would overflow the fixed-point drawing).
bool Project(const calib::RigCamera& cam, const Eigen::Vector3d& p, Eigen::Vector2d* uv) {
  const double margin = 4.0 * std::max(cam.camera.width, cam.camera.height);
  return calib::ProjectWorldPoint(cam, p, uv) && std::abs(uv->x()) < margin && std::abs(uv->y()) < margin;
}

}  // namespace

cv::Point FixedPoint(const Eigen::Vector2d& uv) {
  return {static_cast<int>(std::lround(uv.x() * (1 << kFixedPointShift))),
          static_cast<int>(std::lround(uv.y() * (1 << kFixedPointShift)))};
}

cv::Mat OverlayCanvas(const cv::Mat& gray, int width, int height) {
  cv::Mat image;
  if (gray.empty())
    image = cv::Mat(height, width, CV_8UC3, cv::Scalar(64, 64, 64));
  else
    cv::cvtColor(gray, image, cv::COLOR_GRAY2BGR);
  return image;
}

void DrawDetectedTags(const std::vector<capture::TagObservation>& tags, cv::Mat* image) {
  const int line = LineWidth(*image);
  for (const capture::TagObservation& tag : tags) {
    std::vector<cv::Point> quad;
    for (const Eigen::Vector2d& uv : tag.corners) quad.push_back(FixedPoint(uv));
    const cv::Scalar colour = tag.unrefined != capture::RefineFailure::kNone ? kUnrefinedBgr
                              : tag.tracked                                  ? kTrackedBgr
                                                                             : kDetectedBgr;
    cv::polylines(*image, quad, true, colour, line, cv::LINE_AA, kFixedPointShift);
  }
}

void DrawSolvedPose(const calib::RigCamera& cam, const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                    const hanim::Pose& pose, cv::Mat* image) {
  const int line = LineWidth(*image);
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, pose, &world);
  const Eigen::Vector3d eye = cam.T_world_cam.translation();
  for (const hanim::PlacedTag& tag : tags) {
    const auto corners = hanim::TagCornersInWorld(tag, world);
    const Eigen::Vector3d normal = (corners[1] - corners[0]).cross(corners[3] - corners[0]);
    const Eigen::Vector3d centre = (corners[0] + corners[1] + corners[2] + corners[3]) / 4;
    if (normal.dot(eye - centre) <= 0) continue;  // its back to the camera: the body hides it
    std::vector<cv::Point> quad;
    for (const Eigen::Vector3d& p : corners) {
      Eigen::Vector2d uv;
      if (!Project(cam, p, &uv)) break;
      quad.push_back(FixedPoint(uv));
    }
    if (quad.size() != 4) continue;
    cv::polylines(*image, quad, true, kTagBgr, line, cv::LINE_AA, kFixedPointShift);
    cv::circle(*image, quad[0], (line + 1) << kFixedPointShift, kTagBgr, cv::FILLED, cv::LINE_AA,
               kFixedPointShift);  // p0: the tag's turn
  }
  const std::vector<Eigen::Vector3d> positions = hanim::JointPositions(body, world);
  const auto& joints = body.skeleton().joints();
  std::vector<std::optional<cv::Point>> centres(joints.size());
  for (size_t j = 0; j < joints.size(); ++j) {
    Eigen::Vector2d uv;
    if (Project(cam, positions[j], &uv)) centres[j] = FixedPoint(uv);
  }
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].parent >= 0 && centres[j] && centres[joints[j].parent])
      cv::line(*image, *centres[joints[j].parent], *centres[j], kSkeletonBgr, line + 1, cv::LINE_AA, kFixedPointShift);
  for (const auto& p : centres)
    if (p)
      cv::circle(*image, *p, (2 * line + 1) << kFixedPointShift, kSkeletonBgr, cv::FILLED, cv::LINE_AA,
                 kFixedPointShift);
}

std::string SolvedFrameLabel(int instant, double t_s, const solve::SolvedFrame& f) {
  std::string label = fmt::format("instant {}  t {:.2f} s  {}", instant, t_s, solve::FrameStatusName(f.status));
  if (f.status != solve::FrameStatus::kBridged)
    label += fmt::format("  {} tags  RMS {:.2f} px", f.stats.sightings, f.stats.rms_px);
  return label;
}

void DrawLabel(const std::string& text, cv::Mat* image) {
  const double scale = Scale(*image);
  const cv::Point at(8, static_cast<int>(30 * scale));
  const double font = 0.8 * scale;
  const int thick = std::max(1, static_cast<int>(std::lround(2 * font)));
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), thick + 2, cv::LINE_AA);
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255), thick, cv::LINE_AA);
}

}  // namespace hanimcap::report
