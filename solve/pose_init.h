// A pose from one frame's tags alone, for the pose solver's first frame or after it lost track:
// each sighting gives its segment's pose by PnP (IPPE for squares), the sightings of a segment vote
// on a consistent pose, and consecutive segments' poses give the joint rotations. Coarse (a few
// centimetres, a few degrees); the solver refines it.
#pragma once

#include <vector>

#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "solve/instant_observations.h"

namespace hanimcap::solve {

struct InitOptions {
  // Two estimates of a segment's pose agree when their rotations differ by less than this and
  // they put the segment's joint centre within max_center_m of each other. A 4-6 cm tag 2-3 m
  // away fixes its distance to a few centimetres and its orientation to a few degrees, and the
  // segment's centre is up to 0.3 m from the tag, so the bounds are loose; a wrong tag or the
  // wrong IPPE solution is usually off by tens of degrees or decimetres.
  double max_rotation_deg = 20;
  double max_center_m = 0.10;
  // A seen segment whose joint centre lands this far from where its (seen) parent puts it is
  // rejected as inconsistent and treated as unseen.
  double max_joint_gap_m = 0.12;
  // A sighting whose better IPPE solution reprojects worse than this (RMS over its corners) is
  // not a tag seen as a square: a misdetection or a tag on the wrong subject.
  double max_reprojection_px = 3.0;
  // Fewer tags used than this, or no seen segment at all, and the result is not ok.
  int min_tags = 3;

  // Throws std::invalid_argument naming the field for a bound (max_*) that is not positive.
  void Check() const;
};

struct InitialPose {
  // An unseen segment keeps its parent's orientation (identity joint rotation, the default pose),
  // swung only as far as needed to reach the joint centres of its seen children.
  hanim::Pose pose;
  int segments_seen = 0;  // segments whose pose came from their own tags
  int tags_used = 0;      // sightings in the consensus of their segment
  int tags_rejected = 0;  // sightings outside it, failed or badly reprojecting PnP, or on a rejected segment
  bool ok = false;        // tags_used >= min_tags
};

// `tags` = hanim::PlaceTags(body, markers), indexed as TagSighting::tag. Options that fail Check()
// and sightings whose camera or tag index is out of range throw std::invalid_argument naming them.
InitialPose EstimateInitialPose(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                                const calib::Rig& rig, const InstantObservations& instant,
                                const InitOptions& options = {});

}  // namespace hanimcap::solve
