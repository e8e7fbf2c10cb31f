// The images behind model-predicted sightings: the solver predicts where each tag it lacks should be
// (solve/sighting_prediction.h), and these look for it in the frame that instant was grouped from,
// with capture::TagSearch. One search step serves both a recorded session (frames read back and
// decoded on demand) and the live solver (the gray frames it still holds).
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "capture/session_reader.h"
#include "capture/tag_search.h"
#include "hanim/markers.h"
#include "solve/instant_observations.h"
#include "solve/sighting_prediction.h"

namespace hanimcap::pipeline {

struct PredictedSightingStats {
  int searched = 0;
  int found_quad = 0;                                     // found, started from one of apriltag's quads
  int found_aligned = 0;                                  // found by aligning the pattern alone
  std::array<int, capture::kNumSearchFailures> failed{};  // by capture::SearchFailure
  int frames_decoded = 0;                                 // frames read back for a search
  double decode_seconds = 0;                              // thread CPU time of reading and decoding them
  double search_seconds = 0;                              // thread CPU time of the searches
};

// Searches `gray` (rig camera `rig_camera`'s frame, its noise `noise_dn`) for every prediction of
// that camera; the found ones as sightings (source from the search), counted in *stats. `markers`
// gives each tag's id; every other tag of the set is a code the pixels could show instead.
std::vector<solve::TagSighting> SearchPredictedSightings(capture::TagSearch& search, const cv::Mat& gray,
                                                         double noise_dn, int rig_camera,
                                                         const std::vector<solve::PredictedSighting>& predicted,
                                                         const hanim::MarkerSet& markers,
                                                         PredictedSightingStats* stats);

// A session's frames, read back and decoded when a prediction needs them (each camera's last frame
// kept, with its noise estimate), for SolveMotion's find_predicted. Not thread-safe.
class SessionSightingFinder {
 public:
  // Throws capture::SessionError when the session cannot be opened, std::invalid_argument for
  // search options that fail Check().
  SessionSightingFinder(const std::string& session, const hanim::MarkerSet& markers,
                        const capture::TagSearchOptions& options);

  std::vector<solve::TagSighting> Find(const solve::InstantObservations& instant,
                                       const std::vector<solve::PredictedSighting>& predicted);
  const PredictedSightingStats& stats() const { return stats_; }

 private:
  struct Decoded {
    bool valid = false;
    uint64_t seq = 0;
    cv::Mat gray;
    double noise_dn = 0;
  };
  // The frame's gray image and noise (decoded now or kept from the last call); false when the
  // session has no such frame or it does not decode.
  bool Frame(const solve::InstantFrame& frame, Decoded** out);

  capture::SessionReader reader_;
  hanim::MarkerSet markers_;
  capture::TagSearch search_;
  std::vector<std::map<uint64_t, size_t>> index_of_seq_;  // per session camera
  std::vector<Decoded> last_;                             // per session camera
  PredictedSightingStats stats_;
};

}  // namespace hanimcap::pipeline
