// A solve drawn over a camera image, as the solve report's stills and videos and the live preview
// show it, and the detector's tags as `hanimcap detect --overlay` shows them: the detected tags green
// (blue where tracked from the frame before), the solved tags reprojected magenta (those facing the
// camera, a dot at each one's first corner), the skeleton yellow on top, a label line at the top.
// Line widths and the label's size follow the image width.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "calib/rig.h"
#include "capture/tag_observation.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "solve/motion_solver.h"

namespace hanimcap::report {

// cv drawing takes integer points; kFixedPointShift fractional bits keep the corners sub-pixel.
inline constexpr int kFixedPointShift = 4;
cv::Point FixedPoint(const Eigen::Vector2d& uv);

// The camera image in colour, to draw on; dark gray of `width` x `height` when `gray` is empty (a
// frame that did not decode).
cv::Mat OverlayCanvas(const cv::Mat& gray, int width, int height);

// The detector's tags: each quad green, blue where it was tracked from the frame before rather than
// found by a search, orange where it has apriltag's corners (our edge fit failed on it).
void DrawDetectedTags(const std::vector<capture::TagObservation>& tags, cv::Mat* image);

// `tags` = hanim::PlaceTags(body, markers).
void DrawSolvedPose(const calib::RigCamera& camera, const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                    const hanim::Pose& pose, cv::Mat* image);

// What a solved instant's label says: "instant 12  t 0.40 s  solved  14 tags  RMS 0.13 px".
std::string SolvedFrameLabel(int instant, double t_s, const solve::SolvedFrame& frame);

void DrawLabel(const std::string& text, cv::Mat* image);

}  // namespace hanimcap::report
