// A rendered calibration session: an AprilGrid board (calib/board.h) carried through the views of a
// rig's cameras (synth/board_motion.h), in the same room, light and sensor as the tagged figure
// (synth/studio.h), written as a capture session with its truth (docs/SYNTH.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/board.h"
#include "calib/rig.h"
#include "synth/board_motion.h"
#include "synth/ray_map.h"
#include "synth/scene.h"
#include "synth/session_render.h"
#include "synth/tag_pattern.h"
#include "synth/tag_truth.h"

namespace synth {

// The board as printed: each tag the family's image (its white border included) on a white card,
// the page `hanimcap board` prints it on (calib::LayOutBoard; its text and ruler are left out).
struct BoardPrint {
  calib::Board board;
  std::vector<TagPattern> patterns;          // per tag, in id order
  std::vector<Eigen::Vector3d> tag_centres;  // board frame
  Eigen::Vector2d card_min, card_max;        // the page in the board frame (x, y), metres
};

// Throws std::invalid_argument for a board that cannot be printed (calib::CheckDecodable,
// calib::LayOutBoard).
BoardPrint MakeBoardPrint(const calib::Board& board);

// The board at T_world_board as `camera` sees it: its tags (index = id - first_id) and its card,
// whose back is plain (TagMaterials::backing).
CameraScene MakeBoardScene(const BoardPrint& print, const Eigen::Isometry3d& T_world_board, const calib::RigCamera& camera,
                           const Lighting& lighting, const TagMaterials& materials = {});

// The truth of every tag whose four corners lie in front of `camera` (TagTruth::tag = id -
// first_id): calib::TagCorners through T_world_board and the camera model.
std::vector<TagTruth> BoardTruth(const BoardPrint& print, const Eigen::Isometry3d& T_world_board,
                                 const calib::RigCamera& camera, const RayMap& map, const CameraScene& scene,
                                 const TruthOptions& options = {});

// Renders `motion` of `board` seen by every camera of `rig` into a new session folder. The options
// are RenderSession's; frames 0 renders the whole motion (duration * fps + 1 frames), more frames
// than that hold the last pose. Throws like RenderSession.
SessionRenderSummary RenderBoardSession(const std::string& folder, const calib::Board& board, const calib::Rig& rig,
                                        const BoardMotion& motion, const SessionRenderOptions& options);

}  // namespace synth
