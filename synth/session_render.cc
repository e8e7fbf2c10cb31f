#include "synth/session_render.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <cmath>

#include "capture/session_format.h"
#include "hanim/motion_json.h"
#include "synth/motion_sampling.h"
#include "synth/session_output.h"
#include "util/option_check.h"

namespace hanimcap::synth {
namespace {

namespace fs = std::filesystem;

// The motion fits the subject and has frames.
void CheckMotion(const hanim::Motion& motion, const hanim::Subject& subject) {
  if (motion.frames.empty()) throw std::invalid_argument("the motion has no frames");
  if (motion.loa != subject.loa || motion.table != subject.table) {
    throw std::invalid_argument("the motion is for LOA " + std::to_string(motion.loa) + " (" +
                                hanim::TableName(motion.table) + " table) but the subject is LOA " +
                                std::to_string(subject.loa) + " (" + hanim::TableName(subject.table) + ")");
  }
}

}  // namespace

void SessionRenderOptions::Check() const {
  util::CheckOption(fps > 0, "SessionRenderOptions::fps", fps, "must be positive");
  util::CheckOption(frames >= 1, "SessionRenderOptions::frames", frames, "must be at least 1 (nothing to render)");
  util::CheckOption(blur_samples >= 1, "SessionRenderOptions::blur_samples", blur_samples,
                    "must be at least 1 (1: no motion blur)");
  util::CheckOption(exposure >= 0 && exposure * fps <= 1, "SessionRenderOptions::exposure", exposure,
                    "must be between 0 and one frame period (1 / fps s)");
  util::CheckOption(format != capture::PixelFormat::kMjpeg || (jpeg_quality >= 1 && jpeg_quality <= 100),
                    "SessionRenderOptions::jpeg_quality", jpeg_quality, "must be 1-100");
  studio.Check();
}

SessionRenderSummary RenderSession(const std::string& folder, const hanim::Motion& motion, const calib::Rig& rig,
                                   const hanim::MarkerSet& nominal, const hanim::Subject& subject,
                                   const SessionRenderOptions& o) {
  o.Check();
  CheckMotion(motion, subject);
  CheckNewSession(folder);
  const Studio studio = MakeStudio(rig, subject, o.seed, o.studio);
  const int num_cameras = static_cast<int>(rig.cameras.size());
  const std::vector<CameraTimeline> timelines = PlanFrames(num_cameras, o.frames, o.fps, o.timing, o.seed);
  const std::unique_ptr<capture::SessionWriter> writer = OpenRenderedSession(folder, rig, o, "markers.yaml");

  const fs::path dir(folder);
  const fs::path truth = dir / "truth";
  hanim::WriteMarkerSet(nominal, (dir / "markers.yaml").string());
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
    WriteTextFile((truth / "motion.json").string(), text.str());
  }
  WriteRenderJson((truth / "render.json").string(), o, timelines, rig);
  std::ofstream tags_out(truth / "tags.jsonl", std::ios::binary);
  if (!tags_out) throw capture::SessionError("cannot write " + (truth / "tags.jsonl").string());

  SessionRenderSummary summary;
  summary.frames = o.frames;
  summary.cameras = num_cameras;
  std::vector<uint8_t> gray;
  for (int k = 0; k < o.frames; ++k) {
    for (int c = 0; c < num_cameras; ++c) {
      const FrameTiming& ft = timelines[c].frames[k];
      // Each camera sees the subject at its own exposure (free-running cameras differ by a phase).
      const int64_t t = t0 + ft.t_true_ns;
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
      std::vector<TagLineEntry> tags;
      for (const TagTruth& tt : TruthAt(studio, c, pose)) {
        const hanim::TagMount& m = subject.markers.tags[tt.tag];
        tags.push_back({m.family, m.id, tt.corners, tt.visibility});
      }
      tags_out << TagsLine(rig.cameras[c].camera.name, k, ft, tags) << "\n";
      if (ft.dropped) {
        ++summary.images_dropped;
        continue;
      }
      const auto start = std::chrono::steady_clock::now();
      WriteImage(writer.get(), rig.cameras[c], c, k, ft, RenderRadiance(studio, c, subframes), o, &gray);
      summary.render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ++summary.images_written;
    }
    tags_out.flush();
    if (o.progress) o.progress(k + 1, o.frames);
  }
  tags_out.close();
  if (!tags_out) throw capture::SessionError("cannot write " + (truth / "tags.jsonl").string());
  if (!writer->Close()) throw capture::SessionError(writer->error());
  if (summary.images_written > 0) summary.ms_per_image = 1e3 * summary.render_seconds / summary.images_written;
  return summary;
}

}  // namespace hanimcap::synth
