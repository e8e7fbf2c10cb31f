// Figures about one camera's recorded frames: sequence gaps (dropped frames) and the timing of
// device timestamps. What `hanimcap info` shows.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "capture/session_reader.h"

namespace hanimcap::capture {

struct SequenceGap {
  size_t index = 0;  // frame index of the last frame before the gap
  uint64_t after_seq = 0;
  uint64_t next_seq = 0;
  uint64_t missing = 0;  // next_seq - after_seq - 1
};

struct StreamStats {
  size_t frames = 0;
  uint64_t payload_bytes = 0;
  uint64_t first_seq = 0, last_seq = 0;
  int64_t first_t_ns = 0, last_t_ns = 0;
  double duration_s = 0;        // last minus first device timestamp
  double measured_fps = 0;      // intervals / duration; 0 with fewer than two frames
  uint64_t missing_frames = 0;  // sum over gaps
  std::vector<SequenceGap> gaps;
  size_t seq_not_increasing = 0;  // a seq equal to or below the one before (camera restart?)
  // Device timestamp intervals between consecutive frames, seconds (all zero with < 2 frames).
  double interval_mean_s = 0, interval_min_s = 0, interval_max_s = 0;
  double interval_std_s = 0;   // jitter
  size_t time_going_back = 0;  // intervals < 0
  size_t error_flagged = 0;    // frames recorded with kFlagError
};

StreamStats ComputeStreamStats(const std::vector<RecordInfo>& records);

}  // namespace hanimcap::capture
