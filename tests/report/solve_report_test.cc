// The solve report (report/solve_report.h) of a hand-made solve of a tiny rendered session: the true
// motion as the solution and the true tag corners as the detections, so that where the overlays must
// draw is known exactly.
#include "report/solve_report.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "synth/session_render.h"
#include "synth/subject_variation.h"
#include "tests/test_util.h"

namespace hanimcap::report {

namespace {

namespace fs = std::filesystem;
using pipeline::SessionSolve;
using json = nlohmann::json;

constexpr int kFrames = 4;
constexpr double kFps = 10;
// The detections are the true corners moved this far right, so that the detector's outline
// (drawn first) is not hidden under the solved tags' (drawn over it at the true corners).
constexpr double kDetectionShiftPx = 3;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

bool IsSkeleton(const cv::Vec3b& bgr) { return bgr[2] > 200 && bgr[1] > 180 && bgr[0] < 80; }
bool IsSolvedTag(const cv::Vec3b& bgr) { return bgr[2] > 200 && bgr[0] > 200 && bgr[1] < 80; }
bool IsDetectedTag(const cv::Vec3b& bgr) { return bgr[1] > 150 && bgr[2] < 100 && bgr[0] < 100; }

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

class SolveReport : public test_util::TempDirTest {
 protected:
  // Two cameras of the desk rig at half resolution (640x360, f 400 px: the whole body in view),
  // walking at 10 fps; clocks off by up to 30 ms, undone by the clock shifts as a solve would.
  static void SetUpTestSuite() {
    session_ = new fs::path(fs::temp_directory_path() / ("hanimcap_" + std::to_string(::getpid()) + "_solve_report"));
    fs::remove_all(*session_);
    calib::Rig rig = calib::ExampleRig("desk2");
    for (calib::RigCamera& c : rig.cameras) {
      c.camera.width /= 2;
      c.camera.height /= 2;
      for (int k = 0; k < 4; ++k)
        c.camera.intrinsics[k] = k < 2 ? c.camera.intrinsics[k] / 2 : (c.camera.intrinsics[k] + 0.5) / 2 - 0.5;
    }
    const hanim::MarkerSet markers = hanim::DefaultMarkerSet();
    const hanim::Motion motion = hanim::BuiltinMotion("walk", hanim::Skeleton::Build(1), kFrames / kFps, kFps);
    const hanim::Subject subject = synth::NominalSubject(markers, motion.loa, motion.table);
    synth::SessionRenderOptions options;
    options.fps = kFps;
    options.frames = kFrames;
    options.timing.drop_probability = 0;
    options.timing.clock_offset_max = 0.03;
    options.seed = 5;
    synth::RenderSession(session_->string(), motion, rig, markers, subject, options);

    SessionSolve& s = *(solve_ = new SessionSolve);
    s.rig = rig;
    s.subject = subject;
    s.camera_names = {"cam0", "cam1"};
    // The true corners of the tags the renderer saw, as detections. The clock shifts put both
    // cameras on a common clock 80 ms ahead of cam0's (as a host clock may be), through the
    // difference of their first frames' stamps (the same true instant); the instants stay on cam0's
    // own clock, so a frame matched without undoing cam0's shift would land on the next instant.
    std::ifstream truth(*session_ / "truth" / "tags.jsonl");
    std::string line;
    while (std::getline(truth, line)) {
      const json j = json::parse(line);
      if (j["dropped"].get<bool>()) continue;
      capture::FrameDetections d;
      d.camera = j["camera"] == "cam0" ? 0 : 1;
      d.seq = j["seq"];
      d.t_ns = j["t_ns"];
      for (const json& t : j["tags"]) {
        if (t["visibility"].get<double>() < 1) continue;
        capture::TagObservation o;
        o.camera = d.camera, o.seq = d.seq, o.t_ns = d.t_ns, o.id = t["id"];
        for (int k = 0; k < 4; ++k) {
          o.corners[k] = {t["corners"][k][0].get<double>() + kDetectionShiftPx, t["corners"][k][1].get<double>()};
          o.corner_cov[k] = 0.01 * Eigen::Matrix2d::Identity();
        }
        d.tags.push_back(o);
      }
      s.detections.push_back(d);
    }
    ASSERT_EQ(s.detections.size(), size_t(2 * kFrames));
    std::array<int64_t, 2> first{};
    for (const capture::FrameDetections& d : s.detections)
      if (d.seq == 0) first[d.camera] = d.t_ns;
    s.clock_shift_ns = {80'000'000, 80'000'000 + first[0] - first[1]};
    solve::GroupingOptions grouping;
    grouping.clock_shift_ns = s.clock_shift_ns;
    s.instants =
        solve::GroupObservations(s.detections, s.camera_names, s.rig, s.subject.markers, grouping, &s.grouping);
    ASSERT_EQ(s.instants.size(), size_t(kFrames));

    // The true motion as the solution: frame 0 initialised, 2 bridged, the others solved.
    s.solution.motion = motion;
    const solve::FrameStatus status[kFrames] = {solve::FrameStatus::kInitialised, solve::FrameStatus::kSolved,
                                                solve::FrameStatus::kBridged, solve::FrameStatus::kSolved};
    for (int i = 0; i < kFrames; ++i) {
      solve::SolvedFrame f;
      f.frame = i;
      f.t_ns = motion.t_ns[i];
      f.status = status[i];
      f.confidence = status[i] == solve::FrameStatus::kBridged ? 0.5 : 1;
      if (status[i] != solve::FrameStatus::kBridged) {
        f.stats.sightings = static_cast<int>(s.instants[i].sightings.size());
        f.stats.cameras = 2;
        f.stats.rms_px = 0.2 + 0.1 * i;
      }
      s.solution.frames.push_back(f);
    }
    s.solution.summary = {.frames = kFrames,
                          .solved = 2,
                          .initialised = 1,
                          .bridged = 1,
                          .rms_px = 0.31,
                          .solve_seconds = 0.006,
                          .ms_per_frame = 2};
    solve::SubjectCalibration cal;
    cal.subject = subject;
    cal.scales = {{.segment = "l_thigh", .scale = 1.02, .sigma = 0.01}};
    cal.mounts = {{.tag = 0, .moved_mm = 3.2, .turned_deg = 1.5, .position_sigma_mm = 0.8}};
    cal.time_offset_s = {0, 0.0012};
    cal.time_offset_sigma_s = {0, 0.0003};
    cal.stats = {.frames = kFrames,
                 .sightings = 100,
                 .rms_px_before = 0.9,
                 .rms_px_after = 0.3,
                 .iterations = 12,
                 .converged = true};
    s.subject_calibration = cal;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*session_);
    delete session_;
    delete solve_;
  }

  static fs::path* session_;
  static SessionSolve* solve_;
};
fs::path* SolveReport::session_ = nullptr;
SessionSolve* SolveReport::solve_ = nullptr;

TEST_F(SolveReport, WritesThePageStillsVideosAndSummary) {
  const fs::path report = dir_ / "report";
  report::SolveReportOptions options;
  options.overlay_frames = kFrames;
  options.video_max_width = 320;
  report::WriteSolveReport(report.string(), session_->string(), *solve_, options);

  // The page: every chart, the calibration table, and links to files that exist.
  const std::string html = Slurp(report / "index.html");
  size_t charts = 0;
  for (size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++charts;
  EXPECT_EQ(charts, 9u) << "RMS, tags, cameras, confidence, hips, knees, shoulders, elbows, root height";
  for (const char* s : {"reprojection RMS (px)", "Flexion of the knees.", "root height (m)", "Subject calibration",
                        "l_thigh", "1.020", "tag36h11 0", "<td>1.20</td>", "bridged"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  const std::regex link(R"re((?:href|src)="([^"#]+)")re");
  std::set<std::string> linked;
  for (auto m = std::sregex_iterator(html.begin(), html.end(), link); m != std::sregex_iterator(); ++m)
    linked.insert((*m)[1]);
  EXPECT_EQ(linked.size(), size_t(2 * kFrames + 2)) << "a still per camera and instant, a video per camera";
  for (const std::string& l : linked) {
    EXPECT_FALSE(fs::path(l).is_absolute()) << l;
    EXPECT_TRUE(fs::exists(report / l)) << l;
  }

  const json summary = json::parse(Slurp(report / "summary.json"));
  EXPECT_EQ(summary["instants"], kFrames);
  EXPECT_EQ(summary["solved"], 2);
  EXPECT_EQ(summary["initialised"], 1);
  EXPECT_EQ(summary["bridged"], 1);
  EXPECT_DOUBLE_EQ(summary["rms_px"].get<double>(), 0.31);
  EXPECT_DOUBLE_EQ(summary["mean_confidence"].get<double>(), 0.875);
  EXPECT_EQ(summary["subject_calibration"]["scales"][0]["segment"], "l_thigh");
  ASSERT_EQ(summary["cameras"].size(), 2u);

  const hanim::Body body = hanim::MakeBody(solve_->subject);
  const std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, solve_->subject.markers);
  for (int c = 0; c < 2; ++c) {
    const json& cam = summary["cameras"][c];
    const calib::RigCamera& rc = solve_->rig.cameras[c];
    EXPECT_EQ(cam["name"], rc.camera.name);
    EXPECT_EQ(cam["frames"], kFrames);
    ASSERT_EQ(cam["stills"].size(), size_t(kFrames));

    // Each still: the camera's size; at every projected joint centre the skeleton's colour; at the
    // first corner of every tag the truth calls visible (and not under a bone) the solved tags'.
    int joints_checked = 0, corners_checked = 0;
    for (const json& still : cam["stills"]) {
      const int i = still["instant"];
      const cv::Mat image = cv::imread((report / still["file"].get<std::string>()).string());
      ASSERT_EQ(image.cols, rc.camera.width);
      ASSERT_EQ(image.rows, rc.camera.height);
      std::vector<hanim::Rigid> world;
      hanim::SegmentTransforms(body, solve_->solution.motion.frames[i], &world);
      const std::vector<Eigen::Vector3d> joints = hanim::JointPositions(body, world);
      std::vector<Eigen::Vector2d> uv(joints.size());
      for (size_t j = 0; j < joints.size(); ++j) ASSERT_TRUE(calib::ProjectWorldPoint(rc, joints[j], &uv[j]));
      auto pixel = [&](const Eigen::Vector2d& p) {
        return image.at<cv::Vec3b>(int(std::lround(p.y())), int(std::lround(p.x())));
      };
      auto inside = [&](const Eigen::Vector2d& p) {
        return p.x() >= 0 && p.y() >= 20 && p.x() < image.cols - 1 && p.y() < image.rows - 1;
      };
      for (size_t j = 0; j < joints.size(); ++j) {
        if (!inside(uv[j])) continue;
        EXPECT_TRUE(IsSkeleton(pixel(uv[j])))
            << rc.camera.name << " instant " << i << " joint " << j << ": " << pixel(uv[j]);
        ++joints_checked;
      }
      const auto& joint_info = body.skeleton().joints();
      for (const capture::FrameDetections& d : solve_->detections) {
        if (d.camera != c || int(d.seq) != i) continue;
        for (const capture::TagObservation& t : d.tags) {
          const int tag = solve_->subject.markers.Find(t.family, t.id);
          Eigen::Vector2d p0;
          ASSERT_TRUE(calib::ProjectWorldPoint(rc, hanim::TagCornersInWorld(tags[tag], world)[0], &p0));
          // The bones are 2 px wide and the joint dots 3 px in radius at this image size.
          double clear = 1e9;
          for (size_t j = 0; j < joints.size(); ++j) {
            clear = std::min(clear, (p0 - uv[j]).norm() - 3);
            if (joint_info[j].parent >= 0)
              clear = std::min(clear, DistanceToSegment(p0, uv[joint_info[j].parent], uv[j]) - 1);
          }
          if (clear < 3 || !inside(p0)) continue;
          EXPECT_TRUE(IsSolvedTag(pixel(p0)))
              << rc.camera.name << " instant " << i << " tag " << t.id << ": " << pixel(p0);
          ++corners_checked;
        }
      }
      int detected = 0;
      for (auto it = image.begin<cv::Vec3b>(); it != image.end<cv::Vec3b>(); ++it) detected += IsDetectedTag(*it);
      EXPECT_GT(detected, 100) << "the detected outlines, 3 px beside the solved ones";
    }
    // Measured: 71 of the 76 joint centres inside the images checked, 56 and 60 first corners clear
    // of the skeleton (cam0, cam1); all of them carry their colour.
    EXPECT_GE(joints_checked, 4 * 15) << "most of the 19 joints in view in every still";
    EXPECT_GE(corners_checked, 4 * 10);

    // The video: every frame of the camera, at the width asked for.
    cv::VideoCapture video((report / cam["video"]["file"].get<std::string>()).string());
    ASSERT_TRUE(video.isOpened());
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), kFrames);
    cv::Mat frame;
    ASSERT_TRUE(video.read(frame));
    EXPECT_EQ(frame.cols, 320);
    EXPECT_EQ(frame.rows, 180);
  }
}

TEST_F(SolveReport, WithoutVideoWritesOnlyStills) {
  const fs::path report = dir_ / "report";
  report::SolveReportOptions options;
  options.overlay_frames = 2;
  options.video = false;
  report::WriteSolveReport(report.string(), session_->string(), *solve_, options);
  const json summary = json::parse(Slurp(report / "summary.json"));
  for (const json& cam : summary["cameras"]) {
    EXPECT_FALSE(cam.contains("video"));
    ASSERT_EQ(cam["stills"].size(), 2u);
    EXPECT_EQ(cam["stills"][0]["instant"], 0);
    EXPECT_EQ(cam["stills"][1]["instant"], kFrames - 1);
  }
  EXPECT_FALSE(fs::exists(report / "cam0_overlay.avi"));
}

TEST_F(SolveReport, NamesAFolderThatCannotBeCreated) {
  std::ofstream(dir_ / "file") << "x";
  const std::string bad = (dir_ / "file" / "report").string();
  try {
    report::WriteSolveReport(bad, session_->string(), SessionSolve{});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST(SolveReportOptions, ANegativeStillCountOrATinyVideoIsRefused) {
  SolveReportOptions options;
  EXPECT_NO_THROW(options.Check());
  options.overlay_frames = -1;
  try {
    options.Check();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SolveReportOptions::overlay_frames = -1: must be 0 or more");
  }
  options.overlay_frames = 0;
  options.video_max_width = 1;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap::report
