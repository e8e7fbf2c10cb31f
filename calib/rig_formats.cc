#include "calib/rig_formats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <opencv2/core.hpp>

#include "calib/pose_yaml.h"
#include "util/text_file.h"
#include "util/yaml_reader.h"

namespace hanimcap::calib {
namespace {

using util::Describe;
using util::Field;
using util::FormatNumber;
using util::FormatNumbers;
using util::Index;

// Extrinsics stored twice in a file (a foreign convention and hanimcap's exact pose) must agree
// to this. Both are written from the same doubles, so they differ by rounding only (~1e-16).
constexpr double kPoseAgreement = 1e-9;

// camera n-1 -> camera n, Kalibr's T_cn_cnm1.
Eigen::Isometry3d ChainPose(const Rig& rig, size_t n) {
  return rig.cameras[n].T_world_cam.inverse() * rig.cameras[n - 1].T_world_cam;
}

double MaxDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

std::string DuplicateName(const Rig& rig, size_t* index) {
  std::map<std::string, size_t> seen;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto [it, inserted] = seen.emplace(rig.cameras[i].camera.name, i);
    if (!inserted) {
      *index = i;
      return "duplicate camera name '" + it->first + "' (also camera " + std::to_string(it->second) +
             "); expected names unique within the rig";
    }
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Kalibr camchain.yaml

class KalibrParser : public util::YamlReader {
 public:
  using util::YamlReader::YamlReader;

  Rig Parse(const YAML::Node& root) const {
    if (!root.IsMap() || root.size() == 0) {
      Fail(root, "", "expected a Kalibr camchain (a map of cam0, cam1, ...), got " + Describe(root));
    }
    std::vector<YAML::Node> cams(root.size());
    std::vector<bool> seen(root.size(), false);
    for (const auto& entry : root) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
      size_t index = 0;
      const bool is_cam = key.size() > 3 && key.compare(0, 3, "cam") == 0 &&
                          key.find_first_not_of("0123456789", 3) == std::string::npos &&
                          (key.size() == 4 || key[3] != '0') && (index = std::stoul(key.substr(3))) < cams.size();
      if (!is_cam) {
        Fail(entry.first, key,
             "unknown key " + Describe(entry.first) + "; expected cam0 to cam" + std::to_string(cams.size() - 1) +
                 " without gaps (Kalibr counts every top-level key as a camera)");
      }
      if (seen[index]) Fail(entry.first, key, "repeated camera");
      seen[index] = true;
      cams[index] = entry.second;
    }
    const bool extras = static_cast<bool>(cams[0]["hanimcap"]);
    Rig rig;
    for (size_t i = 0; i < cams.size(); ++i) {
      const std::string field = "cam" + std::to_string(i);
      const YAML::Node& node = cams[i];
      RigCamera rc = ParseCamera(node, field);
      if (static_cast<bool>(node["hanimcap"]) != extras) {
        Fail(node, field,
             std::string("expected a hanimcap map on every camera or on none; cam0 ") +
                 (extras ? "has one" : "has none") + ", " + field + (extras ? " has none" : " has one"));
      }
      if (extras) {
        ParseExtras(node["hanimcap"], Field(field, "hanimcap"), i == 0, &rc, &rig);
      } else {
        rc.camera.name = field;
      }
      if (i > 0) {
        const YAML::Node chain_node =
            Required(node, field, "T_cn_cnm1", "the 4x4 transform from cam" + std::to_string(i - 1));
        const Eigen::Isometry3d T_cn_cnm1 = ParsePose(*this, chain_node, Field(field, "T_cn_cnm1"));
        if (extras) {
          const Eigen::Isometry3d expected = rc.T_world_cam.inverse() * rig.cameras[i - 1].T_world_cam;
          const double difference = MaxDifference(T_cn_cnm1, expected);
          if (!(difference <= kPoseAgreement)) {
            char text[64];
            std::snprintf(text, sizeof text, "%.3g", difference);
            Fail(chain_node, Field(field, "T_cn_cnm1"),
                 "disagrees with the hanimcap maps' T_world_cam of cam" + std::to_string(i - 1) + " and " + field +
                     " by up to " + text +
                     " (edited outside hanimcap?); remove every hanimcap map to use Kalibr's "
                     "chain with cam0 as the world");
          }
        } else {
          rc.T_world_cam = rig.cameras[i - 1].T_world_cam * T_cn_cnm1.inverse();
        }
      } else if (node["T_cn_cnm1"]) {
        Fail(node["T_cn_cnm1"], Field(field, "T_cn_cnm1"), "cam0 has no previous camera; expected no T_cn_cnm1");
      }
      rig.cameras.push_back(rc);
    }
    if (!extras) {
      rig.description = "Imported from the Kalibr camchain " + source() +
                        ". World = cam0's frame (x right, y down, z forward), not the H-Anim frame.";
    }
    size_t duplicate = 0;
    const std::string problem = DuplicateName(rig, &duplicate);
    if (!problem.empty()) {
      const std::string field = "cam" + std::to_string(duplicate) + ".hanimcap.name";
      Fail(cams[duplicate]["hanimcap"]["name"], field, problem);
    }
    return rig;
  }

 private:
  RigCamera ParseCamera(const YAML::Node& node, const std::string& field) const {
    if (!node.IsMap())
      Fail(node, field, "expected a camera (a map with camera_model, intrinsics, ...), got " + Describe(node));
    CheckKeys(node, field,
              {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "T_cn_cnm1",
               "rostopic", "cam_overlaps", "T_cam_imu", "timeshift_cam_imu", "hanimcap"});
    RigCamera rc;
    Camera& camera = rc.camera;
    const YAML::Node model = Required(node, field, "camera_model", "pinhole");
    const std::string model_name = String(model, Field(field, "camera_model"));
    if (model_name != "pinhole") {
      Fail(model, Field(field, "camera_model"),
           "'" + model_name +
               "' cannot be converted: hanimcap's cameras are pinhole (with radtan or equidistant "
               "distortion); expected pinhole");
    }
    const std::string intrinsics_field = Field(field, "intrinsics");
    const YAML::Node intrinsics = Required(node, field, "intrinsics", "[fu, fv, pu, pv]");
    const std::vector<double> k = Numbers(intrinsics, intrinsics_field, 4, "[fu, fv, pu, pv]");
    for (int i = 0; i < 2; ++i) Positive(intrinsics[i], Index(intrinsics_field, i));
    std::copy(k.begin(), k.end(), camera.intrinsics.begin());

    const std::string distortion_field = Field(field, "distortion_model");
    const YAML::Node distortion = Required(node, field, "distortion_model", "radtan, equidistant or none");
    const std::string distortion_name = String(distortion, distortion_field);
    const YAML::Node coeffs = node["distortion_coeffs"];
    const std::string coeffs_field = Field(field, "distortion_coeffs");
    if (distortion_name == "radtan" || distortion_name == "equidistant") {
      camera.model = distortion_name == "radtan" ? CameraModel::kPinholeRadtan : CameraModel::kFisheyeEquidistant;
      const char* names = distortion_name == "radtan" ? "[k1, k2, p1, p2]" : "[k1, k2, k3, k4]";
      const std::vector<double> d = Numbers(Required(node, field, "distortion_coeffs", names), coeffs_field, 4, names);
      std::copy(d.begin(), d.end(), camera.distortion.begin());  // radtan's k3 stays 0
    } else if (distortion_name == "none") {
      if (coeffs && !(coeffs.IsSequence() && coeffs.size() == 0)) {
        Fail(coeffs, coeffs_field, "expected no coefficients ([]) with distortion_model none, got " + Describe(coeffs));
      }
    } else {
      Fail(distortion, distortion_field,
           "'" + distortion_name + "' cannot be converted; expected radtan, equidistant or none");
    }

    const std::string size_field = Field(field, "resolution");
    const YAML::Node size = Required(node, field, "resolution", "[width, height]");
    if (!size.IsSequence() || size.size() != 2) {
      Fail(size, size_field, "expected a list of 2 integers [width, height], got " + Describe(size));
    }
    camera.width = Integer(size[0], Index(size_field, 0));
    camera.height = Integer(size[1], Index(size_field, 1));
    if (camera.width <= 0 || camera.height <= 0)
      Fail(size, size_field, "expected a positive width and height in pixels");
    return rc;
  }

  void ParseExtras(const YAML::Node& node, const std::string& field, bool first, RigCamera* rc, Rig* rig) const {
    if (!node.IsMap()) Fail(node, field, "expected hanimcap's map (name, T_world_cam, ...), got " + Describe(node));
    if (first) {
      CheckKeys(node, field,
                {"name", "T_world_cam", "intrinsics_std", "distortion_std", "rms_px", "created_by", "description",
                 "rig_rms_px"});
      if (const YAML::Node n = node["created_by"]) rig->created_by = String(n, Field(field, "created_by"));
      if (const YAML::Node n = node["description"]) rig->description = String(n, Field(field, "description"));
      if (const YAML::Node n = node["rig_rms_px"]) rig->rms_px = NonNegative(n, Field(field, "rig_rms_px"));
    } else {
      CheckKeys(node, field, {"name", "T_world_cam", "intrinsics_std", "distortion_std", "rms_px"});
    }
    const YAML::Node name = Required(node, field, "name", "the camera's name");
    rc->camera.name = String(name, Field(field, "name"));
    if (rc->camera.name.empty()) Fail(name, Field(field, "name"), "expected a non-empty camera name");
    rc->T_world_cam =
        ParsePose(*this, Required(node, field, "T_world_cam", "a 4x4 matrix"), Field(field, "T_world_cam"));
    const int num_distortion = rc->camera.num_distortion();
    if (const YAML::Node n = node["intrinsics_std"]) {
      const std::vector<double> s = Numbers(n, Field(field, "intrinsics_std"), 4, "[fx, fy, cx, cy]", true);
      rc->intrinsics_std.emplace();
      std::copy(s.begin(), s.end(), rc->intrinsics_std->begin());
    }
    if (const YAML::Node n = node["distortion_std"]) {
      const std::vector<double> s =
          Numbers(n, Field(field, "distortion_std"), num_distortion, "(one per coefficient)", true);
      rc->distortion_std.emplace();
      rc->distortion_std->fill(0);
      std::copy(s.begin(), s.end(), rc->distortion_std->begin());
    }
    if (const YAML::Node n = node["rms_px"]) rc->rms_px = NonNegative(n, Field(field, "rms_px"));
  }
};

// ---------------------------------------------------------------------------------------------
// OpenCV FileStorage YAML

std::string DescribeNode(const cv::FileNode& node) {
  if (node.isNone()) return "nothing";
  if (node.isMap()) return "a map";
  if (node.isSeq()) return "a list of " + std::to_string(node.size());
  if (node.isString()) return "'" + node.string() + "'";
  if (node.isInt()) return std::to_string(static_cast<int>(node));
  if (node.isReal()) return FormatNumber(node.real());
  return "a value";
}

class OpenCvParser {
 public:
  explicit OpenCvParser(std::string source) : source_(std::move(source)) {}

  Rig Parse(const cv::FileNode& root) const {
    if (!root.isMap()) Fail("", "expected a map with cameras (or camera_matrix), got " + DescribeNode(root));
    if (!root["cameras"].isNone()) return ParseRig(root);
    if (!root["camera_matrix"].isNone()) return ParseSingleCamera(root);
    Fail("",
         "expected hanimcap's `cameras` list or OpenCV's single-camera camera_matrix, distortion_coefficients, "
         "image_width and image_height");
  }

 private:
  [[noreturn]] void Fail(const std::string& field, const std::string& message) const {
    throw util::FormatError(source_, 0, field, message);
  }

  cv::FileNode Required(const cv::FileNode& map, const std::string& parent, const char* key,
                        const std::string& expected) const {
    const cv::FileNode node = map[key];
    if (node.isNone()) Fail(Field(parent, key), "missing; expected " + expected);
    return node;
  }

  void CheckKeys(const cv::FileNode& map, const std::string& field, std::initializer_list<const char*> allowed) const {
    for (const std::string& key : map.keys()) {
      if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; }) == allowed.end()) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        Fail(Field(field, key), "unknown key; expected one of " + list);
      }
    }
  }

  double Real(const cv::FileNode& node, const std::string& field) const {
    if (!node.isReal() && !node.isInt()) Fail(field, "expected a number, got " + DescribeNode(node));
    const double value = node.real();
    if (!std::isfinite(value)) Fail(field, "expected a finite number, got " + DescribeNode(node));
    return value;
  }

  double NonNegative(const cv::FileNode& node, const std::string& field) const {
    const double value = Real(node, field);
    if (!(value >= 0)) Fail(field, "expected a number >= 0, got " + DescribeNode(node));
    return value;
  }

  int Int(const cv::FileNode& node, const std::string& field) const {
    if (!node.isInt()) Fail(field, "expected an integer, got " + DescribeNode(node));
    return static_cast<int>(node);
  }

  std::string String(const cv::FileNode& node, const std::string& field) const {
    if (!node.isString()) Fail(field, "expected a string, got " + DescribeNode(node));
    return node.string();
  }

  std::vector<double> Reals(const cv::FileNode& node, const std::string& field, size_t count) const {
    if (!node.isSeq() || node.size() != count) {
      Fail(field, "expected a list of " + std::to_string(count) + " numbers, got " + DescribeNode(node));
    }
    std::vector<double> values;
    for (size_t i = 0; i < count; ++i) values.push_back(NonNegative(node[static_cast<int>(i)], Index(field, i)));
    return values;
  }

  // An opencv-matrix of rows x cols (cols < 0: a row or column vector of any length), as doubles.
  cv::Mat Matrix(const cv::FileNode& node, const std::string& field, int rows, int cols, const char* what) const {
    const std::string expected = std::string("expected an opencv-matrix, ") + what;
    if (!node.isMap() || node["data"].isNone()) Fail(field, expected + ", got " + DescribeNode(node));
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      Fail(field, expected + ": " + e.err);
    }
    if (m.channels() != 1 || (m.depth() != CV_64F && m.depth() != CV_32F)) Fail(field, expected + " of type d or f");
    const bool vector = cols < 0 && (m.rows == 1 || m.cols == 1);
    if (!vector && (m.rows != rows || m.cols != cols)) {
      Fail(field, expected + ", got " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
    }
    cv::Mat d;
    m.convertTo(d, CV_64F);
    for (int i = 0; i < d.rows * d.cols; ++i) {
      if (!std::isfinite(d.at<double>(i))) Fail(field, "expected finite numbers");
    }
    return vector ? d.reshape(1, 1) : d;
  }

  void CameraMatrix(const cv::FileNode& node, const std::string& field, Camera* camera) const {
    const cv::Mat K = Matrix(node, field, 3, 3, "3x3 [fx, 0, cx; 0, fy, cy; 0, 0, 1]");
    if (K.at<double>(0, 1) != 0 || K.at<double>(1, 0) != 0 || K.at<double>(2, 0) != 0 || K.at<double>(2, 1) != 0 ||
        K.at<double>(2, 2) != 1) {
      Fail(field, "expected [fx, 0, cx; 0, fy, cy; 0, 0, 1] (hanimcap's cameras have no skew)");
    }
    camera->intrinsics = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
    if (!(camera->fx() > 0 && camera->fy() > 0)) Fail(field, "expected positive focal lengths fx, fy");
  }

  // OpenCV's meaning of a distortion vector: 4, 5, 8, 12 or 14 radtan-based coefficients, or the
  // fisheye model's 4.
  void Distortion(const cv::FileNode& node, const std::string& field, Camera* camera) const {
    const cv::Mat d = Matrix(node, field, 1, -1, "a row of distortion coefficients");
    const int n = d.cols;
    if (camera->model == CameraModel::kFisheyeEquidistant) {
      if (n != 4) Fail(field, "expected the fisheye model's 4 coefficients [k1, k2, k3, k4], got " + std::to_string(n));
    } else {
      if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
        Fail(field,
             "expected 4, 5, 8, 12 or 14 coefficients (OpenCV's [k1, k2, p1, p2, k3, ...]), got " + std::to_string(n));
      }
      for (int i = 5; i < n; ++i) {
        if (d.at<double>(i) != 0) {
          Fail(Index(field, i),
               "hanimcap's pinhole-radtan has k1 k2 p1 p2 k3 only; the rational, thin-prism and tilt "
               "terms beyond must be 0, got " +
                   FormatNumber(d.at<double>(i)));
        }
      }
    }
    camera->distortion.fill(0);
    for (int i = 0; i < std::min(n, 5); ++i) camera->distortion[i] = d.at<double>(i);
  }

  void ImageSize(const cv::FileNode& map, const std::string& field, Camera* camera) const {
    camera->width = Int(Required(map, field, "image_width", "the width in pixels"), Field(field, "image_width"));
    camera->height = Int(Required(map, field, "image_height", "the height in pixels"), Field(field, "image_height"));
    if (camera->width <= 0 || camera->height <= 0)
      Fail(Field(field, "image_width"), "expected a positive width and height");
  }

  Rig ParseRig(const cv::FileNode& root) const {
    CheckKeys(root, "", {"created_by", "description", "rms_px", "cameras"});
    Rig rig;
    if (!root["created_by"].isNone()) rig.created_by = String(root["created_by"], "created_by");
    if (!root["description"].isNone()) rig.description = String(root["description"], "description");
    if (!root["rms_px"].isNone()) rig.rms_px = NonNegative(root["rms_px"], "rms_px");
    const cv::FileNode cameras = root["cameras"];
    if (!cameras.isSeq() || cameras.size() == 0) {
      Fail("cameras", "expected a list of at least one camera, got " + DescribeNode(cameras));
    }
    for (size_t i = 0; i < cameras.size(); ++i)
      rig.cameras.push_back(ParseCamera(cameras[static_cast<int>(i)], Index("cameras", i)));
    size_t duplicate = 0;
    const std::string problem = DuplicateName(rig, &duplicate);
    if (!problem.empty()) Fail(Field(Index("cameras", duplicate), "name"), problem);
    return rig;
  }

  RigCamera ParseCamera(const cv::FileNode& node, const std::string& field) const {
    if (!node.isMap())
      Fail(field, "expected a camera (a map with name, camera_matrix, ...), got " + DescribeNode(node));
    CheckKeys(node, field,
              {"name", "model", "image_width", "image_height", "camera_matrix", "distortion_coefficients", "R", "T",
               "hanimcap_T_world_cam", "intrinsics_std", "distortion_std", "rms_px"});
    RigCamera rc;
    Camera& camera = rc.camera;
    camera.name = String(Required(node, field, "name", "the camera's name"), Field(field, "name"));
    if (camera.name.empty()) Fail(Field(field, "name"), "expected a non-empty camera name");
    if (!node["model"].isNone()) {
      const std::string model = String(node["model"], Field(field, "model"));
      if (!ParseCameraModel(model, &camera.model)) {
        Fail(Field(field, "model"), "unknown model '" + model + "'; expected pinhole-radtan or fisheye-equidistant");
      }
    }
    ImageSize(node, field, &camera);
    CameraMatrix(Required(node, field, "camera_matrix", "an opencv-matrix 3x3"), Field(field, "camera_matrix"),
                 &camera);
    Distortion(Required(node, field, "distortion_coefficients", "an opencv-matrix 1xN"),
               Field(field, "distortion_coefficients"), &camera);

    const cv::Mat R =
        Matrix(Required(node, field, "R", "the 3x3 rotation world -> camera"), Field(field, "R"), 3, 3, "3x3");
    const cv::Mat T =
        Matrix(Required(node, field, "T", "the translation world -> camera"), Field(field, "T"), 3, 1, "3x1");
    Eigen::Matrix3d R_cam_world;
    Eigen::Vector3d t_cam_world;
    for (int r = 0; r < 3; ++r) {
      t_cam_world[r] = T.at<double>(r, 0);
      for (int c = 0; c < 3; ++c) R_cam_world(r, c) = R.at<double>(r, c);
    }
    const std::string rotation_error = RotationError(R_cam_world);
    if (!rotation_error.empty()) Fail(Field(field, "R"), rotation_error);
    Eigen::Isometry3d T_cam_world = Eigen::Isometry3d::Identity();
    T_cam_world.linear() = R_cam_world;
    T_cam_world.translation() = t_cam_world;
    rc.T_world_cam = T_cam_world.inverse();
    if (!node["hanimcap_T_world_cam"].isNone()) {
      const std::string pose_field = Field(field, "hanimcap_T_world_cam");
      const cv::Mat m = Matrix(node["hanimcap_T_world_cam"], pose_field, 4, 4, "4x4");
      Eigen::Matrix4d pose;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) pose(r, c) = m.at<double>(r, c);
      if (pose.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) Fail(pose_field, "expected the last row [0, 0, 0, 1]");
      const std::string error = RotationError(pose.topLeftCorner<3, 3>());
      if (!error.empty()) Fail(pose_field, error);
      Eigen::Isometry3d exact = Eigen::Isometry3d::Identity();
      exact.linear() = pose.topLeftCorner<3, 3>();
      exact.translation() = pose.topRightCorner<3, 1>();
      const double difference = MaxDifference(exact.inverse(), T_cam_world);
      if (!(difference <= kPoseAgreement)) {
        char text[64];
        std::snprintf(text, sizeof text, "%.3g", difference);
        Fail(pose_field, std::string("disagrees with R and T by up to ") + text +
                             " (edited outside hanimcap?); remove hanimcap_T_world_cam to use R and T");
      }
      rc.T_world_cam = exact;
    }
    if (!node["intrinsics_std"].isNone()) {
      const std::vector<double> s = Reals(node["intrinsics_std"], Field(field, "intrinsics_std"), 4);
      rc.intrinsics_std.emplace();
      std::copy(s.begin(), s.end(), rc.intrinsics_std->begin());
    }
    if (!node["distortion_std"].isNone()) {
      const std::vector<double> s =
          Reals(node["distortion_std"], Field(field, "distortion_std"), camera.num_distortion());
      rc.distortion_std.emplace();
      rc.distortion_std->fill(0);
      std::copy(s.begin(), s.end(), rc.distortion_std->begin());
    }
    if (!node["rms_px"].isNone()) rc.rms_px = NonNegative(node["rms_px"], Field(field, "rms_px"));
    return rc;
  }

  // OpenCV's calibration sample writes many more keys (flags, per-view errors, extrinsics of the
  // views); only the camera's own are read.
  Rig ParseSingleCamera(const cv::FileNode& root) const {
    Rig rig;
    RigCamera rc;
    Camera& camera = rc.camera;
    camera.name = "cam0";
    if (!root["fisheye_model"].isNone()) {
      const int fisheye = Int(root["fisheye_model"], "fisheye_model");
      if (fisheye != 0 && fisheye != 1) Fail("fisheye_model", "expected 0 or 1, got " + std::to_string(fisheye));
      if (fisheye == 1) camera.model = CameraModel::kFisheyeEquidistant;
    }
    ImageSize(root, "", &camera);
    CameraMatrix(root["camera_matrix"], "camera_matrix", &camera);
    Distortion(Required(root, "", "distortion_coefficients", "an opencv-matrix 1xN"), "distortion_coefficients",
               &camera);
    if (!root["avg_reprojection_error"].isNone()) {
      rc.rms_px = NonNegative(root["avg_reprojection_error"], "avg_reprojection_error");
    }
    rig.cameras.push_back(rc);
    rig.description = "Imported from the OpenCV calibration " + source_ +
                      ". One camera; world = its frame (x right, y down, z forward), not the H-Anim frame.";
    return rig;
  }

  std::string source_;
};

cv::Mat ToMat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

void WriteReals(cv::FileStorage& fs, const char* key, const double* values, int count) {
  fs << key << "[:";
  for (int i = 0; i < count; ++i) fs << values[i];
  fs << "]";
}

}  // namespace

const char* RigFormatName(RigFormat format) {
  switch (format) {
    case RigFormat::kHanimcap:
      return "hanimcap";
    case RigFormat::kKalibr:
      return "kalibr";
    case RigFormat::kOpenCv:
      break;
  }
  return "opencv";
}

bool ParseRigFormat(std::string_view name, RigFormat* format) {
  for (const RigFormat f : {RigFormat::kHanimcap, RigFormat::kKalibr, RigFormat::kOpenCv}) {
    if (name == RigFormatName(f)) {
      *format = f;
      return true;
    }
  }
  return false;
}

std::string RigToKalibr(const Rig& rig) {
  RigToYaml(rig);  // the same checks as rig.yaml (names, finite numbers, rotations)
  for (const RigCamera& rc : rig.cameras) {
    const Camera& c = rc.camera;
    if (c.model == CameraModel::kPinholeRadtan && c.distortion[4] != 0) {
      throw std::invalid_argument(
          "camera '" + c.name + "' has k3 = " + FormatNumber(c.distortion[4]) +
          ", but Kalibr's radtan model is k1 k2 p1 p2 only and dropping k3 would move its pixels; "
          "export it as opencv or hanimcap instead, or calibrate with k3 fixed at 0");
    }
  }
  std::ostringstream out;
  out << "# Kalibr camchain, written by hanimcap (docs/CALIBRATION.md). T_cn_cnm1 maps camera n-1 coordinates\n"
         "# into camera n coordinates (metres). Each camera's `hanimcap` map is hanimcap's own, ignored by\n"
         "# Kalibr: the camera's name and exact world pose (and the rig's metadata on cam0).\n";
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const RigCamera& rc = rig.cameras[i];
    const Camera& c = rc.camera;
    out << "cam" << i << ":\n";
    if (i > 0) out << "  T_cn_cnm1:\n" << PoseToYaml(ChainPose(rig, i), "  ");
    out << "  camera_model: pinhole\n";
    out << "  intrinsics: " << FormatNumbers(c.intrinsics.data(), 4) << "\n";
    out << "  distortion_model: " << (c.model == CameraModel::kPinholeRadtan ? "radtan" : "equidistant") << "\n";
    out << "  distortion_coeffs: " << FormatNumbers(c.distortion.data(), 4) << "\n";
    out << "  resolution: [" << c.width << ", " << c.height << "]\n";
    out << "  hanimcap:\n";
    out << "    name: " << util::QuoteYaml(c.name) << "\n";
    out << "    T_world_cam:\n" << PoseToYaml(rc.T_world_cam, "    ");
    if (rc.intrinsics_std) out << "    intrinsics_std: " << FormatNumbers(rc.intrinsics_std->data(), 4) << "\n";
    if (rc.distortion_std)
      out << "    distortion_std: " << FormatNumbers(rc.distortion_std->data(), c.num_distortion()) << "\n";
    if (rc.rms_px) out << "    rms_px: " << FormatNumber(*rc.rms_px) << "\n";
    if (i == 0) {
      if (!rig.created_by.empty()) out << "    created_by: " << util::QuoteYaml(rig.created_by) << "\n";
      if (!rig.description.empty()) out << "    description: " << util::QuoteYaml(rig.description) << "\n";
      if (rig.rms_px) out << "    rig_rms_px: " << FormatNumber(*rig.rms_px) << "\n";
    }
  }
  const std::string text = out.str();
  ParseKalibrCamchain(text, "(camchain being written)");
  return text;
}

Rig ParseKalibrCamchain(const std::string& yaml, const std::string& source_name) {
  const YAML::Node root = util::LoadYaml(yaml, source_name);
  try {
    return KalibrParser(source_name).Parse(root);
  } catch (const YAML::Exception& e) {  // not expected: the parser checks types before it converts
    throw util::FormatError(source_name, util::LineOf(root), e.msg);
  }
}

std::string RigToOpenCv(const Rig& rig) {
  RigToYaml(rig);  // the same checks as rig.yaml
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs.writeComment(
      "hanimcap rig (docs/CALIBRATION.md). R and T map world into camera coordinates,\n"
      "x_cam = R x_world + T (solvePnP's convention), in metres; hanimcap_T_world_cam is the\n"
      "exact inverse, camera -> world, which hanimcap reads back.");
  if (!rig.created_by.empty()) fs << "created_by" << rig.created_by;
  if (!rig.description.empty()) fs << "description" << rig.description;
  if (rig.rms_px) fs << "rms_px" << *rig.rms_px;
  fs << "cameras"
     << "[";
  for (const RigCamera& rc : rig.cameras) {
    const Camera& c = rc.camera;
    fs << "{";
    fs << "name" << c.name << "model" << CameraModelName(c.model);
    fs << "image_width" << c.width << "image_height" << c.height;
    Eigen::Matrix3d K;
    K << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1;
    fs << "camera_matrix" << ToMat(K);
    fs << "distortion_coefficients"
       << ToMat(Eigen::Map<const Eigen::RowVectorXd>(c.distortion.data(), c.num_distortion()));
    const Eigen::Isometry3d T_cam_world = rc.T_world_cam.inverse();
    fs << "R" << ToMat(T_cam_world.linear()) << "T" << ToMat(T_cam_world.translation());
    fs << "hanimcap_T_world_cam" << ToMat(rc.T_world_cam.matrix());
    if (rc.intrinsics_std) WriteReals(fs, "intrinsics_std", rc.intrinsics_std->data(), 4);
    if (rc.distortion_std) WriteReals(fs, "distortion_std", rc.distortion_std->data(), c.num_distortion());
    if (rc.rms_px) fs << "rms_px" << *rc.rms_px;
    fs << "}";
  }
  fs << "]";
  const std::string text = fs.releaseAndGetString();
  ParseOpenCvRig(text, "(OpenCV file being written)");
  return text;
}

Rig ParseOpenCvRig(const std::string& text, const std::string& source_name) {
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw util::FormatError(source_name, 0, "malformed OpenCV YAML: " + e.err);
  }
  if (!fs.isOpened()) throw util::FormatError(source_name, 0, "not an OpenCV FileStorage file");
  return OpenCvParser(source_name).Parse(fs.root());
}

RigFormat DetectRigFormat(const std::string& text, const std::string& source_name) {
  const size_t start = text.find_first_not_of(" \t\r\n");
  if (start != std::string::npos && text.compare(start, 6, "%YAML:") == 0) return RigFormat::kOpenCv;
  const YAML::Node root = util::LoadYaml(text, source_name);
  if (root.IsMap() && root["format"]) return RigFormat::kHanimcap;
  if (root.IsMap() && root["cam0"]) return RigFormat::kKalibr;
  throw util::FormatError(source_name, util::LineOf(root),
                          "not a rig file: expected hanimcap's rig.yaml (format: hanimcap-rig), a Kalibr camchain.yaml "
                          "(cam0: ...) or an OpenCV FileStorage YAML (%YAML:1.0)");
}

Rig ParseRigText(const std::string& text, const std::string& source_name, RigFormat* format) {
  const RigFormat detected = DetectRigFormat(text, source_name);
  if (format) *format = detected;
  switch (detected) {
    case RigFormat::kHanimcap:
      return ParseRig(text, source_name);
    case RigFormat::kKalibr:
      return ParseKalibrCamchain(text, source_name);
    case RigFormat::kOpenCv:
      break;
  }
  return ParseOpenCvRig(text, source_name);
}

Rig ImportRig(const std::string& path, RigFormat* format) {
  return ParseRigText(util::ReadTextFile(path), path, format);
}

std::string ExportRig(const Rig& rig, RigFormat format) {
  switch (format) {
    case RigFormat::kHanimcap:
      return RigToYaml(rig);
    case RigFormat::kKalibr:
      return RigToKalibr(rig);
    case RigFormat::kOpenCv:
      break;
  }
  return RigToOpenCv(rig);
}

void WriteRigAs(const Rig& rig, RigFormat format, const std::string& path) {
  util::WriteTextFileAtomically(path, ExportRig(rig, format));
}

}  // namespace hanimcap::calib
