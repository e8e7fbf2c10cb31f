#include "solve/frame_observations.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace solve {
namespace {

struct Instant {
  int64_t t = 0;                 // on the common clock (device t_ns + clock shift)
  std::vector<size_t> frames;    // indices into the detections, at most one per camera
};

// Joins one camera's frames (sorted by time) to the instants that existed before it: each instant
// takes the nearest of the frames within the tolerance whose nearest instant it is; every other
// frame starts an instant. Only instants of earlier cameras are candidates, so that a camera never
// joins its own frames together.
void JoinCamera(const std::vector<std::pair<int64_t, size_t>>& frames, int64_t tolerance, std::vector<Instant>* instants) {
  const size_t n = instants->size();
  std::vector<int> target(frames.size(), -1);
  std::vector<int> best(n, -1);  // per instant: the nearest frame that targets it
  for (size_t f = 0; f < frames.size(); ++f) {
    const int64_t t = frames[f].first;
    const auto it = std::lower_bound(instants->begin(), instants->end(), t,
                                     [](const Instant& i, int64_t value) { return i.t < value; });
    int nearest = -1;
    int64_t distance = 0;
    for (auto c = it == instants->begin() ? it : it - 1; c != instants->end() && c <= it; ++c) {
      const int64_t d = std::llabs(c->t - t);
      if (nearest < 0 || d < distance) {
        nearest = static_cast<int>(c - instants->begin());
        distance = d;
      }
    }
    if (nearest < 0 || distance > tolerance) continue;
    target[f] = nearest;
    if (best[nearest] < 0 || distance < std::llabs((*instants)[nearest].t - frames[best[nearest]].first)) best[nearest] = static_cast<int>(f);
  }
  for (size_t f = 0; f < frames.size(); ++f) {
    if (target[f] >= 0 && best[target[f]] == static_cast<int>(f))
      (*instants)[target[f]].frames.push_back(frames[f].second);
    else
      instants->push_back({frames[f].first, {frames[f].second}});
  }
  std::stable_sort(instants->begin(), instants->end(), [](const Instant& a, const Instant& b) { return a.t < b.t; });
}

}  // namespace

std::vector<FrameObservations> GroupObservations(const std::vector<capture::FrameDetections>& detections,
                                                 const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                                 const hanim::MarkerSet& markers, const GroupingOptions& options,
                                                 GroupingStats* stats) {
  if (!options.clock_shift_ns.empty() && options.clock_shift_ns.size() != camera_names.size())
    throw std::invalid_argument("GroupObservations: " + std::to_string(options.clock_shift_ns.size()) +
                                " clock shifts for " + std::to_string(camera_names.size()) +
                                " cameras; give one per session camera or none");
  auto shift = [&](int camera) { return options.clock_shift_ns.empty() ? int64_t{0} : options.clock_shift_ns[camera]; };
  GroupingStats counts;
  std::vector<int> rig_index(camera_names.size());
  for (size_t c = 0; c < camera_names.size(); ++c) rig_index[c] = rig.Find(camera_names[c]);

  std::vector<std::vector<std::pair<int64_t, size_t>>> by_rig_camera(rig.cameras.size());
  for (size_t k = 0; k < detections.size(); ++k) {
    const capture::FrameDetections& d = detections[k];
    if (d.camera < 0 || d.camera >= static_cast<int>(camera_names.size()))
      throw std::invalid_argument("GroupObservations: detections[" + std::to_string(k) + "] is of camera " +
                                  std::to_string(d.camera) + ", but only " + std::to_string(camera_names.size()) +
                                  " camera names are given");
    const int r = rig_index[d.camera];
    if (r < 0) {
      counts.unknown_cameras += static_cast<int>(d.tags.size());
      continue;
    }
    by_rig_camera[r].emplace_back(d.t_ns + shift(d.camera), k);
  }

  std::vector<Instant> instants;
  int64_t reference_shift = 0;
  bool have_reference = false;
  for (auto& frames : by_rig_camera) {
    if (frames.empty()) continue;
    if (!have_reference) {
      reference_shift = shift(detections[frames.front().second].camera);
      have_reference = true;
    }
    std::sort(frames.begin(), frames.end());
    JoinCamera(frames, options.sync_tolerance_ns, &instants);
  }

  std::vector<FrameObservations> out(instants.size());
  for (size_t i = 0; i < instants.size(); ++i) {
    FrameObservations& obs = out[i];
    obs.frame = static_cast<int>(i);
    obs.t_ns = instants[i].t - reference_shift;
    for (const size_t k : instants[i].frames) {
      const capture::FrameDetections& d = detections[k];
      if (!d.decoded) continue;
      for (const capture::TagObservation& tag : d.tags) {
        const int index = markers.Find(tag.family, tag.id);
        if (index < 0) {
          ++counts.unknown_tags;
          continue;
        }
        obs.sightings.push_back({rig_index[d.camera], index, tag.corners, tag.corner_cov});
      }
    }
    std::sort(obs.sightings.begin(), obs.sightings.end(), [](const TagSighting& a, const TagSighting& b) {
      return a.camera != b.camera ? a.camera < b.camera : a.tag < b.tag;
    });
    counts.sightings += static_cast<int>(obs.sightings.size());
  }
  counts.frames = static_cast<int>(out.size());
  if (stats) *stats = counts;
  return out;
}

}  // namespace solve
