// The baseline the pose solver is compared with, the triangulate-then-fit approach of Pose2Sim and
// OpenSim: each tag's centre triangulated from the cameras that saw it, then the skeleton fitted
// to the 3-D points. It throws away what one tag's corners say about its segment's orientation and
// needs two cameras per point; the comparison measures what that costs.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "solve/instant_observations.h"

namespace hanimcap::solve {

struct PointObservation {
  int camera = 0;      // index into the rig
  Eigen::Vector2d uv;  // pixels, OpenCV's convention, as the camera saw them (distorted)
};

struct TriangulatedPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // world
  double rms_px = 0;                                // reprojection RMS over the cameras used
  int cameras = 0;
  bool ok = false;  // >= 2 cameras, rays not parallel, in front of every camera
};

struct TriangulationOptions {
  int gauss_newton_steps = 5;  // after the DLT; each converges quadratically from it
  // A tag centre reprojecting worse than this is dropped (a wrong tag in one camera).
  double max_rms_px = 3.0;

  // Throws std::invalid_argument naming the field for negative gauss_newton_steps or a max_rms_px
  // that is not positive.
  void Check() const;
};

// DLT over the undistorted rays, then Gauss-Newton on the pixel reprojection error through each
// camera's lens model. Throws std::invalid_argument for options that fail Check() or a camera index
// outside the rig.
TriangulatedPoint TriangulatePoint(const calib::Rig& rig, const std::vector<PointObservation>& observations,
                                   const TriangulationOptions& options = {});

// Where the tag's centre appears: the intersection of the quad's diagonals once the corners are
// undistorted (projection keeps lines and their intersections, not midpoints: the mean of the
// corners is off by up to a pixel for a tilted tag), then distorted back to a pixel. False when a
// corner does not undistort or the diagonals do not cross.
bool TagCenterPixel(const calib::Camera& camera, const std::array<Eigen::Vector2d, 4>& corners, Eigen::Vector2d* uv);

struct TagPoint {
  int tag = 0;  // index into the marker set
  TriangulatedPoint triangulated;
};

// The centre of every tag seen by two cameras or more, in the order of first sighting; points that
// fail or reproject worse than max_rms_px are left out. Throws as TriangulatePoint.
std::vector<TagPoint> TriangulateTagCenters(const calib::Rig& rig, const InstantObservations& instant,
                                            const TriangulationOptions& options = {});

struct FitOptions {
  // Residuals are point distances in units of point_sigma_m; the Huber loss turns linear at
  // huber_sigmas, so that one badly triangulated tag cannot pull the skeleton. 2 mm: a 4-cm tag's
  // centre from 2-4 cameras 2-3 m away at a few tenths of a pixel.
  double point_sigma_m = 0.002;
  double huber_sigmas = 3.0;
  // A weak pull toward the start pose (per joint, the rotation vector of the change), which only
  // holds what the points leave free: a segment's twist about the line to its only tag.
  double prior_rotation_sigma_rad = 1.0;
  double joint_limit_sigma_rad = 0.05;  // as PoseSolverOptions'
  int max_iterations = 100;

  // Throws std::invalid_argument naming the field for a sigma or huber_sigmas that is not positive
  // or a negative max_iterations.
  void Check() const;
};

struct FitStats {
  int points = 0;     // tag centres in the fit
  double rms_mm = 0;  // distance between the fitted tag centres and the triangulated ones
  int iterations = 0;
  bool converged = false;
};

// Least-squares fit of the root translation and every joint rotation to the triangulated tag centres
// (the centre of tag i rides on its segment at tags[i].T_rest_tag's translation), from `start`.
// `tags` = hanim::PlaceTags(body, markers). Writes the fit to *pose (which may be `start`).
// Throws std::invalid_argument for options that fail Check(), a tag index outside `tags` or a start
// pose of the wrong size.
FitStats FitSkeletonToPoints(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                             const std::vector<TagPoint>& points, const hanim::Pose& start, hanim::Pose* pose,
                             const FitOptions& options = {});

}  // namespace hanimcap::solve
