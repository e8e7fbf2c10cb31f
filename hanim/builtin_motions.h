// Procedural motions for tests and demos. Each works at any LOA: joints the skeleton lacks are
// skipped.
#pragma once

#include <string>
#include <vector>

#include "hanim/motion.h"
#include "hanim/skeleton.h"

namespace hanimcap::hanim {

// Every frame the default pose (the subject-calibration hold).
Motion HoldMotion(const Skeleton& skeleton, double seconds, double fps);
// The right arm raised sideways, the forearm waving, the head following it.
Motion WaveMotion(const Skeleton& skeleton, double seconds, double fps);
// Every joint in turn swept about its own x, y and z axes and back, within anatomical limits.
Motion RangeOfMotion(const Skeleton& skeleton, double seconds_per_joint, double fps);
// Walking on a circle of 0.7 m radius about the origin at about 0.9 m/s, feet on the floor.
Motion WalkMotion(const Skeleton& skeleton, double seconds, double fps);
// Squats, 2.5 s each: hips and knees bend to about 90 and 100 degrees, heels stay down.
Motion SquatMotion(const Skeleton& skeleton, double seconds, double fps);
// Both arms raised sideways and forward in turn, as in a warm-up.
Motion ArmWavesMotion(const Skeleton& skeleton, double seconds, double fps);

// By name: "hold", "wave", "rom", "walk", "squat", "arms" (`seconds` is the total; rom divides it
// among the joints).
// Throws std::invalid_argument naming the known motions for anything else.
Motion BuiltinMotion(const std::string& name, const Skeleton& skeleton, double seconds, double fps);
std::vector<std::string> BuiltinMotionNames();

}  // namespace hanimcap::hanim
