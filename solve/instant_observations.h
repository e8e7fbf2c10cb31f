// What the pose solver fits for one instant: every tag corner that any camera saw of the subject's
// tags, grouped across cameras by time. Built from a session's detections (tags.jsonl) with the
// rig (camera names -> rig indices) and the marker set (family and id -> tag index).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "capture/frame_sync.h"
#include "capture/tag_observation.h"
#include "hanim/markers.h"

namespace hanimcap::solve {

// One camera's sighting of one of the subject's tags.
struct TagSighting {
  int rig_camera = 0;                         // index into the rig's cameras
  int tag = 0;                                // index into the marker set's tags (and so into hanim::PlaceTags' result)
  std::array<Eigen::Vector2d, 4> corners;     // pixels, OpenCV's convention, apriltag's order
  std::array<Eigen::Matrix2d, 4> corner_cov;  // px^2, from the detector
  // Where it came from (capture::ObservationSourceName), and its margin, as the detection says.
  double margin = 0;
  bool tracked = false;
  capture::Prediction predicted = capture::Prediction::kNone;
};

// One camera's frame of an instant: what a search in its image needs to find it again.
struct InstantFrame {
  int rig_camera = 0;
  int camera = 0;  // the session's camera index
  uint64_t seq = 0;
  int64_t t_ns = 0;  // the frame's own, on its camera's clock
  bool decoded = true;
};

// What every camera saw of the subject at one instant: one pose's worth of observations.
struct InstantObservations {
  int instant = 0;                     // index of the instant in the session, from 0
  int64_t t_ns = 0;                    // the instant, on the reference camera's clock (the rig's first camera)
  std::vector<TagSighting> sightings;  // sorted by (rig_camera, tag)
  std::vector<InstantFrame> frames;    // the frames it was grouped from, by rig_camera
};

struct GroupingOptions {
  // Detections of different cameras within this of an instant belong to it: half a frame at 30 fps.
  int64_t sync_tolerance_ns = capture::HalfFramePeriodNs(30);
  // Per session camera (indexed like FrameDetections::camera), added to its device t_ns to put all
  // cameras on one clock: each camera's median of (host - device) timestamps, as `hanimcap
  // calibrate` aligns them (capture/clock_alignment.h). Needed because every camera stamps its
  // frames by its own clock (rendered sessions: offsets up to 50 ms, more than a frame at 30 fps).
  // Empty: all 0 (the cameras share one clock).
  std::vector<int64_t> clock_shift_ns;
  // Cameras that are not triggered together expose up to half a frame apart, and a limb at 2 m/s
  // moves 33 mm in 16 ms. So each sighting of a frame exposed dt before or after its instant is
  // moved by its corners' motion over dt, taken from the same tag in that camera's neighbouring
  // frame on the instant's side (the other side at an end or a gap over 2.5 frames): linear
  // interpolation in the image, which on a free-running rig lowers the MPJPE (docs/BENCHMARKS.md,
  // "Synchronisation").
  bool interpolate_to_instant = true;
  // Only for |dt| over this: smaller offsets are within what the timestamps can tell (a UVC
  // timestamp jitters by tenths of a millisecond, the clocks' alignment leaves as much), and moving
  // a sighting by them adds more noise than it takes away (on synchronised renders the reprojection
  // RMS rose when every offset was interpolated).
  int64_t min_interpolation_dt_ns = 2'000'000;

  // Throws std::invalid_argument naming the field for a negative sync_tolerance_ns or
  // min_interpolation_dt_ns.
  void Check() const;
};

struct GroupingStats {
  int frames = 0;
  int sightings = 0;
  int unknown_tags = 0;     // detections of tags not in the marker set (a board, another subject)
  int unknown_cameras = 0;  // tag detections from cameras the rig does not hold
  int interpolated = 0;     // sightings moved to their instant's time (interpolate_to_instant)
};

// Groups per-camera detections (capture::FrameDetections, in any order) into instants, after moving
// each camera's t_ns by its clock shift: the rig's first camera present in the detections sets the
// instants; the other cameras, in rig order, join each frame to the nearest instant within the
// tolerance that holds no nearer frame of theirs, and a frame that joins none (the reference
// dropped it) starts an instant of its own. So each instant holds at most one frame per camera.
// `camera_names` maps FrameDetections::camera (session index) to a name, matched against the rig.
// Undecoded frames and frames without subject tags still mark their instant, with no sightings
// (the solver flags such frames instead of losing them). Tags not in the marker set and cameras not
// in the rig are counted in `stats`, not errors. Throws std::invalid_argument for options that fail
// Check(), a camera index outside `camera_names` or a clock_shift_ns of another size.
std::vector<InstantObservations> GroupObservations(const std::vector<capture::FrameDetections>& detections,
                                                   const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                                   const hanim::MarkerSet& markers, const GroupingOptions& options = {},
                                                   GroupingStats* stats = nullptr);

// GroupObservations in its two steps, for grouping online (hanimcap live groups a window of recent
// frames again as each arrives and solves the instants no later frame can change).
struct InstantFrames {
  int64_t t_ns = 0;                // on the common clock (device t_ns + clock shift)
  std::vector<size_t> detections;  // indices into the detections, at most one per rig camera
};
// GroupObservations' instants, in time order, with its rules, arguments and exceptions; `stats`
// counts unknown_cameras only. *reference_shift_ns: the clock shift of the camera that set the
// instants (GroupObservations' t_ns = InstantFrames::t_ns less it).
std::vector<InstantFrames> GroupInstants(const std::vector<capture::FrameDetections>& detections,
                                         const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                         const GroupingOptions& options = {}, GroupingStats* stats = nullptr,
                                         int64_t* reference_shift_ns = nullptr);
// Per detection, the same camera's previous and next frames by time (indices into the
// detections, -1 at the ends).
struct FrameNeighbours {
  long prev = -1;
  long next = -1;
};
std::vector<FrameNeighbours> CameraNeighbours(const std::vector<capture::FrameDetections>& detections);

// What moving sightings to their instant's time needs (GroupingOptions::interpolate_to_instant).
struct SightingTiming {
  std::vector<FrameNeighbours> neighbours;  // CameraNeighbours of the detections
  std::vector<int64_t> clock_shift_ns;      // as GroupingOptions'
  int64_t max_gap_ns = 0;                   // a neighbour further away in time is not used
  int64_t min_dt_ns = 0;                    // GroupingOptions::min_interpolation_dt_ns
};

// The frames of `instant` (InstantObservations::frames).
std::vector<InstantFrame> FramesOfInstant(const InstantFrames& instant,
                                          const std::vector<capture::FrameDetections>& detections,
                                          const std::vector<std::string>& camera_names, const calib::Rig& rig);

// Sorts sightings by (rig_camera, tag), the order InstantObservations keeps them in.
void SortSightings(std::vector<TagSighting>* sightings);

// The sightings of the marker set's tags in `instant`'s decoded detections, sorted by (camera, tag),
// moved to the instant's time when `timing` is given; `stats` adds to sightings, unknown_tags and
// interpolated.
std::vector<TagSighting> InstantSightings(const InstantFrames& instant,
                                          const std::vector<capture::FrameDetections>& detections,
                                          const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                          const hanim::MarkerSet& markers, GroupingStats* stats = nullptr,
                                          const SightingTiming* timing = nullptr);

}  // namespace hanimcap::solve
