// A smoke test of realism: apriltag 3.3, the detector the project uses, finds the rendered tags
// (noise and MJPEG compression included) with the right ids and corners near the truth.
#include <cmath>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "capture/gray_encoder.h"
#include "capture/tag_observation.h"
#include "hanim/builtin_motions.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "synth/subject_variation.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

TEST(AprilTag, DetectsTheRenderedTags) {
  calib::Rig rig;
  // A webcam 2.2 m in front of the subject: tags of 20-35 px, as the shipped rigs see them.
  rig.cameras.push_back(synth_test::LookingCamera("cam", 1280, 720, 900, {0.4, 1.4, 2.2}, {0, 1.0, 0}, -0.05));
  const hanim::Subject subject = synth::DrawSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected, 2);
  const synth::Studio studio = synth::MakeStudio(rig, subject, 2);
  const hanim::Motion motion = hanim::WaveMotion(studio.figure.body.skeleton(), 1, 30);
  const hanim::Pose& pose = motion.frames[10];

  synth::Rng rng(9);
  std::vector<uint8_t> gray;
  synth::Expose(synth::RenderRadiance(studio, 0, {pose}), synth::SensorOptions{}, rng, &gray);
  const std::vector<uint8_t> jpeg = capture::EncodeGrayJpeg(gray.data(), 1280, 720, 90);
  cv::Mat image = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(image.cols, 1280);

  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->nthreads = 1;
  detector->quad_decimate = 1;  // the tags are small
  image_u8_t im{image.cols, image.rows, int(image.step), image.data};
  zarray_t* detections = apriltag_detector_detect(detector, &im);

  std::map<int, synth::TagTruth> truth;  // by id
  for (const synth::TagTruth& t : synth::TruthAt(studio, 0, pose))
    truth[studio.figure.subject.markers.tags[t.tag].id] = t;
  int found = 0, wrong = 0;
  double corner_error = 0;
  std::map<int, bool> detected;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d;
    zarray_get(detections, i, &d);
    if (d->hamming > 1) continue;
    const auto it = truth.find(d->id);
    if (it == truth.end() || it->second.visibility == 0) {
      ++wrong;
      continue;
    }
    ++found;
    detected[d->id] = true;
    // apriltag 3.3 reports corners half a pixel off OpenCV's convention (docs: formats.md).
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d p(d->p[k][0] - 0.5, d->p[k][1] - 0.5);
      corner_error = std::max(corner_error, (p - it->second.corners[k]).norm());
    }
  }
  // Tags that are whole, face the camera and are big enough: the detector should find them all.
  int easy = 0, easy_found = 0;
  for (const auto& [id, t] : truth) {
    if (t.visibility == 1 && capture::ShortestSidePx(t.corners) > 18) {
      ++easy;
      easy_found += detected.count(id);
    }
  }
  std::printf("apriltag: %d detections, %d of %d easy tags, %d wrong, worst corner %.2f px\n", found, easy_found, easy,
              wrong, corner_error);
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(easy, 6);
  EXPECT_GE(found, 10);
  EXPECT_GE(easy_found, easy * 9 / 10);
  EXPECT_LT(corner_error, 1.0);  // the same corners in the same order

  apriltag_detections_destroy(detections);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
}

}  // namespace
}  // namespace hanimcap
