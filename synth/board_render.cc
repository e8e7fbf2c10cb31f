#include "synth/board_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "calib/board_print.h"
#include "capture/session_format.h"
#include "synth/session_output.h"
#include "synth/studio.h"

namespace hanimcap::synth {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The card lies this far behind the printed face (about a sheet of paper), so that a tag is always
// nearer than the card from the front and the card nearer from behind.
constexpr double kCardDepth = 1e-4;

json Rows(const Eigen::Isometry3d& T) {
  json rows = json::array();
  const Eigen::Matrix4d m = T.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

const char* PurposeName(BoardKey::Purpose p) {
  switch (p) {
    case BoardKey::Purpose::kCamera:
      return "camera";
    case BoardKey::Purpose::kPair:
      return "pair";
    case BoardKey::Purpose::kFloor:
      return "floor";
    case BoardKey::Purpose::kWaypoint:
      break;
  }
  return "waypoint";
}

// `options` with frames 0 meaning the whole motion (duration * fps + 1 frames), checked.
SessionRenderOptions WholeMotionOptions(const BoardMotion& motion, const SessionRenderOptions& options) {
  SessionRenderOptions o = options;
  if (motion.keys.empty()) throw std::invalid_argument("the board motion has no poses");
  if (o.frames == 0 && o.fps > 0) o.frames = static_cast<int>(std::floor(motion.duration * o.fps + 1e-9)) + 1;
  o.Check();
  return o;
}

// The truth files written as the session starts (the board's, truth/render.json) and the two
// written frame by frame: the board's lines (BoardSessionTruth::lines_path) and its poses.
struct TruthStreams {
  fs::path truth_dir;
  std::ofstream lines, poses;
};

// Throws capture::SessionError when a truth file cannot be written.
TruthStreams StartTruth(const std::string& folder, const BoardSessionTruth& truth, const SessionRenderOptions& o,
                        const std::vector<CameraTimeline>& timelines, const calib::Rig& rig) {
  const fs::path dir(folder);
  TruthStreams out;
  out.truth_dir = dir / "truth";
  for (const auto& [path, text] : truth.files) WriteTextFile((dir / path).string(), text);
  WriteRenderJson((out.truth_dir / "render.json").string(), o, timelines, rig);
  out.lines.open(dir / truth.lines_path, std::ios::binary);
  out.poses.open(out.truth_dir / "board_poses.jsonl", std::ios::binary);
  if (!out.lines || !out.poses)
    throw capture::SessionError("cannot write the truth files in " + out.truth_dir.string());
  return out;
}

// The line of truth/board_poses.jsonl of frame k: the board at T_world_board, held at `key` (-1:
// moving).
std::string PoseLine(const BoardMotion& motion, int k, int64_t t_ns, const Eigen::Isometry3d& T_world_board, int key) {
  json pose_line = {{"seq", k}, {"t_true_ns", t_ns}, {"T_world_board", Rows(T_world_board)}};
  pose_line["held"] = key >= 0;
  pose_line["purpose"] = key >= 0 ? PurposeName(motion.keys[key].purpose) : "moving";
  return pose_line.dump();
}

// The board poses a frame's image averages: its pose at `t`, or with motion blur one per sub-frame
// over the exposure.
std::vector<Eigen::Isometry3d> ExposurePoses(const BoardMotion& motion, double t,
                                             const Eigen::Isometry3d& T_world_board, const SessionRenderOptions& o) {
  std::vector<Eigen::Isometry3d> subframes;
  if (o.blur_samples == 1) {
    subframes.push_back(T_world_board);
  } else {
    for (int s = 0; s < o.blur_samples; ++s)
      subframes.push_back(motion.PoseAt(t + ((s + 0.5) / o.blur_samples - 0.5) * o.exposure));
  }
  return subframes;
}

// What every camera's frame k is rendered from.
struct BoardFrame {
  int k = 0;
  Eigen::Isometry3d T_world_board;
  std::vector<Eigen::Isometry3d> subframes;  // ExposurePoses
};

// Frame k of every camera: its truth line and, unless the camera dropped it, its image.
void RenderBoardFrame(const BoardPrint& print, const BoardSessionTruth& truth, const calib::Rig& rig,
                      const RoomViews& views, const std::vector<CameraTimeline>& timelines,
                      const SessionRenderOptions& o, const BoardFrame& frame, capture::SessionWriter* writer,
                      std::ofstream* lines_out, SessionRenderSummary* summary, std::vector<uint8_t>* gray) {
  const int k = frame.k;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const calib::RigCamera& camera = rig.cameras[c];
    const FrameTiming& ft = timelines[c].frames[k];
    const CameraScene scene = MakeBoardScene(print, frame.T_world_board, camera, o.studio.lighting, o.studio.materials);
    *lines_out << truth.line(camera, k, ft, frame.T_world_board, scene, views.rays[c]) << "\n";
    if (ft.dropped) {
      ++summary->images_dropped;
      continue;
    }
    const auto start = std::chrono::steady_clock::now();
    std::vector<CameraScene> scenes;
    if (o.blur_samples == 1) {
      scenes.push_back(scene);
    } else {
      for (const Eigen::Isometry3d& T : frame.subframes)
        scenes.push_back(MakeBoardScene(print, T, camera, o.studio.lighting, o.studio.materials));
    }
    WriteImage(writer, camera, static_cast<int>(c), k, ft,
               RenderScenes(views.rays[c], views.backgrounds[c], scenes, o.studio.raster), o, gray);
    summary->render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++summary->images_written;
  }
}

// truth/floor.json: the frames in which the board lay on the floor and, if it did, its pose there
// (`floor_key`) and the cameras that saw it.
void WriteFloorJson(const fs::path& truth_dir, const BoardMotion& motion, const calib::Rig& rig,
                    const json& floor_frames, int floor_key) {
  json floor = {{"format", "hanimcap-board-floor"}, {"version", 1}, {"frames", floor_frames}};
  if (floor_key >= 0) {
    const BoardKey& fk = motion.keys[floor_key];
    json cams = json::array();
    for (int c : fk.cameras) cams.push_back(rig.cameras[c].camera.name);
    floor["T_world_board"] = Rows(fk.T_world_board);
    floor["cameras"] = cams;
  }
  WriteTextFile((truth_dir / "floor.json").string(), floor.dump(2) + "\n");
}

}  // namespace

BoardPrint MakeBoardPrint(const calib::Board& board) {
  calib::CheckDecodable(board);
  const calib::BoardPage page = calib::LayOutBoard(board);
  BoardPrint print;
  print.square_size = board.tag_size;
  // The family's image alone: its white border is the tag's own, the card is the rest of the paper.
  TagPrintOptions no_margin;
  no_margin.margin_cells = 0;
  for (int i = 0; i < calib::NumTags(board); ++i) {
    const std::array<Eigen::Vector3d, 4> corners = calib::TagCorners(board, board.first_id + i);
    print.patterns.push_back(MakeTagPattern(board.family, board.first_id + i, board.tag_size, no_margin));
    print.tag_centres.push_back(0.5 * (corners[0] + corners[2]));
  }
  // The page's corners (mm from its top-left, y down) in the board frame: calib::BoardToPage inverted.
  print.card_min = Eigen::Vector2d(-page.origin_mm.x(), page.origin_mm.y() - page.height_mm) / 1000;
  print.card_max = Eigen::Vector2d(page.width_mm - page.origin_mm.x(), page.origin_mm.y()) / 1000;
  return print;
}

CameraScene MakeBoardScene(const BoardPrint& print, const Eigen::Isometry3d& T_world_board,
                           const calib::RigCamera& camera, const Lighting& lighting, const TagMaterials& materials) {
  CameraScene scene;
  scene.lighting = lighting;
  scene.materials = materials;
  const Eigen::Isometry3d T_cam_board = camera.T_world_cam.inverse() * T_world_board;
  const Eigen::Matrix3d R = T_cam_board.rotation();
  scene.to_light_cam = camera.T_world_cam.rotation().transpose() * lighting.to_light;
  for (size_t i = 0; i < print.patterns.size(); ++i) {
    scene.tags.push_back(MakeTagView(static_cast<int>(i), print.patterns[i], print.square_size / 2,
                                     T_cam_board * print.tag_centres[i], R));
  }
  const Eigen::Vector2d mid = 0.5 * (print.card_min + print.card_max), half = 0.5 * (print.card_max - print.card_min);
  Eigen::Isometry3d T_world_card = T_world_board;
  T_world_card.translation() = T_world_board * Eigen::Vector3d(mid.x(), mid.y(), -kCardDepth);
  scene.cards.push_back(MakeCardView(T_world_card, half.x(), half.y(), camera));
  return scene;
}

std::vector<TagTruth> BoardTruth(const BoardPrint& print, const Eigen::Isometry3d& T_world_board,
                                 const calib::RigCamera& camera, const RayMap& map, const CameraScene& scene,
                                 const TruthOptions& options) {
  std::vector<TagTruth> out;
  const double h = print.square_size / 2;
  for (int i = 0; i < static_cast<int>(print.patterns.size()); ++i) {
    // calib::TagCorners' order: bottom-left, bottom-right, top-right, top-left as printed.
    const Eigen::Vector3d& c = print.tag_centres[i];
    const std::array<Eigen::Vector3d, 4> corners = {c + Eigen::Vector3d(-h, -h, 0), c + Eigen::Vector3d(h, -h, 0),
                                                    c + Eigen::Vector3d(h, h, 0), c + Eigen::Vector3d(-h, h, 0)};
    TagTruth t;
    t.tag = i;
    bool in_front = true;
    for (int k = 0; k < 4 && in_front; ++k)
      in_front = calib::ProjectWorldPoint(camera, T_world_board * corners[k], &t.corners[k]);
    if (!in_front) continue;
    t.visibility = TagVisibility(scene, camera, map, i, options.visibility_grid);
    out.push_back(t);
  }
  return out;
}

SessionRenderSummary RenderPrintSession(const std::string& folder, const BoardPrint& print,
                                        const BoardSessionTruth& truth, const calib::Rig& rig,
                                        const BoardMotion& motion, const SessionRenderOptions& options) {
  const SessionRenderOptions o = WholeMotionOptions(motion, options);
  CheckNewSession(folder);
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  const RoomViews views = MakeRoomViews(rig, o.seed, o.studio);
  const int num_cameras = static_cast<int>(rig.cameras.size());
  const std::vector<CameraTimeline> timelines = PlanFrames(num_cameras, o.frames, o.fps, o.timing, o.seed);
  const std::unique_ptr<capture::SessionWriter> writer = OpenRenderedSession(folder, rig, o, "");
  TruthStreams out = StartTruth(folder, truth, o, timelines, rig);

  SessionRenderSummary summary;
  summary.frames = o.frames;
  summary.cameras = num_cameras;
  std::vector<uint8_t> gray;
  json floor_frames = json::array();
  int floor_key = -1;
  for (int k = 0; k < o.frames; ++k) {
    // A frame that no camera records (TimingOptions::recorded) leaves no truth either.
    if (std::all_of(timelines.begin(), timelines.end(), [k](const CameraTimeline& l) { return l.frames[k].dropped; }))
      continue;
    const int64_t t_ns = timelines[0].frames[k].t_true_ns;
    const double t = t_ns * 1e-9;
    BoardFrame frame{k, motion.PoseAt(t), {}};
    const int key = motion.KeyAt(t);
    if (key >= 0 && motion.keys[key].purpose == BoardKey::Purpose::kFloor) {
      floor_frames.push_back(k);
      floor_key = key;
    }
    out.poses << PoseLine(motion, k, t_ns, frame.T_world_board, key) << "\n";
    frame.subframes = ExposurePoses(motion, t, frame.T_world_board, o);
    RenderBoardFrame(print, truth, rig, views, timelines, o, frame, writer.get(), &out.lines, &summary, &gray);
    out.lines.flush();
    out.poses.flush();
    if (o.progress) o.progress(k + 1, o.frames);
  }
  WriteFloorJson(out.truth_dir, motion, rig, floor_frames, floor_key);
  out.lines.close();
  out.poses.close();
  if (!out.lines || !out.poses)
    throw capture::SessionError("cannot write the truth files in " + out.truth_dir.string());
  if (!writer->Close()) throw capture::SessionError(writer->error());
  if (summary.images_written > 0) summary.ms_per_image = 1e3 * summary.render_seconds / summary.images_written;
  return summary;
}

SessionRenderSummary RenderBoardSession(const std::string& folder, const calib::Board& board, const calib::Rig& rig,
                                        const BoardMotion& motion, const SessionRenderOptions& options) {
  const BoardPrint print = MakeBoardPrint(board);
  BoardSessionTruth truth;
  const std::string yaml = calib::BoardToYaml(board);
  truth.files = {{"board.yaml", yaml}, {"truth/board.yaml", yaml}};
  truth.lines_path = "truth/tags.jsonl";
  truth.line = [&](const calib::RigCamera& camera, int seq, const FrameTiming& timing,
                   const Eigen::Isometry3d& T_world_board, const CameraScene& scene, const RayMap& rays) {
    std::vector<TagLineEntry> tags;
    for (const TagTruth& tt : BoardTruth(print, T_world_board, camera, rays, scene, options.studio.truth)) {
      tags.push_back({board.family, board.first_id + tt.tag, tt.corners, tt.visibility});
    }
    return TagsLine(camera.camera.name, seq, timing, tags);
  };
  return RenderPrintSession(folder, print, truth, rig, motion, options);
}

}  // namespace hanimcap::synth
