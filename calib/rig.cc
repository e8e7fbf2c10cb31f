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

#include "calib/pose_yaml.h"
#include "util/text_file.h"
#include "util/yaml_reader.h"

namespace hanimcap::calib {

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

// A rotation read from a file must be orthonormal to this; files written here are exact to 1e-16.
constexpr double kRotationTolerance = 1e-6;

std::string RotationError(const Eigen::Matrix3d& R) {
  const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(error <= kRotationTolerance)) {
    char text[160];
    std::snprintf(text, sizeof(text),
                  "the rotation part is not orthonormal (max |R^T R - I| = %.3g); expected at most %.0e", error,
                  kRotationTolerance);
    return text;
  }
  if (R.determinant() < 0) return "the rotation part is a reflection (det = -1); expected det = +1";
  return "";
}

namespace {

using util::Describe;
using util::Field;
using util::Index;
using util::LineOf;

constexpr const char* kFormatName = "hanimcap-rig";
constexpr int kFormatVersion = 1;

const char* DistortionNames(CameraModel model) {
  return model == CameraModel::kPinholeRadtan ? "[k1, k2, p1, p2, k3]" : "[k1, k2, k3, k4]";
}

// Reads one rig document; every error names the source, the field and the line.
class RigParser : public util::YamlReader {
 public:
  using util::YamlReader::YamlReader;

  Rig Parse(const YAML::Node& root) const {
    ExpectFormat(root, kFormatName, kFormatVersion);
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

    rc.T_world_cam =
        ParsePose(*this, Required(node, field, "T_world_cam", "a 4x4 matrix"), Field(field, "T_world_cam"));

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
};

std::string SerializeRig(const Rig& rig) {
  std::ostringstream out;
  out << "# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into\n"
         "# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,\n"
         "# +X the subject's left, origin on the floor) unless the description says otherwise.\n"
         "# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).\n";
  out << "format: " << kFormatName << "\n";
  out << "version: " << kFormatVersion << "\n";
  if (!rig.created_by.empty()) out << "created_by: " << util::QuoteYaml(rig.created_by) << "\n";
  if (!rig.description.empty()) out << "description: " << util::QuoteYaml(rig.description) << "\n";
  if (rig.rms_px) out << "rms_px: " << util::FormatNumber(*rig.rms_px) << "\n";
  out << "cameras:\n";
  for (const RigCamera& rc : rig.cameras) {
    const Camera& c = rc.camera;
    const size_t num_distortion = c.num_distortion();
    out << "  - name: " << util::QuoteYaml(c.name) << "\n";
    out << "    model: " << CameraModelName(c.model) << "\n";
    out << "    image_size: [" << c.width << ", " << c.height << "]\n";
    out << "    intrinsics: " << util::FormatNumbers(c.intrinsics.data(), 4) << "\n";
    out << "    distortion: " << util::FormatNumbers(c.distortion.data(), num_distortion) << "\n";
    out << "    T_world_cam:\n";
    out << PoseToYaml(rc.T_world_cam, "      ");
    if (rc.intrinsics_std) out << "    intrinsics_std: " << util::FormatNumbers(rc.intrinsics_std->data(), 4) << "\n";
    if (rc.distortion_std)
      out << "    distortion_std: " << util::FormatNumbers(rc.distortion_std->data(), num_distortion) << "\n";
    if (rc.rms_px) out << "    rms_px: " << util::FormatNumber(*rc.rms_px) << "\n";
  }
  return out.str();
}

}  // namespace

Rig ParseRig(const std::string& yaml, const std::string& source_name) {
  const YAML::Node root = util::LoadYaml(yaml, source_name);
  try {
    return RigParser(source_name).Parse(root);
  } catch (const YAML::Exception& e) {  // not expected: the parser checks types before it converts
    throw RigFormatError(source_name, util::LineOf(root), e.msg);
  }
}

Rig ReadRig(const std::string& path) { return ParseRig(util::ReadTextFile(path), path); }

std::string RigToYaml(const Rig& rig) {
  std::string text = SerializeRig(rig);
  // Whatever is written must read back: reading our own output checks every value (finite numbers,
  // positive focal lengths, unique names, rotations) with the reader's messages.
  ParseRig(text, "(rig being written)");
  return text;
}

void WriteRig(const Rig& rig, const std::string& path) { util::WriteTextFileAtomically(path, RigToYaml(rig)); }

}  // namespace hanimcap::calib
