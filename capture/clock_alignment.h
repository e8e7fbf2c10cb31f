// Putting every camera of a session on one clock. Each camera stamps its frames by its own clock
// (V4L2 device timestamps; rendered sessions give each camera an offset of up to 50 ms, more than a
// frame at 30 fps); the host's receive timestamps share one clock but carry the USB latency's
// jitter. So each camera's device clock is moved onto the host's by the median of (host - device)
// over its frames: device precision, host alignment (to the difference of the cameras' mean
// latencies, which only the data can tell: subject calibration estimates what remains).
#pragma once

#include <cstdint>
#include <functional>
#include <queue>
#include <vector>

#include "capture/frame.h"

namespace hanimcap::capture {

class ClockAlignment {
 public:
  explicit ClockAlignment(int cameras) : medians_(cameras) {}

  // A frame of session camera `camera`; frames without a host timestamp (0) say nothing.
  void Add(int camera, const Frame& frame);

  // What to add to camera `camera`'s device t_ns: the median of (host - device) over its frames so
  // far (the upper one of an even count), 0 for a camera that had none with a host timestamp. O(1):
  // a live solve asks after every frame.
  int64_t Shift(int camera) const;
  // Shift of every camera.
  std::vector<int64_t> Shifts() const;

 private:
  // The values split at the median: `lower` holds the smaller half (size/2 of them), `upper` the rest.
  struct RunningMedian {
    std::priority_queue<int64_t> lower;
    std::priority_queue<int64_t, std::vector<int64_t>, std::greater<int64_t>> upper;
  };
  std::vector<RunningMedian> medians_;
};

}  // namespace hanimcap::capture
