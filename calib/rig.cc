#include "calib/rig.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace calib {

bool RigCamera::operator==(const RigCamera& other) const {
  return camera == other.camera && T_world_cam.matrix() == other.T_world_cam.matrix() &&
         intrinsics_std == other.intrinsics_std && distortion_std == other.distortion_std && rms_px == other.rms_px;
}

bool Rig::operator==(const Rig& other) const {
  return cameras == other.cameras && created_by == other.created_by && description == other.description &&
         rms_px == other.rms_px;
}

int Rig::Find(std::string_view name) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].camera.name == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Vector3d WorldToCamera(const RigCamera& camera, const Eigen::Vector3d& p_world) {
  return camera.T_world_cam.inverse() * p_world;
}

bool ProjectWorldPoint(const RigCamera& camera, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) {
  return ProjectPoint(camera.camera, WorldToCamera(camera, p_world), uv);
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - eye;
  if (!(forward.norm() > 0)) throw std::invalid_argument("LookAt: the eye is at the target");
  const Eigen::Vector3d z = forward.normalized();
  // Down in the image is world "down" with its component along the view removed.
  const Eigen::Vector3d down = -(up - up.dot(z) * z);
  if (!(down.norm() > 1e-9 * up.norm())) throw std::invalid_argument("LookAt: the view direction is parallel to up");
  const Eigen::Vector3d y = down.normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  T_world_cam.linear().col(0) = x;
  T_world_cam.linear().col(1) = y;
  T_world_cam.linear().col(2) = z;
  T_world_cam.translation() = eye;
  return T_world_cam;
}

namespace {

std::string ErrorText(const std::string& source, int line, const std::string& field, const std::string& message) {
  std::string text = source + ":" + std::to_string(line) + ": ";
  if (!field.empty()) text += field + ": ";
  return text + message;
}

}  // namespace

RigFormatError::RigFormatError(const std::string& source, int line, const std::string& field,
                               const std::string& message)
    : std::runtime_error(ErrorText(source, line, field, message)), source_(source), line_(line), field_(field) {}

namespace {

constexpr const char* kFormatName = "hanimcap-rig";
constexpr int kFormatVersion = 1;
// A rotation read from a file must be orthonormal to this; files written here are exact to 1e-16.
constexpr double kRotationTolerance = 1e-6;

const char* DistortionNames(CameraModel model) {
  return model == CameraModel::kPinholeRadtan ? "[k1, k2, p1, p2, k3]" : "[k1, k2, k3, k4]";
}

int LineOf(const YAML::Node& node) { return node.Mark().is_null() ? 0 : node.Mark().line + 1; }

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

std::string Field(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string Index(const std::string& field, size_t i) { return field + "[" + std::to_string(i) + "]"; }

// Reads one rig document; every error names the source, the field and the line.
class RigParser {
 public:
  explicit RigParser(std::string source) : source_(std::move(source)) {}

  Rig Parse(const YAML::Node& root) const {
    const std::string expected_root = "expected a map starting with 'format: " + std::string(kFormatName) + "'";
    if (root.IsNull()) Fail(root, "", "the rig is empty; " + expected_root);
    if (!root.IsMap()) Fail(root, "", expected_root + ", got " + Describe(root));
    const std::string format = String(Required(root, "", "format", kFormatName), "format");
    if (format != kFormatName) {
      Fail(root["format"], "format", "expected '" + std::string(kFormatName) + "', got '" + format + "'");
    }
    const YAML::Node version_node = Required(root, "", "version", "1");
    const int version = Integer(version_node, "version");
    if (version != kFormatVersion) {
      Fail(version_node, "version",
           std::to_string(version) + " is not supported; expected " + std::to_string(kFormatVersion));
    }
    CheckKeys(root, "", {"format", "version", "created_by", "description", "rms_px", "cameras"});

    Rig rig;
    if (const YAML::Node n = root["created_by"]) rig.created_by = String(n, "created_by");
    if (const YAML::Node n = root["description"]) rig.description = String(n, "description");
    if (const YAML::Node n = root["rms_px"]) rig.rms_px = NonNegative(n, "rms_px");

    const YAML::Node cameras = Required(root, "", "cameras", "a list of cameras");
    if (!cameras.IsSequence() || cameras.size() == 0) {
      Fail(cameras, "cameras", "expected a list of at least one camera, got " + Describe(cameras));
    }
    std::map<std::string, std::pair<std::string, int>> seen;  // name -> (field, line) of its first use
    for (size_t i = 0; i < cameras.size(); ++i) {
      const std::string field = Index("cameras", i);
      rig.cameras.push_back(ParseCamera(cameras[i], field));
      const YAML::Node name_node = cameras[i]["name"];
      const std::string& name = rig.cameras.back().camera.name;
      const auto [it, inserted] = seen.emplace(name, std::make_pair(field, LineOf(name_node)));
      if (!inserted) {
        Fail(name_node, field + ".name",
             "duplicate camera name '" + name + "' (also " + it->second.first + ", line " +
                 std::to_string(it->second.second) + "); expected names unique within the rig");
      }
    }
    return rig;
  }

 private:
  [[noreturn]] void Fail(const YAML::Node& node, const std::string& field, const std::string& message) const {
    throw RigFormatError(source_, LineOf(node), field, message);
  }

  // Unknown keys are errors, and so are repeated ones (yaml-cpp would silently keep one of them).
  void CheckKeys(const YAML::Node& map, const std::string& field, std::initializer_list<const char*> allowed) const {
    std::string allowed_list;
    for (const char* key : allowed) allowed_list += std::string(allowed_list.empty() ? "" : ", ") + key;
    std::map<std::string, int> seen;
    for (const auto& entry : map) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
      bool known = false;
      for (const char* a : allowed) known = known || key == a;
      if (!known) {
        Fail(entry.first, Field(field, key),
             "unknown key " + Describe(entry.first) + "; expected one of " + allowed_list);
      }
      if (!seen.emplace(key, LineOf(entry.first)).second) {
        Fail(entry.first, Field(field, key), "repeated key (first on line " + std::to_string(seen[key]) + ")");
      }
    }
  }

  YAML::Node Required(const YAML::Node& map, const std::string& parent, const char* key,
                      const std::string& expected) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined()) Fail(map, Field(parent, key), "missing; expected " + expected);
    return node;
  }

  std::string String(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "expected a string, got " + Describe(node));
    return node.Scalar();
  }

  // std::from_chars, not yaml-cpp's stream conversion: exact, and independent of the C++ locale.
  double Number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "expected a number, got " + Describe(node));
    const std::string& text = node.Scalar();
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+') ++begin;
    double value = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (ec != std::errc() || ptr != end || begin == end || !std::isfinite(value)) {
      Fail(node, field, "expected a finite number, got " + Describe(node));
    }
    return value;
  }

  double Positive(const YAML::Node& node, const std::string& field) const {
    const double value = Number(node, field);
    if (!(value > 0)) Fail(node, field, "expected a positive number, got " + Describe(node));
    return value;
  }

  double NonNegative(const YAML::Node& node, const std::string& field) const {
    const double value = Number(node, field);
    if (!(value >= 0)) Fail(node, field, "expected a number >= 0, got " + Describe(node));
    return value;
  }

  int Integer(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "expected an integer, got " + Describe(node));
    const std::string& text = node.Scalar();
    int value = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
      Fail(node, field, "expected an integer, got " + Describe(node));
    }
    return value;
  }

  // A list of exactly `count` numbers, e.g. "4 numbers [fx, fy, cx, cy]".
  std::vector<double> Numbers(const YAML::Node& node, const std::string& field, size_t count, const char* names,
                              bool non_negative = false) const {
    const std::string expected = "expected a list of " + std::to_string(count) + " numbers " + names;
    if (!node.IsSequence()) Fail(node, field, expected + ", got " + Describe(node));
    if (node.size() != count) Fail(node, field, expected + ", got a list of " + std::to_string(node.size()));
    std::vector<double> values;
    for (size_t i = 0; i < count; ++i) {
      values.push_back(non_negative ? NonNegative(node[i], Index(field, i)) : Number(node[i], Index(field, i)));
    }
    return values;
  }

  Eigen::Isometry3d Pose(const YAML::Node& node, const std::string& field) const {
    const char* expected = "expected a 4x4 matrix as 4 rows of 4 numbers, [[r00, r01, r02, tx], ..., [0, 0, 0, 1]]";
    if (!node.IsSequence() || node.size() != 4) Fail(node, field, std::string(expected) + ", got " + Describe(node));
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      const YAML::Node row = node[r];
      const std::string row_field = Index(field, r);
      if (!row.IsSequence() || row.size() != 4) {
        Fail(row, row_field, "expected a row of 4 numbers, got " + Describe(row));
      }
      for (int c = 0; c < 4; ++c) m(r, c) = Number(row[c], Index(row_field, c));
    }
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
      Fail(node[3], Index(field, 3), "expected the last row [0, 0, 0, 1] of a rigid transform");
    }
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > kRotationTolerance) {
      char text[160];
      std::snprintf(text, sizeof(text),
                    "the rotation part is not orthonormal (max |R^T R - I| = %.3g); expected at most %.0e", error,
                    kRotationTolerance);
      Fail(node, field, text);
    }
    if (R.determinant() < 0) Fail(node, field, "the rotation part is a reflection (det = -1); expected det = +1");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = m.topRightCorner<3, 1>();
    return T;
  }

  RigCamera ParseCamera(const YAML::Node& node, const std::string& field) const {
    if (!node.IsMap()) Fail(node, field, "expected a camera (a map with name, model, ...), got " + Describe(node));
    CheckKeys(node, field,
              {"name", "model", "image_size", "intrinsics", "distortion", "T_world_cam", "intrinsics_std",
               "distortion_std", "rms_px"});
    RigCamera rc;
    Camera& camera = rc.camera;

    const std::string name_field = Field(field, "name");
    const YAML::Node name = Required(node, field, "name", "a camera name");
    camera.name = String(name, name_field);
    if (camera.name.empty()) Fail(name, name_field, "expected a non-empty camera name");

    const std::string model_field = Field(field, "model");
    const YAML::Node model = Required(node, field, "model", "pinhole-radtan or fisheye-equidistant");
    const std::string model_name = String(model, model_field);
    if (!ParseCameraModel(model_name, &camera.model)) {
      Fail(model, model_field, "unknown model '" + model_name + "'; expected pinhole-radtan or fisheye-equidistant");
    }

    const std::string size_field = Field(field, "image_size");
    const YAML::Node size = Required(node, field, "image_size", "[width, height]");
    if (!size.IsSequence() || size.size() != 2) {
      Fail(size, size_field, "expected a list of 2 integers [width, height], got " + Describe(size));
    }
    camera.width = Integer(size[0], Index(size_field, 0));
    camera.height = Integer(size[1], Index(size_field, 1));
    if (camera.width <= 0 || camera.height <= 0) {
      Fail(size, size_field, "expected a positive width and height in pixels");
    }

    const std::string intrinsics_field = Field(field, "intrinsics");
    const YAML::Node intrinsics = Required(node, field, "intrinsics", "[fx, fy, cx, cy]");
    const std::vector<double> k = Numbers(intrinsics, intrinsics_field, 4, "[fx, fy, cx, cy]");
    std::copy(k.begin(), k.end(), camera.intrinsics.begin());
    for (int i = 0; i < 2; ++i) Positive(intrinsics[i], Index(intrinsics_field, i));

    const int num_distortion = camera.num_distortion();
    const std::vector<double> d = Numbers(Required(node, field, "distortion", DistortionNames(camera.model)),
                                          Field(field, "distortion"), num_distortion, DistortionNames(camera.model));
    std::copy(d.begin(), d.end(), camera.distortion.begin());

    rc.T_world_cam = Pose(Required(node, field, "T_world_cam", "a 4x4 matrix"), Field(field, "T_world_cam"));

    if (const YAML::Node n = node["intrinsics_std"]) {
      const std::vector<double> s = Numbers(n, Field(field, "intrinsics_std"), 4, "[fx, fy, cx, cy]", true);
      rc.intrinsics_std.emplace();
      std::copy(s.begin(), s.end(), rc.intrinsics_std->begin());
    }
    if (const YAML::Node n = node["distortion_std"]) {
      const std::vector<double> s =
          Numbers(n, Field(field, "distortion_std"), num_distortion, DistortionNames(camera.model), true);
      rc.distortion_std.emplace();
      rc.distortion_std->fill(0);
      std::copy(s.begin(), s.end(), rc.distortion_std->begin());
    }
    if (const YAML::Node n = node["rms_px"]) rc.rms_px = NonNegative(n, Field(field, "rms_px"));
    return rc;
  }

  std::string source_;
};

// The shortest text that reads back to the same double ("900", "0.0004", "0.7071067811865476").
// Fixed notation where it is short, for people; scientific otherwise, always with a '.' in the
// mantissa ("1.0e-20"), which YAML 1.1 readers (PyYAML) need to see a float rather than a string.
std::string FormatNumber(double value) {
  const double magnitude = std::abs(value);
  const bool fixed = value == 0 || (magnitude >= 1e-5 && magnitude < 1e15);
  char text[64];
  const auto result =
      std::to_chars(text, text + sizeof(text), value, fixed ? std::chars_format::fixed : std::chars_format::scientific);
  std::string out(text, result.ptr);
  const size_t exponent = out.find('e');
  if (!fixed && exponent != std::string::npos && out.find('.') == std::string::npos) out.insert(exponent, ".0");
  return out;
}

template <typename Container>
std::string FormatList(const Container& values, size_t count) {
  std::string text = "[";
  for (size_t i = 0; i < count; ++i) text += (i ? ", " : "") + FormatNumber(values[i]);
  return text + "]";
}

// A YAML double-quoted scalar: safe for any name (colons, '#', quotes, leading spaces, UTF-8).
std::string Quote(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char escape[8];
      std::snprintf(escape, sizeof(escape), "\\x%02x", c);
      out += escape;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string SerializeRig(const Rig& rig) {
  std::ostringstream out;
  out << "# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into\n"
         "# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,\n"
         "# +X the subject's left, origin on the floor) unless the description says otherwise.\n"
         "# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).\n";
  out << "format: " << kFormatName << "\n";
  out << "version: " << kFormatVersion << "\n";
  if (!rig.created_by.empty()) out << "created_by: " << Quote(rig.created_by) << "\n";
  if (!rig.description.empty()) out << "description: " << Quote(rig.description) << "\n";
  if (rig.rms_px) out << "rms_px: " << FormatNumber(*rig.rms_px) << "\n";
  out << "cameras:\n";
  for (const RigCamera& rc : rig.cameras) {
    const Camera& c = rc.camera;
    const size_t num_distortion = c.num_distortion();
    out << "  - name: " << Quote(c.name) << "\n";
    out << "    model: " << CameraModelName(c.model) << "\n";
    out << "    image_size: [" << c.width << ", " << c.height << "]\n";
    out << "    intrinsics: " << FormatList(c.intrinsics, 4) << "\n";
    out << "    distortion: " << FormatList(c.distortion, num_distortion) << "\n";
    out << "    T_world_cam:\n";
    const Eigen::Matrix4d m = rc.T_world_cam.matrix();
    for (int r = 0; r < 4; ++r) {
      out << "      - [" << FormatNumber(m(r, 0)) << ", " << FormatNumber(m(r, 1)) << ", " << FormatNumber(m(r, 2))
          << ", " << FormatNumber(m(r, 3)) << "]\n";
    }
    if (rc.intrinsics_std) out << "    intrinsics_std: " << FormatList(*rc.intrinsics_std, 4) << "\n";
    if (rc.distortion_std) out << "    distortion_std: " << FormatList(*rc.distortion_std, num_distortion) << "\n";
    if (rc.rms_px) out << "    rms_px: " << FormatNumber(*rc.rms_px) << "\n";
  }
  return out.str();
}

}  // namespace

Rig ParseRig(const std::string& yaml, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw RigFormatError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  try {
    return RigParser(source_name).Parse(root);
  } catch (const YAML::Exception& e) {  // not expected: the parser checks types before it converts
    throw RigFormatError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "", e.msg);
  }
}

Rig ReadRig(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) throw RigFormatError(path, 0, "", "is a directory, not a rig file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RigFormatError(path, 0, "", std::string("cannot open the rig file: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RigFormatError(path, 0, "", std::string("cannot read the rig file: ") + std::strerror(errno));
  return ParseRig(text.str(), path);
}

std::string RigToYaml(const Rig& rig) {
  std::string text = SerializeRig(rig);
  // Whatever is written must read back: reading our own output checks every value (finite numbers,
  // positive focal lengths, unique names, rotations) with the reader's messages.
  ParseRig(text, "(rig being written)");
  return text;
}

void WriteRig(const Rig& rig, const std::string& path) {
  const std::string text = RigToYaml(rig);
  // Write a temporary file and rename it over the target, so that a failure never leaves half a rig.
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write the rig file: " + std::strerror(errno));
    out << text;
    out.close();
    if (!out) {
      std::remove(temporary.c_str());
      throw std::runtime_error(path + ": cannot write the rig file: " + std::strerror(errno));
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw std::runtime_error(path + ": cannot write the rig file: " + reason);
  }
}

}  // namespace calib
