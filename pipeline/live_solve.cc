#include "pipeline/live_solve.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "capture/clock_alignment.h"
#include "capture/detect_pipeline.h"
#include "capture/frame_sync.h"
#include "capture/gray_decoder.h"
#include "capture/tag_tracker.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "pipeline/session_solve.h"
#include "solve/instant_observations.h"
#include "solve/motion_tracker.h"
#include "solve/pose_solver.h"
#include "util/cpu_time.h"
#include "util/option_check.h"

namespace hanimcap::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Pushed {
  capture::Frame frame;
  int64_t t_ns = 0;  // on the common clock: device t_ns + the camera's clock shift when pushed
  Clock::time_point pushed;
};

struct Detected {
  capture::FrameDetections detections;  // t_ns on the common clock
  cv::Mat gray;
  Clock::time_point pushed, detected;
};

}  // namespace

struct LiveSolver::State {
  State(const calib::Rig& full_rig, const hanim::Subject& subject_in, std::vector<capture::CameraInfo> cameras_in,
        const LiveSolveOptions& options_in)
      : cameras(std::move(cameras_in)),
        camera_names(Names(cameras)),
        rig(SelectCameras(full_rig, "given", camera_names, {})),
        subject(subject_in),
        body(hanim::MakeBody(subject)),
        tags(hanim::PlaceTags(body, subject.markers)),
        solver(body, tags, rig, options_in.motion.solver),
        options(options_in),
        family(MarkerFamily(subject.markers, "the subject's marker set")),
        input(cameras.size()),
        clocks(static_cast<int>(cameras.size())),
        preview(cameras.size()),
        search(SearchOptions(options_in, family)),
        tracker(solver, MotionOptions()),
        newest_t(rig.cameras.size(), std::numeric_limits<int64_t>::min()) {
    for (const capture::CameraInfo& c : cameras) fps = std::max(fps, c.fps);
    if (!(fps > 0)) fps = 30;  // cameras without a nominal rate: the common webcam rate
    tolerance_ns = options.sync_tolerance_ns > 0 ? options.sync_tolerance_ns : capture::HalfFramePeriodNs(fps);
    for (const std::string& name : camera_names) rig_index.push_back(rig.Find(name));
    const hanim::Skeleton& skeleton = body.skeleton();
    solution.motion.loa = skeleton.loa();
    solution.motion.table = skeleton.table();
    solution.motion.fps = fps;
  }

  static std::vector<std::string> Names(const std::vector<capture::CameraInfo>& cameras) {
    std::vector<std::string> names;
    for (const capture::CameraInfo& c : cameras) names.push_back(c.name);
    return names;
  }

  void Fail(std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!error) error = std::move(e);
    input_ready.notify_all();
    detected_ready.notify_all();
    detected_space.notify_all();
  }

  static capture::TagSearchOptions SearchOptions(const LiveSolveOptions& o, const std::string& family) {
    capture::TagSearchOptions search = o.search;
    search.family = family;
    return search;
  }
  // options.motion, with the predicted sightings searched in the frames of the instant stepping.
  solve::MotionSolveOptions MotionOptions() {
    solve::MotionSolveOptions m = options.motion;
    if (options.predicted_sightings && m.method == solve::SolveMethod::kReprojection)
      m.find_predicted = [this](const solve::InstantObservations&, const std::vector<solve::PredictedSighting>& p) {
        std::vector<solve::TagSighting> out;
        for (size_t c = 0; c < stepping_gray.size(); ++c) {
          if (stepping_gray[c].empty()) continue;
          const std::vector<solve::TagSighting> found =
              SearchPredictedSightings(search, stepping_gray[c], capture::EstimateImageNoise(stepping_gray[c]),
                                       static_cast<int>(c), p, subject.markers, &predicted);
          out.insert(out.end(), found.begin(), found.end());
        }
        return out;
      };
    return m;
  }

  void DetectLoop();
  void SolveLoop();
  void Add(Detected d);
  void SolveReady(bool flush);
  void Step(const solve::InstantFrames& instant);

  // Fixed after construction: read by every thread.
  const std::vector<capture::CameraInfo> cameras;
  const std::vector<std::string> camera_names;
  const calib::Rig rig;        // the cameras of the rig among `cameras`
  std::vector<int> rig_index;  // per camera, its index in `rig` (-1: not in it)
  const hanim::Subject subject;
  const hanim::Body body;
  const std::vector<hanim::PlacedTag> tags;
  const solve::PoseSolver solver;
  const LiveSolveOptions options;
  const std::string family;
  double fps = 0;
  int64_t tolerance_ns = 0;

  // Shared, under `mutex`.
  mutable std::mutex mutex;
  std::condition_variable input_ready, detected_ready, detected_space;
  std::vector<std::deque<Pushed>> input;  // per camera, oldest first
  capture::ClockAlignment clocks;
  std::deque<Detected> detected;
  bool finishing = false;  // Finish called: drain, then stop
  bool detect_done = false;
  bool finished = false;
  std::exception_ptr error;
  LiveStats stats;
  double latency_sum_ms = 0;
  double detect_seconds = 0;
  std::vector<LivePreviewFrame> preview;  // per camera

  // The solve thread's own.
  capture::TagSearch search;
  std::vector<cv::Mat> stepping_gray;  // per rig camera, its frame of the instant being stepped
  PredictedSightingStats predicted;
  solve::MotionTracker tracker;
  solve::MotionSolution solution;
  std::vector<capture::FrameDetections> window;  // detected, not yet in a stepped instant
  std::vector<Detected> window_frames;           // the same, their images and times
  std::vector<int64_t> newest_t;                 // per rig camera, its latest frame's t (common clock)
  std::optional<int64_t> last_stepped_t;
};

void LiveSolver::State::DetectLoop() {
  try {
    std::vector<std::unique_ptr<capture::GrayDecoder>> decoders;
    std::vector<std::unique_ptr<capture::TagTracker>> trackers;
    capture::TagTrackerOptions tracker_options;
    tracker_options.detector.family = family;
    tracker_options.detector.quad_decimate = options.quad_decimate;
    for (size_t c = 0; c < cameras.size(); ++c) {
      decoders.push_back(std::make_unique<capture::GrayDecoder>());
      trackers.push_back(std::make_unique<capture::TagTracker>(tracker_options));
    }
    const size_t max_detected = cameras.size() * static_cast<size_t>(std::max(1, options.queue_depth));
    while (true) {
      Pushed item;
      int camera = -1;
      {
        std::unique_lock lock(mutex);
        auto waiting = [&] {
          return std::any_of(input.begin(), input.end(), [](const auto& q) { return !q.empty(); });
        };
        input_ready.wait(lock, [&] { return error || finishing || waiting(); });
        if (error) return;
        // The earliest waiting frame of any camera first, so that the instants fill in time order
        // however the capture threads' pushes interleave.
        for (size_t c = 0; c < input.size(); ++c)
          if (!input[c].empty() && (camera < 0 || input[c].front().t_ns < input[camera].front().t_ns))
            camera = static_cast<int>(c);
        if (camera < 0) break;  // finishing, and nothing left
        item = std::move(input[camera].front());
        input[camera].pop_front();
      }
      const double cpu0 = util::ThreadCpuSeconds();
      item.frame.camera = camera;
      Detected d;
      d.detections = capture::DetectFrame(cameras[camera], *decoders[camera], *trackers[camera], &item.frame);
      d.detections.camera = camera;
      d.detections.t_ns = item.t_ns;
      d.gray = std::move(item.frame.gray);
      d.pushed = item.pushed;
      const double cpu = util::ThreadCpuSeconds() - cpu0;
      std::unique_lock lock(mutex);
      // Detection waits for the solve rather than queueing without bound: the frames then wait (and
      // are skipped) at the input, oldest first.
      detected_space.wait(lock, [&] { return error || detected.size() < max_detected; });
      if (error) return;
      ++stats.detected;
      stats.undecodable += !d.detections.decoded;
      detect_seconds += cpu;
      d.detected = Clock::now();
      detected.push_back(std::move(d));
      detected_ready.notify_one();
    }
  } catch (...) {
    Fail(std::current_exception());
  }
  std::lock_guard lock(mutex);
  detect_done = true;
  detected_ready.notify_all();
}

void LiveSolver::State::SolveLoop() {
  try {
    // How often an instant waiting for a stalled camera is looked at again.
    const auto poll = std::chrono::duration<double>(std::max(0.005, options.max_wait_s / 5));
    while (true) {
      std::vector<Detected> batch;
      bool done = false;
      {
        std::unique_lock lock(mutex);
        detected_ready.wait_for(lock, poll, [&] { return error || detect_done || !detected.empty(); });
        if (error) return;
        while (!detected.empty()) {
          batch.push_back(std::move(detected.front()));
          detected.pop_front();
        }
        done = detect_done;
        detected_space.notify_all();
      }
      for (Detected& d : batch) Add(std::move(d));
      SolveReady(done);
      if (done) return;
    }
  } catch (...) {
    Fail(std::current_exception());
  }
}

void LiveSolver::State::Add(Detected d) {
  const int camera = d.detections.camera;
  const int r = rig_index[camera];
  if (r < 0) {  // not solved with: previewed as detected
    std::lock_guard lock(mutex);
    preview[camera] = {d.gray, d.detections.tags, d.detections.seq, -1, {}, {}};
    return;
  }
  newest_t[r] = std::max(newest_t[r], d.detections.t_ns);
  // An instant once stepped is final: a frame of it (or before it) that comes after is not used.
  if (last_stepped_t && d.detections.t_ns <= *last_stepped_t + tolerance_ns) {
    std::lock_guard lock(mutex);
    ++stats.late;
    return;
  }
  window.push_back(d.detections);
  window_frames.push_back(std::move(d));
}

// Steps the instants of the window, earliest first, while each is complete: every rig camera has a
// frame in it or one after it (frames of a camera come in time order, so nothing it sends later can
// join the instant), or it has waited max_wait_s; `flush`: every instant left.
void LiveSolver::State::SolveReady(bool flush) {
  const auto max_wait = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.max_wait_s));
  solve::GroupingOptions grouping;
  grouping.sync_tolerance_ns = tolerance_ns;  // no shifts: the window's t_ns are on the common clock
  while (!window.empty()) {
    const std::vector<solve::InstantFrames> instants = solve::GroupInstants(window, camera_names, rig, grouping);
    const solve::InstantFrames& first = instants.front();
    bool complete = flush;
    if (!complete) {
      std::vector<bool> held(rig.cameras.size(), false);
      Clock::time_point oldest = Clock::time_point::max();
      for (const size_t k : first.detections) {
        held[rig_index[window[k].camera]] = true;
        oldest = std::min(oldest, window_frames[k].detected);
      }
      bool every_camera = true;
      for (size_t r = 0; r < rig.cameras.size(); ++r)
        every_camera = every_camera && (held[r] || newest_t[r] > first.t_ns);
      complete = every_camera || Clock::now() - oldest > max_wait;
    }
    if (!complete) return;
    Step(first);
    std::vector<bool> used(window.size(), false);
    for (const size_t k : first.detections) used[k] = true;
    size_t kept = 0;
    for (size_t k = 0; k < window.size(); ++k) {
      if (used[k]) continue;
      window[kept] = std::move(window[k]);
      window_frames[kept] = std::move(window_frames[k]);
      ++kept;
    }
    window.resize(kept);
    window_frames.resize(kept);
  }
}

void LiveSolver::State::Step(const solve::InstantFrames& instant) {
  solve::InstantObservations frame;
  frame.instant = static_cast<int>(solution.frames.size());
  frame.t_ns = instant.t_ns;
  // Moved to the instant's time as GroupObservations does, from the neighbouring frames the window
  // still holds (the later ones: the earlier were stepped and let go).
  const solve::SightingTiming timing{
      solve::CameraNeighbours(window), {}, 5 * tolerance_ns, solve::GroupingOptions{}.min_interpolation_dt_ns};
  frame.sightings = solve::InstantSightings(instant, window, camera_names, rig, subject.markers, nullptr, &timing);
  frame.frames = solve::FramesOfInstant(instant, window, camera_names, rig);
  stepping_gray.assign(rig.cameras.size(), cv::Mat());
  for (const size_t k : instant.detections)
    if (const int c = rig_index[window[k].camera]; c >= 0) stepping_gray[c] = window_frames[k].gray;
  hanim::Pose pose;
  const solve::SolvedFrame solved = tracker.Step(frame, &pose);
  stepping_gray.clear();
  last_stepped_t = instant.t_ns;
  const Clock::time_point now = Clock::now();
  Clock::time_point first_push = now;
  for (const size_t k : instant.detections) first_push = std::min(first_push, window_frames[k].pushed);
  {
    std::lock_guard lock(mutex);
    for (const size_t k : instant.detections) {
      const int camera = window[k].camera;
      preview[camera] = {window_frames[k].gray, window[k].tags, window[k].seq, frame.instant, solved, pose};
    }
    ++stats.instants;
    stats.solved += solved.status != solve::FrameStatus::kBridged;
    const double latency = Ms(now - first_push);
    latency_sum_ms += latency;
    stats.max_latency_ms = std::max(stats.max_latency_ms, latency);
    stats.solve_ms_per_frame = tracker.summary().ms_per_frame;
    stats.rms_px = tracker.summary().rms_px;
    stats.predicted_searched = predicted.searched;
    stats.predicted_kept = tracker.summary().predicted;
    const int stepped = tracker.summary().solved + tracker.summary().initialised;
    stats.predict_ms_per_frame = stepped > 0 ? 1e3 * tracker.summary().predict_seconds / stepped : 0;
  }
  solution.frames.push_back(solved);
  hanim::AddFrame(&solution.motion, solved.t_ns, std::move(pose));
}

void LiveSolveOptions::Check() const {
  util::CheckOption(quad_decimate >= 1, "LiveSolveOptions::quad_decimate", quad_decimate, "must be at least 1");
  util::CheckOption(max_wait_s >= 0, "LiveSolveOptions::max_wait_s", max_wait_s, "must be 0 or more");
  search.Check();
}

LiveSolver::LiveSolver(const calib::Rig& rig, const hanim::Subject& subject, std::vector<capture::CameraInfo> cameras,
                       const LiveSolveOptions& options)
    : state_((options.Check(), std::make_unique<State>(rig, subject, std::move(cameras), options))) {
  detect_thread_ = std::thread([s = state_.get()] { s->DetectLoop(); });
  solve_thread_ = std::thread([s = state_.get()] { s->SolveLoop(); });
}

LiveSolver::~LiveSolver() {
  {
    std::lock_guard lock(state_->mutex);
    state_->finishing = true;
    state_->input_ready.notify_all();
  }
  if (detect_thread_.joinable()) detect_thread_.join();
  if (solve_thread_.joinable()) solve_thread_.join();
}

void LiveSolver::Push(int camera, const capture::Frame& frame) {
  State& s = *state_;
  if (camera < 0 || camera >= static_cast<int>(s.cameras.size()))
    throw std::out_of_range(fmt::format("LiveSolver::Push: camera {} of {}", camera, s.cameras.size()));
  Pushed item{frame, 0, Clock::now()};  // the copy outside the lock
  std::lock_guard lock(s.mutex);
  if (s.finishing) throw std::logic_error("LiveSolver::Push after Finish");
  s.clocks.Add(camera, frame);
  item.t_ns = frame.t_ns + s.clocks.Shift(camera);
  std::deque<Pushed>& queue = s.input[camera];
  if (static_cast<int>(queue.size()) >= std::max(1, s.options.queue_depth)) {
    queue.pop_front();
    ++s.stats.skipped;
  }
  queue.push_back(std::move(item));
  ++s.stats.pushed;
  s.input_ready.notify_one();
}

LiveStats LiveSolver::stats() const {
  std::lock_guard lock(state_->mutex);
  LiveStats out = state_->stats;
  out.latency_ms = out.instants > 0 ? state_->latency_sum_ms / out.instants : 0;
  out.detect_ms_per_frame = out.detected > 0 ? 1e3 * state_->detect_seconds / out.detected : 0;
  return out;
}

std::vector<LivePreviewFrame> LiveSolver::LatestFrames() const {
  std::lock_guard lock(state_->mutex);
  return state_->preview;  // the images shared, not copied: drawing makes new ones
}

const std::vector<capture::CameraInfo>& LiveSolver::cameras() const { return state_->cameras; }
const calib::Rig& LiveSolver::rig() const { return state_->rig; }
int LiveSolver::RigIndex(int camera) const { return state_->rig_index.at(camera); }
const hanim::Body& LiveSolver::body() const { return state_->body; }
const std::vector<hanim::PlacedTag>& LiveSolver::tags() const { return state_->tags; }

solve::MotionSolution LiveSolver::Finish() {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    if (s.finished) throw std::logic_error("LiveSolver::Finish called twice");
    s.finished = true;
    s.finishing = true;
    s.input_ready.notify_all();
  }
  detect_thread_.join();
  solve_thread_.join();
  if (s.error) std::rethrow_exception(s.error);
  s.solution.summary = s.tracker.summary();
  return std::move(s.solution);
}

}  // namespace hanimcap::pipeline
