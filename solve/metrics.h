// Accuracy of an estimated motion against the truth (a rendered session's truth/motion.json): the
// figures `hanimcap eval` prints and `hanimcap bench solve` records.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hanim/body.h"
#include "hanim/motion.h"

namespace hanimcap::solve {

struct JointError {
  std::string joint;          // H-Anim 1.1 name
  double mpjpe_mm = 0;        // mean distance of the joint centre from the true one
  double angle_rmse_deg = 0;  // RMS geodesic angle of its local rotation from the true one
};

struct MotionError {
  // Over every matched frame and every LOA 1 joint.
  double mpjpe_mm = 0;
  double joint_angle_rmse_deg = 0;
  int frames = 0;                     // estimate frames matched to a truth frame
  int unmatched_frames = 0;           // estimate frames with no truth frame within the tolerance (not scored)
  std::vector<JointError> per_joint;  // the LOA 1 joints, in skeleton order
};

struct EvaluationOptions {
  // An estimate frame is scored against the truth frame nearest in t_ns, if within this; 0: half
  // the truth's frame period (so each estimate frame can only mean one truth frame).
  int64_t time_tolerance_ns = 0;

  // Throws std::invalid_argument naming the field for a negative time_tolerance_ns.
  void Check() const;
};

// Compares the LOA 1 joints (HumanoidRoot, the spine, limbs and head joints present at LOA 1) of
// two motions, each through its own body, since subject calibration estimates the proportions: a
// joint centre is hanim::JointPositions of its body in that frame's pose. A joint's local rotation
// is taken relative to its LOA 1 parent's segment (for the root: in the world), from the global
// rotations in the motion's own skeleton; for an LOA 1 motion that is exactly its Pose rotation,
// and an LOA 2 estimate is scored against an LOA 1 truth on the same footing. Throws
// std::invalid_argument for options that fail Check(), when a body does not fit its motion (LOA,
// table; see hanim::CheckMotion), a skeleton lacks LOA 1 joints (LOA 0), or no estimate frame matches
// a truth frame in time.
MotionError EvaluateMotion(const hanim::Body& truth_body, const hanim::Motion& truth, const hanim::Body& est_body,
                           const hanim::Motion& estimate, const EvaluationOptions& options = {});

}  // namespace hanimcap::solve
