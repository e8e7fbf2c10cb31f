// Subject calibration: one person's proportions (a scale per segment) and where each of their tags
// really sits on its segment, from many frames of them moving (the first seconds of a session, or
// a separate calibration session: hold the default pose, then move each joint). One joint Ceres
// problem over every chosen frame's pose, the segment scales and the tag mounts, with priors that
// hold what the motion leaves open (an end segment's scale, a tag's slide along its own plane, a
// turn of all of one segment's tags together about its joint or its bone, which the joint rotations
// absorb).
// Where the rig is not hardware-synchronised, each camera's time offset against the first camera
// is estimated as well (a corner seen d seconds late has moved by d times its velocity).
#pragma once

#include <string>
#include <vector>

#include "calib/rig.h"
#include "hanim/pose.h"
#include "hanim/subject.h"
#include "solve/instant_observations.h"
#include "solve/pose_solver.h"

namespace hanimcap::solve {

struct SubjectCalibrationOptions {
  // Priors toward the nominal subject: each segment's scale toward its nominal value (relative),
  // each tag's mount toward the marker set's (position in metres along each axis, rotation as the
  // angle of the change). People differ by about 10 % per segment; a tag stuck by hand lands
  // within about 1 cm and 10 degrees of its spot.
  double scale_sigma = 0.10;
  double mount_position_sigma_m = 0.01;
  double mount_rotation_sigma_rad = 0.1745;  // 10 deg
  bool estimate_scales = true;
  // A segment's scale places its child joints' centres, which only the tags on both sides of a joint
  // show: it is estimated only from this many frames, among those used, in which tags were seen below
  // one of its children and elsewhere on the body (for a segment without children, hand, foot or
  // head: two of its own tags, whose spread it scales). Otherwise it keeps its nominal value: from a
  // few frames the scale would follow the mounts and the noise.
  int min_scale_frames = 10;
  bool estimate_mounts = true;
  // Per camera (but the first) a time offset in seconds, at this prior sigma; off for a
  // hardware-synchronised rig.
  bool estimate_time_offsets = false;
  double time_offset_sigma_s = 0.01;
  // Frames used: at most this many, spread evenly over the frames given that have at least
  // min_sightings sightings (more frames cost time and add little once every joint has moved).
  int max_frames = 60;
  int min_sightings = 8;
  // Sightings of tags shorter than this on a side are left out (0: none). The depth a small tag's
  // size gives is biased by the slightest bias of its corners, and the joint solve carries that into
  // the scales and mounts. Worth it only where most tags are larger than the bound: where most are
  // near it, it leaves too few.
  double min_tag_side_px = 0;
  // The reprojection residuals are whitened and robust as in the pose solver.
  double min_corner_sigma_px = 0.05;
  double huber_sigmas = 3.0;
  int max_iterations = 100;
  int num_threads = 1;

  // Throws std::invalid_argument naming the field for a sigma or huber_sigmas that is not positive,
  // max_frames below 5, a negative max_iterations or num_threads below 1.
  void Check() const;
};

struct SegmentScaleEstimate {
  std::string segment;  // H-Anim 1.1 segment name
  double scale = 1;
  double sigma = 0;  // standard deviation from the solve's covariance (0 if not estimated)
};

struct TagMountEstimate {
  int tag = 0;  // index into the marker set
  // The mount correction: how far the calibration moved and turned the tag from where its nominal
  // mount puts it on the calibrated body (0 unless estimate_mounts).
  double moved_mm = 0;
  double turned_deg = 0;
  double position_sigma_mm = 0;  // largest standard deviation of the move, from the covariance
};

struct SubjectCalibrationStats {
  int frames = 0;  // frames in the joint solve
  int sightings = 0;
  double rms_px_before = 0;  // reprojection RMS with the nominal subject (poses solved alone)
  double rms_px_after = 0;
  int iterations = 0;
  bool converged = false;
  double seconds = 0;
};

struct SubjectCalibration {
  // The nominal one with every estimated segment's scale written (also those that stayed at the
  // nominal value) and, with estimate_mounts, every seen tag's mount replaced by the estimated one.
  hanim::Subject subject;
  std::vector<SegmentScaleEstimate> scales;  // every segment whose scale was estimated
  std::vector<TagMountEstimate> mounts;      // every tag seen in the frames used
  // Per rig camera, to add to its timestamps (seconds); all 0 unless estimate_time_offsets.
  std::vector<double> time_offset_s;
  std::vector<double> time_offset_sigma_s;
  SubjectCalibrationStats stats;
};

// `frames` are consecutive instants (GroupObservations') and `poses` the nominal subject's pose solved
// in each (PoseSolver, frame by frame), used as the start and, for the time offsets, for the
// velocities. Throws std::invalid_argument for options that fail Check() or when the sizes differ, and
// std::runtime_error saying what to record when fewer than 5 frames have min_sightings sightings.
SubjectCalibration CalibrateSubject(const hanim::Subject& nominal, const calib::Rig& rig,
                                    const std::vector<InstantObservations>& instants,
                                    const std::vector<hanim::Pose>& poses,
                                    const SubjectCalibrationOptions& options = {});

}  // namespace hanimcap::solve
