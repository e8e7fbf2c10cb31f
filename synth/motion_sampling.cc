#include "synth/motion_sampling.h"

#include <algorithm>
#include <stdexcept>

namespace hanimcap::synth {

hanim::Pose PoseAt(const hanim::Motion& m, int64_t t) {
  if (m.frames.empty()) throw std::invalid_argument("the motion has no frames");
  if (t <= m.t_ns.front()) return m.frames.front();
  if (t >= m.t_ns.back()) return m.frames.back();
  const size_t k = static_cast<size_t>(std::upper_bound(m.t_ns.begin(), m.t_ns.end(), t) - m.t_ns.begin());
  const hanim::Pose& a = m.frames[k - 1];
  const hanim::Pose& b = m.frames[k];
  const double s = static_cast<double>(t - m.t_ns[k - 1]) / static_cast<double>(m.t_ns[k] - m.t_ns[k - 1]);
  if (s == 0) return a;
  hanim::Pose p;
  p.root_translation = (1 - s) * a.root_translation + s * b.root_translation;
  p.rotations.resize(a.rotations.size());
  for (size_t j = 0; j < a.rotations.size(); ++j) p.rotations[j] = a.rotations[j].slerp(s, b.rotations[j]).normalized();
  return p;
}

hanim::Motion Resample(const hanim::Motion& motion, const std::vector<int64_t>& times, double fps) {
  hanim::Motion out;
  out.loa = motion.loa;
  out.table = motion.table;
  out.fps = fps;
  for (int64_t t : times) hanim::AddFrame(&out, t - (times.empty() ? 0 : times.front()), PoseAt(motion, t));
  return out;
}

}  // namespace hanimcap::synth
