// hanimcap bench detect: tag detectors compared on a rendered session against its truth
// (SESSION/truth/tags.jsonl, docs/SYNTH.md) — ours, tracked and untracked, and the detectors a
// user could take instead: plain apriltag 3.3 and OpenCV's aruco module reading tag36h11.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "capture/tag_observation.h"

namespace hanimcap::bench {

// The figures' definitions (docs/ARCHITECTURE.md's bench contract).
inline constexpr double kVisibleMinVisibility = 0.9;  // a tag counts as visible from this much...
inline constexpr double kVisibleMinSidePx = 16;       // ...and this shortest side on
inline constexpr double kMatchPx = 3;  // a reported tag whose corners are further from the truth is wrong

struct TruthTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // OpenCV convention, apriltag order
  double visibility = 0;
};

// SESSION/truth/tags.jsonl by (camera index, seq); dropped frames are left out. Throws
// util::FormatError naming the line and field.
std::map<std::pair<int, uint64_t>, std::vector<TruthTag>> ReadTruthTags(const std::string& path,
                                                                        const std::vector<std::string>& cameras);

// Where a report came from: our detector's full search or tracking (each with our refined corners
// or, kept where that fit failed, apriltag's), a peer, or (sightings a solve used) the search at a
// body model's prediction: from one of apriltag's undecoded quads, or by aligning the pattern.
enum class TagSource { kDecoded, kDecodedUnrefined, kTracked, kTrackedUnrefined, kPeer, kPredictedQuad, kAligned };
inline constexpr int kNumTagSources = 7;
const char* TagSourceName(TagSource source);  // "decoded", "decoded-unrefined", "tracked", ..., "aligned"
TagSource ObservationSource(const capture::TagObservation& tag);  // any source but kPeer

struct DetectedTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // as the method reports them, in apriltag's order
  TagSource source = TagSource::kPeer;
};

// The size buckets figures are given per, by the shortest side in pixels: below 6, 6-8, 8-10,
// 10-12, 12-14, 14-16, and 16 or more.
inline constexpr std::array<double, 6> kSizeBucketEdgesPx = {6, 8, 10, 12, 14, 16};
inline constexpr int kNumSizeBuckets = 7;
int SizeBucket(double shortest_side_px);
// Bucket b's sides: from .first up to (not including) .second, px; the last one's .second is infinity.
std::pair<double, double> SizeBucketSides(int bucket);

// One size bucket's or one source's figures. Per size bucket: the wholly visible tags (visibility
// 1, any size) whose true shortest side falls in it, and the wrong reports whose reported quad
// does. Per source: the reports of it.
struct PartScore {
  int whole = 0;      // size buckets: wholly visible tags
  int found = 0;      // of those (sources: reports matching a wholly visible tag)
  int wrong_ids = 0;  // as DetectScore counts them
  int corners = 0;
  double error_sq_sum = 0;

  double recall() const { return whole > 0 ? double(found) / whole : 0; }
  double corner_rms_px() const;
};

struct DetectScore {
  int frames = 0;
  int visible = 0;  // truth tags with visibility >= 0.9 and shortest side >= 16 px
  int found = 0;    // of those, reported with their id and all corners within kMatchPx
  // The visible tags with nothing of their black square hidden (visibility 1: all its samples
  // seen), and of those the ones found: a tag partly covered by a limb or another tag's card often
  // has a corner hidden, which a detector cannot find and should not guess.
  int visible_whole = 0;
  int found_whole = 0;
  int wrong_ids = 0;  // reports of a tag not in view (visibility 0 or absent) or > kMatchPx off,
                      // and second reports of one tag
  int corners = 0;    // corner errors summed below: 4 per found visible tag
  Eigen::Vector2d error_sum = Eigen::Vector2d::Zero();  // reported minus true, px
  double error_sq_sum = 0;
  double seconds = 0;  // in the method's detection calls only
  std::array<PartScore, kNumSizeBuckets> by_size;
  std::array<PartScore, kNumTagSources> by_source;

  double recall() const { return visible > 0 ? double(found) / visible : 0; }
  double recall_whole() const { return visible_whole > 0 ? double(found_whole) / visible_whole : 0; }
  double corner_rms_px() const;
  Eigen::Vector2d bias_px() const;  // mean (dx, dy)
  double ms_per_frame() const { return frames > 0 ? 1e3 * seconds / frames : 0; }
};

// Scores one frame's reports against its truth (every tag in front of the camera).
void ScoreFrame(const std::vector<TruthTag>& truth, const std::vector<DetectedTag>& reported, DetectScore* score);
// A frame's observations as reports, each with its source.
std::vector<DetectedTag> Reports(const capture::FrameDetections& frame);
// Every frame of `frames` that has a truth (ReadTruthTags) scored; the others are skipped.
DetectScore ScoreDetections(const std::map<std::pair<int, uint64_t>, std::vector<TruthTag>>& truth,
                            const std::vector<capture::FrameDetections>& frames);

// A detector under test, called with each decoded frame of the cameras it sees; a stateful one
// (tracking) gets each camera's frames consecutively and in order.
using DetectMethod = std::function<std::vector<DetectedTag>(int camera, uint64_t seq, const cv::Mat& gray)>;

// "hanimcap-tracked", "hanimcap-full", "apriltag", "opencv-aruco-subpix", "opencv-aruco-apriltag".
const std::vector<std::string>& DetectMethodNames();
// Methods other than hanimcap's, which run on a subset of frames (--peer-frames): one of them costs
// about 165 ms per 1280x720 frame.
bool IsPeerMethod(const std::string& name);
// Throws std::invalid_argument naming the methods for an unknown name. tag36h11 only (the family
// OpenCV's aruco reads).
DetectMethod MakeDetectMethod(const std::string& name, int cameras);

// aruco reports a marker's corners from the top left of its own bit image; apriltag's corner k is
// aruco's corner kArucoCorner[k] (measured against rendered truth in tests/bench/detection_bench_test.cc).
inline constexpr std::array<int, 4> kArucoCorner = {1, 0, 3, 2};

struct DetectBenchOptions {
  std::string session;
  int frames = 0;        // the first this many frames of the session (all cameras, session order); 0: all
  int peer_frames = 40;  // peers see this many of those, spread evenly; 0: all
  std::vector<std::string> methods = DetectMethodNames();
  std::function<void(int done, int total)> progress;
};

struct DetectBenchResult {
  std::string method;
  DetectScore score;
};

// Decodes each frame once and gives it to every method, timing only their detection calls, on one
// thread (OpenCV's own threads included). Throws std::runtime_error for a session without truth.
std::vector<DetectBenchResult> RunDetectBench(const DetectBenchOptions& options);

// One JSON object, no newline: {"bench":"detect","method":...,"frames":N,"visible":N,"recall":...,
// "visible_whole":N,"recall_whole":...,"wrong_ids":N,"corner_rms_px":...,"corner_bias_px":...,
// "bias_x_px":...,"bias_y_px":...,"ms_per_frame":...,
// "by_size":[{"min_px":0,"max_px":6,"whole":N,"found":N,"recall":...,"wrong_ids":N,"corner_rms_px":...},...],
// "by_source":{"decoded":{"found":N,"wrong_ids":N,"corner_rms_px":...},...}} (sources with reports only;
// the last bucket's max_px is null).
std::string DetectResultJson(const DetectBenchResult& result);
// Its "by_size" array and "by_source" object, added to *j: for other benches that score sightings.
void AddScoreParts(const DetectScore& score, nlohmann::ordered_json* j);
// The same figures as tables for people: one line per method, then per method its size buckets.
std::string DetectResultTable(const std::vector<DetectBenchResult>& results);

}  // namespace hanimcap::bench
