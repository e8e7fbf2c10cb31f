// What the synth tests share: a scratch folder, small cameras and rigs, a nominal subject.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/test_util.h"

#include "calib/rig.h"
#include "hanim/markers.h"
#include "hanim/subject.h"
#include "synth/subject_variation.h"

namespace hanimcap::synth_test {

namespace fs = std::filesystem;

using ScratchTest = test_util::TempDirTest;

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A camera at `eye` looking at `target`, with optional radial distortion.
inline calib::RigCamera LookingCamera(const std::string& name, int width, int height, double f,
                                      const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double k1 = 0) {
  calib::RigCamera c;
  c.camera.name = name;
  c.camera.width = width;
  c.camera.height = height;
  c.camera.intrinsics = {f, f, (width - 1) / 2.0 + 0.3, (height - 1) / 2.0 - 0.2};
  c.camera.distortion = {k1, 0, 0, 0, 0};
  c.T_world_cam = calib::LookAt(eye, target);
  return c;
}

inline hanim::Subject DefaultSubject() {
  return synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
}

}  // namespace hanimcap::synth_test
