// AprilTag detection in one image (or a region of it) with Debian's apriltag 3.3, followed by our
// own sub-pixel corners and the checks that keep bad quads away from a solver.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "capture/apriltag_family.h"
#include "capture/corner_refine.h"
#include "capture/tag_observation.h"

namespace hanimcap::capture {

struct TagDetectorOptions {
  std::string family = "tag36h11";
  // apriltag's quad search runs on an image decimated by this factor (the decode always uses full
  // resolution). apriltag's default of 2 loses tags under ~20 px; 1.5 finds nearly all that 1 finds,
  // at half its cost (docs/BENCHMARKS.md).
  double quad_decimate = 1.5;
  // apriltag's quad search ignores edges weaker than this, DN. Its default of 5 makes it fit quads
  // to every faint texture of the background: 20 makes the search several times faster without
  // losing a tag (docs/BENCHMARKS.md). A tag whose black and white differ by less than 20 DN
  // would be refused by the corner refinement anyway (CornerRefineOptions::min_contrast).
  int min_white_black_diff = 20;
  double quad_sigma = 0;            // Gaussian blur before the quad search, px (0: none)
  double decode_sharpening = 0.25;  // apriltag's default
  // Weak decodes are refused: apriltag's decision_margin below this, or more bits corrected. On
  // renders every detection at the true place has a margin well above this, and the weak ones are
  // the right id at the wrong place (small, partly hidden or smeared tags; docs/BENCHMARKS.md).
  double min_margin = 40;
  int max_hamming = 1;
  // A quad with any corner closer than this to the image edge is refused: apriltag reports tags cut
  // by the border with corners on the border, not where the square's corners are.
  double border_px = 4;
  // Shape checks: shortest side, smallest and largest interior angle (a square seen at up to ~75
  // degrees of tilt stays inside), and the ratio of opposite sides.
  double min_side_px = 8;
  double min_angle_deg = 30;
  double max_angle_deg = 150;
  double max_opposite_side_ratio = 3;
  bool refine_corners = true;  // false: apriltag's corners, only shifted to OpenCV's convention
  // cells_across is taken from the family; a lens (one camera's: a detector serves one camera, and
  // DetectPipelineOptions::lens sets it per camera) is used by the tracker's refinements too.
  CornerRefineOptions refine;

  // Check(): throws std::invalid_argument naming the field for a family hanimcap does not detect, a
  // quad_decimate below 1 or not finite, a quad_sigma that is not finite, a max_hamming outside
  // 0-2, and whatever refine's Check() refuses.
  void Check() const;
};

// One apriltag detector and family: not thread-safe, so one per thread (apriltag 3.3 races when a
// detector runs threads of its own; nthreads is fixed at 1).
class TagDetector {
 public:
  // Throws std::invalid_argument for options that fail Check() (an unknown family: naming the
  // supported ones).
  explicit TagDetector(const TagDetectorOptions& options = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  const TagDetectorOptions& options() const { return options_; }

  // Detects every tag in `gray` (CV_8UC1), or only inside `roi` when it is not empty (corners are
  // still in full-image pixels; the border check applies to the image's border, not the roi's).
  // Fills frame->tags (sorted by id), frame->duplicate_ids and frame->rejected; camera, seq and
  // t_ns are copied into each observation from *frame.
  void Detect(const cv::Mat& gray, FrameDetections* frame, const cv::Rect& roi = {});

  // Like Detect for one region, appending accepted candidates to *found without the duplicate
  // check (the tracker merges regions first). Rejections are added to *rejected.
  void DetectInRegion(const cv::Mat& gray, const cv::Rect& roi, double quad_decimate,
                      std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected);

  // apriltag's quads in `roi` of `gray` at full resolution, before any decoding (so also those too
  // small or blurred to decode): four corners each, in full-image pixels and OpenCV's convention,
  // in apriltag's winding but from an arbitrary first corner (no code was read to fix it).
  std::vector<std::array<Eigen::Vector2d, 4>> FindQuads(const cv::Mat& gray, const cv::Rect& roi);

 private:
  struct Apriltag;  // the apriltag 3.3 detector and family
  TagDetectorOptions options_;
  std::unique_ptr<Apriltag> apriltag_;
};

// Moves every id that occurs more than once in *tags to *duplicate_ids (sorted, once each) and
// sorts the rest by id; returns the number of observations removed.
int RemoveDuplicateIds(std::vector<TagObservation>* tags, std::vector<int>* duplicate_ids);

// The checks of TagDetectorOptions on a quad (OpenCV convention) in an image of width x height;
// nullopt-like: returns true and leaves *why unset when the quad passes.
bool CheckQuadShape(const std::array<Eigen::Vector2d, 4>& corners, int width, int height,
                    const TagDetectorOptions& options, Rejection* why);

}  // namespace hanimcap::capture
