// tags.jsonl: what the detector writes reads back bit for bit, and anything malformed gets a
// FormatError naming the file, the line and the field.
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/tag_observation.h"
#include "tests/test_util.h"
#include "util/format_error.h"

namespace hanimcap::capture {
namespace {

const std::vector<std::string> kCameras = {"cam0", "cam1"};

TagObservation Tag(int camera, uint64_t seq, int64_t t_ns, int id, double base) {
  TagObservation t;
  t.camera = camera;
  t.seq = seq;
  t.t_ns = t_ns;
  t.id = id;
  for (int k = 0; k < 4; ++k) {
    // Values with long binary expansions: a writer that rounds to fewer digits loses them.
    t.corners[k] = {base + k / 3.0 + 0.1 + 0.2, base * 0.7 - k * std::sqrt(2.0)};
    t.corner_cov[k] << 1e-3 / (k + 3), -1.0 / 7e4, -1.0 / 7e4, 2.5e-3 + k * 1e-17;
  }
  t.margin = 81.2 + 1e-13;
  t.hamming = id % 2;
  t.tracked = id % 3 == 0;
  if (id % 4 == 0) t.unrefined = RefineFailure::kCurvedEdge;
  if (id % 5 == 1) t.predicted = Prediction::kQuad;
  if (id % 5 == 2) t.predicted = Prediction::kAligned;
  return t;
}

std::vector<FrameDetections> SampleFrames() {
  FrameDetections a;
  a.camera = 1;
  a.seq = (uint64_t(1) << 63) + 5;  // above int64's range
  a.t_ns = -123456789012345;
  a.full_search = false;
  a.tags = {Tag(1, a.seq, a.t_ns, 3, 100.125), Tag(1, a.seq, a.t_ns, 586, 1279.999999999),
            Tag(1, a.seq, a.t_ns, 12, 5e-9)};
  a.duplicate_ids = {7, 40};
  a.rejected = {1, 0, 2, 4};
  FrameDetections b;
  b.camera = 0;
  b.seq = 12;
  b.t_ns = 10000412345678;
  b.decoded = false;
  b.error = "JPEG data (warning): Premature end of \"JPEG\" file\n\tsecond line";
  FrameDetections c;  // nothing seen
  c.seq = 13;
  return {a, b, c};
}

void ExpectSame(const FrameDetections& a, const FrameDetections& b) {
  EXPECT_EQ(a.camera, b.camera);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(a.decoded, b.decoded);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.full_search, b.full_search);
  EXPECT_EQ(a.duplicate_ids, b.duplicate_ids);
  EXPECT_EQ(a.rejected, b.rejected);
  ASSERT_EQ(a.tags.size(), b.tags.size());
  for (size_t i = 0; i < a.tags.size(); ++i) {
    const TagObservation &s = a.tags[i], &t = b.tags[i];
    EXPECT_EQ(s.camera, t.camera);
    EXPECT_EQ(s.seq, t.seq);
    EXPECT_EQ(s.t_ns, t.t_ns);
    EXPECT_EQ(s.family, t.family);
    EXPECT_EQ(s.id, t.id);
    for (int k = 0; k < 4; ++k) {
      // Exactly: the file must not cost the solver any precision.
      EXPECT_EQ(s.corners[k].x(), t.corners[k].x());
      EXPECT_EQ(s.corners[k].y(), t.corners[k].y());
      EXPECT_TRUE(s.corner_cov[k] == t.corner_cov[k]) << s.corner_cov[k] << "\n" << t.corner_cov[k];
    }
    EXPECT_EQ(s.margin, t.margin);
    EXPECT_EQ(s.hamming, t.hamming);
    EXPECT_EQ(s.tracked, t.tracked);
    EXPECT_EQ(s.unrefined, t.unrefined);
    EXPECT_EQ(s.predicted, t.predicted);
  }
}

class TagObservationFile : public test_util::TempDirTest {
 protected:
  std::string Write(const std::vector<std::string>& lines) {
    const std::string path = (dir_ / "tags.jsonl").string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    for (const std::string& l : lines) out << l << "\n";
    return path;
  }
  // The message ReadDetections throws for a file of `lines`; empty if it reads.
  std::string ErrorFor(const std::vector<std::string>& lines) {
    const std::string path = Write(lines);
    try {
      ReadDetections(path, kCameras);
    } catch (const util::FormatError& e) {
      return std::string(e.what()).substr(path.size());
    }
    return "";
  }
};

TEST(TagObservation, RefineFailureNamesAreTheFilesWords) {
  EXPECT_STREQ(RefineFailureName(RefineFailure::kNone), "none");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kNotRefinable), "not-refinable");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kOutsideImage), "outside-image");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kNoEdge), "no-edge");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kNoCorner), "no-corner");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kLowContrast), "low-contrast");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kUnevenContrast), "uneven-contrast");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kCurvedEdge), "curved-edge");
  EXPECT_STREQ(RefineFailureName(RefineFailure::kMovedTooFar), "moved-too-far");
}

// The words of tags.jsonl's "predicted", and each source's name in the benches' tables.
TEST(TagObservation, PredictionAndSourceNames) {
  EXPECT_STREQ(PredictionName(Prediction::kNone), "none");
  EXPECT_STREQ(PredictionName(Prediction::kQuad), "quad");
  EXPECT_STREQ(PredictionName(Prediction::kAligned), "aligned");
  TagObservation t;
  EXPECT_STREQ(ObservationSourceName(t), "decoded");
  t.tracked = true;
  EXPECT_STREQ(ObservationSourceName(t), "tracked");
  t.predicted = Prediction::kQuad;
  EXPECT_STREQ(ObservationSourceName(t), "predicted-quad");
  t.predicted = Prediction::kAligned;
  EXPECT_STREQ(ObservationSourceName(t), "aligned");
}

TEST(TagObservation, RejectionNames) {
  EXPECT_STREQ(RejectionName(Rejection::kBorder), "border");
  EXPECT_STREQ(RejectionName(Rejection::kWeakDecode), "weak-decode");
  EXPECT_STREQ(RejectionName(Rejection::kShape), "shape");
  EXPECT_STREQ(RejectionName(Rejection::kDuplicate), "duplicate");
}

TEST(TagObservation, LineLayout) {
  FrameDetections f;
  f.camera = 0;
  f.seq = 12;
  f.t_ns = 400;
  TagObservation t;
  t.id = 5;
  for (int k = 0; k < 4; ++k) {
    t.corners[k] = {k + 0.5, -k * 0.25};
    t.corner_cov[k] << 0.01, 0, 0, 0.02;
  }
  t.margin = 81.2;
  f.tags = {t};
  f.rejected[int(Rejection::kBorder)] = 1;
  EXPECT_EQ(DetectionsToJsonLine(f, "cam0"),
            R"({"camera":"cam0","seq":12,"t_ns":400,"decoded":true,"full_search":true,)"
            R"("tags":[{"family":"tag36h11","id":5,"corners":[[0.5,0.0],[1.5,-0.25],[2.5,-0.5],[3.5,-0.75]],)"
            R"("cov":[[0.01,0.0,0.02],[0.01,0.0,0.02],[0.01,0.0,0.02],[0.01,0.0,0.02]],"margin":81.2,"hamming":0,)"
            R"("tracked":false}],"duplicate_ids":[],)"
            R"("rejected":{"border":1,"weak-decode":0,"shape":0,"duplicate":0}})");
  // A tag kept with apriltag's corners says why; refined ones leave the field out.
  f.tags[0].unrefined = RefineFailure::kUnevenContrast;
  EXPECT_NE(DetectionsToJsonLine(f, "cam0").find(R"("tracked":false,"unrefined":"uneven-contrast"})"),
            std::string::npos);
  // A tag found at a body model's prediction says how, last.
  f.tags[0].predicted = Prediction::kAligned;
  EXPECT_NE(DetectionsToJsonLine(f, "cam0").find(R"("unrefined":"uneven-contrast","predicted":"aligned"})"),
            std::string::npos);
  f.decoded = false;
  f.error = "bad";
  f.tags.clear();
  EXPECT_NE(DetectionsToJsonLine(f, "cam0").find(R"("decoded":false,"error":"bad","full_search")"), std::string::npos);
}

TEST(TagObservation, NonFiniteValuesAreRefusedWhenWritten) {
  FrameDetections f;
  f.tags = {Tag(0, 0, 0, 1, 10)};
  f.tags[0].corner_cov[2](1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(DetectionsToJsonLine(f, "cam0"), std::invalid_argument);
}

TEST_F(TagObservationFile, RoundTripIsExact) {
  const std::vector<FrameDetections> frames = SampleFrames();
  std::vector<std::string> lines;
  for (const FrameDetections& f : frames) lines.push_back(DetectionsToJsonLine(f, kCameras[f.camera]));
  lines.insert(lines.begin() + 1, "");  // blank lines are skipped
  const std::vector<FrameDetections> back = ReadDetections(Write(lines), kCameras);
  ASSERT_EQ(back.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectSame(frames[i], back[i]);
  }
}

TEST_F(TagObservationFile, MalformedLinesNameFileLineAndField) {
  const std::string good = DetectionsToJsonLine(SampleFrames()[0], "cam1");
  EXPECT_EQ(ErrorFor({good, good}), "");
  // Each case: the good line with one change, and the message (after the path).
  const auto with = [&](const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json j = nlohmann::json::parse(good);
    change(j);
    return j.dump();
  };
  struct Case {
    std::string line;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"{\"camera\":",
       ":2: not valid JSON: parse error at line 1, column 11: syntax error while parsing value - "
       "unexpected end of input; expected '[', '{', or a literal"},
      {"[1,2]", ":2: expected an object, found [1,2]"},
      {with([](auto& j) { j.erase("camera"); }), ":2: camera: missing"},
      {with([](auto& j) { j["camera"] = "cam7"; }), ":2: camera: unknown camera \"cam7\" (the session has cam0, cam1)"},
      {with([](auto& j) { j["camera"] = 0; }), ":2: camera: expected a string, found 0"},
      {with([](auto& j) { j["seq"] = -1; }), ":2: seq: expected an integer >= 0, found -1"},
      {with([](auto& j) { j["t_ns"] = 1.5; }), ":2: t_ns: expected an integer, found 1.5"},
      {with([](auto& j) { j["decoded"] = 1; }), ":2: decoded: expected true or false, found 1"},
      {with([](auto& j) { j["decoded"] = false; }), ":2: error: missing"},
      {with([](auto& j) { j.erase("full_search"); }), ":2: full_search: missing"},
      {with([](auto& j) { j["tags"] = "none"; }), ":2: tags: expected an array, found \"none\""},
      {with([](auto& j) { j["tags"][1] = 3; }), ":2: tags[1]: expected an object, found 3"},
      {with([](auto& j) { j["tags"][1].erase("family"); }), ":2: tags[1].family: missing"},
      {with([](auto& j) { j["tags"][0]["id"] = -3; }), ":2: tags[0].id: -3 is out of range (0 to 2147483647)"},
      {with([](auto& j) { j["tags"][0]["id"] = 1e10; }), ":2: tags[0].id: expected an integer, found 10000000000.0"},
      {with([](auto& j) { j["tags"][0]["id"] = 4294967296; }),
       ":2: tags[0].id: 4294967296 is out of range (0 to 2147483647)"},
      {with([](auto& j) { j["tags"][2]["corners"].erase(3); }), ":2: tags[2].corners: expected 4 elements, found 3"},
      {with([](auto& j) {
         j["tags"][2]["corners"][1] = {1, 2, 3};
       }),
       ":2: tags[2].corners[1]: expected 2 elements, found 3"},
      {with([](auto& j) { j["tags"][2]["corners"][3][1] = "x"; }),
       ":2: tags[2].corners[3]: expected a number, found \"x\""},
      {with([](auto& j) {
         j["tags"][0]["cov"][0] = {1, 2};
       }),
       ":2: tags[0].cov[0]: expected 3 elements, found 2"},
      {with([](auto& j) { j["tags"][0]["cov"][2][0] = nullptr; }), ":2: tags[0].cov[2]: expected a number, found null"},
      {with([](auto& j) { j["tags"][0]["margin"] = true; }), ":2: tags[0].margin: expected a number, found true"},
      {with([](auto& j) { j["tags"][0]["hamming"] = 99; }), ":2: tags[0].hamming: 99 is out of range (0 to 64)"},
      {with([](auto& j) { j["tags"][0]["tracked"] = "yes"; }),
       ":2: tags[0].tracked: expected true or false, found \"yes\""},
      {with([](auto& j) { j["tags"][1]["unrefined"] = "glare"; }),
       ":2: tags[1].unrefined: \"glare\" is not a reason the refinement fails for (not-refinable, outside-image, "
       "no-edge, no-corner, low-contrast, uneven-contrast, curved-edge, moved-too-far)"},
      {with([](auto& j) { j["tags"][1]["unrefined"] = "none"; }),
       ":2: tags[1].unrefined: \"none\" is not a reason the refinement fails for (not-refinable, outside-image, "
       "no-edge, no-corner, low-contrast, uneven-contrast, curved-edge, moved-too-far)"},
      {with([](auto& j) { j["tags"][1]["predicted"] = "guessed"; }),
       ":2: tags[1].predicted: \"guessed\" is not a way a predicted tag is found (quad, aligned)"},
      {with([](auto& j) { j["tags"][1]["predicted"] = 1; }), ":2: tags[1].predicted: expected a string, found 1"},
      {with([](auto& j) {
         j["duplicate_ids"] = {4, "5"};
       }),
       ":2: duplicate_ids[1]: expected an integer, found \"5\""},
      {with([](auto& j) { j["rejected"] = 3; }), ":2: rejected: expected an object, found 3"},
      {with([](auto& j) { j["rejected"]["shape"] = -1; }), ":2: rejected.shape: -1 is out of range (0 to 2147483647)"},
  };
  for (const Case& c : cases) EXPECT_EQ(ErrorFor({good, c.line, good}), c.message) << c.line;
  // A number too large for a double is refused, not passed on to a solver as infinity.
  std::string inf = good;
  const size_t margin = inf.find("\"margin\":") + 9;
  inf.replace(margin, inf.find(',', margin) - margin, "1e999");
  EXPECT_EQ(ErrorFor({inf}), ":1: not valid JSON: number overflow parsing '1e999'");
  // Fields this version does not know (a later version's) are ignored.
  EXPECT_EQ(ErrorFor({with([](auto& j) {
              j["exposure_us"] = 250;
              j["rejected"]["glare"] = 2;
            })}),
            "");
}

TEST_F(TagObservationFile, MissingFileIsAFormatError) {
  const std::string path = (dir_ / "nowhere.jsonl").string();
  try {
    ReadDetections(path, kCameras);
    FAIL() << "no error";
  } catch (const util::FormatError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":0: cannot open (run `hanimcap detect` on the session first?)");
  }
}

// Random damage to good lines: every result either reads (and then writes and reads back the
// same) or is a FormatError — never another exception, a crash or a hang.
TEST_F(TagObservationFile, MutatedLinesParseOrThrowFormatError) {
  std::vector<std::string> goods;
  for (const FrameDetections& f : SampleFrames()) goods.push_back(DetectionsToJsonLine(f, kCameras[f.camera]));
  const std::string alphabet = "{}[]\",:0123456789-+.eE truefalsn\\";
  std::mt19937 rng(42);
  int parsed = 0, refused = 0;
  for (int iter = 0; iter < 1500; ++iter) {
    std::string line = goods[rng() % goods.size()];
    const int edits = 1 + int(rng() % 3);
    for (int e = 0; e < edits && !line.empty(); ++e) {
      const size_t at = rng() % line.size();
      switch (rng() % 3) {
        case 0:
          line[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          line.erase(at, 1 + rng() % 8);
          break;
        default:
          line.insert(at, 1, alphabet[rng() % alphabet.size()]);
          break;
      }
    }
    const std::string path = Write({line});
    try {
      const std::vector<FrameDetections> frames = ReadDetections(path, kCameras);
      ++parsed;
      std::vector<std::string> again;
      for (const FrameDetections& f : frames) again.push_back(DetectionsToJsonLine(f, kCameras[f.camera]));
      const std::vector<FrameDetections> back = ReadDetections(Write(again), kCameras);
      ASSERT_EQ(back.size(), frames.size());
      for (size_t i = 0; i < frames.size(); ++i) ExpectSame(frames[i], back[i]);
    } catch (const util::FormatError& e) {
      ++refused;
      EXPECT_EQ(std::string(e.what()).rfind(path + ":1: ", 0), 0u) << e.what();
    }
  }
  // Most mutations break the line, some keep it valid (a changed digit): both paths are exercised.
  EXPECT_GT(parsed, 50);
  EXPECT_GT(refused, 500);
}

}  // namespace
}  // namespace hanimcap::capture
