#include "calib/pose_yaml.h"

#include "calib/rig.h"

namespace hanimcap::calib {

Eigen::Isometry3d ParsePose(const util::YamlReader& reader, const YAML::Node& node, const std::string& field) {
  using util::Describe;
  using util::Index;
  const char* expected = "expected a 4x4 matrix as 4 rows of 4 numbers, [[r00, r01, r02, tx], ..., [0, 0, 0, 1]]";
  if (!node.IsSequence() || node.size() != 4)
    reader.Fail(node, field, std::string(expected) + ", got " + Describe(node));
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const YAML::Node row = node[r];
    const std::string row_field = Index(field, r);
    if (!row.IsSequence() || row.size() != 4)
      reader.Fail(row, row_field, "expected a row of 4 numbers, got " + Describe(row));
    for (int c = 0; c < 4; ++c) m(r, c) = reader.Number(row[c], Index(row_field, c));
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    reader.Fail(node[3], Index(field, 3), "expected the last row [0, 0, 0, 1] of a rigid transform");
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const std::string error = RotationError(R);
  if (!error.empty()) reader.Fail(node, field, error);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

std::string PoseToYaml(const Eigen::Isometry3d& pose, const std::string& indent) {
  const Eigen::Matrix4d m = pose.matrix();
  std::string text;
  for (int r = 0; r < 4; ++r) {
    const double row[4] = {m(r, 0), m(r, 1), m(r, 2), m(r, 3)};
    text += indent + "- " + util::FormatNumbers(row, 4) + "\n";
  }
  return text;
}

}  // namespace hanimcap::calib
