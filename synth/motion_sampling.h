// A motion's pose at any instant, between its frames: what sub-frames of a motion-blurred exposure
// and a render rate other than the motion's need.
#pragma once

#include <cstdint>
#include <vector>

#include "hanim/motion.h"

namespace hanimcap::synth {

// Slerp of each rotation and lerp of the root translation between the frames around t_ns (on the
// motion's own time axis); the first or last frame outside the motion. Throws
// std::invalid_argument for a motion without frames.
hanim::Pose PoseAt(const hanim::Motion& motion, int64_t t_ns);

// The motion sampled at `times` (on its own time axis), re-timed to start at 0.
hanim::Motion Resample(const hanim::Motion& motion, const std::vector<int64_t>& times, double fps);

}  // namespace hanimcap::synth
