// What `hanimcap live` shows while it records: each camera's latest solved frame drawn as the solve
// report draws its overlays (report/pose_overlay.h), and the cameras side by side in one window.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "pipeline/live_solve.h"

namespace hanimcap::report {

// Per camera (the solver's cameras' order) its latest frame with the detected tags, the solved pose
// and a label; a dark image of the camera's size before any frame. Draws on the calling thread.
std::vector<cv::Mat> DrawLivePreview(const pipeline::LiveSolver& solver);

// The images side by side, two rows for more than three, at most 1600 px wide.
cv::Mat PreviewMosaic(const std::vector<cv::Mat>& images);

}  // namespace hanimcap::report
