#include "solve/pose_init.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "hanim/rotation.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

constexpr double kPi = 3.14159265358979323846;

// One IPPE solution turned into the pose of the segment carrying the tag.
struct Candidate {
  hanim::Rigid world;  // segment rest coordinates -> world, as hanim::SegmentTransforms
  double rms_px = 0;   // the tag's corners reprojected through the camera model
};

struct SegmentSighting {
  std::vector<Candidate> candidates;  // IPPE's two solutions (one when they coincide)
};

hanim::Rigid ToRigid(const Eigen::Isometry3d& T) {
  return {Eigen::Quaterniond(T.rotation()).normalized(), T.translation()};
}

// The tag's poses in the camera by IPPE on the undistorted corners: both solutions of its
// two-fold ambiguity, each with its reprojection RMS in pixels through the full lens model.
std::vector<std::pair<hanim::Rigid, double>> TagPosesInCamera(const calib::Camera& camera, double size,
                                                              const std::array<Eigen::Vector2d, 4>& corners) {
  // IPPE_SQUARE wants the corners as (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2): our tag
  // frame's corners 3, 2, 1, 0 (hanim::TagCornersInTagFrame).
  constexpr int kIppeOrder[4] = {3, 2, 1, 0};
  const std::array<Eigen::Vector3d, 4> object = hanim::TagCornersInTagFrame(size);
  std::vector<cv::Point3d> object_points;
  std::vector<cv::Point2d> image_points;
  for (int k : kIppeOrder) {
    Eigen::Vector2d xy;
    if (!calib::PixelToNormalized(camera, corners[k], &xy)) return {};
    object_points.emplace_back(object[k].x(), object[k].y(), object[k].z());
    image_points.emplace_back(xy.x(), xy.y());
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object_points, image_points, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
  } catch (const cv::Exception&) {
    return {};  // a degenerate quad (corners collinear): no pose, the sighting counts as rejected
  }
  std::vector<std::pair<hanim::Rigid, double>> out;
  for (size_t i = 0; i < rvecs.size(); ++i) {
    cv::Mat R;
    cv::Rodrigues(rvecs[i], R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
    const hanim::Rigid T_cam_tag{Eigen::Quaterniond(Re).normalized(),
                                 {tvecs[i].at<double>(0), tvecs[i].at<double>(1), tvecs[i].at<double>(2)}};
    double sum2 = 0;
    bool in_front = true;
    for (int k = 0; k < 4 && in_front; ++k) {
      Eigen::Vector2d uv;
      in_front = calib::ProjectPoint(camera, T_cam_tag * object[k], &uv);
      sum2 += (uv - corners[k]).squaredNorm();
    }
    if (in_front) out.emplace_back(T_cam_tag, std::sqrt(sum2 / 4));
  }
  return out;
}

struct Agreement {
  double angle_rad = 0;
  double center_m = 0;
};

Agreement Compare(const hanim::Rigid& a, const hanim::Rigid& b, const Eigen::Vector3d& center) {
  return {hanim::AngleBetween(a.rotation, b.rotation), ((a * center) - (b * center)).norm()};
}

// Sign-aligned weighted mean of unit quaternions: the chordal L2 rotation average, accurate for
// rotations a few degrees apart, which is all a consensus set holds.
Eigen::Quaterniond MeanRotation(const std::vector<Eigen::Quaterniond>& q, const std::vector<double>& w) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (size_t i = 0; i < q.size(); ++i) {
    const double sign = q[i].coeffs().dot(q[0].coeffs()) < 0 ? -1 : 1;
    sum += sign * w[i] * q[i].coeffs();
  }
  Eigen::Quaterniond mean;
  mean.coeffs() = sum.normalized();
  return mean;
}

// A joint centre the segment shares with a neighbour (its parent or a child), and the poses the
// neighbour may have: the parent's settled one, or every candidate of every sighting of a child.
struct Link {
  Eigen::Vector3d center;
  std::vector<hanim::Rigid> neighbour;
};

// How far a pose of the segment puts the shared joint centres from where its neighbours put them.
double JointGap(const hanim::Rigid& world, const std::vector<Link>& links) {
  double gap = 0;
  for (const Link& l : links) {
    double best = HUGE_VAL;
    for (const hanim::Rigid& n : l.neighbour) best = std::min(best, ((world * l.center) - (n * l.center)).norm());
    gap += best;
  }
  return gap;
}

// The segment's pose from its sightings: every candidate of every sighting is a hypothesis; each
// sighting joins it with its candidate closest to it, if within the agreement bounds. The largest
// set wins; a tie (one tag seen, whose two IPPE solutions disagree; or one right and one wrong tag)
// goes to the hypothesis whose joint centres meet the seen neighbours' best, or without seen
// neighbours to the lower reprojection error. The winner is the mean of its set.
struct Consensus {
  hanim::Rigid world;
  int used = 0;
};

Consensus SegmentConsensus(const std::vector<SegmentSighting>& sightings, const Eigen::Vector3d& center,
                           const std::vector<Link>& links, const InitOptions& options) {
  const double max_angle = options.max_rotation_deg * kPi / 180;
  struct Hypothesis {
    std::vector<const Candidate*> members;
    double rms_sum = 0;
    double gap = 0;
  };
  auto joins = [&](const hanim::Rigid& h, const SegmentSighting& s) -> const Candidate* {
    const Candidate* best = nullptr;
    double best_score = 2;  // both normalised distances below 1
    for (const Candidate& c : s.candidates) {
      const Agreement a = Compare(h, c.world, center);
      if (a.angle_rad > max_angle || a.center_m > options.max_center_m) continue;
      const double score = a.angle_rad / max_angle + a.center_m / options.max_center_m;
      if (score < best_score) best_score = score, best = &c;
    }
    return best;
  };
  Hypothesis best;
  auto better = [&](const Hypothesis& a, const Hypothesis& b) {
    if (a.members.size() != b.members.size()) return a.members.size() > b.members.size();
    return links.empty() ? a.rms_sum < b.rms_sum : a.gap < b.gap;
  };
  for (const SegmentSighting& s : sightings) {
    for (const Candidate& seed : s.candidates) {
      Hypothesis h;
      for (const SegmentSighting& other : sightings)
        if (const Candidate* c = joins(seed.world, other)) h.members.push_back(c), h.rms_sum += c->rms_px;
      h.gap = JointGap(seed.world, links);
      if (best.members.empty() || better(h, best)) best = std::move(h);
    }
  }
  Consensus out;
  out.used = static_cast<int>(best.members.size());
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<double> weights(best.members.size(), 1.0);
  Eigen::Vector3d center_sum = Eigen::Vector3d::Zero();
  for (const Candidate* c : best.members) {
    rotations.push_back(c->world.rotation);
    center_sum += c->world * center;
  }
  out.world.rotation = MeanRotation(rotations, weights);
  out.world.translation = center_sum / out.used - out.world.rotation * center;
  return out;
}

// The unseen root's pose from its anchors' poses. Their joint centres lie on the root segment, so
// the root is the rigid fit of the centres' rest positions to where the anchors put them (Kabsch);
// what the centres leave open (all rotations about the line through two centres) is taken from the
// mean of the anchors' orientations, by adding it to the fit with a small weight. The mean alone
// would be wrong by half the bend between pelvis and spine.
hanim::Rigid RootFromAnchors(const hanim::Body& body, const std::vector<int>& anchors,
                             const std::vector<hanim::Rigid>& world, const std::vector<int>& used) {
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<double> weights;
  double w_sum = 0;
  Eigen::Vector3d rest_mean = Eigen::Vector3d::Zero(), seen_mean = Eigen::Vector3d::Zero();
  for (int k : anchors) {
    rotations.push_back(world[k].rotation);
    weights.push_back(used[k]);
    w_sum += used[k];
    rest_mean += used[k] * body.center(k);
    seen_mean += used[k] * (world[k] * body.center(k));
  }
  rest_mean /= w_sum;
  seen_mean /= w_sum;
  const Eigen::Matrix3d mean_rotation = MeanRotation(rotations, weights).toRotationMatrix();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int k : anchors)
    M += used[k] * ((world[k] * body.center(k)) - seen_mean) * (body.center(k) - rest_mean).transpose();
  // Small next to the centres' spread (a tenth of it, or a fixed floor for a single anchor) so that
  // it only decides the directions the centres do not fix.
  M += (0.1 * M.norm() + 1e-9) * mean_rotation;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Quaterniond R(svd.matrixU() * D * svd.matrixV().transpose());
  return {R.normalized(), seen_mean - R * rest_mean};
}

void CheckSighting(const TagSighting& s, const calib::Rig& rig, const std::vector<hanim::PlacedTag>& tags, int frame) {
  if (s.rig_camera < 0 || s.rig_camera >= static_cast<int>(rig.cameras.size()))
    throw std::invalid_argument("EstimateInitialPose: frame " + std::to_string(frame) + ": camera index " +
                                std::to_string(s.rig_camera) + " is not in the rig (" +
                                std::to_string(rig.cameras.size()) +
                                " cameras); the observations were grouped with another rig");
  if (s.tag < 0 || s.tag >= static_cast<int>(tags.size()))
    throw std::invalid_argument("EstimateInitialPose: frame " + std::to_string(frame) + ": tag index " +
                                std::to_string(s.tag) + " is not in the marker set (" + std::to_string(tags.size()) +
                                " tags); the observations were grouped with another marker set");
}

// Per segment, the sightings of its tags as candidate poses of the segment: those whose better IPPE
// solution reprojects within options.max_reprojection_px. Throws for a sighting out of range.
std::vector<std::vector<SegmentSighting>> SightingsBySegment(const hanim::Body& body,
                                                             const std::vector<hanim::PlacedTag>& tags,
                                                             const calib::Rig& rig, const InstantObservations& instant,
                                                             const InitOptions& options) {
  std::vector<std::vector<SegmentSighting>> by_segment(body.num_joints());
  for (const TagSighting& s : instant.sightings) {
    CheckSighting(s, rig, tags, instant.instant);
    const hanim::PlacedTag& tag = tags[s.tag];
    const calib::RigCamera& cam = rig.cameras[s.rig_camera];
    const hanim::Rigid T_world_cam = ToRigid(cam.T_world_cam);
    const hanim::Rigid T_tag_rest = tag.T_rest_tag.Inverse();
    SegmentSighting seg;
    double best_rms = HUGE_VAL;
    for (const auto& [T_cam_tag, rms] : TagPosesInCamera(cam.camera, tag.size, s.corners)) {
      seg.candidates.push_back({T_world_cam * T_cam_tag * T_tag_rest, rms});
      best_rms = std::min(best_rms, rms);
    }
    if (best_rms <= options.max_reprojection_px) by_segment[tag.joint].push_back(std::move(seg));
  }
  return by_segment;
}

// The segments whose pose their own tags gave.
struct SeenSegments {
  std::vector<bool> seen;
  std::vector<hanim::Rigid> world;  // segment rest coordinates -> world, where seen (and the root)
  std::vector<int> used;            // sightings in each seen segment's consensus
};

// Segment j's links: to its parent, when seen, and to every child with sightings.
std::vector<Link> SegmentLinks(const hanim::Body& body, const std::vector<std::vector<SegmentSighting>>& by_segment,
                               const SeenSegments& settled, int j) {
  const int p = body.skeleton().joints()[j].parent;
  std::vector<Link> links;
  if (p >= 0 && settled.seen[p]) links.push_back({body.center(j), {settled.world[p]}});
  for (int k : body.skeleton().Children(j)) {
    Link l{body.center(k), {}};
    for (const SegmentSighting& s : by_segment[k])
      for (const Candidate& c : s.candidates) l.neighbour.push_back(c.world);
    if (!l.neighbour.empty()) links.push_back(std::move(l));
  }
  return links;
}

// Each segment with sightings settled on their consensus, unless that puts its joint centre more than
// max_joint_gap_m from where its seen parent puts it. Parents come before their children in the
// skeleton, so a segment's parent is settled first.
SeenSegments SettleSegments(const hanim::Body& body, const std::vector<std::vector<SegmentSighting>>& by_segment,
                            const InitOptions& options) {
  const int n = body.num_joints();
  SeenSegments out{std::vector<bool>(n, false), std::vector<hanim::Rigid>(n), std::vector<int>(n, 0)};
  for (int j = 0; j < n; ++j) {
    if (by_segment[j].empty()) continue;
    const int p = body.skeleton().joints()[j].parent;
    const bool parent_seen = p >= 0 && out.seen[p];
    const Consensus c =
        SegmentConsensus(by_segment[j], body.center(j), SegmentLinks(body, by_segment, out, j), options);
    if (parent_seen && ((c.world * body.center(j)) - (out.world[p] * body.center(j))).norm() > options.max_joint_gap_m)
      continue;
    out.seen[j] = true;
    out.world[j] = c.world;
    out.used[j] = c.used;
  }
  return out;
}

// An unseen root (the default set has no tag on the sacrum): its "anchors" are the seen segments
// reached from it through unseen ones only, each ideally an identity rotation away from it.
std::vector<int> RootAnchors(const hanim::Skeleton& skeleton, const std::vector<bool>& seen) {
  const auto& joints = skeleton.joints();
  std::vector<int> anchors;
  for (int k = 1; k < skeleton.num_joints(); ++k) {
    if (!seen[k]) continue;
    int a = joints[k].parent;
    while (a != 0 && !seen[a]) a = joints[a].parent;
    if (a == 0) anchors.push_back(k);
  }
  return anchors;
}

// Joint rotations from consecutive segments' orientations. An unseen segment follows its parent,
// swung (by the smallest rotation) to point at where its seen children put their joint centres:
// an upper arm without a tag still reaches the seen forearm's elbow. `chain` is the pose's
// forward kinematics so far, which places the unseen segment's own centre.
void JointRotations(const hanim::Body& body, const SeenSegments& segments, hanim::Pose* pose) {
  const int n = body.num_joints();
  const auto& joints = body.skeleton().joints();
  const std::vector<hanim::Rigid>& world = segments.world;
  std::vector<hanim::Rigid> chain(n);
  for (int j = 0; j < n; ++j) {
    const int p = joints[j].parent;
    if (p < 0) {
      chain[j] = world[j];
      pose->rotations[j] = world[j].rotation;
      continue;
    }
    const Eigen::Vector3d origin = chain[p] * body.center(j);
    Eigen::Quaterniond global = world[j].rotation;
    if (!segments.seen[j]) {
      global = chain[p].rotation;
      Eigen::Vector3d rest = Eigen::Vector3d::Zero(), target = Eigen::Vector3d::Zero();
      for (int k : body.skeleton().Children(j)) {
        if (!segments.seen[k]) continue;
        rest += body.center(k) - body.center(j);
        target += world[k] * body.center(k) - origin;
      }
      if (rest.norm() > 1e-6 && target.norm() > 1e-6)
        global = (Eigen::Quaterniond::FromTwoVectors(global * rest, target) * global).normalized();
    }
    chain[j] = {global, origin - global * body.center(j)};
    pose->rotations[j] = (chain[p].rotation.conjugate() * chain[j].rotation).normalized();
  }
}

}  // namespace

void InitOptions::Check() const {
  util::CheckOption(max_rotation_deg > 0, "InitOptions::max_rotation_deg", max_rotation_deg, "must be positive");
  util::CheckOption(max_center_m > 0, "InitOptions::max_center_m", max_center_m, "must be positive");
  util::CheckOption(max_joint_gap_m > 0, "InitOptions::max_joint_gap_m", max_joint_gap_m, "must be positive");
  util::CheckOption(max_reprojection_px > 0, "InitOptions::max_reprojection_px", max_reprojection_px,
                    "must be positive");
}

InitialPose EstimateInitialPose(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                                const calib::Rig& rig, const InstantObservations& instant, const InitOptions& options) {
  options.Check();
  InitialPose result;
  result.pose = hanim::Pose::Identity(body.num_joints());
  const std::vector<std::vector<SegmentSighting>> by_segment = SightingsBySegment(body, tags, rig, instant, options);
  SeenSegments segments = SettleSegments(body, by_segment, options);
  result.segments_seen = static_cast<int>(std::count(segments.seen.begin(), segments.seen.end(), true));
  for (int used : segments.used) result.tags_used += used;
  result.tags_rejected = static_cast<int>(instant.sightings.size()) - result.tags_used;
  if (result.segments_seen == 0) return result;

  const int root = 0;
  if (!segments.seen[root]) {
    segments.world[root] =
        RootFromAnchors(body, RootAnchors(body.skeleton(), segments.seen), segments.world, segments.used);
  }
  JointRotations(body, segments, &result.pose);
  // SegmentTransforms puts the root at T + C0 - R0 C0, so T makes the root's centre land where seen.
  result.pose.root_translation = segments.world[root] * body.center(root) - body.center(root);
  result.ok = result.tags_used >= options.min_tags;
  return result;
}

}  // namespace hanimcap::solve
