// The optional smoothing pass of SolveMotion: the per-frame poses refined together, window by
// window, against every frame's tags plus a penalty on their accelerations, so that the noise of
// each frame's solve averages out over its neighbours where the motion is smooth.
#pragma once

#include <vector>

#include "hanim/pose.h"
#include "solve/instant_observations.h"
#include "solve/motion_solver.h"
#include "solve/pose_solver.h"

namespace hanimcap::solve {

// `poses` (one per frame, the per-frame solution, bridged frames included) are refined in place.
// Windows of options.window frames overlap by half; each frame keeps the result of the window in
// which it lies farthest from an edge. Throws std::invalid_argument for options that fail Check() or
// a pose count other than the frames'.
void SmoothMotion(const PoseSolver& solver, const std::vector<InstantObservations>& instants,
                  const SmoothingOptions& options, std::vector<hanim::Pose>* poses);

}  // namespace hanimcap::solve
