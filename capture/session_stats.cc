#include "capture/session_stats.h"

#include <algorithm>
#include <cmath>

#include "capture/frame.h"

namespace hanimcap::capture {

StreamStats ComputeStreamStats(const std::vector<RecordInfo>& records) {
  StreamStats st;
  st.frames = records.size();
  if (records.empty()) return st;
  st.first_seq = records.front().seq;
  st.last_seq = records.back().seq;
  st.first_t_ns = records.front().t_ns;
  st.last_t_ns = records.back().t_ns;
  st.duration_s = double(st.last_t_ns - st.first_t_ns) * 1e-9;

  double sum = 0;
  st.interval_min_s = INFINITY;
  st.interval_max_s = -INFINITY;
  for (size_t i = 0; i < records.size(); ++i) {
    st.payload_bytes += records[i].payload_size;
    if (records[i].flags & kFlagError) ++st.error_flagged;
    if (i == 0) continue;
    const RecordInfo& a = records[i - 1];
    const RecordInfo& b = records[i];
    if (b.seq <= a.seq) {
      ++st.seq_not_increasing;
    } else if (b.seq > a.seq + 1) {
      st.gaps.push_back({i - 1, a.seq, b.seq, b.seq - a.seq - 1});
      st.missing_frames += b.seq - a.seq - 1;
    }
    const double dt = double(b.t_ns - a.t_ns) * 1e-9;
    if (dt < 0) ++st.time_going_back;
    sum += dt;
    st.interval_min_s = std::min(st.interval_min_s, dt);
    st.interval_max_s = std::max(st.interval_max_s, dt);
  }
  const size_t n = records.size() - 1;
  if (n == 0) {
    st.interval_min_s = st.interval_max_s = 0;
    return st;
  }
  st.interval_mean_s = sum / double(n);
  // Second pass for the spread: jitter is tiny next to the interval, where sum-of-squares cancels.
  double sq = 0;
  for (size_t i = 1; i < records.size(); ++i) {
    const double d = double(records[i].t_ns - records[i - 1].t_ns) * 1e-9 - st.interval_mean_s;
    sq += d * d;
  }
  st.interval_std_s = std::sqrt(sq / double(n));
  if (st.duration_s > 0) st.measured_fps = double(n) / st.duration_s;
  return st;
}

}  // namespace hanimcap::capture
