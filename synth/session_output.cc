#include "synth/session_output.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "capture/frame.h"
#include "capture/gray_encoder.h"
#include "capture/session_format.h"
#include "synth/random.h"
#include "synth/sensor.h"

namespace hanimcap::synth {

namespace fs = std::filesystem;
using json = nlohmann::json;

void CheckNewSession(const std::string& folder) {
  if (fs::exists(fs::path(folder) / capture::kManifestFileName)) {
    throw capture::SessionError(folder + " already holds a session (" + capture::kManifestFileName +
                                "); not overwriting it");
  }
}

std::unique_ptr<capture::SessionWriter> OpenRenderedSession(const std::string& folder, const calib::Rig& rig,
                                                            const SessionRenderOptions& o, const std::string& markers) {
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
  manifest.markers = markers;
  manifest.truth = "truth/";
  auto writer = std::make_unique<capture::SessionWriter>(folder, manifest);
  const fs::path dir(folder);
  fs::create_directories(dir / "truth");
  calib::WriteRig(rig, (dir / "rig.yaml").string());
  calib::WriteRig(rig, (dir / "truth" / "rig.yaml").string());
  return writer;
}

void WriteRenderJson(const std::string& path, const SessionRenderOptions& o,
                     const std::vector<CameraTimeline>& timelines, const calib::Rig& rig) {
  json cams = json::array();
  for (size_t c = 0; c < timelines.size(); ++c) {
    cams.push_back({{"name", rig.cameras[c].camera.name},
                    {"clock_offset_s", timelines[c].clock_offset},
                    {"exposure_phase_s", timelines[c].exposure_phase}});
  }
  const json j = {{"format", "hanimcap-render"},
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
                    {"exposure_phase_max_s", o.timing.exposure_phase_max},
                    {"clock_start_ns", o.timing.clock_start_ns}}},
                  {"print_margin_cells", o.studio.print.margin_cells},
                  {"edge_samples", o.studio.raster.edge_samples},
                  {"cameras", cams}};
  WriteTextFile(path, j.dump(2) + "\n");
}

std::string TagsLine(const std::string& camera, int seq, const FrameTiming& ft,
                     const std::vector<TagLineEntry>& entries) {
  json line = {
      {"camera", camera}, {"seq", seq}, {"t_true_ns", ft.t_true_ns}, {"t_ns", ft.t_ns}, {"dropped", ft.dropped}};
  json tags = json::array();
  // Rounded to 1e-7 px: exact for any use of the truth (a detector's error is 1e-2 px), and the
  // file shrinks by half.
  const auto round7 = [](double v) { return std::round(v * 1e7) / 1e7; };
  for (const TagLineEntry& e : entries) {
    json corners = json::array();
    for (const Eigen::Vector2d& p : e.corners) corners.push_back({round7(p.x()), round7(p.y())});
    tags.push_back({{"family", e.family}, {"id", e.id}, {"corners", corners}, {"visibility", e.visibility}});
  }
  line["tags"] = tags;
  return line.dump();
}

void WriteImage(capture::SessionWriter* writer, const calib::RigCamera& rig_camera, int camera, int seq,
                const FrameTiming& ft, const std::vector<float>& radiance, const SessionRenderOptions& o,
                std::vector<uint8_t>* gray) {
  Rng rng = MakeRng(o.seed, Stream::kNoise, static_cast<uint64_t>(camera), static_cast<uint64_t>(seq));
  Expose(radiance, o.sensor, rng, gray);
  capture::Frame frame;
  frame.camera = camera;
  frame.seq = static_cast<uint64_t>(seq);
  frame.t_ns = ft.t_ns;
  frame.host_t_ns = ft.host_t_ns;
  frame.flags = capture::kFlagSynthetic;
  if (o.format == capture::PixelFormat::kMjpeg) {
    frame.flags |= capture::kFlagKeyframe;
    frame.data =
        capture::EncodeGrayJpeg(gray->data(), rig_camera.camera.width, rig_camera.camera.height, o.jpeg_quality);
  } else {
    frame.data = *gray;
  }
  if (!writer->Append(camera, frame)) throw capture::SessionError(writer->error());
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw capture::SessionError("cannot write " + path);
}

}  // namespace hanimcap::synth
