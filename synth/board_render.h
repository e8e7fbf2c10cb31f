// A rendered calibration session: an AprilGrid board (calib/board.h) carried through the views of a
// rig's cameras (synth/board_motion.h), in the same room, light and sensor as the tagged figure
// (synth/studio.h), written as a capture session with its truth (docs/SYNTH.md). The loop is
// RenderPrintSession's, which a chessboard session (synth/chessboard_render.h) shares.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/board.h"
#include "calib/rig.h"
#include "synth/board_motion.h"
#include "synth/frame_timing.h"
#include "synth/ray_map.h"
#include "synth/scene.h"
#include "synth/session_render.h"
#include "synth/tag_pattern.h"
#include "synth/tag_truth.h"

namespace hanimcap::synth {

// A printed board: black squares on a white card, each square drawn from a pattern: an AprilTag's
// image (its white border included), or one black cell (a chessboard's square,
// synth/chessboard_render.h).
struct BoardPrint {
  std::vector<TagPattern> patterns;          // per square (an AprilGrid's: per tag, in id order)
  std::vector<Eigen::Vector3d> tag_centres;  // board frame
  double square_size = 0;                    // metres: every black square's edge (a tag's size)
  Eigen::Vector2d card_min, card_max;        // the card in the board frame (x, y), metres
};

// An AprilGrid on the page `hanimcap board` prints it on (calib::LayOutBoard; its text and ruler
// are left out). Throws std::invalid_argument for a board that cannot be printed
// (calib::CheckDecodable, calib::LayOutBoard).
BoardPrint MakeBoardPrint(const calib::Board& board);

// The board at T_world_board as `camera` sees it: its tags (index = id - first_id) and its card,
// whose back is plain (TagMaterials::backing).
CameraScene MakeBoardScene(const BoardPrint& print, const Eigen::Isometry3d& T_world_board,
                           const calib::RigCamera& camera, const Lighting& lighting,
                           const TagMaterials& materials = {});

// The truth of every tag whose four corners lie in front of `camera` (TagTruth::tag = id -
// first_id, the index into print.patterns): its black square's corners in calib::TagCorners' order
// through T_world_board and the camera model.
std::vector<TagTruth> BoardTruth(const BoardPrint& print, const Eigen::Isometry3d& T_world_board,
                                 const calib::RigCamera& camera, const RayMap& map, const CameraScene& scene,
                                 const TruthOptions& options = {});

// What a board session writes about its board, besides what every board session writes (the
// images, rig.yaml, truth/board_poses.jsonl, truth/floor.json and truth/render.json).
struct BoardSessionTruth {
  std::vector<std::pair<std::string, std::string>> files;  // path in the session folder, text
  std::string lines_path;  // in the session folder: one line per camera and recorded frame
  // The line (without its newline) of `camera` at frame `seq`, the board at T_world_board seen as
  // `scene` through `rays`.
  std::function<std::string(const calib::RigCamera& camera, int seq, const FrameTiming& timing,
                            const Eigen::Isometry3d& T_world_board, const CameraScene& scene, const RayMap& rays)>
      line;
};

// The one renderer of board sessions (RenderBoardSession, RenderChessboardSession): `print`
// carried through `motion`, so that two prints under the same motion, rig and options get the same
// frame timing, room, noise draws and board pose per frame. Options and errors as
// RenderBoardSession.
SessionRenderSummary RenderPrintSession(const std::string& folder, const BoardPrint& print,
                                        const BoardSessionTruth& truth, const calib::Rig& rig,
                                        const BoardMotion& motion, const SessionRenderOptions& options);

// Renders `motion` of `board` seen by every camera of `rig` into a new session folder. The options
// are RenderSession's; frames 0 renders the whole motion (duration * fps + 1 frames), more frames
// than that hold the last pose. Throws like RenderSession.
SessionRenderSummary RenderBoardSession(const std::string& folder, const calib::Board& board, const calib::Rig& rig,
                                        const BoardMotion& motion, const SessionRenderOptions& options);

}  // namespace hanimcap::synth
