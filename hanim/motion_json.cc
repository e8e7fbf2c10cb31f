// The hanimcap motion JSON (format description in motion_json.h). Reading records, while nlohmann
// parses, the line of every top-level key and of every frame, so that content errors found after
// the parse can still name a line.
#include "hanim/motion_json.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "hanim/format_error.h"

namespace hanimcap::hanim {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "hanimcap-motion";
constexpr int kVersion = 1;

// ---------------------------------------------------------------------------------------------
// Writing

std::string FrameLine(const Pose& pose, int64_t t_ns) {
  nlohmann::ordered_json frame;
  frame["t_ns"] = t_ns;
  const Eigen::Vector3d& t = pose.root_translation;
  frame["root_translation"] = {t.x(), t.y(), t.z()};
  json rotations = json::array();
  for (const Eigen::Quaterniond& q : pose.rotations) rotations.push_back({q.w(), q.x(), q.y(), q.z()});
  frame["rotations"] = std::move(rotations);
  return frame.dump();
}

// ---------------------------------------------------------------------------------------------
// Reading

// A char iterator that counts the newlines it steps over, so that the parser callback knows which
// line nlohmann's lexer has reached (it reads one character at a time, no further than the token).
struct LineCountingIterator {
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  const char* p = nullptr;
  int* newlines = nullptr;

  reference operator*() const { return *p; }
  LineCountingIterator& operator++() {
    if (*p == '\n') ++*newlines;
    ++p;
    return *this;
  }
  LineCountingIterator operator++(int) {
    LineCountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const LineCountingIterator& o) const { return p == o.p; }
};

// Where things are in the text, for error messages.
struct Lines {
  int document = 1;                 // the start of the top-level value
  std::map<std::string, int> keys;  // top-level key -> line
  std::vector<int> frames;          // start line of each element of "frames"

  int Key(const std::string& k) const {
    const auto it = keys.find(k);
    return it == keys.end() ? document : it->second;
  }
  int Frame(size_t i) const { return i < frames.size() ? frames[i] : Key("frames"); }
};

// nlohmann's message without its own "[json.exception...] parse error at line L, column C: " prefix.
std::string ParseErrorMessage(const std::string& what) {
  const size_t column = what.find("column ");
  const size_t colon = column == std::string::npos ? std::string::npos : what.find(": ", column);
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

json ParseWithLines(const std::string& text, const std::string& source, Lines* lines) {
  int newlines = 0;
  const LineCountingIterator first{text.data(), &newlines};
  const LineCountingIterator last{text.data() + text.size(), &newlines};
  std::string top_key;
  const json::parser_callback_t callback = [&](int depth, json::parse_event_t event, json& parsed) {
    const int line = newlines + 1;
    const bool starts_value = event == json::parse_event_t::object_start || event == json::parse_event_t::array_start ||
                              event == json::parse_event_t::value;
    if (depth == 0 && starts_value) lines->document = line;
    if (depth == 1 && event == json::parse_event_t::key) {
      top_key = parsed.get<std::string>();
      if (!lines->keys.emplace(top_key, line).second) {
        throw FormatError(
            source, line,
            "duplicate key \"" + top_key + "\" (first at line " + std::to_string(lines->keys[top_key]) + ")");
      }
    }
    if (depth == 2 && starts_value && top_key == "frames") lines->frames.push_back(line);
    return true;
  };
  try {
    return json::parse(first, last, callback);
  } catch (const json::parse_error& e) {
    // e.byte counts the characters read, the offending one included.
    const size_t at = std::min(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const std::string_view before(text.data(), at);
    const int line = 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
    const size_t line_start = before.rfind('\n') == std::string_view::npos ? 0 : before.rfind('\n') + 1;
    throw FormatError(
        source, line,
        "JSON syntax error at column " + std::to_string(at - line_start + 1) + ": " + ParseErrorMessage(e.what()));
  } catch (const json::exception& e) {
    // For example a number too large for a double: the lexer has just read it.
    throw FormatError(source, newlines + 1, ParseErrorMessage(e.what()));
  }
}

class Reader {
 public:
  Reader(const std::string& source, const Lines& lines) : source_(source), lines_(lines) {}

  [[noreturn]] void Fail(int line, const std::string& message) const { throw FormatError(source_, line, message); }

  const json& Field(const json& object, const std::string& key, int line) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(line, "missing \"" + key + "\"");
    return *it;
  }

  // Keys the format does not define are typos or a newer version: refuse rather than ignore them.
  static std::optional<std::string> UnknownKey(const json& object, std::initializer_list<std::string_view> known) {
    for (const auto& item : object.items()) {
      if (std::find(known.begin(), known.end(), item.key()) == known.end()) return item.key();
    }
    return std::nullopt;
  }

  int64_t Integer(const json& v, int line, const std::string& what) const {
    if (v.is_number_unsigned()) {
      if (v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
        Fail(line, what + " is too large");
      return static_cast<int64_t>(v.get<uint64_t>());
    }
    if (!v.is_number_integer()) Fail(line, what + " must be an integer");
    return v.get<int64_t>();
  }

  double Number(const json& v, int line, const std::string& what) const {
    if (!v.is_number()) Fail(line, what + " must be a number");
    return v.get<double>();
  }

  std::string String(const json& v, int line, const std::string& what) const {
    if (!v.is_string()) Fail(line, what + " must be a string");
    return v.get<std::string>();
  }

  const json& Array(const json& v, size_t size, int line, const std::string& what) const {
    if (!v.is_array()) Fail(line, what + " must be an array");
    if (v.size() != size)
      Fail(line, what + " has " + std::to_string(v.size()) + " elements, expected " + std::to_string(size));
    return v;
  }

  const Lines& lines() const { return lines_; }

 private:
  const std::string& source_;
  const Lines& lines_;
};

void CheckJointList(const Reader& r, const json& joints, const Skeleton& sk) {
  const int line = r.lines().Key("joints");
  if (!joints.is_array()) r.Fail(line, "\"joints\" must be an array");
  if (joints.size() != static_cast<size_t>(sk.num_joints())) {
    r.Fail(line, "\"joints\" lists " + std::to_string(joints.size()) + " joints, LOA " + std::to_string(sk.loa()) +
                     " has " + std::to_string(sk.num_joints()));
  }
  for (int j = 0; j < sk.num_joints(); ++j) {
    const std::string name = r.String(joints[j], line, "joints[" + std::to_string(j) + "]");
    if (name != sk.joints()[j].name) {
      r.Fail(line, "joints[" + std::to_string(j) + "] is \"" + name + "\", LOA " + std::to_string(sk.loa()) +
                       " has \"" + sk.joints()[j].name + "\" there");
    }
  }
}

Eigen::Quaterniond ReadQuaternion(const Reader& r, const json& v, int line, const std::string& what) {
  r.Array(v, 4, line, what);
  Eigen::Quaterniond q(r.Number(v[0], line, what), r.Number(v[1], line, what), r.Number(v[2], line, what),
                       r.Number(v[3], line, what));
  const double n2 = q.squaredNorm();
  if (!(std::abs(std::sqrt(n2) - 1.0) <= 1e-6))
    r.Fail(line, what + " is not a unit quaternion (norm " + std::to_string(std::sqrt(n2)) + ")");
  // Quaternions already unit to rounding keep their bits, so that a write/read round trip is exact.
  if (std::abs(n2 - 1.0) > 8 * std::numeric_limits<double>::epsilon()) q.normalize();
  return q;
}

Pose ReadFrame(const Reader& r, const json& frame, int line, size_t index, const Skeleton& sk, int64_t* t_ns) {
  const std::string where = "frame " + std::to_string(index);
  if (!frame.is_object()) r.Fail(line, where + " must be an object");
  if (const auto k = Reader::UnknownKey(frame, {"t_ns", "root_translation", "rotations"})) {
    r.Fail(line, "unknown key \"" + *k + "\" in " + where);
  }
  *t_ns = r.Integer(r.Field(frame, "t_ns", line), line, where + " t_ns");
  Pose pose;
  const json& t = r.Array(r.Field(frame, "root_translation", line), 3, line, where + " root_translation");
  for (int i = 0; i < 3; ++i) pose.root_translation[i] = r.Number(t[i], line, where + " root_translation");
  const json& rotations = r.Array(r.Field(frame, "rotations", line), sk.num_joints(), line, where + " rotations");
  for (int j = 0; j < sk.num_joints(); ++j) {
    pose.rotations.push_back(ReadQuaternion(r, rotations[j], line, where + " rotation of " + sk.joints()[j].name));
  }
  return pose;
}

}  // namespace

void WriteMotionJson(std::ostream& out, const Motion& motion) {
  const Skeleton sk = Skeleton::Build(motion.loa, motion.table);
  CheckMotion(motion, sk);
  json names = json::array();
  for (const Joint& j : sk.joints()) names.push_back(j.name);
  out << "{\"format\":\"" << kFormat << "\",\"version\":" << kVersion << ",\"loa\":" << motion.loa << ",\"table\":\""
      << TableName(motion.table) << "\",\"fps\":" << json(motion.fps).dump() << ",\n"
      << "\"joints\":" << names.dump() << ",\n"
      << "\"frames\":[\n";
  for (int f = 0; f < motion.num_frames(); ++f) {
    out << FrameLine(motion.frames[f], motion.t_ns[f]) << (f + 1 < motion.num_frames() ? ",\n" : "\n");
  }
  out << "]}\n";
}

Motion ReadMotionJson(std::istream& in, const std::string& source_name) {
  const std::string text(std::istreambuf_iterator<char>(in), {});
  Lines lines;
  const json doc = ParseWithLines(text, source_name, &lines);
  const Reader r(source_name, lines);
  if (!doc.is_object()) r.Fail(lines.document, "a motion file must hold one JSON object");
  if (const auto k = Reader::UnknownKey(doc, {"format", "version", "loa", "table", "fps", "joints", "frames"})) {
    r.Fail(lines.Key(*k), "unknown key \"" + *k + "\"");
  }

  const int top = lines.document;
  const std::string format = r.String(r.Field(doc, "format", top), lines.Key("format"), "\"format\"");
  if (format != kFormat) r.Fail(lines.Key("format"), "\"format\" is \"" + format + "\", not \"" + kFormat + "\"");
  const int64_t version = r.Integer(r.Field(doc, "version", top), lines.Key("version"), "\"version\"");
  if (version != kVersion) r.Fail(lines.Key("version"), "unsupported version " + std::to_string(version));

  Motion motion;
  const int64_t loa = r.Integer(r.Field(doc, "loa", top), lines.Key("loa"), "\"loa\"");
  if (loa < 0 || loa > 3) r.Fail(lines.Key("loa"), "\"loa\" must be 0, 1, 2 or 3, not " + std::to_string(loa));
  motion.loa = static_cast<int>(loa);
  const std::string table = r.String(r.Field(doc, "table", top), lines.Key("table"), "\"table\"");
  if (!ParseTable(table, &motion.table))
    r.Fail(lines.Key("table"), "\"table\" must be \"corrected\" or \"annex\", not \"" + table + "\"");
  motion.fps = r.Number(r.Field(doc, "fps", top), lines.Key("fps"), "\"fps\"");
  if (!(motion.fps > 0)) r.Fail(lines.Key("fps"), "\"fps\" must be positive");

  const Skeleton sk = Skeleton::Build(motion.loa, motion.table);
  CheckJointList(r, r.Field(doc, "joints", top), sk);

  const json& frames = r.Field(doc, "frames", top);
  if (!frames.is_array()) r.Fail(lines.Key("frames"), "\"frames\" must be an array");
  for (size_t f = 0; f < frames.size(); ++f) {
    const int line = lines.Frame(f);
    int64_t t_ns = 0;
    Pose pose = ReadFrame(r, frames[f], line, f, sk, &t_ns);
    if (f > 0 && t_ns <= motion.t_ns.back())
      r.Fail(line, "frame " + std::to_string(f) + " t_ns is not after the previous frame's");
    AddFrame(&motion, t_ns, std::move(pose));
  }
  return motion;
}

}  // namespace hanimcap::hanim
