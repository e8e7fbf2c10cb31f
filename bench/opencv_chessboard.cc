#include "bench/opencv_chessboard.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/frame_sync.h"
#include "capture/session_reader.h"

namespace hanimcap::bench {
namespace {

struct View {
  uint64_t seq = 0;
  int64_t host_t_ns = 0;
  std::vector<cv::Point2f> corners;
};

// Evenly spaced picks of at most `max` out of n items in order, first and last included.
std::vector<size_t> Spread(size_t n, int max) {
  std::vector<size_t> picks;
  if (n <= static_cast<size_t>(max)) {
    for (size_t i = 0; i < n; ++i) picks.push_back(i);
  } else {
    for (int k = 0; k < max; ++k) picks.push_back(static_cast<size_t>(std::llround(k * (n - 1.0) / (max - 1))));
  }
  return picks;
}

// Mean gray of the 3x3 pixels around `p` (clamped to the image).
double MeanAround(const cv::Mat& gray, const cv::Point2f& p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x)), 1, gray.cols - 2);
  const int y = std::clamp(static_cast<int>(std::lround(p.y)), 1, gray.rows - 2);
  return cv::mean(gray(cv::Rect(x - 1, y - 1, 3, 3)))[0];
}

cv::Point2f CellCentre(const std::vector<cv::Point2f>& c, int nx, int i, int j) {
  return 0.25f * (c[j * nx + i] + c[j * nx + i + 1] + c[(j + 1) * nx + i] + c[(j + 1) * nx + i + 1]);
}

Eigen::Isometry3d ToIsometry(const cv::Mat& R, const cv::Mat& T) {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(R, r);
  cv::cv2eigen(T, t);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = r;
  out.translation() = t;
  return out;
}

struct Intrinsics {
  cv::Mat K, D;
  double rms = 0;
  int views = 0;
};

// calibrateCamera and stereoCalibrate take float points only (the fisheye calls either).
using ObjectPoints = std::vector<std::vector<cv::Point3f>>;
using ImagePoints = std::vector<std::vector<cv::Point2f>>;

// The view cv::fisheye names in its CALIB_CHECK_COND error ("... for input array N"), or -1.
int IllConditionedView(const cv::Exception& e) {
  const std::string key = "input array ";
  const size_t at = e.msg.find(key);
  return at == std::string::npos ? -1 : std::atoi(e.msg.c_str() + at + key.size());
}

Intrinsics CalibrateIntrinsics(const std::vector<View>& views, const std::vector<cv::Point3f>& board,
                               const cv::Size& size, calib::CameraModel model, const OpenCvChessboardOptions& options) {
  ObjectPoints object;
  ImagePoints image;
  for (size_t i : Spread(views.size(), options.max_views)) {
    object.push_back(board);
    image.push_back(views[i].corners);
  }
  Intrinsics out;
  std::vector<cv::Mat> rvecs, tvecs;
  if (model == calib::CameraModel::kPinholeRadtan) {
    out.rms = cv::calibrateCamera(object, image, size, out.K, out.D, rvecs, tvecs, cv::CALIB_FIX_K3);
  } else {
    // Without CALIB_CHECK_COND, cv::fisheye::calibrate can return its initial guess untouched
    // (f = max(width, height) / pi, no distortion; seen on our sessions). With it, it names an
    // ill-conditioned view instead, which is dropped before trying again, as its users do.
    for (;;) {
      try {
        out.rms = cv::fisheye::calibrate(
            object, image, size, out.K, out.D, rvecs, tvecs,
            cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_CHECK_COND | cv::fisheye::CALIB_FIX_SKEW);
        break;
      } catch (const cv::Exception& e) {
        const int bad = IllConditionedView(e);
        if (bad < 0 || bad >= static_cast<int>(image.size()) || static_cast<int>(image.size()) <= options.min_views)
          throw;
        object.erase(object.begin() + bad);
        image.erase(image.begin() + bad);
      }
    }
  }
  out.views = static_cast<int>(image.size());
  return out;
}

calib::Camera ToCamera(const capture::CameraInfo& info, calib::CameraModel model, const Intrinsics& in) {
  calib::Camera c;
  c.name = info.name;
  c.model = model;
  c.width = info.width;
  c.height = info.height;
  c.intrinsics = {in.K.at<double>(0, 0), in.K.at<double>(1, 1), in.K.at<double>(0, 2), in.K.at<double>(1, 2)};
  const cv::Mat D = in.D.reshape(1, 1);
  for (int k = 0; k < calib::NumDistortionParams(model) && k < D.cols; ++k) c.distortion[k] = D.at<double>(0, k);
  return c;
}

// Pairs of view indices (into a's views, into b's).
using Matches = std::vector<std::pair<size_t, size_t>>;

// The frames cameras a and b both saw the board in: the same seq, host timestamps within half a
// frame. Device timestamps carry each camera's clock offset; the host clock is common to both.
Matches SharedViews(const std::vector<View>& a, const std::vector<View>& b, double fps) {
  const int64_t half_frame_ns = capture::HalfFramePeriodNs(fps);
  std::map<uint64_t, size_t> by_seq;
  for (size_t i = 0; i < b.size(); ++i) by_seq[b[i].seq] = i;
  Matches out;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto it = by_seq.find(a[i].seq);
    if (it != by_seq.end() && std::llabs(a[i].host_t_ns - b[it->second].host_t_ns) < half_frame_ns) {
      out.emplace_back(i, it->second);
    }
  }
  return out;
}

}  // namespace

bool FindChessboard(const cv::Mat& gray, const synth::Chessboard& chessboard, std::vector<cv::Point2f>* corners) {
  const int nx = chessboard.squares_x - 1, ny = chessboard.squares_y - 1;
  // Plain thresholding (flags 0): on our renders the adaptive threshold (OpenCV's default flags)
  // found no more boards and took 14 times as long.
  if (!cv::findChessboardCorners(gray, cv::Size(nx, ny), *corners, 0)) return false;
  std::vector<cv::Point2f>& c = *corners;
  // cornerSubPix's window must stay within the squares around a corner: at most 5 px either side
  // (11 x 11), less where the squares look smaller than 2.5 times that.
  float spacing = std::numeric_limits<float>::max();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if (i + 1 < nx) spacing = std::min(spacing, static_cast<float>(cv::norm(c[j * nx + i + 1] - c[j * nx + i])));
      if (j + 1 < ny) spacing = std::min(spacing, static_cast<float>(cv::norm(c[(j + 1) * nx + i] - c[j * nx + i])));
    }
  }
  const int half = std::clamp(static_cast<int>(0.4f * spacing), 2, 5);
  cv::cornerSubPix(gray, c, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-3));
  // Seen from the front, the board's x then y axes turn clockwise on the screen (image y points
  // down): the grid's outline c(0,0) -> c(nx-1,0) -> c(nx-1,ny-1) -> c(0,ny-1) has negative signed
  // area. A positive one is a mirror image of the board's order: its rows come reversed.
  const std::vector<cv::Point2f> outline = {c[0], c[nx - 1], c[ny * nx - 1], c[(ny - 1) * nx]};
  if (cv::contourArea(outline, true) > 0) {
    for (int j = 0; j < ny / 2; ++j) {
      std::swap_ranges(c.begin() + j * nx, c.begin() + (j + 1) * nx, c.begin() + (ny - 1 - j) * nx);
    }
  }
  // The square between the first corners is black; a white one there is the board half turned
  // (which squares_x + squares_y odd tells apart). Its neighbour, white, is the reference.
  const cv::Point2f neighbour = nx >= 3 ? CellCentre(c, nx, 1, 0) : CellCentre(c, nx, 0, 1);
  if (MeanAround(gray, CellCentre(c, nx, 0, 0)) > MeanAround(gray, neighbour)) std::reverse(c.begin(), c.end());
  return true;
}

namespace {

// What the calibration learns per camera, and why a camera was left out.
struct ChessboardRig {
  std::vector<std::vector<View>> views;  // per camera, the frames it found the board in
  std::vector<Intrinsics> intrinsics;
  std::vector<bool> calibrated;
  std::vector<std::string> left_out;
  std::vector<std::vector<Matches>> shared;  // [a][b]: the frames both saw the board in
  std::vector<Eigen::Isometry3d> T_world_cam;
  std::vector<bool> in_tree;  // chained to camera 0
};

// Refuses a chessboard whose corner order would have two readings.
void CheckChessboard(const synth::Chessboard& chessboard) {
  if (chessboard.squares_x < 3 || chessboard.squares_y < 3 || (chessboard.squares_x + chessboard.squares_y) % 2 == 0) {
    throw std::invalid_argument(
        "the OpenCV chessboard peer needs a chessboard of at least 3 squares a side, one count odd and "
        "one even (so that its corner order has one reading); it has " +
        std::to_string(chessboard.squares_x) + " x " + std::to_string(chessboard.squares_y));
  }
}

// The board found in every frame of every camera.
std::vector<std::vector<View>> FindBoardInEveryFrame(capture::SessionReader& reader,
                                                     const synth::Chessboard& chessboard,
                                                     const std::function<void(int, int)>& progress) {
  const int num_cameras = static_cast<int>(reader.cameras().size());
  int total = 0, done = 0;
  for (int c = 0; c < num_cameras; ++c) total += static_cast<int>(reader.num_frames(c));
  std::vector<std::vector<View>> views(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    for (size_t i = 0; i < reader.num_frames(c); ++i) {
      const capture::Frame frame = reader.ReadFrame(c, i);
      View v;
      if (!frame.gray.empty() && FindChessboard(frame.gray, chessboard, &v.corners)) {
        v.seq = frame.seq;
        v.host_t_ns = frame.host_t_ns;
        views[c].push_back(std::move(v));
      }
      if (progress) progress(++done, total);
    }
  }
  return views;
}

std::vector<cv::Point3f> BoardPoints(const synth::Chessboard& chessboard) {
  std::vector<cv::Point3f> board;
  for (int i = 0; i < synth::NumInnerCorners(chessboard); ++i) {
    const Eigen::Vector3d p = synth::ChessboardCorner(chessboard, i);
    board.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  return board;
}

// calibrateCamera per camera that found the board often enough.
void CalibrateEachCamera(const std::vector<capture::CameraInfo>& cameras, const std::vector<cv::Point3f>& board,
                         calib::CameraModel model, const OpenCvChessboardOptions& options, ChessboardRig* r) {
  const size_t n = cameras.size();
  r->intrinsics.resize(n);
  r->calibrated.assign(n, false);
  for (size_t c = 0; c < n; ++c) {
    if (static_cast<int>(r->views[c].size()) < options.min_views) {
      r->left_out.push_back(cameras[c].name + " (the board found in " + std::to_string(r->views[c].size()) +
                            " frames, " + std::to_string(options.min_views) + " needed)");
      continue;
    }
    try {
      r->intrinsics[c] =
          CalibrateIntrinsics(r->views[c], board, cv::Size(cameras[c].width, cameras[c].height), model, options);
      r->calibrated[c] = true;
    } catch (const cv::Exception& e) {
      r->left_out.push_back(cameras[c].name + " (calibration failed: " + e.what() + ")");
    }
  }
}

// stereoCalibrate of camera c against its parent p, the intrinsics fixed: p2 = R p1 + T, the
// parent's frame into the child's.
void StereoCalibratePair(int p, int c, const std::vector<capture::CameraInfo>& cameras,
                         const std::vector<cv::Point3f>& board, calib::CameraModel model,
                         const OpenCvChessboardOptions& options, const ChessboardRig& r, cv::Mat* R, cv::Mat* T) {
  const Matches& matches = r.shared[p][c];
  ObjectPoints object;
  ImagePoints image_p, image_c;
  for (size_t k : Spread(matches.size(), options.max_views)) {
    object.push_back(board);
    image_p.push_back(r.views[p][matches[k].first].corners);
    image_c.push_back(r.views[c][matches[k].second].corners);
  }
  const cv::Size size(cameras[c].width, cameras[c].height);
  const Intrinsics &ip = r.intrinsics[p], &ic = r.intrinsics[c];
  if (model == calib::CameraModel::kPinholeRadtan) {
    cv::Mat E, F;
    cv::stereoCalibrate(object, image_p, image_c, ip.K, ip.D, ic.K, ic.D, size, *R, *T, E, F, cv::CALIB_FIX_INTRINSIC);
  } else {
    cv::fisheye::stereoCalibrate(object, image_p, image_c, ip.K, ip.D, ic.K, ic.D, size, *R, *T,
                                 cv::fisheye::CALIB_FIX_INTRINSIC);
  }
}

// The cameras' poses along a maximum spanning tree from camera 0 over the pairs' shared frames
// (Prim's), each child posed against its parent by stereoCalibrate.
void ChainCameras(const std::vector<capture::CameraInfo>& cameras, const std::vector<cv::Point3f>& board,
                  calib::CameraModel model, const OpenCvChessboardOptions& options, ChessboardRig* r) {
  const int num_cameras = static_cast<int>(cameras.size());
  r->shared.assign(num_cameras, std::vector<Matches>(num_cameras));
  for (int a = 0; a < num_cameras; ++a) {
    for (int b = 0; b < num_cameras; ++b) {
      if (a != b && r->calibrated[a] && r->calibrated[b])
        r->shared[a][b] = SharedViews(r->views[a], r->views[b], cameras[a].fps);
    }
  }
  r->T_world_cam.assign(num_cameras, Eigen::Isometry3d::Identity());
  r->in_tree.assign(num_cameras, false);
  r->in_tree[0] = true;
  for (;;) {
    int best_parent = -1, best_child = -1;
    size_t best_count = 0;
    for (int p = 0; p < num_cameras; ++p) {
      for (int c = 0; c < num_cameras; ++c) {
        if (!r->in_tree[p] || r->in_tree[c] || !r->calibrated[c]) continue;
        const size_t n = r->shared[p][c].size();
        if (n >= static_cast<size_t>(options.min_shared_views) && n > best_count) {
          best_count = n;
          best_parent = p;
          best_child = c;
        }
      }
    }
    if (best_child < 0) break;
    const int p = best_parent, c = best_child;
    cv::Mat R, T;
    try {
      StereoCalibratePair(p, c, cameras, board, model, options, *r, &R, &T);
    } catch (const cv::Exception& e) {
      r->left_out.push_back(cameras[c].name + " (stereoCalibrate with " + cameras[p].name + " failed: " + e.what() +
                            ")");
      r->calibrated[c] = false;
      continue;
    }
    r->T_world_cam[c] = r->T_world_cam[p] * ToIsometry(R, T).inverse();
    r->in_tree[c] = true;
  }
}

// The rig of the cameras chained to camera 0; the others named, with why, in its description.
void AssembleRig(const std::vector<capture::CameraInfo>& cameras, calib::CameraModel model,
                 const OpenCvChessboardOptions& options, ChessboardRig* r, PeerCalibration* out) {
  const int num_cameras = static_cast<int>(cameras.size());
  for (int c = 0; c < num_cameras; ++c) {
    if (r->calibrated[c] && !r->in_tree[c]) {
      size_t most = 0;
      for (int p = 0; p < num_cameras; ++p) {
        if (r->in_tree[p]) most = std::max(most, r->shared[p][c].size());
      }
      r->left_out.push_back(cameras[c].name + " (shares too few frames with the cameras chained to " + cameras[0].name +
                            ": " + std::to_string(most) + ", " + std::to_string(options.min_shared_views) + " needed)");
    }
    if (!r->in_tree[c]) continue;
    calib::RigCamera rc;
    rc.camera = ToCamera(cameras[c], model, r->intrinsics[c]);
    rc.T_world_cam = r->T_world_cam[c];
    rc.rms_px = r->intrinsics[c].rms;
    out->rig.cameras.push_back(rc);
    out->rms_px.push_back(r->intrinsics[c].rms);
    out->views_used.push_back(r->intrinsics[c].views);
  }
  out->rig.created_by = "OpenCV " CV_VERSION " calibrateCamera / stereoCalibrate (hanimcap bench calib)";
  out->rig.description = "world: the frame of camera " + cameras[0].name;
  if (!r->left_out.empty()) {
    out->rig.description += "; left out:";
    for (const std::string& s : r->left_out) out->rig.description += " " + s + ";";
  }
}

}  // namespace

PeerCalibration CalibrateChessboardWithOpenCv(const std::string& session_dir, const synth::Chessboard& chessboard,
                                              calib::CameraModel model, const std::function<void(int, int)>& progress,
                                              const OpenCvChessboardOptions& options) {
  CheckChessboard(chessboard);
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  PeerCalibration out;
  out.method = "opencv-chessboard";
  capture::SessionReader reader(session_dir);
  const std::vector<capture::CameraInfo>& cameras = reader.cameras();
  ChessboardRig r;
  r.views = FindBoardInEveryFrame(reader, chessboard, progress);
  const std::vector<cv::Point3f> board = BoardPoints(chessboard);
  CalibrateEachCamera(cameras, board, model, options, &r);
  if (cameras.empty() || !r.calibrated[0]) {
    out.error = cameras.empty()
                    ? "the session has no cameras"
                    : "camera " + cameras[0].name + ", whose frame is the world, could not be calibrated: " +
                          (r.left_out.empty() ? std::string() : r.left_out.front());
    out.seconds = seconds();
    return out;
  }
  ChainCameras(cameras, board, model, options, &r);
  AssembleRig(cameras, model, options, &r, &out);
  out.seconds = seconds();
  return out;
}

}  // namespace hanimcap::bench
