// Putting every camera of a session on one clock. Each camera stamps its frames by its own clock
// (V4L2 device timestamps; rendered sessions give each camera an offset of up to 50 ms, more than a
// frame at 30 fps); the host's receive timestamps share one clock but carry the USB latency's
// jitter. So each camera's device clock is moved onto the host's by the median of (host - device)
// over its frames: device precision, host alignment (to the difference of the cameras' mean
// latencies, which only the data can tell: subject calibration estimates what remains).
#pragma once

#include <cstdint>
#include <vector>

#include "capture/frame.h"

namespace capture {

class ClockAlignment {
 public:
  explicit ClockAlignment(int cameras) : host_minus_device_(cameras) {}

  // A frame of session camera `camera`; frames without a host timestamp (0) say nothing.
  void Add(int camera, const Frame& frame);

  // Per camera, what to add to its device t_ns: the median of (host - device) over its frames, 0 for
  // a camera that had none with a host timestamp.
  std::vector<int64_t> Shifts() const;

 private:
  std::vector<std::vector<int64_t>> host_minus_device_;
};

}  // namespace capture
