#include "calib/example_rigs.h"

#include <stdexcept>

namespace hanimcap::calib {

namespace {

const Eigen::Vector3d kTarget(0, 1, 0);  // the subject's centre, 1 m above the floor

RigCamera MakeCamera(const std::string& name, const Eigen::Vector3d& eye, double fx, double fy, double cx, double cy,
                     double k1, double k2, double p1, double p2, int width = 1280, int height = 720) {
  RigCamera rc;
  rc.camera.name = name;
  rc.camera.model = CameraModel::kPinholeRadtan;
  rc.camera.width = width;
  rc.camera.height = height;
  rc.camera.intrinsics = {fx, fy, cx, cy};
  rc.camera.distortion = {k1, k2, p1, p2, 0};
  rc.T_world_cam = LookAt(eye, kTarget);
  return rc;
}

constexpr const char* kCreatedBy = "hanimcap calib::ExampleRig";

Rig Studio4() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 4 cameras at the corners of a 3 x 3 m area (x, z = +-1.5 m), 2 m high, each looking at "
      "(0, 1, 0); 1280x720, f about 800 px. World = H-Anim frame.";
  // Around the subject: front-left, front-right, back-right, back-left (the subject's left is +X).
  rig.cameras = {
      MakeCamera("cam0", {1.5, 2, 1.5}, 801.2, 800.6, 642.3, 358.1, -0.05, 0.01, 0.0004, -0.0003),
      MakeCamera("cam1", {-1.5, 2, 1.5}, 798.5, 798.9, 637.8, 361.4, -0.048, 0.0095, -0.0002, 0.0005),
      MakeCamera("cam2", {-1.5, 2, -1.5}, 803.0, 802.2, 640.9, 356.7, -0.052, 0.011, 0.0003, 0.0001),
      MakeCamera("cam3", {1.5, 2, -1.5}, 799.4, 799.9, 638.6, 362.2, -0.049, 0.0105, -0.0004, -0.0002),
  };
  return rig;
}

Rig Desk2() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 2 cameras 0.6 m apart on a desk 2.5 m in front of the subject (+Z), 1.2 m high, converging "
      "on (0, 1, 0); 1280x720, f about 800 px. World = H-Anim frame.";
  rig.cameras = {
      MakeCamera("cam0", {-0.3, 1.2, 2.5}, 800.8, 800.3, 641.1, 359.0, -0.05, 0.01, 0.0002, -0.0001),
      MakeCamera("cam1", {0.3, 1.2, 2.5}, 799.6, 799.2, 638.4, 360.6, -0.051, 0.0102, -0.0003, 0.0002),
  };
  return rig;
}

Rig Mono1() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 1 camera at (0, 1.2, 3) in front of the subject, looking at (0, 1, 0); 1280x720, f about "
      "900 px. World = H-Anim frame.";
  rig.cameras = {MakeCamera("cam0", {0, 1.2, 3}, 900.5, 900.1, 640.7, 358.9, -0.05, 0.01, 0, 0)};
  return rig;
}

// Close to the subject, so that the default marker set's 4-6 cm tags are 17-40 px: the rig of the
// detection benchmark, and of a small room.
Rig Close4() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 4 cameras on the diagonals of a 2.8 x 2.8 m area, 2 m from the centre, 1.3 m high, each "
      "looking at (0, 1, 0); 1280x720, f about 870 px (tags of 17-40 px). World = H-Anim frame.";
  const double d = 1.4142135623730951;  // 2 m along each diagonal
  rig.cameras = {
      MakeCamera("cam0", {d, 1.3, d}, 871.3, 870.7, 641.6, 358.8, -0.045, 0.009, 0.0003, -0.0002),
      MakeCamera("cam1", {-d, 1.3, d}, 868.9, 869.4, 638.2, 360.9, -0.047, 0.0098, -0.0002, 0.0004),
      MakeCamera("cam2", {-d, 1.3, -d}, 872.4, 871.8, 640.5, 357.3, -0.044, 0.0088, 0.0002, 0.0001),
      MakeCamera("cam3", {d, 1.3, -d}, 869.6, 870.1, 639.1, 361.7, -0.046, 0.0093, -0.0003, -0.0001),
  };
  return rig;
}

// The bundled recordings' rig: small images keep tests/recordings/ small.
Rig Trio640() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 3 cameras 120 degrees apart, 2.3 m from the centre, 1.8 m high, looking at (0, 1, 0); "
      "640x480, f about 430 px (the bundled recordings' rig). World = H-Anim frame.";
  const double r = 2.3;
  rig.cameras = {
      MakeCamera("cam0", {0, 1.8, r}, 431.2, 430.8, 321.4, 239.1, -0.06, 0.012, 0.0003, -0.0002, 640, 480),
      MakeCamera("cam1", {r * 0.8660254037844386, 1.8, -r / 2}, 429.5, 429.9, 318.7, 241.2, -0.058, 0.011, -0.0002,
                 0.0004, 640, 480),
      MakeCamera("cam2", {-r * 0.8660254037844386, 1.8, -r / 2}, 430.6, 430.1, 320.2, 238.4, -0.061, 0.0125, 0.0001,
                 0.0002, 640, 480),
  };
  return rig;
}

// The bundled recordings' rig: a home or small-lab setup, three webcams on stands in an arc in
// front of the subject, high enough to see the floor board and the feet. At 2.2 m the default
// marker set's tags are 14-22 px, the whole body from the feet to a raised hand stays in view, and
// neighbouring cameras are 50 degrees apart, so that they share views of a calibration board.
Rig Front3() {
  Rig rig;
  rig.created_by = kCreatedBy;
  rig.description =
      "Example: 3 cameras in an arc in front of the subject (at -50, 0 and +50 degrees about +Y from +Z), 2.2 m "
      "from the centre, 2 m high, looking at (0, 1, 0); 1280x720, f about 820 px (the bundled recordings' "
      "rig). World = H-Anim frame.";
  const double r = 2.2, s = 0.766044443118978, c = 0.6427876096865394;  // sin, cos 50 deg
  rig.cameras = {
      MakeCamera("cam0", {-r * s, 2.0, r * c}, 821.4, 820.8, 641.9, 358.6, -0.048, 0.0096, 0.0003, -0.0002),
      MakeCamera("cam1", {0, 2.0, r}, 819.2, 819.7, 638.5, 361.2, -0.05, 0.0101, -0.0002, 0.0003),
      MakeCamera("cam2", {r * s, 2.0, r * c}, 822.1, 821.5, 640.6, 357.9, -0.047, 0.0093, 0.0002, 0.0001),
  };
  return rig;
}

}  // namespace

const std::vector<std::string>& ExampleRigNames() {
  static const std::vector<std::string> names = {"studio4", "desk2", "mono1", "trio640", "close4", "front3"};
  return names;
}

Rig ExampleRig(std::string_view name) {
  if (name == "studio4") return Studio4();
  if (name == "desk2") return Desk2();
  if (name == "mono1") return Mono1();
  if (name == "trio640") return Trio640();
  if (name == "close4") return Close4();
  if (name == "front3") return Front3();
  throw std::invalid_argument("no example rig '" + std::string(name) +
                              "'; expected studio4, desk2, mono1, trio640, close4 or front3");
}

}  // namespace hanimcap::calib
