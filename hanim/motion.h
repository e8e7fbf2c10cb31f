// A motion: poses of one skeleton at a frame rate, with timestamps.
#pragma once

#include <cstdint>
#include <vector>

#include "hanim/annex.h"
#include "hanim/pose.h"
#include "hanim/skeleton.h"

namespace hanimcap::hanim {

struct Motion {
  int loa = 1;  // the skeleton the rotations refer to: Skeleton::Build(loa, table)
  Table table = Table::kCorrected;
  double fps = 30.0;          // nominal rate; t_ns gives each frame's actual time
  std::vector<int64_t> t_ns;  // per frame, nanoseconds from the start of the motion
  std::vector<Pose> frames;   // per frame, rotations.size() == number of joints at `loa`

  int num_frames() const { return static_cast<int>(frames.size()); }
  double DurationSeconds() const { return t_ns.empty() ? 0.0 : static_cast<double>(t_ns.back() - t_ns.front()) * 1e-9; }
};

// Appends a frame at time `t_ns`.
void AddFrame(Motion* motion, int64_t t_ns, Pose pose);

// Appends `next` (of the same LOA, table and rate) after `motion`'s last frame, from one frame
// period later on: first a blend of `blend_seconds` from motion's last pose to next's first (the
// root translation linear, each joint's rotation by slerp, both eased in and out so that nothing
// jumps in velocity either), then next's frames. Throws std::invalid_argument for motions that do not
// fit together.
void AppendMotion(Motion* motion, const Motion& next, double blend_seconds);

// Frame times for `count` frames at `fps`, starting at 0, rounded to the nanosecond.
std::vector<int64_t> FrameTimes(int count, double fps);

// Throws std::invalid_argument (naming the frame) if the motion does not fit `skeleton`: wrong LOA,
// wrong rotation count, timestamps out of order, non-finite or non-unit rotations.
void CheckMotion(const Motion& motion, const Skeleton& skeleton);

}  // namespace hanimcap::hanim
