#include "hanim/scene_writer.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hanim/annex.h"
#include "hanim/rotation.h"
#include "hanim/scene_geometry.h"

namespace hanimcap::hanim {
namespace {

const std::string kSchema = std::string(HANIMCAP_SHARED_DIR) + "/spec/x3d-4.0-schema/x3d-4.0.xsd";

// `frames` frames at 30 fps in which every joint turns by its own random rotation (angles up to
// sqrt(3) rad, clear of the axis flip at pi) and the root moves.
Motion RandomMotion(const Skeleton& skeleton, int frames, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Motion m;
  m.loa = skeleton.loa();
  m.fps = 30;
  const std::vector<int64_t> times = FrameTimes(frames, m.fps);
  for (int f = 0; f < frames; ++f) {
    Pose p = Pose::Identity(skeleton.num_joints());
    p.root_translation = Eigen::Vector3d(u(rng), 0.1 * u(rng), u(rng));
    for (auto& q : p.rotations) q = FromRotationVector(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    AddFrame(&m, times[f], p);
  }
  return m;
}

std::string ToX3d(const Body& body, const Motion* motion, const SceneOptions& options = {}) {
  std::ostringstream out;
  WriteX3d(out, body, motion, options);
  return out.str();
}

std::string ToVrml(const Body& body, const Motion* motion, const SceneOptions& options = {}) {
  std::ostringstream out;
  WriteVrml(out, body, motion, options);
  return out.str();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The temp files this test wrote, removed when it passes (kept to look at when it fails).
std::vector<std::string>& TempFiles() {
  static std::vector<std::string> files;
  return files;
}

// A file in the test temp folder, unique to this process and test.
std::string TempPath(const std::string& name) {
  const auto* test = testing::UnitTest::GetInstance()->current_test_info();
  std::string id = std::string(test->test_suite_name()) + "_" + test->name();
  for (char& c : id) {
    if (c == '/') c = '_';
  }
  TempFiles().push_back(testing::TempDir() + "hanimcap_" + std::to_string(getpid()) + "_" + id + "_" + name);
  return TempFiles().back();
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

bool HaveProgram(const std::string& name) {
  return std::system(("command -v " + name + " > /dev/null 2>&1").c_str()) == 0;
}

// Everything `command` prints, stdout and stderr.
std::string RunCommand(const std::string& command) {
  const std::string log = TempPath("log.txt");
  const int status = std::system(("{ " + command + "; } > '" + log + "' 2>&1").c_str());
  (void)status;  // both tools report through their output, not the exit code
  return ReadFile(log);
}

// What tovrmlx3d complains about while reading the file (its stderr; the converted scene goes to
// /dev/null). Every problem it finds, even a fatal parse error, is a "Warning".
std::string Tovrmlx3d(const std::string& name, const std::string& vrml) {
  return RunCommand("tovrmlx3d '" + WriteTemp(name, vrml) + "' --encoding=classic 2>&1 > /dev/null");
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

// The text between the first `marker` in `text` and the next `end`, or a test failure. (Plain
// search rather than std::regex, which GCC 12 warns about in sanitizer builds.)
std::string Between(const std::string& text, const std::string& marker, const std::string& end) {
  const size_t from = text.find(marker);
  const size_t to = from == std::string::npos ? from : text.find(end, from + marker.size());
  if (to == std::string::npos) {
    ADD_FAILURE() << "no " << marker << " ... " << end;
    return "";
  }
  return text.substr(from + marker.size(), to - from - marker.size());
}

// The value of attribute `name` of the first XML element that starts with `element`.
std::string Attribute(const std::string& text, const std::string& element, const std::string& name) {
  return Between(Between(text, element, ">") + ">", " " + name + "='", "'");
}

// Every name after a DEF: "DEF='name'" in X3D, "DEF name " in VRML.
std::vector<std::string> DefNames(const std::string& text, const std::string& marker, char end) {
  std::vector<std::string> names;
  for (size_t at = text.find(marker); at != std::string::npos; at = text.find(marker, at + 1)) {
    const size_t from = at + marker.size();
    names.push_back(text.substr(from, text.find(end, from) - from));
  }
  return names;
}

std::vector<double> Numbers(const std::string& text) {
  std::string spaced = text;
  for (char& c : spaced) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(spaced);
  std::vector<double> out;
  std::string word;
  while (in >> word) out.push_back(std::stod(word));
  return out;
}

Eigen::Vector3d AnnexRootCenter(int loa) {
  for (const AnnexEntry& e : AnnexTable(loa, EntryKind::kJoint, Table::kCorrected)) {
    if (e.name == "HumanoidRoot") return e.value;
  }
  ADD_FAILURE() << "no HumanoidRoot at LOA " << loa;
  return Eigen::Vector3d::Zero();
}

// Expects the four numbers of keyValue frame `frame` (one "x y z angle" each) to be the axis
// and angle of `q` to 1e-9.
void ExpectAxisAngle(const std::vector<double>& key_values, int frame, const Eigen::Quaterniond& q) {
  ASSERT_GE(key_values.size(), 4u * (frame + 1));
  const Eigen::Vector3d v = ToRotationVector(q);
  const Eigen::Vector3d axis = v.normalized();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(key_values[4 * frame + i], axis[i], 1e-9) << "axis " << i;
  EXPECT_NEAR(key_values[4 * frame + 3], v.norm(), 1e-9) << "angle";
}

class SceneLoaTest : public testing::TestWithParam<int> {
 protected:
  SceneLoaTest() : body_(Skeleton::Build(GetParam())), motion_(RandomMotion(body_.skeleton(), 4)) {}

  void TearDown() override {
    if (!HasFailure()) {
      for (const std::string& path : TempFiles()) std::filesystem::remove(path);
    }
    TempFiles().clear();
  }

  const Skeleton& skeleton() const { return body_.skeleton(); }

  Body body_;
  Motion motion_;
};

TEST_P(SceneLoaTest, X3dValidatesAgainstTheSchema) {
  if (!HaveProgram("xmllint") || !std::filesystem::exists(kSchema)) GTEST_SKIP() << "no xmllint or no " << kSchema;
  SceneOptions with_motion_node;
  with_motion_node.hanim_motion = true;
  SceneOptions bare;
  bare.segment_geometry = false;
  bare.site_markers = false;
  bare.loop = false;
  Motion one = RandomMotion(skeleton(), 1);
  Motion none = RandomMotion(skeleton(), 0);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"motion.x3d", ToX3d(body_, &motion_)},
      {"hanim_motion.x3d", ToX3d(body_, &motion_, with_motion_node)},
      {"still.x3d", ToX3d(body_, nullptr)},
      {"bare.x3d", ToX3d(body_, &motion_, bare)},
      {"one_frame.x3d", ToX3d(body_, &one, with_motion_node)},
      {"no_frames.x3d", ToX3d(body_, &none, with_motion_node)},
  };
  // One xmllint run for all files: reading the schema takes it two seconds.
  std::string command = "xmllint --noout --schema '" + kSchema + "'";
  std::vector<std::string> paths;
  for (const auto& [name, x3d] : files) {
    paths.push_back(WriteTemp(name, x3d));
    command += " '" + paths.back() + "'";
  }
  const std::string verdicts = RunCommand(command);
  for (const std::string& path : paths) {
    EXPECT_NE(verdicts.find(path + " validates"), std::string::npos) << path << ":\n" << verdicts;
  }
}

TEST_P(SceneLoaTest, VrmlParsesWithoutWarnings) {
  if (!HaveProgram("tovrmlx3d")) GTEST_SKIP() << "no tovrmlx3d (Debian package view3dscene)";
  Motion one = RandomMotion(skeleton(), 1);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"motion.wrl", ToVrml(body_, &motion_)},
      {"still.wrl", ToVrml(body_, nullptr)},
      {"one_frame.wrl", ToVrml(body_, &one)},
  };
  for (const auto& [name, vrml] : files) {
    const std::string complaints = Tovrmlx3d(name, vrml);
    EXPECT_EQ(complaints.find("Warning"), std::string::npos) << name << ":\n" << complaints.substr(0, 4000);
    EXPECT_EQ(complaints.find("Error"), std::string::npos) << name << ":\n" << complaints.substr(0, 4000);
  }
}

TEST_P(SceneLoaTest, UseListsHoldEveryJointSegmentAndSite) {
  const int loa = GetParam();
  const int joints = static_cast<int>(AnnexTable(loa, EntryKind::kJoint, Table::kCorrected).size());
  const int sites = static_cast<int>(AnnexTable(loa, EntryKind::kSite, Table::kCorrected).size());
  EXPECT_EQ(joints, (std::vector<int>{1, 18, 71, 89})[loa]);
  const std::string x3d = ToX3d(body_, &motion_);
  EXPECT_EQ(Count(x3d, "containerField='joints'"), joints);
  EXPECT_EQ(Count(x3d, "containerField='segments'"), joints);
  EXPECT_EQ(Count(x3d, "containerField='sites'"), sites);
  EXPECT_EQ(Count(x3d, "<HAnimJoint DEF="), joints);
  EXPECT_EQ(Count(x3d, "<HAnimSegment DEF="), joints);
  EXPECT_EQ(Count(x3d, "<HAnimSite DEF="), sites);
  EXPECT_EQ(Count(x3d, "containerField='skeleton'"), 1);

  const std::string vrml = ToVrml(body_, &motion_);
  EXPECT_EQ(Count(Between(vrml, "\n  joints [", "]"), "USE "), joints);
  EXPECT_EQ(Count(Between(vrml, "\n  segments [", "]"), "USE "), joints);
  EXPECT_EQ(Count(Between(vrml, "\n  sites [", "]"), "USE "), sites);
  EXPECT_EQ(Count(vrml, " Joint {\n"), joints);
  EXPECT_EQ(Count(vrml, " Segment {\n"), joints);
  EXPECT_EQ(Count(vrml, " Site {\n"), sites);
}

TEST_P(SceneLoaTest, NamesFollowTheEdition) {
  const std::string x3d = ToX3d(body_, &motion_);
  const std::string vrml = ToVrml(body_, &motion_);
  for (const Joint& j : skeleton().joints()) {
    EXPECT_NE(x3d.find("<HAnimJoint DEF='hanimcap_" + j.name2 + "' name='" + j.name2 + "'"), std::string::npos);
    EXPECT_NE(x3d.find("<HAnimSegment DEF='hanimcap_" + j.segment2 + "' name='" + j.segment2 + "'"), std::string::npos);
    EXPECT_NE(vrml.find("DEF hanimcap_" + j.name + " Joint {\n"), std::string::npos) << j.name;
    EXPECT_NE(vrml.find("name \"" + j.segment + "\""), std::string::npos) << j.segment;
  }
  for (const Site& s : skeleton().sites()) {
    EXPECT_NE(x3d.find("name='" + s.name2 + "'"), std::string::npos) << s.name2;
    EXPECT_NE(vrml.find("DEF hanimcap_" + s.name + " Site {\n"), std::string::npos) << s.name;
  }
  EXPECT_NE(x3d.find("version='2.0' skeletalConfiguration='BASIC' loa='" + std::to_string(GetParam()) + "'"),
            std::string::npos);
  EXPECT_NE(vrml.find("version \"1.1\"\n"), std::string::npos);
}

TEST_P(SceneLoaTest, DefNamesAreUnique) {
  const std::string x3d = ToX3d(body_, &motion_);
  const std::string vrml = ToVrml(body_, &motion_);
  for (const std::vector<std::string>& names : {DefNames(x3d, "DEF='", '\''), DefNames(vrml, "DEF ", ' ')}) {
    std::set<std::string> seen;
    for (const std::string& name : names) EXPECT_TRUE(seen.insert(name).second) << "DEF " << name << " twice";
    EXPECT_GE(seen.size(), 2u * skeleton().num_joints() + skeleton().sites().size());
  }
}

TEST_P(SceneLoaTest, RootCenterIsTheAnnexValueExactly) {
  const Eigen::Vector3d annex = AnnexRootCenter(GetParam());
  const std::vector<double> x3d = Numbers(
      Attribute(ToX3d(body_, nullptr), "<HAnimJoint DEF='hanimcap_humanoid_root' name='humanoid_root'", "center"));
  const std::vector<double> vrml = Numbers(
      Between(Between(ToVrml(body_, nullptr), "DEF hanimcap_HumanoidRoot Joint {", "children ["), "center ", "\n"));
  ASSERT_EQ(x3d.size(), 3u);
  ASSERT_EQ(vrml.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(x3d[i], annex[i]);
    EXPECT_EQ(vrml[i], annex[i]);
  }
}

TEST_P(SceneLoaTest, KeyValuesAreTheFramesRotations) {
  const int joint = skeleton().num_joints() - 1;  // the last joint of every LOA: the root at LOA 0
  const Joint& j = skeleton().joints()[joint];
  const int frame = 2;
  const std::string x3d = ToX3d(body_, &motion_);
  const std::string vrml = ToVrml(body_, &motion_);

  const std::string x3d_node = "<OrientationInterpolator DEF='hanimcap_" + j.name2 + "_RotationInterpolator'";
  const std::vector<double> x3d_keys = Numbers(Attribute(x3d, x3d_node, "key"));
  const std::vector<double> x3d_values = Numbers(Attribute(x3d, x3d_node, "keyValue"));
  const std::string vrml_node =
      Between(vrml, "DEF hanimcap_" + j.name + "_RotationInterpolator OrientationInterpolator {\n", "}");
  const std::vector<double> vrml_keys = Numbers(Between(vrml_node, "  key [", "]"));
  const std::vector<double> vrml_values = Numbers(Between(vrml_node, "  keyValue [", "]"));

  const double key = static_cast<double>(motion_.t_ns[frame]) / static_cast<double>(motion_.t_ns.back());
  ASSERT_EQ(x3d_keys.size(), 4u);
  ASSERT_EQ(vrml_keys.size(), 4u);
  EXPECT_EQ(x3d_keys[frame], key);
  EXPECT_EQ(vrml_keys[frame], key);
  EXPECT_EQ(x3d_keys.back(), 1.0);
  ASSERT_EQ(x3d_values.size(), 16u);
  ASSERT_EQ(vrml_values.size(), 16u);
  ExpectAxisAngle(x3d_values, frame, motion_.frames[frame].rotations[joint]);
  ExpectAxisAngle(vrml_values, frame, motion_.frames[frame].rotations[joint]);

  // The root translation, exactly, and the routes into the joints.
  const std::vector<double> translations = Numbers(Attribute(x3d, "<PositionInterpolator ", "keyValue"));
  ASSERT_EQ(translations.size(), 12u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(translations[3 * frame + i], motion_.frames[frame].root_translation[i]);
  EXPECT_NE(x3d.find("toNode='hanimcap_" + j.name2 + "' toField='set_rotation'"), std::string::npos);
  EXPECT_NE(x3d.find("toNode='hanimcap_humanoid_root' toField='set_translation'"), std::string::npos);
  EXPECT_NE(vrml.find("TO hanimcap_" + j.name + ".set_rotation\n"), std::string::npos);
  EXPECT_NE(vrml.find("TO hanimcap_HumanoidRoot.set_translation\n"), std::string::npos);
  EXPECT_EQ(Count(x3d, "<OrientationInterpolator "), skeleton().num_joints());
  EXPECT_NE(x3d.find("<TimeSensor DEF='hanimcap_Clock' cycleInterval='0.1' loop='true'/>"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(AllLoas, SceneLoaTest, testing::Values(0, 1, 2, 3));

TEST(SceneWriterTest, HAnimMotionHasDegreesInChannelOrder) {
  const Body body(Skeleton::Build(1));
  const Skeleton& skeleton = body.skeleton();
  const Motion motion = RandomMotion(skeleton, 3);
  SceneOptions options;
  options.hanim_motion = true;
  const std::string x3d = ToX3d(body, &motion, options);

  EXPECT_NE(x3d.find("<component name='HAnim' level='2'/>"), std::string::npos);
  const std::string channels = Attribute(x3d, "<HAnimMotion ", "channels");
  EXPECT_EQ(channels.rfind(
                "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation 3 Zrotation Xrotation Yrotation", 0),
            0u);
  EXPECT_EQ(Count(channels, "Zrotation Xrotation Yrotation"), skeleton.num_joints());
  const std::string joints = Attribute(x3d, "<HAnimMotion ", "joints");
  EXPECT_EQ(joints.rfind("humanoid_root sacroiliac l_hip", 0), 0u) << joints;
  EXPECT_NEAR(Numbers(Attribute(x3d, "<HAnimMotion ", "frameDuration"))[0], motion.DurationSeconds() / 2, 1e-15);

  const std::vector<double> values = Numbers(Attribute(x3d, "<HAnimMotion ", "values"));
  const int per_frame = 3 + 3 * skeleton.num_joints();
  ASSERT_EQ(values.size(), static_cast<size_t>(3 * per_frame));
  const EulerOrder zxy = *ParseEulerOrder("ZXY");
  for (int f = 0; f < 3; ++f) {
    const Pose& pose = motion.frames[f];
    for (int i = 0; i < 3; ++i) EXPECT_EQ(values[f * per_frame + i], pose.root_translation[i]);
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const double* deg = &values[f * per_frame + 3 + 3 * j];
      const Eigen::Vector3d angles = Eigen::Vector3d(deg[0], deg[1], deg[2]) * (std::numbers::pi / 180);
      EXPECT_LT(AngleBetween(FromEuler(angles, zxy), pose.rotations[j]), 1e-9) << "frame " << f << " joint " << j;
    }
  }
}

TEST(SceneWriterTest, StillJointsGetNoInterpolator) {
  const Body body(Skeleton::Build(1));
  const Skeleton& skeleton = body.skeleton();
  const int elbow = skeleton.JointIndex("l_elbow");
  Motion motion;
  motion.loa = 1;
  for (int f = 0; f < 3; ++f) {
    Pose p = Pose::Identity(skeleton.num_joints());
    p.rotations[elbow] = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * f, Eigen::Vector3d::UnitX()));
    AddFrame(&motion, f * 100'000'000, p);
  }
  const std::string x3d = ToX3d(body, &motion);
  EXPECT_EQ(Count(x3d, "<OrientationInterpolator "), 1);
  EXPECT_NE(x3d.find("<OrientationInterpolator DEF='hanimcap_l_elbow_RotationInterpolator' key='0 0.5 1' "
                     "keyValue='0 0 1 0, 1 0 0 0.5, 1 0 0 1'/>"),
            std::string::npos);
  EXPECT_EQ(Count(x3d, "<PositionInterpolator "), 0);
  EXPECT_EQ(Count(x3d, "' rotation='"), Count(x3d, "<Cylinder "));  // frame 0 is the rest pose: only bones turn
  const std::string vrml = ToVrml(body, &motion);
  EXPECT_EQ(Count(vrml, " OrientationInterpolator {"), 1);
  EXPECT_EQ(Count(vrml, " PositionInterpolator {"), 0);
}

TEST(SceneWriterTest, ShortMotionsGiveTheirFirstFrameAsAStillPose) {
  const Body body(Skeleton::Build(1));
  const Motion one = RandomMotion(body.skeleton(), 1);
  const std::string x3d = ToX3d(body, &one);
  EXPECT_EQ(Count(x3d, "<TimeSensor"), 0);
  EXPECT_EQ(Count(x3d, "<ROUTE"), 0);
  const std::vector<double> rotation = Numbers(Attribute(x3d, "<HAnimJoint DEF='hanimcap_l_hip'", "rotation"));
  ExpectAxisAngle(rotation, 0, one.frames[0].rotations[body.skeleton().JointIndex("l_hip")]);
  const std::vector<double> translation =
      Numbers(Attribute(x3d, "<HAnimJoint DEF='hanimcap_humanoid_root'", "translation"));
  ASSERT_EQ(translation.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(translation[i], one.frames[0].root_translation[i]);
  EXPECT_EQ(Count(ToVrml(body, &one), "TimeSensor"), 0);

  const Motion none = RandomMotion(body.skeleton(), 0);
  EXPECT_EQ(ToX3d(body, &none), ToX3d(body, nullptr));
  EXPECT_EQ(ToVrml(body, &none), ToVrml(body, nullptr));
}

TEST(SceneWriterTest, MotionOfAnotherLoaIsRejected) {
  const Body body(Skeleton::Build(2));
  const Motion motion = RandomMotion(Skeleton::Build(1), 3);
  std::ostringstream out;
  EXPECT_THROW(WriteX3d(out, body, &motion), std::invalid_argument);
  EXPECT_THROW(WriteVrml(out, body, &motion), std::invalid_argument);
}

TEST(SceneWriterTest, OptionsNameTheHumanoidAndDropGeometry) {
  const Body body(Skeleton::Build(1));
  SceneOptions options;
  options.humanoid_name = "Jo 2";
  options.info = {"authorName=A \"B\" <C>", "height=1.8"};
  options.segment_geometry = false;
  options.site_markers = false;
  const std::string x3d = ToX3d(body, nullptr, options);
  EXPECT_NE(x3d.find("<HAnimHumanoid DEF='Jo_2' name='Jo_2' "), std::string::npos);
  EXPECT_NE(x3d.find("<HAnimJoint DEF='Jo_2_humanoid_root' "), std::string::npos);
  EXPECT_NE(x3d.find("info='&quot;authorName=A \\&quot;B\\&quot; &lt;C&gt;&quot; &quot;height=1.8&quot;'"),
            std::string::npos);
  EXPECT_EQ(Count(x3d, "<Shape>"), 0);
  const std::string vrml = ToVrml(body, nullptr, options);
  EXPECT_NE(vrml.find("info [ \"authorName=A \\\"B\\\" <C>\" \"height=1.8\" ]"), std::string::npos);
  EXPECT_EQ(Count(vrml, "Shape {"), 0);

  const std::string defaults = ToX3d(body, nullptr);
  EXPECT_NE(defaults.find("info='&quot;height=" + scene::Rounded(body.Height()) + "&quot;'"), std::string::npos);
}

TEST(SceneGeometryTest, NumbersAreExactOrTenDigits) {
  EXPECT_EQ(scene::Exact(0.824), "0.824");
  EXPECT_EQ(scene::Exact(-0.0), "0");
  EXPECT_EQ(scene::Exact(1.0 / 3), "0.3333333333333333");
  EXPECT_EQ(scene::Exact(Eigen::Vector3d(0, 0.824, 0.0277)), "0 0.824 0.0277");
  EXPECT_EQ(scene::Rounded(1.0 / 3), "0.3333333333");
  EXPECT_EQ(scene::Rounded(std::numbers::pi), "3.141592654");
  EXPECT_EQ(scene::AxisAngle(Eigen::Quaterniond::Identity()), "0 0 1 0");
  EXPECT_EQ(scene::AxisAngle(Eigen::Quaterniond(Eigen::AngleAxisd(0.25, -Eigen::Vector3d::UnitY()))), "0 -1 0 0.25");
  EXPECT_THROW(scene::Exact(std::nan("")), std::invalid_argument);
  EXPECT_THROW(scene::Rounded(HUGE_VAL), std::invalid_argument);
}

TEST(SceneGeometryTest, NamesAreSafeIdentifiers) {
  EXPECT_EQ(scene::SafeName("hanimcap"), "hanimcap");
  EXPECT_EQ(scene::SafeName("my body.v2"), "my_body_v2");
  EXPECT_EQ(scene::SafeName("3d"), "_3d");
  EXPECT_EQ(scene::SafeName(""), "humanoid");
  SceneOptions options;
  EXPECT_EQ(scene::DefName(options, "l_hip"), "hanimcap_l_hip");
  EXPECT_EQ(scene::MfString({"a", "b \"c\" \\"}), "\"a\" \"b \\\"c\\\" \\\\\"");
}

TEST(SceneGeometryTest, BonesRunFromTheJointToEachChild) {
  const Body body(Skeleton::Build(1));
  const Skeleton& skeleton = body.skeleton();
  const int hip = skeleton.JointIndex("l_hip");
  const Eigen::Vector3d from = body.center(hip);
  const Eigen::Vector3d to = body.center(skeleton.JointIndex("l_knee"));
  const std::vector<scene::Primitive> shapes = scene::SegmentShapes(body, hip);
  ASSERT_EQ(shapes.size(), 2u);
  const scene::Primitive& bone = shapes[0];
  EXPECT_EQ(bone.kind, scene::Primitive::kCylinder);
  EXPECT_EQ(bone.finish, scene::Finish::kBoneLeft);
  EXPECT_NEAR(bone.height, (to - from).norm(), 1e-15);
  EXPECT_LT((bone.translation - 0.5 * (from + to)).norm(), 1e-15);
  // The cylinder's ends land on the two centres.
  EXPECT_LT((bone.translation + bone.rotation * Eigen::Vector3d(0, bone.height / 2, 0) - to).norm(), 1e-12);
  EXPECT_LT((bone.translation - bone.rotation * Eigen::Vector3d(0, bone.height / 2, 0) - from).norm(), 1e-12);
  EXPECT_GT(bone.radius, 0);
  EXPECT_EQ(shapes[1].kind, scene::Primitive::kSphere);
  EXPECT_EQ(shapes[1].translation, from);

  // At LOA 1, vl5 carries the skull and both shoulders: three bones and its joint.
  EXPECT_EQ(scene::SegmentShapes(body, skeleton.JointIndex("vl5")).size(), 3u + 1u);
}

TEST(SceneGeometryTest, ChildlessSegmentsReachForTheirFarthestSite) {
  const Body body(Skeleton::Build(1));
  const Skeleton& skeleton = body.skeleton();
  const int foot = skeleton.JointIndex("r_midtarsal");
  ASSERT_TRUE(skeleton.Children(foot).empty());
  double farthest = 0;
  for (int s : skeleton.SitesOf(foot)) farthest = std::max(farthest, (body.site(s) - body.center(foot)).norm());
  ASSERT_GT(farthest, 0);
  const std::vector<scene::Primitive> shapes = scene::SegmentShapes(body, foot);
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_EQ(shapes[0].finish, scene::Finish::kBoneRight);
  EXPECT_NEAR(shapes[0].height, farthest, 1e-15);

  // LOA 0: the root is the only joint and still gets a bone.
  const Body loa0(Skeleton::Build(0));
  EXPECT_EQ(scene::SegmentShapes(loa0, 0).size(), 2u);
}

TEST(SceneGeometryTest, AnimationKeysAreNormalisedFrameTimes) {
  const Skeleton skeleton = Skeleton::Build(0);
  Motion motion;
  motion.loa = 0;
  for (int64_t t : {1'000'000'000LL, 1'250'000'000LL, 2'000'000'000LL}) AddFrame(&motion, t, Pose::Identity(1));
  scene::Animation a = scene::MakeAnimation(motion);
  EXPECT_EQ(a.cycle_interval, 1.0);
  EXPECT_EQ(a.keys, (std::vector<double>{0, 0.25, 1}));
  EXPECT_TRUE(a.joints.empty());
  EXPECT_FALSE(a.root_translates);
  EXPECT_EQ(scene::Keys(a), "0 0.25 1");
  EXPECT_EQ(scene::RotationKeyValues(motion, 0), "0 0 1 0, 0 0 1 0, 0 0 1 0");
  motion.frames[1].root_translation = Eigen::Vector3d(0.5, 0, -0.25);
  a = scene::MakeAnimation(motion);
  EXPECT_TRUE(a.root_translates);
  EXPECT_EQ(scene::TranslationKeyValues(motion), "0 0 0, 0.5 0 -0.25, 0 0 0");
}

TEST(SceneGeometryTest, FrontViewSeesTheWholeBodyFromPlusZ) {
  const Body body(Skeleton::Build(1));
  const scene::View view = scene::FrontView(body);
  EXPECT_GT(view.position.z(), 1.5);
  EXPECT_NEAR(view.position.x(), view.center.x(), 1e-12);
  EXPECT_NEAR(view.center.y(), 0.5 * body.Height(), 0.1);
  // The skull tip and the feet are inside the vertical field of view.
  const double half = std::tan(view.field_of_view / 2) * (view.position.z() - view.center.z());
  EXPECT_GT(half, body.Height() / 2);
}

}  // namespace
}  // namespace hanimcap::hanim
