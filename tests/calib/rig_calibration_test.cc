// Rig calibration on synthetic board views: the A3 board posed in front of studio4's cameras (in
// front of one camera, between two adjacent ones, flat on the floor), its corners projected
// through the true cameras with Gaussian noise of sigma = 0.1 px per axis (the covariance the views
// carry), so that the recovered rig can be compared with the truth.
#include "calib/rig_calibration.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tests/calib/board_pose_util.h"
#include "tests/option_check_util.h"

#include "calib/rig_eval.h"

namespace hanimcap::calib {
namespace {

constexpr double kSigmaPx = 0.1;
constexpr double kDeg = std::numbers::pi / 180;

struct Scene {
  Board board;
  Rig truth;
  std::vector<Camera> cameras;
  std::vector<BoardView> views;
  std::vector<uint64_t> floor_seqs;
};

// The board flat on the floor, face up, its centre at (x, 0, z), turned by yaw about +Y from the
// floor world's axes (board x = world X, board y = world -Z).
Eigen::Isometry3d FloorPose(const Board& board, double x, double z, double yaw) {
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * R0;
  const Eigen::Vector3d board_centre(BoardExtent(board).x() / 2, BoardExtent(board).y() / 2, 0);
  T.translation() = Eigen::Vector3d(x, 0, z) - T.linear() * board_centre;
  return T;
}

// Every camera that sees the whole board face on (less than 75 degrees off its normal) at this
// instant gets a view of all its corners.
void AddInstant(Scene& s, const Eigen::Isometry3d& T_world_board, uint64_t seq, std::mt19937& rng,
                const std::vector<int>& only_cameras = {}) {
  std::normal_distribution<double> noise(0, kSigmaPx);
  const Eigen::Vector3d normal = T_world_board.linear().col(2);
  for (int c = 0; c < static_cast<int>(s.truth.cameras.size()); ++c) {
    if (!only_cameras.empty() && std::find(only_cameras.begin(), only_cameras.end(), c) == only_cameras.end()) continue;
    const RigCamera& cam = s.truth.cameras[c];
    const Eigen::Vector3d to_cam = (cam.T_world_cam.translation() - T_world_board.translation()).normalized();
    if (normal.dot(to_cam) < std::cos(75 * kDeg)) continue;
    BoardView view{c, seq, static_cast<int64_t>(seq) * 33'333'333 + c * 1000, {}};
    bool all_in = true;
    for (int id = s.board.first_id; id < s.board.first_id + NumTags(s.board); ++id) {
      const auto corners = TagCorners(s.board, id);
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector2d uv;
        if (!ProjectWorldPoint(cam, T_world_board * corners[k], &uv) || !IsInImage(cam.camera, uv)) all_in = false;
        uv += Eigen::Vector2d(noise(rng), noise(rng));
        view.corners.push_back({id, k, uv, corners[k], kSigmaPx * kSigmaPx * Eigen::Matrix2d::Identity()});
      }
    }
    if (all_in) s.views.push_back(view);
  }
}

// 16 instants between each pair of adjacent cameras, 4 in front of each camera, 4 on the floor (the
// first at the world's origin, so that the calibrated world is the true one).
Scene MakeScene(int pair_instants = 16, bool cam3_alone = false) {
  Scene s;
  s.board = ReadBoard(std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml");
  s.truth = ReadRig(std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/studio4.yaml");
  for (const RigCamera& c : s.truth.cameras) s.cameras.push_back(c.camera);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  uint64_t seq = 0;
  const int n = static_cast<int>(s.cameras.size());
  auto eye = [&](int c) { return s.truth.cameras[c].T_world_cam.translation(); };
  for (int c = 0; c < n; ++c) {
    const int d = (c + 1) % n;
    for (int k = 0; k < pair_instants; ++k) {
      const Eigen::Vector3d centre(0.4 * u(rng), 1 + 0.3 * u(rng), 0.4 * u(rng));
      const Eigen::Vector3d facing = (eye(c) - centre).normalized() + (eye(d) - centre).normalized() +
                                     0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      AddInstant(s, board_test::FacingPose(s.board, centre, facing, std::numbers::pi * u(rng)), seq++, rng,
                 cam3_alone && (c == 3 || d == 3) ? std::vector<int>{c == 3 ? d : c} : std::vector<int>{});
    }
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d centre(0.4 * u(rng), 1 + 0.3 * u(rng), 0.4 * u(rng));
      const Eigen::Vector3d facing = eye(c) - centre + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      AddInstant(s, board_test::FacingPose(s.board, centre, facing, std::numbers::pi * u(rng)), seq++, rng, {c});
    }
  }
  for (int k = 0; k < 4; ++k) {
    s.floor_seqs.push_back(seq);
    AddInstant(s, k == 0 ? FloorPose(s.board, 0, 0, 0) : FloorPose(s.board, 0.2 * u(rng), 0.2 * u(rng), u(rng)), seq++,
               rng);
  }
  return s;
}

const Scene& Studio4() {
  static const Scene scene = MakeScene();
  return scene;
}

TEST(RigCalibration, RecoversStudio4InTheFloorWorld) {
  const Scene& s = Studio4();
  RigCalibrationOptions options;
  options.floor_seqs = s.floor_seqs;
  const RigCalibrationResult r = CalibrateRig(s.board, s.cameras, s.views, options);
  ASSERT_TRUE(r.converged) << r.solver_report;
  EXPECT_TRUE(r.excluded_cameras.empty());
  ASSERT_EQ(r.rig.cameras.size(), 4u);
  EXPECT_EQ(r.num_floor_instants, 4);
  // The residuals are the rendered noise: rms ~ sigma * sqrt(2) = 0.141 px, variance factor ~ 1.
  // Measured: rms 0.1406 px, variance factor 0.9995.
  EXPECT_NEAR(r.rms_px, kSigmaPx * std::sqrt(2.0), 0.01);
  EXPECT_NEAR(r.variance_factor, 1, 0.05);
  const RigEvaluation eval = EvaluateRig(s.truth, r.rig);
  for (size_t i = 0; i < eval.cameras.size(); ++i) {
    const CameraError& e = eval.cameras[i];
    const RigCameraStatistics& st = r.cameras[i];
    SCOPED_TRACE(e.camera);
    EXPECT_EQ(st.name, e.camera);
    EXPECT_GT(st.num_views, 16);
    // Within 1 mm and 0.02 deg of the truth. Measured: 0.15-0.33 mm, 0.003-0.007 deg.
    EXPECT_LE(e.position_err_mm, 1.0);
    EXPECT_LE(e.rotation_err_deg, 0.02);
    EXPECT_EQ(e.focal_rel_err, 0);  // intrinsics held
    // Within 4 reported sigmas (the error's norm against the norm of the per-axis stds), which match
    // the errors over other seeds. Measured: position std 0.40-0.44 mm, rotation std 0.010 deg.
    ASSERT_TRUE(st.position_std_m && st.rotation_std_rad);
    EXPECT_LE(e.position_err_mm, 4 * 1000 * st.position_std_m->norm());
    EXPECT_LE(e.rotation_err_deg, 4 * st.rotation_std_rad->norm() / kDeg);
    EXPECT_GT(st.position_std_m->norm(), 1e-5);
    // The floor: world +Y seen from the camera, true vs calibrated. Measured: 0.003-0.006 deg.
    const Eigen::Vector3d up_true = s.truth.cameras[i].T_world_cam.linear().transpose() * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d up_est = r.rig.cameras[i].T_world_cam.linear().transpose() * Eigen::Vector3d::UnitY();
    EXPECT_LE(std::acos(std::min(1.0, up_true.dot(up_est))) / kDeg, 0.1);
    EXPECT_NEAR(*r.rig.cameras[i].rms_px, st.rms_px, 0);
  }
}

TEST(RigCalibration, WorldIsACamera) {
  const Scene& s = Studio4();
  RigCalibrationOptions options;
  options.world = "cam1";
  const RigCalibrationResult r = CalibrateRig(s.board, s.cameras, s.views, options);
  ASSERT_EQ(r.rig.cameras.size(), 4u);
  EXPECT_TRUE(r.rig.cameras[1].T_world_cam.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(*r.cameras[1].position_std_m, Eigen::Vector3d::Zero());
  // The truth in cam1's frame.
  Rig truth = s.truth;
  const Eigen::Isometry3d T_cam1_world = s.truth.cameras[1].T_world_cam.inverse();
  for (RigCamera& c : truth.cameras) c.T_world_cam = T_cam1_world * c.T_world_cam;
  for (const CameraError& e : EvaluateRig(truth, r.rig).cameras) {
    SCOPED_TRACE(e.camera);
    // Measured: up to 0.28 mm, 0.006 deg (cam3, two edges from cam1).
    EXPECT_LE(e.position_err_mm, 1.0);
    EXPECT_LE(e.rotation_err_deg, 0.02);
  }
}

TEST(RigCalibration, ReportsACameraThatSharesNoInstant) {
  const Scene s = MakeScene(6, /*cam3_alone=*/true);
  RigCalibrationOptions options;
  options.floor_seqs = s.floor_seqs;
  // The floor instants are seen by every camera at once, so they would tie cam3 in; leave them to
  // cam0-cam2.
  std::vector<BoardView> views = s.views;
  std::erase_if(views, [&](const BoardView& v) { return v.camera == 3 && v.seq >= s.floor_seqs.front(); });
  const RigCalibrationResult r = CalibrateRig(s.board, s.cameras, views, options);
  ASSERT_EQ(r.excluded_cameras, std::vector<std::string>{"cam3"});
  EXPECT_EQ(r.excluded_reasons[0], "shares no instant with the calibrated cameras (cam0, cam1, cam2)");
  ASSERT_EQ(r.rig.cameras.size(), 3u);
  EXPECT_EQ(r.rig.cameras[2].camera.name, "cam2");
  EXPECT_FALSE(r.warnings.empty());
}

TEST(RigCalibration, RefinesPerturbedIntrinsics) {
  const Scene& s = Studio4();
  RigCalibrationOptions options;
  options.floor_seqs = s.floor_seqs;
  options.refine_intrinsics = true;
  std::vector<Camera> start = s.cameras;
  for (Camera& c : start) {
    c.intrinsics[0] *= 1.01;
    c.intrinsics[1] *= 0.99;
    c.intrinsics[2] += 4;
    c.intrinsics[3] -= 3;
    c.distortion[0] += 0.01;
  }
  const RigCalibrationResult r = CalibrateRig(s.board, start, s.views, options);
  ASSERT_TRUE(r.converged) << r.solver_report;
  const RigEvaluation eval = EvaluateRig(s.truth, r.rig);
  for (size_t i = 0; i < eval.cameras.size(); ++i) {
    const CameraError& e = eval.cameras[i];
    const RigCamera& c = r.rig.cameras[i];
    SCOPED_TRACE(e.camera);
    ASSERT_TRUE(c.intrinsics_std && c.distortion_std);
    // Within 4 reported sigmas per parameter. Measured: fx std 0.21-0.24 px, cx std 0.45-0.49 px,
    // k1 error 0.7-1.9 of its std (0.002-0.004).
    for (int k = 0; k < 4; ++k) {
      EXPECT_LE(std::abs(c.camera.intrinsics[k] - s.cameras[i].intrinsics[k]), 4 * (*c.intrinsics_std)[k]) << k;
    }
    EXPECT_LE(std::abs(c.camera.distortion[0] - s.cameras[i].distortion[0]), 4 * (*c.distortion_std)[0]);
    // k3 is held without fit_k3 (the default), as intrinsic calibration holds it.
    EXPECT_EQ(c.camera.distortion[4], start[i].distortion[4]);
    EXPECT_EQ((*c.distortion_std)[4], 0);
    // From 1 %, 5 px and 0.01 in k1 off. Measured: focal 5e-5-5.5e-4, principal point 0.25-0.53 px,
    // position 0.59-1.26 mm, rotation 0.014-0.041 deg: here the extrinsics share the views'
    // information with the intrinsics, hence looser than with the intrinsics held.
    EXPECT_LE(e.focal_rel_err, 1e-3);
    EXPECT_LE(e.principal_point_err_px, 1.0);
    EXPECT_LE(e.position_err_mm, 2.0);
    EXPECT_LE(e.rotation_err_deg, 0.05);
  }
}

// The world camera's pose is fixed, its intrinsics are not: their std devs come from the
// covariance like the others', not from another camera's blocks.
TEST(RigCalibration, WorldCameraIntrinsicsGetTheirOwnStdDevs) {
  const Scene& s = Studio4();
  RigCalibrationOptions options;
  options.world = "cam1";
  options.refine_intrinsics = true;
  const RigCalibrationResult r = CalibrateRig(s.board, s.cameras, s.views, options);
  ASSERT_TRUE(r.converged) << r.solver_report;
  for (size_t i = 0; i < r.rig.cameras.size(); ++i) {
    const RigCamera& c = r.rig.cameras[i];
    SCOPED_TRACE(c.camera.name);
    ASSERT_TRUE(c.intrinsics_std);
    for (int k = 0; k < 4; ++k) {
      EXPECT_GT((*c.intrinsics_std)[k], 0) << k;
      EXPECT_LE(std::abs(c.camera.intrinsics[k] - s.cameras[i].intrinsics[k]), 4 * (*c.intrinsics_std)[k]) << k;
    }
  }
  EXPECT_NE((*r.rig.cameras[1].intrinsics_std)[0], (*r.rig.cameras[0].intrinsics_std)[0]);
}

TEST(RigCalibration, DegenerateInputFailsClearly) {
  const Scene& s = Studio4();
  auto message = [&](const std::vector<Camera>& cameras, const std::vector<BoardView>& views,
                     const RigCalibrationOptions& options) {
    try {
      CalibrateRig(s.board, cameras, views, options);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  RigCalibrationOptions floor;
  floor.floor_seqs = s.floor_seqs;
  EXPECT_EQ(message(s.cameras, {}, floor), "CalibrateRig: no board views; record the board in front of the cameras");

  // One camera, its own frame the world: nothing to calibrate.
  std::vector<BoardView> cam0;
  for (const BoardView& v : s.views) {
    if (v.camera == 0) cam0.push_back(v);
  }
  RigCalibrationOptions cam0_world;
  cam0_world.world = "cam0";
  EXPECT_EQ(message({s.cameras[0]}, cam0, cam0_world),
            "CalibrateRig: the world camera cam0 shares no instant with another camera, so there are no extrinsics "
            "to calibrate; show the board to it and another camera at once, or use world = floor");
  // The floor world without floor views.
  EXPECT_EQ(message({s.cameras[0]}, cam0, {}),
            "CalibrateRig: world = floor, but no usable view has a seq in options.floor_seqs; record the board lying "
            "flat on the floor and list those frames, or use a camera's name as the world");
  RigCalibrationOptions unknown;
  unknown.world = "cam9";
  EXPECT_EQ(message(s.cameras, s.views, unknown),
            "CalibrateRig: world \"cam9\" is neither \"floor\" nor one of the cameras' names");
  EXPECT_EQ(message({s.cameras[0]}, s.views, floor),
            "CalibrateRig: a view (seq 0) is of camera 1, but there are 1 cameras");

  // With the floor, one camera alone is a rig: its pose in the floor world, from its 4 floor
  // views alone. Measured: 0.97 mm, 0.033 deg.
  const RigCalibrationResult one = CalibrateRig(s.board, {s.cameras[0]}, cam0, floor);
  ASSERT_EQ(one.rig.cameras.size(), 1u);
  Rig truth0;
  truth0.cameras = {s.truth.cameras[0]};
  EXPECT_LE(EvaluateRig(truth0, one.rig).cameras[0].position_err_mm, 2.0);
}

TEST(RigCalibrationOptions, CheckNamesTheFieldTheValueAndTheRule) {
  using Options = RigCalibrationOptions;
  using test_util::CheckMessageWith;
  EXPECT_NO_THROW(Options{}.Check());
  // Zero tolerance: only views at the very same time are one instant.
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.sync_tolerance_ns = 0; }), "");
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.sync_tolerance_ns = -1; }),
            "RigCalibrationOptions::sync_tolerance_ns = -1: must be at least 0");
  // A Huber loss needs a positive threshold.
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.huber_sigmas = 0; }),
            "RigCalibrationOptions::huber_sigmas = 0: must be positive");
  // Ceres' own limits on its settings.
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.max_iterations = -5; }),
            "RigCalibrationOptions::max_iterations = -5: must be at least 0");
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.function_tolerance = -1e-12; }),
            "RigCalibrationOptions::function_tolerance = -1e-12: must be at least 0");
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.parameter_tolerance = std::nan(""); }),
            "RigCalibrationOptions::parameter_tolerance = nan: must be at least 0");
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.num_threads = 0; }),
            "RigCalibrationOptions::num_threads = 0: must be at least 1");
}

TEST(RigCalibrationOptions, CalibrateRigChecksThemBeforeTheViews) {
  const Scene& s = Studio4();
  RigCalibrationOptions options;
  options.num_threads = 0;
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { CalibrateRig(s.board, s.cameras, {}, options); }),
            "RigCalibrationOptions::num_threads = 0: must be at least 1");
}

}  // namespace
}  // namespace hanimcap::calib
