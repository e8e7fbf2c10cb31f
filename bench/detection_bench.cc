#include "bench/detection_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/core/utility.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "capture/gray_decoder.h"
#include "capture/session_reader.h"
#include "capture/tag_observation.h"
#include "capture/tag_tracker.h"
#include "util/format_error.h"

namespace hanimcap::bench {
namespace {

using Json = nlohmann::json;

bool IsVisible(const TruthTag& t) {
  return t.visibility >= kVisibleMinVisibility && capture::ShortestSidePx(t.corners) >= kVisibleMinSidePx;
}

DetectMethod HanimcapMethod(bool tracking, int cameras) {
  capture::TagTrackerOptions options;
  options.tracking = tracking;
  auto trackers = std::make_shared<std::vector<std::unique_ptr<capture::TagTracker>>>();
  for (int c = 0; c < cameras; ++c) trackers->push_back(std::make_unique<capture::TagTracker>(options));
  return [trackers](int camera, uint64_t seq, const cv::Mat& gray) {
    capture::Frame frame;
    frame.camera = camera;
    frame.seq = seq;
    frame.gray = gray;
    return Reports(trackers->at(camera)->Process(frame));
  };
}

// Plain apriltag 3.3 as a user would call it: its default settings, every detection it returns,
// corners as it reports them (so its +0.5 px convention offset shows in its bias).
DetectMethod ApriltagMethod() {
  struct Apriltag {
    apriltag_family_t* family = tag36h11_create();
    apriltag_detector_t* detector = apriltag_detector_create();
    Apriltag() {
      apriltag_detector_add_family(detector, family);
      detector->quad_decimate = 2;
      detector->refine_edges = 1;
      detector->decode_sharpening = 0.25;
      detector->nthreads = 1;
    }
    ~Apriltag() {
      apriltag_detector_destroy(detector);
      tag36h11_destroy(family);
    }
  };
  auto at = std::make_shared<Apriltag>();
  return [at](int, uint64_t, const cv::Mat& gray) {
    image_u8_t image{gray.cols, gray.rows, int(gray.step), gray.data};
    zarray_t* detections = apriltag_detector_detect(at->detector, &image);
    std::vector<DetectedTag> out;
    for (int i = 0; i < zarray_size(detections); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections, i, &d);
      DetectedTag t;
      t.id = d->id;
      for (int k = 0; k < 4; ++k) t.corners[k] = {d->p[k][0], d->p[k][1]};
      out.push_back(t);
    }
    apriltag_detections_destroy(detections);
    return out;
  };
}

DetectMethod ArucoMethod(cv::aruco::CornerRefineMethod refine) {
  const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  const cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  parameters->cornerRefinementMethod = refine;
  return [dictionary, parameters](int, uint64_t, const cv::Mat& gray) {
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(gray, dictionary, corners, ids, parameters);
    std::vector<DetectedTag> out;
    for (size_t i = 0; i < ids.size(); ++i) {
      DetectedTag t;
      t.id = ids[i];
      for (int k = 0; k < 4; ++k) {
        const cv::Point2f& p = corners[i][kArucoCorner[k]];
        t.corners[k] = {p.x, p.y};
      }
      out.push_back(t);
    }
    return out;
  };
}

// The benchmark's figures are single-thread ones: OpenCV's parallel loops (aruco uses them) are
// held to one thread while it runs.
class OneOpenCvThread {
 public:
  OneOpenCvThread() : saved_(cv::getNumThreads()) { cv::setNumThreads(1); }
  ~OneOpenCvThread() { cv::setNumThreads(saved_); }

 private:
  int saved_;
};

}  // namespace

std::map<std::pair<int, uint64_t>, std::vector<TruthTag>> ReadTruthTags(const std::string& path,
                                                                        const std::vector<std::string>& cameras) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::FormatError(path, 0, "cannot open (a rendered session has it: hanimcap render)");
  std::map<std::pair<int, uint64_t>, std::vector<TruthTag>> truth;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::string field;
    try {
      const Json j = Json::parse(text);
      field = "camera";
      const std::string name = j.at("camera").get<std::string>();
      const auto cam = std::find(cameras.begin(), cameras.end(), name);
      if (cam == cameras.end())
        throw util::FormatError(path, line, field, "camera \"" + name + "\" is not in the session");
      field = "dropped";
      if (j.at("dropped").get<bool>()) continue;
      field = "seq";
      const uint64_t seq = j.at("seq").get<uint64_t>();
      std::vector<TruthTag>& tags = truth[{int(cam - cameras.begin()), seq}];
      const Json& list = j.at("tags");
      for (size_t i = 0; i < list.size(); ++i) {
        field = "tags[" + std::to_string(i) + "]";
        TruthTag t;
        t.id = list[i].at("id").get<int>();
        t.visibility = list[i].at("visibility").get<double>();
        const Json& corners = list[i].at("corners");
        if (corners.size() != 4) throw util::FormatError(path, line, field + ".corners", "expected 4 corners");
        for (int k = 0; k < 4; ++k)
          t.corners[k] = {corners.at(k).at(0).get<double>(), corners.at(k).at(1).get<double>()};
        tags.push_back(t);
      }
    } catch (const Json::exception& e) {
      throw util::FormatError(path, line, field, e.what());
    }
  }
  return truth;
}

TagSource ObservationSource(const capture::TagObservation& t) {
  if (t.predicted == capture::Prediction::kQuad) return TagSource::kPredictedQuad;
  if (t.predicted == capture::Prediction::kAligned) return TagSource::kAligned;
  const bool refined = t.unrefined == capture::RefineFailure::kNone;
  return t.tracked ? (refined ? TagSource::kTracked : TagSource::kTrackedUnrefined)
                   : (refined ? TagSource::kDecoded : TagSource::kDecodedUnrefined);
}

const char* TagSourceName(TagSource source) {
  switch (source) {
    case TagSource::kDecoded:
      return "decoded";
    case TagSource::kDecodedUnrefined:
      return "decoded-unrefined";
    case TagSource::kTracked:
      return "tracked";
    case TagSource::kTrackedUnrefined:
      return "tracked-unrefined";
    case TagSource::kPeer:
      return "peer";
    case TagSource::kPredictedQuad:
      return "predicted-quad";
    case TagSource::kAligned:
      return "aligned";
  }
  return "?";
}

int SizeBucket(double shortest_side_px) {
  int bucket = 0;
  while (bucket < static_cast<int>(kSizeBucketEdgesPx.size()) && !(shortest_side_px < kSizeBucketEdgesPx[bucket]))
    ++bucket;
  return bucket;
}

std::pair<double, double> SizeBucketSides(int bucket) {
  const int edges = static_cast<int>(kSizeBucketEdgesPx.size());
  return {bucket == 0 ? 0.0 : kSizeBucketEdgesPx[bucket - 1],
          bucket < edges ? kSizeBucketEdgesPx[bucket] : std::numeric_limits<double>::infinity()};
}

double PartScore::corner_rms_px() const { return corners > 0 ? std::sqrt(error_sq_sum / corners) : 0; }

double DetectScore::corner_rms_px() const { return corners > 0 ? std::sqrt(error_sq_sum / corners) : 0; }

Eigen::Vector2d DetectScore::bias_px() const {
  return corners > 0 ? Eigen::Vector2d(error_sum / corners) : Eigen::Vector2d::Zero();
}

std::vector<DetectedTag> Reports(const capture::FrameDetections& frame) {
  std::vector<DetectedTag> out;
  for (const capture::TagObservation& t : frame.tags) out.push_back({t.id, t.corners, ObservationSource(t)});
  return out;
}

DetectScore ScoreDetections(const std::map<std::pair<int, uint64_t>, std::vector<TruthTag>>& truth,
                            const std::vector<capture::FrameDetections>& frames) {
  DetectScore score;
  for (const capture::FrameDetections& d : frames)
    if (const auto it = truth.find({d.camera, d.seq}); it != truth.end()) ScoreFrame(it->second, Reports(d), &score);
  return score;
}

void ScoreFrame(const std::vector<TruthTag>& truth, const std::vector<DetectedTag>& reported, DetectScore* score) {
  std::map<int, const TruthTag*> by_id;
  for (const TruthTag& t : truth) by_id[t.id] = &t;
  // A wrong report counts in its source and in the bucket of the quad it reports.
  const auto wrong = [&](const DetectedTag& r) {
    ++score->wrong_ids;
    ++score->by_source[static_cast<int>(r.source)].wrong_ids;
    double side = 0;
    if (std::all_of(r.corners.begin(), r.corners.end(), [](const Eigen::Vector2d& c) { return c.allFinite(); }))
      side = capture::ShortestSidePx(r.corners);
    ++score->by_size[SizeBucket(side)].wrong_ids;
  };
  std::map<int, std::pair<double, const DetectedTag*>> best;  // id -> the closest report within kMatchPx
  for (const DetectedTag& r : reported) {
    const auto it = by_id.find(r.id);
    if (it == by_id.end() || it->second->visibility <= 0) {
      wrong(r);
      continue;
    }
    double worst = 0;
    bool finite = true;
    for (int k = 0; k < 4; ++k) {
      finite = finite && r.corners[k].allFinite();
      worst = std::max(worst, (r.corners[k] - it->second->corners[k]).norm());
    }
    if (!finite || worst > kMatchPx) {
      wrong(r);
      continue;
    }
    const auto [b, first] = best.try_emplace(r.id, worst, &r);
    if (first) continue;
    // One tag reported twice: the worse of the two is wrong.
    if (worst < b->second.first) {
      wrong(*b->second.second);
      b->second = {worst, &r};
    } else {
      wrong(r);
    }
  }
  for (const TruthTag& t : truth) {
    const bool whole = t.visibility >= 1;
    PartScore* size = whole ? &score->by_size[SizeBucket(capture::ShortestSidePx(t.corners))] : nullptr;
    if (size) ++size->whole;
    const auto b = best.find(t.id);
    if (whole && b != best.end()) {
      ++size->found;
      PartScore& source = score->by_source[static_cast<int>(b->second.second->source)];
      ++source.found;
      for (int k = 0; k < 4; ++k) {
        const double e2 = (b->second.second->corners[k] - t.corners[k]).squaredNorm();
        size->error_sq_sum += e2;
        source.error_sq_sum += e2;
        ++size->corners;
        ++source.corners;
      }
    }
    if (!IsVisible(t)) continue;
    ++score->visible;
    score->visible_whole += whole;
    if (b == best.end()) continue;
    ++score->found;
    score->found_whole += whole;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d e = b->second.second->corners[k] - t.corners[k];
      score->error_sum += e;
      score->error_sq_sum += e.squaredNorm();
      ++score->corners;
    }
  }
}

const std::vector<std::string>& DetectMethodNames() {
  static const std::vector<std::string> names = {"hanimcap-tracked", "hanimcap-full", "apriltag", "opencv-aruco-subpix",
                                                 "opencv-aruco-apriltag"};
  return names;
}

bool IsPeerMethod(const std::string& name) { return name.rfind("hanimcap-", 0) != 0; }

DetectMethod MakeDetectMethod(const std::string& name, int cameras) {
  if (name == "hanimcap-tracked") return HanimcapMethod(true, cameras);
  if (name == "hanimcap-full") return HanimcapMethod(false, cameras);
  if (name == "apriltag") return ApriltagMethod();
  if (name == "opencv-aruco-subpix") return ArucoMethod(cv::aruco::CORNER_REFINE_SUBPIX);
  if (name == "opencv-aruco-apriltag") return ArucoMethod(cv::aruco::CORNER_REFINE_APRILTAG);
  std::string known;
  for (const std::string& n : DetectMethodNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown detection method \"" + name + "\" (known: " + known + ")");
}

std::vector<DetectBenchResult> RunDetectBench(const DetectBenchOptions& options) {
  capture::SessionReaderOptions reader_options;
  reader_options.decode = false;  // decoded here, once for all methods, outside their timing
  capture::SessionReader reader(options.session, reader_options);
  const std::string truth_dir = reader.manifest().truth.empty() ? "truth" : reader.manifest().truth;
  const std::string truth_path = (std::filesystem::path(options.session) / truth_dir / "tags.jsonl").string();
  if (!std::filesystem::exists(truth_path))
    throw std::runtime_error(truth_path +
                             " is missing: bench detect needs a rendered session with its truth (hanimcap render)");
  std::vector<std::string> names;
  for (const capture::CameraInfo& c : reader.cameras()) names.push_back(c.name);
  const auto truth = ReadTruthTags(truth_path, names);

  std::vector<DetectBenchResult> results;
  std::vector<DetectMethod> methods;
  for (const std::string& name : options.methods) {
    methods.push_back(MakeDetectMethod(name, int(names.size())));
    results.push_back({name, {}});
  }

  int available = 0;
  for (size_t c = 0; c < names.size(); ++c) available += int(reader.num_frames(int(c)));
  const int total = options.frames > 0 ? std::min(options.frames, available) : available;
  const int peers = options.peer_frames > 0 ? std::min(options.peer_frames, total) : total;
  // Frame i is a peer frame when it starts a new one of `peers` equal slices of the run.
  const auto is_peer_frame = [&](int i) {
    return int(int64_t(i + 1) * peers / total) > int(int64_t(i) * peers / total);
  };

  const OneOpenCvThread one_thread;
  capture::GrayDecoder decoder;
  cv::Mat gray;
  std::string error;
  for (int i = 0; i < total; ++i) {
    std::optional<capture::Frame> frame = reader.Next();
    if (!frame) break;
    const capture::CameraInfo& info = reader.cameras()[frame->camera];
    if (!decoder.Decode(frame->data.data(), frame->data.size(), info.format, info.width, info.height, &gray, &error))
      throw std::runtime_error(info.name + " seq " + std::to_string(frame->seq) + " does not decode (" + error +
                               "): a rendered session should not have broken frames");
    const auto t = truth.find({frame->camera, frame->seq});
    if (t == truth.end())
      throw std::runtime_error(truth_path + " has no line for " + info.name + " seq " + std::to_string(frame->seq));
    for (size_t m = 0; m < methods.size(); ++m) {
      if (IsPeerMethod(results[m].method) && !is_peer_frame(i)) continue;
      const auto start = std::chrono::steady_clock::now();
      const std::vector<DetectedTag> found = methods[m](frame->camera, frame->seq, gray);
      results[m].score.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ++results[m].score.frames;
      ScoreFrame(t->second, found, &results[m].score);
    }
    if (options.progress) options.progress(i + 1, total);
  }
  return results;
}

std::string DetectResultJson(const DetectBenchResult& r) {
  const DetectScore& s = r.score;
  const Eigen::Vector2d bias = s.bias_px();
  nlohmann::ordered_json j;
  j["bench"] = "detect";
  j["method"] = r.method;
  j["frames"] = s.frames;
  j["visible"] = s.visible;
  j["recall"] = s.recall();
  j["visible_whole"] = s.visible_whole;
  j["recall_whole"] = s.recall_whole();
  j["wrong_ids"] = s.wrong_ids;
  j["corner_rms_px"] = s.corner_rms_px();
  j["corner_bias_px"] = bias.norm();
  j["bias_x_px"] = bias.x();
  j["bias_y_px"] = bias.y();
  j["ms_per_frame"] = s.ms_per_frame();
  AddScoreParts(s, &j);
  return j.dump();
}

void AddScoreParts(const DetectScore& s, nlohmann::ordered_json* j) {
  nlohmann::ordered_json sizes = nlohmann::ordered_json::array();
  for (int b = 0; b < kNumSizeBuckets; ++b) {
    const PartScore& p = s.by_size[b];
    const auto [min_px, max_px] = SizeBucketSides(b);
    nlohmann::ordered_json o;
    o["min_px"] = min_px;
    o["max_px"] = std::isinf(max_px) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(max_px);
    o["whole"] = p.whole;
    o["found"] = p.found;
    o["recall"] = p.recall();
    o["wrong_ids"] = p.wrong_ids;
    o["corner_rms_px"] = p.corner_rms_px();
    sizes.push_back(std::move(o));
  }
  (*j)["by_size"] = std::move(sizes);
  nlohmann::ordered_json sources = nlohmann::ordered_json::object();
  for (int k = 0; k < kNumTagSources; ++k) {
    const PartScore& p = s.by_source[k];
    if (p.found == 0 && p.wrong_ids == 0) continue;
    sources[TagSourceName(TagSource(k))] = {
        {"found", p.found}, {"wrong_ids", p.wrong_ids}, {"corner_rms_px", p.corner_rms_px()}};
  }
  (*j)["by_source"] = std::move(sources);
}

std::string DetectResultTable(const std::vector<DetectBenchResult>& results) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %7s %8s %8s %8s %6s %9s %9s %8s %8s %9s\n", "method", "frames", "visible",
                "recall", "whole", "wrong", "rms px", "bias px", "bias x", "bias y", "ms/frame");
  out += line;
  for (const DetectBenchResult& r : results) {
    const DetectScore& s = r.score;
    const Eigen::Vector2d bias = s.bias_px();
    std::snprintf(line, sizeof line, "%-22s %7d %8d %8.4f %8.4f %6d %9.3f %9.3f %8.3f %8.3f %9.2f\n", r.method.c_str(),
                  s.frames, s.visible, s.recall(), s.recall_whole(), s.wrong_ids, s.corner_rms_px(), bias.norm(),
                  bias.x(), bias.y(), s.ms_per_frame());
    out += line;
  }
  for (const DetectBenchResult& r : results) {
    std::snprintf(line, sizeof line, "\n%s, wholly visible tags by shortest side:\n%-10s %7s %8s %6s %9s\n",
                  r.method.c_str(), "side px", "whole", "recall", "wrong", "rms px");
    out += line;
    for (int b = 0; b < kNumSizeBuckets; ++b) {
      const PartScore& p = r.score.by_size[b];
      const auto [min_px, max_px] = SizeBucketSides(b);
      const std::string range = min_px == 0          ? fmt::format("<{:g}", max_px)
                                : std::isinf(max_px) ? fmt::format(">={:g}", min_px)
                                                     : fmt::format("{:g}-{:g}", min_px, max_px);
      std::snprintf(line, sizeof line, "%-10s %7d %8.4f %6d %9.3f\n", range.c_str(), p.whole, p.recall(), p.wrong_ids,
                    p.corner_rms_px());
      out += line;
    }
  }
  return out;
}

}  // namespace hanimcap::bench
