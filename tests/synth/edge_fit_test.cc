// The rendered edges lie where the truth says: on a noise-free, uncompressed render, a simple edge
// fit finds every edge of every fully visible tag within 0.05 px of the true line. The camera has no distortion,
// so the true edges are straight lines between the true corners.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "hanim/pose.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;
  double at(int x, int y) const { return pixels[size_t(y) * width + x]; }
};

// The edge crossings along columns (for an edge closer to horizontal) or rows: at each pixel line
// across the edge, the centroid of the intensity differences within `reach` px of the true line
// (the centroid of the gradient: for an area-sampled step edge it is exactly where the edge
// crosses). Then a total least squares line through the crossings. Returns the largest distance
// from the fitted line to the true one over the middle of the edge, or -1 if the edge is unusable.
double EdgeFitError(const Image& im, const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, double reach) {
  const Eigen::Vector2d d = p1 - p0;
  const bool along_x = std::abs(d.x()) >= std::abs(d.y());
  std::vector<Eigen::Vector2d> points;
  const double lo = 0.15, hi = 0.85;  // away from the corners, where two edges meet
  const double a0 = along_x ? std::min(p0.x(), p1.x()) : std::min(p0.y(), p1.y());
  const double a1 = along_x ? std::max(p0.x(), p1.x()) : std::max(p0.y(), p1.y());
  const double span = a1 - a0;
  for (int a = int(std::ceil(a0 + lo * span)); a <= int(std::floor(a0 + hi * span)); ++a) {
    // Where the true line crosses this column (row).
    const double s = along_x ? (a - p0.x()) / d.x() : (a - p0.y()) / d.y();
    const double c = along_x ? p0.y() + s * d.y() : p0.x() + s * d.x();
    const int b0 = int(std::floor(c - reach)), b1 = int(std::ceil(c + reach));
    if (b0 < 0 || b1 >= (along_x ? im.height : im.width)) return -1;
    double sum = 0, moment = 0;
    double vmin = 1e9, vmax = -1e9;
    for (int b = b0; b < b1; ++b) {
      const double v0 = along_x ? im.at(a, b) : im.at(b, a);
      const double v1 = along_x ? im.at(a, b + 1) : im.at(b + 1, a);
      sum += v1 - v0;
      moment += (v1 - v0) * (b + 0.5);
      vmin = std::min({vmin, v0, v1});
      vmax = std::max({vmax, v0, v1});
    }
    if (vmax - vmin < 30) return -1;  // no contrast: not the tag's edge
    const double crossing = moment / sum;
    points.push_back(along_x ? Eigen::Vector2d(a, crossing) : Eigen::Vector2d(crossing, a));
  }
  if (points.size() < 10) return -1;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
  const Eigen::Vector2d normal = eig.eigenvectors().col(0);  // smallest eigenvalue
  // The fitted line's distance from the true line at the ends of the fitted stretch.
  double worst = 0;
  for (double s : {lo, hi}) worst = std::max(worst, std::abs(normal.dot(p0 + s * d - mean)));
  return worst;
}

TEST(EdgeFit, FindsEveryTagEdgeWithinFiveHundredthsOfAPixel) {
  calib::Rig rig;
  // Close enough for tags of 40 px and more: cells of 5 px, so the fit's reach stays in one cell.
  rig.cameras.push_back(synth_test::LookingCamera("front", 1280, 720, 1100, {0.35, 1.25, 1.45}, {0, 1.1, 0}));
  rig.cameras.push_back(synth_test::LookingCamera("side", 1280, 720, 1100, {1.4, 1.0, 0.5}, {0.1, 0.9, 0}));
  const synth::Studio studio = synth::MakeStudio(rig, synth_test::DefaultSubject(), 1);
  hanim::Pose pose = hanim::Pose::Identity(studio.figure.body.num_joints());
  int edges = 0;
  double worst = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const std::vector<float> radiance = synth::RenderRadiance(studio, cam, {pose});
    synth::SensorOptions noiseless;
    noiseless.read_noise = 0;
    noiseless.shot_noise_gain = 0;
    synth::Rng unused(0);
    Image im{1280, 720, {}};
    synth::Expose(radiance, noiseless, unused, &im.pixels);
    for (const synth::TagTruth& t : synth::TruthAt(studio, cam, pose)) {
      if (t.visibility < 1) continue;
      const double cell_fraction = studio.figure.patterns[t.tag].cell_size / studio.figure.tags[t.tag].size;
      double area = 0;  // of the black square in the image (shoelace)
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d& a = t.corners[k];
        const Eigen::Vector2d& b = t.corners[(k + 1) % 4];
        area += 0.5 * (a.x() * b.y() - b.x() * a.y());
      }
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d& p0 = t.corners[k];
        const Eigen::Vector2d& p1 = t.corners[(k + 1) % 4];
        // The black border is one cell wide, measured across the edge: reach no further into the
        // tag than that (a tag seen at a slant has narrow cells across some edges).
        const double cell_px = std::abs(area) / (p1 - p0).norm() * cell_fraction;
        if ((p1 - p0).norm() < 35 || cell_px < 4.5) continue;
        const double e = EdgeFitError(im, p0, p1, std::min(3.0, cell_px - 1.5));
        if (e < 0) continue;
        ++edges;
        worst = std::max(worst, e);
        EXPECT_LT(e, 0.05) << "camera " << cam << " tag " << studio.figure.subject.markers.tags[t.tag].id << " edge "
                           << k;
      }
    }
  }
  EXPECT_GE(edges, 24);
  std::printf("edge fit: %d edges, worst %.4f px\n", edges, worst);
}

}  // namespace
}  // namespace hanimcap
