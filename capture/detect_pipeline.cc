#include "capture/detect_pipeline.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace hanimcap::capture {
namespace {

// A FIFO between two threads. Close(): no more items, Pop drains what is left. Cancel(): stop now,
// Push and Pop return false at once (a thread failed and the others must not wait on it).
template <typename T>
class Channel {
 public:
  explicit Channel(size_t capacity) : capacity_(capacity) {}

  bool Push(T item) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return cancelled_ || items_.size() < capacity_; });
    if (cancelled_) return false;
    items_.push_back(std::move(item));
    not_empty_.notify_one();
    return true;
  }
  std::optional<T> Pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return cancelled_ || closed_ || !items_.empty(); });
    if (cancelled_ || items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return item;
  }
  void Close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
  }
  void Cancel() {
    std::lock_guard lock(mutex_);
    cancelled_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

 private:
  const size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_full_, not_empty_;
  std::deque<T> items_;
  bool closed_ = false;
  bool cancelled_ = false;
};

struct Result {
  FrameDetections detections;
  Frame frame;
};

// The threads' shared state. Results travel per camera, each camera's in its own order; `order`
// says which camera the next frame of the session belongs to, so the caller can put them back in
// the session's order without a reordering buffer.
struct Pipeline {
  Pipeline(size_t cameras, size_t depth) {
    for (size_t c = 0; c < cameras; ++c) {
      input.emplace_back(std::make_unique<Channel<Frame>>(depth));
      output.emplace_back(std::make_unique<Channel<Result>>(depth));
    }
  }

  // The first failure wins; everything stops so that the threads can be joined.
  void Fail(std::exception_ptr e) {
    {
      std::lock_guard lock(error_mutex);
      if (!error) error = std::move(e);
    }
    order.Cancel();
    for (auto& q : input) q->Cancel();
    for (auto& q : output) q->Cancel();
  }

  std::vector<std::unique_ptr<Channel<Frame>>> input;
  std::vector<std::unique_ptr<Channel<Result>>> output;
  // Unbounded in effect: it holds one int per frame in flight, and the input channels bound those.
  Channel<int> order{size_t(-1)};
  std::mutex error_mutex;
  std::exception_ptr error;
};

void ReadFrames(SessionReader& session, Pipeline& p) {
  try {
    while (std::optional<Frame> f = session.Next()) {
      const int camera = f->camera;
      // The order entry goes in first: the caller then waits on this camera's output, which the
      // worker fills as soon as it has the frame.
      if (!p.order.Push(camera) || !p.input[camera]->Push(std::move(*f))) return;
    }
    p.order.Close();
    for (auto& q : p.input) q->Close();
  } catch (...) {
    p.Fail(std::current_exception());
  }
}

void DetectFrames(int camera, const CameraInfo& info, const DetectPipelineOptions& options, Pipeline& p,
                  TagTrackerStats* stats) {
  try {
    GrayDecoder decoder;
    TagTrackerOptions tracker_options = options.tracker;
    if (size_t(camera) < options.lens.size() && options.lens[camera])
      tracker_options.detector.refine.lens = options.lens[camera];
    TagTracker tracker(tracker_options);
    while (std::optional<Frame> f = p.input[camera]->Pop()) {
      Result r;
      r.frame = std::move(*f);
      r.detections = DetectFrame(info, decoder, tracker, &r.frame);
      if (!options.keep_gray) r.frame.gray.release();
      if (!p.output[camera]->Push(std::move(r))) return;
    }
    *stats = tracker.stats();
  } catch (...) {
    p.Fail(std::current_exception());
  }
}

}  // namespace

void DetectPipelineOptions::Check() const { tracker.Check(); }

FrameDetections DetectFrame(const CameraInfo& camera, GrayDecoder& decoder, TagTracker& tracker, Frame* frame) {
  std::string error;
  if (frame->gray.empty() && !decoder.Decode(frame->data.data(), frame->data.size(), camera.format, camera.width,
                                             camera.height, &frame->gray, &error)) {
    frame->flags |= kFlagDecodeError;
    FrameDetections d;
    d.camera = frame->camera;
    d.seq = frame->seq;
    d.t_ns = frame->t_ns;
    d.decoded = false;
    d.error = error;
    d.full_search = false;
    return d;
  }
  return tracker.Process(*frame);
}

DetectPipelineStats DetectSession(SessionReader& session, const DetectPipelineOptions& options,
                                  const DetectionSink& sink, const DetectProgress& progress) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const size_t cameras = session.cameras().size();
  int total = 0;
  for (size_t c = 0; c < cameras; ++c) total += int(session.num_frames(int(c)));

  DetectPipelineStats stats;
  stats.per_camera.resize(cameras);
  Pipeline p(cameras, size_t(std::max(1, options.queue_depth)));
  std::vector<std::thread> threads;
  threads.emplace_back(ReadFrames, std::ref(session), std::ref(p));
  for (size_t c = 0; c < cameras; ++c)
    threads.emplace_back(DetectFrames, int(c), std::cref(session.cameras()[c]), std::cref(options), std::ref(p),
                         &stats.per_camera[c]);

  try {
    while (std::optional<int> camera = p.order.Pop()) {
      std::optional<Result> r = p.output[*camera]->Pop();
      if (!r) break;  // cancelled: a thread failed
      const FrameDetections& d = r->detections;
      ++stats.frames;
      stats.undecodable += !d.decoded;
      stats.observations += int(d.tags.size());
      stats.duplicate_ids += int(d.duplicate_ids.size());
      for (int k = 0; k < kNumRejections; ++k) stats.rejected[k] += d.rejected[k];
      for (const TagObservation& t : d.tags) ++stats.unrefined[static_cast<int>(t.unrefined)];
      sink(d, r->frame);
      if (progress) progress(stats.frames, total);
    }
  } catch (...) {
    p.Fail(std::current_exception());
  }
  for (std::thread& t : threads) t.join();
  if (p.error) std::rethrow_exception(p.error);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace hanimcap::capture
