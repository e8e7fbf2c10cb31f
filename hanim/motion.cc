#include "hanim/motion.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hanim {

void AddFrame(Motion* motion, int64_t t_ns, Pose pose) {
  motion->t_ns.push_back(t_ns);
  motion->frames.push_back(std::move(pose));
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
  if (!(motion.fps > 0) || !std::isfinite(motion.fps)) throw std::invalid_argument("motion frame rate must be positive");
  if (motion.t_ns.size() != motion.frames.size()) throw std::invalid_argument("motion has a timestamp count unequal to its frame count");
  for (int f = 0; f < motion.num_frames(); ++f) {
    const Pose& p = motion.frames[f];
    const std::string where = "motion frame " + std::to_string(f) + ": ";
    if (f > 0 && motion.t_ns[f] <= motion.t_ns[f - 1]) throw std::invalid_argument(where + "timestamp not after the previous one");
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

}  // namespace hanim
