#include "pipeline/session_calibration.h"

#include <algorithm>
#include <chrono>
#include <future>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "calib/camera_lens.h"
#include "capture/apriltag_family.h"
#include "capture/clock_alignment.h"
#include "capture/frame_sync.h"
#include "capture/session_reader.h"
#include "pipeline/option_error.h"
#include "util/option_check.h"
#include "util/version.h"

namespace hanimcap::pipeline {
namespace {

// A line for each step after the detection (the progress display's place).
void Stage(const Observer& observer, const std::string& line) { observer.Stage("calibrate: " + line); }

// The board file, refused unless every tag of it can be told from the others and hanimcap detects
// its family.
calib::Board ReadDetectableBoard(const std::string& board_file) {
  const calib::Board board = calib::ReadBoard(board_file);
  try {
    calib::CheckDecodable(board);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("board file " + board_file + ": " + e.what());
  }
  if (!capture::IsDetectableFamily(board.family))
    throw std::runtime_error("board file " + board_file + ": family " + board.family +
                             " is not one hanimcap detects (tag36h11, tagStandard41h12)");
  return board;
}

// Refuses a world that is neither the floor nor a camera of the session.
void CheckWorld(const std::string& world, const capture::SessionReader& reader) {
  if (world == "floor" || reader.FindCamera(world) >= 0) return;
  std::string names;
  for (const capture::CameraInfo& c : reader.cameras()) names += " " + c.name;
  throw OptionError("world",
                    "--world " + world + ": neither floor nor a camera of the session (" + names.substr(1) + ")");
}

// `lenses`: per camera, the lens the corners are refined with (none when empty).
BoardDetection DetectBoard(capture::SessionReader& reader, const calib::Board& board,
                           const std::vector<capture::LensUndistortion>& lenses, const std::string& label,
                           const Observer& observer) {
  const auto start = std::chrono::steady_clock::now();
  capture::DetectPipelineOptions options;
  options.tracker.detector.family = board.family;
  options.lens = lenses;
  const size_t n = reader.cameras().size();
  BoardDetection d;
  d.views_per_camera.assign(n, 0);
  d.last_t_ns.assign(n, 0);
  d.any_frame.assign(n, false);
  capture::ClockAlignment clocks(static_cast<int>(n));
  d.stats = capture::DetectSession(
      reader, options,
      [&](const capture::FrameDetections& frame, const capture::Frame& data) {
        clocks.Add(frame.camera, data);
        if (!d.any_frame[frame.camera] || frame.t_ns > d.last_t_ns[frame.camera])
          d.last_t_ns[frame.camera] = frame.t_ns;
        d.any_frame[frame.camera] = true;
        if (std::optional<calib::BoardView> view = calib::ExtractBoardView(board, frame)) {
          view->camera = frame.camera;
          ++d.views_per_camera[frame.camera];
          d.views.push_back(std::move(*view));
        }
      },
      [&](int done, int total) { observer.Progress(label, done, total); });
  observer.End(label);
  // Views of several cameras are matched by time: every camera's clock onto the host's.
  d.clock_shift_ns = clocks.Shifts();
  for (calib::BoardView& v : d.views) v.t_ns += d.clock_shift_ns[v.camera];
  for (size_t c = 0; c < n; ++c) d.last_t_ns[c] += d.clock_shift_ns[c];
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return d;
}

std::string ViewCounts(const BoardDetection& d, const std::vector<capture::CameraInfo>& cameras) {
  std::vector<std::string> counts;
  for (size_t c = 0; c < cameras.size(); ++c)
    counts.push_back(fmt::format("{} {}", cameras[c].name, d.views_per_camera[c]));
  return fmt::format("{} frames ({}) of {}", d.views.size(), fmt::join(counts, ", "), d.stats.frames);
}

// The stage lines of a detection: the views per camera, and each camera's clock against the first's.
void StateDetection(const BoardDetection& d, const std::vector<capture::CameraInfo>& cameras,
                    const Observer& observer) {
  Stage(observer, "board seen in " + ViewCounts(d, cameras));
  std::vector<std::string> shifts;
  for (size_t c = 1; c < cameras.size(); ++c)
    shifts.push_back(fmt::format("{} {:+.1f} ms", cameras[c].name, 1e-6 * (d.clock_shift_ns[0] - d.clock_shift_ns[c])));
  if (!shifts.empty())
    Stage(observer, fmt::format("device clocks against {}'s (from the host timestamps): {}", cameras[0].name,
                                fmt::join(shifts, ", ")));
}

// The message of a library exception without the function's name in front ("CalibrateRig: ...").
std::string Reason(const std::exception& e) {
  std::string s = e.what();
  const size_t colon = s.find(": ");
  if (colon != std::string::npos && s.find(' ') > colon && s.substr(0, colon).find("Calibrate") == 0)
    s.erase(0, colon + 2);
  return s;
}

// Whether the board is detected a second time, its corners refined with each camera's lens as the
// first intrinsics estimate it (capture::CornerRefineOptions::lens). The first pass fits the
// tags' edges as straight lines in the image, where the lens bends them, which puts every corner
// outward: on a fisheye enough to miss the intrinsics' targets, on the pinhole webcams this project
// calibrates by less than the corner noise, so they keep the single detection and its time (a second
// pass doubles the detection, the larger part of the calibration's time). The first intrinsics
// suffice for the lens: what is removed is the edges' curvature, which a lens a few tenths of a
// percent off gets wrong by as little. Figures: docs/BENCHMARKS.md, "Calibration".
bool DetectWithLenses(calib::CameraModel model) { return model == calib::CameraModel::kFisheyeEquidistant; }

// Each camera's intrinsics, one thread per camera. A camera that cannot be calibrated ends the
// command, after all were tried, with every such camera's reason.
std::vector<std::optional<calib::IntrinsicsResult>> CalibrateCameras(const calib::Board& board, const BoardDetection& d,
                                                                     const std::vector<capture::CameraInfo>& cameras,
                                                                     const calib::IntrinsicsOptions& options,
                                                                     const Observer& observer) {
  std::vector<std::future<calib::IntrinsicsResult>> jobs;
  for (size_t c = 0; c < cameras.size(); ++c) {
    std::vector<calib::BoardView> views;
    for (const calib::BoardView& v : d.views)
      if (v.camera == static_cast<int>(c)) views.push_back(v);
    jobs.push_back(std::async(std::launch::async, [&board, &options, camera = cameras[c], views = std::move(views)] {
      calib::IntrinsicsResult r = calib::CalibrateIntrinsics(board, views, camera.width, camera.height, options);
      r.camera.name = camera.name;
      return r;
    }));
  }
  std::vector<std::optional<calib::IntrinsicsResult>> results(cameras.size());
  std::string failures;
  for (size_t c = 0; c < cameras.size(); ++c) {
    try {
      results[c] = jobs[c].get();
      Stage(observer, fmt::format("intrinsics of {}: RMS {:.3f} px from {} of {} views", cameras[c].name,
                                  results[c]->rms_px, results[c]->used_views.size(), d.views_per_camera[c]));
    } catch (const std::exception& e) {
      failures += fmt::format("\n  camera {} ({} frames show the board): {}", cameras[c].name, d.views_per_camera[c],
                              Reason(e));
    }
  }
  if (!failures.empty())
    throw std::runtime_error("cannot calibrate the intrinsics of every camera; nothing written:" + failures);
  return results;
}

// The board detected, and every camera's intrinsics calibrated from it; for lenses that bend the
// tags' edges, both twice (DetectWithLenses). Fills out's detection and intrinsics.
void CalibrateEveryCamera(capture::SessionReader& reader, const calib::Board& board,
                          const SessionCalibrationOptions& options, SessionCalibration* out) {
  const std::vector<capture::CameraInfo>& cameras = reader.cameras();
  BoardDetection& d = out->detection;
  d = DetectBoard(reader, board, {}, "detect", options.observer);
  StateDetection(d, cameras, options.observer);
  Stage(options.observer, fmt::format("intrinsics of {} camera{} ({})", cameras.size(), cameras.size() == 1 ? "" : "s",
                                      calib::CameraModelName(options.intrinsics.model)));
  out->intrinsics = CalibrateCameras(board, d, cameras, options.intrinsics, options.observer);
  if (!DetectWithLenses(options.intrinsics.model)) return;
  std::vector<capture::LensUndistortion> lenses;
  for (const auto& r : out->intrinsics) lenses.push_back(calib::LensOf(r->camera));
  reader.Rewind();
  const double first_seconds = d.seconds;
  d = DetectBoard(reader, board, lenses, "detect with the lenses", options.observer);
  d.seconds += first_seconds;
  Stage(options.observer, "with each camera's lens, board seen in " + ViewCounts(d, cameras));
  out->intrinsics = CalibrateCameras(board, d, cameras, options.intrinsics, options.observer);
}

// The floor frames: per camera (their clocks need not agree), those taken in the last
// `floor_seconds` before the recording ended, which is about half a frame period after the
// camera's last frame. Counting from the last frame itself would take in, at a low frame rate, a
// frame in which the board is still being put down. Returns the seqs for RigCalibrationOptions;
// *rig_views drops any view outside its camera's window whose seq is among them (cameras whose
// seq counters are far apart), since CalibrateRig would take its instant for a floor one.
std::vector<uint64_t> FloorSeqs(const BoardDetection& d, const std::vector<capture::CameraInfo>& cameras,
                                double floor_seconds, std::vector<calib::BoardView>* rig_views, int* dropped) {
  std::vector<int64_t> start(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c)
    start[c] = d.last_t_ns[c] - std::llround(floor_seconds * 1e9) + capture::HalfFramePeriodNs(cameras[c].fps);
  auto on_floor = [&](const calib::BoardView& v) { return v.t_ns > start[v.camera]; };
  std::set<uint64_t> seqs;
  for (const calib::BoardView& v : d.views)
    if (on_floor(v)) seqs.insert(v.seq);
  *dropped = 0;
  for (const calib::BoardView& v : d.views) {
    if (!on_floor(v) && seqs.count(v.seq)) {
      ++*dropped;
      continue;
    }
    rig_views->push_back(v);
  }
  return {seqs.begin(), seqs.end()};
}

// The bundle adjustment's settings: the world, the intrinsics' refinement, and the instants' sync
// tolerance, at most half a frame period of the fastest camera so that two frames of one camera are
// never one instant.
calib::RigCalibrationOptions RigOptions(const SessionCalibrationOptions& options,
                                        const std::vector<capture::CameraInfo>& cameras) {
  calib::RigCalibrationOptions rig_options;
  rig_options.world = options.world;
  rig_options.refine_intrinsics = options.refine_intrinsics;
  rig_options.fit_k3 = options.intrinsics.fit_k3;
  double max_fps = 0;
  for (const capture::CameraInfo& c : cameras) max_fps = std::max(max_fps, c.fps);
  if (max_fps > 0)
    rig_options.sync_tolerance_ns =
        std::min<int64_t>(rig_options.sync_tolerance_ns, capture::HalfFramePeriodNs(max_fps));
  rig_options.num_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return rig_options;
}

// The views the bundle adjustment gets: all of them in a camera's world; on the floor, all but those
// that would be taken for floor views, with the floor's seqs set in *rig_options.
std::vector<calib::BoardView> RigViews(const SessionCalibrationOptions& options,
                                       const std::vector<capture::CameraInfo>& cameras,
                                       calib::RigCalibrationOptions* rig_options, SessionCalibration* out) {
  if (options.world != "floor") return out->detection.views;
  std::vector<calib::BoardView> rig_views;
  int dropped = 0;
  rig_options->floor_seqs = FloorSeqs(out->detection, cameras, options.floor_seconds, &rig_views, &dropped);
  if (dropped > 0)
    out->warnings.push_back(fmt::format(
        "{} board view{} left out of the rig: their seq is also that of another camera's floor frame (the cameras' "
        "frame counters are far apart)",
        dropped, dropped == 1 ? "" : "s"));
  Stage(options.observer,
        fmt::format("floor: {} frame seqs in the last {:g} s", rig_options->floor_seqs.size(), options.floor_seconds));
  return rig_views;
}

// The bundle adjustment; a failure says what to change (the floor's time window, or a camera world).
calib::RigCalibrationResult CalibrateRigOrSayWhy(const calib::Board& board, const SessionCalibration& calibration,
                                                 const std::vector<calib::BoardView>& rig_views,
                                                 const calib::RigCalibrationOptions& rig_options,
                                                 const SessionCalibrationOptions& options) {
  std::vector<calib::Camera> initial;
  for (const auto& r : calibration.intrinsics) initial.push_back(r->camera);
  Stage(options.observer, fmt::format("rig: bundle adjustment{}, world = {}",
                                      options.refine_intrinsics ? " with the intrinsics" : "", options.world));
  try {
    return calib::CalibrateRig(board, initial, rig_views, rig_options);
  } catch (const std::invalid_argument& e) {
    std::string hint;
    if (options.world == "floor")
      hint = fmt::format(
          " (the floor frames are those of the last {:g} s of each camera: --floor-seconds; or calibrate "
          "in a camera's frame with --world {})",
          options.floor_seconds, calibration.camera_names[0]);
    throw std::runtime_error("cannot calibrate the rig: " + Reason(e) + hint);
  }
}

// A warning for every camera the bundle adjustment left out, saying what to record, and the rig's
// own warnings.
void WarnAboutLeftOutCameras(const capture::SessionReader& reader, const std::vector<calib::BoardView>& rig_views,
                             const calib::RigCalibrationOptions& rig_options, SessionCalibration* out) {
  const calib::RigCalibrationResult& rig = out->rig_calibration;
  const std::set<uint64_t> floor_seqs(rig_options.floor_seqs.begin(), rig_options.floor_seqs.end());
  for (size_t i = 0; i < rig.excluded_cameras.size(); ++i) {
    const std::string& name = rig.excluded_cameras[i];
    const int c = reader.FindCamera(name);
    // The floor's world is built by the cameras tied to the floor; say so when this one is not.
    const bool saw_floor = std::any_of(rig_views.begin(), rig_views.end(), [&](const calib::BoardView& v) {
      return v.camera == c && floor_seqs.count(v.seq);
    });
    out->warnings.push_back(
        fmt::format("camera {} is NOT in the rig: {}{}. The rig file holds the other cameras. Show the board to {} and "
                    "a calibrated "
                    "camera at the same time, then calibrate again",
                    name, rig.excluded_reasons[i],
                    out->world == "floor" && !saw_floor ? ", and it did not see the board on the floor" : "", name));
  }
  for (const std::string& w : rig.warnings)
    if (w.rfind("camera ", 0) != 0) out->warnings.push_back("rig: " + w);  // cameras left out are said above
}

// The rig as written: the bundle adjustment's cameras, with each camera's own std devs when the
// intrinsics were not refined there.
calib::Rig WrittenRig(const capture::SessionReader& reader, const SessionCalibration& calibration,
                      bool refine_intrinsics) {
  calib::Rig rig = calibration.rig_calibration.rig;
  rig.created_by = util::CreatedBy("calibrate");
  for (calib::RigCamera& rc : rig.cameras) {
    const calib::IntrinsicsResult& in = *calibration.intrinsics[reader.FindCamera(rc.camera.name)];
    if (!refine_intrinsics) {
      rc.intrinsics_std = in.intrinsics_std;
      rc.distortion_std = in.distortion_std;
    }
  }
  return rig;
}

}  // namespace

void SessionCalibrationOptions::Check() const {
  util::CheckOption(floor_seconds > 0, "SessionCalibrationOptions::floor_seconds", floor_seconds, "must be positive");
  util::CheckOption(!world.empty(), "SessionCalibrationOptions::world", world, "must be floor or a camera's name");
  intrinsics.Check();
}

SessionCalibration CalibrateSession(const std::string& session, const std::string& board_file,
                                    const SessionCalibrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  options.Check();
  const calib::Board board = ReadDetectableBoard(board_file);
  capture::SessionReaderOptions reader_options;
  reader_options.decode = false;  // the pipeline's workers decode, one per camera
  capture::SessionReader reader(session, reader_options);
  CheckWorld(options.world, reader);

  SessionCalibration out{session, board_file, board, options.world};
  for (const capture::CameraInfo& c : reader.cameras()) out.camera_names.push_back(c.name);
  CalibrateEveryCamera(reader, board, options, &out);
  calib::RigCalibrationOptions rig_options = RigOptions(options, reader.cameras());
  const std::vector<calib::BoardView> rig_views = RigViews(options, reader.cameras(), &rig_options, &out);
  out.intrinsics_refined = options.refine_intrinsics;
  out.rig_calibration = CalibrateRigOrSayWhy(board, out, rig_views, rig_options, options);
  WarnAboutLeftOutCameras(reader, rig_views, rig_options, &out);
  out.rig = WrittenRig(reader, out, options.refine_intrinsics);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace hanimcap::pipeline
