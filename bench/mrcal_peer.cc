#include "bench/mrcal_peer.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "util/text_file.h"

extern char** environ;

namespace hanimcap::bench {

// bench/mrcal_peer.py, compiled in (bench/CMakeLists.txt) so that the binary needs no source tree.
extern const char kMrcalPeerScript[];

namespace {

// Debian's interpreter, which python3-mrcal installs into; a pyenv or venv python3 on PATH has no
// mrcal.
constexpr const char* kPython = "/usr/bin/python3";
constexpr const char* kNotInstalled = "mrcal not installed (apt-get install mrcal python3-mrcal)";
constexpr int kScriptNoMrcal = 3;  // mrcal_peer.py's exit status when `import mrcal` fails
constexpr int kMaxDivisions = 20;

std::string Tail(const std::string& text, size_t max_chars = 1500) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t.size() <= max_chars ? t : "..." + t.substr(t.size() - max_chars);
}

// Runs `kPython -E args...` with stdout and stderr into `log_path`; returns the exit status, or -1
// when the interpreter could not be started. -E: a PYTHONPATH or PYTHONHOME meant for another
// python (pyenv's) must not reach Debian's.
int RunPython(const std::vector<std::string>& args, const std::string& log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(kPython));
  argv.push_back(const_cast<char*>("-E"));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, kPython, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// mrcal's isotropic weight for a corner: 1 / sigma with sigma^2 the mean variance of its
// covariance (mrcal cannot take the full 2x2 covariance that our own solver whitens by).
double Sigma(const calib::BoardCorner& c, const calib::BoardView& view) {
  const double variance = 0.5 * c.cov.trace();
  if (!std::isfinite(variance) || !(variance > 0)) {
    throw std::invalid_argument("CalibrateWithMrcal: camera " + std::to_string(view.camera) + ", view seq " +
                                std::to_string(view.seq) + ", tag " + std::to_string(c.tag_id) + " corner " +
                                std::to_string(c.corner) + ": the corner covariance has no positive variance");
  }
  return std::sqrt(variance);
}

}  // namespace

MrcalGrid MrcalGridFor(const calib::Board& board) {
  for (int q = 1; q <= kMaxDivisions; ++q) {
    const double p = std::round(board.spacing * q);
    if (std::abs(board.spacing * q - p) > 1e-9) continue;
    MrcalGrid grid;
    grid.divisions = q;
    grid.tag_steps = q + static_cast<int>(p);
    grid.spacing = board.tag_size / q;
    grid.width_n = (board.cols - 1) * grid.tag_steps + q + 1;
    grid.height_n = (board.rows - 1) * grid.tag_steps + q + 1;
    return grid;
  }
  throw std::invalid_argument("mrcal peer: the board's spacing " + std::to_string(board.spacing) +
                              " is not a fraction p/q with q <= " + std::to_string(kMaxDivisions) +
                              ", so its corners lie on no regular grid that mrcal can carry");
}

namespace {

// Why mrcal cannot calibrate this model here, or "" when it can.
std::string WhyNotMrcal(calib::CameraModel model) {
  if (model == calib::CameraModel::kFisheyeEquidistant)
    return "mrcal has no equidistant fisheye model (mrcal 2.2's lens models: pinhole, OpenCV 4/5/8/12, "
           "stereographic, lon-lat, lat-lon, CAHVOR(E), splined stereographic)";
  if (!std::filesystem::exists(kPython)) return kNotInstalled;
  return "";
}

// The views as mrcal numbers them: the cameras it solves 0..N-1 (camera 0 its reference) and the
// instants 0..F-1, views of fewer than 4 corners left out (its seeding solves a PnP per view).
struct MrcalViews {
  std::vector<const calib::BoardView*> ordered;  // by (seq, camera)
  std::vector<int> views_of;                     // per camera of ours
  std::map<uint64_t, int> frame_of_seq;
  std::vector<int> solved;       // our camera index of mrcal's camera i
  std::vector<int> mrcal_index;  // per camera of ours, -1: not solved
};

MrcalViews NumberViews(const std::vector<calib::BoardView>& views, size_t num_cameras) {
  MrcalViews m;
  m.views_of.assign(num_cameras, 0);
  for (const calib::BoardView& v : views) {
    if (v.camera < 0 || v.camera >= static_cast<int>(num_cameras)) {
      throw std::invalid_argument("CalibrateWithMrcal: a view (seq " + std::to_string(v.seq) + ") names camera " +
                                  std::to_string(v.camera) + " of " + std::to_string(num_cameras));
    }
    if (v.corners.size() < 4) continue;
    m.ordered.push_back(&v);
    ++m.views_of[v.camera];
    m.frame_of_seq.emplace(v.seq, 0);
  }
  int frames = 0;
  for (auto& [seq, frame] : m.frame_of_seq) frame = frames++;
  m.mrcal_index.assign(num_cameras, -1);
  for (size_t c = 0; c < num_cameras; ++c) {
    if (m.views_of[c] == 0) continue;
    m.mrcal_index[c] = static_cast<int>(m.solved.size());
    m.solved.push_back(static_cast<int>(c));
  }
  std::sort(m.ordered.begin(), m.ordered.end(), [&](const calib::BoardView* a, const calib::BoardView* b) {
    return std::pair(a->seq, a->camera) < std::pair(b->seq, b->camera);
  });
  return m;
}

// Each corner's weight, relative to the median corner's, so that mrcal's nominal pixel noise stays
// that of a typical corner (its regularisation is scaled against it); in the views' corner order.
std::vector<double> CornerWeights(const MrcalViews& m) {
  std::vector<double> sigmas;
  for (const calib::BoardView* v : m.ordered) {
    for (const calib::BoardCorner& c : v->corners) sigmas.push_back(Sigma(c, *v));
  }
  std::vector<double> sorted = sigmas;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median_sigma = sorted.empty() ? 1 : sorted[sorted.size() / 2];
  std::vector<double> weights;
  for (double sigma : sigmas) weights.push_back(median_sigma / sigma);
  return weights;
}

// The problem mrcal_peer.py reads: the lens model, the grid, the cameras and every corner as a
// grid point.
nlohmann::json MrcalInput(const calib::Board& board, const MrcalGrid& grid, const MrcalViews& m,
                          const std::vector<calib::Camera>& cameras) {
  const std::vector<double> weights = CornerWeights(m);
  nlohmann::json observations = nlohmann::json::array();
  size_t corner_index = 0;
  for (const calib::BoardView* v : m.ordered) {
    nlohmann::json points = nlohmann::json::array();
    for (const calib::BoardCorner& c : v->corners) {
      int row = 0, col = 0;
      calib::TagPosition(board, c.tag_id, &row, &col);  // throws for a tag not on the board
      // apriltag's corner order: 0 bottom-left, 1 bottom-right, 2 top-right, 3 top-left.
      const int ix = col * grid.tag_steps + (c.corner == 1 || c.corner == 2 ? grid.divisions : 0);
      const int iy = row * grid.tag_steps + (c.corner >= 2 ? grid.divisions : 0);
      if ((c.board_point - Eigen::Vector3d(ix * grid.spacing, iy * grid.spacing, 0)).norm() > 1e-9) {
        throw std::invalid_argument("CalibrateWithMrcal: camera " + std::to_string(v->camera) + ", view seq " +
                                    std::to_string(v->seq) + ", tag " + std::to_string(c.tag_id) + " corner " +
                                    std::to_string(c.corner) + ": its board point is not this board's");
      }
      points.push_back({ix, iy, c.pixel.x(), c.pixel.y(), weights[corner_index++]});
    }
    observations.push_back(
        {{"frame", m.frame_of_seq.at(v->seq)}, {"camera", m.mrcal_index[v->camera]}, {"points", points}});
  }
  nlohmann::json spec;
  spec["lensmodel"] = "LENSMODEL_OPENCV4";  // k1 k2 p1 p2, OpenCV's; our k3 stays 0
  spec["grid"] = {{"width_n", grid.width_n}, {"height_n", grid.height_n}, {"spacing", grid.spacing}};
  spec["cameras"] = nlohmann::json::array();
  for (int c : m.solved) {
    spec["cameras"].push_back({{"name", cameras[c].name},
                               {"width", cameras[c].width},
                               {"height", cameras[c].height},
                               {"focal", cameras[c].fx()}});
  }
  spec["observations"] = std::move(observations);
  return spec;
}

// Runs mrcal_peer.py on `spec` in `dir`. Returns the result file, or "" with *error saying why not.
std::string RunMrcal(const std::filesystem::path& dir, const nlohmann::json& spec, std::string* error) {
  std::filesystem::create_directories(dir);
  const std::string script = (dir / "mrcal_peer.py").string(), input = (dir / "mrcal_input.json").string();
  const std::string log = (dir / "mrcal.log").string(), result_path = (dir / "result.json").string();
  util::WriteTextFileAtomically(script, kMrcalPeerScript);
  util::WriteTextFileAtomically(input, spec.dump());
  std::filesystem::remove(result_path);
  std::filesystem::remove(dir / "error.txt");
  const int status = RunPython({script, input, dir.string()}, log);
  if (status == kScriptNoMrcal || status == -1) {
    *error = kNotInstalled;
    return "";
  }
  if (status != 0 || !std::filesystem::exists(result_path)) {
    const std::string error_path = (dir / "error.txt").string();
    const bool has_message = std::filesystem::exists(error_path);
    *error = "mrcal failed (exit status " + std::to_string(status) + ", log " + log +
             "): " + Tail(util::ReadTextFile(has_message ? error_path : log));
    return "";
  }
  return result_path;
}

// The rig mrcal calibrated, in its camera 0's frame, with each camera's RMS and views.
void ReadMrcalRig(const std::string& result_path, const std::vector<calib::Camera>& cameras, const MrcalViews& m,
                  PeerCalibration* out) {
  const nlohmann::json result = nlohmann::json::parse(util::ReadTextFile(result_path));
  out->rig.created_by = "mrcal (python3-mrcal), driven by hanimcap bench";
  out->rig.description = "mrcal LENSMODEL_OPENCV4 from hanimcap's AprilGrid corners; world = camera " +
                         cameras[m.solved[0]].name + "'s frame";
  out->rig.rms_px = result.at("rms_px").get<double>();
  for (size_t i = 0; i < m.solved.size(); ++i) {
    const nlohmann::json& r = result.at("cameras").at(i);
    calib::RigCamera rc;
    rc.camera = cameras[m.solved[i]];
    rc.camera.model = calib::CameraModel::kPinholeRadtan;
    const std::vector<double> k = r.at("intrinsics").get<std::vector<double>>();
    const std::vector<double> R = r.at("R_ref_cam").get<std::vector<double>>();
    const std::vector<double> t = r.at("t_ref_cam").get<std::vector<double>>();
    if (k.size() != 8 || R.size() != 9 || t.size() != 3) {
      throw std::runtime_error(result_path + ": camera " + std::to_string(i) + " is not an OPENCV4 model with a pose");
    }
    std::copy(k.begin(), k.begin() + 4, rc.camera.intrinsics.begin());
    rc.camera.distortion = {k[4], k[5], k[6], k[7], 0};
    // mrcal's reference is its camera 0, our world; Rt_toref maps camera to reference points.
    rc.T_world_cam.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data());
    rc.T_world_cam.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    rc.rms_px = r.at("rms_px").get<double>();
    out->rig.cameras.push_back(rc);
    out->rms_px.push_back(*rc.rms_px);
    out->views_used.push_back(m.views_of[m.solved[i]]);
  }
}

}  // namespace

PeerCalibration CalibrateWithMrcal(const calib::Board& board, const std::vector<calib::BoardView>& views,
                                   const std::vector<calib::Camera>& cameras, calib::CameraModel model,
                                   const std::string& work_dir) {
  const auto start = std::chrono::steady_clock::now();
  PeerCalibration out;
  out.method = "mrcal";
  out.error = WhyNotMrcal(model);
  if (!out.error.empty()) return out;
  const MrcalGrid grid = MrcalGridFor(board);
  const MrcalViews m = NumberViews(views, cameras.size());
  if (m.solved.empty()) {
    out.error = "no board views to calibrate from";
    return out;
  }
  const std::string result_path = RunMrcal(work_dir, MrcalInput(board, grid, m, cameras), &out.error);
  if (!result_path.empty()) ReadMrcalRig(result_path, cameras, m, &out);
  if (out.error != kNotInstalled)
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace hanimcap::bench
