// Following tags from frame to frame, so that most frames cost a few small checks instead of a
// full detection: each tag's quad is predicted (constant velocity), refined at the prediction and
// its code re-read there; tags that fail get a detection in a small region around the prediction;
// a full-frame detection every few frames (and whenever too few tags follow) finds new tags.
#pragma once

#include <map>

#include "capture/frame.h"
#include "capture/tag_detector.h"
#include "capture/tag_observation.h"

namespace hanimcap::capture {

// The defaults (the subject searched every 4th frame, the image every 16th, tracks held 6 frames)
// miss about as many tags as they find beyond the full search, at a fraction of its cost, on the
// detection benchmark's frames (docs/BENCHMARKS.md).
struct TagTrackerOptions {
  TagDetectorOptions detector;
  bool tracking = true;  // false: a full detection in every frame
  // A detection over the subject (the box around every followed tag, grown by subject_margin of its
  // size on each side) at least every this many frames: new tags appear within this delay.
  int full_search_every = 4;
  double subject_margin = 0.3;
  // A detection over the whole image at least every this many frames, and whenever nothing is
  // followed: a subject entering the view, or tags far from the others.
  int global_search_every = 16;
  // Also a search when fewer tags were followed than this fraction of the last search's.
  double min_tracked_fraction = 0.9;
  // Prediction search: the refinement looks this far across each predicted edge, px.
  double track_search_px = 3.0;
  // Region searched around a tag whose prediction failed: the predicted quad's box grown by this
  // fraction of its size on each side, plus track_search_px.
  double region_growth = 1.0;
  int lost_after = 6;  // a tag not seen in this many frames after its last (seq, dropped ones too) is forgotten
  // A followed tag's code must read with at most this many wrong bits and this margin.
  int max_track_hamming = 1;
  double min_track_margin = 15;

  // Check(): throws std::invalid_argument naming the field for a full_search_every,
  // global_search_every or lost_after below 1, a subject_margin or region_growth that is negative
  // or not a number, a track_search_px that is not positive and finite, and whatever the
  // detector's Check() refuses.
  void Check() const;
};

struct TagTrackerStats {
  int frames = 0;
  int full_searches = 0;    // searches of the subject or the whole image
  int global_searches = 0;  // of those, of the whole image
  int tracked = 0;          // observations found by prediction and code check
  int region_searches = 0;  // regions detected in after a failed prediction
  int region_found = 0;
  int lost = 0;  // tracks given up
};

// One camera's tags over time. Not thread-safe: one tracker (and its detector) per camera thread.
class TagTracker {
 public:
  // Throws std::invalid_argument for options that fail Check().
  explicit TagTracker(const TagTrackerOptions& options = {});

  // Detects the tags in `frame` (gray decoded; an empty gray or a decode-flagged frame gives
  // decoded=false and leaves the tracks as they were). Frames must come in order.
  FrameDetections Process(const Frame& frame);

  const TagTrackerStats& stats() const { return stats_; }
  const TagTrackerOptions& options() const { return options_; }

 private:
  struct Track {
    std::array<Eigen::Vector2d, 4> corners;   // last seen
    std::array<Eigen::Vector2d, 4> velocity;  // px per frame
    uint64_t last_seq = 0;
  };

  // Throws std::invalid_argument for a frame that is not after the last one.
  void CheckInOrder(const Frame& frame) const;
  // The frames since the last one (1 for the first), and the tracks too old for frame `seq` gone.
  uint64_t StartFrame(uint64_t seq);
  // Whether this frame searches the whole image: no tracking, nothing followed, or its turn.
  bool GlobalSearchDue(uint64_t gap) const;
  // This frame's tags into *found: followed from their tracks, and a search (of the whole image
  // when `global`, else of the subject) when one is due or too few tags followed, merged. Returns
  // whether it searched.
  bool FindTags(const cv::Mat& gray, uint64_t seq, uint64_t gap, bool global, std::vector<TagObservation>* found,
                std::array<int, kNumRejections>* rejected);
  // Follows every track whose id is not in `already`; returns how many were found.
  int FollowTracks(const cv::Mat& gray, uint64_t seq, const std::vector<TagObservation>& already,
                   std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected);
  // The box around every tracked tag, grown by subject_margin, inside the image.
  cv::Rect SubjectBox(const cv::Size& image) const;
  // Looks for the tag `id` of `track` in frame `seq` (prediction, then a region search), appending
  // it to *found; false when it was not found, or only with apriltag's corners (the schedule's
  // count of followed tags leaves those out, so that a full search comes as it would without them).
  bool Follow(const cv::Mat& gray, int id, const Track& track, uint64_t seq, std::vector<TagObservation>* found,
              std::array<int, kNumRejections>* rejected);
  // The tracks moved to this frame's tags (new ones started); ids seen twice dropped.
  void UpdateTracks(const FrameDetections& detections);
  // The search schedule's counters after a frame that searched (`full`, `global`) or not.
  void AdvanceSchedule(bool full, bool global, uint64_t gap, size_t found);

  TagTrackerOptions options_;
  TagDetector detector_;
  std::map<int, Track> tracks_;  // by id
  TagTrackerStats stats_;
  uint64_t frames_since_full_ = 0;  // frames of the camera (seq), dropped ones too
  uint64_t frames_since_global_ = 0;
  size_t last_full_count_ = 0;
  bool have_last_ = false;
  uint64_t last_seq_ = 0;
};

}  // namespace hanimcap::capture
