#include "hanim/bvh.h"

#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hanim/format_error.h"
#include "tests/mutate_text.h"

namespace hanimcap::hanim {
namespace {

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// Random poses, plus a frame of rotations that sit exactly at or next to gimbal lock for some order.
Motion RandomMotion(const Skeleton& sk, int frames, std::mt19937& rng) {
  Motion m;
  m.loa = sk.loa();
  m.table = sk.table();
  m.fps = 30;
  m.t_ns = FrameTimes(frames, m.fps);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int f = 0; f < frames; ++f) {
    Pose p = Pose::Identity(sk.num_joints());
    p.root_translation = Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (auto& q : p.rotations) q = RandomRotation(rng);
    m.frames.push_back(p);
  }
  const std::vector<Eigen::Quaterniond> special = {
      Eigen::Quaterniond::Identity(),
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())),
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())),
      Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ())),
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())),
  };
  Pose p = Pose::Identity(sk.num_joints());
  for (int j = 0; j < sk.num_joints(); ++j) p.rotations[j] = special[j % special.size()];
  m.t_ns.push_back(FrameTimes(frames + 1, m.fps).back());
  m.frames.push_back(p);
  return m;
}

std::string Write(const Body& body, const Motion& m, BvhOptions options = {}) {
  std::ostringstream out;
  WriteBvh(out, body, m, options);
  return out.str();
}

BvhFile Read(const std::string& text) {
  std::istringstream in(text);
  return ReadBvh(in, "test.bvh");
}

// The line a FormatError names, or -1 when the text parses.
int ErrorLine(const std::string& text, std::string* message = nullptr) {
  try {
    Read(text);
  } catch (const FormatError& e) {
    EXPECT_EQ(e.source(), "test.bvh");
    if (message) *message = e.what();
    return e.line();
  }
  return -1;
}

TEST(Bvh, RoundTripEveryOrderAndLoa) {
  std::mt19937 rng(7);
  for (int loa = 0; loa <= 3; ++loa) {
    const Body body(Skeleton::Build(loa));
    const Motion m = RandomMotion(body.skeleton(), 4, rng);
    for (const EulerOrder& order : AllEulerOrders()) {
      SCOPED_TRACE("LOA " + std::to_string(loa) + " order " + order.Name());
      BvhOptions options;
      options.order = order;
      const BvhFile file = Read(Write(body, m, options));
      const Motion& r = file.motion;
      EXPECT_EQ(r.loa, loa);
      EXPECT_EQ(r.table, Table::kCorrected);
      EXPECT_NEAR(r.fps, 30.0, 1e-9);
      EXPECT_EQ(r.t_ns, m.t_ns);
      ASSERT_EQ(r.num_frames(), m.num_frames());
      for (int f = 0; f < m.num_frames(); ++f) {
        EXPECT_LT((r.frames[f].root_translation - m.frames[f].root_translation).cwiseAbs().maxCoeff(), 1e-9);
        ASSERT_EQ(r.frames[f].rotations.size(), m.frames[f].rotations.size());
        for (int j = 0; j < body.num_joints(); ++j) {
          EXPECT_LT(AngleBetween(r.frames[f].rotations[j], m.frames[f].rotations[j]), 1e-9)
              << "frame " << f << " joint " << body.skeleton().joints()[j].name;
        }
      }
    }
  }
}

TEST(Bvh, OffsetsAreCentreDifferences) {
  for (int loa = 0; loa <= 3; ++loa) {
    const Body body(Skeleton::Build(loa));
    const Skeleton& sk = body.skeleton();
    Motion m;
    m.loa = loa;
    AddFrame(&m, 0, Pose::Identity(sk.num_joints()));
    const BvhFile file = Read(Write(body, m));
    ASSERT_EQ(file.joint_names.size(), static_cast<size_t>(sk.num_joints()));
    for (size_t i = 0; i < file.joint_names.size(); ++i) {
      const int j = sk.JointIndex(file.joint_names[i]);
      ASSERT_GE(j, 0) << file.joint_names[i];
      EXPECT_EQ(file.joint_names[i], sk.joints()[j].name);
      const int p = sk.joints()[j].parent;
      const Eigen::Vector3d expected = p < 0 ? body.center(j) : Eigen::Vector3d(body.center(j) - body.center(p));
      EXPECT_LT((file.offsets[i] - expected).cwiseAbs().maxCoeff(), 1e-12) << file.joint_names[i];
    }
    // Identity rotations and zero translation come back as such.
    EXPECT_LT(file.motion.frames[0].root_translation.norm(), 1e-12);
  }
}

TEST(Bvh, WriterLayout) {
  const Body body(Skeleton::Build(1));
  Motion m;
  m.loa = 1;
  m.fps = 25;
  Pose p = Pose::Identity(body.num_joints());
  p.root_translation = Eigen::Vector3d(0.5, 0, 0);
  AddFrame(&m, 0, p);
  const std::string text = Write(body, m);
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 8u);
  EXPECT_EQ(lines[0], "HIERARCHY");
  EXPECT_EQ(lines[1], "ROOT HumanoidRoot");
  EXPECT_EQ(lines[3], "  OFFSET 0 0.824 0.0277");
  EXPECT_EQ(lines[4], "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation");
  EXPECT_EQ(lines[5], "  JOINT sacroiliac");
  EXPECT_EQ(lines[8], "    CHANNELS 3 Zrotation Xrotation Yrotation");
  EXPECT_EQ(lines[lines.size() - 4], "MOTION");
  EXPECT_EQ(lines[lines.size() - 3], "Frames: 1");
  EXPECT_EQ(lines[lines.size() - 2], "Frame Time: 0.04");
  // Root position = root centre + translation, then 18 joints x 3 zero angles.
  std::string expected = "0.5 0.824 0.0277";
  for (int j = 0; j < 18; ++j) expected += " 0 0 0";
  EXPECT_EQ(lines.back(), expected);
  // One End Site per leaf joint; at LOA 1: the two midtarsals, the two wrists and skullbase.
  size_t end_sites = 0;
  for (const auto& l : lines) end_sites += l.find("End Site") != std::string::npos;
  EXPECT_EQ(end_sites, 5u);
}

TEST(Bvh, HAnim20NamesReadBack) {
  std::mt19937 rng(11);
  for (int loa = 1; loa <= 3; loa += 2) {
    const Body body(Skeleton::Build(loa));
    const Motion m = RandomMotion(body.skeleton(), 2, rng);
    BvhOptions options;
    options.naming = Naming::kHAnim20;
    const std::string text = Write(body, m, options);
    EXPECT_NE(text.find("ROOT humanoid_root"), std::string::npos);
    EXPECT_NE(text.find("JOINT l_talocrural"), std::string::npos);
    EXPECT_EQ(text.find("JOINT l_ankle"), std::string::npos);
    const BvhFile file = Read(text);
    EXPECT_EQ(file.motion.loa, loa);
    for (size_t i = 0; i < file.joint_names.size(); ++i) {
      EXPECT_EQ(file.joint_names[i], body.skeleton().joints()[body.skeleton().JointIndex(file.joint_names[i])].name2);
    }
    for (int f = 0; f < m.num_frames(); ++f) {
      for (int j = 0; j < body.num_joints(); ++j) {
        EXPECT_LT(AngleBetween(file.motion.frames[f].rotations[j], m.frames[f].rotations[j]), 1e-9);
      }
    }
  }
}

// Per-joint channel orders (including a proper Euler order) and a shuffled root position order,
// with angles whose quaternions are easy to work out by hand.
const char* kMixed = R"(HIERARCHY
ROOT HumanoidRoot
{
  OFFSET 0 0.824 0.0277
  CHANNELS 6 Zposition Xposition Yposition Xrotation Yrotation Zrotation
  JOINT sacroiliac
  {
    OFFSET 0 0.09 -0.01
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT l_hip
    {
      OFFSET 0.096 -0.1 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT l_knee
      {
        OFFSET 0 -0.4 0
        CHANNELS 3 Zrotation Xrotation Zrotation
        End Site
        {
          OFFSET 0 -0.4 0
        }
      }
    }
    JOINT r_hip
    {
      OFFSET -0.096 -0.1 0
      channels 3 yROTATION xrotation Zrotation
      End Site
      {
        OFFSET 0 -0.4 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
3 1 2  90 0 0  0 0 0  90 90 0  90 0 90  0 0 60
0 0 0.824  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0
)";

TEST(Bvh, MixedChannelOrdersHandComputed) {
  // "channels" in lower case is not a keyword: fix that line first, then check the reader.
  std::string text = kMixed;
  EXPECT_EQ(ErrorLine(text), 27);
  text.replace(text.find("channels"), 8, "CHANNELS");
  const BvhFile file = Read(text);
  const Motion& m = file.motion;
  const Skeleton sk = Skeleton::Build(1);
  EXPECT_EQ(m.loa, 1);
  EXPECT_DOUBLE_EQ(m.fps, 25.0);
  EXPECT_EQ(m.t_ns, (std::vector<int64_t>{0, 40000000}));
  ASSERT_EQ(m.num_frames(), 2);
  EXPECT_EQ(file.joint_names, (std::vector<std::string>{"HumanoidRoot", "sacroiliac", "l_hip", "l_knee", "r_hip"}));
  EXPECT_LT((file.offsets[2] - Eigen::Vector3d(0.096, -0.1, 0)).norm(), 1e-15);

  const double h = std::sqrt(0.5);
  const auto expect_q = [&](int frame, const char* joint, Eigen::Quaterniond expected) {
    const int j = sk.JointIndex(joint);
    ASSERT_GE(j, 0);
    EXPECT_LT(AngleBetween(m.frames[frame].rotations[j], expected), 1e-12) << joint << " frame " << frame;
  };
  // Root: Xrotation 90 -> (cos 45, sin 45, 0, 0).
  expect_q(0, "HumanoidRoot", Eigen::Quaterniond(h, h, 0, 0));
  expect_q(0, "sacroiliac", Eigen::Quaterniond::Identity());
  // l_hip ZXY (90, 90, 0): Rz(90) * Rx(90) = (h,0,0,h) * (h,h,0,0) = (1/2, 1/2, 1/2, 1/2).
  expect_q(0, "l_hip", Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5));
  // l_knee ZXZ (90, 0, 90): a half turn about Z.
  expect_q(0, "l_knee", Eigen::Quaterniond(0, 0, 0, 1));
  // r_hip YXZ (0, 0, 60): (cos 30, 0, 0, sin 30).
  expect_q(0, "r_hip", Eigen::Quaterniond(std::cos(M_PI / 6), 0, 0, std::sin(M_PI / 6)));
  // Joints the file lacks stay identity.
  for (const char* absent : {"vl5", "skullbase", "l_shoulder", "r_wrist", "l_ankle"}) {
    expect_q(0, absent, Eigen::Quaterniond::Identity());
  }
  for (int j = 0; j < sk.num_joints(); ++j) expect_q(1, sk.joints()[j].name.c_str(), Eigen::Quaterniond::Identity());
  // Root position channels Zposition Xposition Yposition = 3 1 2 -> (1, 2, 3) minus the root centre.
  EXPECT_LT((m.frames[0].root_translation - Eigen::Vector3d(1, 2 - 0.824, 3 - 0.0277)).norm(), 1e-12);
  EXPECT_LT((m.frames[1].root_translation - Eigen::Vector3d(0, 0, -0.0277)).norm(), 1e-12);
}

TEST(Bvh, LowestLoaHoldingEveryJoint) {
  // l_subtalar (written with its 2.0 name) first appears at LOA 2; it hangs off l_knee, skipping
  // l_ankle, an ancestor the file leaves out.
  const char* text = R"(HIERARCHY
ROOT HumanoidRoot
{
  OFFSET 0 0.824 0.0277
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT l_knee
  {
    OFFSET 0.1 -0.4 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT l_tarsometatarsal_2
    {
      OFFSET 0 -0.4 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 -0.1 0
      }
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.01
0 0.824 0.0277 0 0 0 0 0 30 45 0 0
)";
  const BvhFile file = Read(text);
  EXPECT_EQ(file.motion.loa, 2);
  const Skeleton sk = Skeleton::Build(2);
  const auto& r = file.motion.frames[0].rotations;
  EXPECT_LT(AngleBetween(r[sk.JointIndex("l_subtalar")],
                         Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()))),
            1e-12);
  EXPECT_LT(AngleBetween(r[sk.JointIndex("l_knee")],
                         Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitY()))),
            1e-12);
  EXPECT_EQ(r[sk.JointIndex("l_ankle")].coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(file.joint_names, (std::vector<std::string>{"HumanoidRoot", "l_knee", "l_tarsometatarsal_2"}));
}

// A small valid file; the error tests below change one line each, keeping the line numbers.
const std::vector<std::string> kBase = {
    "HIERARCHY",                                                                 // 1
    "ROOT HumanoidRoot",                                                         // 2
    "{",                                                                         // 3
    "  OFFSET 0 0.824 0.0277",                                                   // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",  // 5
    "  JOINT sacroiliac",                                                        // 6
    "  {",                                                                       // 7
    "    OFFSET 0 0.09 -0.01",                                                   // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation",                              // 9
    "    End Site",                                                              // 10
    "    {",                                                                     // 11
    "      OFFSET 0 0.1 0",                                                      // 12
    "    }",                                                                     // 13
    "  }",                                                                       // 14
    "}",                                                                         // 15
    "MOTION",                                                                    // 16
    "Frames: 2",                                                                 // 17
    "Frame Time: 0.04",                                                          // 18
    "0 0.824 0.0277 0 0 0 0 0 0",                                                // 19
    "0 0.824 0.0277 10 0 0 0 0 0",                                               // 20
};

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// kBase with line `line` (1-based) replaced.
std::string With(int line, const std::string& text) {
  std::vector<std::string> lines = kBase;
  lines[line - 1] = text;
  return Join(lines);
}

std::string FirstLines(int count) { return Join(std::vector<std::string>(kBase.begin(), kBase.begin() + count)); }

TEST(Bvh, BaseFileIsValid) {
  const BvhFile file = Read(Join(kBase));
  EXPECT_EQ(file.motion.loa, 1);
  EXPECT_EQ(file.motion.num_frames(), 2);
  EXPECT_LT(AngleBetween(file.motion.frames[1].rotations[0],
                         Eigen::Quaterniond(Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitZ()))),
            1e-12);
  // Windows line ends and tabs are whitespace too.
  std::string crlf;
  for (const auto& l : kBase) crlf += "\t" + l + "\r\n";
  EXPECT_EQ(Read(crlf).motion.num_frames(), 2);
}

TEST(Bvh, ParentMustBeAnHAnimAncestor) {
  std::string text = kMixed;
  text.replace(text.find("channels"), 8, "CHANNELS");
  // l_hip hanging directly off the root skips sacroiliac: fine.
  EXPECT_EQ(ErrorLine(With(6, "  JOINT l_hip")), -1);
  // r_knee under l_hip is not.
  std::string wrong = text;
  wrong.replace(wrong.find("JOINT l_knee"), 12, "JOINT r_knee");
  std::string message;
  EXPECT_EQ(ErrorLine(wrong, &message), 14);
  EXPECT_NE(message.find("r_knee"), std::string::npos) << message;
  // The root must be the root.
  std::string root = text;
  root.replace(root.find("ROOT HumanoidRoot"), 17, "ROOT vl5");
  EXPECT_EQ(ErrorLine(root), 2);
}

TEST(Bvh, ErrorsNameTheLine) {
  struct Case {
    std::string text;
    int line;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"", 0, "empty"},
      {"  \n\n \t\n", 0, "empty"},
      {With(1, "HIERARCH"), 1, "HIERARCHY"},
      {With(2, "RUT HumanoidRoot"), 2, "unknown keyword"},
      {With(6, "  JIONT sacroiliac"), 6, "unknown keyword 'JIONT'"},
      {With(6, "  JOINT sacroilica"), 6, "unknown joint name 'sacroilica'"},
      {With(6, "  JOINT humanoid_root"), 6, "duplicate joint"},
      {With(7, ""), 8, "expected '{'"},
      {With(15, ""), 16, "missing '}' closing joint HumanoidRoot"},
      {FirstLines(12), 12, "end of file"},
      {With(8, "    OFFSET 0 0.09"), 9, "non-numeric offset 'CHANNELS'"},
      {With(8, "    OFFSET 0 0,09 -0.01"), 8, "non-numeric"},
      {With(9, "    CHANNELS 3 Zrotation Xrotation Wrotation"), 9, "bad channel name 'Wrotation'"},
      {With(9, "    CHANNELS 4 Zrotation Xrotation Yrotation Xposition"), 9, "channel count"},
      {With(9, "    CHANNELS 3 Zrotation Zrotation Yrotation"), 9, "Euler order"},
      {With(5, "  CHANNELS 6 Xposition Xposition Zposition Zrotation Xrotation Yrotation"), 5, "twice"},
      {With(5, "  CHANNELS 6 Xposition Yposition Zrotation Zrotation Xrotation Yrotation"), 5, "rotation channels"},
      {FirstLines(15), 15, "missing MOTION"},
      {With(16, "MOTON"), 16, "unknown keyword 'MOTON'"},
      {With(17, "Frames: 3"), 17, "Frames: 3"},
      {With(17, "Frames: 1"), 20, "more frame lines"},
      {With(17, "Frames: two"), 17, "frame count"},
      {With(18, "Frame Time: 0"), 18, "positive"},
      {With(18, "Frame Time: -0.04"), 18, "positive"},
      {With(18, "Frame Time: fast"), 18, "non-numeric"},
      {With(19, "0 0.824 0.0277 0 0 0 0 0"), 19, "8 values"},
      {With(20, "0 0.824 0.0277 10 0 0 0 0 0 0"), 20, "10 values"},
      {With(20, "0 0.824 0.0277 10 0 abc 0 0 0"), 20, "non-numeric value 'abc'"},
      {With(19, "0 0.824 0.0277 nan 0 0 0 0 0"), 19, "non-numeric"},
  };
  for (const Case& c : cases) {
    std::string message;
    EXPECT_EQ(ErrorLine(c.text, &message), c.line) << c.text;
    EXPECT_NE(message.find(c.says), std::string::npos) << "message: " << message << "\nexpected: " << c.says;
  }
}

TEST(Bvh, NonRootPositionChannelsMustEqualTheOffset) {
  std::vector<std::string> lines = kBase;
  lines[8] = "    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation";
  lines[18] = "0 0.824 0.0277 0 0 0 0 0.09 -0.01 0 0 0";
  lines[19] = "0 0.824 0.0277 10 0 0 0 0.0900000001 -0.01 5 0 0";
  const BvhFile ok = Read(Join(lines));
  EXPECT_LT(AngleBetween(ok.motion.frames[1].rotations[1],
                         Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitZ()))),
            1e-12);
  lines[19] = "0 0.824 0.0277 10 0 0 0 0.1 -0.01 5 0 0";
  std::string message;
  EXPECT_EQ(ErrorLine(Join(lines), &message), 20);
  EXPECT_NE(message.find("sacroiliac"), std::string::npos) << message;
}

TEST(Bvh, RootWithoutPositionChannelsStaysAtItsOffset) {
  std::vector<std::string> lines = kBase;
  lines[3] = "  OFFSET 0 1 0";
  lines[4] = "  CHANNELS 3 Zrotation Xrotation Yrotation";
  lines[18] = "0 0 0 0 0 0";
  lines[19] = "10 0 0 0 0 0";
  const BvhFile file = Read(Join(lines));
  EXPECT_LT((file.motion.frames[1].root_translation - Eigen::Vector3d(0, 1 - 0.824, -0.0277)).norm(), 1e-12);
}

// Random byte edits of a valid file must either parse into a valid motion or throw FormatError.
TEST(Bvh, MutatedFilesParseOrThrowFormatError) {
  std::mt19937 rng(1234);
  const Body body(Skeleton::Build(1));
  const std::string valid = Write(body, RandomMotion(body.skeleton(), 3, rng));
  const char kAlphabet[] = "0123456789.-+eE {}\n\t\rXYZxyzJOINTEndSiteMOTIONFrames:\0\xff";
  const std::string alphabet(kAlphabet, sizeof kAlphabet - 1);
  int parsed = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    const std::string text = test_util::MutateText(valid, alphabet, 4, rng);
    try {
      const BvhFile file = Read(text);
      EXPECT_NO_THROW(CheckMotion(file.motion, Skeleton::Build(file.motion.loa)));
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
