#include "hanim/motion.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hanimcap::hanim {

void AddFrame(Motion* motion, int64_t t_ns, Pose pose) {
  motion->t_ns.push_back(t_ns);
  motion->frames.push_back(std::move(pose));
}

void AppendMotion(Motion* motion, const Motion& next, double blend_seconds) {
  if (motion->loa != next.loa || motion->table != next.table || motion->fps != next.fps)
    throw std::invalid_argument("AppendMotion: the motions differ in LOA, table or frame rate");
  if (!(blend_seconds >= 0)) throw std::invalid_argument("AppendMotion: the blend must not be negative");
  if (next.frames.empty()) return;
  if (motion->frames.empty()) {
    *motion = next;
    return;
  }
  const double period_ns = 1e9 / motion->fps;
  const Pose from = motion->frames.back();
  const Pose& to = next.frames.front();
  if (from.rotations.size() != to.rotations.size())
    throw std::invalid_argument("AppendMotion: the motions have different joint counts");
  const int blend = static_cast<int>(std::lround(blend_seconds * motion->fps));
  for (int k = 1; k <= blend; ++k) {
    const double u = static_cast<double>(k) / (blend + 1);
    const double w = u * u * (3 - 2 * u);  // smoothstep: zero velocity at both ends
    Pose p = from;
    p.root_translation = (1 - w) * from.root_translation + w * to.root_translation;
    for (size_t j = 0; j < p.rotations.size(); ++j)
      p.rotations[j] = from.rotations[j].slerp(w, to.rotations[j]).normalized();
    AddFrame(motion, motion->t_ns.back() + std::llround(period_ns), std::move(p));
  }
  const int64_t start = motion->t_ns.back() + std::llround(period_ns) - next.t_ns.front();
  for (int f = 0; f < next.num_frames(); ++f) AddFrame(motion, start + next.t_ns[f], next.frames[f]);
}

std::vector<int64_t> FrameTimes(int count, double fps) {
  std::vector<int64_t> t(count);
  for (int i = 0; i < count; ++i) t[i] = std::llround(i * 1e9 / fps);
  return t;
}

void CheckMotion(const Motion& motion, const Skeleton& skeleton) {
  if (motion.loa != skeleton.loa()) {
    throw std::invalid_argument("motion is for LOA " + std::to_string(motion.loa) + ", skeleton is LOA " +
                                std::to_string(skeleton.loa()));
  }
  if (!(motion.fps > 0) || !std::isfinite(motion.fps))
    throw std::invalid_argument("motion frame rate must be positive");
  if (motion.t_ns.size() != motion.frames.size())
    throw std::invalid_argument("motion has a timestamp count unequal to its frame count");
  for (int f = 0; f < motion.num_frames(); ++f) {
    const Pose& p = motion.frames[f];
    const std::string where = "motion frame " + std::to_string(f) + ": ";
    if (f > 0 && motion.t_ns[f] <= motion.t_ns[f - 1])
      throw std::invalid_argument(where + "timestamp not after the previous one");
    if (p.rotations.size() != static_cast<size_t>(skeleton.num_joints())) {
      throw std::invalid_argument(where + std::to_string(p.rotations.size()) + " rotations for " +
                                  std::to_string(skeleton.num_joints()) + " joints");
    }
    if (!p.root_translation.allFinite()) throw std::invalid_argument(where + "root translation is not finite");
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const double n = p.rotations[j].norm();
      if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-6) {
        throw std::invalid_argument(where + "rotation of " + skeleton.joints()[j].name + " is not a unit quaternion");
      }
    }
  }
}

}  // namespace hanimcap::hanim
