// What the tag-detection tests share: one rendered frame of the tagged humanoid with its truth.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/rig.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "synth/jpeg.h"
#include "synth/random.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "synth/subject_variation.h"

namespace tag_test {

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
  double read_noise = 2;      // DN
  int jpeg_quality = 90;      // 0: no compression (the sensor's bytes as they are)
  uint64_t seed = 1;
};

// A camera at `eye` looking at `target` (f in px, no distortion unless k1).
inline calib::RigCamera Camera(int width, int height, double f, const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                               double k1 = 0) {
  calib::RigCamera c;
  c.camera.name = "cam0";
  c.camera.width = width;
  c.camera.height = height;
  c.camera.intrinsics = {f, f, (width - 1) / 2.0 + 0.3, (height - 1) / 2.0 - 0.2};
  c.camera.distortion = {k1, 0, 0, 0, 0};
  c.T_world_cam = calib::LookAt(eye, target);
  return c;
}

// A webcam 1.8 m in front of the subject's chest: 1280x720, tags of about 20-40 px.
inline calib::RigCamera FrontCamera() { return Camera(1280, 720, 1000, {0.3, 1.3, 1.8}, {0, 1.1, 0}); }

// Renders `poses` (one: an instant; several: a motion-blurred exposure) of the nominal subject
// wearing the default marker set, seen by `camera`.
inline RenderedFrame Render(const calib::RigCamera& camera, const std::vector<hanim::Pose>& poses,
                            const RenderSettings& settings = {}) {
  calib::Rig rig;
  rig.cameras.push_back(camera);
  const hanim::Subject subject = synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
  const synth::Studio studio = synth::MakeStudio(rig, subject, settings.seed);
  synth::SensorOptions sensor;
  sensor.read_noise = settings.read_noise;
  sensor.shot_noise_gain = 0;
  synth::Rng rng(settings.seed + 100);
  std::vector<uint8_t> bytes;
  synth::Expose(synth::RenderRadiance(studio, 0, poses), sensor, rng, &bytes);
  const int w = camera.camera.width, h = camera.camera.height;
  RenderedFrame frame;
  if (settings.jpeg_quality > 0) {
    frame.gray = cv::imdecode(synth::EncodeGrayJpeg(bytes.data(), w, h, settings.jpeg_quality), cv::IMREAD_GRAYSCALE);
  } else {
    frame.gray = cv::Mat(h, w, CV_8UC1, bytes.data()).clone();
  }
  for (const synth::TagTruth& t : synth::TruthAt(studio, 0, poses[poses.size() / 2])) {
    TrueTag tt;
    tt.id = studio.figure.subject.markers.tags[t.tag].id;
    tt.corners = t.corners;
    tt.visibility = t.visibility;
    tt.shortest_side = 1e9;
    for (int k = 0; k < 4; ++k) tt.shortest_side = std::min(tt.shortest_side, (t.corners[(k + 1) % 4] - t.corners[k]).norm());
    frame.truth.push_back(tt);
  }
  return frame;
}

// The rest pose of the default LOA 1 skeleton, or frame `index` of a built-in motion at 30 fps.
inline hanim::Pose MotionPose(const std::string& motion, int index) {
  const hanim::Subject subject = synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
  const hanim::Body body = hanim::MakeBody(subject);
  const hanim::Motion m = hanim::BuiltinMotion(motion, body.skeleton(), 4, 30);
  return m.frames.at(index);
}

}  // namespace tag_test
