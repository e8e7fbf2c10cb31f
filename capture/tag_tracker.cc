#include "capture/tag_tracker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "capture/corner_refine.h"
#include "capture/tag_code.h"
#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

// Two observations of one id show the same tag when no corner is further apart than a quarter of
// the shorter side: a tag's neighbour or a second print is always further away than that.
bool SamePlace(const TagObservation& a, const TagObservation& b) {
  double side = 1e300;
  for (int k = 0; k < 4; ++k) side = std::min(side, (a.corners[(k + 1) % 4] - a.corners[k]).norm());
  for (int k = 0; k < 4; ++k)
    if ((a.corners[k] - b.corners[k]).norm() > 0.25 * side) return false;
  return true;
}

// Why a frame without a gray image was not searched, from its flags.
std::string UndecodedReason(uint32_t flags) {
  return (flags & kFlagTruncatedJpeg) ? "truncated JPEG (no SOI or EOI marker)"
         : (flags & kFlagCrcError)    ? "payload does not match its checksum"
                                      : "the frame did not decode to a gray image";
}

// The options once they pass Check(), so that the tracker's are checked before its detector is made.
const TagTrackerOptions& Checked(const TagTrackerOptions& options) {
  options.Check();
  return options;
}

}  // namespace

void TagTrackerOptions::Check() const {
  detector.Check();
  util::CheckOption(full_search_every >= 1, "TagTrackerOptions::full_search_every", full_search_every,
                    "must be at least 1");
  util::CheckOption(subject_margin >= 0, "TagTrackerOptions::subject_margin", subject_margin, "must be at least 0");
  util::CheckOption(global_search_every >= 1, "TagTrackerOptions::global_search_every", global_search_every,
                    "must be at least 1");
  util::CheckOption(std::isfinite(track_search_px) && track_search_px > 0, "TagTrackerOptions::track_search_px",
                    track_search_px, "must be a positive, finite number of pixels");
  util::CheckOption(region_growth >= 0, "TagTrackerOptions::region_growth", region_growth, "must be at least 0");
  util::CheckOption(lost_after >= 1, "TagTrackerOptions::lost_after", lost_after, "must be at least 1");
}

TagTracker::TagTracker(const TagTrackerOptions& options) : options_(Checked(options)), detector_(options.detector) {}

bool TagTracker::Follow(const cv::Mat& gray, int id, const Track& track, uint64_t seq,
                        std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected) {
  const TagDetectorOptions& det = detector_.options();
  const double frames = static_cast<double>(seq - track.last_seq);
  std::array<Eigen::Vector2d, 4> predicted;
  for (int k = 0; k < 4; ++k) predicted[k] = track.corners[k] + frames * track.velocity[k];
  Rejection why;
  // A tag predicted onto the border is leaving the view: whatever is found there would be refused.
  if (!CheckQuadShape(predicted, gray.cols, gray.rows, det, &why) && why == Rejection::kBorder) return false;

  // Refine at the prediction and re-read the code there: a few hundred samples instead of a
  // detection. Without refinement there is nothing to lock the prediction on to, so such a
  // tracker goes straight to the region search.
  if (det.refine_corners) {
    CornerRefineOptions refine = det.refine;
    refine.search_px = options_.track_search_px;
    const CornerRefinement r = RefineTagCorners(gray, predicted, refine);
    if (r.ok && CheckQuadShape(r.corners, gray.cols, gray.rows, det, &why)) {
      const CodeCheck code = CheckTagCode(gray, r.corners, det.family, id);
      if (code.hamming <= options_.max_track_hamming && code.margin >= options_.min_track_margin) {
        TagObservation obs;
        obs.family = det.family;
        obs.id = id;
        obs.corners = r.corners;
        obs.corner_cov = r.corner_cov;
        obs.margin = code.margin;
        obs.hamming = code.hamming;
        obs.tracked = true;
        found->push_back(std::move(obs));
        ++stats_.tracked;
        return true;
      }
    }
  }

  // The prediction missed (fast motion, a turn, blur): a full-resolution detection in a box around
  // it. Other ids found there are left to their own tracks or the next full search.
  Eigen::Vector2d lo = predicted[0], hi = predicted[0];
  for (const Eigen::Vector2d& c : predicted) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const double grow = options_.region_growth * (hi - lo).maxCoeff() + options_.track_search_px;
  const cv::Rect box(
      cv::Point(static_cast<int>(std::floor(lo.x() - grow)), static_cast<int>(std::floor(lo.y() - grow))),
      cv::Point(static_cast<int>(std::ceil(hi.x() + grow)) + 1, static_cast<int>(std::ceil(hi.y() + grow)) + 1));
  ++stats_.region_searches;
  std::vector<TagObservation> candidates;
  detector_.DetectInRegion(gray, box, det.quad_decimate, &candidates, rejected);
  bool any = false, refined = false;
  for (TagObservation& c : candidates) {
    if (c.id != id) continue;
    c.tracked = true;
    any = true;
    refined = refined || c.unrefined == RefineFailure::kNone;
    found->push_back(std::move(c));
  }
  stats_.region_found += any;
  // Found only with apriltag's corners: kept, but not followed well enough to put off a full search.
  return refined;
}

void TagTracker::CheckInOrder(const Frame& frame) const {
  if (have_last_ && frame.seq <= last_seq_)
    throw std::invalid_argument("tag tracker of camera " + std::to_string(frame.camera) + ": frame " +
                                std::to_string(frame.seq) + " after frame " + std::to_string(last_seq_) +
                                " (frames must come in order)");
}

uint64_t TagTracker::StartFrame(uint64_t seq) {
  // The schedule and the tracks' ages count the camera's frames, dropped ones too (a gap in seq):
  // after a long gap, or in a session that keeps only some frames, nothing predicted is trusted.
  const uint64_t gap = have_last_ ? seq - last_seq_ : 1;
  have_last_ = true;
  last_seq_ = seq;
  std::erase_if(tracks_, [&](const auto& entry) {
    const bool stale = seq - entry.second.last_seq > static_cast<uint64_t>(options_.lost_after);
    stats_.lost += stale;
    return stale;
  });
  return gap;
}

bool TagTracker::GlobalSearchDue(uint64_t gap) const {
  return !options_.tracking || tracks_.empty() ||
         frames_since_global_ + gap >= static_cast<uint64_t>(options_.global_search_every);
}

int TagTracker::FollowTracks(const cv::Mat& gray, uint64_t seq, const std::vector<TagObservation>& already,
                             std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected) {
  int followed = 0;
  for (const auto& [id, track] : tracks_) {
    const bool known = std::any_of(already.begin(), already.end(), [&](const TagObservation& o) { return o.id == id; });
    if (!known) followed += Follow(gray, id, track, seq, found, rejected);
  }
  return followed;
}

bool TagTracker::FindTags(const cv::Mat& gray, uint64_t seq, uint64_t gap, bool global,
                          std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected) {
  const TagDetectorOptions& det = detector_.options();
  bool full = global || frames_since_full_ + gap >= static_cast<uint64_t>(options_.full_search_every);
  // The subject's box before following moves the tracks: where this frame's tags can be.
  const cv::Rect search = global ? cv::Rect(0, 0, gray.cols, gray.rows) : SubjectBox(gray.size());
  bool tried = false;
  if (!full) {
    const int followed = FollowTracks(gray, seq, {}, found, rejected);
    tried = true;
    full = followed < options_.min_tracked_fraction * static_cast<double>(last_full_count_);
  }
  if (full) {
    std::vector<TagObservation> all;
    detector_.DetectInRegion(gray, search, det.quad_decimate, &all, rejected);
    ++stats_.full_searches;
    stats_.global_searches += global;
    if (options_.tracking && !tried)
      FollowTracks(gray, seq, all, found, rejected);  // keep what the full pass misses (small tags)
    // Where the full pass and a track found one tag, the detection's observation is kept.
    std::erase_if(*found, [&](const TagObservation& t) {
      return std::any_of(all.begin(), all.end(),
                         [&](const TagObservation& a) { return a.id == t.id && SamePlace(a, t); });
    });
    found->insert(found->end(), std::make_move_iterator(all.begin()), std::make_move_iterator(all.end()));
  }
  return full;
}

void TagTracker::UpdateTracks(const FrameDetections& detections) {
  // Constant velocity from the last two sightings; an id seen twice is followed no more.
  for (const TagObservation& t : detections.tags) {
    auto [it, is_new] = tracks_.try_emplace(t.id);
    Track& track = it->second;
    const double frames = static_cast<double>(detections.seq - track.last_seq);
    for (int k = 0; k < 4; ++k) {
      track.velocity[k] =
          is_new ? Eigen::Vector2d::Zero() : Eigen::Vector2d((t.corners[k] - track.corners[k]) / frames);
      track.corners[k] = t.corners[k];
    }
    track.last_seq = detections.seq;
  }
  for (int id : detections.duplicate_ids) tracks_.erase(id);
}

void TagTracker::AdvanceSchedule(bool full, bool global, uint64_t gap, size_t found) {
  if (full) {
    frames_since_full_ = 0;
    last_full_count_ = found;
  } else {
    frames_since_full_ += gap;
  }
  frames_since_global_ = global ? 0 : frames_since_global_ + gap;
}

FrameDetections TagTracker::Process(const Frame& frame) {
  FrameDetections out;
  out.camera = frame.camera;
  out.seq = frame.seq;
  out.t_ns = frame.t_ns;
  CheckInOrder(frame);
  ++stats_.frames;
  if (frame.gray.empty() || (frame.flags & kFlagDecodeError)) {
    out.decoded = false;
    out.full_search = false;
    out.error = UndecodedReason(frame.flags);
    return out;
  }
  const uint64_t gap = StartFrame(frame.seq);
  const bool global = GlobalSearchDue(gap);
  std::vector<TagObservation> found;
  const bool full = FindTags(frame.gray, frame.seq, gap, global, &found, &out.rejected);
  out.full_search = full;
  out.rejected[static_cast<int>(Rejection::kDuplicate)] += RemoveDuplicateIds(&found, &out.duplicate_ids);
  for (TagObservation& t : found) {
    t.camera = frame.camera;
    t.seq = frame.seq;
    t.t_ns = frame.t_ns;
  }
  out.tags = std::move(found);
  UpdateTracks(out);
  AdvanceSchedule(full, global, gap, out.tags.size());
  return out;
}

cv::Rect TagTracker::SubjectBox(const cv::Size& image) const {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const auto& [id, track] : tracks_) {
    for (const Eigen::Vector2d& c : track.corners) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
  }
  // Tags turn into view anywhere on the body, and a limb can swing well beyond the tags seen on
  // it: the margin is a fraction of the whole box, not of a tag.
  const Eigen::Vector2d grow = options_.subject_margin * (hi - lo) + Eigen::Vector2d::Constant(20);
  lo -= grow;
  hi += grow;
  const cv::Rect box(cv::Point(static_cast<int>(std::floor(lo.x())), static_cast<int>(std::floor(lo.y()))),
                     cv::Point(static_cast<int>(std::ceil(hi.x())) + 1, static_cast<int>(std::ceil(hi.y())) + 1));
  return box & cv::Rect(0, 0, image.width, image.height);
}

}  // namespace hanimcap::capture
