#include "capture/frame_sync.h"

#include <algorithm>
#include <cstdlib>

namespace hanimcap::capture {
namespace {

struct Member {
  int camera;
  int64_t id;
  int64_t t;
};

struct Instant {
  int64_t t = 0;
  std::vector<Member> members;
};

// Joins one camera's frames (sorted by time) to the instants that existed before it: each instant
// takes the nearest of the frames within the tolerance whose nearest instant it is; every other
// frame starts an instant. Only instants of earlier cameras are candidates, so that a camera never
// joins its own frames together.
void JoinCamera(int camera, const std::vector<std::pair<int64_t, int64_t>>& frames, int64_t tolerance,
                std::vector<Instant>* instants) {
  const size_t n = instants->size();
  std::vector<int> target(frames.size(), -1);
  std::vector<int> best(n, -1);  // per instant: the nearest frame that targets it
  for (size_t f = 0; f < frames.size(); ++f) {
    const int64_t t = frames[f].first;
    const auto it = std::lower_bound(instants->begin(), instants->begin() + static_cast<long>(n), t,
                                     [](const Instant& i, int64_t value) { return i.t < value; });
    int nearest = -1;
    int64_t distance = 0;
    for (auto c = it == instants->begin() ? it : it - 1; c != instants->begin() + static_cast<long>(n) && c <= it;
         ++c) {
      const int64_t d = std::llabs(c->t - t);
      if (nearest < 0 || d < distance) {
        nearest = static_cast<int>(c - instants->begin());
        distance = d;
      }
    }
    if (nearest < 0 || distance > tolerance) continue;
    target[f] = nearest;
    if (best[nearest] < 0 || distance < std::llabs((*instants)[nearest].t - frames[best[nearest]].first))
      best[nearest] = static_cast<int>(f);
  }
  for (size_t f = 0; f < frames.size(); ++f) {
    const Member m{camera, frames[f].second, frames[f].first};
    if (target[f] >= 0 && best[target[f]] == static_cast<int>(f))
      (*instants)[target[f]].members.push_back(m);
    else
      instants->push_back({frames[f].first, {m}});
  }
  std::stable_sort(instants->begin(), instants->end(), [](const Instant& a, const Instant& b) { return a.t < b.t; });
}

int CamerasWithFrames(const std::vector<std::vector<std::pair<int64_t, int64_t>>>& times) {
  return static_cast<int>(std::count_if(times.begin(), times.end(), [](const auto& t) { return !t.empty(); }));
}

// The instants as frame sets (their members in the order given) and their statistics.
std::vector<FrameSet> ToFrameSets(const std::vector<Instant>& instants, int cameras_with_frames,
                                  FrameSyncStats* stats) {
  std::vector<FrameSet> sets;
  sets.reserve(instants.size());
  FrameSyncStats s;
  double skew_sum = 0;
  int multi = 0;
  for (const Instant& instant : instants) {
    FrameSet set;
    set.t_ns = instant.t;
    int64_t lo = instant.t, hi = instant.t;
    for (const Member& m : instant.members) {
      set.frames.emplace_back(m.camera, m.id);
      lo = std::min(lo, m.t);
      hi = std::max(hi, m.t);
    }
    set.skew_ns = hi - lo;
    if (set.frames.size() > 1) {
      skew_sum += static_cast<double>(set.skew_ns);
      ++multi;
    }
    s.max_skew_ns = std::max(s.max_skew_ns, set.skew_ns);
    s.complete += static_cast<int>(set.frames.size()) == cameras_with_frames;
    sets.push_back(std::move(set));
  }
  s.sets = static_cast<int>(sets.size());
  s.mean_skew_ns = multi > 0 ? skew_sum / multi : 0;
  if (stats) *stats = s;
  return sets;
}

}  // namespace

std::vector<FrameSet> GroupFramesByTime(const std::vector<std::vector<std::pair<int64_t, int64_t>>>& times,
                                        int64_t tolerance_ns, FrameSyncStats* stats) {
  std::vector<Instant> instants;
  for (size_t c = 0; c < times.size(); ++c) {
    if (times[c].empty()) continue;
    std::vector<std::pair<int64_t, int64_t>> sorted = times[c];
    std::sort(sorted.begin(), sorted.end());
    JoinCamera(static_cast<int>(c), sorted, tolerance_ns, &instants);
  }
  return ToFrameSets(instants, CamerasWithFrames(times), stats);
}

}  // namespace hanimcap::capture
