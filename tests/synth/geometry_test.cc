// The building blocks of the renderer: ray intersections, the ray map, the tag patterns, the
// pixel sample pattern.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>
}

#include "calib/example_rigs.h"
#include "synth/intersect.h"
#include "synth/raster.h"
#include "synth/ray_map.h"
#include "synth/tag_pattern.h"

namespace hanimcap {
namespace {

// The first point along the ray where the signed distance changes sign, by dense stepping and
// bisection: slow, but obviously right.
double MarchRoundCone(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b, double ra, double rb) {
  const double step = 1e-3;
  double prev = synth::RoundConeDistance(o, a, b, ra, rb);
  for (double t = step; t < 10; t += step) {
    const double cur = synth::RoundConeDistance(o + t * d, a, b, ra, rb);
    if (prev > 0 && cur <= 0) {
      double lo = t - step, hi = t;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (synth::RoundConeDistance(o + mid * d, a, b, ra, rb) > 0 ? lo : hi) = mid;
      }
      return hi;
    }
    prev = cur;
  }
  return synth::kMiss;
}

TEST(Intersect, RoundConeAgreesWithItsDistanceFunction) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int hits = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a(u(rng) * 0.3, u(rng) * 0.3, u(rng) * 0.3);
    const Eigen::Vector3d b(u(rng) * 0.3, u(rng) * 0.3, u(rng) * 0.3);
    const double ra = 0.05 + 0.1 * std::abs(u(rng)), rb = 0.05 + 0.1 * std::abs(u(rng));
    const Eigen::Vector3d o = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized() * 2;
    // Aim near the axis: most rays hit, some pass by the silhouette.
    const double s = 0.5 + 0.7 * u(rng);
    const Eigen::Vector3d target = a + s * (b - a) + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.1;
    const Eigen::Vector3d d = (target - o).normalized();
    Eigen::Vector3d n;
    const double t = synth::IntersectRoundCone(o, d, a, b, ra, rb, &n);
    const double expected = MarchRoundCone(o, d, a, b, ra, rb);
    if (expected == synth::kMiss) {
      // A ray that only grazes the solid between two march steps may be missed by the march.
      if (t != synth::kMiss) {
        EXPECT_NEAR(synth::RoundConeDistance(o + t * d, a, b, ra, rb), 0, 1e-9);
      }
      continue;
    }
    ++hits;
    ASSERT_NEAR(t, expected, 1e-6) << "trial " << trial;
    EXPECT_NEAR(n.norm(), 1, 1e-9);
    // The normal points out: a step along it leaves the solid.
    EXPECT_GT(synth::RoundConeDistance(o + t * d + 1e-4 * n, a, b, ra, rb), 0);
  }
  EXPECT_GT(hits, 200);
}

TEST(Intersect, EllipsoidHitIsOnItsSurface) {
  const Eigen::Vector3d c(0.1, 1.2, -0.3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d radii(0.2, 0.1, 0.05);
  const Eigen::Vector3d o(0, 1, 3);
  Eigen::Vector3d n;
  const double t = synth::IntersectEllipsoid(o, (c - o).normalized(), c, R, radii, &n);
  ASSERT_LT(t, synth::kMiss);
  EXPECT_NEAR(synth::EllipsoidLevel(o + t * (c - o).normalized(), c, R, radii), 1, 1e-12);
  EXPECT_LT(n.dot((c - o).normalized()), 0);
  EXPECT_EQ(synth::IntersectEllipsoid(o, Eigen::Vector3d(0, 1, 0), c, R, radii, nullptr), synth::kMiss);
}

// The ray map's corner rays project back onto their pixel corners, and rays interpolated inside
// a pixel land within 1e-3 px of the sample position, for the example rigs' distortion.
TEST(RayMap, MatchesTheCameraModel) {
  const calib::Camera camera = calib::ExampleRig("studio4").cameras[0].camera;
  const synth::RayMap map = synth::MakeRayMap(camera);
  ASSERT_EQ(map.corners.size(), size_t(camera.width + 1) * (camera.height + 1));
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> ui(0, camera.width - 1), vi(0, camera.height - 1);
  std::uniform_real_distribution<double> f(0, 1);
  double worst_corner = 0, worst_sample = 0;
  for (int k = 0; k < 2000; ++k) {
    const int i = ui(rng), j = vi(rng);
    Eigen::Vector2d uv;
    ASSERT_TRUE(calib::ProjectPoint(camera, map.Corner(i, j).cast<double>(), &uv));
    worst_corner = std::max(worst_corner, (uv - Eigen::Vector2d(i - 0.5, j - 0.5)).norm());
    const double fx = f(rng), fy = f(rng);
    ASSERT_TRUE(calib::ProjectPoint(camera, synth::InterpolateRay(map, i, j, fx, fy), &uv));
    worst_sample = std::max(worst_sample, (uv - Eigen::Vector2d(i - 0.5 + fx, j - 0.5 + fy)).norm());
  }
  EXPECT_LT(worst_corner, 1e-4);  // float storage of unit rays: about 5e-8 rad
  EXPECT_LT(worst_sample, 1e-3);
  EXPECT_GT(map.max_radius, 0.9);
}

TEST(TagPattern, IsTheFamilyImageWithAMargin) {
  const synth::TagPattern p = synth::MakeTagPattern("tag36h11", 7, 0.08);
  EXPECT_EQ(p.image_cells, 10);
  EXPECT_DOUBLE_EQ(p.cell_size, 0.01);
  EXPECT_DOUBLE_EQ(p.half_extent, 0.06);  // 10 cells + 1 cell of margin on each side
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* image = apriltag_to_image(family, 7);
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) EXPECT_EQ(p.IsWhite(c, r), image->buf[r * image->stride + c] > 127) << r << " " << c;
  }
  image_u8_destroy(image);
  tag36h11_destroy(family);
  // The black square's corner (-size/2, -size/2) is the bottom-left of the printed image.
  int column, row;
  p.CellAt(-0.04 + 1e-6, -0.04 + 1e-6, &column, &row);
  EXPECT_EQ(column, 1);
  EXPECT_EQ(row, 8);
  EXPECT_FALSE(p.IsWhite(column, row));
  p.CellAt(-0.04 - 1e-6, -0.04 - 1e-6, &column, &row);
  EXPECT_TRUE(p.IsWhite(column, row));
  p.CellAt(-0.055, 0.055, &column, &row);  // in the extra margin
  EXPECT_EQ(column, -1);
  EXPECT_TRUE(p.IsWhite(column, row));

  EXPECT_THROW(synth::MakeTagPattern("tag99h1", 0, 0.05), std::invalid_argument);
  EXPECT_THROW(synth::MakeTagPattern("tag36h11", 587, 0.05), std::invalid_argument);
  EXPECT_THROW(synth::MakeTagPattern("tag36h11", 0, 0), std::invalid_argument);
}

// Every sample has its own row and its own column of the n x n grid.
TEST(PixelSamples, AreALatinSquare) {
  for (int n : {16, 25, 64}) {
    const auto samples = synth::PixelSamples(n);
    ASSERT_EQ(int(samples.size()), n);
    std::vector<int> rows(n, 0), cols(n, 0);
    for (const auto& s : samples) {
      ++cols[int(s.x() * n)];
      ++rows[int(s.y() * n)];
    }
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(rows[k], 1);
      EXPECT_EQ(cols[k], 1);
    }
  }
}

}  // namespace
}  // namespace hanimcap
