#include "pipeline/predicted_sightings.h"

#include <algorithm>

#include "util/cpu_time.h"

namespace hanimcap::pipeline {
namespace {

capture::SessionReaderOptions LazyReader() {
  capture::SessionReaderOptions o;
  o.verify_payloads = false;  // the detection already read every frame; a payload is checked when read
  o.decode = false;
  return o;
}

}  // namespace

std::vector<solve::TagSighting> SearchPredictedSightings(capture::TagSearch& search, const cv::Mat& gray,
                                                         double noise_dn, int rig_camera,
                                                         const std::vector<solve::PredictedSighting>& predicted,
                                                         const hanim::MarkerSet& markers,
                                                         PredictedSightingStats* stats) {
  const double cpu0 = util::ThreadCpuSeconds();
  std::vector<int> ids;
  for (const hanim::TagMount& t : markers.tags) ids.push_back(t.id);
  std::vector<solve::TagSighting> out;
  for (const solve::PredictedSighting& p : predicted) {
    if (p.rig_camera != rig_camera) continue;
    capture::PredictedTag tag;
    tag.id = markers.tags.at(p.tag).id;
    tag.corners = p.corners;
    tag.sigma_px = p.sigma_px;
    const capture::TagSearchResult r = search.Find(gray, noise_dn, tag, ids);
    ++stats->searched;
    if (!r.found()) {
      ++stats->failed[static_cast<int>(r.failure)];
      continue;
    }
    (r.tag.predicted == capture::Prediction::kQuad ? stats->found_quad : stats->found_aligned) += 1;
    out.push_back({rig_camera, p.tag, r.tag.corners, r.tag.corner_cov, r.tag.margin, false, r.tag.predicted});
  }
  stats->search_seconds += util::ThreadCpuSeconds() - cpu0;
  return out;
}

SessionSightingFinder::SessionSightingFinder(const std::string& session, const hanim::MarkerSet& markers,
                                             const capture::TagSearchOptions& options)
    : reader_(session, LazyReader()), markers_(markers), search_(options) {
  const size_t cameras = reader_.cameras().size();
  index_of_seq_.resize(cameras);
  last_.resize(cameras);
  for (size_t c = 0; c < cameras; ++c) {
    const auto& records = reader_.records(static_cast<int>(c));
    for (size_t i = 0; i < records.size(); ++i) index_of_seq_[c].emplace(records[i].seq, i);
  }
}

bool SessionSightingFinder::Frame(const solve::InstantFrame& frame, Decoded** out) {
  if (!frame.decoded || frame.camera < 0 || static_cast<size_t>(frame.camera) >= last_.size()) return false;
  Decoded& d = last_[frame.camera];
  *out = &d;
  if (d.valid && d.seq == frame.seq) return !d.gray.empty();
  const auto it = index_of_seq_[frame.camera].find(frame.seq);
  if (it == index_of_seq_[frame.camera].end()) return false;
  const double cpu0 = util::ThreadCpuSeconds();
  capture::Frame f = reader_.ReadFrame(frame.camera, it->second, true);
  d.valid = true;
  d.seq = frame.seq;
  d.gray = f.gray;
  d.noise_dn = d.gray.empty() ? 0 : capture::EstimateImageNoise(d.gray);
  ++stats_.frames_decoded;
  stats_.decode_seconds += util::ThreadCpuSeconds() - cpu0;
  return !d.gray.empty();
}

std::vector<solve::TagSighting> SessionSightingFinder::Find(const solve::InstantObservations& instant,
                                                            const std::vector<solve::PredictedSighting>& predicted) {
  std::vector<solve::TagSighting> out;
  for (const solve::InstantFrame& frame : instant.frames) {
    const bool wanted = std::any_of(predicted.begin(), predicted.end(), [&](const solve::PredictedSighting& p) {
      return p.rig_camera == frame.rig_camera;
    });
    Decoded* d = nullptr;
    if (!wanted || frame.rig_camera < 0 || !Frame(frame, &d)) continue;
    const std::vector<solve::TagSighting> found =
        SearchPredictedSightings(search_, d->gray, d->noise_dn, frame.rig_camera, predicted, markers_, &stats_);
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

}  // namespace hanimcap::pipeline
