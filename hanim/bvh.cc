// BVH in metres with H-Anim joint names. The writer emits one rotation order for every joint; the
// reader takes whatever a file lists, per joint, and maps it onto the lowest H-Anim LOA that holds
// every joint the file names.
#include "hanim/bvh.h"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iterator>
#include <numbers>
#include <optional>
#include <string_view>
#include <system_error>

#include "hanim/format_error.h"

namespace hanimcap::hanim {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Writing

// The shortest text that reads back as the same double, so that a round trip is exact.
std::string Num(double v) {
  if (v == 0) v = 0;  // no "-0"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }

std::string RotationChannels(EulerOrder order) {
  std::string s;
  for (int a : order.axes) {
    s += ' ';
    s += static_cast<char>('X' + a);
    s += "rotation";
  }
  return s;
}

// A leaf joint needs an End Site so that viewers draw its bone: point it at the segment's farthest
// site, or, for a segment without sites, a little further along the bone that leads to it.
Eigen::Vector3d EndSiteOffset(const Body& body, int j) {
  const Skeleton& sk = body.skeleton();
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  for (int s : sk.SitesOf(j)) {
    const Eigen::Vector3d d = body.site(s) - body.center(j);
    if (d.norm() > best.norm()) best = d;
  }
  if (best.norm() > 0) return best;
  const int p = sk.joints()[j].parent;
  const Eigen::Vector3d bone = p < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(body.center(j) - body.center(p));
  return bone.norm() > 1e-9 ? Eigen::Vector3d(0.05 * bone.normalized()) : Eigen::Vector3d(0, -0.05, 0);
}

void WriteJoint(std::ostream& out, const Body& body, int j, int depth, const BvhOptions& options,
                std::vector<int>* file_order) {
  const Skeleton& sk = body.skeleton();
  const Joint& joint = sk.joints()[j];
  const std::string pad(2 * depth, ' ');
  file_order->push_back(j);
  out << pad << (joint.parent < 0 ? "ROOT " : "JOINT ") << joint.Name(options.naming) << "\n" << pad << "{\n";
  const Eigen::Vector3d offset =
      joint.parent < 0 ? body.center(j) : Eigen::Vector3d(body.center(j) - body.center(joint.parent));
  out << pad << "  OFFSET " << Vec(offset) << "\n";
  if (joint.parent < 0) {
    out << pad << "  CHANNELS 6 Xposition Yposition Zposition" << RotationChannels(options.order) << "\n";
  } else {
    out << pad << "  CHANNELS 3" << RotationChannels(options.order) << "\n";
  }
  for (int c : sk.Children(j)) WriteJoint(out, body, c, depth + 1, options, file_order);
  if (sk.Children(j).empty()) {
    out << pad << "  End Site\n"
        << pad << "  {\n"
        << pad << "    OFFSET " << Vec(EndSiteOffset(body, j)) << "\n"
        << pad << "  }\n";
  }
  out << pad << "}\n";
}

// ---------------------------------------------------------------------------------------------
// Reading

struct Token {
  std::string_view text;
  int line = 0;
};

std::vector<Token> Tokenize(const std::string& text) {
  std::vector<Token> tokens;
  int line = 1;
  size_t i = 0;
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; };
  while (i < text.size()) {
    if (space(text[i])) {
      if (text[i] == '\n') ++line;
      ++i;
      continue;
    }
    const size_t start = i;
    while (i < text.size() && !space(text[i])) ++i;
    tokens.push_back({std::string_view(text).substr(start, i - start), line});
  }
  return tokens;
}

std::optional<double> ParseDouble(std::string_view s) {
  double v = 0;
  const char* end = s.data() + s.size();
  // from_chars takes no leading '+', which some exporters write.
  const char* begin = (!s.empty() && s[0] == '+') ? s.data() + 1 : s.data();
  if (begin != s.data() && begin != end && *begin == '-') return std::nullopt;
  const auto r = std::from_chars(begin, end, v);
  if (r.ec != std::errc() || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> ParseCount(std::string_view s) {
  int v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 0) return std::nullopt;
  return v;
}

std::string Quoted(std::string_view s) {
  std::string q = "'";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "'" + std::string
  q += s;
  q += '\'';
  return q;
}

class TokenStream {
 public:
  TokenStream(std::vector<Token> tokens, const std::string& source) : tokens_(std::move(tokens)), source_(source) {}

  bool AtEnd() const { return next_ >= tokens_.size(); }
  const Token& Peek() const { return tokens_[next_]; }
  size_t position() const { return next_; }
  const std::vector<Token>& tokens() const { return tokens_; }
  // The line to blame when the file stops early: where its last token is.
  int LastLine() const { return tokens_.empty() ? 0 : tokens_.back().line; }

  Token Next(const std::string& expected) {
    if (AtEnd()) Fail(LastLine(), "unexpected end of file, expected " + expected);
    return tokens_[next_++];
  }
  Token Expect(std::string_view keyword, const std::string& context) {
    const Token t = Next(Quoted(keyword) + context);
    if (t.text != keyword) Fail(t.line, "expected " + Quoted(keyword) + context + ", found " + Quoted(t.text));
    return t;
  }
  double Number(const std::string& what) {
    const Token t = Next(what);
    const auto v = ParseDouble(t.text);
    if (!v) Fail(t.line, "non-numeric " + what + " " + Quoted(t.text));
    return *v;
  }

  [[noreturn]] void Fail(int line, const std::string& message) const { throw FormatError(source_, line, message); }

 private:
  std::vector<Token> tokens_;
  size_t next_ = 0;
  std::string source_;
};

struct Channel {
  bool position = false;
  int axis = 0;
};

struct FileJoint {
  std::string name;
  int line = 0;         // of its ROOT / JOINT keyword
  int parent = -1;      // file index
  int loa3_index = -1;  // index in the LOA 3 skeleton
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;
  EulerOrder order;
};

std::optional<Channel> ParseChannel(std::string_view s) {
  if (s.size() != 9) return std::nullopt;
  const char axis = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  if (axis < 'X' || axis > 'Z') return std::nullopt;
  std::string rest(s.substr(1));
  for (char& c : rest) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (rest != "position" && rest != "rotation") return std::nullopt;
  return Channel{rest == "position", axis - 'X'};
}

// CHANNELS n name...: exactly three rotation channels forming an Euler order, plus none or all
// three position channels, in any order.
void ParseChannels(TokenStream& ts, FileJoint* joint) {
  const Token keyword = ts.Expect("CHANNELS", " in joint " + joint->name);
  const Token count_token = ts.Next("a channel count");
  const auto count = ParseCount(count_token.text);
  if (!count || (*count != 3 && *count != 6)) {
    ts.Fail(count_token.line, "channel count must be 3 or 6, found " + Quoted(count_token.text));
  }
  std::string rotation_axes;
  std::array<int, 3> position_seen{0, 0, 0};
  for (int i = 0; i < *count; ++i) {
    const Token t = ts.Next("a channel name");
    const auto c = ParseChannel(t.text);
    if (!c) ts.Fail(t.line, "bad channel name " + Quoted(t.text) + " (expected Xposition .. Zrotation)");
    joint->channels.push_back(*c);
    if (c->position) {
      if (position_seen[c->axis]++) ts.Fail(t.line, "position channel " + Quoted(t.text) + " listed twice");
    } else {
      rotation_axes += static_cast<char>('X' + c->axis);
    }
  }
  if (rotation_axes.size() != 3) {
    ts.Fail(keyword.line,
            "joint " + joint->name + " needs 3 rotation channels, has " + std::to_string(rotation_axes.size()));
  }
  const auto order = ParseEulerOrder(rotation_axes);
  if (!order)
    ts.Fail(keyword.line,
            "rotation channels " + rotation_axes + " of joint " + joint->name + " are not an Euler order");
  joint->order = *order;
}

void ParseEndSite(TokenStream& ts) {
  ts.Expect("{", " after End Site");
  ts.Expect("OFFSET", " in End Site");
  for (int i = 0; i < 3; ++i) ts.Number("End Site offset");
  ts.Expect("}", " closing End Site");
}

// Parses "name { OFFSET .. CHANNELS .. children }" after a ROOT or JOINT keyword, recursing into
// the children. The depth is bounded: every level names a new, distinct H-Anim joint.
void ParseJoint(TokenStream& ts, const Skeleton& loa3, const Token& keyword, int parent,
                std::vector<FileJoint>* joints) {
  const Token name = ts.Next("a joint name");
  FileJoint joint;
  joint.name = std::string(name.text);
  joint.line = keyword.line;
  joint.parent = parent;
  joint.loa3_index = loa3.JointIndex(name.text);
  if (joint.loa3_index < 0) ts.Fail(name.line, "unknown joint name " + Quoted(name.text));
  for (const FileJoint& other : *joints) {
    if (other.loa3_index == joint.loa3_index) {
      ts.Fail(name.line,
              "duplicate joint " + Quoted(name.text) + " (already at line " + std::to_string(other.line) + ")");
    }
  }
  if ((parent < 0) != (joint.loa3_index == 0)) {
    ts.Fail(name.line,
            parent < 0 ? "the ROOT must be HumanoidRoot, not " + Quoted(name.text) : "HumanoidRoot must be the ROOT");
  }
  const Token open = ts.Expect("{", " after joint " + joint.name);
  ts.Expect("OFFSET", " in joint " + joint.name);
  for (int i = 0; i < 3; ++i) joint.offset[i] = ts.Number("offset");
  ParseChannels(ts, &joint);
  const int self = static_cast<int>(joints->size());
  joints->push_back(std::move(joint));
  const std::string name_str(name.text);
  for (;;) {
    if (ts.AtEnd()) {
      ts.Fail(ts.LastLine(),
              "missing '}' closing joint " + name_str + " (opened at line " + std::to_string(open.line) + ")");
    }
    const Token t = ts.Next("");
    if (t.text == "}") return;
    if (t.text == "MOTION") {
      ts.Fail(t.line, "missing '}' closing joint " + name_str + " (opened at line " + std::to_string(open.line) + ")");
    }
    if (t.text == "JOINT") {
      ParseJoint(ts, loa3, t, self, joints);
    } else if (t.text == "End") {
      ts.Expect("Site", " after End");
      ParseEndSite(ts);
    } else {
      ts.Fail(t.line,
              "unknown keyword " + Quoted(t.text) + " in joint " + name_str + " (expected JOINT, End Site or '}')");
    }
  }
}

// The lowest LOA whose skeleton has every joint of the file.
int LowestLoa(const std::vector<FileJoint>& joints, const std::vector<Skeleton>& skeletons) {
  for (int loa = 0; loa <= 3; ++loa) {
    const Skeleton& sk = skeletons[loa];
    bool all = true;
    for (const FileJoint& j : joints) all = all && sk.JointIndex(j.name) >= 0;
    if (all) return loa;
  }
  return 3;
}

bool IsAncestor(const Skeleton& sk, int ancestor, int j) {
  for (int p = sk.joints()[j].parent; p >= 0; p = sk.joints()[p].parent) {
    if (p == ancestor) return true;
  }
  return false;
}

// Tokens of the motion section grouped by line: one group per frame.
std::vector<std::vector<Token>> FrameLines(const TokenStream& ts) {
  std::vector<std::vector<Token>> lines;
  for (size_t i = ts.position(); i < ts.tokens().size(); ++i) {
    const Token& t = ts.tokens()[i];
    if (lines.empty() || lines.back().front().line != t.line) lines.emplace_back();
    lines.back().push_back(t);
  }
  return lines;
}

// The HIERARCHY section: the file's joints in file order.
std::vector<FileJoint> ParseHierarchy(TokenStream& ts, const Skeleton& loa3) {
  ts.Expect("HIERARCHY", " at the start of a BVH file");
  const Token root = ts.Next("ROOT");
  if (root.text != "ROOT") ts.Fail(root.line, "unknown keyword " + Quoted(root.text) + " (expected ROOT)");
  std::vector<FileJoint> joints;
  ParseJoint(ts, loa3, root, -1, &joints);
  return joints;
}

// Per file joint, its index in `sk`; fails where a joint hangs off one that is not its H-Anim ancestor.
std::vector<int> SkeletonIndices(const TokenStream& ts, const std::vector<FileJoint>& joints, const Skeleton& sk) {
  std::vector<int> index;  // file joint -> skeleton joint
  for (const FileJoint& j : joints) index.push_back(sk.JointIndex(j.name));
  for (size_t f = 1; f < joints.size(); ++f) {
    const FileJoint& j = joints[f];
    if (!IsAncestor(sk, index[j.parent], index[f])) {
      ts.Fail(j.line, "joint " + j.name + " hangs off " + joints[j.parent].name + ", which is not its H-Anim ancestor");
    }
  }
  return index;
}

// "MOTION Frames: n Frame Time: t", with the tokens its errors name.
struct MotionHeader {
  Token frames_keyword;
  int num_frames = 0;
  Token time_token;
  double frame_time = 0;
};

// Fails on a missing or malformed header, a frame time that is not positive, or more on its line.
MotionHeader ParseMotionHeader(TokenStream& ts) {
  if (ts.AtEnd()) ts.Fail(ts.LastLine(), "missing MOTION section");
  const Token motion_keyword = ts.Next("MOTION");
  if (motion_keyword.text != "MOTION") {
    ts.Fail(motion_keyword.line, "unknown keyword " + Quoted(motion_keyword.text) + " (expected MOTION)");
  }
  MotionHeader h;
  h.frames_keyword = ts.Expect("Frames:", " after MOTION");
  const Token frames_token = ts.Next("a frame count");
  const auto num_frames = ParseCount(frames_token.text);
  if (!num_frames) ts.Fail(frames_token.line, "bad frame count " + Quoted(frames_token.text));
  h.num_frames = *num_frames;
  ts.Expect("Frame", " (Frame Time:)");
  ts.Expect("Time:", " after Frame");
  h.time_token = ts.Next("a frame time");
  const auto frame_time = ParseDouble(h.time_token.text);
  if (!frame_time) ts.Fail(h.time_token.line, "non-numeric frame time " + Quoted(h.time_token.text));
  if (!(*frame_time > 0)) {
    ts.Fail(h.time_token.line, "frame time must be positive, found " + Quoted(h.time_token.text));
  }
  if (!ts.AtEnd() && ts.Peek().line == h.time_token.line) {
    ts.Fail(h.time_token.line, "unexpected " + Quoted(ts.Peek().text) + " after the frame time");
  }
  h.frame_time = *frame_time;
  return h;
}

// Checks that the file has as many frame lines as Frames: says and a frame time that nanosecond
// timestamps can hold; returns the frame rate.
double FrameRate(const TokenStream& ts, const MotionHeader& h, const std::vector<std::vector<Token>>& lines) {
  if (static_cast<int>(lines.size()) > h.num_frames) {
    ts.Fail(lines[h.num_frames].front().line, "more frame lines than Frames: " + std::to_string(h.num_frames));
  }
  if (static_cast<int>(lines.size()) < h.num_frames) {
    ts.Fail(h.frames_keyword.line, "Frames: " + std::to_string(h.num_frames) + " but the file has " +
                                       std::to_string(lines.size()) + " frame lines");
  }
  // FrameTimes counts in int64 nanoseconds.
  if (h.num_frames > 1 && (h.num_frames - 1) * h.frame_time * 1e9 > 9e18) {
    ts.Fail(h.time_token.line, "frame time " + Quoted(h.time_token.text) + " is too long for nanosecond timestamps");
  }
  const double fps = 1.0 / h.frame_time;
  if (!std::isfinite(fps)) ts.Fail(h.time_token.line, "frame time " + Quoted(h.time_token.text) + " is too small");
  return fps;
}

// The file without its frames: the motion's LOA, table, rate and times, the joints' names and offsets.
BvhFile FileWithoutFrames(const TokenStream& ts, const std::vector<FileJoint>& joints, int loa, const MotionHeader& h,
                          double fps) {
  BvhFile file;
  Motion& motion = file.motion;
  motion.loa = loa;
  motion.table = Table::kCorrected;
  motion.fps = fps;
  motion.t_ns = FrameTimes(h.num_frames, fps);
  if (h.num_frames > 1 && motion.t_ns[1] <= motion.t_ns[0]) {
    ts.Fail(h.time_token.line, "frame time " + Quoted(h.time_token.text) + " is shorter than a nanosecond");
  }
  for (const FileJoint& j : joints) {
    file.joint_names.push_back(j.name);
    file.offsets.push_back(j.offset);
  }
  return file;
}

// Frame f's pose from its line's values, one per channel of every joint in file order.
Pose ParseFrame(const TokenStream& ts, const std::vector<Token>& line, int f, const std::vector<FileJoint>& joints,
                const std::vector<int>& index, const Skeleton& sk, size_t num_values) {
  const int line_no = line.front().line;
  std::vector<double> values;
  for (const Token& t : line) {
    const auto v = ParseDouble(t.text);
    if (!v) ts.Fail(line_no, "non-numeric value " + Quoted(t.text) + " in frame " + std::to_string(f));
    values.push_back(*v);
  }
  if (values.size() != num_values) {
    ts.Fail(line_no, "frame " + std::to_string(f) + " has " + std::to_string(values.size()) +
                         " values, the hierarchy has " + std::to_string(num_values) + " channels");
  }
  Pose pose = Pose::Identity(sk.num_joints());
  size_t next = 0;
  for (size_t fj = 0; fj < joints.size(); ++fj) {
    const FileJoint& j = joints[fj];
    Eigen::Vector3d position = j.offset;  // a root without position channels stays at its offset
    Eigen::Vector3d angles;
    int r = 0;
    for (const Channel& c : j.channels) {
      const double v = values[next++];
      if (c.position) {
        position[c.axis] = v;
      } else {
        angles[r++] = v / kDegPerRad;
      }
    }
    // A rotation-only skeleton cannot honour a joint that moves its own offset.
    if (fj > 0 && (position - j.offset).cwiseAbs().maxCoeff() > 1e-6) {
      ts.Fail(line_no, "position channels of joint " + j.name + " differ from its OFFSET; only the root may translate");
    }
    if (fj == 0) pose.root_translation = position - sk.joints()[0].center;
    pose.rotations[index[fj]] = FromEuler(angles, j.order).normalized();
  }
  return pose;
}

}  // namespace

void WriteBvh(std::ostream& out, const Body& body, const Motion& motion, const BvhOptions& options) {
  const Skeleton& sk = body.skeleton();
  CheckMotion(motion, sk);
  std::vector<int> file_order;
  out << "HIERARCHY\n";
  WriteJoint(out, body, 0, 0, options, &file_order);
  out << "MOTION\nFrames: " << motion.num_frames() << "\nFrame Time: " << Num(1.0 / motion.fps) << "\n";
  for (const Pose& pose : motion.frames) {
    std::string line = Vec(body.center(0) + pose.root_translation);
    for (int j : file_order) {
      const Eigen::Vector3d euler = ToEuler(pose.rotations[j], options.order) * kDegPerRad;
      line += ' ';
      line += Vec(euler);
    }
    out << line << "\n";
  }
}

BvhFile ReadBvh(std::istream& in, const std::string& source_name) {
  const std::string text(std::istreambuf_iterator<char>(in), {});
  TokenStream ts(Tokenize(text), source_name);
  if (ts.AtEnd()) ts.Fail(0, "empty file");

  std::vector<Skeleton> skeletons;
  for (int loa = 0; loa <= 3; ++loa) skeletons.push_back(Skeleton::Build(loa, Table::kCorrected));
  const std::vector<FileJoint> joints = ParseHierarchy(ts, skeletons[3]);
  const int loa = LowestLoa(joints, skeletons);
  const Skeleton& sk = skeletons[loa];
  const std::vector<int> index = SkeletonIndices(ts, joints, sk);

  const MotionHeader header = ParseMotionHeader(ts);
  const std::vector<std::vector<Token>> lines = FrameLines(ts);
  const double fps = FrameRate(ts, header, lines);
  size_t num_values = 0;
  for (const FileJoint& j : joints) num_values += j.channels.size();
  BvhFile file = FileWithoutFrames(ts, joints, loa, header, fps);
  for (int f = 0; f < header.num_frames; ++f) {
    file.motion.frames.push_back(ParseFrame(ts, lines[f], f, joints, index, sk, num_values));
  }
  return file;
}

}  // namespace hanimcap::hanim
