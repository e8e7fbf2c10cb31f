// What the tag-detection tests share: one rendered frame of the tagged humanoid with its truth.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/rig.h"
#include "capture/gray_encoder.h"
#include "capture/tag_observation.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "synth/random.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "synth/subject_variation.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap::tag_test {

struct TrueTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // OpenCV convention, apriltag order
  double visibility = 0;
  double shortest_side = 0;  // px
};

struct RenderedFrame {
  cv::Mat gray;  // CV_8UC1
  std::vector<TrueTag> truth;
  const TrueTag* Find(int id) const {
    for (const TrueTag& t : truth)
      if (t.id == id) return &t;
    return nullptr;
  }
};

struct RenderSettings {
  double read_noise = 2;  // DN
  int jpeg_quality = 90;  // 0: no compression (the sensor's bytes as they are)
  uint64_t seed = 1;
  std::string family = "tag36h11";  // printed on every tag of the marker set
};

// A camera at `eye` looking at `target` (f in px, no distortion unless k1).
inline calib::RigCamera Camera(int width, int height, double f, const Eigen::Vector3d& eye,
                               const Eigen::Vector3d& target, double k1 = 0) {
  return synth_test::LookingCamera("cam0", width, height, f, eye, target, k1);
}

// A webcam 1.8 m in front of the subject's chest: 1280x720, tags of about 20-40 px.
inline calib::RigCamera FrontCamera() { return Camera(1280, 720, 1000, {0.3, 1.3, 1.8}, {0, 1.1, 0}); }

// The nominal subject wearing the default marker set in the studio, seen by `camera`: set up once
// (the costly part, ~0.1 s at 640x360 and ~0.4 s at 1280x720), then rendered frame after frame,
// each with its own sensor noise.
class Scene {
 public:
  explicit Scene(const calib::RigCamera& camera, const RenderSettings& settings = {})
      : settings_(settings), studio_(MakeStudio(camera, settings)), rng_(settings.seed + 100) {}

  // Renders `poses` (one: an instant; several: a motion-blurred exposure); the truth is the middle
  // pose's.
  RenderedFrame Render(const std::vector<hanim::Pose>& poses) {
    synth::SensorOptions sensor;
    sensor.read_noise = settings_.read_noise;
    sensor.shot_noise_gain = 0;
    std::vector<uint8_t> bytes;
    synth::Expose(synth::RenderRadiance(studio_, 0, poses), sensor, rng_, &bytes);
    const calib::Camera& camera = studio_.rig.cameras[0].camera;
    const int w = camera.width, h = camera.height;
    RenderedFrame frame;
    if (settings_.jpeg_quality > 0) {
      frame.gray =
          cv::imdecode(capture::EncodeGrayJpeg(bytes.data(), w, h, settings_.jpeg_quality), cv::IMREAD_GRAYSCALE);
    } else {
      frame.gray = cv::Mat(h, w, CV_8UC1, bytes.data()).clone();
    }
    for (const synth::TagTruth& t : synth::TruthAt(studio_, 0, poses[poses.size() / 2])) {
      TrueTag tt;
      tt.id = studio_.figure.subject.markers.tags[t.tag].id;
      tt.corners = t.corners;
      tt.visibility = t.visibility;
      tt.shortest_side = capture::ShortestSidePx(t.corners);
      frame.truth.push_back(tt);
    }
    return frame;
  }

 private:
  static synth::Studio MakeStudio(const calib::RigCamera& camera, const RenderSettings& settings) {
    calib::Rig rig;
    rig.cameras.push_back(camera);
    hanim::MarkerSet markers = hanim::DefaultMarkerSet();
    for (hanim::TagMount& tag : markers.tags) tag.family = settings.family;
    return synth::MakeStudio(rig, synth::NominalSubject(markers, 1, hanim::Table::kCorrected), settings.seed);
  }
  RenderSettings settings_;
  synth::Studio studio_;
  synth::Rng rng_;
};

// One frame of a Scene.
inline RenderedFrame Render(const calib::RigCamera& camera, const std::vector<hanim::Pose>& poses,
                            const RenderSettings& settings = {}) {
  return Scene(camera, settings).Render(poses);
}

// Detections scored against the truth. A tag counts as visible (must be found) when it is at least
// 90 % visible and its shortest side is at least 16 px; corner errors are over the visible tags
// found.
struct Score {
  int visible = 0;
  int found = 0;  // visible and reported
  int wrong = 0;  // reported with an id not in view, or with a corner more than 3 px off
  int corners = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double sum_sq = 0;
  double max_error = 0;

  static bool Visible(const TrueTag& t) { return t.visibility >= 0.9 && t.shortest_side >= 16; }
  static double MaxCornerError(const TrueTag& t, const capture::TagObservation& o) {
    double e = 0;
    for (int k = 0; k < 4; ++k) e = std::max(e, (o.corners[k] - t.corners[k]).norm());
    return e;
  }
  void Add(const RenderedFrame& frame, const std::vector<capture::TagObservation>& tags) {
    for (const TrueTag& t : frame.truth) visible += Visible(t);
    for (const capture::TagObservation& o : tags) {
      const TrueTag* t = frame.Find(o.id);
      if (!t || MaxCornerError(*t, o) > 3) {
        ++wrong;
        continue;
      }
      if (!Visible(*t)) continue;
      ++found;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d e = o.corners[k] - t->corners[k];
        sum += e;
        sum_sq += e.squaredNorm();
        max_error = std::max(max_error, e.norm());
        ++corners;
      }
    }
  }
  double Recall() const { return visible ? static_cast<double>(found) / visible : 0; }
  double Rms() const { return corners ? std::sqrt(sum_sq / corners) : 0; }  // of the 2-D error
  Eigen::Vector2d Bias() const { return corners ? Eigen::Vector2d(sum / corners) : Eigen::Vector2d::Zero(); }
};

// The rest pose of the default LOA 1 skeleton, or frame `index` of a built-in motion at 30 fps.
inline hanim::Pose MotionPose(const std::string& motion, int index) {
  const hanim::Subject subject = synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
  const hanim::Body body = hanim::MakeBody(subject);
  const hanim::Motion m = hanim::BuiltinMotion(motion, body.skeleton(), 4, 30);
  return m.frames.at(index);
}

}  // namespace hanimcap::tag_test
