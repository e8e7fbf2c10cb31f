#include "hanim/motion_json.h"

#include <bit>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hanim/format_error.h"
#include "tests/mutate_text.h"

namespace hanimcap::hanim {
namespace {

Motion RandomMotion(int loa, Table table, int frames, std::mt19937& rng) {
  const Skeleton sk = Skeleton::Build(loa, table);
  Motion m;
  m.loa = loa;
  m.table = table;
  std::uniform_real_distribution<double> u(-2, 2);
  std::normal_distribution<double> n;
  m.fps = 10 + std::abs(u(rng)) * 50;  // not a round number
  int64_t t = static_cast<int64_t>(rng() % 1000);
  for (int f = 0; f < frames; ++f) {
    Pose p = Pose::Identity(sk.num_joints());
    p.root_translation = Eigen::Vector3d(u(rng), u(rng), u(rng)) * std::pow(10.0, static_cast<int>(rng() % 7) - 3);
    for (auto& q : p.rotations) q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
    AddFrame(&m, t, p);
    t += 1 + static_cast<int64_t>(rng() % 100000000);
  }
  return m;
}

std::string Write(const Motion& m) {
  std::ostringstream out;
  WriteMotionJson(out, m);
  return out.str();
}

Motion Read(const std::string& text) {
  std::istringstream in(text);
  return ReadMotionJson(in, "test.json");
}

bool Same(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }

void ExpectIdentical(const Motion& a, const Motion& b) {
  EXPECT_EQ(a.loa, b.loa);
  EXPECT_EQ(a.table, b.table);
  EXPECT_TRUE(Same(a.fps, b.fps)) << a.fps << " " << b.fps;
  EXPECT_EQ(a.t_ns, b.t_ns);
  ASSERT_EQ(a.num_frames(), b.num_frames());
  for (int f = 0; f < a.num_frames(); ++f) {
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(Same(a.frames[f].root_translation[i], b.frames[f].root_translation[i]));
    ASSERT_EQ(a.frames[f].rotations.size(), b.frames[f].rotations.size());
    for (size_t j = 0; j < a.frames[f].rotations.size(); ++j) {
      for (int i = 0; i < 4; ++i) {
        EXPECT_TRUE(Same(a.frames[f].rotations[j].coeffs()[i], b.frames[f].rotations[j].coeffs()[i]))
            << "frame " << f << " joint " << j;
      }
    }
  }
}

int ErrorLine(const std::string& text, std::string* message = nullptr) {
  try {
    Read(text);
  } catch (const FormatError& e) {
    EXPECT_EQ(e.source(), "test.json");
    if (message) *message = e.what();
    return e.line();
  }
  return -1;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

TEST(MotionJson, ExactRoundTripAtEveryLoa) {
  std::mt19937 rng(3);
  for (int loa = 0; loa <= 3; ++loa) {
    for (Table table : {Table::kCorrected, Table::kAnnex}) {
      SCOPED_TRACE("LOA " + std::to_string(loa));
      const Motion m = RandomMotion(loa, table, 5, rng);
      const std::string text = Write(m);
      ExpectIdentical(Read(text), m);
      // Any JSON layout reads the same.
      ExpectIdentical(Read(nlohmann::json::parse(text).dump(2)), m);
    }
  }
  // Special values: negative zero, subnormals, extremes.
  Motion m = RandomMotion(1, Table::kCorrected, 1, rng);
  m.frames[0].root_translation = Eigen::Vector3d(-0.0, 5e-324, 1.7976931348623157e308);
  m.t_ns[0] = -1;
  AddFrame(&m, std::numeric_limits<int64_t>::max(), m.frames[0]);
  ExpectIdentical(Read(Write(m)), m);
}

TEST(MotionJson, Layout) {
  std::mt19937 rng(5);
  const Motion m = RandomMotion(1, Table::kCorrected, 3, rng);
  const std::vector<std::string> lines = Lines(Write(m));
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0].rfind(R"({"format":"hanimcap-motion","version":1,"loa":1,"table":"corrected","fps":)", 0), 0u)
      << lines[0];
  EXPECT_EQ(lines[1].rfind(R"("joints":["HumanoidRoot","sacroiliac","l_hip",)", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2], R"("frames":[)");
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(lines[3 + f].rfind(R"({"t_ns":)" + std::to_string(m.t_ns[f]) + R"(,"root_translation":[)", 0), 0u);
    EXPECT_NE(lines[3 + f].find(R"("rotations":[[)"), std::string::npos);
  }
  EXPECT_EQ(lines[6], "]}");
  // Zero frames is a valid, empty motion.
  Motion empty;
  empty.loa = 0;
  const Motion back = Read(Write(empty));
  EXPECT_EQ(back.num_frames(), 0);
  EXPECT_EQ(back.loa, 0);
}

TEST(MotionJson, NearUnitQuaternionsAreNormalised) {
  Motion m;
  m.loa = 0;
  AddFrame(&m, 0, Pose::Identity(1));
  std::vector<std::string> lines = Lines(Write(m));
  ASSERT_EQ(lines[3], R"({"t_ns":0,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]})");
  lines[3] = R"({"t_ns":0,"root_translation":[0.0,0.0,0.0],"rotations":[[0.6000003,0,0.8000004,0]]})";
  const Motion back = Read(Join(lines));
  EXPECT_NEAR(back.frames[0].rotations[0].norm(), 1.0, 1e-15);
  EXPECT_NEAR(back.frames[0].rotations[0].y(), 0.8, 1e-15);
  lines[3] = R"({"t_ns":0,"root_translation":[0.0,0.0,0.0],"rotations":[[0.600001,0,0.800001,0]]})";
  std::string message;
  EXPECT_EQ(ErrorLine(Join(lines), &message), 4);
  EXPECT_NE(message.find("unit quaternion"), std::string::npos) << message;
}

TEST(MotionJson, ErrorsNameTheLine) {
  // A three-frame LOA 0 motion: line 1 the header, 2 the joints, 3 "frames":[, 4-6 frames, 7 "]}".
  Motion m;
  m.loa = 0;
  for (int f = 0; f < 3; ++f) AddFrame(&m, f * 1000, Pose::Identity(1));
  const std::vector<std::string> base = Lines(Write(m));
  ASSERT_EQ(base.size(), 7u);
  const auto with = [&](int line, const std::string& text) {
    std::vector<std::string> l = base;
    l[line - 1] = text;
    return Join(l);
  };
  const std::string frame = R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)";
  ASSERT_EQ(base[4], frame);
  const std::string header = base[0];
  const auto header_with = [&](const std::string& from, const std::string& to) {
    std::string h = header;
    h.replace(h.find(from), from.size(), to);
    return with(1, h);
  };
  struct Case {
    std::string text;
    int line;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"", 1, "syntax error"},
      {"\n\n  [1, 2]\n", 3, "one JSON object"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]},)"), 5, "column 77"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]})"), 6, "syntax error"},
      {with(5, R"({"t_ns":1e999,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)"), 5, "overflow"},
      {with(5, R"({"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)"), 5, "missing \"t_ns\""},
      {with(5, R"({"t_ns":1000.5,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)"), 5, "integer"},
      {with(6, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]})"), 6, "not after"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)"), 5,
       "root_translation has 2"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,"0",0.0],"rotations":[[1.0,0.0,0.0,0.0]]},)"), 5, "number"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[]},)"), 5,
       "rotations has 0 elements, expected 1"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0]]},)"), 5, "HumanoidRoot"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[2.0,0.0,0.0,0.0]]},)"), 5,
       "unit quaternion"},
      {with(5, R"({"t_ns":1000,"root_translation":[0.0,0.0,0.0],"rotations":[[1.0,0.0,0.0,0.0]],"x":1},)"), 5,
       "unknown key \"x\""},
      {with(5, "7,"), 5, "must be an object"},
      {header_with("hanimcap-motion", "other-motion"), 1, "\"format\""},
      {header_with("\"version\":1", "\"version\":2"), 1, "version 2"},
      {header_with("\"loa\":0", "\"loa\":4"), 1, "\"loa\" must be"},
      {header_with("\"loa\":0", "\"loa\":1"), 2, "LOA 1 has 18"},
      {header_with("corrected", "raw"), 1, "\"table\""},
      {header_with("\"fps\":30.0", "\"fps\":0"), 1, "positive"},
      {header_with("\"fps\":30.0", "\"fps\":\"30\""), 1, "number"},
      {header_with("\"fps\":30.0,", ""), 1, "missing \"fps\""},
      {header_with("\"fps\":30.0", "\"fps\":30.0,\"loa\":0"), 1, "duplicate key \"loa\""},
      {with(2, R"("joints":["humanoid_root"],)"), 2, "joints[0] is \"humanoid_root\""},
      {base[0] + "\n" + base[1] + "\n" + R"("frames":7})", 3, "\"frames\" must be an array"},
      {with(3, R"("frames":7,"x":[)"), 3, "unknown key \"x\""},
      {with(3, R"("frames":{},)"), 4, "syntax error"},  // '{' where a key should be
  };
  for (const Case& c : cases) {
    std::string message;
    EXPECT_EQ(ErrorLine(c.text, &message), c.line) << c.text;
    EXPECT_NE(message.find(c.says), std::string::npos) << "message: " << message << "\nexpected: " << c.says;
  }
}

TEST(MotionJson, ErrorsNameTheLineOfAReformattedFile) {
  Motion m;
  m.loa = 0;
  for (int f = 0; f < 2; ++f) AddFrame(&m, f, Pose::Identity(1));
  nlohmann::json doc = nlohmann::json::parse(Write(m));
  const auto line_of = [](const std::string& text, const std::string& what) {
    const size_t at = text.find(what);
    EXPECT_NE(at, std::string::npos) << what;
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  };
  nlohmann::json bad = doc;
  bad["version"] = 3;
  std::string text = bad.dump(2);
  EXPECT_EQ(ErrorLine(text), line_of(text, "\"version\""));
  bad = doc;
  bad["extra"] = true;
  text = bad.dump(2);
  EXPECT_EQ(ErrorLine(text), line_of(text, "\"extra\""));
  bad = doc;
  bad["frames"][1]["t_ns"] = 0;
  text = bad.dump(2);
  // dump(2) sorts keys: the second frame's '{' is the line before its "root_translation".
  const size_t first = text.find("\"root_translation\"");
  const size_t second = text.find("\"root_translation\"", first + 1);
  ASSERT_NE(second, std::string::npos);
  EXPECT_EQ(ErrorLine(text), line_of(text.substr(0, second) + "@", "@") - 1);
}

// Random byte edits of a valid file must either parse into a valid motion or throw FormatError.
TEST(MotionJson, MutatedFilesParseOrThrowFormatError) {
  std::mt19937 rng(99);
  const std::string valid = Write(RandomMotion(0, Table::kCorrected, 4, rng));
  const char kAlphabet[] = "0123456789.-+eE {}[]:,\"\n\ttrufalsn\\\0\xff";
  const std::string alphabet(kAlphabet, sizeof kAlphabet - 1);
  int parsed = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const std::string text = test_util::MutateText(valid, alphabet, 3, rng);
    try {
      const Motion m = Read(text);
      EXPECT_NO_THROW(CheckMotion(m, Skeleton::Build(m.loa, m.table)));
      ++parsed;
    } catch (const FormatError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a FormatError: " << e.what() << "\n" << text;
    }
  }
  EXPECT_GT(parsed, 0);
}

}  // namespace
}  // namespace hanimcap::hanim
