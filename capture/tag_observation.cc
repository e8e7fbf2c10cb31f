#include "capture/tag_observation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "util/format_error.h"

namespace hanimcap::capture {
namespace {

using Json = nlohmann::ordered_json;  // keys in the documented order

constexpr Rejection kAllRejections[kNumRejections] = {Rejection::kBorder, Rejection::kWeakDecode, Rejection::kShape,
                                                      Rejection::kDuplicate};

// nlohmann writes a non-finite double as null, which would read back as a type error far from its
// cause: refuse it where it is made.
double Finite(double v, const FrameDetections& frame, const char* what) {
  if (!std::isfinite(v))
    throw std::invalid_argument("tags.jsonl: camera " + std::to_string(frame.camera) + " seq " +
                                std::to_string(frame.seq) + ": " + what + " is not finite");
  return v;
}

// Reading: every check names the file, the line and the field (a path like "tags[2].corners[1]").
class LineReader {
 public:
  LineReader(const std::string& path, int line) : path_(path), line_(line) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& message) const {
    throw util::FormatError(path_, line_, field, message);
  }

  const Json& Get(const Json& object, const std::string& key, const std::string& field) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(field, "missing");
    return *it;
  }
  std::string String(const Json& v, const std::string& field) const {
    if (!v.is_string()) Fail(field, "expected a string, found " + Show(v));
    return v.get<std::string>();
  }
  bool Bool(const Json& v, const std::string& field) const {
    if (!v.is_boolean()) Fail(field, "expected true or false, found " + Show(v));
    return v.get<bool>();
  }
  double Number(const Json& v, const std::string& field) const {
    if (!v.is_number()) Fail(field, "expected a number, found " + Show(v));
    return v.get<double>();  // finite: the parser refuses numbers beyond a double's range
  }
  int64_t Integer(const Json& v, const std::string& field, int64_t min, int64_t max) const {
    if (!v.is_number_integer()) Fail(field, "expected an integer, found " + Show(v));
    const bool in_range = v.is_number_unsigned() ? v.get<uint64_t>() <= uint64_t(max)
                                                 : v.get<int64_t>() >= min && v.get<int64_t>() <= max;
    if (!in_range)
      Fail(field, Show(v) + " is out of range (" + std::to_string(min) + " to " + std::to_string(max) + ")");
    return v.get<int64_t>();
  }
  uint64_t Unsigned(const Json& v, const std::string& field) const {
    if (!v.is_number_unsigned()) Fail(field, "expected an integer >= 0, found " + Show(v));
    return v.get<uint64_t>();
  }
  const Json& Array(const Json& v, const std::string& field, size_t size = 0) const {
    if (!v.is_array()) Fail(field, "expected an array, found " + Show(v));
    if (size > 0 && v.size() != size)
      Fail(field, "expected " + std::to_string(size) + " elements, found " + std::to_string(v.size()));
    return v;
  }
  const Json& Object(const Json& v, const std::string& field) const {
    if (!v.is_object()) Fail(field, "expected an object, found " + Show(v));
    return v;
  }

 private:
  static std::string Show(const Json& v) {
    std::string s = v.dump();
    if (s.size() > 40) s = s.substr(0, 37) + "...";
    return s;
  }

  const std::string& path_;
  int line_;
};

bool ParseRefineFailure(const std::string& name, RefineFailure* failure) {
  for (int k = 0; k < kNumRefineFailures; ++k) {
    if (name == RefineFailureName(RefineFailure(k))) {
      *failure = RefineFailure(k);
      return true;
    }
  }
  return false;
}

// Every reason ParseRefineFailure reads, for an error message.
std::string RefineFailureNames() {
  std::string names;
  for (int k = 1; k < kNumRefineFailures; ++k)
    names += std::string(k > 1 ? ", " : "") + RefineFailureName(RefineFailure(k));
  return names;
}

TagObservation ParseTag(const LineReader& r, const Json& j, const std::string& field, const FrameDetections& frame) {
  r.Object(j, field);
  TagObservation t;
  t.camera = frame.camera;
  t.seq = frame.seq;
  t.t_ns = frame.t_ns;
  t.family = r.String(r.Get(j, "family", field + ".family"), field + ".family");
  t.id = int(r.Integer(r.Get(j, "id", field + ".id"), field + ".id", 0, std::numeric_limits<int>::max()));
  const std::string cf = field + ".corners", vf = field + ".cov";
  const Json& corners = r.Array(r.Get(j, "corners", cf), cf, 4);
  const Json& cov = r.Array(r.Get(j, "cov", vf), vf, 4);
  for (size_t k = 0; k < 4; ++k) {
    const std::string ck = cf + "[" + std::to_string(k) + "]", vk = vf + "[" + std::to_string(k) + "]";
    const Json& p = r.Array(corners[k], ck, 2);
    t.corners[k] = {r.Number(p[0], ck), r.Number(p[1], ck)};
    const Json& c = r.Array(cov[k], vk, 3);
    const double xx = r.Number(c[0], vk), xy = r.Number(c[1], vk), yy = r.Number(c[2], vk);
    t.corner_cov[k] << xx, xy, xy, yy;
  }
  t.margin = r.Number(r.Get(j, "margin", field + ".margin"), field + ".margin");
  t.hamming = int(r.Integer(r.Get(j, "hamming", field + ".hamming"), field + ".hamming", 0, 64));
  t.tracked = r.Bool(r.Get(j, "tracked", field + ".tracked"), field + ".tracked");
  // Absent: refined (files written before tags were kept unrefined have none).
  if (const auto it = j.find("unrefined"); it != j.end()) {
    const std::string uf = field + ".unrefined", name = r.String(*it, uf);
    if (!ParseRefineFailure(name, &t.unrefined) || t.unrefined == RefineFailure::kNone)
      r.Fail(uf, "\"" + name + "\" is not a reason the refinement fails for (" + RefineFailureNames() + ")");
  }
  if (const auto it = j.find("predicted"); it != j.end()) {
    const std::string pf = field + ".predicted", name = r.String(*it, pf);
    if (name == PredictionName(Prediction::kQuad)) {
      t.predicted = Prediction::kQuad;
    } else if (name == PredictionName(Prediction::kAligned)) {
      t.predicted = Prediction::kAligned;
    } else {
      r.Fail(pf, "\"" + name + "\" is not a way a predicted tag is found (quad, aligned)");
    }
  }
  return t;
}

}  // namespace

const char* PredictionName(Prediction prediction) {
  switch (prediction) {
    case Prediction::kNone:
      return "none";
    case Prediction::kQuad:
      return "quad";
    case Prediction::kAligned:
      return "aligned";
  }
  return "?";
}

const char* ObservationSourceName(const TagObservation& tag) {
  switch (tag.predicted) {
    case Prediction::kQuad:
      return "predicted-quad";
    case Prediction::kAligned:
      return "aligned";
    case Prediction::kNone:
      break;
  }
  return tag.tracked ? "tracked" : "decoded";
}

const char* RejectionName(Rejection rejection) {
  switch (rejection) {
    case Rejection::kBorder:
      return "border";
    case Rejection::kWeakDecode:
      return "weak-decode";
    case Rejection::kShape:
      return "shape";
    case Rejection::kDuplicate:
      return "duplicate";
  }
  return "unknown";
}

const char* RefineFailureName(RefineFailure failure) {
  switch (failure) {
    case RefineFailure::kNone:
      return "none";
    case RefineFailure::kNotRefinable:
      return "not-refinable";
    case RefineFailure::kOutsideImage:
      return "outside-image";
    case RefineFailure::kNoEdge:
      return "no-edge";
    case RefineFailure::kNoCorner:
      return "no-corner";
    case RefineFailure::kLowContrast:
      return "low-contrast";
    case RefineFailure::kUnevenContrast:
      return "uneven-contrast";
    case RefineFailure::kCurvedEdge:
      return "curved-edge";
    case RefineFailure::kMovedTooFar:
      return "moved-too-far";
  }
  return "?";
}

double ShortestSidePx(const std::array<Eigen::Vector2d, 4>& corners) {
  double side = (corners[1] - corners[0]).norm();
  for (int k = 1; k < 4; ++k) side = std::min(side, (corners[(k + 1) % 4] - corners[k]).norm());
  return side;
}

std::string DetectionsToJsonLine(const FrameDetections& frame, const std::string& camera_name) {
  Json j;
  j["camera"] = camera_name;
  j["seq"] = frame.seq;
  j["t_ns"] = frame.t_ns;
  j["decoded"] = frame.decoded;
  if (!frame.decoded) j["error"] = frame.error;
  j["full_search"] = frame.full_search;
  Json tags = Json::array();
  for (const TagObservation& t : frame.tags) {
    Json corners = Json::array(), cov = Json::array();
    for (int k = 0; k < 4; ++k) {
      corners.push_back({Finite(t.corners[k].x(), frame, "a corner"), Finite(t.corners[k].y(), frame, "a corner")});
      const Eigen::Matrix2d& c = t.corner_cov[k];
      cov.push_back({Finite(c(0, 0), frame, "a covariance"), Finite(c(0, 1), frame, "a covariance"),
                     Finite(c(1, 1), frame, "a covariance")});
    }
    Json tag;
    tag["family"] = t.family;
    tag["id"] = t.id;
    tag["corners"] = std::move(corners);
    tag["cov"] = std::move(cov);
    tag["margin"] = Finite(t.margin, frame, "a margin");
    tag["hamming"] = t.hamming;
    tag["tracked"] = t.tracked;
    if (t.unrefined != RefineFailure::kNone) tag["unrefined"] = RefineFailureName(t.unrefined);
    if (t.predicted != Prediction::kNone) tag["predicted"] = PredictionName(t.predicted);
    tags.push_back(std::move(tag));
  }
  j["tags"] = std::move(tags);
  j["duplicate_ids"] = frame.duplicate_ids;
  Json rejected = Json::object();
  for (Rejection r : kAllRejections) rejected[RejectionName(r)] = frame.rejected[int(r)];
  j["rejected"] = std::move(rejected);
  // nlohmann writes doubles in the shortest form that reads back to the same bits.
  return j.dump();
}

std::vector<FrameDetections> ReadDetections(const std::string& path, const std::vector<std::string>& cameras) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::FormatError(path, 0, "cannot open (run `hanimcap detect` on the session first?)");
  std::vector<FrameDetections> frames;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const LineReader r(path, line);
    Json j;
    try {
      j = Json::parse(text);
    } catch (const Json::exception& e) {  // a syntax error, or a number beyond a double's range
      // what() starts with nlohmann's "[json.exception.parse_error.101] ": only the rest says anything.
      const std::string what = e.what();
      const size_t end = what.find("] ");
      r.Fail("", "not valid JSON: " + (end == std::string::npos ? what : what.substr(end + 2)));
    }
    r.Object(j, "");
    FrameDetections f;
    const std::string name = r.String(r.Get(j, "camera", "camera"), "camera");
    f.camera = -1;
    for (size_t c = 0; c < cameras.size(); ++c)
      if (cameras[c] == name) f.camera = int(c);
    if (f.camera < 0) {
      std::string known;
      for (const std::string& c : cameras) known += (known.empty() ? "" : ", ") + c;
      r.Fail("camera", "unknown camera \"" + name + "\" (the session has " + (known.empty() ? "none" : known) + ")");
    }
    f.seq = r.Unsigned(r.Get(j, "seq", "seq"), "seq");
    f.t_ns = r.Integer(r.Get(j, "t_ns", "t_ns"), "t_ns", std::numeric_limits<int64_t>::min(),
                       std::numeric_limits<int64_t>::max());
    f.decoded = r.Bool(r.Get(j, "decoded", "decoded"), "decoded");
    if (!f.decoded) f.error = r.String(r.Get(j, "error", "error"), "error");
    f.full_search = r.Bool(r.Get(j, "full_search", "full_search"), "full_search");
    const Json& tags = r.Array(r.Get(j, "tags", "tags"), "tags");
    for (size_t i = 0; i < tags.size(); ++i)
      f.tags.push_back(ParseTag(r, tags[i], "tags[" + std::to_string(i) + "]", f));
    const Json& dups = r.Array(r.Get(j, "duplicate_ids", "duplicate_ids"), "duplicate_ids");
    for (size_t i = 0; i < dups.size(); ++i)
      f.duplicate_ids.push_back(
          int(r.Integer(dups[i], "duplicate_ids[" + std::to_string(i) + "]", 0, std::numeric_limits<int>::max())));
    const Json& rejected = r.Object(r.Get(j, "rejected", "rejected"), "rejected");
    // A reason this version does not know is ignored, like any unknown field: later versions may add some.
    for (Rejection why : kAllRejections) {
      const auto it = rejected.find(RejectionName(why));
      if (it != rejected.end())
        f.rejected[int(why)] =
            int(r.Integer(*it, std::string("rejected.") + RejectionName(why), 0, std::numeric_limits<int>::max()));
    }
    frames.push_back(std::move(f));
  }
  if (in.bad()) throw util::FormatError(path, 0, "read error");
  return frames;
}

}  // namespace hanimcap::capture
