#include "capture/tag_detector.h"

#include <cstdio>
#include <limits>
#include <stdexcept>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include "tests/capture/tag_test_util.h"
#include "tests/option_check_util.h"

namespace hanimcap::capture {
namespace {

using tag_test::Score;

// 640x480 at 1.6 m: the upper body with tags of 16-35 px, as with FrontCamera at a third of the
// pixels (and of the render and detection time).
calib::RigCamera SmallCamera() { return tag_test::Camera(640, 480, 600, {0.3, 1.2, 1.6}, {0, 1.0, 0}); }

void Print(const char* what, const Score& s) {
  std::printf("%s: %d/%d visible found, %d wrong, corner RMS %.3f px, bias (%.3f, %.3f) px, max %.3f px\n", what,
              s.found, s.visible, s.wrong, s.Rms(), s.Bias().x(), s.Bias().y(), s.max_error);
}

// What a test's output should show when a visible tag was not found.
void PrintMissed(const tag_test::RenderedFrame& f, const FrameDetections& d) {
  for (const tag_test::TrueTag& t : f.truth)
    if (Score::Visible(t) &&
        std::none_of(d.tags.begin(), d.tags.end(), [&](const TagObservation& o) { return o.id == t.id; }))
      std::printf("missed tag %d (side %.1f px, visibility %.2f); frame's refusals: %d border, %d shape, %d weak\n",
                  t.id, t.shortest_side, t.visibility, d.rejected[static_cast<int>(Rejection::kBorder)],
                  d.rejected[static_cast<int>(Rejection::kShape)],
                  d.rejected[static_cast<int>(Rejection::kWeakDecode)]);
}

TEST(TagDetectorTest, UnknownFamilyNamesTheSupportedOnes) {
  TagDetectorOptions options;
  options.family = "tag99h1";
  try {
    TagDetector detector(options);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tag99h1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tag36h11, tagStandard41h12"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(IsDetectableFamily("tag36h11"));
  EXPECT_TRUE(IsDetectableFamily("tagStandard41h12"));
  EXPECT_FALSE(IsDetectableFamily("tag16h5"));
}

TEST(TagDetectorOptionsCheck, RefusesEachBadValueByName) {
  using test_util::CheckMessage;
  EXPECT_EQ(CheckMessage(TagDetectorOptions{}), "");
  TagDetectorOptions options;
  options.family = "tag16h5";
  EXPECT_EQ(CheckMessage(options), "TagDetectorOptions::family = tag16h5: must be one of tag36h11, tagStandard41h12");
  options = {};
  options.quad_decimate = 0.5;
  EXPECT_EQ(CheckMessage(options),
            "TagDetectorOptions::quad_decimate = 0.5: must be at least 1 (1: no decimation) and finite");
  options.quad_decimate = 1;  // full resolution, as the solve path asks
  EXPECT_EQ(CheckMessage(options), "");
  options = {};
  options.quad_sigma = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckMessage(options).rfind("TagDetectorOptions::quad_sigma = ", 0), 0u) << CheckMessage(options);
  options.quad_sigma = -0.8;  // sharpening
  EXPECT_EQ(CheckMessage(options), "");
  options = {};
  options.max_hamming = 3;
  EXPECT_EQ(CheckMessage(options),
            "TagDetectorOptions::max_hamming = 3: must be 0, 1 or 2 (apriltag 3.3 corrects at most 2 bits)");
  options = {};
  options.refine.end_margin = 0.6;  // the nested refinement's options are checked too
  EXPECT_EQ(CheckMessage(options), "CornerRefineOptions::end_margin = 0.6: must be at least 0 and below 0.5");
}

TEST(TagDetectorOptionsCheck, TheDetectorNamesTheBadField) {
  TagDetectorOptions options;
  options.max_hamming = -1;
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { TagDetector detector(options); }),
            "TagDetectorOptions::max_hamming = -1: must be 0, 1 or 2 (apriltag 3.3 corrects at most 2 bits)");
}

TEST(TagDetectorTest, QuadShapeChecks) {
  const TagDetectorOptions options;
  const auto check = [&](std::array<Eigen::Vector2d, 4> q, Rejection* why) {
    return CheckQuadShape(q, 640, 360, options, why);
  };
  Rejection why = Rejection::kDuplicate;
  EXPECT_TRUE(check({{{100, 130}, {130, 130}, {130, 100}, {100, 100}}}, &why));
  EXPECT_EQ(why, Rejection::kDuplicate);                                    // untouched
  EXPECT_FALSE(check({{{2, 130}, {30, 130}, {30, 100}, {2, 100}}}, &why));  // 2 px from the left edge
  EXPECT_EQ(why, Rejection::kBorder);
  EXPECT_FALSE(check({{{610, 358}, {630, 358}, {630, 340}, {610, 340}}}, &why));  // 1 px from the bottom
  EXPECT_EQ(why, Rejection::kBorder);
  EXPECT_FALSE(check({{{100, 106}, {106, 106}, {106, 100}, {100, 100}}}, &why));  // 6 px sides
  EXPECT_EQ(why, Rejection::kShape);
  EXPECT_FALSE(check({{{100, 130}, {130, 100}, {130, 130}, {100, 100}}}, &why));  // bow tie
  EXPECT_EQ(why, Rejection::kShape);
  EXPECT_FALSE(check({{{100, 130}, {130, 130}, {110, 120}, {100, 100}}}, &why));  // not convex
  EXPECT_EQ(why, Rejection::kShape);
  EXPECT_FALSE(check({{{100, 110}, {160, 110}, {190, 100}, {130, 100}}}, &why));  // 18 degree corners
  EXPECT_EQ(why, Rejection::kShape);
  EXPECT_FALSE(check({{{100, 140}, {200, 140}, {160, 100}, {140, 100}}}, &why));  // opposite sides 100 vs 20
  EXPECT_EQ(why, Rejection::kShape);
}

TEST(TagDetectorTest, RemoveDuplicateIdsKeepsUniqueOnesSorted) {
  std::vector<TagObservation> tags(6);
  const int ids[] = {7, 3, 9, 3, 7, 3};
  for (int i = 0; i < 6; ++i) tags[i].id = ids[i];
  std::vector<int> duplicates;
  EXPECT_EQ(RemoveDuplicateIds(&tags, &duplicates), 5);
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].id, 9);
  EXPECT_EQ(duplicates, (std::vector<int>{3, 7}));
}

// Easy frames (standing, early walk: no blur, every tag facing the camera or clearly not): every
// visible tag is found, at the true place to within the noise.
TEST(TagDetectorTest, FindsEveryVisibleTagWithAccurateCorners) {
  tag_test::Scene scene(SmallCamera());
  TagDetector detector;
  Score score;
  int64_t frames = 0;
  for (int i : {0, 6, 12}) {
    const tag_test::RenderedFrame f = scene.Render({tag_test::MotionPose("hold", i)});
    FrameDetections d;
    d.camera = 2;
    d.seq = 40 + i;
    detector.Detect(f.gray, &d);
    score.Add(f, d.tags);
    PrintMissed(f, d);
    for (const TagObservation& t : d.tags) {
      EXPECT_EQ(t.camera, 2);
      EXPECT_EQ(t.seq, 40u + i);
      EXPECT_EQ(t.family, "tag36h11");
      EXPECT_FALSE(t.tracked);
      EXPECT_GE(t.margin, detector.options().min_margin);
      for (const Eigen::Matrix2d& cov : t.corner_cov) EXPECT_GT(cov.determinant(), 0);
    }
    ++frames;
  }
  Print("easy frames", score);
  EXPECT_GE(score.visible, 3 * 8);
  EXPECT_EQ(score.found, score.visible);
  EXPECT_EQ(score.wrong, 0);
  EXPECT_LT(score.Rms(), 0.2);
  EXPECT_LT(score.Bias().norm(), 0.05);
}

// apriltag 3.3 puts the centre of the top-left pixel at (0.5, 0.5); our corners are in OpenCV's
// convention.
TEST(TagDetectorTest, CornersAreInOpenCvConventionUnlikePlainApriltag) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  Score plain, ours, unrefined;
  {
    apriltag_family_t* family = tag36h11_create();
    apriltag_detector_t* td = apriltag_detector_create();
    apriltag_detector_add_family(td, family);
    td->nthreads = 1;
    image_u8_t im{f.gray.cols, f.gray.rows, static_cast<int32_t>(f.gray.step[0]), f.gray.data};
    zarray_t* detections = apriltag_detector_detect(td, &im);
    std::vector<TagObservation> tags;
    for (int i = 0; i < zarray_size(detections); ++i) {
      apriltag_detection_t* det;
      zarray_get(detections, i, &det);
      TagObservation& t = tags.emplace_back();
      t.id = det->id;
      for (int k = 0; k < 4; ++k) t.corners[k] = {det->p[k][0], det->p[k][1]};
    }
    apriltag_detections_destroy(detections);
    apriltag_detector_destroy(td);
    tag36h11_destroy(family);
    plain.Add(f, tags);
  }
  for (bool refine : {true, false}) {
    TagDetectorOptions options;
    options.refine_corners = refine;
    TagDetector detector(options);
    FrameDetections d;
    detector.Detect(f.gray, &d);
    (refine ? ours : unrefined).Add(f, d.tags);
  }
  Print("plain apriltag", plain);
  Print("apriltag shifted", unrefined);
  Print("ours", ours);
  EXPECT_NEAR(plain.Bias().x(), 0.5, 0.1);
  EXPECT_NEAR(plain.Bias().y(), 0.5, 0.1);
  EXPECT_LT(ours.Bias().norm(), 0.05);
  EXPECT_LT(ours.Rms(), unrefined.Rms());
  EXPECT_EQ(ours.found, plain.found);
}

TEST(TagDetectorTest, RegionDetectionGivesFullImagePixels) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  TagDetector detector;
  FrameDetections full, part;
  detector.Detect(f.gray, &full);
  const cv::Rect roi(160, 100, 320, 300);
  detector.Detect(f.gray, &part, roi);
  int inside = 0;
  for (const TagObservation& t : full.tags) {
    // apriltag's own corners (kept where our fit fails) follow its quads, which differ between
    // regions, and whether a 10 px tag decodes well depends on its tiles: only refined tags compare.
    if (t.unrefined != RefineFailure::kNone) continue;
    bool in = true;
    for (const Eigen::Vector2d& c : t.corners)
      in = in && roi.contains(cv::Point(c.x() - 8, c.y() - 8)) && roi.contains(cv::Point(c.x() + 8, c.y() + 8));
    if (!in) continue;
    ++inside;
    const auto it =
        std::find_if(part.tags.begin(), part.tags.end(), [&](const TagObservation& p) { return p.id == t.id; });
    ASSERT_NE(it, part.tags.end()) << "tag " << t.id;
    // apriltag's threshold tiles fall differently in the region, so its quads differ slightly; the
    // refinement converges to nearly the same edges (measured: within 0.007 px).
    for (int k = 0; k < 4; ++k) EXPECT_LT((it->corners[k] - t.corners[k]).norm(), 0.02) << "tag " << t.id;
  }
  EXPECT_GE(inside, 4);
  for (const TagObservation& p : part.tags)
    for (const Eigen::Vector2d& c : p.corners) EXPECT_TRUE(roi.contains(cv::Point(c.x(), c.y())));
}

// The image border swept across a tag (crops of one frame, as if the camera turned a pixel at a
// time): the tag is never reported while its square is cut, and is refused as "border" while a
// corner is within border_px of the edge.
TEST(TagDetectorTest, RefusesTagsCutByTheBorder) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  TagDetector detector;
  FrameDetections full;
  detector.Detect(f.gray, &full);
  ASSERT_FALSE(full.tags.empty());
  const TagObservation& tag = full.tags.front();
  const tag_test::TrueTag& truth = *f.Find(tag.id);
  double left = 1e9, right = -1e9;
  for (const Eigen::Vector2d& c : truth.corners) {
    left = std::min(left, c.x());
    right = std::max(right, c.x());
  }
  int border_rejections = 0, reported = 0;
  for (int x0 = static_cast<int>(left) - 10; x0 < static_cast<int>(right) - 2; ++x0) {
    const cv::Mat view = f.gray(cv::Rect(x0, 0, f.gray.cols - x0, f.gray.rows));  // a view: rows keep their stride
    FrameDetections d;
    detector.Detect(view, &d);
    border_rejections += d.rejected[static_cast<int>(Rejection::kBorder)];
    const auto it = std::find_if(d.tags.begin(), d.tags.end(), [&](const TagObservation& o) { return o.id == tag.id; });
    if (it == d.tags.end()) continue;
    ++reported;
    EXPECT_GE(left - x0, detector.options().border_px) << "crop at " << x0;
    for (int k = 0; k < 4; ++k)
      EXPECT_LT((it->corners[k] + Eigen::Vector2d(x0, 0) - truth.corners[k]).norm(), 0.5) << "crop at " << x0;
  }
  std::printf("border sweep over tag %d: reported in %d crops, refused as border %d times\n", tag.id, reported,
              border_rejections);
  EXPECT_GE(reported, 4);  // the crops with the tag well inside
  EXPECT_GE(border_rejections, 1);
}

// Tags partly hidden (by the body, an arm, or turned away) are either not reported or reported at
// the right place: never with corners where an occluder's edge is.
TEST(TagDetectorTest, PartlyHiddenTagsAreRefusedOrAccurate) {
  tag_test::Scene scene(SmallCamera());
  TagDetector detector;
  int partial = 0, reported = 0;
  double worst = 0;
  for (int i : {10, 30, 50, 70}) {
    const tag_test::RenderedFrame f = scene.Render({tag_test::MotionPose("walk", i)});
    FrameDetections d;
    detector.Detect(f.gray, &d);
    for (const tag_test::TrueTag& t : f.truth) {
      if (t.visibility <= 0 || t.visibility >= 0.9) continue;
      ++partial;
      const auto it = std::find_if(d.tags.begin(), d.tags.end(), [&](const TagObservation& o) { return o.id == t.id; });
      if (it == d.tags.end()) continue;
      ++reported;
      worst = std::max(worst, Score::MaxCornerError(t, *it));
      std::printf("partly hidden tag %d (visibility %.2f) reported, max corner error %.2f px\n", t.id, t.visibility,
                  Score::MaxCornerError(t, *it));
    }
  }
  std::printf("partly hidden tags: %d, reported %d, worst corner error %.2f px\n", partial, reported, worst);
  EXPECT_GE(partial, 5);
  EXPECT_LT(worst, 1.0);
}

// A blurred exposure (three sub-frames over 1/15 s of an arm wave): the refinement keeps every
// blurred tag that apriltag decodes, near the middle sub-frame's truth.
TEST(TagDetectorTest, MotionBlurredTagsAreFound) {
  tag_test::Scene scene(SmallCamera());
  TagDetector detector;
  TagDetectorOptions unrefined_options;
  unrefined_options.refine_corners = false;
  TagDetector unrefined(unrefined_options);
  Score ours, apriltag;
  for (int i : {20, 40}) {
    std::vector<hanim::Pose> poses;
    for (int k = -1; k <= 1; ++k) poses.push_back(tag_test::MotionPose("wave", i + k));
    const tag_test::RenderedFrame f = scene.Render(poses);
    FrameDetections d, u;
    detector.Detect(f.gray, &d);
    unrefined.Detect(f.gray, &u);
    ours.Add(f, d.tags);
    apriltag.Add(f, u.tags);
    PrintMissed(f, d);
  }
  Print("motion blur, ours", ours);
  Print("motion blur, apriltag's corners", apriltag);
  EXPECT_EQ(ours.found, apriltag.found);
  // The misses (measured 2 of 19) are the waving hand's 17 px tags, which apriltag does not decode.
  EXPECT_GE(ours.Recall(), 0.85);
  EXPECT_EQ(ours.wrong, 0);
  // Blur costs little accuracy: measured RMS 0.043 px against 0.052 on still frames.
  EXPECT_LT(ours.Rms(), 0.15);
}

// A copy of one tag's patch pasted elsewhere: the id is seen twice, and neither copy is reported.
TEST(TagDetectorTest, DuplicateIdsAreReportedNotGuessed) {
  tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  TagDetector detector;
  FrameDetections before;
  detector.Detect(f.gray, &before);
  ASSERT_FALSE(before.tags.empty());
  const TagObservation& tag = before.tags.front();
  Eigen::Vector2d lo = tag.corners[0], hi = tag.corners[0];
  for (const Eigen::Vector2d& c : tag.corners) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const int pad = static_cast<int>((hi - lo).maxCoeff() / 4) + 2;
  const cv::Rect patch(cv::Point(lo.x() - pad, lo.y() - pad), cv::Point(hi.x() + pad, hi.y() + pad));
  const cv::Rect target(cv::Point(20, 20), patch.size());  // the top-left corner: the room's wall
  f.gray(patch).copyTo(f.gray(target));
  FrameDetections after;
  detector.Detect(f.gray, &after);
  EXPECT_EQ(after.duplicate_ids, std::vector<int>{tag.id});
  EXPECT_EQ(after.rejected[static_cast<int>(Rejection::kDuplicate)], 2);
  EXPECT_EQ(after.tags.size(), before.tags.size() - 1);
  for (const TagObservation& t : after.tags) EXPECT_NE(t.id, tag.id);
}

TEST(TagDetectorTest, DetectsTagStandard41h12) {
  tag_test::RenderSettings settings;
  settings.family = "tagStandard41h12";
  tag_test::Scene scene(SmallCamera(), settings);
  TagDetectorOptions options;
  options.family = "tagStandard41h12";
  TagDetector detector(options);
  TagDetector wrong_family;  // tag36h11 sees nothing in these tags
  Score score;
  for (int i : {0, 12}) {
    const tag_test::RenderedFrame f = scene.Render({tag_test::MotionPose("hold", i)});
    FrameDetections d, none;
    detector.Detect(f.gray, &d);
    wrong_family.Detect(f.gray, &none);
    score.Add(f, d.tags);
    PrintMissed(f, d);
    EXPECT_TRUE(none.tags.empty());
    for (const TagObservation& t : d.tags) EXPECT_EQ(t.family, "tagStandard41h12");
  }
  Print("tagStandard41h12", score);
  // Measured 12 of 14: tag 5 is refused in both frames, rightly. A tagStandard41h12 card is 9/5 of
  // its quad (tag36h11's 10/8), so in the default set, spaced for tag36h11, tag 6's card covers the
  // bottom of tag 5's outer ring and apriltag's quad for it is off.
  EXPECT_GE(score.found, score.visible - 2);
  EXPECT_EQ(score.wrong, 0);
  EXPECT_LT(score.Rms(), 0.2);
}

TEST(TagDetectorTest, WeakDecodesAreRefused) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  TagDetectorOptions options;
  options.min_margin = 1000;
  TagDetector detector(options);
  FrameDetections d;
  detector.Detect(f.gray, &d);
  EXPECT_TRUE(d.tags.empty());
  EXPECT_GE(d.rejected[static_cast<int>(Rejection::kWeakDecode)], 6);
}

}  // namespace
}  // namespace hanimcap::capture
