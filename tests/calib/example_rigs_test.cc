// The shipped rigs (calib/rigs/*.yaml) load, equal what calib::ExampleRig builds, and see what they
// are meant to see. HANIMCAP_WRITE_EXAMPLE_RIGS=1 rewrites the files from the code first.
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "calib/example_rigs.h"

namespace hanimcap::calib {
namespace {

std::string ShippedPath(const std::string& name) {
  return std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/" + name + ".yaml";
}

const Eigen::Vector3d kTarget(0, 1, 0);

Rig Shipped(const std::string& name) {
  if (const char* write = std::getenv("HANIMCAP_WRITE_EXAMPLE_RIGS"); write && std::string(write) == "1") {
    WriteRig(ExampleRig(name), ShippedPath(name));
  }
  return ReadRig(ShippedPath(name));
}

TEST(ExampleRigs, ShippedFilesMatchTheGenerator) {
  for (const std::string& name : ExampleRigNames()) {
    EXPECT_TRUE(Shipped(name) == ExampleRig(name)) << name << ": rerun with HANIMCAP_WRITE_EXAMPLE_RIGS=1";
  }
  EXPECT_THROW(ExampleRig("studio5"), std::invalid_argument);
}

TEST(ExampleRigs, CamerasAreWhereTheDescriptionSays) {
  const Rig studio = Shipped("studio4");
  ASSERT_EQ(studio.cameras.size(), 4u);
  for (const RigCamera& rc : studio.cameras) {
    const Eigen::Vector3d eye = rc.T_world_cam.translation();
    EXPECT_EQ(std::abs(eye.x()), 1.5);
    EXPECT_EQ(eye.y(), 2);
    EXPECT_EQ(std::abs(eye.z()), 1.5);
  }
  const Rig desk = Shipped("desk2");
  ASSERT_EQ(desk.cameras.size(), 2u);
  EXPECT_NEAR((desk.cameras[0].T_world_cam.translation() - desk.cameras[1].T_world_cam.translation()).norm(), 0.6,
              1e-15);
  for (const RigCamera& rc : desk.cameras) {
    EXPECT_EQ(rc.T_world_cam.translation().y(), 1.2);
    EXPECT_EQ(rc.T_world_cam.translation().z(), 2.5);
  }
  const Rig mono = Shipped("mono1");
  ASSERT_EQ(mono.cameras.size(), 1u);
  EXPECT_EQ(mono.cameras[0].T_world_cam.translation(), Eigen::Vector3d(0, 1.2, 3));
}

TEST(ExampleRigs, TargetProjectsNearTheImageCentre) {
  for (const std::string& name : ExampleRigNames()) {
    for (const RigCamera& rc : Shipped(name).cameras) {
      const Camera& c = rc.camera;
      EXPECT_EQ(c.width, name == "trio640" ? 640 : 1280);
      EXPECT_EQ(c.height, name == "trio640" ? 480 : 720);
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectWorldPoint(rc, kTarget, &uv));
      // On the optical axis, so exactly at the principal point, which is near the centre.
      EXPECT_NEAR((uv - Eigen::Vector2d(c.cx(), c.cy())).norm(), 0, 1e-9) << name << " " << c.name;
      EXPECT_LT((uv - Eigen::Vector2d((c.width - 1) / 2.0, (c.height - 1) / 2.0)).norm(), 5) << name << " " << c.name;
    }
  }
}

TEST(ExampleRigs, ImagesAreUprightAndNotMirrored) {
  for (const std::string& name : ExampleRigNames()) {
    for (const RigCamera& rc : Shipped(name).cameras) {
      Eigen::Vector2d centre, above, left;
      ASSERT_TRUE(ProjectWorldPoint(rc, kTarget, &centre));
      ASSERT_TRUE(ProjectWorldPoint(rc, kTarget + Eigen::Vector3d(0, 0.3, 0), &above));
      ASSERT_TRUE(ProjectWorldPoint(rc, kTarget + Eigen::Vector3d(0.3, 0, 0), &left));
      EXPECT_LT(above.y(), centre.y() - 50) << name << " " << rc.camera.name;  // up in the world is up in the image
      // The subject's left (+X) is on the image's right seen from the front (+Z), on its left from behind.
      const double eye_z = rc.T_world_cam.translation().z();
      EXPECT_GT((left.x() - centre.x()) * eye_z, 0) << name << " " << rc.camera.name;
    }
  }
}

// Points on and inside the box around the default standing humanoid.
std::vector<Eigen::Vector3d> HumanoidBox() {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= 6; ++i) {
    for (int j = 0; j <= 18; ++j) {
      for (int k = 0; k <= 4; ++k) points.emplace_back(-0.3 + 0.1 * i, 0.1 * j, -0.2 + 0.1 * k);
    }
  }
  return points;
}

TEST(ExampleRigs, EveryCameraSeesTheWholeStandingHumanoid) {
  for (const std::string& name : ExampleRigNames()) {
    // close4 trades the feet for tag size: whole-body framing at 1280x720 keeps a 4 cm tag under 16 px.
    if (name == "close4") continue;
    for (const RigCamera& rc : Shipped(name).cameras) {
      double margin = 1e9;  // closest approach to the image border, pixels
      for (const Eigen::Vector3d& p : HumanoidBox()) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(ProjectWorldPoint(rc, p, &uv));
        EXPECT_TRUE(IsInImage(rc.camera, uv))
            << name << " " << rc.camera.name << " " << p.transpose() << " -> " << uv.transpose();
        margin = std::min(
            {margin, uv.x() + 0.5, uv.y() + 0.5, rc.camera.width - 0.5 - uv.x(), rc.camera.height - 0.5 - uv.y()});
      }
      EXPECT_GT(margin, 10) << name << " " << rc.camera.name;
    }
  }
}

}  // namespace
}  // namespace hanimcap::calib
