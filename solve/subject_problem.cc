#include "solve/subject_problem.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>

#include "capture/tag_observation.h"
#include "solve/joint_limits.h"
#include "solve/pose_solver.h"
#include "solve/residual_terms.h"

namespace hanimcap::solve {
namespace {

constexpr char kWhere[] = "CalibrateSubject";

// The problem does not own the loss and the manifold: SubjectProblem holds one of each for all.
ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

// The nominal body's segments in the frames either side of chosen frame i (one-sided at the ends),
// from which a sighting's corners get their velocities.
struct NeighbourSegments {
  double dt = 0;  // seconds from the frame before to the frame after
  std::vector<hanim::Rigid> world_prev, world_next;
};

// Throws std::invalid_argument when the frames either side are not in time order.
NeighbourSegments SegmentsAround(const hanim::Body& body, const std::vector<InstantObservations>& frames,
                                 const std::vector<hanim::Pose>& poses, int i) {
  NeighbourSegments out;
  const int prev = std::max(i - 1, 0), next = std::min(i + 1, static_cast<int>(frames.size()) - 1);
  out.dt = 1e-9 * static_cast<double>(frames[next].t_ns - frames[prev].t_ns);
  if (!(out.dt > 0)) {
    throw std::invalid_argument(std::string(kWhere) + ": frames " + std::to_string(frames[prev].instant) + " and " +
                                std::to_string(frames[next].instant) +
                                " have t_ns in the wrong order; time offsets need consecutive instants in order");
  }
  hanim::SegmentTransforms(body, poses[prev], &out.world_prev);
  hanim::SegmentTransforms(body, poses[next], &out.world_next);
  return out;
}

// A frame's blocks at its given pose (moved by the model's shift), no joint free yet.
void StartFrame(const hanim::Pose& pose, const Eigen::Vector3d& shift, int num_joints, SubjectProblem::Frame* b) {
  b->translation = pose.root_translation + shift;
  b->q.resize(num_joints);
  for (int j = 0; j < num_joints; ++j) b->q[j] = pose.rotations[j].normalized().coeffs();
  b->free.assign(num_joints, false);
}

// One sighting's residual; timed (with its corners' velocities) when time offsets are estimated
// (`neighbours` given) and its camera is not the first.
SubjectSightingResidual* MakeSightingResidual(const SubjectModel& model, const calib::Rig& rig, const TagSighting& s,
                                              const NeighbourSegments* neighbours,
                                              const SubjectCalibrationOptions& options) {
  const hanim::PlacedTag& placed = model.placed[s.tag];
  auto* r = new SubjectSightingResidual;
  r->tag = model.tags[s.tag];
  r->chain = model.body->skeleton().ChainTo(placed.joint);
  r->scaled = r->tag.ScaledJoints();
  r->corners = hanim::TagCornersInTagFrame(placed.size);
  r->camera = &rig.cameras[s.rig_camera].camera;
  const Eigen::Isometry3d T_cam_world = rig.cameras[s.rig_camera].T_world_cam.inverse();
  r->R_cam_world = T_cam_world.rotation();
  r->t_cam_world = T_cam_world.translation();
  r->observed = s.corners;
  for (int k = 0; k < 4; ++k) {
    r->whitening[k] = CornerWhitening(s.corner_cov[k], options.min_corner_sigma_px, kWhere, s.rig_camera, s.tag);
  }
  r->timed = options.estimate_time_offsets && s.rig_camera > 0;
  if (r->timed) {
    const auto before = hanim::TagCornersInWorld(placed, neighbours->world_prev);
    const auto after = hanim::TagCornersInWorld(placed, neighbours->world_next);
    for (int k = 0; k < 4; ++k) r->velocity[k] = (after[k] - before[k]) / neighbours->dt;
  }
  return r;
}

// Adds sighting `s` of frame `b`: its residual over the frame's blocks and the shared ones it uses,
// which it marks used (and the joints it moves free).
void AddSighting(const SubjectModel& model, const calib::Rig& rig, const TagSighting& s,
                 const NeighbourSegments* neighbours, const SubjectCalibrationOptions& options,
                 SubjectProblem::Frame* b, SubjectProblem* p) {
  SubjectSightingResidual* r = MakeSightingResidual(model, rig, s, neighbours, options);
  std::vector<double*> rb{b->translation.data()};
  for (int j : r->chain) {
    rb.push_back(b->q[j].data());
    b->free[j] = true;
  }
  for (int j : r->scaled) {
    rb.push_back(&p->scales[j]);
    p->scale_used[j] = true;
  }
  rb.push_back(p->mounts[s.tag].data());
  p->tag_seen[s.tag] = true;
  if (r->timed) {
    rb.push_back(&p->time_offsets[s.rig_camera]);
    p->camera_timed[s.rig_camera] = true;
  }

  auto* cost = new SubjectSightingCost(r);
  cost->AddParameterBlock(3);
  for (size_t k = 0; k < r->chain.size(); ++k) cost->AddParameterBlock(4);
  for (size_t k = 0; k < r->scaled.size(); ++k) cost->AddParameterBlock(1);
  cost->AddParameterBlock(6);
  if (r->timed) cost->AddParameterBlock(1);
  cost->SetNumResiduals(8);
  p->problem.AddResidualBlock(cost, &p->huber, rb);
  p->residuals.push_back(r);
  p->residual_blocks.push_back(std::move(rb));
}

// Per frame what the pose solver has: the quaternion manifold, soft joint limits, the sacroiliac
// gauge (see pose_solver.cc), and a weak prior toward the given pose, which holds what this frame's
// tags leave open (an upper arm's twist when only its forearm is seen).
void AddFrameTerms(const SubjectModel& model, const hanim::Pose& pose, SubjectProblem::Frame* b, SubjectProblem* p) {
  const hanim::Skeleton& skeleton = model.body->skeleton();
  const PoseSolverOptions pose_defaults;
  const int sacroiliac = skeleton.JointIndex("sacroiliac");
  const bool root_carries_tags =
      std::any_of(model.placed.begin(), model.placed.end(), [](const hanim::PlacedTag& t) { return t.joint == 0; });
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (!b->free[j]) continue;
    p->problem.SetManifold(b->q[j].data(), &p->quaternion_manifold);
    p->problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(
            new RotationPriorCost{pose.rotations[j].normalized().conjugate(), pose_defaults.prior_rotation_sigma_rad}),
        nullptr, b->q[j].data());
  }
  for (const JointLimit& limit : DefaultJointLimits(skeleton)) {
    if (!b->free[limit.joint]) continue;
    p->problem.AddResidualBlock(new ceres::AutoDiffCostFunction<JointLimitCost, 3, 4>(
                                    new JointLimitCost{limit, pose_defaults.joint_limit_sigma_rad}),
                                nullptr, b->q[limit.joint].data());
  }
  if (sacroiliac >= 0 && b->free[sacroiliac] && !root_carries_tags) {
    p->problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
                                    Eigen::Quaterniond::Identity(), pose_defaults.prior_rotation_sigma_rad}),
                                nullptr, b->q[sacroiliac].data());
  }
}

// Chosen frame i as frame `b` of the problem: its blocks, its sightings' residuals, its pose terms.
void AddFrame(const SubjectModel& model, const calib::Rig& rig, const std::vector<InstantObservations>& instants,
              const std::vector<hanim::Pose>& poses, int i, const SubjectCalibrationOptions& options,
              SubjectProblem::Frame* b, SubjectProblem* p) {
  StartFrame(poses[i], model.shift, model.body->num_joints(), b);
  std::optional<NeighbourSegments> neighbours;
  if (options.estimate_time_offsets) neighbours = SegmentsAround(*model.body, instants, poses, i);
  for (const TagSighting& s : instants[i].sightings) {
    if (capture::ShortestSidePx(s.corners) < options.min_tag_side_px) continue;
    AddSighting(model, rig, s, neighbours ? &*neighbours : nullptr, options, b, p);
  }
  AddFrameTerms(model, poses[i], b, p);
}

// The priors on every used scale (toward the nominal one), mount correction (toward none) and time
// offset (toward 0), and which of them stay constant.
void AddSharedPriors(const std::vector<double>& nominal_scales, const std::vector<bool>& observable,
                     const SubjectCalibrationOptions& options, SubjectProblem* p) {
  for (size_t j = 0; j < p->scales.size(); ++j) {
    if (!p->scale_used[j]) continue;
    p->problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPriorCost, 1, 1>(
                                    new ScalarPriorCost{nominal_scales[j], options.scale_sigma * nominal_scales[j]}),
                                nullptr, &p->scales[j]);
    if (!options.estimate_scales || !observable[j]) p->problem.SetParameterBlockConstant(&p->scales[j]);
  }
  for (size_t t = 0; t < p->mounts.size(); ++t) {
    if (!p->tag_seen[t]) continue;
    p->problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MountPriorCost, 6, 6>(new MountPriorCost{
                                    options.mount_rotation_sigma_rad, options.mount_position_sigma_m}),
                                nullptr, p->mounts[t].data());
    if (!options.estimate_mounts) p->problem.SetParameterBlockConstant(p->mounts[t].data());
  }
  for (size_t c = 0; c < p->time_offsets.size(); ++c) {
    if (!p->camera_timed[c]) continue;
    p->problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ScalarPriorCost, 1, 1>(new ScalarPriorCost{0.0, options.time_offset_sigma_s}),
        nullptr, &p->time_offsets[c]);
  }
}

}  // namespace

SubjectModel MakeSubjectModel(const hanim::Body& body, const hanim::MarkerSet& markers) {
  const hanim::Skeleton& skeleton = body.skeleton();
  SubjectModel model;
  model.body = &body;
  model.placed = hanim::PlaceTags(body, markers);
  model.tags.resize(model.placed.size());
  for (size_t t = 0; t < model.placed.size(); ++t) {
    const hanim::TagMount& mount = markers.tags[t];
    const int site = skeleton.SiteIndex(mount.site);
    TagModel& m = model.tags[t];
    m.skeleton = &skeleton;
    m.joint = model.placed[t].joint;
    m.site_chain = skeleton.ChainTo(skeleton.sites()[site].joint);
    m.site = skeleton.sites()[site].translation;
    m.offset = mount.offset;
    m.standoff = mount.standoff * mount.normal.normalized();
    m.axes = model.placed[t].T_rest_tag.rotation.toRotationMatrix();
  }
  model.shift = body.center(0) - skeleton.joints()[0].center;
  return model;
}

std::vector<int> ChooseFrames(const std::vector<InstantObservations>& instants, const SubjectCalibrationOptions& o) {
  std::vector<int> usable;
  for (size_t i = 0; i < instants.size(); ++i) {
    if (static_cast<int>(instants[i].sightings.size()) >= o.min_sightings) usable.push_back(static_cast<int>(i));
  }
  if (usable.size() < 5) {
    throw std::runtime_error(std::string(kWhere) + ": only " + std::to_string(usable.size()) + " of " +
                             std::to_string(instants.size()) + " frames have " + std::to_string(o.min_sightings) +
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

std::vector<bool> ObservableScales(const SubjectModel& model, const std::vector<InstantObservations>& instants,
                                   const std::vector<int>& chosen, const SubjectCalibrationOptions& options) {
  const hanim::Skeleton& skeleton = model.body->skeleton();
  const int n = skeleton.num_joints();
  std::vector<int> frames_telling(n, 0);
  for (int i : chosen) {
    std::vector<int> tags_on(n, 0);  // seen tags riding on each segment in this frame
    for (const TagSighting& s : instants[i].sightings)
      if (capture::ShortestSidePx(s.corners) >= options.min_tag_side_px) ++tags_on[model.placed[s.tag].joint];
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
  return observable;
}

SubjectProblem::SubjectProblem(int num_frames, const std::vector<double>& nominal_scales, int num_tags, int num_cameras,
                               double huber_sigmas)
    : frames(num_frames),
      scales(nominal_scales),
      mounts(num_tags, std::array<double, 6>{}),
      time_offsets(num_cameras, 0.0),
      scale_used(nominal_scales.size(), false),
      tag_seen(num_tags, false),
      camera_timed(num_cameras, false),
      huber(2.0 * huber_sigmas),
      problem(ProblemOptions()) {}

void BuildSubjectProblem(const SubjectModel& model, const calib::Rig& rig,
                         const std::vector<InstantObservations>& instants, const std::vector<hanim::Pose>& poses,
                         const std::vector<int>& chosen, const std::vector<bool>& observable,
                         const SubjectCalibrationOptions& options, SubjectProblem* problem) {
  for (size_t f = 0; f < chosen.size(); ++f) {
    AddFrame(model, rig, instants, poses, chosen[f], options, &problem->frames[f], problem);
  }
  AddSharedPriors(model.body->segment_scales(), observable, options, problem);
}

double ReprojectionRmsPx(const SubjectProblem& p) {
  double sum_sq = 0;
  int corners = 0;
  for (size_t k = 0; k < p.residuals.size(); ++k) {
    double e = 0;
    if (!p.residuals[k]->SquaredError(p.residual_blocks[k], &e)) continue;  // behind a camera
    sum_sq += e;
    corners += 4;
  }
  return corners > 0 ? std::sqrt(sum_sq / corners) : 0.0;
}

}  // namespace hanimcap::solve
