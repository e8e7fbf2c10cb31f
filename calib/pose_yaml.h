// 4x4 rigid transforms in YAML rig files (rig.yaml, Kalibr's camchain.yaml): rows of 4 numbers,
// read with line-numbered errors and written so that they read back to the bit. Internal to calib.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>

#include "util/yaml_reader.h"

namespace hanimcap::calib {

// [[r00, r01, r02, tx], ..., [0, 0, 0, 1]] with an orthonormal rotation (RotationError in rig.h).
Eigen::Isometry3d ParsePose(const util::YamlReader& reader, const YAML::Node& node, const std::string& field);

// The rows as a YAML block list, each line "<indent>- [a, b, c, d]\n".
std::string PoseToYaml(const Eigen::Isometry3d& pose, const std::string& indent);

}  // namespace hanimcap::calib
