#include "report/live_preview.h"

#include <algorithm>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "report/pose_overlay.h"

namespace hanimcap::report {

std::vector<cv::Mat> DrawLivePreview(const pipeline::LiveSolver& solver) {
  const std::vector<pipeline::LivePreviewFrame> frames = solver.LatestFrames();
  std::vector<cv::Mat> out;
  for (size_t c = 0; c < frames.size(); ++c) {
    const pipeline::LivePreviewFrame& p = frames[c];
    const capture::CameraInfo& info = solver.cameras()[c];
    const int r = solver.RigIndex(static_cast<int>(c));
    cv::Mat image = OverlayCanvas(p.gray, info.width, info.height);
    DrawDetectedTags(p.tags, &image);
    std::string status = r < 0 ? "not in the rig" : "no solved instant";
    if (p.instant >= 0) {
      DrawSolvedPose(solver.rig().cameras[r], solver.body(), solver.tags(), p.pose, &image);
      status = SolvedFrameLabel(p.instant, 1e-9 * static_cast<double>(p.solved.t_ns), p.solved);
    }
    DrawLabel(fmt::format("{}  seq {}  {}", info.name, p.seq, status), &image);
    out.push_back(std::move(image));
  }
  return out;
}

cv::Mat PreviewMosaic(const std::vector<cv::Mat>& images) {
  if (images.empty()) return {};
  const int columns = images.size() > 3 ? static_cast<int>((images.size() + 1) / 2) : static_cast<int>(images.size());
  const int rows = static_cast<int>((images.size() + columns - 1) / columns);
  const int w = std::min(640, 1600 / columns);
  const int h = images[0].rows * w / std::max(1, images[0].cols);
  cv::Mat out(rows * h, columns * w, CV_8UC3, cv::Scalar(30, 30, 30));
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat tile;
    cv::resize(images[i], tile, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    if (tile.channels() == 1) cv::cvtColor(tile, tile, cv::COLOR_GRAY2BGR);
    tile.copyTo(out(cv::Rect(static_cast<int>(i % columns) * w, static_cast<int>(i / columns) * h, w, h)));
  }
  return out;
}

}  // namespace hanimcap::report
