// Intrinsic calibration on synthetic observations: the A3 board's corners projected through a
// known camera for board poses a person would hold (0.5-2.5 m, tilted up to 60 degrees, anywhere
// in the image), with Gaussian pixel noise of sigma 0.1 px (the upper end of what the sub-pixel
// detector achieves on sharp tags).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/board.h"
#include "calib/intrinsics.h"
#include "calib/rig_eval.h"
#include "tests/option_check_util.h"
#include "tests/test_util.h"

namespace hanimcap::calib {
namespace {

constexpr double kSigmaPx = 0.1;
constexpr double kDeg = std::numbers::pi / 180;

Board A3() { return ReadBoard(std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/a3.yaml"); }

// calib/rigs/studio4.yaml's cam0.
Camera Webcam() {
  Camera c;
  c.model = CameraModel::kPinholeRadtan;
  c.width = 1280;
  c.height = 720;
  c.intrinsics = {801.2, 800.6, 642.3, 358.1};
  c.distortion = {-0.05, 0.01, 0.0004, -0.0003, 0};
  return c;
}

// A wide-angle lens: 146 degrees across the image's width.
Camera Fisheye() {
  Camera c;
  c.model = CameraModel::kFisheyeEquidistant;
  c.width = 1280;
  c.height = 720;
  c.intrinsics = {500.3, 499.8, 641.2, 359.4};
  c.distortion = {0.02, -0.01, 0.004, -0.001, 0};
  return c;
}

// How the board is held: where its centre appears (a pixel box), how far, how tilted.
struct Holding {
  Eigen::AlignedBox2d place;  // pixels of the board centre
  double min_distance = 0.5, max_distance = 2.5;
  double max_tilt_deg = 60;
};

Holding Anywhere(const Camera& c) {
  return {Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(c.width, c.height))};
}

// T_cam_board with the board facing the camera (its printed face towards it, upright), tilted by
// up to max_tilt about a random axis in the image plane and rolled by up to 30 degrees.
Eigen::Isometry3d RandomPose(const Camera& camera, const Board& board, const Holding& h, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Vector2d pixel =
      h.place.min() + (h.place.max() - h.place.min()).cwiseProduct(Eigen::Vector2d(u(rng), u(rng)));
  Eigen::Vector3d ray;
  if (!UnprojectPixel(camera, pixel, &ray)) ray = Eigen::Vector3d::UnitZ();
  const double distance = h.min_distance + (h.max_distance - h.min_distance) * u(rng);
  const double axis_angle = 2 * std::numbers::pi * u(rng);
  const double tilt = h.max_tilt_deg * kDeg * std::sqrt(u(rng));
  const double roll = (u(rng) - 0.5) * 60 * kDeg;
  const Eigen::Matrix3d facing = Eigen::Vector3d(1, -1, -1).asDiagonal();  // board x right, y up, z to the camera
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(axis_angle), std::sin(axis_angle), 0)).toRotationMatrix() *
      Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() * facing;
  const Eigen::Vector2d extent = BoardExtent(board);
  const Eigen::Vector3d centre(extent.x() / 2, extent.y() / 2, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = distance * ray.normalized() - R * centre;
  return T;
}

// The tags whose four corners all project into the image (2 px from its border), with noise.
BoardView Observe(const Camera& camera, const Board& board, const Eigen::Isometry3d& T_cam_board, uint64_t seq,
                  double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, sigma);
  BoardView view;
  view.seq = seq;
  for (int id = board.first_id; id < board.first_id + NumTags(board); ++id) {
    const auto points = TagCorners(board, id);
    std::array<Eigen::Vector2d, 4> uv;
    bool inside = true;
    for (int k = 0; k < 4 && inside; ++k) {
      const Eigen::Vector3d p = T_cam_board * points[k];
      inside = ProjectPoint(camera, p, &uv[k]) && uv[k].x() > 2 && uv[k].y() > 2 && uv[k].x() < camera.width - 3 &&
               uv[k].y() < camera.height - 3 && p.normalized().z() > std::cos(85 * kDeg);
    }
    if (!inside) continue;
    for (int k = 0; k < 4; ++k) {
      BoardCorner c;
      c.tag_id = id;
      c.corner = k;
      c.pixel = uv[k] + Eigen::Vector2d(noise(rng), noise(rng));
      c.board_point = points[k];
      c.cov = sigma * sigma * Eigen::Matrix2d::Identity();
      view.corners.push_back(c);
    }
  }
  return view;
}

// Views with at least 8 tags (a board that is mostly in the image), as a person would keep.
std::vector<BoardView> Views(const Camera& camera, const Board& board, int n, const Holding& holding, uint32_t seed,
                             double sigma = kSigmaPx) {
  std::mt19937 rng(seed);
  std::vector<BoardView> views;
  for (uint64_t seq = 0; static_cast<int>(views.size()) < n; ++seq) {
    BoardView v = Observe(camera, board, RandomPose(camera, board, holding, rng), seq, sigma, rng);
    if (v.num_tags() >= 8) views.push_back(std::move(v));
  }
  return views;
}

// The distortion is judged by calib::ProjectionDifference (calib/rig_eval.h): the largest
// difference of the projection over the whole image, after the rotation between the two camera
// frames that fits best: a calibration only knows its camera frame through the board poses, and a
// small rotation of it trades against the principal point; the rig calibration carries that
// rotation in the camera's pose, so it does not reach the user.
double ProjectionError(const Camera& truth, const Camera& estimate) {
  return ProjectionDifference(truth, estimate).max_px;
}

bool HasAdvice(const IntrinsicsResult& r, const std::string& text) {
  return std::any_of(r.advice.begin(), r.advice.end(),
                     [&](const std::string& a) { return a.find(text) != std::string::npos; });
}

void Print(const std::string& what, const Camera& truth, const Camera& c) {
  std::cout << what << ": fx rel err " << (c.fx() - truth.fx()) / truth.fx() << ", fy rel err "
            << (c.fy() - truth.fy()) / truth.fy() << ", pp err " << std::hypot(c.cx() - truth.cx(), c.cy() - truth.cy())
            << " px, projection error " << ProjectionError(truth, c) << " px\n";
}

std::vector<std::vector<cv::Point3f>> ObjectPoints(const std::vector<BoardView>& views) {
  std::vector<std::vector<cv::Point3f>> object;
  for (const BoardView& v : views) {
    object.emplace_back();
    for (const BoardCorner& c : v.corners) object.back().emplace_back(c.board_point.x(), c.board_point.y(), 0);
  }
  return object;
}

std::vector<std::vector<cv::Point2f>> ImagePoints(const std::vector<BoardView>& views) {
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardView& v : views) {
    image.emplace_back();
    for (const BoardCorner& c : v.corners) image.back().emplace_back(c.pixel.x(), c.pixel.y());
  }
  return image;
}

void ExpectWithinFourSigma(const IntrinsicsResult& r, const Camera& truth) {
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(r.camera.intrinsics[i] - truth.intrinsics[i]), 4 * r.intrinsics_std[i])
        << "parameter " << i << ": " << r.camera.intrinsics[i] << " vs " << truth.intrinsics[i];
  }
}

// The accuracy a calibration must reach: fx, fy within 0.05 %, principal point within 0.3 px,
// projection within 0.1 px over the whole image (after the best rotation, see ProjectionError).
void ExpectFocalCentreAndProjectionBounds(const IntrinsicsResult& r, const Camera& truth) {
  EXPECT_LE(std::abs(r.camera.fx() - truth.fx()) / truth.fx(), 5e-4);
  EXPECT_LE(std::abs(r.camera.fy() - truth.fy()) / truth.fy(), 5e-4);
  EXPECT_LE(std::hypot(r.camera.cx() - truth.cx(), r.camera.cy() - truth.cy()), 0.3);
  EXPECT_LE(ProjectionError(truth, r.camera), 0.1);
}

// A person waving the board for 10 s at 30 fps gives a few hundred frames; 60 are chosen. Detector
// noise 0.05 px.
TEST(Intrinsics, PinholeRecoversFocalWithin005PercentFromManyHandHeldFrames) {
  const Board board = A3();
  const Camera truth = Webcam();
  const std::vector<BoardView> views = Views(truth, board, 300, Anywhere(truth), 1, 0.05);
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height);
  Print("hanimcap", truth, r.camera);
  std::cout << "std fx fy cx cy: " << r.intrinsics_std[0] << " " << r.intrinsics_std[1] << " " << r.intrinsics_std[2]
            << " " << r.intrinsics_std[3] << ", rms " << r.rms_px << ", residual sigma " << r.residual_sigma
            << ", max projection std " << r.max_projection_std_px << "\n";
  for (const std::string& a : r.advice) std::cout << "advice: " << a << "\n";
  ASSERT_EQ(r.views.size(), 60u);
  EXPECT_EQ(r.num_usable_views, 300);
  EXPECT_EQ(r.num_outliers, 0);
  ExpectWithinFourSigma(r, truth);
  ExpectFocalCentreAndProjectionBounds(r, truth);
  // 2-D RMS of Gaussian noise is sigma sqrt(2) (less the fitted parameters' share, 0.4 % here);
  // the whitened sigma is 1 when the detector's covariances are right.
  EXPECT_NEAR(r.rms_px, 0.05 * std::sqrt(2.0), 0.003);
  EXPECT_NEAR(r.residual_sigma, 1.0, 0.03);
  EXPECT_TRUE(r.advice.empty());
  // The reported projection uncertainty is the size of the actual projection error.
  ASSERT_EQ(r.projection_uncertainty.size(), 9u);
  EXPECT_GT(r.max_projection_std_px, 0.3 * ProjectionError(truth, r.camera));
  EXPECT_LT(r.max_projection_std_px, 3 * ProjectionError(truth, r.camera));

  // Chosen views are more informative than the first 60 frames.
  const std::vector<BoardView> first(views.begin(), views.begin() + 60);
  const IntrinsicsResult r_first = CalibrateIntrinsics(board, first, truth.width, truth.height);
  std::cout << "first 60 frames: max projection std " << r_first.max_projection_std_px << ", std fx "
            << r_first.intrinsics_std[0] << " vs chosen " << r.intrinsics_std[0] << "\n";
  EXPECT_LT(r.max_projection_std_px, r_first.max_projection_std_px);
  EXPECT_LT(r.intrinsics_std[0], r_first.intrinsics_std[0]);
}

// The same 30 views, sigma 0.1 px, calibrated by cv::calibrateCamera (k3 fixed, as ours): both are
// least-squares estimates of the same model, so they should agree far within their uncertainty.
TEST(Intrinsics, AgreesWithOpenCVOnTheSameObservations) {
  const Board board = A3();
  const Camera truth = Webcam();
  const std::vector<BoardView> views = Views(truth, board, 30, Anywhere(truth), 2);
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height);
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<double> std_intrinsics, std_extrinsics, per_view;
  const double cv_rms =
      cv::calibrateCamera(ObjectPoints(views), ImagePoints(views), cv::Size(truth.width, truth.height), K, dist, rvecs,
                          tvecs, std_intrinsics, std_extrinsics, per_view, cv::CALIB_FIX_K3);
  Camera opencv = truth;
  opencv.intrinsics = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
  for (int i = 0; i < 5; ++i) opencv.distortion[i] = dist.at<double>(i);
  Print("hanimcap", truth, r.camera);
  Print("opencv  ", truth, opencv);
  std::cout << "rms " << r.rms_px << " vs opencv " << cv_rms << "; std fx " << r.intrinsics_std[0] << " vs opencv "
            << std_intrinsics[0] << ", cx " << r.intrinsics_std[2] << " vs " << std_intrinsics[2] << "\n";
  // OpenCV scales its standard deviations by the residual variance too, but divides the sum of
  // squared errors by (points - parameters) where there are two residuals per point; so its
  // figures are sqrt((2N - P) / (N - P)), about sqrt(2), too large. Ours are calibrated (see
  // StandardDeviationsAreCalibrated).
  const int points = r.num_corners, params = 8 + 6 * static_cast<int>(views.size());
  const double opencv_factor = std::sqrt(double(2 * points - params) / (points - params));
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(r.camera.intrinsics[i] - opencv.intrinsics[i]), 0.05 * r.intrinsics_std[i]) << i;
    EXPECT_NEAR(r.intrinsics_std[i] * opencv_factor, std_intrinsics[i], 0.01 * std_intrinsics[i]) << i;
  }
  EXPECT_NEAR(r.rms_px, cv_rms, 1e-4);
  ExpectWithinFourSigma(r, truth);
}

// Over seeds, error / reported sigma should have unit spread. 6 seeds x 4 parameters; the RMS of
// 24 unit normals is within [0.72, 1.28] with 99 % probability (fx, fy are correlated, so a little
// wider is allowed).
TEST(Intrinsics, StandardDeviationsAreCalibrated) {
  const Board board = A3();
  const Camera truth = Webcam();
  Holding h = Anywhere(truth);
  h.max_distance = 1.5;
  double sum_z2 = 0;
  int n = 0;
  for (uint32_t seed = 10; seed < 16; ++seed) {
    const IntrinsicsResult r = CalibrateIntrinsics(board, Views(truth, board, 25, h, seed), truth.width, truth.height);
    for (int i = 0; i < 4; ++i) {
      const double z = (r.camera.intrinsics[i] - truth.intrinsics[i]) / r.intrinsics_std[i];
      sum_z2 += z * z;
      ++n;
    }
  }
  const double rms_z = std::sqrt(sum_z2 / n);
  std::cout << "RMS of error / sigma over " << n << ": " << rms_z << "\n";
  EXPECT_GT(rms_z, 0.65);
  EXPECT_LT(rms_z, 1.35);
}

TEST(Intrinsics, RejectsMovedCorners) {
  const Board board = A3();
  const Camera truth = Webcam();
  std::vector<BoardView> views = Views(truth, board, 40, Anywhere(truth), 3);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::pair<int, int>> moved;
  for (int i = 0; i < 30; ++i) {
    const int v = static_cast<int>(u(rng) * views.size());
    const int k = static_cast<int>(u(rng) * views[v].corners.size());
    if (std::find(moved.begin(), moved.end(), std::make_pair(v, k)) != moved.end()) continue;
    const double angle = 2 * std::numbers::pi * u(rng), length = 5 + 15 * u(rng);
    views[v].corners[k].pixel += length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    moved.emplace_back(v, k);
  }
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height);
  int caught = 0;
  for (const IntrinsicsViewStats& s : r.views) {
    for (size_t k = 0; k < s.outlier.size(); ++k) {
      if (s.outlier[k]) caught += std::count(moved.begin(), moved.end(), std::make_pair(s.input_index, int(k)));
    }
  }
  std::cout << "moved " << moved.size() << ", rejected " << r.num_outliers << ", of them moved " << caught << "\n";
  EXPECT_EQ(caught, static_cast<int>(moved.size()));
  EXPECT_LE(r.num_outliers, caught + 2);  // 5 sigma: about 4e-6 of 4000 good corners
  EXPECT_NEAR(r.rms_px, kSigmaPx * std::sqrt(2.0), 0.01);
  ExpectWithinFourSigma(r, truth);
}

// 150 frames of the board held still in front of the camera, then 60 varied ones: the selection
// must not fill its 30 views with the still ones.
TEST(Intrinsics, ViewSelectionPicksDiverseViews) {
  const Board board = A3();
  const Camera truth = Webcam();
  Holding still{Eigen::AlignedBox2d(Eigen::Vector2d(630, 350), Eigen::Vector2d(650, 370)), 1.0, 1.05, 3};
  std::vector<BoardView> views = Views(truth, board, 150, still, 5);
  const std::vector<BoardView> varied = Views(truth, board, 60, Anywhere(truth), 6);
  views.insert(views.end(), varied.begin(), varied.end());
  IntrinsicsOptions options;
  options.max_views = 30;
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height, options);
  const int still_chosen =
      static_cast<int>(std::count_if(r.used_views.begin(), r.used_views.end(), [](int i) { return i < 150; }));
  double largest_tilt = 0;
  for (const IntrinsicsViewStats& s : r.views) largest_tilt = std::max(largest_tilt, s.tilt_deg);
  std::cout << "still views chosen: " << still_chosen << " of 30; largest tilt " << largest_tilt << " deg\n";
  EXPECT_EQ(r.views.size(), 30u);
  EXPECT_LE(still_chosen, 1);
  EXPECT_GT(largest_tilt, 45);
  EXPECT_TRUE(std::none_of(r.coverage.begin(), r.coverage.end(), [](int n) { return n == 0; }));
}

class IntrinsicsAdvice : public test_util::TempDirTest {};

// The board only ever in the top-left quarter of the image.
TEST_F(IntrinsicsAdvice, NamesTheQuartersNeverCoveredAndTheMapShadesThem) {
  const Board board = A3();
  const Camera truth = Webcam();
  Holding h{Eigen::AlignedBox2d(Eigen::Vector2d(100, 100), Eigen::Vector2d(540, 260)), 1.5, 2.5, 60};
  std::vector<BoardView> views;
  for (const BoardView& v : Views(truth, board, 120, h, 7)) {
    if (std::all_of(v.corners.begin(), v.corners.end(),
                    [](const BoardCorner& c) { return c.pixel.x() < 640 && c.pixel.y() < 360; }))
      views.push_back(v);
  }
  ASSERT_GE(views.size(), 30u);
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height);
  for (const std::string& a : r.advice) std::cout << "advice: " << a << "\n";
  EXPECT_TRUE(HasAdvice(r, "no corners seen in the top-right quarter of the image"));
  EXPECT_TRUE(HasAdvice(r, "no corners seen in the bottom-left quarter of the image"));
  EXPECT_TRUE(HasAdvice(r, "no corners seen in the bottom-right quarter of the image"));
  EXPECT_FALSE(HasAdvice(r, "top-left quarter"));
  EXPECT_FALSE(HasAdvice(r, "tilt the board more"));

  const std::string png = (dir_ / "coverage.png").string();
  WriteCoverageMap(r, truth.width, truth.height, png);
  const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 1280);
  EXPECT_GT(image.rows, 720);                                         // the caption below the image area
  EXPECT_EQ(image.at<cv::Vec3b>(650, 1200), cv::Vec3b(40, 40, 140));  // a shaded cell (bottom-right)
  EXPECT_NE(image.at<cv::Vec3b>(100, 100), cv::Vec3b(40, 40, 140));
}

TEST(IntrinsicsAdviceTilt, AsksForTiltWhenTheBoardIsAlwaysFacingTheCamera) {
  const Board board = A3();
  const Camera truth = Webcam();
  Holding h = Anywhere(truth);
  h.max_tilt_deg = 8;
  const IntrinsicsResult r = CalibrateIntrinsics(board, Views(truth, board, 30, h, 8), truth.width, truth.height);
  for (const std::string& a : r.advice) std::cout << "advice: " << a << "\n";
  EXPECT_TRUE(HasAdvice(r, "tilt the board more: the largest tilt seen is"));
  EXPECT_FALSE(HasAdvice(r, "quarter"));
}

TEST(Intrinsics, TooFewViewsFailWithAClearMessage) {
  const Board board = A3();
  const Camera truth = Webcam();
  const std::vector<BoardView> views = Views(truth, board, 5, Anywhere(truth), 9);
  try {
    CalibrateIntrinsics(board, views, truth.width, truth.height);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("only 5 of 5 views have at least 16 board corners"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("at least 8 are needed: record more views"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CalibrateIntrinsics(board, {}, truth.width, truth.height), std::invalid_argument);
  EXPECT_THROW(CalibrateIntrinsics(board, views, 0, truth.height), std::invalid_argument);
}

// 146 degrees across; the board at 0.3-1.0 m (it is small in a wide lens's image), 0.05 px noise.
TEST(Intrinsics, FisheyeRecoversFocalWithin005PercentAndPrincipalPointWithin03Px) {
  const Board board = A3();
  const Camera truth = Fisheye();
  Holding h = Anywhere(truth);
  h.min_distance = 0.3;
  h.max_distance = 1.0;
  const std::vector<BoardView> views = Views(truth, board, 300, h, 11, 0.05);
  IntrinsicsOptions options;
  options.model = CameraModel::kFisheyeEquidistant;
  const IntrinsicsResult r = CalibrateIntrinsics(board, views, truth.width, truth.height, options);
  Print("fisheye", truth, r.camera);
  std::cout << "std fx fy cx cy: " << r.intrinsics_std[0] << " " << r.intrinsics_std[1] << " " << r.intrinsics_std[2]
            << " " << r.intrinsics_std[3] << ", rms " << r.rms_px << ", max projection std " << r.max_projection_std_px
            << "\n";
  for (const std::string& a : r.advice) std::cout << "advice: " << a << "\n";
  EXPECT_EQ(r.camera.model, CameraModel::kFisheyeEquidistant);
  EXPECT_EQ(r.camera.distortion[4], 0);
  EXPECT_EQ(r.distortion_std[4], 0);
  ExpectWithinFourSigma(r, truth);
  // The pinhole bounds on the focal length and the principal point hold. The projection is bounded
  // by 3 x the reported projection std instead of 0.1 px: at the image's far corners, 83 degrees
  // off the axis, no corner is ever seen, and the error there is what the data leave (the noise's).
  EXPECT_LE(std::abs(r.camera.fx() - truth.fx()) / truth.fx(), 5e-4);
  EXPECT_LE(std::abs(r.camera.fy() - truth.fy()) / truth.fy(), 5e-4);
  EXPECT_LE(std::hypot(r.camera.cx() - truth.cx(), r.camera.cy() - truth.cy()), 0.3);
  EXPECT_LE(ProjectionError(truth, r.camera), 3 * r.max_projection_std_px);
  EXPECT_NEAR(r.rms_px, 0.05 * std::sqrt(2.0), 0.003);
}

TEST(IntrinsicsOptions, CheckNamesTheFieldTheValueAndTheRule) {
  using Options = IntrinsicsOptions;
  using test_util::CheckMessageWith;
  EXPECT_NO_THROW(Options{}.Check());
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.max_views = 0; }), "");  // every view
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.max_iterations = 0; }), "");
  for (const int bad : {-1, -3}) {
    const std::string value = " = " + std::to_string(bad) + ": ";
    EXPECT_EQ(CheckMessageWith<Options>([&](Options& o) { o.max_views = bad; }),
              "IntrinsicsOptions::max_views" + value + "must be at least 0 (0: every view)");
    // Ceres refuses a negative iteration count.
    EXPECT_EQ(CheckMessageWith<Options>([&](Options& o) { o.max_iterations = bad; }),
              "IntrinsicsOptions::max_iterations" + value + "must be at least 0");
    EXPECT_EQ(CheckMessageWith<Options>([&](Options& o) { o.coverage_cols = bad; }),
              "IntrinsicsOptions::coverage_cols" + value + "must be at least 1");
  }
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.coverage_rows = 0; }),
            "IntrinsicsOptions::coverage_rows = 0: must be at least 1");
  // A limit of 0 sigmas would reject every corner.
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.outlier_sigma = 0; }),
            "IntrinsicsOptions::outlier_sigma = 0: must be positive");
  // The uncertainty is reported for points in front of the camera.
  EXPECT_EQ(CheckMessageWith<Options>([](Options& o) { o.uncertainty_distance_m = std::nan(""); }),
            "IntrinsicsOptions::uncertainty_distance_m = nan: must be positive");
}

TEST(IntrinsicsOptions, CalibrateIntrinsicsChecksThemBeforeTheViews) {
  IntrinsicsOptions options;
  options.coverage_rows = 0;
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { CalibrateIntrinsics(A3(), {}, 1280, 720, options); }),
            "IntrinsicsOptions::coverage_rows = 0: must be at least 1");
}

}  // namespace
}  // namespace hanimcap::calib
