#include "pipeline/video_import.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <set>

#include "capture/session_writer.h"
#include "pipeline/option_error.h"

namespace hanimcap::pipeline {
namespace {

// The files with their names and offsets, refused unless those are one per file (or none).
std::vector<capture::VideoFile> VideoFiles(const VideoImportOptions& options) {
  const size_t n = options.videos.size();
  if (!options.names.empty() && options.names.size() != n)
    throw OptionError("name", std::to_string(options.names.size()) + " --name for " + std::to_string(n) +
                                  " video file(s): give one per file, in file order, or none");
  if (!options.offsets_s.empty() && options.offsets_s.size() != n)
    throw OptionError("offset", std::to_string(options.offsets_s.size()) + " --offset for " + std::to_string(n) +
                                    " video file(s): give one per file, in file order, or none");
  std::vector<capture::VideoFile> files(n);
  std::set<std::string> names;
  for (size_t i = 0; i < n; ++i) {
    files[i].path = options.videos[i];
    if (!options.names.empty()) {
      files[i].name = options.names[i];
      if (files[i].name.empty() || !names.insert(files[i].name).second)
        throw OptionError("name", "--name " + files[i].name + ": camera names must be non-empty and unique");
    }
    if (!options.offsets_s.empty()) files[i].offset_s = options.offsets_s[i];
  }
  return files;
}

}  // namespace

VideoImport ImportVideos(const VideoImportOptions& options) {
  const std::vector<capture::VideoFile> files = VideoFiles(options);
  // The session stores the bytes; decoding them to gray here would only be thrown away.
  capture::VideoFileSourceOptions source_options;
  source_options.decode = false;
  capture::VideoFileSource source(files, source_options);
  capture::SessionManifest manifest;
  manifest.created_by = options.created_by;
  for (const capture::CameraInfo& info : source.cameras()) manifest.cameras.push_back({info, ""});
  capture::SessionWriter writer(options.out, manifest);

  const size_t n = files.size();
  VideoImport out;
  out.jpeg_quality = source_options.jpeg_quality;
  out.cameras.resize(n);
  for (ImportedCamera& c : out.cameras) {
    c.first_t_ns = std::numeric_limits<int64_t>::max();
    c.last_t_ns = std::numeric_limits<int64_t>::min();
  }
  uint64_t estimated = 0;
  for (size_t i = 0; i < n; ++i) estimated += source.estimated_frames(static_cast<int>(i));
  while (std::optional<capture::Frame> f = source.Next()) {
    if (!writer.Append(f->camera, *f)) throw std::runtime_error(writer.error());
    ImportedCamera& c = out.cameras[f->camera];
    c.first_t_ns = std::min(c.first_t_ns, f->t_ns);
    c.last_t_ns = std::max(c.last_t_ns, f->t_ns);
    c.bytes += f->data.size();
    ++out.frames;
    options.observer.Progress("import", out.frames, std::max<int>(out.frames, static_cast<int>(estimated)));
  }
  options.observer.End("import");
  if (!writer.Close()) throw std::runtime_error(writer.error());
  for (size_t i = 0; i < n; ++i) {
    out.cameras[i].info = source.cameras()[i];
    out.cameras[i].stats = source.stats(static_cast<int>(i));
    out.cameras[i].frames = writer.frames_written(static_cast<int>(i));
  }
  return out;
}

}  // namespace hanimcap::pipeline
