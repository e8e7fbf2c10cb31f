// What the tag detector reports: one observed AprilTag in one frame, and everything found (or
// refused) in one frame of one camera. The detector's output file, tags.jsonl, is one
// FrameDetections per line.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace hanimcap::capture {

// Why capture::RefineTagCorners failed on a tag: the detector keeps a tag apriltag decodes well with
// apriltag's corners instead, and says why.
enum class RefineFailure {
  kNone,
  kNotRefinable,    // not an 8-bit gray image, a corner not finite, a side too short for its window
  kOutsideImage,    // a side's search window leaves the image
  kNoEdge,          // too few crossings of an edge to fit its line
  kNoCorner,        // neighbouring lines nearly parallel, or a corner the lens cannot map
  kLowContrast,     // an edge weaker than min_contrast, or the sides disagree on which side is dark
  kUnevenContrast,  // a side much weaker than the strongest (min_contrast_ratio)
  kCurvedEdge,      // an edge's crossings scatter about its line (max_edge_rms_px)
  kMovedTooFar,     // a corner moved further than search_px + max_move_slack_px
};
constexpr int kNumRefineFailures = 9;
// "not-refinable", "outside-image", "no-edge", "no-corner", "low-contrast", "uneven-contrast",
// "curved-edge", "moved-too-far" ("none" for kNone).
const char* RefineFailureName(RefineFailure failure);

// How a tag was found where a body model predicted it (solve's predicted sightings, capture/tag_search.h)
// rather than by the detector's own search: kQuad, apriltag found its quad there but could not
// decode it; kAligned, no quad, the tag's own pattern was aligned to the pixels.
enum class Prediction { kNone, kQuad, kAligned };
const char* PredictionName(Prediction prediction);  // "none", "quad", "aligned"

struct TagObservation {
  int camera = 0;  // index into the session's cameras
  uint64_t seq = 0;
  int64_t t_ns = 0;
  std::string family = "tag36h11";
  int id = 0;
  // The black square's corners in pixels, OpenCV's convention (the centre of the top-left pixel is
  // (0, 0)), in apriltag's order: bottom-left of the printed tag first, then counter-clockwise as
  // printed (docs/SYNTH.md). Refined to sub-pixel accuracy by capture::RefineTagCorners.
  std::array<Eigen::Vector2d, 4> corners;
  // Covariance of each corner in px^2, from the edge fits that made it. A solver weights the corner
  // by its inverse; a corner that was not refined gets a large isotropic covariance.
  std::array<Eigen::Matrix2d, 4> corner_cov;
  // apriltag's decision_margin; for tracked tags the margin of our code check; for predicted tags
  // how much better the tag's own code explains the pixels than any other (TagSearchResult::code_gap).
  double margin = 0;
  int hamming = 0;       // bits corrected in the decode
  bool tracked = false;  // found by following the tag from the last frame, not by a full search
  // kNone: the corners are our refinement's (or apriltag's, where TagDetectorOptions::refine_corners
  // is off). Otherwise why the refinement failed, and the corners are apriltag's, with a covariance
  // that says they are worse.
  RefineFailure unrefined = RefineFailure::kNone;
  Prediction predicted = Prediction::kNone;
};

// Where an observation came from, for scoring by source: "decoded" (the detector's search),
// "tracked", "predicted-quad" or "aligned".
const char* ObservationSourceName(const TagObservation& tag);

// Why a candidate was not reported as a TagObservation.
enum class Rejection {
  kBorder,      // the quad touches or leaves the image border
  kWeakDecode,  // decision margin too low or too many bits corrected
  kShape,       // not a plausible projection of a square: too small, not convex, too skewed
  kDuplicate,   // the same id twice in one frame: both are reported in `duplicate_ids`, neither kept
};
const char* RejectionName(Rejection rejection);  // "border", "weak-decode", "shape", "duplicate"
constexpr int kNumRejections = 4;

struct FrameDetections {
  int camera = 0;  // the session's camera index (solve's TagSighting holds a rig index)
  uint64_t seq = 0;
  int64_t t_ns = 0;
  // False when the frame could not be decoded (corrupt or truncated JPEG): no tags, and `error`
  // says what was wrong.
  bool decoded = true;
  std::string error;
  bool full_search = true;                     // the whole image was searched (not only around tracked tags)
  std::vector<TagObservation> tags;            // sorted by id
  std::vector<int> duplicate_ids;              // ids seen more than once (not in `tags`)
  std::array<int, kNumRejections> rejected{};  // candidates refused, by Rejection
};

// The shortest side of a tag's quad, px: how small the tag looks, which decides whether it can be
// detected (TagDetectorOptions::min_side_px), counts as visible (bench detect) or is trusted for its
// depth (subject calibration).
double ShortestSidePx(const std::array<Eigen::Vector2d, 4>& corners);

// One JSON object (one line, no newline) for a FrameDetections; `camera_name` names the camera.
// {"camera":"cam0","seq":12,"t_ns":...,"decoded":true,"full_search":true,
//  "tags":[{"family":"tag36h11","id":5,"corners":[[u,v],...],"cov":[[xx,xy,yy],...],
//           "margin":81.2,"hamming":0,"tracked":false}],"duplicate_ids":[],"rejected":{"border":1,...}}
// A tag kept with apriltag's corners has "unrefined":"<RefineFailureName>" after "tracked"; a tag found
// at a prediction has "predicted":"quad"|"aligned" last.
std::string DetectionsToJsonLine(const FrameDetections& frame, const std::string& camera_name);

// Reads a tags.jsonl written by DetectionsToJsonLine. `cameras` maps names to indices (the
// session's camera order). Throws util::FormatError naming the file, line and field for anything
// malformed or an unknown camera name.
std::vector<FrameDetections> ReadDetections(const std::string& path, const std::vector<std::string>& cameras);

}  // namespace hanimcap::capture
