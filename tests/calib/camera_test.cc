// The camera models agree with OpenCV's projections, invert exactly over the whole image, refuse
// pixels they cannot invert, and differentiate correctly through ceres::Jet.
#include <cmath>
#include <random>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <opencv2/calib3d.hpp>

#include "calib/camera.h"

namespace hanimcap::calib {
namespace {

Camera MakeCamera(CameraModel model, double fx, double fy, double cx, double cy, std::array<double, 5> distortion,
                  int width = 1280, int height = 720) {
  Camera camera;
  camera.name = "test";
  camera.model = model;
  camera.width = width;
  camera.height = height;
  camera.intrinsics = {fx, fy, cx, cy};
  camera.distortion = distortion;
  return camera;
}

// Strong barrel distortion with tangential terms and k3, as a cheap wide webcam has.
Camera StrongRadtan() {
  return MakeCamera(CameraModel::kPinholeRadtan, 902.5, 897.3, 645.3, 355.8, {-0.3, 0.1, 1.2e-3, -8e-4, -0.015});
}

Camera Pincushion() {
  return MakeCamera(CameraModel::kPinholeRadtan, 1100.2, 1101.7, 633.1, 368.4, {0.12, 0.05, -5e-4, 3e-4, 0.01});
}

// A wide fisheye (about 150 degrees across the diagonal) with Kalibr-typical equidistant terms.
Camera Fisheye() {
  return MakeCamera(CameraModel::kFisheyeEquidistant, 501.7, 500.9, 641.2, 357.6, {-0.013, 0.021, -0.018, 0.005, 0});
}

std::vector<Camera> TestCameras() { return {StrongRadtan(), Pincushion(), Fisheye()}; }

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Random camera-frame points whose pixels lie inside the image (plus a few near the optical axis,
// where the fisheye model switches to its series form).
std::vector<Eigen::Vector3d> PointsInView(const Camera& camera, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_real_distribution<double> depth(0.3, 12);
  const double reach = camera.model == CameraModel::kFisheyeEquidistant ? 6 : 1.3;  // in x/z
  std::vector<Eigen::Vector3d> points = {{0, 0, 1}, {1e-7, -2e-7, 1}, {4e-4, 7e-4, 0.9}, {1.1e-3, -1e-5, 1.2}};
  while (static_cast<int>(points.size()) < count) {
    const double z = depth(rng);
    const Eigen::Vector3d p(unit(rng) * reach * z, unit(rng) * reach * z, z);
    Eigen::Vector2d uv;
    if (ProjectPoint(camera, p, &uv) && IsInImage(camera, uv)) points.push_back(p);
  }
  return points;
}

TEST(Camera, ModelNames) {
  for (CameraModel model : {CameraModel::kPinholeRadtan, CameraModel::kFisheyeEquidistant}) {
    CameraModel parsed;
    ASSERT_TRUE(ParseCameraModel(CameraModelName(model), &parsed));
    EXPECT_EQ(parsed, model);
  }
  CameraModel parsed;
  EXPECT_FALSE(ParseCameraModel("pinhole", &parsed));
  EXPECT_EQ(NumDistortionParams(CameraModel::kPinholeRadtan), 5);
  EXPECT_EQ(NumDistortionParams(CameraModel::kFisheyeEquidistant), 4);
}

TEST(Camera, RadtanMatchesOpenCvProjectPoints) {
  for (const Camera& camera : {StrongRadtan(), Pincushion()}) {
    const std::vector<Eigen::Vector3d> points = PointsInView(camera, 2000, 1);
    std::vector<cv::Point3d> object;
    for (const auto& p : points) object.emplace_back(p.x(), p.y(), p.z());
    const cv::Matx33d K(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
    const std::vector<double> dist(camera.distortion.begin(), camera.distortion.end());
    std::vector<cv::Point2d> expected;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, expected);
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectPoint(camera, points[i], &uv));
      EXPECT_NEAR(uv.x(), expected[i].x, 1e-9) << i;
      EXPECT_NEAR(uv.y(), expected[i].y, 1e-9) << i;
    }
  }
}

TEST(Camera, FisheyeMatchesOpenCvFisheyeProjectPoints) {
  const Camera camera = Fisheye();
  const std::vector<Eigen::Vector3d> points = PointsInView(camera, 2000, 2);
  std::vector<cv::Point3d> object;
  for (const auto& p : points) object.emplace_back(p.x(), p.y(), p.z());
  const cv::Matx33d K(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const cv::Vec4d D(camera.distortion[0], camera.distortion[1], camera.distortion[2], camera.distortion[3]);
  std::vector<cv::Point2d> expected;
  cv::fisheye::projectPoints(object, expected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  double max_theta = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(ProjectPoint(camera, points[i], &uv));
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-9) << i;
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-9) << i;
    max_theta = std::max(max_theta, AngleBetween(points[i], Eigen::Vector3d::UnitZ()));
  }
  EXPECT_GT(max_theta, 1.3);  // the comparison reached far into the fisheye's field of view
}

TEST(Camera, PointsOnOrBehindTheCameraDoNotProject) {
  for (const Camera& camera : TestCameras()) {
    Eigen::Vector2d uv(-7, -7);
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(0.1, 0.2, 0), &uv));
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(0.1, 0.2, -1), &uv));
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(0, 0, -1e-300), &uv));
    EXPECT_EQ(uv, Eigen::Vector2d(-7, -7));  // left alone
  }
}

TEST(Camera, ImageArea) {
  const Camera camera = StrongRadtan();
  EXPECT_TRUE(IsInImage(camera, {-0.5, -0.5}));
  EXPECT_TRUE(IsInImage(camera, {1279.5, 719.5}));
  EXPECT_FALSE(IsInImage(camera, {-0.51, 10}));
  EXPECT_FALSE(IsInImage(camera, {10, 719.51}));
}

// Every pixel centre on a grid over the image, its edges and its four outer corners.
std::vector<Eigen::Vector2d> PixelsOverImage(const Camera& camera) {
  std::vector<Eigen::Vector2d> pixels;
  for (double v = -0.5; v <= camera.height - 0.5; v += (camera.height - 1) / 36.0) {
    for (double u = -0.5; u <= camera.width - 0.5; u += (camera.width - 1) / 64.0) pixels.emplace_back(u, v);
  }
  for (double u : {-0.5, camera.width - 0.5}) {
    for (double v : {-0.5, camera.height - 0.5}) pixels.emplace_back(u, v);
  }
  pixels.emplace_back(camera.cx(), camera.cy());  // exactly on the axis
  return pixels;
}

TEST(Camera, UnprojectThenProjectReturnsThePixelEverywhere) {
  for (const Camera& camera : TestCameras()) {
    for (const Eigen::Vector2d& pixel : PixelsOverImage(camera)) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(UnprojectPixel(camera, pixel, &ray)) << CameraModelName(camera.model) << " " << pixel.transpose();
      EXPECT_NEAR(ray.norm(), 1, 1e-15);
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectPoint(camera, ray, &uv));
      EXPECT_NEAR((uv - pixel).norm(), 0, 1e-9) << CameraModelName(camera.model) << " " << pixel.transpose();
      Eigen::Vector2d xy;
      ASSERT_TRUE(PixelToNormalized(camera, pixel, &xy));
      EXPECT_NEAR((xy - ray.head<2>() / ray.z()).norm(), 0, 1e-12 * (1 + xy.norm()));
    }
  }
}

TEST(Camera, ProjectThenUnprojectReturnsTheDirection) {
  unsigned seed = 10;
  for (const Camera& camera : TestCameras()) {
    std::vector<Eigen::Vector3d> points = PointsInView(camera, 3000, ++seed);
    // And points that land exactly on the image corners, where the distortion is strongest.
    for (const Eigen::Vector2d& pixel : PixelsOverImage(camera)) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(UnprojectPixel(camera, pixel, &ray));
      points.push_back(2.5 * ray);
    }
    double worst = 0;
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectPoint(camera, p, &uv));
      Eigen::Vector3d ray;
      ASSERT_TRUE(UnprojectPixel(camera, uv, &ray)) << p.transpose();
      worst = std::max(worst, AngleBetween(ray, p));
    }
    EXPECT_LT(worst, 1e-9) << CameraModelName(camera.model);
  }
}

TEST(Camera, RefusesPixelsBeyondAFoldOfTheDistortion) {
  // r (1 - 0.5 r^2) peaks at r = 0.816 with radius 0.544: no ray reaches distorted radius 0.7,
  // and radius 0.5 has two preimages, of which only the inner one (r = 0.5917) is the lens.
  const Camera camera = MakeCamera(CameraModel::kPinholeRadtan, 900, 900, 640, 360, {-0.5, 0, 0, 0, 0});
  Eigen::Vector3d ray;
  EXPECT_FALSE(UnprojectPixel(camera, {640 + 0.7 * 900, 360}, &ray));
  EXPECT_FALSE(UnprojectPixel(camera, {640 + 0.5 * 900, 360 + 0.5 * 900}, &ray));
  Eigen::Vector2d xy;
  EXPECT_FALSE(PixelToNormalized(camera, {640 - 0.6 * 900, 360}, &xy));
  ASSERT_TRUE(PixelToNormalized(camera, {640 + 0.5 * 900, 360}, &xy));
  EXPECT_NEAR(xy.x() * (1 - 0.5 * xy.x() * xy.x()), 0.5, 1e-14);
  EXPECT_LT(xy.x(), 0.8165);
  EXPECT_NEAR(xy.y(), 0, 1e-15);
}

TEST(Camera, RefusesFisheyePixelsBeyondNinetyDegrees) {
  // f = 380 px puts the image corners about 110 degrees off the axis: behind the camera's plane.
  Camera camera = Fisheye();
  camera.intrinsics = {380, 380, 639.5, 359.5};
  Eigen::Vector3d ray;
  EXPECT_FALSE(UnprojectPixel(camera, {-0.5, -0.5}, &ray));
  EXPECT_FALSE(UnprojectPixel(camera, {1279.5, 719.5}, &ray));
  ASSERT_TRUE(UnprojectPixel(camera, {639.5 + 1.5 * 380, 359.5}, &ray));  // about 86 degrees: still in front
  EXPECT_GT(ray.z(), 0);
  EXPECT_LT(ray.z(), 0.1);
}

TEST(Camera, RefusesNonsenseInput) {
  Camera camera = StrongRadtan();
  Eigen::Vector3d ray;
  EXPECT_FALSE(UnprojectPixel(camera, {NAN, 3}, &ray));
  camera.intrinsics[0] = 0;
  EXPECT_FALSE(UnprojectPixel(camera, {3, 3}, &ray));
}

// d(uv)/d(intrinsics, distortion, point) by ceres::Jet against central finite differences.
void ExpectJetDerivativesMatchFiniteDifferences(const Camera& camera, const Eigen::Vector3d& point) {
  constexpr int kN = 12;  // 4 intrinsics, 5 distortion, 3 point coordinates
  using Jet = ceres::Jet<double, kN>;
  std::array<double, kN> params;
  std::copy(camera.intrinsics.begin(), camera.intrinsics.end(), params.begin());
  std::copy(camera.distortion.begin(), camera.distortion.end(), params.begin() + 4);
  for (int i = 0; i < 3; ++i) params[9 + i] = point[i];

  std::array<Jet, kN> jets;
  for (int i = 0; i < kN; ++i) jets[i] = Jet(params[i], i);
  Jet uv_jet[2];
  ASSERT_TRUE(ProjectPoint(camera.model, jets.data(), jets.data() + 4, jets.data() + 9, uv_jet));

  const auto project = [&](const std::array<double, kN>& p) {
    Eigen::Vector2d uv;
    EXPECT_TRUE(ProjectPoint(camera.model, p.data(), p.data() + 4, p.data() + 9, uv.data()));
    return uv;
  };
  const Eigen::Vector2d uv = project(params);
  EXPECT_NEAR(uv_jet[0].a, uv.x(), 1e-9);  // Jet division multiplies by the inverse: an ulp apart
  EXPECT_NEAR(uv_jet[1].a, uv.y(), 1e-9);
  for (int i = 0; i < kN; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(params[i]));
    std::array<double, kN> plus = params, minus = params;
    plus[i] += h;
    minus[i] -= h;
    const Eigen::Vector2d numeric = (project(plus) - project(minus)) / (2 * h);
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(std::isfinite(uv_jet[k].v[i]));
      EXPECT_NEAR(uv_jet[k].v[i], numeric[k], 1e-6 * std::max(1.0, std::abs(numeric[k])))
          << CameraModelName(camera.model) << " parameter " << i << " output " << k << " at " << point.transpose();
    }
  }
}

TEST(Camera, JetDerivativesMatchFiniteDifferences) {
  for (const Camera& camera : TestCameras()) {
    for (const Eigen::Vector3d& p : PointsInView(camera, 40, 99)) ExpectJetDerivativesMatchFiniteDifferences(camera, p);
  }
}

TEST(Camera, FisheyeJetIsFiniteOnTheAxis) {
  // sqrt(x^2 + y^2) has no derivative at 0; the series form near the axis must keep Jets finite.
  const Camera camera = Fisheye();
  ExpectJetDerivativesMatchFiniteDifferences(camera, {0, 0, 2});
  ExpectJetDerivativesMatchFiniteDifferences(camera, {1e-5, -2e-5, 1});
}

}  // namespace
}  // namespace hanimcap::calib
