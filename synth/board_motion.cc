#include "synth/board_motion.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <apriltag/apriltag.h>

#include "capture/apriltag_family.h"
#include "capture/tag_observation.h"
#include "synth/random.h"
#include "util/option_check.h"

namespace hanimcap::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxViewAngleDeg = 80;  // beyond, a tag is too foreshortened to detect

double Deg(double d) { return d * kPi / 180; }

// The printed grid's outline in the board frame, densely enough that lens distortion, which bends
// its edges, cannot carry a part of it out of the image between the points.
std::vector<Eigen::Vector3d> Outline(const calib::Board& board) {
  const apriltag_family_t& fam = capture::SharedApriltagFamily(board.family);
  const double border = board.tag_size / fam.width_at_border * 0.5 * (fam.total_width - fam.width_at_border);
  const Eigen::Vector2d extent = calib::BoardExtent(board);
  const double x0 = -border, y0 = -border, x1 = extent.x() + border, y1 = extent.y() + border;
  constexpr int kPerEdge = 8;
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < kPerEdge; ++k) {
    const double s = static_cast<double>(k) / kPerEdge;
    out.emplace_back(x0 + s * (x1 - x0), y0, 0);
    out.emplace_back(x1, y0 + s * (y1 - y0), 0);
    out.emplace_back(x1 - s * (x1 - x0), y1, 0);
    out.emplace_back(x0, y1 - s * (y1 - y0), 0);
  }
  return out;
}

bool Facing(const calib::RigCamera& camera, const Eigen::Isometry3d& T_world_board) {
  const Eigen::Vector3d to_camera = (camera.T_world_cam.translation() - T_world_board.translation()).normalized();
  return to_camera.dot(T_world_board.rotation().col(2)) > std::cos(Deg(kMaxViewAngleDeg));
}

// Above the floor (the person holds it; it never sinks into the floor).
bool AboveFloor(const calib::Board& board, const Eigen::Isometry3d& T_world_board) {
  for (const Eigen::Vector3d& p : Outline(board)) {
    if ((T_world_board * p).y() < 0.05) return false;
  }
  return true;
}

// The projected outline's bounding box: x0, y0, x1, y1; false when a point is behind the camera.
bool ProjectedBox(const std::vector<Eigen::Vector3d>& outline, const calib::RigCamera& camera,
                  const Eigen::Isometry3d& T_world_board, Eigen::Vector4d* box) {
  *box = Eigen::Vector4d(1e18, 1e18, -1e18, -1e18);
  for (const Eigen::Vector3d& p : outline) {
    Eigen::Vector2d uv;
    if (!calib::ProjectWorldPoint(camera, T_world_board * p, &uv)) return false;
    box->head<2>() = box->head<2>().cwiseMin(uv);
    box->tail<2>() = box->tail<2>().cwiseMax(uv);
  }
  return true;
}

// A board in camera `c`'s frame at depth `depth`, rotated by R_cam_board, moved across the image so
// that its projected box sits at fraction (a, b) of the room the image leaves it (0: at the left /
// top margin, 1: at the right / bottom one). False when it does not fit.
bool PlaceInImage(const calib::Board& board, const calib::RigCamera& camera, const Eigen::Matrix3d& R_cam_board,
                  double depth, double a, double b, double margin, Eigen::Isometry3d* T_world_board) {
  const std::vector<Eigen::Vector3d> outline = Outline(board);
  const Eigen::Vector3d centre = BoardCentre(board);
  const calib::Camera& cam = camera.camera;
  Eigen::Vector3d centre_cam(0, 0, depth);
  for (int iter = 0; iter < 6; ++iter) {
    Eigen::Isometry3d T_cam_board = Eigen::Isometry3d::Identity();
    T_cam_board.linear() = R_cam_board;
    T_cam_board.translation() = centre_cam - R_cam_board * centre;
    *T_world_board = camera.T_world_cam * T_cam_board;
    Eigen::Vector4d box;
    if (!ProjectedBox(outline, camera, *T_world_board, &box)) return false;
    const double room_x = cam.width - 1 - 2 * margin - (box[2] - box[0]);
    const double room_y = cam.height - 1 - 2 * margin - (box[3] - box[1]);
    if (room_x < 0 || room_y < 0) return false;
    const double du = margin + a * room_x - box[0], dv = margin + b * room_y - box[1];
    if (std::abs(du) < 0.5 && std::abs(dv) < 0.5) break;
    // Moving the centre across the image plane moves the projection by about f / depth per metre.
    centre_cam.x() += du * centre_cam.z() / cam.intrinsics[0];
    centre_cam.y() += dv * centre_cam.z() / cam.intrinsics[1];
  }
  return BoardInView(board, camera, *T_world_board, margin);
}

// Facing the camera: board x along the image's x, board y up in the image, the face towards it.
Eigen::Matrix3d FacingCamera() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

std::vector<BoardKey> CameraViews(const calib::Board& board, const calib::Rig& rig, int c,
                                  const BoardMotionOptions& o) {
  const calib::RigCamera& camera = rig.cameras[c];
  const calib::Camera& cam = camera.camera;
  Rng rng = MakeRng(o.seed, Stream::kBoardMotion, 1, static_cast<uint64_t>(c));
  const Eigen::Vector2d extent = calib::BoardExtent(board);
  const double size = std::max(extent.x(), extent.y());
  const double focal = 0.5 * (cam.intrinsics[0] + cam.intrinsics[1]);
  // The image positions a sweep visits, left to right then back (so consecutive views are near),
  // top to bottom; each sweep at another distance, from close to far.
  constexpr int kGrid = 3;
  const int per_sweep = kGrid * kGrid;
  const int sweeps = (o.views_per_camera + per_sweep - 1) / per_sweep;
  std::vector<BoardKey> keys;
  for (int v = 0; v < o.views_per_camera; ++v) {
    const int sweep = v / per_sweep, cell = v % per_sweep;
    const int row = cell / kGrid, col = row % 2 == 0 ? cell % kGrid : kGrid - 1 - cell % kGrid;
    const double s = sweeps > 1 ? static_cast<double>(sweep) / (sweeps - 1) : 0.5;
    const double fill = o.near_fill + s * (o.far_fill - o.near_fill);
    bool placed = false;
    for (int attempt = 0; attempt < 40 && !placed; ++attempt) {
      const double tilt_x = Deg(o.max_tilt_deg) * Uniform(rng, -1.0, 1.0);
      const double tilt_y = Deg(o.max_tilt_deg) * Uniform(rng, -1.0, 1.0);
      const double roll = Deg(Uniform(rng, -20, 20));
      const Eigen::Matrix3d R = FacingCamera() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()).toRotationMatrix();
      // A tilted board spans less of the image: the fill shrinks each attempt that does not fit.
      double depth = focal * size / (fill * std::min(cam.width, cam.height)) * Uniform(rng, 0.95, 1.1);
      const double a = col / (kGrid - 1.0), b = row / (kGrid - 1.0);
      for (int grow = 0; grow < 8 && !placed; ++grow, depth *= 1.12) {
        Eigen::Isometry3d T;
        if (PlaceInImage(board, camera, R, depth, a, b, o.margin_px, &T) && AboveFloor(board, T)) {
          BoardKey key;
          key.purpose = BoardKey::Purpose::kCamera;
          key.cameras = {c};
          key.T_world_board = T;
          keys.push_back(key);
          placed = true;
        }
      }
    }
  }
  return keys;
}

std::vector<BoardKey> PairViews(const calib::Board& board, const calib::Rig& rig, int i, int j,
                                const BoardMotionOptions& o) {
  const calib::RigCamera& ci = rig.cameras[i];
  const calib::RigCamera& cj = rig.cameras[j];
  Rng rng = MakeRng(o.seed, Stream::kBoardMotion, 2, static_cast<uint64_t>(i * 1000 + j));
  const Eigen::Vector3d centre = BoardCentre(board);
  std::vector<BoardKey> keys;
  for (int attempt = 0; attempt < 300 && static_cast<int>(keys.size()) < o.views_per_pair; ++attempt) {
    // A point along a ray of camera i, then the board there turned half-way to each camera.
    const Eigen::Vector3d ray(Uniform(rng, -0.4, 0.4), Uniform(rng, -0.3, 0.3), 1);
    const Eigen::Vector3d p = ci.T_world_cam * (ray.normalized() * Uniform(rng, 0.8, 4.0));
    const Eigen::Vector3d di = (ci.T_world_cam.translation() - p).normalized();
    const Eigen::Vector3d dj = (cj.T_world_cam.translation() - p).normalized();
    if (di.dot(dj) < std::cos(Deg(2 * (kMaxViewAngleDeg - 10)))) continue;
    Eigen::Vector3d z = (di + dj).normalized();
    z = (Eigen::AngleAxisd(Deg(Uniform(rng, -15, 15)), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(Deg(Uniform(rng, -15, 15)), Eigen::Vector3d::UnitY()) * z)
            .normalized();
    Eigen::Vector3d y = Eigen::Vector3d::UnitY() - z * z.y();
    if (y.norm() < 1e-3) continue;
    y.normalize();
    Eigen::Matrix3d R;
    R << y.cross(z), y, z;
    R = R * Eigen::AngleAxisd(Deg(Uniform(rng, -20, 20)), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p - R * centre;
    if (BoardInView(board, ci, T, o.margin_px) && BoardInView(board, cj, T, o.margin_px) && AboveFloor(board, T)) {
      BoardKey key;
      key.purpose = BoardKey::Purpose::kPair;
      key.cameras = {i, j};
      key.T_world_board = T;
      keys.push_back(key);
    }
  }
  return keys;
}

// The shortest side, px, of the board's corner tags as `camera` sees them: lying on the floor, the
// board's far tags are the smallest and the most foreshortened.
double SmallestCornerTagPx(const calib::Board& board, const calib::RigCamera& camera,
                           const Eigen::Isometry3d& T_world_board) {
  const int last = board.first_id + calib::NumTags(board) - 1;
  double side = 1e18;
  for (int id : {board.first_id, board.first_id + board.cols - 1, last - board.cols + 1, last}) {
    std::array<Eigen::Vector2d, 4> uv;
    const std::array<Eigen::Vector3d, 4> corners = calib::TagCorners(board, id);
    for (int k = 0; k < 4; ++k) {
      if (!calib::ProjectWorldPoint(camera, T_world_board * corners[k], &uv[k])) return 0;
    }
    side = std::min(side, capture::ShortestSidePx(uv));
  }
  return side;
}

// Face up on the floor (y = 0) where the most cameras see it with tags of floor_min_tag_px. Ties go
// to the spot nearest the world origin, then to the heading a user is told to lay it at (board +x
// = world +X, board +y = world -Z: calib/rig_calibration.h): on the origin that way, the floor's
// world is the rig's.
BoardKey FloorView(const calib::Board& board, const calib::Rig& rig, const BoardMotionOptions& o) {
  double reach = 0;  // the search spans the cameras' positions and 2 m beyond
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const calib::RigCamera& c : rig.cameras) {
    const Eigen::Vector3d eye = c.T_world_cam.translation();
    reach = std::max({reach, std::abs(eye.x()), std::abs(eye.z())});
    mid += eye / static_cast<double>(rig.cameras.size());
  }
  const Eigen::Vector3d centre = BoardCentre(board);
  BoardKey best;
  best.purpose = BoardKey::Purpose::kFloor;
  double best_score = -1;
  constexpr double kStep = 0.1;
  const int steps = static_cast<int>(std::ceil((reach + 2) / kStep));
  for (int i = -steps; i <= steps; ++i) {
    for (int j = -steps; j <= steps; ++j) {
      const double x = i * kStep, z = j * kStep;
      for (int yaw_step = 0; yaw_step < 8; ++yaw_step) {
        const double yaw = yaw_step * kPi / 8;
        Eigen::Matrix3d R;  // board z up (+y), board x at `yaw` about it
        R.col(0) = Eigen::Vector3d(std::cos(yaw), 0, -std::sin(yaw));
        R.col(2) = Eigen::Vector3d::UnitY();
        R.col(1) = R.col(2).cross(R.col(0));
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = R;
        T.translation() = Eigen::Vector3d(x, 0, z) - R * centre;
        std::vector<int> seen;
        for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
          if (BoardInView(board, rig.cameras[c], T, o.margin_px) &&
              SmallestCornerTagPx(board, rig.cameras[c], T) >= o.floor_min_tag_px) {
            seen.push_back(c);
          }
        }
        const double score = static_cast<double>(seen.size()) - 1e-3 * std::hypot(x, z) - 1e-5 * yaw_step;
        if (!seen.empty() && score > best_score) {
          best_score = score;
          best.cameras = seen;
          best.T_world_board = T;
        }
      }
    }
  }
  if (best_score < 0) {
    // No camera sees the floor: the board still ends on it, face up in the middle of the rig
    // (columns: board x = world +X, board y = world -Z, board z = world +Y).
    best.T_world_board.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    best.T_world_board.translation() = Eigen::Vector3d(mid.x(), 0, mid.z()) - best.T_world_board.linear() * centre;
  }
  return best;
}

double MoveSeconds(const BoardKey& a, const BoardKey& b, const Eigen::Vector3d& centre, const BoardMotionOptions& o) {
  const double distance = (b.T_world_board * centre - a.T_world_board * centre).norm();
  const double angle = Eigen::AngleAxisd(a.T_world_board.rotation().transpose() * b.T_world_board.rotation()).angle();
  // Eased motion peaks at 1.875 times its mean speed: the speeds are the peaks.
  return std::max({o.min_move_seconds, 1.875 * distance / o.speed, 1.875 * angle / Deg(o.turn_speed_deg)});
}

// The views in the order a person would take them: always on to the nearest one not yet taken
// (by the time the move takes), from the first.
void OrderByNearest(std::vector<BoardKey>* keys, const Eigen::Vector3d& centre, const BoardMotionOptions& o) {
  for (size_t k = 1; k < keys->size(); ++k) {
    size_t best = k;
    double best_time = 1e18;
    for (size_t m = k; m < keys->size(); ++m) {
      const double time = MoveSeconds((*keys)[k - 1], (*keys)[m], centre, o);
      if (time < best_time) {
        best_time = time;
        best = m;
      }
    }
    std::swap((*keys)[k], (*keys)[best]);
  }
}

double Ease(double s) { return s * s * s * (10 + s * (-15 + 6 * s)); }  // minimum jerk: still at both ends

}  // namespace

Eigen::Vector3d BoardCentre(const calib::Board& board) {
  const Eigen::Vector2d e = calib::BoardExtent(board);
  return {e.x() / 2, e.y() / 2, 0};
}

std::function<bool(int frame)> HeldFramesOnly(const BoardMotion& motion, double fps) {
  return [motion, fps](int k) {
    const int key = motion.KeyAt(k / fps);
    return key >= 0 && motion.KeyAt((k + 1) / fps) != key;
  };
}

bool BoardInView(const calib::Board& board, const calib::RigCamera& camera, const Eigen::Isometry3d& T_world_board,
                 double margin_px) {
  if (!Facing(camera, T_world_board)) return false;
  const calib::Camera& cam = camera.camera;
  for (const Eigen::Vector3d& p : Outline(board)) {
    Eigen::Vector2d uv;
    if (!calib::ProjectWorldPoint(camera, T_world_board * p, &uv)) return false;
    if (uv.x() < margin_px || uv.y() < margin_px || uv.x() > cam.width - 1 - margin_px ||
        uv.y() > cam.height - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

Eigen::Isometry3d BoardMotion::PoseAt(double t) const {
  if (keys.empty()) throw std::logic_error("the board motion has no poses");
  if (t <= keys.front().end) return keys.front().T_world_board;
  // The first key that ends after t: t lies in its hold or in the move before it.
  const auto it = std::upper_bound(keys.begin(), keys.end(), t, [](double v, const BoardKey& k) { return v < k.end; });
  if (it == keys.end()) return keys.back().T_world_board;
  if (t >= it->start) return it->T_world_board;
  const BoardKey& a = *(it - 1);
  const BoardKey& b = *it;
  const double s = Ease((t - a.end) / (b.start - a.end));
  // The person carries the board by its middle: the centre moves along a line.
  const Eigen::Quaterniond qa(a.T_world_board.rotation()), qb(b.T_world_board.rotation());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  const Eigen::Vector3d ca = a.T_world_board * centre, cb = b.T_world_board * centre;
  T.translation() = ca + s * (cb - ca) - T.linear() * centre;
  return T;
}

int BoardMotion::KeyAt(double t) const {
  const auto it = std::upper_bound(keys.begin(), keys.end(), t, [](double v, const BoardKey& k) { return v < k.end; });
  if (it == keys.end())
    return t <= duration && !keys.empty() && keys.back().end >= t ? static_cast<int>(keys.size()) - 1 : -1;
  return t >= it->start && it->end > it->start ? static_cast<int>(it - keys.begin()) : -1;
}

void BoardMotionOptions::Check() const {
  util::CheckOption(views_per_camera >= 1, "BoardMotionOptions::views_per_camera", views_per_camera,
                    "must be at least 1 (each camera needs a view of the board)");
  util::CheckOption(views_per_pair >= 0, "BoardMotionOptions::views_per_pair", views_per_pair, "must not be negative");
  util::CheckOption(max_tilt_deg >= 0 && max_tilt_deg < kMaxViewAngleDeg, "BoardMotionOptions::max_tilt_deg",
                    max_tilt_deg, "must be at least 0 and below 80 (degrees)");
  util::CheckOption(near_fill > 0 && near_fill <= 1, "BoardMotionOptions::near_fill", near_fill, "must be in (0, 1]");
  util::CheckOption(far_fill > 0 && far_fill <= 1, "BoardMotionOptions::far_fill", far_fill, "must be in (0, 1]");
  util::CheckOption(hold_seconds >= 0, "BoardMotionOptions::hold_seconds", hold_seconds, "must not be negative");
  util::CheckOption(floor_seconds >= 0, "BoardMotionOptions::floor_seconds", floor_seconds, "must not be negative");
  util::CheckOption(speed > 0, "BoardMotionOptions::speed", speed, "must be positive");
  util::CheckOption(turn_speed_deg > 0, "BoardMotionOptions::turn_speed_deg", turn_speed_deg, "must be positive");
  util::CheckOption(min_move_seconds > 0, "BoardMotionOptions::min_move_seconds", min_move_seconds, "must be positive");
}

BoardMotion PlanBoardMotion(const calib::Board& board, const calib::Rig& rig, const BoardMotionOptions& o) {
  o.Check();
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  if (calib::NumTags(board) < 1 || !(board.tag_size > 0)) throw std::invalid_argument("the board has no tags");
  std::vector<BoardKey> keys;
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    std::vector<BoardKey> views = CameraViews(board, rig, c, o);
    if (views.empty()) {
      throw std::runtime_error(
          "camera " + rig.cameras[c].camera.name +
          " cannot see the whole board anywhere above the floor: is the board too large for its view?");
    }
    OrderByNearest(&views, BoardCentre(board), o);
    keys.insert(keys.end(), views.begin(), views.end());
  }
  for (int i = 0; i < static_cast<int>(rig.cameras.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(rig.cameras.size()); ++j) {
      std::vector<BoardKey> views = PairViews(board, rig, i, j, o);
      OrderByNearest(&views, BoardCentre(board), o);
      keys.insert(keys.end(), views.begin(), views.end());
    }
  }
  // Lowered onto the floor from just above it, so that it never passes through the floor.
  BoardKey floor = FloorView(board, rig, o);
  BoardKey above = floor;
  above.purpose = BoardKey::Purpose::kWaypoint;
  above.T_world_board.translation().y() += 0.4;
  keys.push_back(above);
  keys.push_back(floor);

  BoardMotion motion;
  motion.centre = BoardCentre(board);
  double t = 0;
  for (size_t k = 0; k < keys.size(); ++k) {
    BoardKey& key = keys[k];
    if (k > 0) t += MoveSeconds(keys[k - 1], key, motion.centre, o);
    key.start = t;
    const double hold = key.purpose == BoardKey::Purpose::kFloor      ? o.floor_seconds
                        : key.purpose == BoardKey::Purpose::kWaypoint ? 0
                                                                      : o.hold_seconds;
    t += hold;
    key.end = t;
  }
  motion.keys = std::move(keys);
  motion.duration = t;
  return motion;
}

}  // namespace hanimcap::synth
