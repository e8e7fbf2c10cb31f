#include "capture/tag_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <apriltag/apriltag.h>

// apriltag 3.3 exports its quad search (apriltag_quad_thresh.c) but declares it in no installed
// header; its result holds `struct quad`, which apriltag.h declares.
extern "C" zarray_t* apriltag_quad_thresh(apriltag_detector_t* td, image_u8_t* im);

#include "capture/corner_refine.h"
#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

// What an unrefined corner is worth to a solver: apriltag's corners (shifted to OpenCV's
// convention) are within a few tenths of a pixel on sharp tags but worse with blur, so 1 px^2
// keeps them from outweighing refined corners (whose variance is ~1e-3 px^2).
constexpr double kUnrefinedCornerVariance = 1.0;

// The quad search leaves each quad's homographies unset (the decode computes them). Should one be
// set, it is one calloc'd block (apriltag 3.3's matd_create), and libapriltag does not export
// matd_destroy.
void DestroyQuads(zarray_t* quads) {
  for (int i = 0; i < zarray_size(quads); ++i) {
    struct quad* q;
    zarray_get_volatile(quads, i, &q);
    std::free(q->H);
    std::free(q->Hinv);
  }
  zarray_destroy(quads);
}

}  // namespace

void TagDetectorOptions::Check() const {
  util::CheckOption(IsDetectableFamily(family), "TagDetectorOptions::family", family,
                    "must be one of " + DetectableFamilyNames());
  util::CheckOption(std::isfinite(quad_decimate) && quad_decimate >= 1, "TagDetectorOptions::quad_decimate",
                    quad_decimate, "must be at least 1 (1: no decimation) and finite");
  util::CheckOption(std::isfinite(quad_sigma), "TagDetectorOptions::quad_sigma", quad_sigma,
                    "must be finite (0: no blur, below 0: sharpening)");
  util::CheckOption(max_hamming >= 0 && max_hamming <= 2, "TagDetectorOptions::max_hamming", max_hamming,
                    "must be 0, 1 or 2 (apriltag 3.3 corrects at most 2 bits)");
  refine.Check();
}

struct TagDetector::Apriltag {
  ApriltagFamilyPtr family{nullptr, nullptr};
  apriltag_detector_t* detector = nullptr;
  ~Apriltag() {
    if (detector) apriltag_detector_destroy(detector);  // before the family it points to
  }
};

TagDetector::TagDetector(const TagDetectorOptions& options)
    : options_(options), apriltag_(std::make_unique<Apriltag>()) {
  options.Check();
  apriltag_->family = CreateApriltagFamily(options.family);
  // The refinement's band must stay within the family's border cell.
  options_.refine.cells_across = apriltag_->family->width_at_border;
  apriltag_->detector = apriltag_detector_create();
  // Bits corrected in the decode table: what we accept, not apriltag's default of 2, whose table is
  // larger and whose extra decodes we would refuse anyway.
  apriltag_detector_add_family_bits(apriltag_->detector, apriltag_->family.get(), options.max_hamming);
  apriltag_->detector->nthreads = 1;
  apriltag_->detector->quad_sigma = static_cast<float>(options.quad_sigma);
  apriltag_->detector->decode_sharpening = options.decode_sharpening;
  apriltag_->detector->refine_edges = true;
  apriltag_->detector->qtp.min_white_black_diff = options.min_white_black_diff;
}

TagDetector::~TagDetector() = default;

void TagDetector::Detect(const cv::Mat& gray, FrameDetections* frame, const cv::Rect& roi) {
  std::vector<TagObservation> found;
  DetectInRegion(gray, roi.empty() ? cv::Rect(0, 0, gray.cols, gray.rows) : roi, options_.quad_decimate, &found,
                 &frame->rejected);
  frame->duplicate_ids.clear();
  frame->rejected[static_cast<int>(Rejection::kDuplicate)] += RemoveDuplicateIds(&found, &frame->duplicate_ids);
  for (TagObservation& t : found) {
    t.camera = frame->camera;
    t.seq = frame->seq;
    t.t_ns = frame->t_ns;
  }
  frame->tags = std::move(found);
}

void TagDetector::DetectInRegion(const cv::Mat& gray, const cv::Rect& roi, double quad_decimate,
                                 std::vector<TagObservation>* found, std::array<int, kNumRejections>* rejected) {
  if (gray.type() != CV_8UC1)
    throw std::invalid_argument("TagDetector: the image must be 8-bit single-channel gray (CV_8UC1)");
  const cv::Rect r = roi & cv::Rect(0, 0, gray.cols, gray.rows);
  if (r.empty()) return;
  // A view of the region, no copy: apriltag walks rows by stride.
  image_u8_t view{r.width, r.height, static_cast<int32_t>(gray.step[0]),
                  const_cast<uint8_t*>(gray.ptr<uint8_t>(r.y) + r.x)};
  apriltag_detector_t* td = apriltag_->detector;
  td->quad_decimate = static_cast<float>(quad_decimate);
  // Owned here so that a refinement that throws (a caller's lens model may) does not leak them.
  const std::unique_ptr<zarray_t, void (*)(zarray_t*)> owned(apriltag_detector_detect(td, &view),
                                                             apriltag_detections_destroy);
  zarray_t* detections = owned.get();
  const auto reject = [&](Rejection why) { ++(*rejected)[static_cast<int>(why)]; };
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* det;
    zarray_get(detections, i, &det);
    if (det->hamming > options_.max_hamming || det->decision_margin < options_.min_margin) {
      reject(Rejection::kWeakDecode);
      continue;
    }
    // apriltag puts the centre of the top-left pixel at (0.5, 0.5); ours is at (0, 0).
    std::array<Eigen::Vector2d, 4> corners;
    for (int k = 0; k < 4; ++k) corners[k] = {det->p[k][0] + r.x - 0.5, det->p[k][1] + r.y - 0.5};
    Rejection why;
    if (!CheckQuadShape(corners, gray.cols, gray.rows, options_, &why)) {
      reject(why);
      continue;
    }
    TagObservation obs;
    obs.family = options_.family;
    obs.id = det->id;
    obs.margin = det->decision_margin;
    obs.hamming = det->hamming;
    obs.corners = corners;
    obs.corner_cov.fill(Eigen::Matrix2d::Identity() * kUnrefinedCornerVariance);
    if (options_.refine_corners) {
      // A tag apriltag decodes this well is there: when our edges cannot be fitted, its corners are
      // kept, worth less to a solver, and the reason with them.
      const CornerRefinement refined = RefineTagCorners(gray, corners, options_.refine);
      if (!refined.ok) {
        obs.unrefined = refined.failure;
      } else if (!CheckQuadShape(refined.corners, gray.cols, gray.rows, options_, &why)) {
        // The fit moved a corner onto the border or out of shape: not the tag's square.
        reject(why);
        continue;
      } else {
        obs.corners = refined.corners;
        obs.corner_cov = refined.corner_cov;
      }
    }
    found->push_back(std::move(obs));
  }
}

std::vector<std::array<Eigen::Vector2d, 4>> TagDetector::FindQuads(const cv::Mat& gray, const cv::Rect& roi) {
  if (gray.type() != CV_8UC1)
    throw std::invalid_argument("TagDetector: the image must be 8-bit single-channel gray (CV_8UC1)");
  std::vector<std::array<Eigen::Vector2d, 4>> out;
  const cv::Rect r = roi & cv::Rect(0, 0, gray.cols, gray.rows);
  if (r.width < 4 || r.height < 4) return out;
  image_u8_t view{r.width, r.height, static_cast<int32_t>(gray.step[0]),
                  const_cast<uint8_t*>(gray.ptr<uint8_t>(r.y) + r.x)};
  apriltag_detector_t* td = apriltag_->detector;
  if (!td->wp) {
    // The quad search runs on the detector's worker pool, which apriltag_detector_detect makes on
    // first use (libapriltag does not export workerpool_create): one detection of a blank image.
    uint8_t blank[16 * 16] = {};
    image_u8_t tiny{16, 16, 16, blank};
    apriltag_detections_destroy(apriltag_detector_detect(td, &tiny));
  }
  const std::unique_ptr<zarray_t, void (*)(zarray_t*)> quads(apriltag_quad_thresh(td, &view), DestroyQuads);
  for (int i = 0; i < zarray_size(quads.get()); ++i) {
    struct quad* q;
    zarray_get_volatile(quads.get(), i, &q);
    std::array<Eigen::Vector2d, 4> corners;
    // apriltag puts the centre of the top-left pixel at (0.5, 0.5); ours is at (0, 0).
    for (int k = 0; k < 4; ++k) corners[k] = {q->p[k][0] + r.x - 0.5, q->p[k][1] + r.y - 0.5};
    out.push_back(corners);
  }
  return out;
}

int RemoveDuplicateIds(std::vector<TagObservation>* tags, std::vector<int>* duplicate_ids) {
  std::stable_sort(tags->begin(), tags->end(),
                   [](const TagObservation& a, const TagObservation& b) { return a.id < b.id; });
  std::vector<TagObservation> unique;
  unique.reserve(tags->size());
  int removed = 0;
  for (size_t i = 0; i < tags->size();) {
    size_t j = i;
    while (j < tags->size() && (*tags)[j].id == (*tags)[i].id) ++j;
    if (j - i == 1) {
      unique.push_back(std::move((*tags)[i]));
    } else {
      duplicate_ids->push_back((*tags)[i].id);
      removed += static_cast<int>(j - i);
    }
    i = j;
  }
  std::sort(duplicate_ids->begin(), duplicate_ids->end());
  duplicate_ids->erase(std::unique(duplicate_ids->begin(), duplicate_ids->end()), duplicate_ids->end());
  *tags = std::move(unique);
  return removed;
}

bool CheckQuadShape(const std::array<Eigen::Vector2d, 4>& corners, int width, int height,
                    const TagDetectorOptions& options, Rejection* why) {
  for (const Eigen::Vector2d& c : corners) {
    if (!(c.x() >= options.border_px && c.y() >= options.border_px && c.x() <= width - 1 - options.border_px &&
          c.y() <= height - 1 - options.border_px)) {
      *why = Rejection::kBorder;
      return false;
    }
  }
  std::array<double, 4> side;
  for (int k = 0; k < 4; ++k) side[k] = (corners[(k + 1) % 4] - corners[k]).norm();
  if (ShortestSidePx(corners) < options.min_side_px ||
      std::max(side[0], side[2]) > options.max_opposite_side_ratio * std::min(side[0], side[2]) ||
      std::max(side[1], side[3]) > options.max_opposite_side_ratio * std::min(side[1], side[3])) {
    *why = Rejection::kShape;
    return false;
  }
  // Convex with every interior angle in range: the turn at each corner has the same sign.
  const double cos_min = std::cos(options.min_angle_deg * std::numbers::pi / 180);
  const double cos_max = std::cos(options.max_angle_deg * std::numbers::pi / 180);
  int sign = 0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = corners[(k + 3) % 4] - corners[k], b = corners[(k + 1) % 4] - corners[k];
    const double cross = a.x() * b.y() - a.y() * b.x();
    const int s = cross > 0 ? 1 : -1;
    const double cos_angle = a.dot(b) / (a.norm() * b.norm());
    if (cross == 0 || (sign != 0 && s != sign) || cos_angle > cos_min || cos_angle < cos_max) {
      *why = Rejection::kShape;
      return false;
    }
    sign = s;
  }
  return true;
}

}  // namespace hanimcap::capture
