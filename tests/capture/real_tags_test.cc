// The detector on real photographs and camera frames of tag36h11 tags (tests/data/real/tags: where
// each comes from and its licence are in SOURCES.md), against plain apriltag 3.3 on the same gray
// image with the same quad search: every tag apriltag decodes is reported unless one of the
// detector's documented refusals applies to it, no id apriltag does not see, and corners near its.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <apriltag/apriltag.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/apriltag_family.h"
#include "capture/tag_detector.h"

namespace hanimcap::capture {
namespace {

const std::filesystem::path kCorpus = std::filesystem::path(HANIMCAP_SOURCE_DIR) / "tests/data/real/tags";

std::vector<std::filesystem::path> CorpusImages() {
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(kCorpus)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".jpg" || ext == ".png") images.push_back(entry.path());
  }
  std::sort(images.begin(), images.end());
  return images;
}

struct PlainDetection {
  int id = 0;
  double margin = 0;
  std::array<Eigen::Vector2d, 4> corners;  // shifted to OpenCV's pixel convention
};

// apriltag 3.3 as its documentation sets it up, with our quad search (no blur; decimation 1 unless
// asked) and one corrected bit: what a user of the plain library would get.
std::vector<PlainDetection> DetectWithPlainApriltag(const cv::Mat& gray, double quad_decimate = 1) {
  const ApriltagFamilyPtr family = CreateApriltagFamily("tag36h11");
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family.get(), 1);
  td->quad_decimate = static_cast<float>(quad_decimate);
  td->quad_sigma = 0;
  td->nthreads = 1;
  image_u8_t image{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]), gray.data};
  zarray_t* found = apriltag_detector_detect(td, &image);
  std::vector<PlainDetection> out;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d;
    zarray_get(found, i, &d);
    PlainDetection p;
    p.id = d->id;
    p.margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) p.corners[k] = {d->p[k][0] - 0.5, d->p[k][1] - 0.5};
    out.push_back(p);
  }
  apriltag_detections_destroy(found);
  apriltag_detector_destroy(td);
  return out;
}

// Which of the detector's refusals applies to a tag apriltag reports; empty when none does. These
// are by design: the same id twice in a frame, a weak decode, a quad at the border or too small.
std::string DocumentedRefusal(const PlainDetection& p, const std::vector<PlainDetection>& all, const cv::Mat& gray,
                              const TagDetectorOptions& options) {
  if (std::count_if(all.begin(), all.end(), [&](const PlainDetection& q) { return q.id == p.id; }) > 1)
    return "duplicate";
  if (p.margin < options.min_margin) return "weak-decode";
  Rejection why;
  if (!CheckQuadShape(p.corners, gray.cols, gray.rows, options, &why)) return RejectionName(why);
  return "";
}

// How far our corners may be from apriltag's: its corners carry its own edge refinement's error,
// which on real tags is a few tenths of a pixel (our refined corners differ from them by a median
// 0.21 px, at most 0.87 px on this corpus), and where we keep its corners its quad search, run
// with our threshold, finds nearly the same quad.
constexpr double kCornerTolerancePx = 1.0;

TEST(RealTags, EveryTagPlainApriltagDecodesIsFoundWithNoOtherIdAndCornersNearItsOwn) {
  const std::vector<std::filesystem::path> images = CorpusImages();
  ASSERT_GE(images.size(), 20u) << kCorpus;
  TagDetectorOptions options;
  options.quad_decimate = 1;  // apriltag's quad search as above: a comparison of everything after it
  TagDetector detector(options);
  int expected = 0, found = 0, refined = 0;
  std::map<std::string, int> refusals, unrefined;
  for (const std::filesystem::path& path : images) {
    SCOPED_TRACE(path.filename().string());
    const cv::Mat gray = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty());
    const std::vector<PlainDetection> plain = DetectWithPlainApriltag(gray);
    FrameDetections ours;
    detector.Detect(gray, &ours);
    for (const TagObservation& t : ours.tags) {
      const auto it = std::find_if(plain.begin(), plain.end(), [&](const PlainDetection& p) { return p.id == t.id; });
      ASSERT_NE(it, plain.end()) << "id " << t.id << " that plain apriltag does not see";
      for (int k = 0; k < 4; ++k)
        EXPECT_LT((t.corners[k] - it->corners[k]).norm(), kCornerTolerancePx) << "id " << t.id << " corner " << k;
      refined += t.unrefined == RefineFailure::kNone;
      ++unrefined[RefineFailureName(t.unrefined)];
    }
    for (const PlainDetection& p : plain) {
      const std::string refusal = DocumentedRefusal(p, plain, gray, options);
      if (!refusal.empty()) {
        ++refusals[refusal];
        continue;
      }
      ++expected;
      const bool reported =
          std::any_of(ours.tags.begin(), ours.tags.end(), [&](const TagObservation& t) { return t.id == p.id; });
      found += reported;
      EXPECT_TRUE(reported) << "id " << p.id << " (margin " << p.margin << ", side " << ShortestSidePx(p.corners)
                            << " px) that plain apriltag decodes";
    }
  }
  EXPECT_EQ(found, expected);
  // Our edge fit succeeds on most (measured 187 of 252: the rest have sides lit unevenly, edges a
  // lens or curled paper bends, or ~10 px sides too short to fit), and apriltag's corners stand in.
  EXPECT_GE(refined, 0.7 * found);
  std::string summary = "refused by design:";
  for (const auto& [why, n] : refusals) summary += " " + why + " " + std::to_string(n);
  summary += "; kept by refinement outcome:";
  for (const auto& [why, n] : unrefined) summary += " " + why + " " + std::to_string(n);
  ::testing::Test::RecordProperty("summary", summary);
  std::printf("%d of %d tags found, %d refined; %s\n", found, expected, refined, summary.c_str());
}

// The corpus's record of what apriltag read (apriltag_reference.json, made from Pillow's gray image
// by the program SOURCES.md describes) is what this machine's apriltag reads from OpenCV's gray
// image, but for tags at the limit of decoding: the two conversions round differently (measured:
// one 9.6 px tag of swatbotics_clipboard01 read from Pillow's only).
TEST(RealTags, PlainApriltagReadsWhatTheCorpusRecords) {
  std::ifstream in(kCorpus / "apriltag_reference.json");
  ASSERT_TRUE(in) << kCorpus;
  const nlohmann::json reference = nlohmann::json::parse(in);
  ASSERT_EQ(reference.size(), CorpusImages().size());
  int differing = 0, recorded_total = 0;
  for (const auto& [name, image] : reference.items()) {
    SCOPED_TRACE(name);
    const cv::Mat gray = cv::imread((kCorpus / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty());
    EXPECT_EQ(image["width"].get<int>(), gray.cols);
    EXPECT_EQ(image["height"].get<int>(), gray.rows);
    std::multiset<int> recorded, read;
    for (const nlohmann::json& d : image["detections"]) recorded.insert(d["id"].get<int>());
    for (const PlainDetection& p : DetectWithPlainApriltag(gray)) read.insert(p.id);
    std::vector<int> only_one;
    std::set_symmetric_difference(recorded.begin(), recorded.end(), read.begin(), read.end(),
                                  std::back_inserter(only_one));
    differing += static_cast<int>(only_one.size());
    recorded_total += static_cast<int>(recorded.size());
  }
  EXPECT_EQ(recorded_total, 307);
  EXPECT_LE(differing, 1);
}

// With the default quad search (decimation 1.5, twice as fast) the smallest tags go unfound, but
// every id reported is one plain apriltag reads too, at decimation 1 or 1.5: the decimated search
// finds a few quads the full one misses (tags seen at a grazing angle).
TEST(RealTags, AtTheDefaultDecimationEveryIdIsOnePlainApriltagReads) {
  TagDetector detector;
  ASSERT_EQ(detector.options().quad_decimate, 1.5);
  int ours = 0, plain_at_1 = 0;
  for (const std::filesystem::path& path : CorpusImages()) {
    SCOPED_TRACE(path.filename().string());
    const cv::Mat gray = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    std::vector<PlainDetection> plain = DetectWithPlainApriltag(gray, 1);
    plain_at_1 += static_cast<int>(plain.size());
    const std::vector<PlainDetection> decimated = DetectWithPlainApriltag(gray, 1.5);
    plain.insert(plain.end(), decimated.begin(), decimated.end());
    FrameDetections found;
    detector.Detect(gray, &found);
    ours += static_cast<int>(found.tags.size());
    for (const TagObservation& t : found.tags)
      EXPECT_TRUE(std::any_of(plain.begin(), plain.end(), [&](const PlainDetection& p) { return p.id == t.id; }))
          << "id " << t.id;
  }
  std::printf("%d tags at decimation 1.5; plain apriltag at 1: %d\n", ours, plain_at_1);
}

}  // namespace
}  // namespace hanimcap::capture
