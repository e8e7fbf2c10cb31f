#include "calib/rig_calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>

#include "capture/frame_sync.h"
#include "util/option_check.h"

namespace hanimcap::calib {

namespace {

// One instant: the views of several cameras that show the board in one pose.
struct Instant {
  bool floor = false;
  std::vector<int> views;  // indices into the input views, at most one per camera, in time order
};

// The views grouped into instants by capture::GroupFramesByTime, as recording and solving group
// frames; an instant is on the floor when one of its views has a seq in options.floor_seqs.
std::vector<Instant> GroupInstants(const std::vector<BoardView>& views, int num_cameras,
                                   const RigCalibrationOptions& options) {
  std::vector<std::vector<std::pair<int64_t, int64_t>>> times(num_cameras);  // (t_ns, index into views)
  for (size_t v = 0; v < views.size(); ++v) times[views[v].camera].emplace_back(views[v].t_ns, static_cast<int64_t>(v));
  const std::set<uint64_t> floor_seqs(options.floor_seqs.begin(), options.floor_seqs.end());
  std::vector<Instant> instants;
  for (const capture::FrameSet& set : capture::GroupFramesByTime(times, options.sync_tolerance_ns)) {
    Instant instant;
    for (const auto& [camera, v] : set.frames) {
      instant.views.push_back(static_cast<int>(v));
      if (floor_seqs.count(views[v].seq)) instant.floor = true;
    }
    // The bundle adjustment takes an instant's views in time order (at one time by index).
    std::sort(instant.views.begin(), instant.views.end(),
              [&](int a, int b) { return std::make_pair(views[a].t_ns, a) < std::make_pair(views[b].t_ns, b); });
    instants.push_back(std::move(instant));
  }
  return instants;
}

// T_cam_board of one view by IPPE (planar) on the undistorted corners; nullopt when the corners do
// not give a pose in front of the camera.
std::optional<Eigen::Isometry3d> BoardPoseByPnp(const Camera& camera, const BoardView& view) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const BoardCorner& c : view.corners) {
    Eigen::Vector2d xy;
    if (!PixelToNormalized(camera, c.pixel, &xy)) continue;
    object.emplace_back(c.board_point.x(), c.board_point.y(), 0.0);
    image.emplace_back(xy.x(), xy.y());
  }
  if (object.size() < 4) return std::nullopt;
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return std::nullopt;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  for (const cv::Point3d& p : object) {
    if (!((T * Eigen::Vector3d(p.x, p.y, p.z)).z() > 0)) return std::nullopt;
  }
  return T;
}

// A robust mean of poses that should agree: the rotation that is closest (summed angle) to all
// others, and the per-axis median of the translations. One bad PnP (a flipped planar solution)
// among many cannot move either.
Eigen::Isometry3d RobustMeanPose(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<Eigen::Quaterniond> q;
  for (const auto& T : poses) q.emplace_back(T.linear());
  int best = 0;
  double best_sum = INFINITY;
  for (size_t i = 0; i < q.size(); ++i) {
    double sum = 0;
    for (size_t j = 0; j < q.size(); ++j) sum += q[i].angularDistance(q[j]);
    if (sum < best_sum) best_sum = sum, best = static_cast<int>(i);
  }
  Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
  mean.linear() = q[best].toRotationMatrix();
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> t;
    for (const auto& T : poses) t.push_back(T.translation()(axis));
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    mean.translation()(axis) = t[t.size() / 2];
  }
  return mean;
}

// R_world_board of the board lying face up (see the header): board x -> world X, board y -> world
// -Z, board z -> world Y.
Eigen::Matrix3d FloorRotation() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitY();
  return R;
}

// The residual of one corner, r = L^-1 (projected - observed) with cov = L L^T, for a board point
// already in the world frame. Camera pose: q_world_cam (Eigen's x y z w) and its centre in the world.
struct CornerProjection {
  CameraModel model;
  Eigen::Vector2d observed;
  Eigen::Matrix2d sqrt_information;

  template <typename T>
  bool Residual(const T* q_world_cam, const T* centre, const T* intrinsics, const T* distortion,
                const Eigen::Matrix<T, 3, 1>& p_world, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_world_cam);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> c(centre);
    const Eigen::Matrix<T, 3, 1> p_cam = q.conjugate() * (p_world - c);
    T uv[2];
    if (!ProjectPoint(model, intrinsics, distortion, p_cam.data(), uv)) return false;
    const Eigen::Matrix<T, 2, 1> e(uv[0] - T(observed.x()), uv[1] - T(observed.y()));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> r(residual);
    r = sqrt_information.cast<T>() * e;
    return true;
  }
};

// A corner at an instant whose board pose is free: q_world_board, t_world_board.
struct FreeBoardCost : CornerProjection {
  Eigen::Vector3d board_point;
  template <typename T>
  bool operator()(const T* q_world_cam, const T* centre, const T* intrinsics, const T* distortion,
                  const T* q_world_board, const T* t_world_board, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_world_board);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(t_world_board);
    return Residual(q_world_cam, centre, intrinsics, distortion, (q * board_point.cast<T>() + t).eval(), residual);
  }
};

// A corner at a floor instant: the board lies on the floor plane, turned by `floor[0]` about +Y
// and with its centre at (floor[1], 0, floor[2]). `floor_point` = FloorRotation() (p - centre).
struct FloorBoardCost : CornerProjection {
  Eigen::Vector3d floor_point;
  template <typename T>
  bool operator()(const T* q_world_cam, const T* centre, const T* intrinsics, const T* distortion, const T* floor,
                  T* residual) const {
    using std::cos;
    using std::sin;
    const T c = cos(floor[0]), s = sin(floor[0]);
    const Eigen::Matrix<T, 3, 1> p(c * floor_point.x() + s * floor_point.z() + floor[1], T(floor_point.y()),
                                   -s * floor_point.x() + c * floor_point.z() + floor[2]);
    return Residual(q_world_cam, centre, intrinsics, distortion, p, residual);
  }
};

// The parameter blocks of one camera in the bundle adjustment.
struct CameraBlocks {
  std::array<double, 4> q_world_cam;  // x y z w
  std::array<double, 3> centre;
  Camera camera;  // intrinsics.data() and distortion.data() are blocks
};

// The board pose of one instant: free (q, t) or on the floor (yaw, x, z).
struct InstantBlocks {
  int instant = 0;
  bool floor = false;
  std::array<double, 4> q_world_board{};
  std::array<double, 3> t_world_board{};
  std::array<double, 3> floor_pose{};  // yaw about +Y, centre x, centre z
};

std::array<double, 4> QuaternionArray(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return {q.x(), q.y(), q.z(), q.w()};
}

// The pose of a quaternion block (x y z w; normalized, as Ceres leaves it only nearly unit) and a
// translation block.
Eigen::Isometry3d PoseOfBlocks(const std::array<double, 4>& q, const std::array<double, 3>& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.data());
  return T;
}

// T_world_board of a board on the floor (yaw about +Y, centre x, centre z), and back.
Eigen::Isometry3d FloorBoardPose(const std::array<double, 3>& floor_pose, const Eigen::Vector3d& board_centre) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(floor_pose[0], Eigen::Vector3d::UnitY()).toRotationMatrix() * FloorRotation();
  T.translation() = Eigen::Vector3d(floor_pose[1], 0, floor_pose[2]) - T.linear() * board_centre;
  return T;
}
std::array<double, 3> FloorPoseOf(const Eigen::Isometry3d& T_world_board, const Eigen::Vector3d& board_centre) {
  const Eigen::Matrix3d R_yaw = T_world_board.linear() * FloorRotation().transpose();
  const Eigen::Vector3d centre = T_world_board * board_centre;
  return {std::atan2(R_yaw(0, 2), R_yaw(0, 0)), centre.x(), centre.z()};
}

Eigen::Isometry3d BoardPose(const InstantBlocks& b, const Eigen::Vector3d& board_centre) {
  return b.floor ? FloorBoardPose(b.floor_pose, board_centre) : PoseOfBlocks(b.q_world_board, b.t_world_board);
}

std::string JoinNames(const std::vector<Camera>& cameras, const std::vector<int>& indices) {
  std::string s;
  for (int i : indices) s += (s.empty() ? "" : ", ") + cameras[i].name;
  return s;
}

// The index of the world camera, or -1 for the floor world. Checks the input first, so that a bad
// call fails before any work.
int WorldCamera(const std::vector<Camera>& cameras, const std::vector<BoardView>& views,
                const RigCalibrationOptions& options) {
  const int num_cameras = static_cast<int>(cameras.size());
  if (views.empty()) {
    throw std::invalid_argument("CalibrateRig: no board views; record the board in front of the cameras");
  }
  for (const BoardView& v : views) {
    if (v.camera < 0 || v.camera >= num_cameras) {
      throw std::invalid_argument("CalibrateRig: a view (seq " + std::to_string(v.seq) + ") is of camera " +
                                  std::to_string(v.camera) + ", but there are " + std::to_string(num_cameras) +
                                  " cameras");
    }
  }
  if (options.world == "floor") return -1;
  int world_camera = -1;
  for (int i = 0; i < num_cameras; ++i) {
    if (cameras[i].name == options.world) world_camera = i;
  }
  if (world_camera < 0) {
    throw std::invalid_argument("CalibrateRig: world \"" + options.world +
                                "\" is neither \"floor\" nor one of the cameras' names");
  }
  return world_camera;
}

// Every view's board pose by PnP, and the instants of the views that have one.
struct ViewPoses {
  std::vector<std::optional<Eigen::Isometry3d>> T_cam_board;  // per input view
  std::vector<Instant> instants;                              // none empty
  int num_pnp_failures = 0;
};

ViewPoses InitialBoardPoses(const std::vector<Camera>& cameras, const std::vector<BoardView>& views,
                            const RigCalibrationOptions& options) {
  ViewPoses poses;
  for (const BoardView& view : views) {
    poses.T_cam_board.push_back(BoardPoseByPnp(cameras[view.camera], view));
    if (!poses.T_cam_board.back()) ++poses.num_pnp_failures;
  }
  // The views are grouped before the failed ones are dropped, so that the instants do not depend
  // on which views PnP could solve.
  poses.instants = GroupInstants(views, static_cast<int>(cameras.size()), options);
  for (Instant& instant : poses.instants) {
    std::erase_if(instant.views, [&](int v) { return !poses.T_cam_board[v]; });
  }
  std::erase_if(poses.instants, [](const Instant& instant) { return instant.views.empty(); });
  return poses;
}

// The cameras, joined by the instants they share, and its connected components: only the cameras
// of one component can be calibrated together.
struct PoseGraph {
  std::vector<std::vector<int>> shared;      // [a][b]: instants with a view of both a and b
  std::vector<int> usable_views;             // per camera: views with a PnP pose
  std::vector<bool> sees_floor;              // per camera: has a view of a floor instant
  std::vector<int> component;                // per camera: index into components; -1 without usable views
  std::vector<std::vector<int>> components;  // camera indices, ascending
};

PoseGraph BuildPoseGraph(int num_cameras, const std::vector<BoardView>& views, const std::vector<Instant>& instants) {
  PoseGraph g;
  g.shared.assign(num_cameras, std::vector<int>(num_cameras, 0));
  g.usable_views.assign(num_cameras, 0);
  g.sees_floor.assign(num_cameras, false);
  for (const Instant& instant : instants) {
    for (int a : instant.views) {
      ++g.usable_views[views[a].camera];
      if (instant.floor) g.sees_floor[views[a].camera] = true;
      for (int b : instant.views) {
        if (a != b) ++g.shared[views[a].camera][views[b].camera];
      }
    }
  }
  g.component.assign(num_cameras, -1);
  for (int i = 0; i < num_cameras; ++i) {
    if (g.component[i] >= 0 || g.usable_views[i] == 0) continue;
    g.components.emplace_back();
    std::vector<int> stack = {i};
    g.component[i] = static_cast<int>(g.components.size()) - 1;
    while (!stack.empty()) {
      const int a = stack.back();
      stack.pop_back();
      g.components.back().push_back(a);
      for (int b = 0; b < num_cameras; ++b) {
        if (g.shared[a][b] > 0 && g.component[b] < 0) g.component[b] = g.component[i], stack.push_back(b);
      }
    }
    std::sort(g.components.back().begin(), g.components.back().end());
  }
  return g;
}

// The component to calibrate: the world camera's, or the largest one that sees the floor (then
// the one with the most views).
int ChooseComponent(const PoseGraph& g, const std::vector<Instant>& instants, int world_camera,
                    const RigCalibrationOptions& options) {
  if (world_camera < 0) {
    if (std::none_of(instants.begin(), instants.end(), [](const Instant& i) { return i.floor; })) {
      throw std::invalid_argument(
          "CalibrateRig: world = floor, but no usable view has a seq in options.floor_seqs; record the board lying "
          "flat on the floor and list those frames, or use a camera's name as the world");
    }
    auto size_of = [&](int c) {
      int n = 0;
      for (int i : g.components[c]) n += g.usable_views[i];
      return std::make_pair(g.components[c].size(), n);
    };
    int chosen = -1;
    for (int c = 0; c < static_cast<int>(g.components.size()); ++c) {
      const auto& members = g.components[c];
      const bool floor = std::any_of(members.begin(), members.end(), [&](int i) { return g.sees_floor[i]; });
      if (floor && (chosen < 0 || size_of(c) > size_of(chosen))) chosen = c;
    }
    return chosen;
  }
  if (g.usable_views[world_camera] == 0) {
    throw std::invalid_argument("CalibrateRig: the world camera " + options.world + " has no usable board view");
  }
  const int chosen = g.component[world_camera];
  if (g.components[chosen].size() < 2) {
    throw std::invalid_argument("CalibrateRig: the world camera " + options.world +
                                " shares no instant with another camera, so there are no extrinsics to calibrate; "
                                "show the board to it and another camera at once, or use world = floor");
  }
  return chosen;
}

void ReportExcludedCameras(const std::vector<Camera>& cameras, const PoseGraph& g, int chosen,
                           RigCalibrationResult& result) {
  for (int i = 0; i < static_cast<int>(cameras.size()); ++i) {
    if (g.component[i] == chosen) continue;
    result.excluded_cameras.push_back(cameras[i].name);
    result.excluded_reasons.push_back(g.usable_views[i] == 0 ? std::string("no usable board view")
                                                             : "shares no instant with the calibrated cameras (" +
                                                                   JoinNames(cameras, g.components[chosen]) + ")");
    result.warnings.push_back("camera " + cameras[i].name + " left out: " + result.excluded_reasons.back());
  }
}

// T_root_cam of every camera of the rig (identity elsewhere): a maximum spanning tree (by shared
// instants) from the best-connected camera, so that each camera hangs off the pair with the most
// evidence; each edge's relative pose a robust mean over the instants the two cameras share.
std::vector<Eigen::Isometry3d> InitialExtrinsics(const PoseGraph& g, const std::vector<int>& rig_cameras,
                                                 const std::vector<BoardView>& views, const ViewPoses& poses) {
  const auto& shared = g.shared;
  int root = rig_cameras[0];
  auto degree = [&](int i) { return std::accumulate(shared[i].begin(), shared[i].end(), 0); };
  for (int i : rig_cameras) {
    if (degree(i) > degree(root)) root = i;
  }
  std::vector<Eigen::Isometry3d> T_root_cam(shared.size(), Eigen::Isometry3d::Identity());
  std::vector<bool> in_tree(shared.size(), false);
  in_tree[root] = true;
  for (size_t added = 1; added < rig_cameras.size(); ++added) {
    int parent = -1, child = -1;
    for (int a : rig_cameras) {
      for (int b : rig_cameras) {
        if (in_tree[a] && !in_tree[b] && shared[a][b] > 0 && (child < 0 || shared[a][b] > shared[parent][child])) {
          parent = a, child = b;
        }
      }
    }
    std::vector<Eigen::Isometry3d> T_parent_child;
    for (const Instant& instant : poses.instants) {
      int va = -1, vb = -1;
      for (int v : instant.views) {
        if (views[v].camera == parent) va = v;
        if (views[v].camera == child) vb = v;
      }
      if (va >= 0 && vb >= 0) T_parent_child.push_back(*poses.T_cam_board[va] * poses.T_cam_board[vb]->inverse());
    }
    T_root_cam[child] = T_root_cam[parent] * RobustMeanPose(T_parent_child);
    in_tree[child] = true;
  }
  return T_root_cam;
}

// The root camera's T_root_board at an instant, from its view with the most corners.
Eigen::Isometry3d RootFromBoard(const Instant& instant, const std::vector<BoardView>& views, const ViewPoses& poses,
                                const std::vector<Eigen::Isometry3d>& T_root_cam) {
  int best = instant.views[0];
  for (int v : instant.views) {
    if (views[v].corners.size() > views[best].corners.size()) best = v;
  }
  return T_root_cam[views[best].camera] * *poses.T_cam_board[best];
}

// One corner in the bundle adjustment.
struct Observation {
  int camera;
  int board;  // index into Bundle::boards
  const BoardCorner* corner;
};

// The bundle adjustment's parameters, at their initial values, and its observations.
struct Bundle {
  std::vector<int> rig_cameras;       // the calibrated cameras, ascending
  int world_camera = -1;              // held fixed; -1: the floor world
  Eigen::Vector3d board_centre;       // of the grid of black squares, board frame
  std::vector<CameraBlocks> cameras;  // per input camera; only the rig's are used
  std::vector<InstantBlocks> boards;  // in time order
  std::vector<Observation> observations;
};

// The floor instant that fixes the floor world (the first by time); nullptr in a camera's world.
const InstantBlocks* FloorReference(const std::vector<InstantBlocks>& boards) {
  auto it = std::find_if(boards.begin(), boards.end(), [](const InstantBlocks& b) { return b.floor; });
  return it == boards.end() ? nullptr : &*it;
}

// Drops the views of cameras outside the rig from the instants, and picks the instants for the
// bundle adjustment: those that tie cameras together or to the floor (an instant of one camera
// alone only informs its intrinsics, so it counts only when they are refined).
std::vector<InstantBlocks> BundleInstants(std::vector<Instant>& instants, const std::vector<BoardView>& views,
                                          const PoseGraph& g, int chosen, bool floor_world,
                                          const RigCalibrationOptions& options) {
  std::vector<InstantBlocks> boards;
  for (int k = 0; k < static_cast<int>(instants.size()); ++k) {
    Instant& instant = instants[k];
    std::erase_if(instant.views, [&](int v) { return g.component[views[v].camera] != chosen; });
    const bool used = instant.floor ? floor_world && !instant.views.empty()
                                    : instant.views.size() >= (options.refine_intrinsics ? 1u : 2u);
    if (used) boards.push_back({k, instant.floor && floor_world, {}, {}, {}});
  }
  return boards;
}

// T_world_root. The floor world is the first floor instant's board: its centre the origin, its
// axes as in the header (its floor pose is then (0, 0, 0)).
Eigen::Isometry3d WorldFromRoot(const Bundle& bundle, const std::vector<BoardView>& views, const ViewPoses& poses,
                                const std::vector<Eigen::Isometry3d>& T_root_cam) {
  if (bundle.world_camera >= 0) return T_root_cam[bundle.world_camera].inverse();
  const Instant& reference = poses.instants[FloorReference(bundle.boards)->instant];
  return FloorBoardPose({0, 0, 0}, bundle.board_centre) * RootFromBoard(reference, views, poses, T_root_cam).inverse();
}

// The initial camera and board poses in the world, and the observations; throws when no corner ties
// a camera to another or to the floor.
Bundle InitialBundle(const Board& board, const std::vector<Camera>& cameras, const std::vector<BoardView>& views,
                     ViewPoses& poses, const PoseGraph& g, int chosen, int world_camera,
                     const RigCalibrationOptions& options) {
  Bundle bundle;
  bundle.rig_cameras = g.components[chosen];
  bundle.world_camera = world_camera;
  const std::vector<Eigen::Isometry3d> T_root_cam = InitialExtrinsics(g, bundle.rig_cameras, views, poses);
  bundle.board_centre = Eigen::Vector3d(BoardExtent(board).x() / 2, BoardExtent(board).y() / 2, 0);
  bundle.boards = BundleInstants(poses.instants, views, g, chosen, world_camera < 0, options);
  const Eigen::Isometry3d T_world_root = WorldFromRoot(bundle, views, poses, T_root_cam);

  bundle.cameras.resize(cameras.size());
  for (int i : bundle.rig_cameras) {
    const Eigen::Isometry3d T_world_cam = T_world_root * T_root_cam[i];
    bundle.cameras[i].q_world_cam = QuaternionArray(T_world_cam.linear());
    Eigen::Map<Eigen::Vector3d>(bundle.cameras[i].centre.data()) = T_world_cam.translation();
    bundle.cameras[i].camera = cameras[i];
  }
  for (int k = 0; k < static_cast<int>(bundle.boards.size()); ++k) {
    InstantBlocks& b = bundle.boards[k];
    const Instant& instant = poses.instants[b.instant];
    const Eigen::Isometry3d T_world_board = T_world_root * RootFromBoard(instant, views, poses, T_root_cam);
    if (b.floor) {
      b.floor_pose = FloorPoseOf(T_world_board, bundle.board_centre);
    } else {
      b.q_world_board = QuaternionArray(T_world_board.linear());
      Eigen::Map<Eigen::Vector3d>(b.t_world_board.data()) = T_world_board.translation();
    }
    for (int v : instant.views) {
      for (const BoardCorner& corner : views[v].corners) bundle.observations.push_back({views[v].camera, k, &corner});
    }
  }
  if (bundle.observations.empty()) {
    throw std::invalid_argument("CalibrateRig: no instant shows the board to two cameras at once" +
                                std::string(world_camera < 0 ? " or on the floor" : ""));
  }
  return bundle;
}

// One residual per corner, whitened by its covariance, under a Huber loss. The gauge is fixed by
// the world camera's pose or by the reference floor instant's floor pose.
void BuildBundleAdjustment(Bundle& bundle, const RigCalibrationOptions& options, ceres::Problem& problem) {
  ceres::LossFunction* loss = new ceres::HuberLoss(options.huber_sigmas);  // shared; the problem owns it
  for (const Observation& o : bundle.observations) {
    CameraBlocks& cb = bundle.cameras[o.camera];
    InstantBlocks& b = bundle.boards[o.board];
    const Eigen::Matrix2d L = o.corner->cov.llt().matrixL();
    const CornerProjection projection{cb.camera.model, o.corner->pixel, L.inverse()};
    if (b.floor) {
      auto* cost = new FloorBoardCost{projection, FloorRotation() * (o.corner->board_point - bundle.board_centre)};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FloorBoardCost, 2, 4, 3, 4, 5, 3>(cost), loss,
                               cb.q_world_cam.data(), cb.centre.data(), cb.camera.intrinsics.data(),
                               cb.camera.distortion.data(), b.floor_pose.data());
    } else {
      auto* cost = new FreeBoardCost{projection, o.corner->board_point};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FreeBoardCost, 2, 4, 3, 4, 5, 4, 3>(cost), loss,
                               cb.q_world_cam.data(), cb.centre.data(), cb.camera.intrinsics.data(),
                               cb.camera.distortion.data(), b.q_world_board.data(), b.t_world_board.data());
    }
  }
  for (InstantBlocks& b : bundle.boards) {
    if (!b.floor) problem.SetManifold(b.q_world_board.data(), new ceres::EigenQuaternionManifold);
  }
  if (const InstantBlocks* reference = FloorReference(bundle.boards)) {
    problem.SetParameterBlockConstant(reference->floor_pose.data());
  }
  for (int i : bundle.rig_cameras) {
    CameraBlocks& cb = bundle.cameras[i];
    problem.SetManifold(cb.q_world_cam.data(), new ceres::EigenQuaternionManifold);
    if (i == bundle.world_camera) {
      problem.SetParameterBlockConstant(cb.q_world_cam.data());
      problem.SetParameterBlockConstant(cb.centre.data());
    }
    if (!options.refine_intrinsics) {
      problem.SetParameterBlockConstant(cb.camera.intrinsics.data());
      problem.SetParameterBlockConstant(cb.camera.distortion.data());
    } else if (cb.camera.num_distortion() < 5 || !options.fit_k3) {
      // The distortion block always has 5 entries; a model's unused ones stay zero, and k3 stays
      // as given (zero from a calibration without it) unless fit_k3.
      std::vector<int> unused_params;
      for (int k = cb.camera.num_distortion(); k < 5; ++k) unused_params.push_back(k);
      if (cb.camera.num_distortion() == 5) unused_params.push_back(4);
      problem.SetManifold(cb.camera.distortion.data(), new ceres::SubsetManifold(5, unused_params));
    }
  }
}

ceres::Solver::Summary SolveBundleAdjustment(const RigCalibrationOptions& options, ceres::Problem& problem,
                                             RigCalibrationResult& result) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;  // the reduced system is the cameras' (15 each)
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = options.num_threads;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.solver_report = summary.BriefReport();
  result.iterations = static_cast<int>(summary.iterations.size());
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("CalibrateRig: the bundle adjustment failed: " + summary.message);
  }
  if (!result.converged) result.warnings.push_back("bundle adjustment did not converge: " + summary.message);
  return summary;
}

// The covariance of the free camera blocks; nullptr (with a warning) when it is not wanted or
// cannot be computed.
std::unique_ptr<ceres::Covariance> CameraCovariance(const Bundle& bundle, const RigCalibrationOptions& options,
                                                    ceres::Problem& problem, RigCalibrationResult& result) {
  if (!options.compute_covariance) return nullptr;
  ceres::Covariance::Options cov_options;
  cov_options.num_threads = options.num_threads;
  auto covariance = std::make_unique<ceres::Covariance>(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int i : bundle.rig_cameras) {
    const CameraBlocks& cb = bundle.cameras[i];
    // The world camera's pose is held constant, but its intrinsics are refined like the others'.
    if (i != bundle.world_camera) {
      for (const double* p : {cb.q_world_cam.data(), cb.centre.data()}) blocks.emplace_back(p, p);
    }
    if (options.refine_intrinsics) {
      for (const double* p : {cb.camera.intrinsics.data(), cb.camera.distortion.data()}) blocks.emplace_back(p, p);
    }
  }
  if (!covariance->Compute(blocks, &problem)) {
    result.warnings.push_back("the covariance could not be computed (the problem is rank deficient); no std devs");
    return nullptr;
  }
  return covariance;
}

// The solved rig and its figures: residuals per camera and overall, the variance factor, and
// standard deviations from the covariance.
void RigStatistics(const std::vector<BoardView>& views, const std::vector<Instant>& instants, const Bundle& bundle,
                   const RigCalibrationOptions& options, const ceres::Solver::Summary& summary, ceres::Problem& problem,
                   RigCalibrationResult& result) {
  const int num_cameras = static_cast<int>(bundle.cameras.size());
  std::vector<RigCameraStatistics> stats(num_cameras);
  std::vector<double> sum_sq(num_cameras, 0);
  std::vector<RigCamera> solved(num_cameras);
  for (int i : bundle.rig_cameras) {
    solved[i].camera = bundle.cameras[i].camera;
    solved[i].T_world_cam = PoseOfBlocks(bundle.cameras[i].q_world_cam, bundle.cameras[i].centre);
    stats[i].name = solved[i].camera.name;
  }
  std::vector<Eigen::Isometry3d> T_world_board;
  for (const InstantBlocks& b : bundle.boards) T_world_board.push_back(BoardPose(b, bundle.board_centre));
  double chi2 = 0, total_sq = 0;
  for (const Observation& o : bundle.observations) {
    Eigen::Vector2d uv;
    if (!ProjectWorldPoint(solved[o.camera], T_world_board[o.board] * o.corner->board_point, &uv)) {
      throw std::runtime_error("CalibrateRig: a board corner ended behind camera " + solved[o.camera].camera.name +
                               "; the initial poses were wrong (check the board file and the views)");
    }
    const Eigen::Vector2d e = uv - o.corner->pixel;
    chi2 += e.dot(o.corner->cov.inverse() * e);
    sum_sq[o.camera] += e.squaredNorm();
    total_sq += e.squaredNorm();
    ++stats[o.camera].num_corners;
  }
  for (const InstantBlocks& b : bundle.boards) {
    for (int v : instants[b.instant].views) ++stats[views[v].camera].num_views;
  }
  result.num_instants = static_cast<int>(bundle.boards.size());
  result.num_floor_instants = static_cast<int>(
      std::count_if(bundle.boards.begin(), bundle.boards.end(), [](const InstantBlocks& b) { return b.floor; }));
  result.num_corners = static_cast<int>(bundle.observations.size());
  result.rms_px = std::sqrt(total_sq / bundle.observations.size());
  const int dof = 2 * result.num_corners - summary.num_effective_parameters;
  result.variance_factor = dof > 0 ? chi2 / dof : 0;

  const std::unique_ptr<ceres::Covariance> covariance = CameraCovariance(bundle, options, problem, result);
  for (int i : bundle.rig_cameras) {
    RigCameraStatistics& s = stats[i];
    const CameraBlocks& cb = bundle.cameras[i];
    s.rms_px = std::sqrt(sum_sq[i] / std::max(1, s.num_corners));
    solved[i].rms_px = s.rms_px;
    if (i == bundle.world_camera) {
      s.position_std_m = Eigen::Vector3d::Zero();
      s.rotation_std_rad = Eigen::Vector3d::Zero();
    } else if (covariance) {
      Eigen::Matrix3d c_rot, c_pos;
      covariance->GetCovarianceBlockInTangentSpace(cb.q_world_cam.data(), cb.q_world_cam.data(), c_rot.data());
      covariance->GetCovarianceBlock(cb.centre.data(), cb.centre.data(), c_pos.data());
      // The quaternion manifold's tangent is half the rotation angle (Exp(delta) = [cos|d|, sin|d| d/|d|]).
      s.rotation_std_rad = 2 * c_rot.diagonal().cwiseSqrt();
      s.position_std_m = c_pos.diagonal().cwiseSqrt();
    }
    if (options.refine_intrinsics && covariance) {
      Eigen::Matrix4d c_int;
      Eigen::Matrix<double, 5, 5, Eigen::RowMajor> c_dist;
      covariance->GetCovarianceBlock(cb.camera.intrinsics.data(), cb.camera.intrinsics.data(), c_int.data());
      covariance->GetCovarianceBlock(cb.camera.distortion.data(), cb.camera.distortion.data(), c_dist.data());
      std::array<double, 4> int_std;
      std::array<double, 5> dist_std{};
      for (int k = 0; k < 4; ++k) int_std[k] = std::sqrt(c_int(k, k));
      for (int k = 0; k < cb.camera.num_distortion(); ++k) dist_std[k] = std::sqrt(c_dist(k, k));
      solved[i].intrinsics_std = int_std;
      solved[i].distortion_std = dist_std;
    }
    result.rig.cameras.push_back(solved[i]);
    result.cameras.push_back(s);
    result.num_views += s.num_views;
  }
  result.rig.rms_px = result.rms_px;
}

}  // namespace

void RigCalibrationOptions::Check() const {
  util::CheckOption(sync_tolerance_ns >= 0, "RigCalibrationOptions::sync_tolerance_ns", sync_tolerance_ns,
                    "must be at least 0");
  util::CheckOption(huber_sigmas > 0, "RigCalibrationOptions::huber_sigmas", huber_sigmas, "must be positive");
  util::CheckOption(max_iterations >= 0, "RigCalibrationOptions::max_iterations", max_iterations, "must be at least 0");
  util::CheckOption(function_tolerance >= 0, "RigCalibrationOptions::function_tolerance", function_tolerance,
                    "must be at least 0");
  util::CheckOption(parameter_tolerance >= 0, "RigCalibrationOptions::parameter_tolerance", parameter_tolerance,
                    "must be at least 0");
  util::CheckOption(num_threads >= 1, "RigCalibrationOptions::num_threads", num_threads, "must be at least 1");
}

RigCalibrationResult CalibrateRig(const Board& board, const std::vector<Camera>& cameras,
                                  const std::vector<BoardView>& views, const RigCalibrationOptions& options) {
  options.Check();
  const int world_camera = WorldCamera(cameras, views, options);  // -1: the floor
  RigCalibrationResult result;
  ViewPoses poses = InitialBoardPoses(cameras, views, options);
  result.num_pnp_failures = poses.num_pnp_failures;

  const PoseGraph graph = BuildPoseGraph(static_cast<int>(cameras.size()), views, poses.instants);
  const int chosen = ChooseComponent(graph, poses.instants, world_camera, options);
  ReportExcludedCameras(cameras, graph, chosen, result);

  Bundle bundle = InitialBundle(board, cameras, views, poses, graph, chosen, world_camera, options);
  ceres::Problem problem;
  BuildBundleAdjustment(bundle, options, problem);
  const ceres::Solver::Summary summary = SolveBundleAdjustment(options, problem, result);
  RigStatistics(views, poses.instants, bundle, options, summary, problem, result);

  result.rig.created_by = "hanimcap calib::CalibrateRig";
  result.rig.description =
      world_camera < 0
          ? "Calibrated from AprilGrid views. World = the floor board: origin at its centre, +Y up (the board's "
            "face), +X = the board's +x, +Z = the board's -y."
          : "Calibrated from AprilGrid views. World = camera " + options.world + "'s frame.";
  return result;
}

}  // namespace hanimcap::calib
