#include "calib/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "calib/intrinsics_advice.h"
#include "util/option_check.h"

namespace hanimcap::calib {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Median of the norm of a 2-D isotropic Gaussian of unit sigma (Rayleigh): sqrt(2 ln 2).
constexpr double kRayleighMedian = 1.1774100225154747;

// A view's board pose as Ceres parameters: angle-axis rotation, then translation (board -> camera).
using Pose = std::array<double, 6>;

Eigen::Isometry3d PoseToIsometry(const Pose& pose) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(pose.data(), ceres::ColumnMajorAdapter3x3(R.data()));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() << pose[3], pose[4], pose[5];
  return T;
}

Pose PoseFromCv(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  return {rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]};
}

// One corner's reprojection error, whitened by the inverse Cholesky factor of its covariance so
// that its squared norm is the Mahalanobis distance (units of the detector's sigma).
struct CornerCost {
  CameraModel model;
  Eigen::Vector3d board_point;
  Eigen::Vector2d pixel;
  Eigen::Matrix2d sqrt_information;

  template <typename T>
  bool operator()(const T* intrinsics, const T* distortion, const T* pose, T* residual) const {
    const T X[3] = {T(board_point.x()), T(board_point.y()), T(board_point.z())};
    T p[3];
    ceres::AngleAxisRotatePoint(pose, X, p);
    for (int i = 0; i < 3; ++i) p[i] += pose[3 + i];
    T uv[2];
    if (!ProjectPoint(model, intrinsics, distortion, p, uv)) return false;
    const T e[2] = {uv[0] - T(pixel.x()), uv[1] - T(pixel.y())};
    residual[0] = T(sqrt_information(0, 0)) * e[0] + T(sqrt_information(0, 1)) * e[1];
    residual[1] = T(sqrt_information(1, 0)) * e[0] + T(sqrt_information(1, 1)) * e[1];
    return true;
  }
};

Eigen::Matrix2d SqrtInformation(const BoardCorner& c, uint64_t seq) {
  Eigen::LLT<Eigen::Matrix2d> llt(c.cov);
  if (!c.cov.allFinite() || llt.info() != Eigen::Success || !(llt.matrixL()(1, 1) > 0)) {
    throw std::invalid_argument(fmt::format(
        "CalibrateIntrinsics: view seq {}, tag {} corner {}: the corner covariance is not positive definite; "
        "the detector must report a covariance (px^2) for every corner",
        seq, c.tag_id, c.corner));
  }
  return llt.matrixL().toDenseMatrix().inverse();
}

// A usable input view with a first pose, for selection and the initial estimate.
struct Candidate {
  int index = 0;
  Pose pose{};
  Eigen::Vector3d normal;    // board normal in the camera frame
  double distance = 0;       // board centre, metres
  Eigen::Vector2d centroid;  // of its corners, px
  double tilt_deg = 0;
  std::vector<int> cells;  // coverage cells its corners fall into, unique
};

int CellOf(const Eigen::Vector2d& uv, int width, int height, int cols, int rows) {
  const int c = std::clamp(static_cast<int>(std::floor((uv.x() + 0.5) / width * cols)), 0, cols - 1);
  const int r = std::clamp(static_cast<int>(std::floor((uv.y() + 0.5) / height * rows)), 0, rows - 1);
  return r * cols + c;
}

double TiltDeg(const Eigen::Vector3d& normal) { return std::acos(std::min(1.0, std::abs(normal.z()))) * kRadToDeg; }

// How different two views are, in units where 1 means "clearly another view": 20 degrees between
// the board normals, a factor 1.3 in distance, a quarter of the image diagonal between centroids.
double PoseDistance(const Candidate& a, const Candidate& b, double diagonal) {
  const double angle = std::acos(std::clamp(a.normal.dot(b.normal), -1.0, 1.0)) * kRadToDeg / 20.0;
  const double range = std::log(a.distance / b.distance) / std::log(1.3);
  const double place = (a.centroid - b.centroid).norm() / (0.25 * diagonal);
  return std::sqrt(angle * angle + range * range + place * place);
}

// Greedy: each step takes the view with the largest sum of (a) the image cells it adds, each cell
// weighted 1 / (1 + views already covering it), as a fraction of all cells; (b) its novelty, the
// pose distance to the nearest chosen view, saturated at 1 (beyond that a view is simply new);
// (c) a small bonus for tilt up to 45 degrees, since tilted views are what fix the focal length.
std::vector<int> SelectViews(const std::vector<Candidate>& candidates, int max_views, int num_cells, double diagonal) {
  const int n = static_cast<int>(candidates.size());
  std::vector<int> order;
  if (max_views <= 0 || n <= max_views) {
    for (int i = 0; i < n; ++i) order.push_back(i);
    return order;
  }
  std::vector<int> views_in_cell(num_cells, 0);
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  std::vector<bool> taken(n, false);
  while (static_cast<int>(order.size()) < max_views) {
    int best = -1;
    double best_score = -1;
    for (int i = 0; i < n; ++i) {
      if (taken[i]) continue;
      double gain = 0;
      for (int cell : candidates[i].cells) gain += 1.0 / (1 + views_in_cell[cell]);
      const double score =
          gain / num_cells + std::min(1.0, nearest[i]) + 0.25 * std::min(candidates[i].tilt_deg, 45.0) / 45.0;
      if (score > best_score) {
        best_score = score;
        best = i;
      }
    }
    taken[best] = true;
    order.push_back(best);
    for (int cell : candidates[best].cells) ++views_in_cell[cell];
    for (int i = 0; i < n; ++i)
      nearest[i] = std::min(nearest[i], PoseDistance(candidates[i], candidates[best], diagonal));
  }
  return order;
}

// OpenCV returns rotation and translation vectors as 3x1 or 1x1 3-channel matrices, by function.
Pose PoseFromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r, t;
  rvec.convertTo(r, CV_64F);
  tvec.convertTo(t, CV_64F);
  r = r.reshape(1, 3);
  t = t.reshape(1, 3);
  return PoseFromCv(cv::Vec3d(r.at<double>(0), r.at<double>(1), r.at<double>(2)),
                    cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
}

// A view's board pose for a given camera: its pixels undistorted to normalised coordinates, then
// OpenCV's planar PnP (IPPE) with an identity camera matrix. nullopt when too few corners undistort
// or the board is not in front of the camera.
std::optional<Pose> ViewPose(const Camera& camera, const BoardView& view) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> normalized;
  for (const BoardCorner& c : view.corners) {
    Eigen::Vector2d xy;
    if (!PixelToNormalized(camera, c.pixel, &xy)) continue;
    object.emplace_back(c.board_point.x(), c.board_point.y(), c.board_point.z());
    normalized.emplace_back(xy.x(), xy.y());
  }
  cv::Vec3d rvec, tvec;
  if (object.size() < 4 ||
      !cv::solvePnP(object, normalized, cv::Matx33d::eye(), cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return std::nullopt;
  }
  if (!(tvec[2] > 0)) return std::nullopt;
  return PoseFromCv(rvec, tvec);
}

double ViewRms(const Camera& camera, const BoardView& view, const Pose& pose) {
  const Eigen::Isometry3d T = PoseToIsometry(pose);
  double sum = 0;
  for (const BoardCorner& c : view.corners) {
    Eigen::Vector2d uv;
    if (!ProjectPoint(camera, T * c.board_point, &uv)) return std::numeric_limits<double>::infinity();
    sum += (uv - c.pixel).squaredNorm();
  }
  return std::sqrt(sum / view.corners.size());
}

// The views' board points and pixels as OpenCV's calibration functions take them, one list per view.
void CvPoints(const std::vector<const BoardView*>& views, std::vector<std::vector<cv::Point3f>>* object,
              std::vector<std::vector<cv::Point2f>>* image) {
  for (const BoardView* v : views) {
    object->emplace_back();
    image->emplace_back();
    for (const BoardCorner& c : v->corners) {
      object->back().emplace_back(c.board_point.x(), c.board_point.y(), c.board_point.z());
      image->back().emplace_back(c.pixel.x(), c.pixel.y());
    }
  }
}

// The first camera, only good enough for poses that selection can compare and for the initial
// estimate to start from. Pinhole: cv::initCameraMatrix2D (from the views' homographies), no
// distortion. Fisheye: the homographies do not hold, and cv::fisheye::calibrate, when tried, came
// back far off in f on a wide lens with a small board; instead the principal point is put at the
// image centre and f searched for that makes the views' poses reproject best with no distortion
// (equidistant, r = f theta, is close to every fisheye lens).
Camera FirstGuess(CameraModel model, const std::vector<const BoardView*>& views, int width, int height) {
  Camera camera;
  camera.model = model;
  camera.width = width;
  camera.height = height;
  if (model == CameraModel::kPinholeRadtan) {
    std::vector<std::vector<cv::Point3f>> object;
    std::vector<std::vector<cv::Point2f>> image;
    CvPoints(views, &object, &image);
    const cv::Mat K = cv::initCameraMatrix2D(object, image, cv::Size(width, height), 1.0);
    camera.intrinsics = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
    return camera;
  }
  // f from a quarter to twice the width: 180 to 15 degrees across.
  double best_error = std::numeric_limits<double>::infinity();
  Camera best = camera;
  for (int i = 0; i <= 60; ++i) {
    const double f = 0.25 * width * std::pow(8.0, i / 60.0);
    camera.intrinsics = {f, f, (width - 1) / 2.0, (height - 1) / 2.0};
    double error = 0;
    for (const BoardView* v : views) {
      const std::optional<Pose> pose = ViewPose(camera, *v);
      error += pose ? std::min(ViewRms(camera, *v, *pose), 1e3) : 1e3;
    }
    if (error < best_error) {
      best_error = error;
      best = camera;
    }
  }
  return best;
}

// The problem's state between fits.
struct Fit {
  CameraModel model;
  std::array<double, 4> intrinsics{};
  std::array<double, 5> distortion{};
  std::vector<Pose> poses;                 // per used view
  std::vector<std::vector<bool>> outlier;  // per used view, per corner
};

struct ResidualStats {
  double chi2 = 0;          // sum of squared whitened residuals over inliers
  double robust_sigma = 1;  // of the whitened residual norms, over inliers
  int num_inliers = 0;
};

class IntrinsicsProblem {
 public:
  IntrinsicsProblem(const std::vector<const BoardView*>& views, const IntrinsicsOptions& options)
      : views_(views), options_(options) {
    for (const BoardView* v : views_) {
      std::vector<Eigen::Matrix2d> s;
      for (const BoardCorner& c : v->corners) s.push_back(SqrtInformation(c, v->seq));
      sqrt_information_.push_back(std::move(s));
    }
  }

  // Whitened residual of one corner (and its pixel error when `pixel_error` is given).
  Eigen::Vector2d Whitened(const Fit& fit, int v, int k, Eigen::Vector2d* pixel_error = nullptr) const {
    const BoardCorner& c = views_[v]->corners[k];
    CornerCost cost{fit.model, c.board_point, c.pixel, sqrt_information_[v][k]};
    Eigen::Vector2d r;
    if (!cost(fit.intrinsics.data(), fit.distortion.data(), fit.poses[v].data(), r.data())) {
      r.setConstant(std::numeric_limits<double>::infinity());
    }
    if (pixel_error) *pixel_error = sqrt_information_[v][k].triangularView<Eigen::Lower>().solve(r);
    return r;
  }

  ResidualStats Stats(const Fit& fit) const {
    ResidualStats s;
    std::vector<double> norms;
    for (size_t v = 0; v < views_.size(); ++v) {
      for (size_t k = 0; k < views_[v]->corners.size(); ++k) {
        if (fit.outlier[v][k]) continue;
        const Eigen::Vector2d r = Whitened(fit, static_cast<int>(v), static_cast<int>(k));
        s.chi2 += r.squaredNorm();
        norms.push_back(r.norm());
      }
    }
    s.num_inliers = static_cast<int>(norms.size());
    if (!norms.empty()) {
      std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
      s.robust_sigma = std::max(norms[norms.size() / 2] / kRayleighMedian, 1e-12);
    }
    return s;
  }

  // Marks corners beyond `limit_sigma` robust sigmas (computed over all corners, so that a corner
  // wrongly rejected earlier can come back), and those that do not project. Returns whether the set
  // changed.
  bool UpdateOutliers(Fit* fit, double limit_sigma) const {
    std::vector<double> norms;
    std::vector<std::vector<double>> per_corner(views_.size());
    for (size_t v = 0; v < views_.size(); ++v) {
      for (size_t k = 0; k < views_[v]->corners.size(); ++k) {
        const double n = Whitened(*fit, static_cast<int>(v), static_cast<int>(k)).norm();
        per_corner[v].push_back(n);
        norms.push_back(n);
      }
    }
    std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
    const double limit = limit_sigma * norms[norms.size() / 2] / kRayleighMedian;
    bool changed = false;
    for (size_t v = 0; v < views_.size(); ++v) {
      for (size_t k = 0; k < per_corner[v].size(); ++k) {
        const bool out = !(per_corner[v][k] <= limit) || !std::isfinite(per_corner[v][k]);
        changed |= out != fit->outlier[v][k];
        fit->outlier[v][k] = out;
      }
    }
    return changed;
  }

  // One fit over the inliers; `loss_scale` <= 0 means plain least squares. With `covariance`
  // set, also returns the covariance of [intrinsics, distortion, poses...] (ambient coordinates,
  // unscaled), or false when it is rank deficient.
  bool Solve(Fit* fit, double loss_scale, Eigen::MatrixXd* covariance) const {
    ceres::Problem problem;
    for (size_t v = 0; v < views_.size(); ++v) {
      for (size_t k = 0; k < views_[v]->corners.size(); ++k) {
        if (fit->outlier[v][k]) continue;
        const BoardCorner& c = views_[v]->corners[k];
        auto* cost = new ceres::AutoDiffCostFunction<CornerCost, 2, 4, 5, 6>(
            new CornerCost{fit->model, c.board_point, c.pixel, sqrt_information_[v][k]});
        ceres::LossFunction* loss = loss_scale > 0 ? new ceres::HuberLoss(loss_scale) : nullptr;
        problem.AddResidualBlock(cost, loss, fit->intrinsics.data(), fit->distortion.data(), fit->poses[v].data());
      }
    }
    // k3 is the fifth distortion entry; the fisheye model has only four.
    if (fit->model == CameraModel::kFisheyeEquidistant || !options_.fit_k3) {
      problem.SetManifold(fit->distortion.data(), new ceres::SubsetManifold(5, {4}));
    }
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_SCHUR;
    solver_options.max_num_iterations = options_.max_iterations;
    solver_options.function_tolerance = 1e-10;
    solver_options.parameter_tolerance = 1e-10;
    solver_options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      throw std::runtime_error("CalibrateIntrinsics: the Ceres refinement failed: " + summary.message);
    }
    if (!covariance) return true;

    std::vector<const double*> blocks = {fit->intrinsics.data(), fit->distortion.data()};
    for (const Pose& p : fit->poses) blocks.push_back(p.data());
    ceres::Covariance::Options covariance_options;
    covariance_options.num_threads = 1;
    ceres::Covariance cov(covariance_options);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (size_t i = 0; i < blocks.size(); ++i)
      for (size_t j = i; j < blocks.size(); ++j) pairs.emplace_back(blocks[i], blocks[j]);
    if (!cov.Compute(pairs, &problem)) return false;
    const int n = 9 + 6 * static_cast<int>(fit->poses.size());
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(n, n);
    if (!cov.GetCovarianceMatrix(blocks, m.data())) return false;
    *covariance = m;
    return true;
  }

 private:
  std::vector<const BoardView*> views_;
  IntrinsicsOptions options_;
  std::vector<std::vector<Eigen::Matrix2d>> sqrt_information_;
};

// mrcal's projection uncertainty (see ProjectionUncertainty): the Jacobian of the projection of a
// point fixed in the board frames with respect to [intrinsics, distortion, poses...].
Eigen::Matrix<double, 2, Eigen::Dynamic> ProjectionJacobian(const Fit& fit, const Eigen::Vector3d& p_cam) {
  const int n = static_cast<int>(fit.poses.size());
  Eigen::Matrix<double, 2, Eigen::Dynamic> J = Eigen::Matrix<double, 2, Eigen::Dynamic>::Zero(2, 9 + 6 * n);
  // d q / d (intrinsics, distortion) and d q / d p_cam, at the nominal point (the average of the
  // nominal poses' images of the board-frame points is p_cam itself).
  using Jet12 = ceres::Jet<double, 12>;
  std::array<Jet12, 4> intrinsics;
  std::array<Jet12, 5> distortion;
  for (int i = 0; i < 4; ++i) intrinsics[i] = Jet12(fit.intrinsics[i], i);
  for (int i = 0; i < 5; ++i) distortion[i] = Jet12(fit.distortion[i], 4 + i);
  const Jet12 p[3] = {Jet12(p_cam.x(), 9), Jet12(p_cam.y(), 10), Jet12(p_cam.z(), 11)};
  Jet12 uv[2];
  ProjectPoint(fit.model, intrinsics.data(), distortion.data(), p, uv);
  Eigen::Matrix<double, 2, 3> dq_dp;
  for (int r = 0; r < 2; ++r) {
    J.block<1, 9>(r, 0) = uv[r].v.head<9>().transpose();
    dq_dp.row(r) = uv[r].v.tail<3>().transpose();
  }
  using Jet3 = ceres::Jet<double, 3>;
  for (int v = 0; v < n; ++v) {
    const Eigen::Isometry3d T = PoseToIsometry(fit.poses[v]);
    const Eigen::Vector3d x = T.inverse() * p_cam;
    const Jet3 aa[3] = {Jet3(fit.poses[v][0], 0), Jet3(fit.poses[v][1], 1), Jet3(fit.poses[v][2], 2)};
    const Jet3 xj[3] = {Jet3(x.x()), Jet3(x.y()), Jet3(x.z())};
    Jet3 rx[3];
    ceres::AngleAxisRotatePoint(aa, xj, rx);
    Eigen::Matrix3d drx;
    for (int r = 0; r < 3; ++r) drx.row(r) = rx[r].v.transpose();
    J.block<2, 3>(0, 9 + 6 * v) = dq_dp * drx / n;
    J.block<2, 3>(0, 12 + 6 * v) = dq_dp / n;
  }
  return J;
}

// The input checks that do not depend on the views.
void CheckInput(const Board& board, int width, int height) {
  CheckDecodable(board);
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument(
        fmt::format("CalibrateIntrinsics: image size {}x{}: width and height must be positive", width, height));
  }
}

// The error for too few usable views, `n` of them.
std::invalid_argument TooFewViews(int n, size_t num_views, const IntrinsicsOptions& options) {
  return std::invalid_argument(fmt::format(
      "CalibrateIntrinsics: only {} of {} views have at least {} board corners and a board pose; at least {} are "
      "needed: record more views of the board (hold it at different places in the image, distances and tilts, "
      "fully visible)",
      n, num_views, options.min_corners_per_view, options.min_views));
}

// The indices of the views with enough corners for a pose; throws when there are too few.
std::vector<int> UsableViews(const std::vector<BoardView>& views, const IntrinsicsOptions& options) {
  std::vector<int> usable;
  for (size_t i = 0; i < views.size(); ++i) {
    if (static_cast<int>(views[i].corners.size()) >= std::max(options.min_corners_per_view, 4)) {
      usable.push_back(static_cast<int>(i));
    }
  }
  if (static_cast<int>(usable.size()) < std::max(options.min_views, 1)) {
    throw TooFewViews(static_cast<int>(usable.size()), views.size(), options);
  }
  return usable;
}

// At most 50 of the usable views, spread over the recording, for the first guess.
std::vector<const BoardView*> SpreadSample(const std::vector<BoardView>& views, const std::vector<int>& usable) {
  std::vector<const BoardView*> sample;
  const size_t step = std::max<size_t>(1, usable.size() / 50);
  for (size_t i = 0; i < usable.size(); i += step) sample.push_back(&views[usable[i]]);
  return sample;
}

// The usable views that have a pose in front of the first guess, described for selection; throws
// when there are too few.
std::vector<Candidate> PosedCandidates(const Board& board, const std::vector<BoardView>& views,
                                       const std::vector<int>& usable, const Camera& first_guess,
                                       const IntrinsicsOptions& options) {
  std::vector<Candidate> candidates;
  const Eigen::Vector2d extent = BoardExtent(board);
  const Eigen::Vector3d board_centre(extent.x() / 2, extent.y() / 2, 0);
  for (int index : usable) {
    const BoardView& view = views[index];
    const std::optional<Pose> pose = ViewPose(first_guess, view);
    if (!pose) continue;
    Candidate c;
    c.index = index;
    c.pose = *pose;
    const Eigen::Isometry3d T = PoseToIsometry(c.pose);
    if (!((T * board_centre).z() > 0)) continue;
    c.normal = T.linear().col(2);
    c.distance = (T * board_centre).norm();
    c.tilt_deg = TiltDeg(c.normal);
    c.centroid.setZero();
    for (const BoardCorner& k : view.corners) {
      c.centroid += k.pixel;
      c.cells.push_back(
          CellOf(k.pixel, first_guess.width, first_guess.height, options.coverage_cols, options.coverage_rows));
    }
    c.centroid /= static_cast<double>(view.corners.size());
    std::sort(c.cells.begin(), c.cells.end());
    c.cells.erase(std::unique(c.cells.begin(), c.cells.end()), c.cells.end());
    candidates.push_back(std::move(c));
  }
  if (static_cast<int>(candidates.size()) < std::max(options.min_views, 1)) {
    throw TooFewViews(static_cast<int>(candidates.size()), views.size(), options);
  }
  return candidates;
}

// The views the fit uses, in the order chosen.
struct UsedViews {
  std::vector<const BoardView*> views;
  std::vector<int> input_index;  // into CalibrateIntrinsics' views
  std::vector<Pose> first_pose;  // for the first guess
};

// Up to options.max_views of the candidates, chosen for coverage and diversity (SelectViews).
UsedViews ChooseViews(const std::vector<BoardView>& views, const std::vector<Candidate>& candidates, int width,
                      int height, const IntrinsicsOptions& options) {
  const std::vector<int> chosen =
      SelectViews(candidates, options.max_views, options.coverage_cols * options.coverage_rows,
                  std::hypot(double(width), double(height)));
  UsedViews used;
  for (int c : chosen) {
    used.views.push_back(&views[candidates[c].index]);
    used.input_index.push_back(candidates[c].index);
    used.first_pose.push_back(candidates[c].pose);
  }
  return used;
}

// Pinhole: OpenCV's own calibration (k3 fixed as in the fit) of the first `num_init` views, which
// are the most diverse; it solves its normal equations by SVD over all the views' poses, so it is
// kept to a subset. Sets the camera's intrinsics and distortion and those views' poses.
void StartFromOpenCv(const UsedViews& used, size_t num_init, const IntrinsicsOptions& options, Camera* start,
                     std::vector<Pose>* poses) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  CvPoints(std::vector<const BoardView*>(used.views.begin(), used.views.begin() + num_init), &object, &image);
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, image, cv::Size(start->width, start->height), K, D, rvecs, tvecs,
                      options.fit_k3 ? 0 : cv::CALIB_FIX_K3);
  start->intrinsics = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
  for (int i = 0; i < 5; ++i) start->distortion[i] = D.at<double>(i);
  for (size_t v = 0; v < num_init; ++v) (*poses)[v] = PoseFromCv(rvecs[v], tvecs[v]);
}

// The initial estimate. Pinhole: OpenCV's calibration of the first chosen views (StartFromOpenCv),
// the other views' poses by PnP. Fisheye: the first guess with no distortion (see FirstGuess),
// which Ceres refines. No corner is an outlier yet.
Fit InitialFit(const UsedViews& used, const Camera& first_guess, const IntrinsicsOptions& options) {
  Camera start = first_guess;
  Fit fit;
  fit.model = options.model;
  fit.poses.resize(used.views.size());
  constexpr size_t kInitViews = 15;
  const size_t num_init = options.model == CameraModel::kPinholeRadtan ? std::min(used.views.size(), kInitViews) : 0;
  if (num_init > 0) StartFromOpenCv(used, num_init, options, &start, &fit.poses);
  fit.intrinsics = start.intrinsics;
  fit.distortion = start.distortion;
  for (size_t v = num_init; v < used.views.size(); ++v) {
    // A view whose corners the start camera cannot undistort keeps its first pose.
    fit.poses[v] = ViewPose(start, *used.views[v]).value_or(used.first_pose[v]);
  }
  for (const BoardView* v : used.views) fit.outlier.emplace_back(v->corners.size(), false);
  return fit;
}

// Robust fits, each followed by outlier rejection, until the outliers stop changing or after
// options.max_outlier_passes.
void RefineRejectingOutliers(const IntrinsicsProblem& problem, const IntrinsicsOptions& options, Fit* fit) {
  // Corners the start cannot project (behind a first pose) wait outside until a fit brings them in.
  problem.UpdateOutliers(fit, std::numeric_limits<double>::infinity());
  for (int pass = 0; pass < options.max_outlier_passes; ++pass) {
    problem.Solve(fit, options.loss_scale * problem.Stats(*fit).robust_sigma, nullptr);
    if (!problem.UpdateOutliers(fit, options.outlier_sigma)) break;
  }
}

// The calibrated camera, from the final fit.
Camera SolvedCamera(const Fit& fit, int width, int height) {
  Camera camera;
  camera.model = fit.model;
  camera.width = width;
  camera.height = height;
  camera.intrinsics = fit.intrinsics;
  camera.distortion = fit.distortion;
  return camera;
}

// The residual variance (chi^2 per degree of freedom), by which the covariance is scaled.
double ResidualVariance(const ResidualStats& stats, int num_used_views, const IntrinsicsOptions& options) {
  const int num_free = 4 + NumDistortionParams(options.model) -
                       (options.model == CameraModel::kPinholeRadtan && !options.fit_k3 ? 1 : 0) + 6 * num_used_views;
  const int dof = 2 * stats.num_inliers - num_free;
  return dof > 0 ? stats.chi2 / dof : std::numeric_limits<double>::infinity();
}

// The intrinsics' and distortion's standard deviations from the scaled covariance; infinity
// without one, 0 for the fisheye's unused fifth distortion entry.
void SetStandardDeviations(const Eigen::MatrixXd* covariance, CameraModel model, IntrinsicsResult* result) {
  for (int i = 0; i < 9; ++i) {
    const double s =
        covariance ? std::sqrt(std::max(0.0, (*covariance)(i, i))) : std::numeric_limits<double>::infinity();
    if (i < 4) {
      result->intrinsics_std[i] = s;
    } else {
      result->distortion_std[i - 4] = s;
    }
  }
  if (covariance && model == CameraModel::kFisheyeEquidistant) result->distortion_std[4] = 0;
}

// Per used view its pose, tilt, residuals and RMS; the coverage grid of the inlier corners; the
// counts and the overall RMS.
void SetViewStatistics(const IntrinsicsProblem& problem, const Fit& fit, const UsedViews& used, int num_inliers,
                       const IntrinsicsOptions& options, IntrinsicsResult* result) {
  const int width = result->camera.width;
  const int height = result->camera.height;
  result->coverage_cols = options.coverage_cols;
  result->coverage_rows = options.coverage_rows;
  result->coverage.assign(options.coverage_cols * options.coverage_rows, 0);
  double sum_squared = 0;
  for (size_t v = 0; v < used.views.size(); ++v) {
    IntrinsicsViewStats s;
    s.input_index = used.input_index[v];
    s.seq = used.views[v]->seq;
    s.T_cam_board = PoseToIsometry(fit.poses[v]);
    s.tilt_deg = TiltDeg(s.T_cam_board.linear().col(2));
    s.num_corners = static_cast<int>(used.views[v]->corners.size());
    s.outlier = fit.outlier[v];
    double view_squared = 0;
    for (int k = 0; k < s.num_corners; ++k) {
      Eigen::Vector2d e;
      problem.Whitened(fit, static_cast<int>(v), k, &e);
      s.pixels.push_back(used.views[v]->corners[k].pixel);
      s.residuals.push_back(e);
      if (s.outlier[k]) {
        ++s.num_outliers;
        continue;
      }
      view_squared += e.squaredNorm();
      ++result->coverage[CellOf(s.pixels.back(), width, height, options.coverage_cols, options.coverage_rows)];
    }
    const int inliers = s.num_corners - s.num_outliers;
    s.rms_px = inliers ? std::sqrt(view_squared / inliers) : 0;
    sum_squared += view_squared;
    result->num_corners += s.num_corners;
    result->num_outliers += s.num_outliers;
    result->used_views.push_back(s.input_index);
    result->views.push_back(std::move(s));
  }
  result->rms_px = num_inliers ? std::sqrt(sum_squared / num_inliers) : 0;
}

// The projection uncertainty (see ProjectionUncertainty) at the image centre, the middle of each
// edge and each image corner, from the scaled covariance.
void SetProjectionUncertainty(const Fit& fit, const Eigen::MatrixXd& covariance, const IntrinsicsOptions& options,
                              IntrinsicsResult* result) {
  const int width = result->camera.width;
  const int height = result->camera.height;
  const double xs[3] = {0, (width - 1) / 2.0, width - 1.0};
  const double ys[3] = {0, (height - 1) / 2.0, height - 1.0};
  // Centre first, then the edge middles, then the corners.
  const int order[9][2] = {{1, 1}, {1, 0}, {0, 1}, {2, 1}, {1, 2}, {0, 0}, {2, 0}, {0, 2}, {2, 2}};
  for (const auto& o : order) {
    const Eigen::Vector2d pixel(xs[o[0]], ys[o[1]]);
    Eigen::Vector3d ray;
    if (!UnprojectPixel(result->camera, pixel, &ray)) continue;
    const auto J = ProjectionJacobian(fit, options.uncertainty_distance_m * ray.normalized());
    const Eigen::Matrix2d cov_q = J * covariance * J.transpose();
    const double std_px =
        std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov_q).eigenvalues()(1)));
    result->projection_uncertainty.push_back({pixel, std_px});
    result->max_projection_std_px = std::max(result->max_projection_std_px, std_px);
  }
}

}  // namespace

void IntrinsicsOptions::Check() const {
  util::CheckOption(max_views >= 0, "IntrinsicsOptions::max_views", max_views, "must be at least 0 (0: every view)");
  util::CheckOption(outlier_sigma > 0, "IntrinsicsOptions::outlier_sigma", outlier_sigma, "must be positive");
  util::CheckOption(max_iterations >= 0, "IntrinsicsOptions::max_iterations", max_iterations, "must be at least 0");
  util::CheckOption(coverage_cols >= 1, "IntrinsicsOptions::coverage_cols", coverage_cols, "must be at least 1");
  util::CheckOption(coverage_rows >= 1, "IntrinsicsOptions::coverage_rows", coverage_rows, "must be at least 1");
  util::CheckOption(uncertainty_distance_m > 0, "IntrinsicsOptions::uncertainty_distance_m", uncertainty_distance_m,
                    "must be positive");
}

IntrinsicsResult CalibrateIntrinsics(const Board& board, const std::vector<BoardView>& views, int width, int height,
                                     const IntrinsicsOptions& options) {
  options.Check();
  CheckInput(board, width, height);
  const std::vector<int> usable = UsableViews(views, options);
  const Camera first_guess = FirstGuess(options.model, SpreadSample(views, usable), width, height);
  const std::vector<Candidate> candidates = PosedCandidates(board, views, usable, first_guess, options);
  const UsedViews used = ChooseViews(views, candidates, width, height, options);

  Fit fit = InitialFit(used, first_guess, options);
  const IntrinsicsProblem problem(used.views, options);
  RefineRejectingOutliers(problem, options, &fit);
  // The last fit, whose covariance is reported, is plain least squares on the inliers.
  Eigen::MatrixXd covariance;
  const bool have_covariance = problem.Solve(&fit, 0, &covariance);
  const ResidualStats stats = problem.Stats(fit);

  IntrinsicsResult result;
  result.camera = SolvedCamera(fit, width, height);
  result.num_usable_views = static_cast<int>(candidates.size());
  const double variance = ResidualVariance(stats, static_cast<int>(used.views.size()), options);
  result.residual_sigma = std::sqrt(variance);
  if (have_covariance) covariance *= variance;
  SetStandardDeviations(have_covariance ? &covariance : nullptr, options.model, &result);
  SetViewStatistics(problem, fit, used, stats.num_inliers, options, &result);
  if (have_covariance) SetProjectionUncertainty(fit, covariance, options, &result);
  result.advice = IntrinsicsAdvice(result, options);
  return result;
}

}  // namespace hanimcap::calib
