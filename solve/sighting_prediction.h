// Where the subject's tags should be seen at one instant, from the pose the instant's detections
// gave: each tag no camera's detection reported, projected through each camera's lens with an
// uncertainty, for a search in the frame's image (capture/tag_search.h, run by the caller, which has
// the images). What the search finds goes back into the instant and the pose is solved again, so
// that a tag too small to decode still counts once the body model says which tag it must be.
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

struct SightingPredictionOptions {
  bool enabled = true;
  // A tag's predicted corners are this uncertain (per coordinate, px) when its segment is held by
  // sightings of the instant: what the mount and the pose leave (subject calibration leaves ~1 px on
  // studio renders). A segment no sighting holds was only carried on from the frames before, so
  // its tags are free_sigma_px uncertain plus how far they moved in the image since the last frame.
  double held_sigma_px = 1.0;
  double free_sigma_px = 2.0;
  // Not predicted: tags turned further than this from a camera (their back, or too oblique to
  // read), smaller than min_side_px, or with a corner within border_px of the image's edge.
  double max_tilt_deg = 75;
  double min_side_px = 5;
  double border_px = 4;
  // Searches and re-solves per frame: each round predicts from the pose the last one solved.
  int rounds = 1;
  // A tag a camera's search missed k frames in a row is not searched for in that camera for the
  // next min(2^(k-1) - 1, max_skipped_frames) frames: most misses are tags the body covers, which
  // the prediction does not model, and every search costs as much as a hit. 0: search every frame.
  int max_skipped_frames = 7;
  // A found sighting is dropped again when, after the re-solve, the chi-square of its 8 corner
  // coordinates about where the pose puts them (each corner whitened by its covariance plus
  // held_sigma_px squared: the model's own error, which the search's covariance does not know)
  // exceeds this: the body model and the pixels disagree, so one of them is wrong. 26.1 is
  // chi-square's 99.9 % quantile at 8 degrees of freedom: one true sighting in a thousand dropped,
  // while another tag lies a tag's side or more away.
  double max_residual_chi2 = 26.1;
  // A found sighting is refused before any solve when its corners' RMS distance from the predicted
  // ones exceeds this many of the prediction's sigmas (per coordinate, so sqrt(2) sigma per corner
  // is one), whatever the finder checked: a sighting the model did not predict there is not the
  // tag it is taken for, and on a segment no other sighting holds the re-solve alone could not
  // tell.
  double max_moved_sigmas = 3.0;

  // Throws std::invalid_argument naming the field for a sigma, angle, size or threshold that is not
  // positive and finite (border_px may be 0), a max_tilt_deg of 90 or more, or rounds or
  // max_skipped_frames below 0.
  void Check() const;
};

struct PredictedSighting {
  int rig_camera = 0;
  int tag = 0;                             // index into the marker set's tags
  std::array<Eigen::Vector2d, 4> corners;  // px, OpenCV's convention, apriltag's order
  double sigma_px = 0;
};

// The world corners of every tag at `pose`.
std::vector<std::array<Eigen::Vector3d, 4>> TagCornersAt(const hanim::Body& body,
                                                         const std::vector<hanim::PlacedTag>& tags,
                                                         const hanim::Pose& pose);

// `tag`'s corners seen by `camera`; false when one is behind it or outside the lens's field.
bool ProjectTag(const calib::RigCamera& camera, const std::array<Eigen::Vector3d, 4>& world,
                std::array<Eigen::Vector2d, 4>* corners);

// Every tag `instant` has no sighting of in a camera, at `pose`, that the camera should see (facing
// it, large enough, inside the image), sorted by (rig_camera, tag). `previous`, when given, is the
// pose of the frame before: a tag on a segment no sighting holds is uncertain by its motion since.
std::vector<PredictedSighting> PredictSightings(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                                                const calib::Rig& rig, const InstantObservations& instant,
                                                const hanim::Pose& pose, const hanim::Pose* previous,
                                                const SightingPredictionOptions& options = {});

// The RMS distance of `found`'s corners from `predicted`'s over sqrt(2) times the prediction's sigma.
double PredictionDistanceSigmas(const PredictedSighting& predicted, const TagSighting& found);

// The chi-square of `s`'s 8 corner coordinates about where `pose` puts them, each corner whitened
// by its covariance plus min_sigma_px squared; infinity when the tag does not project.
double SightingResidualChi2(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags, const calib::Rig& rig,
                            const hanim::Pose& pose, const TagSighting& s, double min_sigma_px);

}  // namespace hanimcap::solve
