#include "solve/subject_calibration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Eigenvalues>

#include "hanim/markers.h"
#include "solve/joint_limits.h"
#include "solve/residual_terms.h"

namespace hanimcap::solve {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr char kWhere[] = "CalibrateSubject";

// One tag's rest placement as a function of the segment scales and its mount correction: PlaceTags'
// rule (site + scale * offset + standoff * normal, axes TagAxes(normal, rotation)) on hanim::Body's
// scaling (a segment's scale moves its children's centres and its sites away from its joint's
// centre), from the unscaled skeleton. Body's vertical shift is left out: it moves every rest point
// alike, which the root translation absorbs; CalibrateSubject moves the poses and the result by it.
// The correction turns the tag about its own centre (rotation vector), then moves it, in rest
// coordinates.
struct TagModel {
  const hanim::Skeleton* skeleton = nullptr;
  int joint = 0;                                       // the segment that carries the tag
  std::vector<int> site_chain;                         // root .. the joint of the segment that holds the site
  Eigen::Vector3d site = Eigen::Vector3d::Zero();      // unscaled rest position
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    // the mount's offset: stretches with `joint`'s scale
  Eigen::Vector3d standoff = Eigen::Vector3d::Zero();  // standoff * unit normal
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // nominal tag axes in rest coordinates

  // The joints whose scales move the tag.
  std::vector<int> ScaledJoints() const {
    std::vector<int> out = skeleton->ChainTo(joint);
    out.insert(out.end(), site_chain.begin(), site_chain.end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // The tag centre at rest (before the mount correction's translation). `scale(j)`: joint j's scale.
  template <typename T, typename Scale>
  hanim::Vec3<T> Centre(const Scale& scale) const {
    const auto& joints = skeleton->joints();
    hanim::Vec3<T> c = joints[site_chain[0]].center.template cast<T>();
    for (size_t i = 1; i < site_chain.size(); ++i) {
      c += scale(site_chain[i - 1]) *
           (joints[site_chain[i]].center - joints[site_chain[i - 1]].center).template cast<T>();
    }
    const int s = site_chain.back();
    return c + scale(s) * (site - joints[s].center).template cast<T>() + scale(joint) * offset.template cast<T>() +
           standoff.template cast<T>();
  }
};

// One sighting in the joint problem: 8 residuals, the 4 corners' whitened reprojection errors. Its
// parameter blocks, in order: the frame's root translation (3); the quaternion (Eigen's order) of each
// joint from the root to the tag's segment (4 each); the scale of each of `scaled` (1 each); the
// tag's mount correction (6: rotation vector, translation); with a time offset, its camera's (1), by
// which each corner moves along its (fixed) velocity.
struct SightingResidual {
  TagModel tag;
  std::vector<int> chain;
  std::vector<int> scaled;
  std::array<Eigen::Vector3d, 4> corners;  // in the tag frame
  const calib::Camera* camera = nullptr;
  Eigen::Matrix3d R_cam_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_world = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector2d, 4> observed;
  std::array<Eigen::Matrix2d, 4> whitening;
  bool timed = false;
  std::array<Eigen::Vector3d, 4> velocity;  // world, m/s

  template <typename T>
  bool Project(T const* const* p, T uv[4][2]) const {
    const size_t first_scale = 1 + chain.size();
    const auto scale = [&](int joint) -> T {
      return p[first_scale + (std::lower_bound(scaled.begin(), scaled.end(), joint) - scaled.begin())][0];
    };
    const T* mount = p[first_scale + scaled.size()];
    const hanim::Vec3<T> centre = tag.Centre<T>(scale) + hanim::Vec3<T>(mount[3], mount[4], mount[5]);

    // hanim::SegmentTransforms' recursion along the chain, on the scaled centres.
    const auto& joints = tag.skeleton->joints();
    hanim::RigidT<T> world{Eigen::Quaternion<T>::Identity(), Eigen::Map<const hanim::Vec3<T>>(p[0])};
    hanim::Vec3<T> c = joints[chain[0]].center.template cast<T>();
    for (size_t i = 0; i < chain.size(); ++i) {
      if (i > 0) c += scale(chain[i - 1]) * (joints[chain[i]].center - joints[chain[i - 1]].center).template cast<T>();
      const Eigen::Quaternion<T> q(Eigen::Map<const Eigen::Quaternion<T>>(p[1 + i]));
      world = world * hanim::RigidT<T>{q, c - q * c};
    }

    T intrinsics[4], distortion[5];
    for (int i = 0; i < 4; ++i) intrinsics[i] = T(camera->intrinsics[i]);
    for (int i = 0; i < 5; ++i) distortion[i] = T(camera->distortion[i]);
    const Eigen::Matrix<T, 3, 3> R_cw = R_cam_world.template cast<T>();
    const hanim::Vec3<T> t_cw = t_cam_world.template cast<T>();
    for (int k = 0; k < 4; ++k) {
      const hanim::Vec3<T> a = (tag.axes * corners[k]).template cast<T>();
      hanim::Vec3<T> turned;
      ceres::AngleAxisRotatePoint(mount, a.data(), turned.data());
      hanim::Vec3<T> world_point = world * (centre + turned);
      if (timed) world_point += p[first_scale + scaled.size() + 1][0] * velocity[k].template cast<T>();
      const hanim::Vec3<T> pc = R_cw * world_point + t_cw;
      if (!calib::ProjectPoint(camera->model, intrinsics, distortion, pc.data(), uv[k])) return false;
    }
    return true;
  }

  template <typename T>
  bool operator()(T const* const* p, T* residuals) const {
    T uv[4][2];
    if (!Project(p, uv)) return false;
    for (int k = 0; k < 4; ++k) {
      const T ex = uv[k][0] - T(observed[k].x()), ey = uv[k][1] - T(observed[k].y());
      residuals[2 * k] = T(whitening[k](0, 0)) * ex + T(whitening[k](0, 1)) * ey;
      residuals[2 * k + 1] = T(whitening[k](1, 0)) * ex + T(whitening[k](1, 1)) * ey;
    }
    return true;
  }

  // Sum of squared pixel errors over the 4 corners; false behind the camera.
  bool SquaredError(const std::vector<double*>& blocks, double* sum_sq) const {
    double uv[4][2];
    if (!Project(blocks.data(), uv)) return false;
    *sum_sq = 0;
    for (int k = 0; k < 4; ++k) *sum_sq += (Eigen::Vector2d(uv[k][0], uv[k][1]) - observed[k]).squaredNorm();
    return true;
  }
};

// A sighting has 20-40 parameters; derivatives 4 at a time measured fastest (0.6-0.9 s of Jacobians
// for 30 frames against 1.0 s at 8 and 1.7 s at 20: short Jets stay in registers).
using SightingCostFunction = ceres::DynamicAutoDiffCostFunction<SightingResidual, 4>;

// A scalar's prior: (x - centre) / sigma.
struct ScalarPriorCost {
  double centre = 0;
  double sigma = 0;

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = (x[0] - T(centre)) / T(sigma);
    return true;
  }
};

// The mount correction's prior toward none: the rotation's angle and the translation, in sigmas.
struct MountPriorCost {
  double rotation_sigma = 0;
  double position_sigma = 0;

  template <typename T>
  bool operator()(const T* mount, T* residuals) const {
    for (int i = 0; i < 3; ++i) residuals[i] = mount[i] / T(rotation_sigma);
    for (int i = 3; i < 6; ++i) residuals[i] = mount[i] / T(position_sigma);
    return true;
  }
};

void CheckOptions(const SubjectCalibrationOptions& o) {
  if (!(o.scale_sigma > 0) || !(o.mount_position_sigma_m > 0) || !(o.mount_rotation_sigma_rad > 0) ||
      !(o.time_offset_sigma_s > 0) || !(o.min_corner_sigma_px > 0) || !(o.huber_sigmas > 0)) {
    throw std::invalid_argument("SubjectCalibrationOptions: every sigma and huber_sigmas must be positive");
  }
  if (o.max_frames < 5) {
    throw std::invalid_argument("SubjectCalibrationOptions: max_frames is " + std::to_string(o.max_frames) +
                                "; the calibration needs at least 5 frames");
  }
}

// Up to `max_frames` of the frames with at least `min_sightings` sightings, spread evenly.
// The shortest side of a sighting's quad, px.
double ShortestSide(const TagSighting& s) {
  double side = (s.corners[0] - s.corners[3]).norm();
  for (int k = 0; k < 3; ++k) side = std::min(side, (s.corners[k + 1] - s.corners[k]).norm());
  return side;
}

std::vector<int> ChooseFrames(const std::vector<FrameObservations>& frames, const SubjectCalibrationOptions& o) {
  std::vector<int> usable;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (static_cast<int>(frames[i].sightings.size()) >= o.min_sightings) usable.push_back(static_cast<int>(i));
  }
  if (usable.size() < 5) {
    throw std::runtime_error(std::string(kWhere) + ": only " + std::to_string(usable.size()) + " of " +
                             std::to_string(frames.size()) + " frames have " + std::to_string(o.min_sightings) +
                             " or more tag sightings; it needs at least 5 (better 30 or more): record the subject "
                             "moving every joint in view of the cameras, or lower min_sightings");
  }
  const int n = static_cast<int>(usable.size());
  const int m = std::min(n, o.max_frames);
  std::vector<int> chosen(m);
  for (int k = 0; k < m; ++k)
    chosen[k] = usable[static_cast<int>(std::lround(static_cast<double>(k) * (n - 1) / (m - 1)))];
  return chosen;
}

// The covariance of the shared blocks (`shared`: scales, mount corrections, time offsets) at the
// solution, marginalised over the poses (`frames[f]`: frame f's blocks). No residual touches two
// frames' poses, so they are eliminated from the normal equations J^T J frame by frame (the Schur
// complement) and only the shared part is inverted: ceres::Covariance's sparse QR of the whole
// Jacobian took 1.0 s for 30 frames and 3.4 s for 60. The Jacobian is the robust-loss-corrected one,
// as Ceres' covariance has it. Sets (*offsets)[k] to the row of shared[k]; returns an empty matrix
// when the normal equations are (numerically) singular.
Eigen::MatrixXd SharedCovariance(ceres::Problem& problem, const std::vector<std::vector<double*>>& frames,
                                 const std::vector<double*>& shared, int num_threads, std::vector<int>* offsets) {
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.num_threads = num_threads;
  std::vector<int> frame_start;
  int col = 0;
  for (const std::vector<double*>& blocks : frames) {
    frame_start.push_back(col);
    for (double* b : blocks) {
      evaluate.parameter_blocks.push_back(b);
      col += problem.ParameterBlockTangentSize(b);
    }
  }
  const int shared_start = col;
  frame_start.push_back(col);
  offsets->clear();
  for (double* b : shared) {
    offsets->push_back(col - shared_start);
    evaluate.parameter_blocks.push_back(b);
    col += problem.ParameterBlockTangentSize(b);
  }
  const int ns = col - shared_start;
  ceres::CRSMatrix J;
  if (!problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &J) || J.num_cols != col) return {};

  const size_t num_frames = frames.size();
  std::vector<Eigen::MatrixXd> H_ff(num_frames), H_fs(num_frames);
  for (size_t f = 0; f < num_frames; ++f) {
    const int nf = frame_start[f + 1] - frame_start[f];
    H_ff[f] = Eigen::MatrixXd::Zero(nf, nf);
    H_fs[f] = Eigen::MatrixXd::Zero(nf, ns);
  }
  Eigen::MatrixXd H_ss = Eigen::MatrixXd::Zero(ns, ns);
  std::vector<std::pair<int, double>> in_frame, in_shared;
  for (int r = 0; r < J.num_rows; ++r) {
    in_frame.clear();
    in_shared.clear();
    size_t f = 0;
    for (int k = J.rows[r]; k < J.rows[r + 1]; ++k) {
      const int c = J.cols[k];
      if (c >= shared_start) {
        in_shared.emplace_back(c - shared_start, J.values[k]);
      } else {
        f = std::upper_bound(frame_start.begin(), frame_start.end(), c) - frame_start.begin() - 1;
        in_frame.emplace_back(c - frame_start[f], J.values[k]);
      }
    }
    for (const auto& [a, va] : in_frame) {
      for (const auto& [b, vb] : in_frame) H_ff[f](a, b) += va * vb;
      for (const auto& [b, vb] : in_shared) H_fs[f](a, b) += va * vb;
    }
    for (const auto& [a, va] : in_shared) {
      for (const auto& [b, vb] : in_shared) H_ss(a, b) += va * vb;
    }
  }
  const auto regular = [](const Eigen::LDLT<Eigen::MatrixXd>& ldlt) {
    const Eigen::VectorXd d = ldlt.vectorD();
    return ldlt.info() == Eigen::Success && d.size() > 0 && d.minCoeff() > 1e-12 * d.maxCoeff();
  };
  for (size_t f = 0; f < num_frames; ++f) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_ff[f]);
    if (!regular(ldlt)) return {};
    H_ss -= H_fs[f].transpose() * ldlt.solve(H_fs[f]);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_ss);
  if (!regular(ldlt)) return {};
  return ldlt.solve(Eigen::MatrixXd::Identity(ns, ns));
}

}  // namespace

SubjectCalibration CalibrateSubject(const hanim::Subject& nominal, const calib::Rig& rig,
                                    const std::vector<FrameObservations>& frames, const std::vector<hanim::Pose>& poses,
                                    const SubjectCalibrationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckOptions(options);
  if (frames.size() != poses.size()) {
    throw std::invalid_argument(std::string(kWhere) + ": " + std::to_string(frames.size()) + " frames but " +
                                std::to_string(poses.size()) + " poses; pass one pose per frame");
  }
  const hanim::Body nominal_body = hanim::MakeBody(nominal);
  const hanim::Skeleton& skeleton = nominal_body.skeleton();
  const int n = skeleton.num_joints();
  const int num_cameras = static_cast<int>(rig.cameras.size());
  const std::vector<hanim::PlacedTag> placed = hanim::PlaceTags(nominal_body, nominal.markers);
  const int num_tags = static_cast<int>(placed.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    if (static_cast<int>(poses[i].rotations.size()) != n) {
      throw std::invalid_argument(std::string(kWhere) + ": pose " + std::to_string(i) + " has " +
                                  std::to_string(poses[i].rotations.size()) + " rotations, the subject's skeleton " +
                                  std::to_string(n) + " joints");
    }
    for (const TagSighting& s : frames[i].sightings) {
      if (s.tag < 0 || s.tag >= num_tags || s.camera < 0 || s.camera >= num_cameras) {
        throw std::out_of_range(std::string(kWhere) + ": frame " + std::to_string(frames[i].frame) +
                                " has a sighting of tag " + std::to_string(s.tag) + " in camera " +
                                std::to_string(s.camera) + "; the subject has " + std::to_string(num_tags) +
                                " tags and the rig " + std::to_string(num_cameras) + " cameras");
      }
    }
  }
  const std::vector<int> chosen = ChooseFrames(frames, options);

  std::vector<TagModel> tag_models(num_tags);
  for (int t = 0; t < num_tags; ++t) {
    const hanim::TagMount& mount = nominal.markers.tags[t];
    const int site = skeleton.SiteIndex(mount.site);
    TagModel& m = tag_models[t];
    m.skeleton = &skeleton;
    m.joint = placed[t].joint;
    m.site_chain = skeleton.ChainTo(skeleton.sites()[site].joint);
    m.site = skeleton.sites()[site].translation;
    m.offset = mount.offset;
    m.standoff = mount.standoff * mount.normal.normalized();
    m.axes = placed[t].T_rest_tag.rotation.toRotationMatrix();
  }
  // The given poses are of MakeBody(nominal), shifted vertically at rest; the model is not.
  const Eigen::Vector3d nominal_shift = nominal_body.center(0) - skeleton.joints()[0].center;

  // Which scales the sightings can tell (SubjectCalibrationOptions::min_scale_frames).
  std::vector<int> frames_telling(n, 0);
  for (int i : chosen) {
    std::vector<int> tags_on(n, 0);  // seen tags riding on each segment in this frame
    for (const TagSighting& s : frames[i].sightings)
      if (ShortestSide(s) >= options.min_tag_side_px) ++tags_on[placed[s.tag].joint];
    std::vector<int> subtree = tags_on;  // seen tags on each segment and every segment below it
    for (int j = n - 1; j > 0; --j) subtree[skeleton.joints()[j].parent] += subtree[j];
    for (int j = 0; j < n; ++j) {
      // A child's centre shows where tags below it and tags elsewhere meet.
      bool tells = skeleton.Children(j).empty() && tags_on[j] >= 2;
      for (int c : skeleton.Children(j)) tells = tells || (subtree[c] > 0 && subtree[0] - subtree[c] > 0);
      frames_telling[j] += tells;
    }
  }
  std::vector<bool> observable(n);
  for (int j = 0; j < n; ++j) observable[j] = frames_telling[j] >= options.min_scale_frames;

  // The parameter blocks; a scale, mount or time offset enters the problem only where a sighting uses it.
  struct FrameBlocks {
    Eigen::Vector3d translation;
    std::vector<Eigen::Vector4d> q;
    std::vector<bool> free;
  };
  std::vector<FrameBlocks> blocks(chosen.size());
  std::vector<double> scales = nominal_body.segment_scales();
  std::vector<std::array<double, 6>> mounts(num_tags, std::array<double, 6>{});
  std::vector<double> time_offsets(num_cameras, 0.0);
  std::vector<bool> scale_used(n, false), tag_seen(num_tags, false), camera_timed(num_cameras, false);

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  // As in the pose solver: Huber on a sighting's squared norm over its 4 corners.
  ceres::HuberLoss huber(2.0 * options.huber_sigmas);
  const PoseSolverOptions pose_defaults;

  const int sacroiliac = skeleton.JointIndex("sacroiliac");
  const bool root_carries_tags =
      std::any_of(placed.begin(), placed.end(), [](const hanim::PlacedTag& t) { return t.joint == 0; });
  std::vector<const SightingResidual*> residuals;
  std::vector<std::vector<double*>> residual_blocks;
  std::vector<hanim::Rigid> world_prev, world_next;
  for (size_t f = 0; f < chosen.size(); ++f) {
    const int i = chosen[f];
    const FrameObservations& frame = frames[i];
    FrameBlocks& b = blocks[f];
    b.translation = poses[i].root_translation + nominal_shift;
    b.q.resize(n);
    for (int j = 0; j < n; ++j) b.q[j] = poses[i].rotations[j].normalized().coeffs();
    b.free.assign(n, false);

    double dt = 0;
    if (options.estimate_time_offsets) {
      // The corners' velocities from the neighbouring frames' poses (one-sided at the ends).
      const int prev = std::max(i - 1, 0), next = std::min(i + 1, static_cast<int>(frames.size()) - 1);
      dt = 1e-9 * static_cast<double>(frames[next].t_ns - frames[prev].t_ns);
      if (!(dt > 0)) {
        throw std::invalid_argument(std::string(kWhere) + ": frames " + std::to_string(frames[prev].frame) + " and " +
                                    std::to_string(frames[next].frame) +
                                    " have t_ns in the wrong order; time offsets need consecutive instants in order");
      }
      hanim::SegmentTransforms(nominal_body, poses[prev], &world_prev);
      hanim::SegmentTransforms(nominal_body, poses[next], &world_next);
    }

    for (const TagSighting& s : frame.sightings) {
      if (ShortestSide(s) < options.min_tag_side_px) continue;
      auto* r = new SightingResidual;
      r->tag = tag_models[s.tag];
      r->chain = skeleton.ChainTo(placed[s.tag].joint);
      r->scaled = r->tag.ScaledJoints();
      r->corners = hanim::TagCornersInTagFrame(placed[s.tag].size);
      r->camera = &rig.cameras[s.camera].camera;
      const Eigen::Isometry3d T_cam_world = rig.cameras[s.camera].T_world_cam.inverse();
      r->R_cam_world = T_cam_world.rotation();
      r->t_cam_world = T_cam_world.translation();
      r->observed = s.corners;
      for (int k = 0; k < 4; ++k) {
        r->whitening[k] = CornerWhitening(s.corner_cov[k], options.min_corner_sigma_px, kWhere, s.camera, s.tag);
      }
      r->timed = options.estimate_time_offsets && s.camera > 0;
      if (r->timed) {
        const auto before = hanim::TagCornersInWorld(placed[s.tag], world_prev);
        const auto after = hanim::TagCornersInWorld(placed[s.tag], world_next);
        for (int k = 0; k < 4; ++k) r->velocity[k] = (after[k] - before[k]) / dt;
      }

      std::vector<double*> rb{b.translation.data()};
      for (int j : r->chain) {
        rb.push_back(b.q[j].data());
        b.free[j] = true;
      }
      for (int j : r->scaled) {
        rb.push_back(&scales[j]);
        scale_used[j] = true;
      }
      rb.push_back(mounts[s.tag].data());
      tag_seen[s.tag] = true;
      if (r->timed) {
        rb.push_back(&time_offsets[s.camera]);
        camera_timed[s.camera] = true;
      }

      auto* cost = new SightingCostFunction(r);
      cost->AddParameterBlock(3);
      for (size_t k = 0; k < r->chain.size(); ++k) cost->AddParameterBlock(4);
      for (size_t k = 0; k < r->scaled.size(); ++k) cost->AddParameterBlock(1);
      cost->AddParameterBlock(6);
      if (r->timed) cost->AddParameterBlock(1);
      cost->SetNumResiduals(8);
      problem.AddResidualBlock(cost, &huber, rb);
      residuals.push_back(r);
      residual_blocks.push_back(std::move(rb));
    }

    // Per frame what the pose solver has: the quaternion manifold, soft joint limits, the sacroiliac
    // gauge (see pose_solver.cc), and a weak prior toward the given pose, which holds what this
    // frame's tags leave open (an upper arm's twist when only its forearm is seen).
    for (int j = 0; j < n; ++j) {
      if (!b.free[j]) continue;
      problem.SetManifold(b.q[j].data(), &quaternion_manifold);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
              poses[i].rotations[j].normalized().conjugate(), pose_defaults.prior_rotation_sigma_rad}),
          nullptr, b.q[j].data());
    }
    for (const JointLimit& limit : DefaultJointLimits(skeleton)) {
      if (!b.free[limit.joint]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<JointLimitCost, 3, 4>(
                                   new JointLimitCost{limit, pose_defaults.joint_limit_sigma_rad}),
                               nullptr, b.q[limit.joint].data());
    }
    if (sacroiliac >= 0 && b.free[sacroiliac] && !root_carries_tags) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
                                   Eigen::Quaterniond::Identity(), pose_defaults.prior_rotation_sigma_rad}),
                               nullptr, b.q[sacroiliac].data());
    }
  }

  const std::vector<double>& nominal_scales = nominal_body.segment_scales();
  for (int j = 0; j < n; ++j) {
    if (!scale_used[j]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPriorCost, 1, 1>(
                                 new ScalarPriorCost{nominal_scales[j], options.scale_sigma * nominal_scales[j]}),
                             nullptr, &scales[j]);
    if (!options.estimate_scales || !observable[j]) problem.SetParameterBlockConstant(&scales[j]);
  }
  for (int t = 0; t < num_tags; ++t) {
    if (!tag_seen[t]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MountPriorCost, 6, 6>(
                                 new MountPriorCost{options.mount_rotation_sigma_rad, options.mount_position_sigma_m}),
                             nullptr, mounts[t].data());
    if (!options.estimate_mounts) problem.SetParameterBlockConstant(mounts[t].data());
  }
  for (int c = 0; c < num_cameras; ++c) {
    if (!camera_timed[c]) continue;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ScalarPriorCost, 1, 1>(new ScalarPriorCost{0.0, options.time_offset_sigma_s}),
        nullptr, &time_offsets[c]);
  }

  const auto rms_px = [&] {
    double sum_sq = 0;
    int corners = 0;
    for (size_t k = 0; k < residuals.size(); ++k) {
      double e = 0;
      if (!residuals[k]->SquaredError(residual_blocks[k], &e)) continue;  // behind a camera
      sum_sq += e;
      corners += 4;
    }
    return corners > 0 ? std::sqrt(sum_sq / corners) : 0.0;
  };

  SubjectCalibration out;
  out.stats.frames = static_cast<int>(chosen.size());
  out.stats.sightings = static_cast<int>(residuals.size());
  out.stats.rms_px_before = rms_px();

  // Each frame's blocks touch only that frame's sightings, the shared ones (scales, mounts, time
  // offsets) many.
  const ceres::Solver::Options solver_options =
      PoseSolverCeresOptions(pose_defaults, options.max_iterations, options.num_threads);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  out.stats.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  out.stats.converged = summary.termination_type == ceres::CONVERGENCE;
  out.stats.rms_px_after = rms_px();

  // Standard deviations of the estimated scales, mount translations and time offsets. With the
  // priors above the normal equations are regular; should a degenerate recording make them singular,
  // the sigmas stay 0.
  std::vector<std::vector<double*>> frame_blocks(chosen.size());
  for (size_t f = 0; f < chosen.size(); ++f) {
    frame_blocks[f].push_back(blocks[f].translation.data());
    for (int j = 0; j < n; ++j) {
      if (blocks[f].free[j]) frame_blocks[f].push_back(blocks[f].q[j].data());
    }
  }
  std::vector<double*> shared;
  for (int j = 0; j < n; ++j) {
    if (scale_used[j] && observable[j] && options.estimate_scales) shared.push_back(&scales[j]);
  }
  for (int t = 0; t < num_tags; ++t) {
    if (tag_seen[t] && options.estimate_mounts) shared.push_back(mounts[t].data());
  }
  for (int c = 0; c < num_cameras; ++c) {
    if (camera_timed[c]) shared.push_back(&time_offsets[c]);
  }
  std::vector<int> offsets;
  const Eigen::MatrixXd covariance = SharedCovariance(problem, frame_blocks, shared, options.num_threads, &offsets);
  // The covariance block of shared block `block` (size `size`), or zeros without a covariance.
  const auto covariance_of = [&](const double* block, int size) {
    const size_t k = std::find(shared.begin(), shared.end(), block) - shared.begin();
    if (covariance.size() == 0 || k == shared.size()) return Eigen::MatrixXd(Eigen::MatrixXd::Zero(size, size));
    return Eigen::MatrixXd(covariance.block(offsets[k], offsets[k], size, size));
  };
  const auto sigma = [&](const double* block) { return std::sqrt(std::max(0.0, covariance_of(block, 1)(0, 0))); };

  out.subject = nominal;
  if (options.estimate_scales) {
    for (int j = 0; j < n; ++j) {
      if (!scale_used[j] || !observable[j]) continue;
      const std::string& segment = skeleton.joints()[j].segment;
      out.subject.segment_scales[segment] = scales[j];
      out.scales.push_back({segment, scales[j], sigma(&scales[j])});
    }
  }
  const hanim::Body body = hanim::MakeBody(out.subject);
  const Eigen::Vector3d shift = body.center(0) - skeleton.joints()[0].center;
  const auto scale = [&](int j) { return scales[j]; };
  for (int t = 0; t < num_tags; ++t) {
    if (!tag_seen[t]) continue;
    const Eigen::Map<const Eigen::Vector3d> turn(mounts[t].data()), move(mounts[t].data() + 3);
    TagMountEstimate e;
    e.tag = t;
    e.moved_mm = 1e3 * move.norm();
    e.turned_deg = kDegPerRad * turn.norm();
    if (options.estimate_mounts) {
      const Eigen::Matrix3d position_cov = covariance_of(mounts[t].data(), 6).bottomRightCorner<3, 3>();
      const Eigen::Vector3d variances = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(position_cov).eigenvalues();
      e.position_sigma_mm = 1e3 * std::sqrt(std::max(0.0, variances.maxCoeff()));
      const double angle = turn.norm();
      const Eigen::Quaterniond R =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, turn / angle)) : Eigen::Quaterniond::Identity();
      const hanim::Rigid T_rest_tag{R * placed[t].T_rest_tag.rotation,
                                    tag_models[t].Centre<double>(scale) + move + shift};
      out.subject.markers.tags[t] = hanim::MountForPlacement(body, nominal.markers.tags[t], T_rest_tag);
    }
    out.mounts.push_back(e);
  }

  out.time_offset_s = time_offsets;
  out.time_offset_sigma_s.assign(num_cameras, 0.0);
  for (int c = 0; c < num_cameras; ++c) {
    if (camera_timed[c]) out.time_offset_sigma_s[c] = sigma(&time_offsets[c]);
  }
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace hanimcap::solve
