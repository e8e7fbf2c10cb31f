#include "calib/board_view.h"

#include <algorithm>

namespace hanimcap::calib {

std::optional<BoardView> ExtractBoardView(const Board& board, const capture::FrameDetections& frame, int min_tags) {
  BoardView view;
  view.camera = frame.camera;
  view.seq = frame.seq;
  view.t_ns = frame.t_ns;
  for (const capture::TagObservation& t : frame.tags) {
    if (t.family != board.family || !HasTag(board, t.id)) continue;
    const std::array<Eigen::Vector3d, 4> points = TagCorners(board, t.id);
    for (int k = 0; k < 4; ++k) view.corners.push_back({t.id, k, t.corners[k], points[k], t.corner_cov[k]});
  }
  if (view.num_tags() < min_tags) return std::nullopt;
  std::sort(view.corners.begin(), view.corners.end(), [](const BoardCorner& a, const BoardCorner& b) {
    return a.tag_id != b.tag_id ? a.tag_id < b.tag_id : a.corner < b.corner;
  });
  return view;
}

}  // namespace hanimcap::calib
