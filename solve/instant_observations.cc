#include "solve/instant_observations.h"

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "capture/frame_sync.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

// The same tag in another frame of the camera, or null.
const capture::TagObservation* FindTag(const capture::FrameDetections& d, const capture::TagObservation& tag) {
  for (const capture::TagObservation& t : d.tags)
    if (t.id == tag.id && t.family == tag.family) return &t;
  return nullptr;
}

}  // namespace

void GroupingOptions::Check() const {
  util::CheckOption(sync_tolerance_ns >= 0, "GroupingOptions::sync_tolerance_ns", sync_tolerance_ns,
                    "must not be negative");
  util::CheckOption(min_interpolation_dt_ns >= 0, "GroupingOptions::min_interpolation_dt_ns", min_interpolation_dt_ns,
                    "must not be negative");
}

std::vector<InstantFrames> GroupInstants(const std::vector<capture::FrameDetections>& detections,
                                         const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                         const GroupingOptions& options, GroupingStats* stats,
                                         int64_t* reference_shift_ns) {
  options.Check();
  if (!options.clock_shift_ns.empty() && options.clock_shift_ns.size() != camera_names.size())
    throw std::invalid_argument("GroupObservations: " + std::to_string(options.clock_shift_ns.size()) +
                                " clock shifts for " + std::to_string(camera_names.size()) +
                                " cameras; give one per session camera or none");
  auto shift = [&](int camera) { return options.clock_shift_ns.empty() ? int64_t{0} : options.clock_shift_ns[camera]; };
  std::vector<int> rig_index(camera_names.size());
  for (size_t c = 0; c < camera_names.size(); ++c) rig_index[c] = rig.Find(camera_names[c]);

  std::vector<std::vector<std::pair<int64_t, int64_t>>> by_rig_camera(rig.cameras.size());
  for (size_t k = 0; k < detections.size(); ++k) {
    const capture::FrameDetections& d = detections[k];
    if (d.camera < 0 || d.camera >= static_cast<int>(camera_names.size()))
      throw std::invalid_argument("GroupObservations: detections[" + std::to_string(k) + "] is of camera " +
                                  std::to_string(d.camera) + ", but only " + std::to_string(camera_names.size()) +
                                  " camera names are given");
    const int r = rig_index[d.camera];
    if (r < 0) {
      if (stats) stats->unknown_cameras += static_cast<int>(d.tags.size());
      continue;
    }
    by_rig_camera[r].emplace_back(d.t_ns + shift(d.camera), static_cast<int64_t>(k));
  }

  int64_t reference_shift = 0;
  for (const auto& frames : by_rig_camera) {
    if (frames.empty()) continue;
    reference_shift = shift(detections[static_cast<size_t>(frames.front().second)].camera);
    break;
  }
  std::vector<InstantFrames> instants;
  for (const capture::FrameSet& set : capture::GroupFramesByTime(by_rig_camera, options.sync_tolerance_ns)) {
    InstantFrames& instant = instants.emplace_back();
    instant.t_ns = set.t_ns;
    for (const auto& [camera, k] : set.frames) instant.detections.push_back(static_cast<size_t>(k));
  }
  if (reference_shift_ns) *reference_shift_ns = reference_shift;
  return instants;
}

std::vector<FrameNeighbours> CameraNeighbours(const std::vector<capture::FrameDetections>& detections) {
  std::vector<std::vector<std::pair<int64_t, size_t>>> by_camera;
  for (size_t k = 0; k < detections.size(); ++k) {
    const int c = detections[k].camera;
    if (c < 0) continue;
    if (c >= static_cast<int>(by_camera.size())) by_camera.resize(c + 1);
    by_camera[c].emplace_back(detections[k].t_ns, k);
  }
  std::vector<FrameNeighbours> out(detections.size());
  for (auto& frames : by_camera) {
    std::sort(frames.begin(), frames.end());
    for (size_t i = 0; i < frames.size(); ++i) {
      if (i > 0) out[frames[i].second].prev = static_cast<long>(frames[i - 1].second);
      if (i + 1 < frames.size()) out[frames[i].second].next = static_cast<long>(frames[i + 1].second);
    }
  }
  return out;
}

std::vector<InstantFrame> FramesOfInstant(const InstantFrames& instant,
                                          const std::vector<capture::FrameDetections>& detections,
                                          const std::vector<std::string>& camera_names, const calib::Rig& rig) {
  std::vector<InstantFrame> out;
  for (const size_t k : instant.detections) {
    const capture::FrameDetections& d = detections[k];
    out.push_back({rig.Find(camera_names.at(d.camera)), d.camera, d.seq, d.t_ns, d.decoded});
  }
  std::sort(out.begin(), out.end(),
            [](const InstantFrame& a, const InstantFrame& b) { return a.rig_camera < b.rig_camera; });
  return out;
}

void SortSightings(std::vector<TagSighting>* sightings) {
  std::sort(sightings->begin(), sightings->end(), [](const TagSighting& a, const TagSighting& b) {
    return a.rig_camera != b.rig_camera ? a.rig_camera < b.rig_camera : a.tag < b.tag;
  });
}

std::vector<TagSighting> InstantSightings(const InstantFrames& instant,
                                          const std::vector<capture::FrameDetections>& detections,
                                          const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                          const hanim::MarkerSet& markers, GroupingStats* stats,
                                          const SightingTiming* timing) {
  std::vector<TagSighting> sightings;
  for (const size_t k : instant.detections) {
    const capture::FrameDetections& d = detections[k];
    if (!d.decoded) continue;
    const int camera = rig.Find(camera_names.at(d.camera));
    // How far the instant lies from this frame's exposure, and the frame of this camera on that
    // side (or, at an end or a gap, the other side) to take the tags' motion from.
    int64_t dt = 0;
    const capture::FrameDetections* other = nullptr;
    if (timing) {
      const int64_t shift = timing->clock_shift_ns.empty() ? 0 : timing->clock_shift_ns.at(d.camera);
      dt = instant.t_ns - (d.t_ns + shift);
      const FrameNeighbours& n = timing->neighbours.at(k);
      auto usable = [&](long j) {
        return j >= 0 && detections[j].decoded && std::llabs(detections[j].t_ns - d.t_ns) <= timing->max_gap_ns;
      };
      const long first = dt > 0 ? n.next : n.prev, second = dt > 0 ? n.prev : n.next;
      if (std::llabs(dt) >= std::max<int64_t>(timing->min_dt_ns, 1))
        other = usable(first) ? &detections[first] : usable(second) ? &detections[second] : nullptr;
    }
    for (const capture::TagObservation& tag : d.tags) {
      const int index = markers.Find(tag.family, tag.id);
      if (index < 0) {
        if (stats) ++stats->unknown_tags;
        continue;
      }
      TagSighting s{camera, index, tag.corners, tag.corner_cov, tag.margin, tag.tracked, tag.predicted};
      if (const capture::TagObservation* seen = other ? FindTag(*other, tag) : nullptr) {
        const double f = static_cast<double>(dt) / static_cast<double>(other->t_ns - d.t_ns);
        for (int c = 0; c < 4; ++c) s.corners[c] += f * (seen->corners[c] - tag.corners[c]);
        if (stats) ++stats->interpolated;
      }
      sightings.push_back(s);
    }
  }
  SortSightings(&sightings);
  if (stats) stats->sightings += static_cast<int>(sightings.size());
  return sightings;
}

std::vector<InstantObservations> GroupObservations(const std::vector<capture::FrameDetections>& detections,
                                                   const std::vector<std::string>& camera_names, const calib::Rig& rig,
                                                   const hanim::MarkerSet& markers, const GroupingOptions& options,
                                                   GroupingStats* stats) {
  options.Check();
  GroupingStats counts;
  int64_t reference_shift = 0;
  const std::vector<InstantFrames> instants =
      GroupInstants(detections, camera_names, rig, options, &counts, &reference_shift);
  std::optional<SightingTiming> timing;
  if (options.interpolate_to_instant)
    timing = SightingTiming{CameraNeighbours(detections), options.clock_shift_ns, 5 * options.sync_tolerance_ns,
                            options.min_interpolation_dt_ns};
  std::vector<InstantObservations> out(instants.size());
  for (size_t i = 0; i < instants.size(); ++i) {
    out[i].instant = static_cast<int>(i);
    out[i].t_ns = instants[i].t_ns - reference_shift;
    out[i].sightings =
        InstantSightings(instants[i], detections, camera_names, rig, markers, &counts, timing ? &*timing : nullptr);
    out[i].frames = FramesOfInstant(instants[i], detections, camera_names, rig);
  }
  counts.frames = static_cast<int>(out.size());
  if (stats) *stats = counts;
  return out;
}

}  // namespace hanimcap::solve
