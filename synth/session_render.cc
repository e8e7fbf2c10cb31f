#include "synth/session_render.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <cmath>

#include <nlohmann/json.hpp>

#include "capture/frame.h"
#include "capture/session_format.h"
#include "capture/session_writer.h"
#include "hanim/motion_json.h"
#include "synth/jpeg.h"
#include "synth/motion_sampling.h"
#include "synth/random.h"

namespace synth {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw capture::SessionError("cannot write " + path.string());
}

void Check(const SessionRenderOptions& o, const hanim::Motion& motion, const hanim::Subject& subject) {
  if (!(o.fps > 0)) throw std::invalid_argument("the frame rate must be positive");
  if (o.frames < 1) throw std::invalid_argument("nothing to render: the number of frames must be positive");
  if (o.blur_samples < 1) throw std::invalid_argument("motion blur needs at least 1 sub-frame");
  if (!(o.exposure >= 0) || o.exposure * o.fps > 1) {
    throw std::invalid_argument("the exposure must be between 0 and one frame period");
  }
  if (o.format == capture::PixelFormat::kMjpeg && (o.jpeg_quality < 1 || o.jpeg_quality > 100)) {
    throw std::invalid_argument("JPEG quality must be 1-100");
  }
  if (motion.frames.empty()) throw std::invalid_argument("the motion has no frames");
  if (motion.loa != subject.loa || motion.table != subject.table) {
    throw std::invalid_argument("the motion is for LOA " + std::to_string(motion.loa) + " (" +
                                hanim::TableName(motion.table) + " table) but the subject is LOA " +
                                std::to_string(subject.loa) + " (" + hanim::TableName(subject.table) + ")");
  }
}

json OptionsJson(const SessionRenderOptions& o, const std::vector<CameraTimeline>& timelines, const calib::Rig& rig) {
  json cams = json::array();
  for (size_t c = 0; c < timelines.size(); ++c) {
    cams.push_back({{"name", rig.cameras[c].camera.name}, {"clock_offset_s", timelines[c].clock_offset}});
  }
  return {{"format", "hanimcap-render"},
          {"version", 1},
          {"seed", o.seed},
          {"fps", o.fps},
          {"frames", o.frames},
          {"pixel_format", capture::PixelFormatName(o.format)},
          {"jpeg_quality", o.jpeg_quality},
          {"blur_samples", o.blur_samples},
          {"exposure_s", o.exposure},
          {"sensor",
           {{"black_level", o.sensor.black_level},
            {"white_level", o.sensor.white_level},
            {"read_noise", o.sensor.read_noise},
            {"shot_noise_gain", o.sensor.shot_noise_gain}}},
          {"timing",
           {{"clock_offset_max_s", o.timing.clock_offset_max},
            {"jitter_sigma_s", o.timing.jitter_sigma},
            {"host_latency_s", o.timing.host_latency},
            {"host_latency_jitter_s", o.timing.host_latency_jitter},
            {"drop_probability", o.timing.drop_probability},
            {"clock_start_ns", o.timing.clock_start_ns}}},
          {"print_margin_cells", o.studio.print.margin_cells},
          {"edge_samples", o.studio.raster.edge_samples},
          {"cameras", cams}};
}

}  // namespace

SessionRenderSummary RenderSession(const std::string& folder, const hanim::Motion& motion, const calib::Rig& rig,
                                   const hanim::MarkerSet& nominal, const hanim::Subject& subject,
                                   const SessionRenderOptions& o) {
  Check(o, motion, subject);
  // Before the setup, which takes a while: the writer would refuse the folder only after it.
  if (fs::exists(fs::path(folder) / capture::kManifestFileName)) {
    throw capture::SessionError(folder + " already holds a session (" + capture::kManifestFileName + "); not overwriting it");
  }
  const Studio studio = MakeStudio(rig, subject, o.seed, o.studio);
  const int num_cameras = static_cast<int>(rig.cameras.size());
  const std::vector<CameraTimeline> timelines = PlanFrames(num_cameras, o.frames, o.fps, o.timing, o.seed);

  capture::SessionManifest manifest;
  manifest.created_by = o.created_by;
  // A synthetic session was recorded at no time; a fixed date keeps same-seed sessions identical.
  manifest.created = "1970-01-01T00:00:00Z";
  for (const calib::RigCamera& c : rig.cameras) {
    capture::SessionCamera sc;
    sc.info = {c.camera.name, c.camera.width, c.camera.height, o.fps, o.format, "synthetic"};
    manifest.cameras.push_back(sc);
  }
  manifest.rig = "rig.yaml";
  manifest.markers = "markers.yaml";
  manifest.truth = "truth/";
  capture::SessionWriter writer(folder, manifest);

  const fs::path dir(folder);
  const fs::path truth = dir / "truth";
  fs::create_directories(truth);
  calib::WriteRig(rig, (dir / "rig.yaml").string());
  hanim::WriteMarkerSet(nominal, (dir / "markers.yaml").string());
  calib::WriteRig(rig, (truth / "rig.yaml").string());
  // The subject as rendered (a tag its marker set puts inside the body sits on it: Figure).
  hanim::WriteSubject(studio.figure.subject, (truth / "subject.yaml").string());
  hanim::WriteMarkerSet(nominal, (truth / "markers.yaml").string());
  // The motion as rendered: poses at the frames' true times (the middle of each exposure).
  const int64_t t0 = motion.t_ns.front();
  std::vector<int64_t> times;
  for (const FrameTiming& f : timelines[0].frames) times.push_back(t0 + f.t_true_ns);
  {
    std::ostringstream text;
    hanim::WriteMotionJson(text, Resample(motion, times, o.fps));
    WriteText(truth / "motion.json", text.str());
  }
  WriteText(truth / "render.json", OptionsJson(o, timelines, rig).dump(2) + "\n");
  std::ofstream tags_out(truth / "tags.jsonl", std::ios::binary);
  if (!tags_out) throw capture::SessionError("cannot write " + (truth / "tags.jsonl").string());

  SessionRenderSummary summary;
  summary.frames = o.frames;
  summary.cameras = num_cameras;
  std::vector<uint8_t> gray;
  for (int k = 0; k < o.frames; ++k) {
    const int64_t t = t0 + timelines[0].frames[k].t_true_ns;
    const hanim::Pose pose = PoseAt(motion, t);
    std::vector<hanim::Pose> subframes;
    if (o.blur_samples == 1) {
      subframes.push_back(pose);
    } else {
      for (int s = 0; s < o.blur_samples; ++s) {
        const double offset = ((s + 0.5) / o.blur_samples - 0.5) * o.exposure;
        subframes.push_back(PoseAt(motion, t + std::llround(offset * 1e9)));
      }
    }
    for (int c = 0; c < num_cameras; ++c) {
      const FrameTiming& ft = timelines[c].frames[k];
      json line = {{"camera", rig.cameras[c].camera.name},
                   {"seq", k},
                   {"t_true_ns", ft.t_true_ns},
                   {"t_ns", ft.t_ns},
                   {"dropped", ft.dropped}};
      json tags = json::array();
      for (const TagTruth& tt : TruthAt(studio, c, pose)) {
        const hanim::TagMount& m = subject.markers.tags[tt.tag];
        json corners = json::array();
        // Rounded to 1e-7 px: exact for any use of the truth (a detector's error is 1e-2 px), and
        // the file shrinks by half.
        const auto round7 = [](double v) { return std::round(v * 1e7) / 1e7; };
        for (const Eigen::Vector2d& p : tt.corners) corners.push_back({round7(p.x()), round7(p.y())});
        tags.push_back({{"family", m.family}, {"id", m.id}, {"corners", corners}, {"visibility", tt.visibility}});
      }
      line["tags"] = tags;
      tags_out << line.dump() << "\n";
      if (ft.dropped) {
        ++summary.images_dropped;
        continue;
      }
      const auto start = std::chrono::steady_clock::now();
      const std::vector<float> radiance = RenderRadiance(studio, c, subframes);
      Rng rng = MakeRng(o.seed, Stream::kNoise, static_cast<uint64_t>(c), static_cast<uint64_t>(k));
      Expose(radiance, o.sensor, rng, &gray);
      capture::Frame frame;
      frame.camera = c;
      frame.seq = static_cast<uint64_t>(k);
      frame.t_ns = ft.t_ns;
      frame.host_t_ns = ft.host_t_ns;
      frame.flags = capture::kFlagSynthetic;
      if (o.format == capture::PixelFormat::kMjpeg) {
        frame.flags |= capture::kFlagKeyframe;
        frame.data = EncodeGrayJpeg(gray.data(), rig.cameras[c].camera.width, rig.cameras[c].camera.height, o.jpeg_quality);
      } else {
        frame.data = gray;
      }
      summary.render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!writer.Append(c, frame)) throw capture::SessionError(writer.error());
      ++summary.images_written;
    }
    tags_out.flush();
    if (o.progress) o.progress(k + 1, o.frames);
  }
  tags_out.close();
  if (!tags_out) throw capture::SessionError("cannot write " + (truth / "tags.jsonl").string());
  if (!writer.Close()) throw capture::SessionError(writer.error());
  if (summary.images_written > 0) summary.ms_per_image = 1e3 * summary.render_seconds / summary.images_written;
  return summary;
}

}  // namespace synth
