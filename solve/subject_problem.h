// Subject calibration's joint problem (solve/subject_calibration.h): which frames enter it, which
// segment scales they can tell, and the one Ceres problem over every chosen frame's pose, the
// segment scales, the tag mounts and the cameras' time offsets, with the residuals of every sighting
// (solve/subject_residuals.h), the pose solver's per-frame terms and the priors that hold what the
// motion leaves open. CalibrateSubject builds it, solves it and reads the estimates from it.
#pragma once

#include <array>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <Eigen/Core>

#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "solve/instant_observations.h"
#include "solve/subject_calibration.h"
#include "solve/subject_residuals.h"

namespace hanimcap::solve {

// The nominal subject as the joint problem models it. `body` (MakeBody of the nominal subject) must
// outlive the model: the tag models hang on its unscaled skeleton.
struct SubjectModel {
  const hanim::Body* body = nullptr;
  std::vector<hanim::PlacedTag> placed;  // hanim::PlaceTags(*body, markers)
  std::vector<TagModel> tags;            // per tag of `placed`
  // The given poses are of MakeBody(nominal), shifted vertically at rest; the model is not.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
};

// `body` = hanim::MakeBody(nominal); `markers` = nominal.markers.
SubjectModel MakeSubjectModel(const hanim::Body& body, const hanim::MarkerSet& markers);

// Up to options.max_frames of the frames with at least options.min_sightings sightings, spread
// evenly. Throws std::runtime_error saying what to record when fewer than 5 frames have them.
std::vector<int> ChooseFrames(const std::vector<InstantObservations>& instants,
                              const SubjectCalibrationOptions& options);

// Per joint, whether the `chosen` frames tell its scale (SubjectCalibrationOptions::min_scale_frames).
std::vector<bool> ObservableScales(const SubjectModel& model, const std::vector<InstantObservations>& instants,
                                   const std::vector<int>& chosen, const SubjectCalibrationOptions& options);

// The joint problem and the parameter values it solves in place. Neither copied nor moved: the
// problem holds pointers into it. A scale, mount or time offset enters the problem only where a
// sighting uses it.
struct SubjectProblem {
  // One chosen frame's parameter blocks: root translation, a quaternion per joint (Eigen's order),
  // and which joints a sighting moves (those are free).
  struct Frame {
    Eigen::Vector3d translation;
    std::vector<Eigen::Vector4d> q;
    std::vector<bool> free;
  };

  // Scales start at `nominal_scales` (the nominal body's), mounts and time offsets at none.
  SubjectProblem(int num_frames, const std::vector<double>& nominal_scales, int num_tags, int num_cameras,
                 double huber_sigmas);
  SubjectProblem(const SubjectProblem&) = delete;
  SubjectProblem& operator=(const SubjectProblem&) = delete;

  std::vector<Frame> frames;                  // per chosen frame
  std::vector<double> scales;                 // per joint
  std::vector<std::array<double, 6>> mounts;  // per tag: rotation vector, translation (rest coordinates)
  std::vector<double> time_offsets;           // per camera, seconds
  std::vector<bool> scale_used, tag_seen, camera_timed;
  std::vector<const SubjectSightingResidual*> residuals;  // owned by `problem`
  std::vector<std::vector<double*>> residual_blocks;      // each residual's parameter blocks

  // Owned here, not by `problem` (which is destroyed first).
  ceres::EigenQuaternionManifold quaternion_manifold;
  ceres::HuberLoss huber;  // as in the pose solver: on a sighting's squared norm over its 4 corners
  ceres::Problem problem;
};

// Adds every chosen frame (its blocks at its given pose, the residual of every sighting whose tag is
// large enough, the pose solver's per-frame terms) and the priors on the scales, mounts and time
// offsets; a scale that is not `observable` (or with !estimate_scales) and, with !estimate_mounts,
// every mount stays constant. Throws std::invalid_argument when time offsets are estimated and
// frames are out of time order.
void BuildSubjectProblem(const SubjectModel& model, const calib::Rig& rig,
                         const std::vector<InstantObservations>& instants, const std::vector<hanim::Pose>& poses,
                         const std::vector<int>& chosen, const std::vector<bool>& observable,
                         const SubjectCalibrationOptions& options, SubjectProblem* problem);

// The reprojection RMS over the corners of every sighting at the current values (px); sightings
// behind a camera are left out.
double ReprojectionRmsPx(const SubjectProblem& problem);

}  // namespace hanimcap::solve
