// The search for a known tag at a predicted place, on renders of the tagged humanoid far enough
// away that most tags are 6-14 px, too small for apriltag to decode.
#include "capture/tag_search.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/tag_detector.h"
#include "tests/capture/tag_test_util.h"
#include "tests/option_check_util.h"

namespace hanimcap::capture {
namespace {

// 1280x720 at f = 450 px, 3 m from the subject: tags of 6-12 px, the studio-sized case; four
// instants of a walk, read noise 2 DN, JPEG quality 90.
const std::vector<tag_test::RenderedFrame>& SmallTagFrames() {
  static const std::vector<tag_test::RenderedFrame> frames = [] {
    tag_test::Scene scene(tag_test::Camera(1280, 720, 450, {0.4, 1.2, 3.0}, {0, 0.9, 0}));
    std::vector<tag_test::RenderedFrame> out;
    for (int i : {10, 25, 40, 55}) out.push_back(scene.Render({tag_test::MotionPose("walk", i)}));
    return out;
  }();
  return frames;
}
const cv::Mat& FirstImage() { return SmallTagFrames().front().gray; }

std::vector<int> AllIds(const tag_test::RenderedFrame& frame) {
  std::vector<int> ids;
  for (const tag_test::TrueTag& t : frame.truth) ids.push_back(t.id);
  return ids;
}

bool WhollyVisible(const tag_test::TrueTag& t) { return t.visibility >= 0.99; }

// The truth moved by a random offset per corner of `sigma_px` (the prediction's error).
PredictedTag Prediction(const tag_test::TrueTag& t, double sigma_px, std::mt19937* rng) {
  std::normal_distribution<double> noise(0, sigma_px);
  PredictedTag p;
  p.id = t.id;
  p.sigma_px = sigma_px;
  const Eigen::Vector2d shift(noise(*rng), noise(*rng));  // mostly a shift, as a pose error gives
  for (int k = 0; k < 4; ++k) p.corners[k] = t.corners[k] + shift + 0.3 * Eigen::Vector2d(noise(*rng), noise(*rng));
  return p;
}

// visit(frame, noise, tag) for every wholly visible tag of 6 px or more in SmallTagFrames(); returns
// how many (41).
template <typename Visit>
int ForEachWholeTagOf6PxOrMore(const Visit& visit) {
  int tags = 0;
  for (const tag_test::RenderedFrame& frame : SmallTagFrames()) {
    const double noise = EstimateImageNoise(frame.gray);
    for (const tag_test::TrueTag& t : frame.truth) {
      if (!WhollyVisible(t) || t.shortest_side < 6) continue;
      ++tags;
      visit(frame, noise, t);
    }
  }
  return tags;
}

TEST(TagSearch, FindsTagsOf8PxAndMoreThatApriltagCannotDecodeWithinASixthOfAPixel) {
  TagSearch search;
  std::mt19937 rng(3);
  int tried = 0, found = 0, wrong = 0, decoded = 0;
  double sum_sq = 0;
  int corners = 0;
  TagDetectorOptions plain;
  plain.quad_decimate = 1;
  plain.min_side_px = 4;
  TagDetector detector(plain);
  for (const tag_test::RenderedFrame& frame : SmallTagFrames()) {
    const double noise = EstimateImageNoise(frame.gray);
    FrameDetections d;
    detector.Detect(frame.gray, &d);
    for (const tag_test::TrueTag& t : frame.truth) {
      if (!WhollyVisible(t) || t.shortest_side < 8) continue;
      ++tried;
      decoded += std::any_of(d.tags.begin(), d.tags.end(), [&](const TagObservation& o) { return o.id == t.id; });
      // A prediction 1.5 px off per coordinate: what a pose carried from the frame before gives.
      const TagSearchResult r = search.Find(frame.gray, noise, Prediction(t, 1.5, &rng), AllIds(frame));
      if (!r.found()) continue;
      ++found;
      for (int k = 0; k < 4; ++k) {
        const double e = (r.tag.corners[k] - t.corners[k]).norm();
        wrong += e > 1.5;
        sum_sq += e * e;
        ++corners;
      }
    }
  }
  ASSERT_GE(tried, 20);                // 22
  EXPECT_LE(decoded, tried / 2);       // the case this is for: apriltag decodes 10 of 22
  EXPECT_GE(found, tried * 95 / 100);  // measured: 22 of 22
  EXPECT_EQ(wrong, 0);
  // Measured 0.130 px RMS (2-D) on tags of 8-12 px.
  EXPECT_LT(std::sqrt(sum_sq / std::max(corners, 1)), 0.15);
}

TEST(TagSearch, RefusesAnotherTagPredictedInItsPlace) {
  TagSearch search;
  std::mt19937 rng(4);
  int accepted = 0;
  const int tried =
      ForEachWholeTagOf6PxOrMore([&](const tag_test::RenderedFrame& frame, double noise, const tag_test::TrueTag& t) {
        // The body model is wrong: it expects another of the subject's tags here.
        const std::vector<int> ids = AllIds(frame);
        PredictedTag p = Prediction(t, 1.5, &rng);
        p.id = ids[(std::find(ids.begin(), ids.end(), t.id) - ids.begin() + 1) % ids.size()];
        accepted += search.Find(frame.gray, noise, p, ids).found();
      });
  ASSERT_GE(tried, 30);  // 41
  EXPECT_EQ(accepted, 0);
}

TEST(TagSearch, RefusesAPredictionWhereNoTagIs) {
  TagSearch search;
  std::mt19937 rng(5);
  int accepted = 0;
  const int tried =
      ForEachWholeTagOf6PxOrMore([&](const tag_test::RenderedFrame& frame, double noise, const tag_test::TrueTag& t) {
        // Two and a half tag sizes to the side: body, clothes or the room, or another tag's corner.
        PredictedTag p = Prediction(t, 1.5, &rng);
        const Eigen::Vector2d away(2.5 * t.shortest_side, 0);
        for (Eigen::Vector2d& c : p.corners) c += away;
        accepted += search.Find(frame.gray, noise, p, AllIds(frame)).found();
      });
  ASSERT_GE(tried, 30);  // 41
  EXPECT_EQ(accepted, 0);
}

TEST(TagSearch, NeverReadsOutsideTheImage) {
  TagSearch search;
  PredictedTag p;
  p.id = 0;
  p.sigma_px = 5;
  p.corners = {Eigen::Vector2d(-30, 20), Eigen::Vector2d(-20, 20), Eigen::Vector2d(-20, 10), Eigen::Vector2d(-30, 10)};
  EXPECT_EQ(search.Find(FirstImage(), 2, p, {}).failure, SearchFailure::kOutsideImage);
  for (Eigen::Vector2d& c : p.corners) c.x() += 32;  // half in view: its samples would leave it
  EXPECT_FALSE(search.Find(FirstImage(), 2, p, {}).found());
}

// Everything outside a search's window replaced by noise (other tags, the room, anything) leaves
// every result as it was, bit for bit: the search reads its window and nothing else.
TEST(TagSearch, ReadsNothingOutsideItsWindow) {
  TagSearch search;
  std::mt19937 rng(6);
  int found = 0;
  const int tried =
      ForEachWholeTagOf6PxOrMore([&](const tag_test::RenderedFrame& frame, double noise, const tag_test::TrueTag& t) {
        const PredictedTag p = Prediction(t, 1.5, &rng);
        const cv::Rect window = search.SearchWindow(frame.gray.size(), p);
        ASSERT_FALSE(window.empty());
        cv::Mat scrambled(frame.gray.size(), CV_8UC1);
        cv::randu(scrambled, 0, 256);
        frame.gray(window).copyTo(scrambled(window));
        const TagSearchResult a = search.Find(frame.gray, noise, p, AllIds(frame));
        const TagSearchResult b = search.Find(scrambled, noise, p, AllIds(frame));
        found += a.found();
        EXPECT_EQ(a.failure, b.failure) << t.id;
        EXPECT_EQ(a.tag.corners, b.tag.corners) << t.id;
        EXPECT_EQ(a.residual_rms, b.residual_rms) << t.id;
      });
  ASSERT_GE(tried, 30);  // 41
  EXPECT_GE(found, 20);
  // A prediction that is not finite has no window.
  PredictedTag p;
  p.corners.fill(Eigen::Vector2d(NAN, 3));
  EXPECT_TRUE(search.SearchWindow(FirstImage().size(), p).empty());
}

TEST(TagSearch, NamesTheFieldOfABadOptionAndRefusesAnUnknownCode) {
  EXPECT_NE(test_util::CheckMessageWith<TagSearchOptions>([](TagSearchOptions& o) {
              o.min_code_gap = 0;
            }).find("TagSearchOptions::min_code_gap"),
            std::string::npos);
  TagSearch search;
  PredictedTag p;
  p.id = 587;  // tag36h11 has 587 codes
  EXPECT_THROW(search.Find(FirstImage(), 2, p, {}), std::invalid_argument);
}

// Real photographs and camera frames (tests/data/real/tags, sources in SOURCES.md): every tag our
// detector finds is predicted 1.5 px off, as a pose carried from the frame before would put it,
// and searched for as that tag and as another of the image's tags.
TEST(TagSearch, OnRealPhotographsFindsTheDetectedTagsAndRefusesOtherIds) {
  const std::filesystem::path corpus = std::filesystem::path(HANIMCAP_SOURCE_DIR) / "tests/data/real/tags";
  TagSearch search;
  TagDetectorOptions full;
  full.quad_decimate = 1;
  TagDetector detector(full);
  std::mt19937 rng(7);
  std::normal_distribution<double> shift(0, 1.5);
  int tried = 0, found = 0, wrong_accepted = 0, images = 0;
  double sum_sq = 0;
  int corners = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".jpg" && ext != ".png") continue;
    const cv::Mat gray = cv::imread(entry.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << entry.path();
    FrameDetections d;
    detector.Detect(gray, &d);
    if (d.tags.empty()) continue;
    ++images;
    const double noise = EstimateImageNoise(gray);
    std::vector<int> ids;
    for (const TagObservation& t : d.tags) ids.push_back(t.id);
    for (const TagObservation& t : d.tags) {
      PredictedTag p;
      p.id = t.id;
      p.sigma_px = 1.5;
      const Eigen::Vector2d off(shift(rng), shift(rng));
      for (int k = 0; k < 4; ++k) p.corners[k] = t.corners[k] + off;
      ++tried;
      const TagSearchResult r = search.Find(gray, noise, p, ids);
      if (r.found()) {
        ++found;
        for (int k = 0; k < 4; ++k) {
          sum_sq += (r.tag.corners[k] - t.corners[k]).squaredNorm();
          ++corners;
        }
      }
      // Another id: the image's next tag, or a code the image does not show.
      p.id = ids.size() > 1 ? ids[(std::find(ids.begin(), ids.end(), t.id) - ids.begin() + 1) % ids.size()]
                            : (t.id + 1) % 587;
      std::vector<int> others = ids;
      others.push_back(p.id);
      wrong_accepted += search.Find(gray, noise, p, others).found();
    }
  }
  ASSERT_GE(images, 20);  // 23 with tags
  ASSERT_GE(tried, 200);  // 252
  EXPECT_EQ(wrong_accepted, 0);
  // Measured 171 of 252 found. The misses are nearly all a residual 2-4 times the noise and model
  // sigma (the pattern model, a Gaussian blur, fits real lenses and JPEG less well than renders;
  // 77 of 81), the rest tags too large for a window of 40 px growth or cut by the border.
  EXPECT_GE(found, tried * 6 / 10);
  // Measured 0.40 px RMS from the detector's refined corners (both carry their own error).
  EXPECT_LT(std::sqrt(sum_sq / std::max(corners, 1)), 0.5);
}

TEST(EstimateImageNoise, GivesTheSigmaOfGaussianNoiseOnAFlatImage) {
  cv::Mat gray(400, 400, CV_8UC1);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 3);
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x)
      gray.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(std::lround(128 + noise(rng)));
  // Rounding to whole DN adds 1/12 DN^2: sqrt(9 + 1/12) = 3.01; the median of 40,000 samples is
  // within 2 % of it.
  EXPECT_NEAR(EstimateImageNoise(gray), 3.01, 0.06);
}

}  // namespace
}  // namespace hanimcap::capture
