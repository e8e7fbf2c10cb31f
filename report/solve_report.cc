#include "report/solve_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/frame_sync.h"
#include "capture/session_reader.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "report/pose_overlay.h"
#include "report/svg_chart.h"
#include "solve/joint_limits.h"
#include "util/option_check.h"
#include "util/text_file.h"
#include "util/xml.h"

namespace hanimcap::report {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kRadToDeg = 180 / 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Chart colours: the series, the bridged and the re-initialised frames' spans.
const char* const kBlue = "#2a6fdb";
const char* const kPurple = "#8e44ad";
const char* const kBridgedSpan = "#e08a00";
const char* const kInitialisedSpan = "#2a6fdb";

// What the report computes once from the solve: the subject's body and tags, and per instant its
// time from the start (s).
struct Context {
  const pipeline::SessionSolve& solve;
  hanim::Body body;
  std::vector<hanim::PlacedTag> tags;
  std::vector<double> t_s;
  double frame_period_s;
  int64_t sync_tolerance_ns;  // a camera frame shows an instant within it
};

// One camera image with the detected corners, the solved tags (those facing the camera) and the
// skeleton drawn over it; `instant` -1: no instant of the solve matches the frame.
cv::Mat Overlay(const Context& c, const calib::RigCamera& cam, const capture::Frame& frame,
                const capture::FrameDetections* detections, int instant) {
  cv::Mat image = OverlayCanvas(frame.gray, cam.camera.width, cam.camera.height);
  if (detections) DrawDetectedTags(detections->tags, &image);
  std::string status = "no solved instant";
  if (instant >= 0) {
    DrawSolvedPose(cam, c.body, c.tags, c.solve.solution.motion.frames[instant], &image);
    status = SolvedFrameLabel(instant, c.t_s[instant], c.solve.solution.frames[instant]);
  }
  DrawLabel(fmt::format("{}  seq {}  {}", cam.camera.name, frame.seq, status), &image);
  return image;
}

// The instant whose reference-clock time is nearest `t_ns` (a camera frame's, moved onto the
// reference clock), -1 when none lies within half a frame.
int NearestInstant(const std::vector<solve::InstantObservations>& instants, int64_t t_ns, int64_t tolerance_ns) {
  const auto after = std::lower_bound(instants.begin(), instants.end(), t_ns,
                                      [](const solve::InstantObservations& f, int64_t t) { return f.t_ns < t; });
  const int next = static_cast<int>(after - instants.begin());
  int best = -1;
  int64_t best_dt = tolerance_ns;
  for (int i : {next - 1, next}) {
    if (i < 0 || i >= static_cast<int>(instants.size())) continue;
    const int64_t dt = std::llabs(instants[i].t_ns - t_ns);
    if (dt <= best_dt) best = i, best_dt = dt;
  }
  return best;
}

int64_t ClockShift(const pipeline::SessionSolve& s, int session_camera) {
  return session_camera < static_cast<int>(s.clock_shift_ns.size()) ? s.clock_shift_ns[session_camera] : 0;
}

// The instants' times are on the reference camera's own clock (GroupObservations'): the rig's first
// camera with frames in the detections. A camera frame moves onto it by its own clock shift less
// the reference's.
int64_t ReferenceShift(const pipeline::SessionSolve& s) {
  for (const calib::RigCamera& rc : s.rig.cameras) {
    const auto name = std::find(s.camera_names.begin(), s.camera_names.end(), rc.camera.name);
    if (name == s.camera_names.end()) continue;
    const int camera = static_cast<int>(name - s.camera_names.begin());
    for (const capture::FrameDetections& d : s.detections)
      if (d.camera == camera) return ClockShift(s, camera);
  }
  return 0;
}

// The instants the stills show: `count` spread evenly from the first to the last.
std::vector<int> StillInstants(int instants, int count) {
  std::set<int> chosen;
  if (instants <= 0 || count <= 0) return {};
  if (count == 1)
    chosen.insert(instants / 2);
  else
    for (int k = 0; k < count; ++k)
      chosen.insert(static_cast<int>(std::lround(static_cast<double>(k) * (instants - 1) / (count - 1))));
  return {chosen.begin(), chosen.end()};
}

struct CameraOutput {
  std::string name;
  int session_index = 0;
  int frames = 0;            // in the session
  int frames_with_tags = 0;  // in which the subject's tags were detected
  double mean_tags = 0;      // of the subject's, per frame
  int undecodable = 0;
  std::map<int, std::string> stills;  // instant -> file (relative)
  std::string video;                  // relative; empty when none
  int video_frames = 0;
};

void Write(const cv::Mat& image, const fs::path& path) {
  if (!cv::imwrite(path.string(), image)) throw std::runtime_error("cannot write the overlay image " + path.string());
}

// Reads every frame a camera's stills and video need, draws and writes them.
void WriteOverlays(const Context& c, capture::SessionReader& reader, int rig_camera, const fs::path& dir,
                   const SolveReportOptions& options, const std::vector<int>& still_instants,
                   const std::map<std::pair<int, uint64_t>, const capture::FrameDetections*>& detections,
                   CameraOutput* out, int* done, int total) {
  const pipeline::SessionSolve& s = c.solve;
  const calib::RigCamera& cam = s.rig.cameras[rig_camera];
  const int reader_camera = reader.FindCamera(cam.camera.name);
  const int64_t shift = ClockShift(s, out->session_index) - ReferenceShift(s);
  const std::vector<capture::RecordInfo>& records = reader.records(reader_camera);

  // Each frame's instant, and per still instant the camera's frame nearest it.
  std::vector<int> instant_of(records.size());
  std::map<size_t, int> still_frames;  // frame index -> instant
  for (size_t k = 0; k < records.size(); ++k)
    instant_of[k] = NearestInstant(s.instants, records[k].t_ns + shift, c.sync_tolerance_ns);
  for (int i : still_instants) {
    int64_t best = std::numeric_limits<int64_t>::max();
    size_t best_k = records.size();
    for (size_t k = 0; k < records.size(); ++k)
      if (const int64_t dt = std::abs(records[k].t_ns + shift - s.instants[i].t_ns); instant_of[k] == i && dt < best)
        best = dt, best_k = k;
    if (best_k < records.size()) still_frames[best_k] = i;
  }

  cv::VideoWriter writer;
  cv::Size video_size;
  if (options.video) {
    const double f = std::min(1.0, static_cast<double>(options.video_max_width) / cam.camera.width);
    video_size = {2 * static_cast<int>(std::lround(f * cam.camera.width / 2)),
                  2 * static_cast<int>(std::lround(f * cam.camera.height / 2))};
    out->video = cam.camera.name + "_overlay.avi";
    const double fps = s.solution.motion.fps > 0 ? s.solution.motion.fps : 30;
    const std::string path = (dir / out->video).string();
    if (!writer.open(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, video_size))
      throw std::runtime_error("cannot write the overlay video " + path + " (OpenCV's MJPEG writer refused it)");
  }
  std::vector<size_t> visit;
  if (options.video)
    for (size_t k = 0; k < records.size(); ++k) visit.push_back(k);
  else
    for (const auto& [k, i] : still_frames) visit.push_back(k);
  for (size_t k : visit) {
    const capture::Frame frame = reader.ReadFrame(reader_camera, k);
    const auto d = detections.find({out->session_index, frame.seq});
    const cv::Mat image = Overlay(c, cam, frame, d == detections.end() ? nullptr : d->second, instant_of[k]);
    if (const auto still = still_frames.find(k); still != still_frames.end()) {
      const std::string file = fmt::format("overlays/{}_{:05d}.png", cam.camera.name, still->second);
      Write(image, dir / file);
      out->stills[still->second] = file;
    }
    if (options.video) {
      cv::Mat small;
      cv::resize(image, small, video_size, 0, 0, cv::INTER_AREA);
      writer.write(small);
      ++out->video_frames;
    }
    options.observer.Progress("report", ++*done, total);
  }
}

// Stretches of consecutive frames with `status`, shaded on the time charts.
std::vector<svg::Span> StatusSpans(const Context& c, solve::FrameStatus status, const char* colour,
                                   const std::string& what) {
  std::vector<svg::Span> spans;
  const auto& frames = c.solve.solution.frames;
  for (size_t i = 0; i < frames.size();) {
    if (frames[i].status != status) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1].status == status) ++j;
    const double half = c.frame_period_s / 2;
    spans.push_back({c.t_s[i] - half, c.t_s[j] + half, colour,
                     j == i ? fmt::format("instant {} {}", i, what) : fmt::format("instants {}-{} {}", i, j, what)});
    i = j + 1;
  }
  return spans;
}

std::vector<svg::Span> AllSpans(const Context& c) {
  std::vector<svg::Span> spans = StatusSpans(c, solve::FrameStatus::kBridged, kBridgedSpan, "bridged (too few tags)");
  for (svg::Span& s :
       StatusSpans(c, solve::FrameStatus::kInitialised, kInitialisedSpan, "initialised from their own tags"))
    spans.push_back(std::move(s));
  return spans;
}

svg::Series PerFrame(const Context& c, std::string label, const char* colour, const std::function<double(int)>& value) {
  svg::Series s{std::move(label), colour, c.t_s, {}};
  for (size_t i = 0; i < c.t_s.size(); ++i) s.y.push_back(value(static_cast<int>(i)));
  return s;
}

// The flexion of each joint pair as a person reads it: the x angle of R = Rx Rz Ry in the parent's
// frame (solve/joint_limits.h), signed so that bending is positive. With hanim's axes (+x to the
// subject's left) a thigh, upper arm or forearm swinging forward turns by a negative x angle, a
// shank bending back by a positive one.
struct FlexedJoint {
  const char* title;
  const char* left;
  const char* right;
  double sign;
};
constexpr FlexedJoint kFlexedJoints[] = {
    {"hips", "l_hip", "r_hip", -1},
    {"knees", "l_knee", "r_knee", 1},
    {"shoulders", "l_shoulder", "r_shoulder", -1},
    {"elbows", "l_elbow", "r_elbow", -1},
};

std::string Charts(const Context& c) {
  const pipeline::SessionSolve& s = c.solve;
  const auto& frames = s.solution.frames;
  const std::vector<svg::Span> spans = AllSpans(c);
  const std::string time = "time (s)";
  std::ostringstream h;
  auto figure = [&](const std::string& chart, const std::string& caption) {
    h << "<figure>" << chart << "<figcaption>" << caption << "</figcaption></figure>\n";
  };
  h << "<section id=\"plots\"><h2>Over time</h2>";
  figure(
      svg::LineChart({PerFrame(c, "RMS", kBlue,
                               [&](int i) {
                                 return frames[i].status == solve::FrameStatus::kBridged ? kNaN
                                                                                         : frames[i].stats.rms_px;
                               })},
                     spans, time, "reprojection RMS (px)", true),
      "Reprojection RMS of each solved frame's tag corners. Shaded orange: bridged frames (too few tags: interpolated, "
      "no RMS); blue: frames initialised from their own tags (the first, and where the track was lost).");
  figure(
      svg::LineChart({PerFrame(c, "tags seen", "#999", [&](int i) { return double(s.instants[i].sightings.size()); }),
                      PerFrame(c, "tags used", kBlue, [&](int i) { return double(frames[i].stats.sightings); })},
                     spans, time, "tags", true),
      "The subject's tags seen by all cameras at each instant, and those the solve used.");
  figure(svg::LineChart({PerFrame(c, "cameras", kPurple,
                                  [&](int i) {
                                    return frames[i].status == solve::FrameStatus::kBridged ? kNaN
                                                                                            : frames[i].stats.cameras;
                                  })},
                        spans, time, "cameras", true),
         "Cameras that saw at least one of the subject's tags in each solved frame.");
  figure(
      svg::LineChart({PerFrame(c, "confidence", kBlue, [&](int i) { return frames[i].confidence; })}, spans, time,
                     "confidence", true),
      "Confidence of each frame: 1 for a frame solved from enough tags in several cameras, lower with fewer; a bridged "
      "frame's falls with its distance to the nearest solved one.");
  h << "</section>\n<section id=\"joints\"><h2>Joint angles</h2><div class=\"row\">";
  const hanim::Skeleton& sk = c.body.skeleton();
  for (const FlexedJoint& fj : kFlexedJoints) {
    std::vector<svg::Series> series;
    for (const auto& [side, name, colour] :
         {std::tuple{"left", fj.left, kBlue}, std::tuple{"right", fj.right, svg::kBad}}) {
      const int j = sk.JointIndex(name);
      if (j < 0) continue;
      series.push_back(PerFrame(c, fmt::format("{} ({})", side, name), colour, [&](int i) {
        return fj.sign * kRadToDeg * solve::EulerXZY(s.solution.motion.frames[i].rotations[j])[0];
      }));
    }
    if (!series.empty())
      figure(svg::LineChart(series, spans, time, "flexion (deg)", false), fmt::format("Flexion of the {}.", fj.title));
  }
  const Eigen::Vector3d root_rest = c.body.center(0);
  figure(svg::LineChart(
             {PerFrame(c, "root height", kPurple,
                       [&](int i) { return root_rest.y() + s.solution.motion.frames[i].root_translation.y(); })},
             spans, time, "root height (m)", false),
         "Height of the HumanoidRoot's centre above the floor (world +Y).");
  h << "</div><p class=\"note\">Flexion: the first angle of each joint's rotation decomposed as R = Rx &middot; Rz "
       "&middot; Ry "
       "in its parent's frame (the joint limits' decomposition), signed so that bending a hip, knee, shoulder or elbow "
       "forward/back as it naturally bends is positive.</p></section>\n";
  return h.str();
}

std::string CalibrationSection(const pipeline::SessionSolve& s, json* j) {
  if (!s.subject_calibration) return "";
  const solve::SubjectCalibration& cal = *s.subject_calibration;
  const solve::SubjectCalibrationStats& st = cal.stats;
  std::ostringstream h;
  h << "<section id=\"subject\"><h2>Subject calibration</h2>";
  h << fmt::format(
      "<p class=\"figures\">{} frames, {} tag sightings; reprojection RMS {:.3f} px with the nominal subject, "
      "<b>{:.3f} px</b> calibrated; {} after {} iterations ({:.2f} s).</p>",
      st.frames, st.sightings, st.rms_px_before, st.rms_px_after,
      st.converged ? "converged" : "<b class=\"bad\">did not converge</b>", st.iterations, st.seconds);
  json jc = {{"frames", st.frames},
             {"sightings", st.sightings},
             {"rms_px_before", st.rms_px_before},
             {"rms_px_after", st.rms_px_after},
             {"iterations", st.iterations},
             {"converged", st.converged},
             {"seconds", st.seconds},
             {"scales", json::array()},
             {"mounts", json::array()},
             {"time_offsets", json::array()}};
  h << "<div class=\"row\"><div><h3>Segment scales</h3><table><tr><th>segment</th><th>scale</th><th>&plusmn; "
       "1&sigma;</th></tr>";
  for (const solve::SegmentScaleEstimate& e : cal.scales) {
    h << fmt::format("<tr><td>{}</td><td>{:.3f}</td><td>{:.3f}</td></tr>", util::EscapeXml(e.segment), e.scale,
                     e.sigma);
    jc["scales"].push_back({{"segment", e.segment}, {"scale", e.scale}, {"sigma", e.sigma}});
  }
  h << "</table></div><div><h3>Tags moved</h3><table><tr><th>tag</th><th>site</th><th>moved (mm)</th><th>turned "
       "(deg)</th><th>position &sigma; (mm)</th></tr>";
  for (const solve::TagMountEstimate& m : cal.mounts) {
    const hanim::TagMount* mount = m.tag >= 0 && m.tag < static_cast<int>(s.subject.markers.tags.size())
                                       ? &s.subject.markers.tags[m.tag]
                                       : nullptr;
    const std::string name = mount ? fmt::format("{} {}", mount->family, mount->id) : std::to_string(m.tag);
    h << fmt::format("<tr><td>{}</td><td>{}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td></tr>",
                     util::EscapeXml(name), mount ? util::EscapeXml(mount->site) : "", m.moved_mm, m.turned_deg,
                     m.position_sigma_mm);
    jc["mounts"].push_back({{"tag", m.tag},
                            {"name", name},
                            {"moved_mm", m.moved_mm},
                            {"turned_deg", m.turned_deg},
                            {"position_sigma_mm", m.position_sigma_mm}});
  }
  h << "</table></div>";
  if (!cal.time_offset_s.empty()) {
    h << "<div><h3>Camera time offsets</h3><table><tr><th>camera</th><th>offset (ms)</th><th>&plusmn; 1&sigma; "
         "(ms)</th></tr>";
    for (size_t k = 0; k < cal.time_offset_s.size(); ++k) {
      const std::string name = k < s.rig.cameras.size() ? s.rig.cameras[k].camera.name : std::to_string(k);
      const double sigma = k < cal.time_offset_sigma_s.size() ? cal.time_offset_sigma_s[k] : 0;
      h << fmt::format("<tr><td>{}</td><td>{:.2f}</td><td>{:.2f}</td></tr>", util::EscapeXml(name),
                       1e3 * cal.time_offset_s[k], 1e3 * sigma);
      jc["time_offsets"].push_back(
          {{"camera", name}, {"offset_ms", 1e3 * cal.time_offset_s[k]}, {"sigma_ms", 1e3 * sigma}});
    }
    h << "</table></div>";
  }
  h << "</div></section>\n";
  (*j)["subject_calibration"] = jc;
  return h.str();
}

const char* const kExtraStyle = R"(
.gallery img { max-width: 400px; } .legend span { padding: 0 6px; font-weight: 600; }
)";

// Refuses a solution whose frames and poses are not one per instant.
void CheckSolution(const pipeline::SessionSolve& solve) {
  const int n = static_cast<int>(solve.instants.size());
  if (static_cast<int>(solve.solution.frames.size()) != n || solve.solution.motion.num_frames() != n)
    throw std::invalid_argument(fmt::format("WriteSolveReport: the solution has {} frames and {} poses for {} instants",
                                            solve.solution.frames.size(), solve.solution.motion.num_frames(), n));
}

Context MakeContext(const pipeline::SessionSolve& solve) {
  const int n = static_cast<int>(solve.instants.size());
  hanim::Body body = hanim::MakeBody(solve.subject);
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, solve.subject.markers);
  const double fps = solve.solution.motion.fps > 0 ? solve.solution.motion.fps : 30;
  Context c{solve, std::move(body), std::move(tags), {}, 1 / fps, capture::HalfFramePeriodNs(fps)};
  for (int i = 0; i < n; ++i)
    c.t_s.push_back(1e-9 * static_cast<double>(i < static_cast<int>(solve.solution.motion.t_ns.size())
                                                   ? solve.solution.motion.t_ns[i]
                                                   : solve.instants[i].t_ns - solve.instants[0].t_ns));

  return c;
}

// Per camera of the rig: what its detections show.
std::vector<CameraOutput> DescribeCameras(const pipeline::SessionSolve& solve) {
  std::vector<CameraOutput> cameras;
  for (const calib::RigCamera& rc : solve.rig.cameras) {
    CameraOutput out;
    out.name = rc.camera.name;
    const auto it = std::find(solve.camera_names.begin(), solve.camera_names.end(), out.name);
    if (it == solve.camera_names.end())
      throw std::invalid_argument("WriteSolveReport: the rig's camera " + out.name +
                                  " is not among the session's cameras");
    out.session_index = static_cast<int>(it - solve.camera_names.begin());
    int subject_tags = 0;
    for (const capture::FrameDetections& d : solve.detections) {
      if (d.camera != out.session_index) continue;
      ++out.frames;
      out.undecodable += !d.decoded;
      int seen = 0;
      for (const capture::TagObservation& t : d.tags) seen += solve.subject.markers.Find(t.family, t.id) >= 0;
      out.frames_with_tags += seen > 0;
      subject_tags += seen;
    }
    out.mean_tags = out.frames ? static_cast<double>(subject_tags) / out.frames : 0;
    cameras.push_back(out);
  }

  return cameras;
}

// Every camera's stills and video, with one progress display over all of them.
void WriteEveryOverlay(const Context& c, capture::SessionReader& reader, const std::string& dir,
                       const SolveReportOptions& options, const std::vector<int>& still_instants,
                       std::vector<CameraOutput>* cameras) {
  const pipeline::SessionSolve& solve = c.solve;
  std::map<std::pair<int, uint64_t>, const capture::FrameDetections*> detections;
  for (const capture::FrameDetections& d : solve.detections) detections[{d.camera, d.seq}] = &d;
  int total = 0, done = 0;
  for (const CameraOutput& out : *cameras)
    total += options.video ? static_cast<int>(reader.num_frames(reader.FindCamera(out.name)))
                           : static_cast<int>(still_instants.size());
  for (size_t r = 0; r < cameras->size(); ++r)
    WriteOverlays(c, reader, static_cast<int>(r), dir, options, still_instants, detections, &(*cameras)[r], &done,
                  total);
  options.observer.End("report");
}

double MeanConfidence(const pipeline::SessionSolve& solve) {
  const int n = static_cast<int>(solve.instants.size());
  double mean_confidence = 0;
  for (const solve::SolvedFrame& f : solve.solution.frames) mean_confidence += f.confidence / std::max(1, n);
  return mean_confidence;
}

// summary.json: the figures the page shows.
json SummaryJson(const std::string& session, const pipeline::SessionSolve& solve,
                 const std::vector<CameraOutput>& cameras) {
  const int n = static_cast<int>(solve.instants.size());
  const solve::MotionSolveSummary& sum = solve.solution.summary;
  const double mean_confidence = MeanConfidence(solve);
  json j = {{"session", session},
            {"instants", n},
            {"frames", sum.frames},
            {"solved", sum.solved},
            {"initialised", sum.initialised},
            {"bridged", sum.bridged},
            {"rms_px", sum.rms_px},
            {"ms_per_frame", sum.ms_per_frame},
            {"solve_seconds", sum.solve_seconds},
            {"smoothing_seconds", sum.smoothing_seconds},
            {"mean_confidence", mean_confidence},
            {"detect",
             {{"frames", solve.detect.frames},
              {"undecodable", solve.detect.undecodable},
              {"observations", solve.detect.observations},
              {"duplicate_ids", solve.detect.duplicate_ids},
              {"seconds", solve.detect_seconds}}},
            {"grouping",
             {{"instants", solve.grouping.frames},
              {"sightings", solve.grouping.sightings},
              {"unknown_tags", solve.grouping.unknown_tags},
              {"unknown_cameras", solve.grouping.unknown_cameras}}},
            {"seconds", solve.seconds},
            {"cameras", json::array()},
            {"subject_calibration", nullptr}};
  for (const CameraOutput& out : cameras) {
    json jc = {
        {"name", out.name},           {"frames", out.frames},           {"frames_with_tags", out.frames_with_tags},
        {"mean_tags", out.mean_tags}, {"undecodable", out.undecodable}, {"stills", json::array()}};
    for (const auto& [i, file] : out.stills) jc["stills"].push_back({{"instant", i}, {"file", file}});
    if (!out.video.empty()) jc["video"] = {{"file", out.video}, {"frames", out.video_frames}};
    j["cameras"].push_back(jc);
  }
  return j;
}

// index.html: the figures, the cameras, the charts, the subject calibration and the stills.
std::string Page(const Context& c, const std::string& session, const std::vector<CameraOutput>& cameras,
                 const std::vector<int>& still_instants, const std::string& calibration) {
  const pipeline::SessionSolve& solve = c.solve;
  const int n = static_cast<int>(solve.instants.size());
  const solve::MotionSolveSummary& sum = solve.solution.summary;
  const double fps = solve.solution.motion.fps > 0 ? solve.solution.motion.fps : 30;
  const double mean_confidence = MeanConfidence(solve);
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hanimcap solve: "
    << util::EscapeXml(session) << "</title><style>" << svg::kReportStyle << kExtraStyle << "</style></head><body>\n";
  h << "<h1>Solve of " << util::EscapeXml(session) << "</h1>";
  auto pct = [&](int k) { return n ? fmt::format(" ({:.1f} %)", 100.0 * k / n) : std::string(); };
  h << fmt::format(
      "<p class=\"figures\">{} instants at {:g} fps, LOA {}, subject {}: <b>{}</b> solved{}, <b>{}</b> initialised{}, "
      "<b>{}</b> bridged{}. Reprojection RMS <b>{:.3f} px</b>; {:.2f} ms per frame ({:.2f} s of solving{}); mean "
      "confidence {:.2f}. The whole solve took {:.1f} s, of which {:.1f} s decoding and detecting.</p>",
      n, fps, solve.subject.loa, util::EscapeXml(solve.subject.name.empty() ? "(unnamed)" : solve.subject.name),
      sum.solved, pct(sum.solved), sum.initialised, pct(sum.initialised), sum.bridged, pct(sum.bridged), sum.rms_px,
      sum.ms_per_frame, sum.solve_seconds,
      sum.smoothing_seconds > 0 ? fmt::format(", {:.2f} s smoothing", sum.smoothing_seconds) : "", mean_confidence,
      solve.seconds, solve.detect_seconds);
  if (sum.bridged > 0 && sum.bridged * 10 > n)
    h << fmt::format(
        "<p class=\"warnbox\">{} of {} instants were bridged: too few tags were seen there. More cameras, or "
        "cameras where the subject faces, would see more.</p>",
        sum.bridged, n);
  h << fmt::format(
      "<p>Detection: {} frames ({} undecodable), {} tags detected ({} ids seen twice in a frame); {} sightings of "
      "the subject's tags in {} instants; {} detections of other tags, {} from cameras not in the rig.</p>",
      solve.detect.frames, solve.detect.undecodable, solve.detect.observations, solve.detect.duplicate_ids,
      solve.grouping.sightings, solve.grouping.frames, solve.grouping.unknown_tags, solve.grouping.unknown_cameras);
  h << "<table><tr><th>camera</th><th>image</th><th>frames</th><th>with the subject's tags</th><th>tags per "
       "frame</th><th>clock "
       "shift (ms)</th><th>overlay video</th></tr>";
  for (size_t r = 0; r < cameras.size(); ++r) {
    const CameraOutput& out = cameras[r];
    const calib::Camera& cam = solve.rig.cameras[r].camera;
    const double shift = 1e-6 * static_cast<double>(ClockShift(solve, out.session_index));
    h << fmt::format(
        "<tr><td>{}</td><td>{}x{}</td><td>{}</td><td>{}</td><td>{:.1f}</td><td>{:.3f}</td><td>{}</td></tr>",
        util::EscapeXml(out.name), cam.width, cam.height, out.frames, out.frames_with_tags, out.mean_tags, shift,
        out.video.empty()
            ? "&ndash;"
            : fmt::format("<a href=\"{0}\">{0}</a> ({1} frames)", util::EscapeXml(out.video), out.video_frames));
  }
  h << "</table>\n";
  h << Charts(c) << calibration;
  h << "<section id=\"overlays\"><h2>Overlays</h2><p class=\"legend\">Camera images with <span "
       "style=\"color:#00c800\">the "
       "detected tags</span> (<span style=\"color:#00beff\">blue</span> where tracked from the frame before), <span "
       "style=\"color:#ff00ff\">the solved tags reprojected</span> (those facing the "
       "camera; the dot "
       "marks each tag's first corner) and <span style=\"color:#c8a000\">the skeleton</span>. Click an image for full "
       "size.</p>";
  for (int i : still_instants) {
    h << fmt::format("<h3>Instant {} (t {:.2f} s, {})</h3><div class=\"row gallery\">", i, c.t_s[i],
                     solve::FrameStatusName(solve.solution.frames[i].status));
    for (const CameraOutput& out : cameras) {
      const auto it = out.stills.find(i);
      if (it == out.stills.end()) {
        h << "<p>" << util::EscapeXml(out.name) << ": no frame at this instant.</p>";
        continue;
      }
      const std::string file = util::EscapeXml(it->second);
      h << fmt::format(
          "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1} at instant "
          "{2}\"></a><figcaption>{1}</figcaption></figure>",
          file, util::EscapeXml(out.name), i);
    }
    h << "</div>";
  }
  h << "</section>\n</body></html>\n";

  return h.str();
}

}  // namespace

void SolveReportOptions::Check() const {
  util::CheckOption(overlay_frames >= 0, "SolveReportOptions::overlay_frames", overlay_frames, "must be 0 or more");
  util::CheckOption(video_max_width >= 2, "SolveReportOptions::video_max_width", video_max_width,
                    "must be at least 2 px");
}

void WriteSolveReport(const std::string& dir, const std::string& session, const pipeline::SessionSolve& solve,
                      const SolveReportOptions& options) {
  options.Check();
  CheckSolution(solve);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "overlays", ec);
  if (ec) throw std::runtime_error("cannot create the report folder " + dir + ": " + ec.message());
  const Context c = MakeContext(solve);
  std::vector<CameraOutput> cameras = DescribeCameras(solve);
  capture::SessionReaderOptions reader_options;
  reader_options.verify_payloads = false;  // the solve read them all already; damage shows as a gray frame
  capture::SessionReader reader(session, reader_options);
  for (const CameraOutput& out : cameras)
    if (reader.FindCamera(out.name) < 0)
      throw std::runtime_error("the session " + session + " has no camera " + out.name + " of the solve's rig");
  const std::vector<int> still_instants =
      StillInstants(static_cast<int>(solve.instants.size()), options.overlay_frames);
  WriteEveryOverlay(c, reader, dir, options, still_instants, &cameras);
  json summary = SummaryJson(session, solve, cameras);
  const std::string calibration = CalibrationSection(solve, &summary);
  const std::string page = Page(c, session, cameras, still_instants, calibration);
  util::WriteTextFileAtomically((fs::path(dir) / "summary.json").string(), summary.dump(2) + "\n");
  util::WriteTextFileAtomically((fs::path(dir) / "index.html").string(), page);
}

}  // namespace hanimcap::report
