// The parts of `hanimcap bench detect`: its scoring rules, the truth reader, and the peers' corner
// orders, measured against a rendered frame's truth.
#include <cmath>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "bench/detection_bench.h"
#include "tests/capture/tag_test_util.h"
#include "tests/test_util.h"
#include "util/format_error.h"

namespace hanimcap::bench {
namespace {

TruthTag Square(int id, double x, double y, double side, double visibility) {
  TruthTag t;
  t.id = id;
  t.visibility = visibility;
  t.corners = {Eigen::Vector2d(x, y + side), Eigen::Vector2d(x + side, y + side), Eigen::Vector2d(x + side, y),
               Eigen::Vector2d(x, y)};
  return t;
}

DetectedTag Report(const TruthTag& t, const Eigen::Vector2d& shift, int id = -1) {
  DetectedTag d;
  d.id = id < 0 ? t.id : id;
  for (int k = 0; k < 4; ++k) d.corners[k] = t.corners[k] + shift;
  return d;
}

TEST(BenchDetectScore, CountsByTheContractsRules) {
  const TruthTag a = Square(1, 100, 100, 20, 1.0);   // visible
  const TruthTag b = Square(2, 300, 100, 10, 0.95);  // too small to count
  const TruthTag c = Square(3, 500, 100, 30, 0.5);   // half hidden: need not be found
  const TruthTag d = Square(4, 700, 100, 30, 0.0);   // in front of the camera but hidden
  const TruthTag e = Square(5, 100, 400, 16, 0.9);   // visible, on both thresholds; not reported
  const std::vector<TruthTag> truth = {a, b, c, d, e};
  const std::vector<DetectedTag> reports = {
      Report(a, {0.5, 0.5}),   // a second, worse report of tag 1: wrong, and not the one scored
      Report(a, {0.3, -0.1}),  // tag 1
      Report(b, {2.9, 0}),     // fine, not counted
      Report(c, {3.1, 0}),     // more than 3 px off: wrong
      Report(d, {0, 0}),       // hidden: wrong
      Report(a, {0, 0}, 9),    // not in front of the camera at all: wrong
  };
  DetectScore s;
  ScoreFrame(truth, reports, &s);
  EXPECT_EQ(s.visible, 2);
  EXPECT_EQ(s.found, 1);
  EXPECT_EQ(s.wrong_ids, 4);
  EXPECT_EQ(s.corners, 4);
  EXPECT_DOUBLE_EQ(s.recall(), 0.5);
  EXPECT_NEAR(s.bias_px().x(), 0.3, 1e-12);
  EXPECT_NEAR(s.bias_px().y(), -0.1, 1e-12);
  EXPECT_NEAR(s.corner_rms_px(), std::sqrt(0.1), 1e-12);

  DetectedTag nan = Report(e, {0, 0});
  nan.corners[2].x() = std::nan("");
  ScoreFrame(truth, {nan}, &s);
  EXPECT_EQ(s.wrong_ids, 5);
  EXPECT_EQ(s.visible, 4);
  EXPECT_EQ(s.found, 1);
}

TEST(BenchDetectScore, SizeBucketsStartAtTheirLowerEdge) {
  EXPECT_EQ(SizeBucket(0), 0);
  EXPECT_EQ(SizeBucket(5.99), 0);
  EXPECT_EQ(SizeBucket(6), 1);
  EXPECT_EQ(SizeBucket(7.99), 1);
  EXPECT_EQ(SizeBucket(8), 2);
  EXPECT_EQ(SizeBucket(12), 4);
  EXPECT_EQ(SizeBucket(15.99), 5);
  EXPECT_EQ(SizeBucket(16), 6);
  EXPECT_EQ(SizeBucket(300), 6);
}

TEST(BenchDetectScore, WhollyVisibleTagsCountPerSizeAndReportsPerSource) {
  const TruthTag small = Square(1, 100, 100, 7, 1.0);     // 6-8 px
  const TruthTag medium = Square(2, 200, 100, 11, 1.0);   // 10-12 px
  const TruthTag partly = Square(3, 300, 100, 11, 0.95);  // not wholly visible: in no bucket
  const TruthTag missed = Square(4, 400, 100, 11, 1.0);   // 10-12 px, not reported
  DetectedTag a = Report(small, {0, 0});
  a.source = TagSource::kDecoded;
  DetectedTag b = Report(medium, {0.2, 0});
  b.source = TagSource::kTrackedUnrefined;
  DetectedTag c = Report(partly, {0, 0});
  c.source = TagSource::kDecoded;
  DetectedTag ghost = Report(Square(9, 500, 100, 12.5, 1.0), {0, 0});  // not in view: wrong, 12-14 px
  ghost.source = TagSource::kDecoded;
  DetectScore s;
  ScoreFrame({small, medium, partly, missed}, {a, b, c, ghost}, &s);

  EXPECT_EQ(s.by_size[1].whole, 1);
  EXPECT_EQ(s.by_size[1].found, 1);
  EXPECT_DOUBLE_EQ(s.by_size[1].corner_rms_px(), 0);
  EXPECT_EQ(s.by_size[3].whole, 2);
  EXPECT_EQ(s.by_size[3].found, 1);
  EXPECT_DOUBLE_EQ(s.by_size[3].recall(), 0.5);
  EXPECT_NEAR(s.by_size[3].corner_rms_px(), 0.2, 1e-12);
  EXPECT_EQ(s.by_size[4].wrong_ids, 1);
  int whole = 0, wrong = 0;
  for (const PartScore& p : s.by_size) whole += p.whole, wrong += p.wrong_ids;
  EXPECT_EQ(whole, 3);
  EXPECT_EQ(wrong, s.wrong_ids);

  const PartScore& decoded = s.by_source[static_cast<int>(TagSource::kDecoded)];
  EXPECT_EQ(decoded.found, 1);  // the partly visible tag's report is right, but scores in no bucket
  EXPECT_EQ(decoded.wrong_ids, 1);
  const PartScore& tracked = s.by_source[static_cast<int>(TagSource::kTrackedUnrefined)];
  EXPECT_EQ(tracked.found, 1);
  EXPECT_NEAR(tracked.corner_rms_px(), 0.2, 1e-12);

  const std::string json = DetectResultJson({"hanimcap-tracked", s});
  EXPECT_NE(json.find(R"("by_size":[{"min_px":0.0,"max_px":6.0,"whole":0,)"), std::string::npos) << json;
  EXPECT_NE(json.find(R"({"min_px":16.0,"max_px":null,)"), std::string::npos) << json;
  EXPECT_NE(json.find(R"("by_source":{"decoded":{"found":1,"wrong_ids":1,"corner_rms_px":0.0},)"
                      R"("tracked-unrefined":{"found":1,"wrong_ids":0,)"),
            std::string::npos)
      << json;
  EXPECT_NE(DetectResultTable({{"hanimcap-tracked", s}}).find("10-12            2   0.5000      0     0.200"),
            std::string::npos)
      << DetectResultTable({{"hanimcap-tracked", s}});
}

TEST(BenchDetectMethods, UnknownNameListsTheKnownOnes) {
  try {
    MakeDetectMethod("vicon", 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"vicon\" (known: hanimcap-tracked, hanimcap-full, apriltag, "
                                         "opencv-aruco-subpix, opencv-aruco-apriltag)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(IsPeerMethod("hanimcap-full"));
  EXPECT_TRUE(IsPeerMethod("apriltag"));
}

// Each peer's corners, in the order the bench hands them on, against the truth of a rendered
// 1280x720 frame: the right tag corner by corner, and no other of the square's 8 orderings fits.
TEST(BenchDetectMethods, PeersCornersComeInApriltagsOrder) {
  const tag_test::RenderedFrame frame = tag_test::Render(tag_test::FrontCamera(), {tag_test::MotionPose("walk", 10)});
  // Worst corner error of a visible tag, measured: opencv-aruco-subpix 2.3 px, opencv-aruco-apriltag
  // 1.1 px, apriltag 1.0 px (its +0.5 px offset included). A wrong order costs a whole side (>= 16 px).
  for (const std::string name : {"opencv-aruco-subpix", "opencv-aruco-apriltag", "apriltag"}) {
    SCOPED_TRACE(name);
    const std::vector<DetectedTag> found = MakeDetectMethod(name, 1)(0, 0, frame.gray);
    int checked = 0;
    for (const DetectedTag& d : found) {
      const tag_test::TrueTag* t = frame.Find(d.id);
      ASSERT_NE(t, nullptr) << "id " << d.id;
      if (!tag_test::Score::Visible(*t)) continue;
      ++checked;
      double best_other = 1e9, as_given = 0;
      for (int dir : {1, 3})
        for (int r = 0; r < 4; ++r) {
          double worst = 0;
          for (int k = 0; k < 4; ++k) worst = std::max(worst, (d.corners[(dir * k + r) % 4] - t->corners[k]).norm());
          if (dir == 1 && r == 0)
            as_given = worst;
          else
            best_other = std::min(best_other, worst);
        }
      EXPECT_LT(as_given, 2.5) << "id " << d.id;
      EXPECT_GT(best_other, 10) << "id " << d.id;
    }
    EXPECT_GE(checked, 8);  // of the 12 visible tags
  }
}

class BenchDetectTruth : public test_util::TempDirTest {};

TEST_F(BenchDetectTruth, ReadsLinesAndNamesTheBadOne) {
  const std::string path = (dir_ / "tags.jsonl").string();
  std::ofstream(path)
      << R"({"camera":"cam1","seq":3,"t_true_ns":0,"t_ns":5,"dropped":false,"tags":[{"family":"tag36h11","id":5,)"
         R"("corners":[[1,2],[3,4],[5,6],[7,8]],"visibility":0.8125}]})"
      << "\n"
      << R"({"camera":"cam0","seq":4,"t_true_ns":0,"t_ns":5,"dropped":true,"tags":[]})"
      << "\n";
  const auto truth = ReadTruthTags(path, {"cam0", "cam1"});
  ASSERT_EQ(truth.size(), 1u);
  const std::vector<TruthTag>& tags = truth.at({1, 3});
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].id, 5);
  EXPECT_EQ(tags[0].visibility, 0.8125);
  EXPECT_EQ(tags[0].corners[3], Eigen::Vector2d(7, 8));

  std::ofstream(path, std::ios::app)
      << R"({"camera":"cam0","seq":5,"dropped":false,"tags":[{"id":1,"corners":[[1,2]],"visibility":1}]})"
      << "\n";
  try {
    ReadTruthTags(path, {"cam0", "cam1"});
    FAIL();
  } catch (const util::FormatError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "tags[0].corners");
  }
  EXPECT_THROW(ReadTruthTags(path, {"cam0"}), util::FormatError);  // cam1 is not in the session
}

}  // namespace
}  // namespace hanimcap::bench
