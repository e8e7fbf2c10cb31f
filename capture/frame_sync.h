// Frames of several cameras grouped by time into frame sets: what was seen at one instant. Cameras
// are not triggered together, so a set's frames lie up to half a frame apart (the skew, stated per
// set); each camera's clock must first be moved onto a common one (capture/clock_alignment.h).
// One rule for the whole pipeline: recording states its frame sets by it, rig calibration groups
// its board views and solving its tag sightings into instants by it.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace hanimcap::capture {

// The sync tolerance of cameras running at `fps`: frames within half a frame period of an instant
// show that instant, and two frames of one camera, a period apart, are never one. 0 for a rate
// that is not positive (none known).
constexpr int64_t HalfFramePeriodNs(double fps) { return fps > 0 ? static_cast<int64_t>(0.5e9 / fps + 0.5) : 0; }

struct FrameSet {
  int64_t t_ns = 0;  // the instant: the time of the frame that started the set
  // (camera, frame id) of each member, at most one per camera, in camera order.
  std::vector<std::pair<int, int64_t>> frames;
  int64_t skew_ns = 0;  // latest minus earliest member time
};

struct FrameSyncStats {
  int sets = 0;
  int complete = 0;         // sets holding a frame of every camera that has frames
  double mean_skew_ns = 0;  // over the sets of two frames or more
  int64_t max_skew_ns = 0;
};

// `times[c]`: camera c's frames as (time on the common clock, id), in any order. The first camera
// with frames sets the instants; each further camera, in order, joins each of its frames to the
// nearest instant within `tolerance_ns` that no nearer frame of it claims, and a frame that joins
// none (the earlier cameras dropped that instant) starts a set of its own. Sets come out in time
// order.
std::vector<FrameSet> GroupFramesByTime(const std::vector<std::vector<std::pair<int64_t, int64_t>>>& times,
                                        int64_t tolerance_ns, FrameSyncStats* stats = nullptr);

}  // namespace hanimcap::capture
